// MeanOptions::keep_residuals false (and RobustMeanOptions::keep_outlier_indices
// false): no per-sample doubles are stored, yet every statistic must be the
// same number as with them (the median exactly: it is selected from the
// samples of its histogram bin, recomputed), and residual_angles_of_rows must
// give back the residuals the call did not store.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "average_test_util.h"
#include "rotkit/average/rows.h"
#include "rotkit/core/detail/simd_dispatch.h"

namespace keep_residuals_test {

using namespace rotkit_test;
namespace avg = rotkit::average;

struct DataSet {
  std::string name;
  Samples samples;
  Weights weights;
};

std::vector<DataSet> data_sets() {
  std::mt19937_64 rng(77);
  const Eigen::Quaterniond center = rotkit::uniform_rotation<double>(rng);
  constexpr std::size_t kN = 6000;  // above the median histogram's 4096 samples
  std::vector<DataSet> out;
  DataSet clustered{"clustered", {}, {}};
  for (std::size_t i = 0; i < kN; ++i) clustered.samples.push_back(rotkit::perturb_gaussian(center, 0.2, rng));
  out.push_back(clustered);
  DataSet weighted = clustered;
  weighted.name = "weighted, some zero";
  std::uniform_real_distribution<double> w(0.0, 2.0);
  for (std::size_t i = 0; i < kN; ++i) weighted.weights.push_back(i % 5 == 0 ? 0.0 : w(rng));
  out.push_back(weighted);
  // Two clusters 100 degrees apart: the ball pass runs, with its core set of
  // the farthest samples (selected from the bins when nothing is stored).
  DataSet two{"two clusters, 100 deg", {}, {}};
  const Eigen::Quaterniond other = center * rotkit::so3::exp_quat(Eigen::Vector3d(100 * kRadiansPerDegree, 0, 0));
  for (std::size_t i = 0; i < kN; ++i) {
    two.samples.push_back(rotkit::perturb_gaussian(i % 3 == 0 ? other : center, 0.05, rng));
  }
  out.push_back(two);
  // Uniform: no mean is unique (the L1 median's majority-sample check runs).
  DataSet uniform{"uniform", {}, {}};
  for (std::size_t i = 0; i < kN; ++i) uniform.samples.push_back(rotkit::uniform_rotation<double>(rng));
  out.push_back(uniform);
  return out;
}

void expect_same_statistics(const MeanResult& kept, const MeanResult& none, const std::string& what) {
  EXPECT_EQ(kept.rotation.coeffs(), none.rotation.coeffs()) << what;
  EXPECT_EQ(kept.median_residual_rad, none.median_residual_rad) << what;
  EXPECT_EQ(kept.rms_residual_rad, none.rms_residual_rad) << what;
  EXPECT_EQ(kept.max_residual_rad, none.max_residual_rad) << what;
  EXPECT_EQ(kept.scatter_covariance, none.scatter_covariance) << what;
  EXPECT_EQ(kept.uniqueness.unique, none.uniqueness.unique) << what;
  EXPECT_EQ(kept.uniqueness.reason, none.uniqueness.reason) << what;
  EXPECT_EQ(kept.uniqueness.enclosing_radius_rad, none.uniqueness.enclosing_radius_rad) << what;
  EXPECT_EQ(kept.outlier_flags, none.outlier_flags) << what;
  EXPECT_EQ(kept.inlier_count, none.inlier_count) << what;
}

TEST(KeepResiduals, WithoutThemEveryStatisticIsTheSameNumber) {
  for (const DataSet& d : data_sets()) {
    for (const avg::MeanMethod& method : avg::mean_methods()) {
      if (method.uses_ceres) continue;
      const std::string what = d.name + ", " + method.name;
      avg::MeanMethodOptions kept;
      if (method.robust()) kept.loss.kind = method.loss;
      avg::MeanMethodOptions none = kept;
      none.keep_residuals = false;
      none.keep_outlier_indices = false;
      const MeanResult a = method.run(d.samples, d.weights, kept);
      const MeanResult b = method.run(d.samples, d.weights, none);
      ASSERT_EQ(a.residuals_rad.size(), d.samples.size()) << what;
      EXPECT_TRUE(b.residuals_rad.empty()) << what;
      EXPECT_TRUE(b.outlier_indices.empty()) << what;
      expect_same_statistics(a, b, what);
      // The median against an independent selection over the stored residuals.
      if (d.weights.empty()) {
        std::vector<double> r = a.residuals_rad;
        std::sort(r.begin(), r.end());
        const std::size_t n = r.size();
        EXPECT_EQ(b.median_residual_rad, 0.5 * (r[(n - 1) / 2] + r[n / 2])) << what;
      }
      // The indices the call did not store are the set flags.
      std::vector<std::size_t> flagged;
      for (std::size_t i = 0; i < b.outlier_flags.size(); ++i) {
        if (b.outlier_flags[i]) flagged.push_back(i);
      }
      EXPECT_EQ(flagged, a.outlier_indices) << what;
    }
  }
}

TEST(KeepResiduals, ResidualAnglesOfRowsGiveBackTheResiduals) {
  const DataSet d = data_sets()[0];
  std::vector<double> xyzw, wxyz;
  for (const Eigen::Quaterniond& q : d.samples) {
    xyzw.insert(xyzw.end(), {q.x(), q.y(), q.z(), q.w()});
    wxyz.insert(wxyz.end(), {q.w(), q.x(), q.y(), q.z()});
  }
  const MeanResult reference = avg::karcher_mean(d.samples);  // residuals kept, from a vector
  avg::MeanOptions none;
  none.keep_residuals = false;
  for (const auto& [rows_data, order] : {std::make_pair(&xyzw, rotkit::QuatOrder::xyzw),
                                         std::make_pair(&wxyz, rotkit::QuatOrder::wxyz)}) {
    const avg::QuaternionRows rows{rows_data->data(), d.samples.size(), order};
    Eigen::Quaterniond span_rotation;
    const MeanResult r = avg::mean_of_rows(
        rows, [&](avg::SampleSpan s) { return avg::karcher_mean(s, {}, none); }, &span_rotation);
    EXPECT_TRUE(r.residuals_rad.empty());
    // Given the span's rotation: bitwise the values the call's statistics
    // came from (its median is the mean of the two middle ones).
    std::vector<double> exact = avg::residual_angles_of_rows(rows, r.rotation, &span_rotation);
    std::vector<double> sorted = exact;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    EXPECT_EQ(r.median_residual_rad, 0.5 * (sorted[(n - 1) / 2] + sorted[n / 2]));
    EXPECT_EQ(*std::max_element(exact.begin(), exact.end()), r.max_residual_rad);
    // From the returned rotation alone: the residuals of a vector to rounding.
    const std::vector<double> approx = avg::residual_angles_of_rows(rows, r.rotation);
    ASSERT_EQ(approx.size(), reference.residuals_rad.size());
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_NEAR(approx[i], reference.residuals_rad[i], 1e-14) << i;
      EXPECT_NEAR(exact[i], reference.residuals_rad[i], 1e-14) << i;
    }
  }
}

