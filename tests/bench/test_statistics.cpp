// Error statistics and the limit formulas against closed forms.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "rotkit/core/types.h"
#include "rotkit/bench/statistics.h"
#include "rotkit/core/error.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace bench {
namespace {


TEST(BenchStatistics, QuantileMatchesNumpyLinearInterpolation) {
  // numpy.quantile([1, 2, 3, 4], q) with the default "linear" method.
  const std::vector<double> v = {4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(quantile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile(v, 0.95), 3.85);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(quantile({7}, 0.95), 7.0);
  EXPECT_THROW(quantile({}, 0.5), InvalidInput);
  EXPECT_THROW(quantile(v, 1.5), InvalidInput);
}

TEST(BenchStatistics, SummaryOfKnownErrors) {
  const ErrorStats s = summarize_errors({3, 4, 0, 5});
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt((9.0 + 16 + 0 + 25) / 4));
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.median, 3.5);
  EXPECT_DOUBLE_EQ(s.max, 5.0);
  EXPECT_THROW(summarize_errors({}), InvalidInput);
  EXPECT_THROW(summarize_errors({1, std::nan("")}), InvalidInput);
}

TEST(BenchLimits, AveragingGaussianClosedForm) {
  // sqrt(3) sigma / sqrt(N): 1 degree, N = 100 -> sqrt(3) / 10 degree.
  EXPECT_NEAR(averaging_gaussian_limit_rad(1 * kRadiansPerDegree, 100) / kRadiansPerDegree, std::sqrt(3.0) / 10, 1e-15);
  EXPECT_NEAR(averaging_gaussian_limit_rad(0.02, 3), 0.02, 1e-17);
  EXPECT_THROW(averaging_gaussian_limit_rad(0.01, 0), InvalidInput);
}

TEST(BenchLimits, StudentLimitIsTwoSigmaOverRootNForThreeDof) {
  // Fisher information of a 3-D t location, nu = 3: (3 + 3) / (3 + 3 + 2) = 3/4 per axis.
  EXPECT_NEAR(averaging_student_limit_rad(0.01, 25, 3.0), 2 * 0.01 / 5, 1e-16);
  // nu -> infinity recovers the Gaussian limit.
  EXPECT_NEAR(averaging_student_limit_rad(0.01, 25, 1e9), averaging_gaussian_limit_rad(0.01, 25), 1e-10);
}

TEST(BenchLimits, PointSetBoundForTheSixAxisPoints) {
  // +-e_x, +-e_y, +-e_z: centred; H = sum(|c|^2 I - c c^T) = 2 (3 I - I) = 4 I,
  // trace(H^-1) = 3/4, limit = s sqrt(3) / 2.
  Eigen::Matrix3Xd p(3, 6);
  p << 1, -1, 0, 0, 0, 0, 0, 0, 1, -1, 0, 0, 0, 0, 0, 0, 1, -1;
  EXPECT_NEAR(point_set_crb_rad(p, 0.01, true), 0.01 * std::sqrt(3.0) / 2, 1e-16);
  EXPECT_NEAR(point_set_crb_rad(p, 0.01, false), 0.01 * std::sqrt(3.0) / 2, 1e-16);
  // Shifting the points changes nothing with translation (centring), but does without.
  Eigen::Matrix3Xd shifted = p.colwise() + Eigen::Vector3d(5, -2, 1);
  EXPECT_NEAR(point_set_crb_rad(shifted, 0.01, true), 0.01 * std::sqrt(3.0) / 2, 1e-15);
  EXPECT_LT(point_set_crb_rad(shifted, 0.01, false), 0.01 * std::sqrt(3.0) / 2);
  Eigen::Matrix3Xd line(3, 3);
  line << 0, 1, 2, 0, 2, 4, 0, 3, 6;
  EXPECT_THROW(point_set_crb_rad(line, 0.01, true), DegenerateInput);
}

TEST(BenchLimits, QuestLimitClosedFormAndEstimateModule) {
  // Three orthogonal directions: information = sigma^-2 (3 I - I) = 2 I / sigma^2,
  // P = sigma^2 / 2 I, sqrt(trace P) = sigma sqrt(3/2).
  const Eigen::Matrix3Xd axes = Eigen::Matrix3d::Identity();
  EXPECT_NEAR(wahba_quest_limit_rad(axes, {0.01, 0.01, 0.01}), 0.01 * std::sqrt(1.5), 1e-16);
  // Agrees with rotkit::estimate's independent attitude covariance.
  Eigen::Matrix3Xd d(3, 4);
  d << 1, 0.2, -0.3, 0.5, 0.1, 1, 0.4, -0.7, 0.3, -0.2, 1, 0.2;
  for (Eigen::Index i = 0; i < d.cols(); ++i) d.col(i).normalize();
  const std::vector<double> sigmas = {0.01, 0.02, 0.005, 0.03};
  EXPECT_NEAR(wahba_quest_limit_rad(d, sigmas), std::sqrt(estimate::attitude_covariance(d, sigmas).trace()), 1e-12);
  Eigen::Matrix3Xd parallel(3, 2);
  parallel << 1, 1, 0, 0, 0, 0;
  EXPECT_THROW(wahba_quest_limit_rad(parallel, {0.01, 0.01}), DegenerateInput);
}

TEST(BenchLimits, CombinedLimitIsRootMeanSquare) {
  EXPECT_DOUBLE_EQ(combine_limits_rad({3, 4}), std::sqrt(12.5));
  EXPECT_TRUE(std::isnan(combine_limits_rad({})));
}

}  // namespace
}  // namespace bench
}  // namespace rotkit
