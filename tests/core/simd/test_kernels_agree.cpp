// The kernels behind core's SIMD dispatch (rotkit/core/detail/simd_dispatch.h)
// give the same results on both paths, to rounding: estimate's moment sums
// (point sets, directions, the rescaling pass for huge coordinates, with and
// without weights) and average's residual loops (Karcher steps, Weiszfeld
// sums, the statistics of every mean). The paths may differ only by FMA
// contraction, so results agree to a small multiple of the rounding of the
// sums, far below any difference a wrong lane, a skipped point or a dropped
// weight would make (those are checked by the module suites on either path).
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <functional>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/average/mean.h"
#include "rotkit/core/detail/simd_dispatch.h"
#include "rotkit/core/random.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit::test {
namespace {

using simd::Path;

// Skips unless both paths exist here (an x86-64 CPU with AVX2 + FMA and a
// GCC/Clang build): elsewhere both runs would take the scalar path.
#define ROTKIT_REQUIRE_BOTH_PATHS()                                                                       \
  do {                                                                                                    \
    if (!simd::avx2_fma_available()) GTEST_SKIP() << "no AVX2 + FMA path on this build/CPU";              \
  } while (0)

template <typename Result>
std::pair<Result, Result> on_both_paths(const std::function<Result()>& run) {
  Result scalar, vector;
  {
    simd::ScopedPath path(Path::scalar);
    EXPECT_EQ(simd::active_path(), Path::scalar);
    scalar = run();
  }
  {
    simd::ScopedPath path(Path::avx2_fma);
    EXPECT_EQ(simd::active_path(), Path::avx2_fma);
    vector = run();
  }
  return {scalar, vector};
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

// Largest entry difference over the largest entry (scale free: no norm of
// 1e200-sized data overflows). Entries that are not finite must match.
double relative_difference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double largest = 0, difference = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double x = a.data()[i], y = b.data()[i];
    if (!std::isfinite(x) || !std::isfinite(y)) {
      if (!(x == y || (std::isnan(x) && std::isnan(y)))) return std::numeric_limits<double>::infinity();
      continue;
    }
    largest = std::max({largest, std::abs(x), std::abs(y)});
    difference = std::max(difference, std::abs(x - y));
  }
  return largest > 0 ? difference / largest : 0.0;
}

struct PointData {
  Eigen::Matrix3Xd source, target;
  std::vector<double> weights;
};

// target = c R source + t + noise, N points spread over `extent`.
PointData noisy_points(int n, double extent, bool directions, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> weight(0.1, 3.0);
  const Eigen::Quaterniond r = Eigen::Quaterniond(gauss(rng), gauss(rng), gauss(rng), gauss(rng)).normalized();
  const Eigen::Vector3d t(extent * 0.3, -extent * 0.7, extent * 0.1);
  PointData d;
  d.source.resize(3, n);
  d.target.resize(3, n);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p(gauss(rng), gauss(rng), gauss(rng));
    if (directions) {
      p.normalize();
      Eigen::Vector3d q = r * p + 0.01 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      d.source.col(i) = p;
      d.target.col(i) = q.normalized();
    } else {
      d.source.col(i) = extent * p;
      d.target.col(i) = 1.7 * (r * (extent * p)) + t + 0.01 * extent * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    }
    d.weights.push_back(weight(rng));
  }
  return d;
}

// `extent`: the size of the data (the rmse may be a cancellation at rounding
// level, so it is compared in the data's units).
// A fit of the fewest points (3) amplifies the rounding of the sums in its
// residual statistics: those are compared 100x (rmse) and 1e5x (covariance,
// from those residuals) looser than the rotation, still far below what a
// wrong lane or a lost point changes (O(1)).
void expect_same_fit(const estimate::FitResult& a, const estimate::FitResult& b, double tol, double extent) {
  EXPECT_LE(angle_between(a.quaternion, b.quaternion), tol);
  EXPECT_LE(relative_difference(a.translation, b.translation), tol);
  EXPECT_NEAR(a.scale, b.scale, tol * std::abs(a.scale));
  EXPECT_LE(std::abs(a.rmse - b.rmse), 100 * tol * extent);
  EXPECT_LE(relative_difference(a.covariance, b.covariance), 1e5 * tol);
}