// The M-estimator sums and the statistics pass's sums run 4 lanes at a time
// (AVX2 + FMA) where the CPU has it, the scalar loops otherwise: every mean,
// with and without weights, must give the same estimate, statistics and
// covariance on both paths, to rounding.
TEST(MEstimatorLanes, EveryPathGivesTheSameEstimateAndCovariance) {
  const std::vector<rotkit::simd::Path> paths = rotkit::simd::available_paths();
  if (paths.size() < 2) GTEST_SKIP() << "only the scalar path runs here";
  std::vector<DataSet> sets = data_sets();
  sets.resize(2);  // clustered, weighted with zeros
  for (const DataSet& d : sets) {
    for (const avg::MeanMethod& method : avg::mean_methods()) {
      if (method.uses_ceres) continue;
      avg::MeanMethodOptions options;
      if (method.robust()) options.loss.kind = method.loss;
      options.loss.scale = 0.15;  // about the spread: a mix of every region of the loss
      std::vector<MeanResult> results;
      for (const rotkit::simd::Path path : paths) {
        rotkit::simd::ScopedPath scoped(path);
        results.push_back(method.run(d.samples, d.weights, options));
      }
      const std::string what = d.name + ", " + method.name;
      EXPECT_LT(rotkit::geodesic_distance(results[0].rotation, results[1].rotation), 1e-12) << what;
      const double scale = results[0].mean_covariance.cwiseAbs().maxCoeff();
      EXPECT_LT((results[0].mean_covariance - results[1].mean_covariance).cwiseAbs().maxCoeff(), 1e-9 * scale) << what;
      EXPECT_EQ(results[0].converged, results[1].converged) << what;
      // The statistics pass's sums (4 lanes with AVX2) and the exact median.
      EXPECT_NEAR(results[0].rms_residual_rad, results[1].rms_residual_rad, 1e-13) << what;
      EXPECT_NEAR(results[0].median_residual_rad, results[1].median_residual_rad, 1e-13) << what;
      EXPECT_NEAR(results[0].max_residual_rad, results[1].max_residual_rad, 1e-13) << what;
      EXPECT_LT((results[0].scatter_covariance - results[1].scatter_covariance).cwiseAbs().maxCoeff(), 1e-14) << what;
      EXPECT_EQ(results[0].inlier_count, results[1].inlier_count) << what;
      EXPECT_EQ(results[0].outlier_flags, results[1].outlier_flags) << what;
      if (method.robust()) {
        EXPECT_NEAR(results[0].inlier_rms_residual_rad, results[1].inlier_rms_residual_rad, 1e-13) << what;
        EXPECT_NEAR(results[0].inlier_max_residual_rad, results[1].inlier_max_residual_rad, 1e-13) << what;
        EXPECT_LT((results[0].inlier_scatter_covariance - results[1].inlier_scatter_covariance).cwiseAbs().maxCoeff(),
                  1e-14)
            << what;
        EXPECT_GT(results[0].inlier_count, 0u) << what;
        EXPECT_LT(results[0].inlier_count, d.samples.size()) << what;  // both sides of the threshold
      }
    }
  }
}

