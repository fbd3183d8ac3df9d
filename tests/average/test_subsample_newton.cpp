// Large inputs: the iterative means start on a subsample and finish with
// Newton steps on every sample (MeanOptions::subsample_min_count). The answer
// must be the one of the full iteration, to the tolerance, with the same
// statistics and the same honest flags; on samples spread nearly uniformly
// both paths report "not converged, not unique".
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "average_test_util.h"
#include "rotkit/core/detail/loss_slope.h"

namespace {

using namespace rotkit_test;
namespace avg = rotkit::average;

constexpr std::size_t kN = 20000;  // above the 16384 samples where the subsample starts

Samples cluster(std::size_t n, double sigma_rad, const Eigen::Quaterniond& center, std::mt19937_64& rng) {
  Samples s;
  for (std::size_t i = 0; i < n; ++i) s.push_back(rotkit::perturb_gaussian(center, sigma_rad, rng));
  return s;
}

struct DataSet {
  std::string name;
  Samples samples;
  Weights weights;
};

std::vector<DataSet> data_sets() {
  std::mt19937_64 rng(2024);
  std::vector<DataSet> out;
  const Eigen::Quaterniond center = rotkit::uniform_rotation<double>(rng);
  out.push_back({"clustered 10 deg", cluster(kN, 10 * kRadiansPerDegree, center, rng), {}});
  out.push_back({"wide 40 deg", cluster(kN, 40 * kRadiansPerDegree, center, rng), {}});
  {
    DataSet d{"30% uniform outliers", cluster(kN * 7 / 10, 3 * kRadiansPerDegree, center, rng), {}};
    while (d.samples.size() < kN) d.samples.push_back(rotkit::uniform_rotation<double>(rng));
    out.push_back(d);
  }
  {
    // 40% of the weight in a second cluster 60 degrees away.
    DataSet d{"clustered outliers", cluster(kN * 6 / 10, 5 * kRadiansPerDegree, center, rng), {}};
    const Eigen::Quaterniond other = center * rotkit::so3::exp_quat(Eigen::Vector3d(60 * kRadiansPerDegree, 0, 0));
    const Samples far = cluster(kN - d.samples.size(), 5 * kRadiansPerDegree, other, rng);
    d.samples.insert(d.samples.end(), far.begin(), far.end());
    out.push_back(d);
  }
  {
    DataSet d{"weighted", cluster(kN, 8 * kRadiansPerDegree, center, rng), {}};
    std::uniform_real_distribution<double> w(0.0, 3.0);
    for (std::size_t i = 0; i < kN; ++i) d.weights.push_back(i % 7 == 0 ? 0.0 : w(rng));
    out.push_back(d);
  }
  {
    // Nearly uniform, with a cluster of 20% that the robust losses settle on.
    DataSet d{"uniform with a cluster", cluster(kN / 5, 2 * kRadiansPerDegree, center, rng), {}};
    while (d.samples.size() < kN) d.samples.push_back(rotkit::uniform_rotation<double>(rng));
    out.push_back(d);
  }
  return out;
}

avg::MeanOptions full_iteration(avg::MeanOptions o) {
  o.subsample_min_count = std::numeric_limits<std::size_t>::max();
  o.tolerance_rad = 1e-14;  // the reference resolved beyond the tolerance compared with
  return o;
}
avg::MeanOptions subsampled(avg::MeanOptions o) {
  o.subsample_min_count = 0;
  return o;
}

void expect_same(const MeanResult& fast, const MeanResult& ref, const std::string& what) {
  EXPECT_LE(angle(fast.rotation, ref.rotation), 1e-12) << what;
  EXPECT_EQ(fast.converged, ref.converged) << what;
  EXPECT_EQ(fast.uniqueness.unique, ref.uniqueness.unique) << what << ": " << fast.uniqueness.reason << " | "
                                                            << ref.uniqueness.reason;
  EXPECT_NEAR(fast.rms_residual_rad, ref.rms_residual_rad, 1e-12) << what;
  EXPECT_NEAR(fast.median_residual_rad, ref.median_residual_rad, 1e-11) << what;
  EXPECT_NEAR(fast.max_residual_rad, ref.max_residual_rad, 1e-12) << what;
  EXPECT_LE((fast.mean_covariance - ref.mean_covariance).norm(), 1e-9 * ref.mean_covariance.norm()) << what;
  EXPECT_LE(fast.final_gradient_norm, 1e-11) << what;
  // Fewer full passes: the subsample's updates are cheap, Newton's few.
  EXPECT_TRUE(fast.converged) << what;
}

TEST(SubsampleNewton, L1MedianEqualsTheFullyIteratedOne) {
  for (const DataSet& d : data_sets()) {
    if (d.name == "uniform with a cluster") continue;  // not unique: compared below
    const MeanResult ref = avg::l1_median(d.samples, d.weights, full_iteration({}));
    const MeanResult fast = avg::l1_median(d.samples, d.weights, subsampled({}));
    ASSERT_TRUE(ref.converged) << d.name;
    expect_same(fast, ref, "l1 " + d.name);
  }
}

TEST(SubsampleNewton, RobustMeansEqualTheFullyIteratedOnes) {
  using rotkit::LossKind;
  const LossKind kinds[] = {LossKind::huber, LossKind::soft_l1, LossKind::cauchy, LossKind::arctan,
                            LossKind::geman_mcclure, LossKind::tukey};
  int compared = 0;
  for (const DataSet& d : data_sets()) {
    for (const LossKind kind : kinds) {
      avg::RobustMeanOptions o;
      o.loss = {kind, 15 * kRadiansPerDegree};
      avg::RobustMeanOptions ref_options = o, fast_options = o;
      static_cast<avg::MeanOptions&>(ref_options) = full_iteration(o);
      static_cast<avg::MeanOptions&>(fast_options) = subsampled(o);
      const std::string what = std::string(rotkit::to_string(kind)) + " " + d.name;
      const MeanResult ref = avg::robust_mean(d.samples, d.weights, ref_options);
      const MeanResult fast = avg::robust_mean(d.samples, d.weights, fast_options);
      if (!ref.converged) continue;  // a 40 degree spread under a 15 degree redescending loss
      expect_same(fast, ref, what);
      ++compared;
      EXPECT_EQ(fast.outlier_indices, ref.outlier_indices) << what;
      EXPECT_EQ(fast.inlier_count, ref.inlier_count) << what;
      EXPECT_NEAR(fast.inlier_rms_residual_rad, ref.inlier_rms_residual_rad, 1e-12) << what;
      ASSERT_EQ(fast.robust_weights.size(), ref.robust_weights.size());
      for (std::size_t i = 0; i < kN; i += 97) EXPECT_NEAR(fast.robust_weights[i], ref.robust_weights[i], 1e-9) << what;
    }
  }
  EXPECT_GE(compared, 30);  // of 36: only a redescending loss on the 40 degree spread may not converge
}

TEST(SubsampleNewton, TukeyConvergesOnTenDegreeReadings) {
  // Tukey's biweight at a scale of about 4.7 sigma (its 95%-efficiency
  // constant): IRLS contracts slowly there; the Newton finish converges.
  std::mt19937_64 rng(5);
  const Samples s = cluster(kN, 10 * kRadiansPerDegree, rotkit::uniform_rotation<double>(rng), rng);
  avg::RobustMeanOptions o;
  o.loss = {rotkit::LossKind::tukey, 4.685 * 10 * kRadiansPerDegree};
  o.subsample_min_count = 0;
  const MeanResult r = avg::robust_mean(s, {}, o);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.iterations, 60);
  EXPECT_LE(r.final_step_rad, 1e-6);
  EXPECT_LE(r.final_gradient_norm, 1e-12);
  EXPECT_TRUE(r.uniqueness.unique) << r.uniqueness.reason;
}