TEST(SimdKernels, PointSetMomentsAgreeOnBothPaths) {
  ROTKIT_REQUIRE_BOTH_PATHS();
  // Odd and even counts (the last point is read on its own), the fewest
  // points each fit takes, and a set past any unrolling; weighted and not.
  for (int n : {2, 3, 4, 7, 64, 1001}) {
    const PointData d = noisy_points(n, 10.0, false, 100u + static_cast<unsigned>(n));
    for (bool weighted : {false, true}) {
      SCOPED_TRACE(testing::Message() << "n = " << n << (weighted ? ", weighted" : ", unweighted"));
      estimate::FitOptions options;
      if (weighted) options.weights.values = d.weights;
      if (n >= 3) {
        const auto kabsch = on_both_paths<estimate::FitResult>([&] { return estimate::kabsch(d.source, d.target, options); });
        expect_same_fit(kabsch.first, kabsch.second, 1e-12, 10.0);
        const auto umeyama = on_both_paths<estimate::FitResult>([&] { return estimate::umeyama(d.source, d.target, options); });
        expect_same_fit(umeyama.first, umeyama.second, 1e-12, 10.0);
      }
      options.estimate_translation = false;
      const auto origin = on_both_paths<estimate::FitResult>([&] { return estimate::kabsch(d.source, d.target, options); });
      expect_same_fit(origin.first, origin.second, 1e-12, 10.0);
    }
  }
}

TEST(SimdKernels, RescaledMomentsAgreeOnBothPaths) {
  ROTKIT_REQUIRE_BOTH_PATHS();
  // Coordinates whose squares overflow (and ones whose squares underflow)
  // take the rescaling pass of the kernel.
  for (double extent : {1e200, 1e-200}) {
    SCOPED_TRACE(testing::Message() << "extent " << extent);
    const PointData d = noisy_points(33, extent, false, 7u);
    estimate::FitOptions options;
    options.weights.values = d.weights;
    const auto fit = on_both_paths<estimate::FitResult>([&] { return estimate::umeyama(d.source, d.target, options); });
    EXPECT_TRUE(fit.first.quaternion.coeffs().allFinite());
    expect_same_fit(fit.first, fit.second, 1e-12, extent);
  }
}

TEST(SimdKernels, DirectionMomentsAgreeOnBothPaths) {
  ROTKIT_REQUIRE_BOTH_PATHS();
  for (int n : {2, 5, 100}) {
    SCOPED_TRACE(testing::Message() << "n = " << n);
    const PointData d = noisy_points(n, 1.0, true, 300u + static_cast<unsigned>(n));
    estimate::FitOptions options;
    options.weights.values = d.weights;
    const auto fit = on_both_paths<estimate::FitResult>(
        [&] { return estimate::davenport_q_method(d.source, d.target, options); });
    expect_same_fit(fit.first, fit.second, 1e-12, 1.0);
  }
}

void expect_same_mean(const average::MeanResult& a, const average::MeanResult& b, double tol) {
  EXPECT_LE(angle_between(a.rotation, b.rotation), tol);
  ASSERT_EQ(a.residuals_rad.size(), b.residuals_rad.size());
  for (std::size_t i = 0; i < a.residuals_rad.size(); ++i) EXPECT_NEAR(a.residuals_rad[i], b.residuals_rad[i], tol);
  EXPECT_NEAR(a.rms_residual_rad, b.rms_residual_rad, tol);
  EXPECT_NEAR(a.max_residual_rad, b.max_residual_rad, tol);
  EXPECT_LE(relative_difference(a.scatter_covariance, b.scatter_covariance), 1e3 * tol);
  EXPECT_EQ(a.converged, b.converged);
}

TEST(SimdKernels, AverageResidualLoopsAgreeOnBothPaths) {
  ROTKIT_REQUIRE_BOTH_PATHS();
  std::mt19937 rng(2024);
  const Eigen::Quaterniond center = Eigen::Quaterniond(0.3, -0.5, 0.1, 0.8).normalized();
  for (std::size_t n : {std::size_t{1}, std::size_t{2}, std::size_t{9}, std::size_t{500}}) {
    average::Samples samples;
    average::Weights weights;
    std::uniform_real_distribution<double> weight(0.1, 2.0);
    for (std::size_t i = 0; i < n; ++i) {
      samples.push_back(perturb_gaussian(center, 0.2, rng));
      weights.push_back(weight(rng));
    }
    samples.push_back(center);  // one sample where the estimate may land (Weiszfeld's coincident case)
    weights.push_back(1.0);
    for (bool weighted : {false, true}) {
      SCOPED_TRACE(testing::Message() << "n = " << samples.size() << (weighted ? ", weighted" : ", unweighted"));
      const average::Weights w = weighted ? weights : average::Weights{};
      const auto karcher = on_both_paths<average::MeanResult>([&] { return average::karcher_mean(samples, w); });
      expect_same_mean(karcher.first, karcher.second, 1e-12);
      const auto l1 = on_both_paths<average::MeanResult>([&] { return average::l1_median(samples, w); });
      expect_same_mean(l1.first, l1.second, 1e-11);
      const auto chordal = on_both_paths<average::MeanResult>([&] { return average::chordal_mean(samples, w); });
      expect_same_mean(chordal.first, chordal.second, 1e-12);
    }
  }
}

}  // namespace
}  // namespace rotkit::test