// The median's per-sample bins live in storage a thread reuses between calls
// (PassBins): a larger call before, whose bins (uniform readings: large
// residuals) are still in that storage, must not change a smaller call's
// exact median. Checked against the weighted-median rule applied to a full
// sort of the kept residuals (an independent selection), on both paths.
TEST(KeepResiduals, ReusedBinStorageKeepsTheMedianExact) {
  std::mt19937_64 rng(91);
  Samples wide;
  for (int i = 0; i < 20000; ++i) wide.push_back(rotkit::uniform_rotation<double>(rng));
  const std::vector<DataSet> sets = data_sets();
  const DataSet& weighted = sets[1];  // zero weights at every 5th sample
  for (bool scalar : {false, true}) {
    const rotkit::simd::ScopedPath path(scalar ? rotkit::simd::Path::scalar : rotkit::simd::Path::avx2_fma);
    avg::MeanOptions none;
    none.keep_residuals = false;
    avg::chordal_mean(wide, {}, none);  // leaves its bins in the thread's storage
    const MeanResult b = avg::chordal_mean(weighted.samples, weighted.weights, none);
    const MeanResult a = avg::chordal_mean(weighted.samples, weighted.weights);
    std::vector<std::pair<double, double>> pairs;
    double total = 0;
    for (std::size_t i = 0; i < a.residuals_rad.size(); ++i) {
      if (weighted.weights[i] == 0) continue;
      pairs.emplace_back(a.residuals_rad[i], weighted.weights[i]);
      total += weighted.weights[i];
    }
    std::sort(pairs.begin(), pairs.end());
    // The smallest residual whose cumulative weight reaches half of the total
    // (no exact tie at half with these random weights).
    double cumulative = 0, median = pairs.back().first;
    for (const auto& [r, w] : pairs) {
      cumulative += w;
      if (cumulative >= 0.5 * total) {
        median = r;
        break;
      }
    }
    EXPECT_EQ(b.median_residual_rad, a.median_residual_rad) << "scalar " << scalar;
    EXPECT_NEAR(b.median_residual_rad, median, 1e-15) << "scalar " << scalar;
  }
}

}  // namespace keep_residuals_test
