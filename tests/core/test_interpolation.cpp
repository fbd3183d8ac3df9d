// SLERP, NLERP, SQUAD and the cumulative cubic B-spline on SO(3).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/spline.h"

namespace rotkit::test {
namespace {

template <typename T>
class InterpolationTyped : public ::testing::Test {};
TYPED_TEST_SUITE(InterpolationTyped, ScalarTypes);

TYPED_TEST(InterpolationTyped, SlerpHasConstantRateAndExactEndpoints) {
  using T = TypeParam;
  const auto qs = random_quats<T>(600, 71);
  const double tol = static_cast<double>(eps_tol<T>(64));
  for (std::size_t n = 0; n + 1 < qs.size(); n += 2) {
    const Quaternion<T>&a = qs[n], &b = qs[n + 1];
    const double theta = angle_between(a, b);
    EXPECT_LE(angle_between(slerp(a, b, T(0)), a), tol);
    EXPECT_LE(angle_between(slerp(a, b, T(1)), b), tol);
    for (double t : {0.1, 0.25, 0.5, 0.8}) {
      const Quaternion<T> m = slerp(a, b, T(t));
      EXPECT_NEAR(m.norm(), T(1), eps_tol<T>(8));
      EXPECT_NEAR(angle_between(a, m), t * theta, tol);
      EXPECT_NEAR(angle_between(m, b), (1 - t) * theta, tol);
      // Shortest path: the antipodal b gives the same rotations.
      Quaternion<T> neg_b = b;
      neg_b.coeffs() = -neg_b.coeffs();
      EXPECT_LE(angle_between(slerp(a, neg_b, T(t)), m), tol);
      EXPECT_GE(m.w(), T(0));  // canonical output
    }
  }
}

TYPED_TEST(InterpolationTyped, SlerpKeepsPrecisionForNearlyEqualAndNearlyOppositeRotations) {
  using T = TypeParam;
  auto qs = random_quats<T>(50, 72);
  qs[0] = Quaternion<T>::Identity();
  std::mt19937_64 rng(73);
  for (std::size_t n = 0; n < qs.size(); ++n) {
    const Quaternion<T>& a = qs[n];
    const Vector3<T> axis = random_unit_vector<T>(rng);
    for (double angle : {1e-9, 1e-6, pi<double>() - 1e-4, pi<double>() - 1e-7}) {
      // Closer to pi than T's rounding of the product a^-1 b (float at pi - 1e-7),
      // which way is shorter is itself rounding: either midpoint is right, and
      // which one a build returns depends on its code generation.
      if (pi<double>() - angle < static_cast<double>(eps_tol<T>(4))) continue;
      const T ang = T(angle);
      const Quaternion<T> b = a * so3::exp_quat(Vector3<T>(axis * ang));
      const Quaternion<T> mid = slerp(a, b, T(0.5));
      const Quaternion<T> expected = a * so3::exp_quat(Vector3<T>(axis * T(0.5 * static_cast<double>(ang))));
      // From the identity the precision is relative to the angle (no rounding
      // in placing a and b); elsewhere a and b themselves carry T's rounding.
      const double tol = static_cast<double>(eps_tol<T>(64)) * (n == 0 && angle < 1 ? angle : 1.0);
      EXPECT_LE(angle_between(mid, expected), tol) << "angle " << angle << " sample " << n;
    }
  }
}

TYPED_TEST(InterpolationTyped, NlerpFollowsTheSlerpPathAtANonConstantRate) {
  using T = TypeParam;
  const auto qs = random_quats<T>(400, 74);
  const double tol = static_cast<double>(eps_tol<T>(64));
  int rate_differs = 0;
  for (std::size_t n = 0; n + 1 < qs.size(); n += 2) {
    const Quaternion<T>&a = qs[n], &b = qs[n + 1];
    const double theta = angle_between(a, b);
    EXPECT_LE(angle_between(nlerp(a, b, T(0)), a), tol);
    EXPECT_LE(angle_between(nlerp(a, b, T(1)), b), tol);
    EXPECT_LE(angle_between(nlerp(a, b, T(0.5)), slerp(a, b, T(0.5))), tol);  // same midpoint
    Quaternion<T> neg_b = b;
    neg_b.coeffs() = -neg_b.coeffs();
    double previous = 0;
    for (double t : {0.1, 0.3, 0.7, 0.9}) {
      const Quaternion<T> m = nlerp(a, b, T(t));
      EXPECT_NEAR(m.norm(), T(1), eps_tol<T>(8));
      EXPECT_LE(angle_between(nlerp(a, neg_b, T(t)), m), tol);  // shortest path
      // On the geodesic from a to b: d(a, m) + d(m, b) = d(a, b).
      const double da = angle_between(a, m);
      EXPECT_NEAR(da + angle_between(m, b), theta, 4 * tol);
      EXPECT_GT(da, previous);
      previous = da;
      if (std::abs(da - t * theta) > 1e-4 && theta > 0.5) ++rate_differs;
    }
  }
  EXPECT_GT(rate_differs, 100);  // not constant rate (it is slerp's path, not slerp)
}

TYPED_TEST(InterpolationTyped, SquadInterpolatesTheKeyframes) {
  using T = TypeParam;
  const auto qs = random_quats<T>(40, 75);
  const double tol = static_cast<double>(eps_tol<T>(128));
  for (std::size_t n = 0; n + 3 < qs.size(); n += 4) {
    // Keyframes aligned into one hemisphere chain (squad's precondition).
    std::vector<Quaternion<T>> k(qs.begin() + n, qs.begin() + n + 4);
    for (int j = 1; j < 4; ++j)
      if (k[j].coeffs().dot(k[j - 1].coeffs()) < T(0)) k[j].coeffs() = -k[j].coeffs();
    const Quaternion<T> s1 = squad_control_point(k[0], k[1], k[2]);
    const Quaternion<T> s2 = squad_control_point(k[1], k[2], k[3]);
    EXPECT_LE(angle_between(squad(k[1], k[2], s1, s2, T(0)), k[1]), tol);
    EXPECT_LE(angle_between(squad(k[1], k[2], s1, s2, T(1)), k[2]), tol);
    EXPECT_NEAR(squad(k[1], k[2], s1, s2, T(0.4)).norm(), T(1), eps_tol<T>(16));
  }
}

// Body angular velocity d/ds of a curve at s0 from one side, second order:
// f(h) = log(q(s0)^-1 q(s0 + h)),  w ~ (4 f(h) - f(2h)) / (2h).
template <typename F>
Eigen::Vector3d one_sided_velocity(const F& q_of_s, double s0, double h) {
  const Eigen::Quaterniond q0 = q_of_s(s0);
  auto f = [&](double step) { return so3::log_quat(Eigen::Quaterniond(q0.conjugate() * q_of_s(s0 + step))); };
  return (4 * f(h) - f(2 * h)) / (2 * h);
}

TEST(Squad, IsC1AtKeyframes) {
  const auto qs = random_quats<double>(60, 76);
  for (std::size_t n = 0; n + 2 < qs.size(); n += 3) {
    // Three keyframes about 0.6 rad apart, four with the ends.
    std::vector<Eigen::Quaterniond> k = {qs[n]};
    std::mt19937_64 rng(77 + n);
    for (int j = 0; j < 3; ++j) k.push_back(k.back() * so3::exp_quat(Eigen::Vector3d(0.6 * random_unit_vector<double>(rng))));
    const Eigen::Quaterniond s1 = squad_control_point(k[0], k[1], k[2]);
    const Eigen::Quaterniond s2 = squad_control_point(k[1], k[2], k[3]);
    const Eigen::Quaterniond s0 = k[0];  // the end segment's own control point is not under test
    // Segment A = (k0, k1), segment B = (k1, k2), unit parameter each: the
    // velocity leaving k1 on A's side equals the one entering B.
    auto seg_a = [&](double s) { return squad(k[0], k[1], s0, s1, s); };
    auto seg_b = [&](double s) { return squad(k[1], k[2], s1, s2, s); };
    const double h = 1e-4;
    const Eigen::Vector3d w_left = one_sided_velocity(seg_a, 1.0, -h);  // h < 0: from the left
    const Eigen::Vector3d w_right = one_sided_velocity(seg_b, 0.0, h);
    EXPECT_LE((w_left - w_right).norm(), 1e-6 * (1 + w_right.norm()))
        << "left " << w_left.transpose() << " right " << w_right.transpose();
    // Without SQUAD's control points (plain piecewise slerp) the velocity jumps:
    // the test can tell.
    auto slerp_a = [&](double s) { return slerp(k[0], k[1], s); };
    auto slerp_b = [&](double s) { return slerp(k[1], k[2], s); };
    EXPECT_GT((one_sided_velocity(slerp_a, 1.0, -h) - one_sided_velocity(slerp_b, 0.0, h)).norm(), 1e-2);
  }
}

// ---- cubic B-spline ----

template <typename T>
class SplineTyped : public ::testing::Test {};
TYPED_TEST_SUITE(SplineTyped, ScalarTypes);

TYPED_TEST(SplineTyped, PassesThroughEveryKeyframe) {
  using T = TypeParam;
  std::mt19937_64 rng(81);
  std::uniform_real_distribution<double> dt(0.3, 2.0);
  for (int trial = 0; trial < 6; ++trial) {
    const int n = 2 + 3 * trial;
    std::vector<T> times = {T(0.5)};
    std::vector<Quaternion<T>> keys = {random_quats<T>(1, 82 + trial)[0]};
    for (int k = 1; k < n; ++k) {
      times.push_back(times.back() + T(trial % 2 == 0 ? 1.0 : dt(rng)));  // uniform and non-uniform
      keys.push_back(keys.back() * so3::exp_quat(Vector3<T>(T(1.2) * random_unit_vector<T>(rng))));
    }
    typename CubicBSplineSO3<T>::FitOptions options;
    typename CubicBSplineSO3<T>::FitReport report;
    const auto spline = CubicBSplineSO3<T>::fit_through(times, keys, options, &report);
    EXPECT_TRUE(report.converged) << "n = " << n << ", error " << report.max_error_rad;
    for (int k = 0; k < n; ++k) {
      EXPECT_LE(angle_between(spline.value(times[k]), keys[k]), static_cast<double>(eps_tol<T>(256)))
          << "keyframe " << k << " of " << n;
    }
    // Clamped outside the time range.
    EXPECT_LE(angle_between(spline.value(times.front() - T(5)), keys.front()), static_cast<double>(eps_tol<T>(256)));
    EXPECT_LE(angle_between(spline.value(times.back() + T(5)), keys.back()), static_cast<double>(eps_tol<T>(256)));
  }
}

TEST(Spline, AngularVelocityMatchesFiniteDifferencesOfTheValue) {
  std::mt19937_64 rng(83);
  std::vector<double> times = {0.0};
  std::vector<Eigen::Quaterniond> keys = {random_quats<double>(1, 84)[0]};
  std::uniform_real_distribution<double> dt(0.5, 1.5);
  for (int k = 1; k < 7; ++k) {
    times.push_back(times.back() + dt(rng));
    keys.push_back(keys.back() * so3::exp_quat(Eigen::Vector3d(1.0 * random_unit_vector<double>(rng))));
  }
  const auto spline = CubicBSplineSO3<double>::fit_through(times, keys, {});
  const double h = 1e-5;
  for (double t = times.front() + 0.013; t < times.back() - 0.01; t += 0.0917) {
    // Body frame: R(t)^T dR/dt = hat(w); central difference of log(R(t-h)^T R(t+h)).
    const Eigen::Vector3d fd =
        so3::log_quat(Eigen::Quaterniond(spline.value(t - h).conjugate() * spline.value(t + h))) / (2 * h);
    const Eigen::Vector3d w = spline.angular_velocity(t);
    EXPECT_LE((w - fd).norm(), 1e-7 * (1 + w.norm())) << "t = " << t;
    const Eigen::Vector3d world = spline.angular_velocity_world(t);
    EXPECT_LE((world - spline.value(t) * w).norm(), 1e-12 * (1 + w.norm()));
  }
}

TEST(Spline, UniformTimesGiveContinuousAngularVelocityAtKnots) {
  std::mt19937_64 rng(85);
  std::vector<double> times;
  std::vector<Eigen::Quaterniond> keys = {random_quats<double>(1, 86)[0]};
  for (int k = 0; k < 6; ++k) times.push_back(0.25 * k);
  for (int k = 1; k < 6; ++k)
    keys.push_back(keys.back() * so3::exp_quat(Eigen::Vector3d(0.8 * random_unit_vector<double>(rng))));
  const auto spline = CubicBSplineSO3<double>::fit_through(times, keys, {});
  for (int k = 1; k + 1 < 6; ++k) {
    const Eigen::Vector3d before = spline.angular_velocity(times[k] - 1e-9);
    const Eigen::Vector3d after = spline.angular_velocity(times[k] + 1e-9);
    EXPECT_LE((before - after).norm(), 1e-6 * (1 + after.norm())) << "knot " << k;
  }
}

// Beyond the fit's reach (steps near pi between keyframes) the report says
// so, and its max_error_rad is the mismatch of the spline actually returned.
TEST(Spline, LargeStepsAreReportedWithTheMismatchOfTheReturnedSpline) {
  std::mt19937_64 rng(87);
  int failures = 0;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> times;
    std::vector<Eigen::Quaterniond> keys = {random_quats<double>(1, 88 + trial)[0]};
    for (int k = 0; k < 8; ++k) times.push_back(0.5 * k);
    for (int k = 1; k < 8; ++k)
      keys.push_back(keys.back() * so3::exp_quat(Eigen::Vector3d(2.6 * random_unit_vector<double>(rng))));
    CubicBSplineSO3<double>::FitReport report;
    const auto spline = CubicBSplineSO3<double>::fit_through(times, keys, {}, &report);
    double worst = 0;
    for (int k = 0; k < 8; ++k) worst = std::max(worst, angle_between(spline.value(times[k]), keys[k]));
    EXPECT_NEAR(worst, report.max_error_rad, 1e-12 + 1e-9 * worst) << "trial " << trial;
    EXPECT_EQ(report.converged, report.max_error_rad <= CubicBSplineSO3<double>::FitOptions().tolerance_rad);
    EXPECT_LE(report.iterations, CubicBSplineSO3<double>::FitOptions().max_iterations);
    failures += report.converged ? 0 : 1;
  }
  EXPECT_GT(failures, 0) << "2.6 rad steps were expected to exceed the fit's reach";
}

TYPED_TEST(SplineTyped, SingleKeyframeIsConstant) {
  using T = TypeParam;
  const Quaternion<T> q = random_quats<T>(1, 87)[0];
  const auto spline = CubicBSplineSO3<T>::fit_through({T(2)}, {q}, {});
  for (double t : {-1.0, 2.0, 3.5}) {
    EXPECT_LE(angle_between(spline.value(T(t)), q), static_cast<double>(eps_tol<T>(8)));
    EXPECT_EQ(spline.angular_velocity(T(t)), Vector3<T>(Vector3<T>::Zero()));
  }
}

TYPED_TEST(SplineTyped, RejectsBadKeyframes) {
  using T = TypeParam;
  const Quaternion<T> q = Quaternion<T>::Identity();
  using Spline = CubicBSplineSO3<T>;
  EXPECT_THROW(Spline::fit_through({}, {}, {}), InvalidInput);
  EXPECT_THROW(Spline::fit_through({T(0), T(1)}, {q}, {}), InvalidInput);
  EXPECT_THROW(Spline::fit_through({T(0), T(1), T(1)}, {q, q, q}, {}), InvalidInput);
  EXPECT_THROW(Spline::fit_through({T(0), T(2), T(1)}, {q, q, q}, {}), InvalidInput);
  try {
    Spline::fit_through({T(0), T(1), T(1)}, {q, q, q}, {});
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("keyframe 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rotkit::test
