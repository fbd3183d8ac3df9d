// Robust means: IRLS and Ceres agree; outliers are flagged; the L1 median's
// breakdown under gross outliers; the SO(3) manifold the Ceres solver uses.
#include <gtest/gtest.h>

#include <ceres/manifold_test_utils.h>

#include <cmath>
#include <random>

#include "average_test_util.h"
#include "rotkit/core/ceres_manifold.h"

using namespace rotkit_test;
namespace avg = rotkit::average;

namespace {

// inliers: noise sigma around truth; outliers: uniform random rotations.
struct Contaminated {
  Eigen::Quaterniond truth;
  Samples samples;
  std::vector<bool> is_outlier;
};

Contaminated contaminated(int inliers, int outliers, double sigma, std::mt19937_64& rng) {
  Contaminated c;
  c.truth = rotkit::uniform_rotation(rng);
  for (int i = 0; i < inliers + outliers; ++i) {
    const bool out = i % (inliers + outliers) >= inliers;
    c.samples.push_back(out ? rotkit::uniform_rotation(rng) : rotkit::perturb_gaussian(c.truth, sigma, rng));
    c.is_outlier.push_back(out);
  }
  std::vector<std::size_t> order(c.samples.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  Contaminated shuffled{c.truth, {}, {}};
  for (std::size_t i : order) {
    shuffled.samples.push_back(c.samples[i]);
    shuffled.is_outlier.push_back(c.is_outlier[i]);
  }
  return shuffled;
}

TEST(Robust, IrlsAndCeresAgree) {
  std::mt19937_64 rng(31);
  for (rotkit::LossKind loss : rotkit::kAllLossKinds) {
    if (loss == rotkit::LossKind::none) continue;
    for (int trial = 0; trial < 4; ++trial) {
      const Contaminated c = contaminated(40, 10 + 5 * trial, 3 * kRadiansPerDegree, rng);
      Weights w;
      for (std::size_t i = 0; i < c.samples.size(); ++i) w.push_back(std::uniform_real_distribution<double>(0.5, 2)(rng));
      avg::RobustMeanOptions o;
      o.loss = {loss, 15 * kRadiansPerDegree};  // 5 sigma: no inlier beyond the tls threshold
      const MeanResult irls = avg::robust_mean(c.samples, w, o);
      const MeanResult ceres = avg::robust_mean_ceres(c.samples, w, o);
      EXPECT_TRUE(irls.converged) << rotkit::to_string(loss);
      EXPECT_LT(angle(irls.rotation, ceres.rotation), 1e-9) << rotkit::to_string(loss) << " trial " << trial;
      EXPECT_LT(irls.final_gradient_norm, 1e-11) << rotkit::to_string(loss);
      EXPECT_LT(ceres.final_gradient_norm, 1e-9) << rotkit::to_string(loss);
      EXPECT_EQ(irls.outlier_indices, ceres.outlier_indices) << rotkit::to_string(loss);
      // Every gross outlier is flagged and no inlier is (3 sigma noise << 30 deg).
      for (std::size_t i = 0; i < c.samples.size(); ++i) {
        if (c.is_outlier[i] && angle(c.samples[i], c.truth) > 45 * kRadiansPerDegree) {
          EXPECT_TRUE(irls.outlier_flags[i]) << rotkit::to_string(loss) << " sample " << i;
        }
        if (!c.is_outlier[i]) {
          EXPECT_FALSE(irls.outlier_flags[i]) << rotkit::to_string(loss) << " sample " << i;
        }
      }
      // Close to the truth: the outliers barely move it. (soft_l1 weighs even
      // the inliers down, by 1/sqrt(1 + r^2/c^2), so each outlier's pull of
      // about c meets a softer restoring force than under Huber: a larger bias.)
      const double bound = loss == rotkit::LossKind::soft_l1 ? 4 * kRadiansPerDegree : 3 * kRadiansPerDegree;
      EXPECT_LT(angle(irls.rotation, c.truth), bound) << rotkit::to_string(loss);
      EXPECT_TRUE(irls.uniqueness.unique) << irls.uniqueness.reason;
    }
  }
}

TEST(Robust, WithoutOutliersSmallNoiseMatchesKarcher) {
  // All residuals far below the scale: every loss is r^2/2 there (tls exactly).
  std::mt19937_64 rng(32);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 50, 0.5 * kRadiansPerDegree, rng);
  const MeanResult k = avg::karcher_mean(s);
  avg::RobustMeanOptions o;
  o.loss = {rotkit::LossKind::truncated_least_squares, 30 * kRadiansPerDegree};
  EXPECT_LT(angle(avg::robust_mean(s, {}, o).rotation, k.rotation), 1e-11);
  o.loss.kind = rotkit::LossKind::huber;
  EXPECT_LT(angle(avg::robust_mean(s, {}, o).rotation, k.rotation), 1e-11);
  EXPECT_TRUE(avg::robust_mean(s, {}, o).outlier_indices.empty());
}

TEST(Robust, L1MedianBreakdownWithFortyPercentGrossOutliers) {
  std::mt19937_64 rng(33);
  const double sigma = 2 * kRadiansPerDegree;
  for (int trial = 0; trial < 20; ++trial) {
    const Contaminated c = contaminated(60, 40, sigma, rng);
    const MeanResult l1 = avg::l1_median(c.samples);
    EXPECT_LT(angle(l1.rotation, c.truth), 2 * sigma) << "trial " << trial;
    // The L2 means do not resist: the same data moves them much farther.
    EXPECT_GT(angle(avg::karcher_mean(c.samples).rotation, c.truth), angle(l1.rotation, c.truth)) << trial;
  }
}

// Outliers clustered on one side (the hard case for the L1 median's bias).
TEST(Robust, L1MedianStaysNearTheTruthWithClusteredOutliers) {
  std::mt19937_64 rng(34);
  const double sigma = 1 * kRadiansPerDegree;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Quaterniond truth = rotkit::uniform_rotation(rng);
    Samples s = noisy_samples(truth, 60, sigma, rng);
    const Eigen::Quaterniond wrong = truth * rotkit::quat_from_rotvec(Eigen::Vector3d(2.0, 0.5, 0.0));
    const Samples bad = noisy_samples(wrong, 40, 5 * kRadiansPerDegree, rng);
    s.insert(s.end(), bad.begin(), bad.end());
    EXPECT_LT(angle(avg::l1_median(s).rotation, truth), 2 * sigma) << trial;
    avg::RobustMeanOptions o;
    o.loss = {rotkit::LossKind::truncated_least_squares, 5 * sigma};
    const MeanResult tls = avg::robust_mean(s, {}, o);
    EXPECT_LT(angle(tls.rotation, truth), sigma) << trial;
    EXPECT_EQ(tls.outlier_indices.size(), 40u) << trial;
  }
}

TEST(Robust, SO3ManifoldInvariants) {
  std::mt19937_64 rng(35);
  using namespace ceres;  // the invariant macro names ceres' matchers unqualified
  const rotkit::SO3Manifold manifold;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Quaterniond q = rotkit::uniform_rotation(rng), p = rotkit::uniform_rotation(rng);
    const Vector delta = rotkit::gaussian_tangent(0.5, rng);
    const Vector x = q.coeffs(), y = p.coeffs();
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-10);
  }
}

}  // namespace