TEST(SubsampleNewton, NearlyUniformReadingsAreReportedNotConvergedAndNotUnique) {
  std::mt19937_64 rng(11);
  Samples s;
  for (std::size_t i = 0; i < kN; ++i) s.push_back(rotkit::uniform_rotation<double>(rng));
  avg::RobustMeanOptions robust;
  robust.subsample_min_count = 0;
  const MeanResult results[] = {avg::karcher_mean(s, {}, subsampled({})), avg::l1_median(s, {}, subsampled({})),
                                avg::robust_mean(s, {}, robust)};
  for (const MeanResult& r : results) {
    EXPECT_FALSE(r.converged);
    EXPECT_FALSE(r.uniqueness.unique);
    EXPECT_NE(r.uniqueness.reason.find("subsample of 8192 readings"), std::string::npos) << r.uniqueness.reason;
    EXPECT_LT(r.iterations, 10);
    // The reported gradient is the data's at the returned rotation, not the subsample's.
    EXPECT_GT(r.final_gradient_norm, 0);
  }
  // The Karcher gradient over every sample: |sum e_i| / N at the returned rotation.
  const MeanResult& k = results[0];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& q : s) sum += rotkit::so3::log_quat(Eigen::Quaterniond(k.rotation.conjugate() * q));
  EXPECT_NEAR(k.final_gradient_norm, sum.norm() / kN, 1e-12);
  // Every loss: never unique there, and "converged" only at a stationary
  // point of the cost over every sample.
  for (const rotkit::LossKind kind : {rotkit::LossKind::geman_mcclure, rotkit::LossKind::tukey,
                                      rotkit::LossKind::truncated_least_squares, rotkit::LossKind::cauchy}) {
    avg::RobustMeanOptions o;
    o.subsample_min_count = 0;
    o.loss.kind = kind;
    const MeanResult r = avg::robust_mean(s, {}, o);
    EXPECT_FALSE(r.uniqueness.unique) << rotkit::to_string(kind);
    if (r.converged) {
      EXPECT_LE(r.final_gradient_norm, 1e-10) << rotkit::to_string(kind);
    }
  }
  // The full iterations say the same.
  EXPECT_FALSE(avg::karcher_mean(s, {}, full_iteration({})).converged);
  EXPECT_FALSE(avg::l1_median(s, {}, full_iteration({})).uniqueness.unique);
}

TEST(SubsampleNewton, InlineLossSlopesAreCoreLosses) {
  // loss_slope<K> (the loops' inline copy) against RobustLoss::evaluate.
  using rotkit::LossKind;
  for (const LossKind kind : rotkit::kAllLossKinds) {
    const rotkit::RobustLoss loss{kind, 0.3};
    for (double s : {0.0, 1e-300, 1e-20, 1e-4, 0.0899, 0.09, 0.0901, 0.5, 2.0, 9.8696}) {
      double rho[3];
      loss.evaluate(s, rho);
      const rotkit::detail::LossSlope d = rotkit::detail::with_loss_kind(kind, [&](auto tag) {
        return rotkit::detail::loss_slope<decltype(tag)::kind>(s, loss.scale, loss.scale * loss.scale);
      });
      EXPECT_DOUBLE_EQ(d.d1, rho[1]) << rotkit::to_string(kind) << " s=" << s;
      EXPECT_DOUBLE_EQ(d.d2, rho[2]) << rotkit::to_string(kind) << " s=" << s;
    }
  }
}

}  // namespace
