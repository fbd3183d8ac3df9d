// Robust means report the residual statistics of their inliers beside the
// all-sample ones (MeanResult::inlier_*): checked against the statistics
// computed here from the residual vectors of the samples not flagged.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "average_test_util.h"

using namespace rotkit_test;
namespace avg = rotkit::average;

namespace {

struct InlierReference {
  std::size_t count = 0;
  double rms = 0, max = 0;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
};

// Weighted statistics over the samples kept (positive weight, not flagged).
InlierReference inlier_reference(const avg::MeanResult& r, const Samples& samples, const std::vector<double>& weights) {
  InlierReference ref;
  double weight_sum = 0, sum_sq = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (r.outlier_flags[i] || !(w > 0)) continue;
    const Eigen::Vector3d e = rotkit::rotvec_from_quat(Eigen::Quaterniond(r.rotation.conjugate() * samples[i]));
    ++ref.count;
    weight_sum += w;
    sum_sq += w * e.squaredNorm();
    ref.max = std::max(ref.max, e.norm());
    ref.scatter += w * e * e.transpose();
  }
  ref.rms = std::sqrt(sum_sq / weight_sum);
  ref.scatter /= weight_sum;
  return ref;
}

TEST(InlierStatistics, RobustMeansMatchTheStatisticsOfTheUnflaggedSamples) {
  std::mt19937_64 rng(17);
  const Eigen::Quaterniond truth = rotkit::uniform_rotation(rng);
  Samples samples;
  std::vector<double> weights;
  std::uniform_real_distribution<double> weight(0.5, 2.0);
  for (int i = 0; i < 200; ++i) {
    const bool outlier = i % 10 == 3;  // 10% gross outliers
    samples.push_back(outlier ? rotkit::uniform_rotation(rng)
                              : rotkit::perturb_gaussian(truth, 1.0 * rotkit::kRadiansPerDegree, rng));
    weights.push_back(i == 7 ? 0.0 : weight(rng));  // a zero weight is no inlier
  }
  for (const rotkit::LossKind kind :
       {rotkit::LossKind::huber, rotkit::LossKind::cauchy, rotkit::LossKind::truncated_least_squares}) {
    avg::RobustMeanOptions options;
    options.loss = rotkit::RobustLoss{kind, 4.0 * rotkit::kRadiansPerDegree};
    const avg::MeanResult r = avg::robust_mean(samples, weights, options);
    ASSERT_FALSE(r.outlier_indices.empty());
    const InlierReference ref = inlier_reference(r, samples, weights);
    EXPECT_EQ(r.inlier_count, ref.count);
    EXPECT_EQ(r.inlier_count + r.outlier_indices.size(), samples.size() - 1);  // sample 7 weighs 0
    EXPECT_NEAR(r.inlier_rms_residual_rad, ref.rms, 1e-14);
    EXPECT_NEAR(r.inlier_max_residual_rad, ref.max, 1e-14);
    EXPECT_LT((r.inlier_scatter_covariance - ref.scatter).cwiseAbs().maxCoeff(), 1e-16);
    // The all-sample RMS includes the outliers: far larger than the inliers'.
    EXPECT_GT(r.rms_residual_rad, 10 * r.inlier_rms_residual_rad);
    // The inliers' spread is the noise's: 1 degree per axis, sqrt(3) degrees RMS.
    EXPECT_NEAR(r.inlier_rms_residual_rad, std::sqrt(3.0) * rotkit::kRadiansPerDegree,
                0.2 * rotkit::kRadiansPerDegree);
  }
}

TEST(InlierStatistics, AreAbsentForNonRobustMeansAndRotationOnly) {
  std::mt19937_64 rng(18);
  Samples samples;
  for (int i = 0; i < 20; ++i) samples.push_back(rotkit::uniform_rotation(rng));
  const avg::MeanResult plain = avg::chordal_mean(samples);
  EXPECT_EQ(plain.inlier_count, 0u);
  EXPECT_TRUE(std::isnan(plain.inlier_rms_residual_rad));
  EXPECT_TRUE(std::isnan(plain.inlier_scatter_covariance(0, 0)));
  avg::RobustMeanOptions quick;
  quick.rotation_only = true;
  const avg::MeanResult r = avg::robust_mean(samples, {}, quick);
  EXPECT_EQ(r.inlier_count, 0u);
  EXPECT_TRUE(std::isnan(r.inlier_rms_residual_rad));
}

}  // namespace
