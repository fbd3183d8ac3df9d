// Shared generators and matchers of the estimate tests.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "rotkit/core/core.h"
#include "rotkit/estimate/fit_result.h"
#include "rotkit/estimate/solvers.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit_test {

// GCC evaluates a constructor's arguments right to left and clang left to
// right, so Vector3d(d(rng), d(rng), d(rng)) gives each compiler other data.
// Drawn in sequence here, z then y then x (GCC's order, the data the tests
// were written and tuned with), every compiler sees the same numbers.
template <class Distribution, class Generator>
Eigen::Vector3d draw_xyz(Distribution& d, Generator& g) {
  const double z = d(g);
  const double y = d(g);
  const double x = d(g);
  return Eigen::Vector3d(x, y, z);
}
template <class Distribution, class Generator>
Eigen::Vector3d draw_xy0(Distribution& d, Generator& g) {
  const double y = d(g);
  const double x = d(g);
  return Eigen::Vector3d(x, y, 0.0);
}

/// Geodesic angle between two rotation matrices, radians.
inline double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return rotkit::geodesic_distance(a, b);
}

/// The squared distance from `p` to the nearest column of `cloud`, by brute
/// force: the independent check of a KD-tree's answer. Plain loops, because
/// the test programs are built at -O0, where an Eigen expression per query
/// would dominate the suite's time.
inline double nearest_squared_distance(const Eigen::Matrix3Xd& cloud, const Eigen::Vector3d& p) {
  const double* xyz = cloud.data();
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index j = 0; j < cloud.cols(); ++j) {
    const double dx = xyz[3 * j] - p.x(), dy = xyz[3 * j + 1] - p.y(), dz = xyz[3 * j + 2] - p.z();
    best = std::min(best, dx * dx + dy * dy + dz * dz);
  }
  return best;
}

inline Eigen::Matrix3Xd random_points(int n, double spread, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, spread);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = draw_xyz(normal, rng);
  return p;
}

inline Eigen::Matrix3Xd random_directions(int n, std::mt19937_64& rng) {
  Eigen::Matrix3Xd p = random_points(n, 1.0, rng);
  p.colwise().normalize();
  return p;
}

inline Eigen::Matrix3Xd add_noise(const Eigen::Matrix3Xd& p, double sigma, std::mt19937_64& rng) {
  return p + random_points(static_cast<int>(p.cols()), sigma, rng);
}

/// The properties every fit result must have: det = +1, quaternion canonical
/// and equal to the matrix.
inline void expect_proper(const rotkit::estimate::FitResult& r) {
  EXPECT_NEAR(r.rotation.determinant(), 1.0, 1e-12);
  EXPECT_LT((r.rotation.transpose() * r.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_GE(r.quaternion.w(), 0.0);
  EXPECT_NEAR(r.quaternion.norm(), 1.0, 1e-14);
  EXPECT_LT((r.quaternion.toRotationMatrix() - r.rotation).norm(), 1e-14);
}

/// Monte Carlo of a point fit's reported covariance: `trials` fits of
/// target = truth * source + N(0, sigma^2 I) noise per coordinate; the mean of
/// e e^T (R_hat = R_true exp(e), e = R_hat (-) R_true) and of the covariance
/// each fit reports.
struct CovarianceSample {
  Eigen::Matrix3d sample = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d reported = Eigen::Matrix3d::Zero();
};
template <typename Fit>
CovarianceSample monte_carlo_covariance(Fit&& fit, const Eigen::Matrix3Xd& source, const Eigen::Matrix3d& truth,
                                        double sigma, int trials, std::mt19937_64& rng) {
  CovarianceSample c;
  for (int k = 0; k < trials; ++k) {
    const rotkit::estimate::FitResult r = fit(source, add_noise(truth * source, sigma, rng));
    const Eigen::Vector3d e = rotkit::so3::minus(r.rotation, truth);
    c.sample += e * e.transpose();
    c.reported += r.covariance;
  }
  c.sample /= trials;
  c.reported /= trials;
  return c;
}

/// The reported covariance matches the sample one: each variance, and the
/// whole matrix in Frobenius norm, within `tolerance` relative.
inline void expect_covariance_matches(const CovarianceSample& c, double tolerance) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c.reported(i, i) / c.sample(i, i), 1.0, tolerance) << i;
  EXPECT_LT((c.reported - c.sample).norm() / c.sample.norm(), tolerance);
}

/// A solver under test, called with the common FitOptions.
using WahbaFit = std::function<rotkit::estimate::FitResult(const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&,
                                                           const rotkit::estimate::FitOptions&)>;
struct NamedWahbaFit {
  const char* name;
  WahbaFit fit;
};
using NamedFit = NamedWahbaFit;

/// The weighted solvers of the registry of one kind, through the
/// registry's own entry point (the robust ones, e.g. ceres, only when asked):
/// every solver added there is under test here too.
inline std::vector<NamedFit> registry_fits(rotkit::estimate::SolverKind kind, bool with_robust) {
  namespace est = rotkit::estimate;
  std::vector<NamedFit> out;
  for (const est::FitSolver& solver : est::fit_solvers()) {
    if (solver.kind != kind || !solver.weighted || (solver.robust && !with_robust)) continue;
    const est::SolverEntry entry = solver.fit;
    out.push_back({solver.name, [entry](const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const est::FitOptions& o) {
                     est::SolverOptions options;
                     static_cast<est::FitOptions&>(options) = o;
                     return entry(s, t, options);
                   }});
  }
  return out;
}

/// The Wahba solvers: every least-squares entry of the solver registry of
/// kind directions (q-method, QUEST, SVD, FLAE, and whatever is added there).
inline std::vector<NamedWahbaFit> wahba_solvers() {
  return registry_fits(rotkit::estimate::SolverKind::directions, false);
}

/// The closed-form point fits of the registry (kabsch, horn, umeyama, ...).
inline std::vector<NamedFit> point_solvers() { return registry_fits(rotkit::estimate::SolverKind::points, false); }

}  // namespace rotkit_test
