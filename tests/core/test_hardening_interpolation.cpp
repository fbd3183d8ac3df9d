// Root cause 4 of the hardening issue: keyframe times of +-1e308 made the
// time fraction (t - t0) / (t1 - t0) inf / inf = NaN (and the evenly spaced
// sample times inf). The references here are long double computations: x87
// long double has a 15-bit exponent, so t1 - t0 never overflows in it.
// Also SLERP / NLERP / SQUAD with huge parameters and antipodal inputs.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <vector>

#include "core_test_util.h"
#include "float128_reference.h"
#include "rotkit/core/error.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/spline.h"

namespace rotkit::test {
namespace {

static_assert(std::numeric_limits<long double>::max_exponent > 1024, "the reference needs a wider exponent");

double ref_fraction(double t, double t0, double t1) {
  const long double u = (static_cast<long double>(t) - t0) / (static_cast<long double>(t1) - t0);
  return static_cast<double>(std::min<long double>(1, std::max<long double>(0, u)));
}

TEST(HardeningInterpolation, TimeFractionIsOverflowFreeForEveryFiniteTime) {
  const std::vector<std::pair<double, double>> spans = {
      {-1e308, 1e308}, {-DBL_MAX, DBL_MAX}, {-DBL_MAX, 0}, {0, DBL_MAX}, {1e307, DBL_MAX},
      {-1, 1}, {0, std::numeric_limits<double>::denorm_min()}, {-1e-300, 1e-300}, {1e300, 1.5e300}};
  for (const auto& [t0, t1] : spans) {
    for (double f : {-0.5, 0.0, 1e-10, 0.25, 0.5, 0.75, 0.999, 1.0, 1.5}) {
      // t from the long double lerp (inside and outside the span).
      const double t = static_cast<double>(t0 + (static_cast<long double>(t1) - t0) * f);
      if (!std::isfinite(t)) continue;
      SCOPED_TRACE(::testing::Message() << "t0 " << t0 << " t1 " << t1 << " t " << t);
      const double u = time_fraction(t, t0, t1);
      ASSERT_TRUE(std::isfinite(u));
      EXPECT_GE(u, 0.0);
      EXPECT_LE(u, 1.0);
      EXPECT_NEAR(u, ref_fraction(t, t0, t1), 4e-16);
    }
    EXPECT_EQ(time_fraction(t0, t0, t1), 0.0);
    EXPECT_EQ(time_fraction(t1, t0, t1), 1.0);
  }
  EXPECT_EQ(time_fraction(0.0, -1e308, 1e308), 0.5);  // the hostile example: was NaN
  EXPECT_THROW(time_fraction(std::numeric_limits<double>::quiet_NaN(), 0.0, 1.0), InvalidInput);
}

TEST(HardeningInterpolation, EvenlySpacedTimesAreFiniteAndExactAtTheEnds) {
  for (const auto& [t0, t1] : std::vector<std::pair<double, double>>{{-1e308, 1e308}, {-DBL_MAX, DBL_MAX}, {0, 1}, {-3, 1e300}}) {
    const long long n = 7;
    double previous = -std::numeric_limits<double>::infinity();
    for (long long k = 0; k < n; ++k) {
      const double t = evenly_spaced_time(t0, t1, k, n);
      ASSERT_TRUE(std::isfinite(t)) << k;
      const long double ref = t0 + (static_cast<long double>(t1) - t0) * k / (n - 1);
      EXPECT_NEAR(static_cast<long double>(t), ref, std::fabs(ref) * 1e-15L + std::fabs(static_cast<long double>(t1) - t0) * 1e-16L);
      EXPECT_GT(t, previous);
      previous = t;
    }
    EXPECT_EQ(evenly_spaced_time(t0, t1, 0, n), t0);
    EXPECT_EQ(evenly_spaced_time(t0, t1, n - 1, n), t1);
  }
}

TEST(HardeningInterpolation, KeyframeTimesAreChecked) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NO_THROW(check_keyframe_times(std::vector<double>{-DBL_MAX, 0, DBL_MAX}, "test"));
  for (const std::vector<double>& bad : std::vector<std::vector<double>>{
           {0, inf}, {-inf, 0}, {0, nan, 2}, {0, 1, 1}, {0, 2, 1}, {1e308, -1e308}}) {
    EXPECT_THROW(check_keyframe_times(bad, "test"), InvalidInput);
    const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    EXPECT_THROW(CubicBSplineSO3<double>::fit_through(bad, std::vector<Eigen::Quaterniond>(bad.size(), q), {}),
                 InvalidInput);
  }
  // A zero or non-finite keyframe is no rotation.
  EXPECT_THROW(CubicBSplineSO3<double>::fit_through({0.0, 1.0}, {Eigen::Quaterniond::Identity(), Eigen::Quaterniond(0, 0, 0, 0)}, {}),
               InvalidInput);
  // Segments: every time finds the segment holding it.
  const std::vector<double> times = {-1e308, -1, 0, 1e-300, 1e308};
  for (double t : {-DBL_MAX, -1e308, -5e307, -1.0, -0.5, 0.0, 5e-301, 1e-300, 1.0, 1e308, DBL_MAX}) {
    const KeyframeSegment<double> seg = locate_keyframe_segment(times, t);
    ASSERT_LT(seg.index + 1, times.size());
    if (t >= times.front() && t <= times.back()) {
      EXPECT_LE(times[seg.index], t);
      EXPECT_GE(times[seg.index + 1], t);
    }
    EXPECT_NEAR(seg.fraction, ref_fraction(t, times[seg.index], times[seg.index + 1]), 4e-16) << t;
  }
}

TEST(HardeningInterpolation, SplineThroughKeyframesAtHugeTimes) {
  // The same keyframes at times (-1, 0, 1) * c for c = 1 and c = 1e308: the
  // rotations at t c agree, the angular velocities scale as 1 / c (dR/dt).
  std::mt19937_64 rng(1001);
  std::vector<Eigen::Quaterniond> keys = {Eigen::Quaterniond::Identity()};
  for (int k = 0; k < 2; ++k) keys.push_back(keys.back() * so3::exp_quat(Eigen::Vector3d(0.3, -0.2, 0.4)));
  const auto unit = CubicBSplineSO3<double>::fit_through({-1.0, 0.0, 1.0}, keys, {});
  for (double c : {1e308, DBL_MAX, 1e-300}) {
    SCOPED_TRACE(c);
    CubicBSplineSO3<double>::FitReport report;
    const auto spline = CubicBSplineSO3<double>::fit_through({-c, 0.0, c}, keys, {}, &report);
    EXPECT_TRUE(report.converged);
    for (double s : {-1.0, -0.7, -0.25, 0.0, 0.3, 0.9, 1.0}) {
      const Eigen::Quaterniond q = spline.value(s * c);
      ASSERT_TRUE(q.coeffs().allFinite()) << s;
      EXPECT_LE(angle_between(q, unit.value(s)), 1e-14) << s;
      const Eigen::Vector3d w = spline.angular_velocity(s * c);
      ASSERT_TRUE(w.allFinite()) << s;
      const Eigen::Vector3d w_ref = unit.angular_velocity(s);
      // w * c rather than w_ref / c: the latter is subnormal for c = DBL_MAX.
      EXPECT_LE((w * c - w_ref).norm(), 1e-12 * (1 + w_ref.norm())) << s;
    }
    // Outside the keyframe range: clamped to the first / last keyframe.
    EXPECT_LE(angle_between(spline.value(-DBL_MAX), spline.value(-c)), 1e-15);
    EXPECT_LE(angle_between(spline.value(DBL_MAX), spline.value(c)), 1e-15);
  }
  EXPECT_THROW(unit.value(std::numeric_limits<double>::quiet_NaN()), InvalidInput);
}

TEST(HardeningInterpolation, SplineWithSubnormalTimeStepsNeverGivesNaN) {
  const double d = std::numeric_limits<double>::denorm_min();
  std::vector<Eigen::Quaterniond> keys = {Eigen::Quaterniond::Identity(), so3::exp_quat(Eigen::Vector3d(0, 0, 0.5)),
                                          so3::exp_quat(Eigen::Vector3d(0, 0, 1.0))};
  const auto spline = CubicBSplineSO3<double>::fit_through({0.0, d, 2 * d}, keys, {});
  for (double t : {0.0, d, 2 * d}) {
    EXPECT_TRUE(spline.value(t).coeffs().allFinite());
    const Eigen::Vector3d w = spline.angular_velocity(t);
    EXPECT_FALSE(w.hasNaN()) << w.transpose();  // the velocity itself overflows: inf is honest, NaN is not
  }
}

/// slerp reference in quad: q0 exp(t log(q0^-1 q1')), shortest path.
QQuat ref_slerp(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double t) {
  const QQuat a = to_q(q0), b = to_q(q1);
  QQuat d = qmul(qconj(a), b);
  if (d.w < 0) d = {-d.w, -d.x, -d.y, -d.z};
  const Q s = sqrtq(d.x * d.x + d.y * d.y + d.z * d.z);
  if (s == 0) return a;
  const Q half = atan2q(s, d.w) * Q(t);
  const Q k = sinq(half) / s;
  return qmul(a, {cosq(half), k * d.x, k * d.y, k * d.z});
}

TEST(HardeningInterpolation, SlerpExtrapolatesSmallRelativeRotationsCorrectly) {
  // A relative rotation below the small-angle threshold with a large t: the
  // step angle t * a is not small. Before, its Taylor series was used anyway
  // (wrong rotation for t a ~ 1, NaN for t^2 overflowing).
  const auto starts = random_quats<double>(8, 1002);
  for (const auto& q0 : starts) {
    for (double angle : {1e-5, 1e-7, 1e-9}) {
      const Eigen::Quaterniond q1 = q0 * so3::exp_quat(Eigen::Vector3d(angle, -angle / 2, angle / 3));
      for (double t : {1e3, 1e5, 3e6, -2e6, 1e8}) {
        SCOPED_TRACE(::testing::Message() << "angle " << angle << " t " << t);
        const Eigen::Quaterniond q = slerp(q0, q1, t);
        ASSERT_TRUE(q.coeffs().allFinite());
        // The relative rotation q0^-1 q1 is known to eps absolute (its
        // product rounds), and t multiplies that error: bound 4 |t| eps.
        EXPECT_LE(static_cast<double>(quat_angle(to_q(q), ref_slerp(q0, q1, t))), 1e-15 + 4 * std::abs(t) * 2.2e-16);
      }
      for (double t : {1e300, -1e300, DBL_MAX, -DBL_MAX}) {
        const Eigen::Quaterniond q = slerp(q0, q1, t);
        ASSERT_TRUE(q.coeffs().allFinite()) << t << " " << q.coeffs().transpose();
        EXPECT_NEAR(q.norm(), 1.0, 1e-15) << t;
      }
    }
    // Equal and antipodal inputs: q0 for every t.
    Eigen::Quaterniond neg = q0;
    neg.coeffs() = -neg.coeffs();
    for (double t : {0.5, 1e300, DBL_MAX, -DBL_MAX}) {
      EXPECT_LE(angle_between(slerp(q0, q0, t), q0), 1e-15) << t;
      EXPECT_LE(angle_between(slerp(q0, neg, t), q0), 1e-15) << t;
    }
    // A large relative rotation with t near DBL_MAX (t a overflowed): unit.
    const Eigen::Quaterniond far = q0 * so3::exp_quat(Eigen::Vector3d(2.5, 0, 0));
    for (double t : {DBL_MAX, -DBL_MAX}) {
      const Eigen::Quaterniond q = slerp(q0, far, t);
      ASSERT_TRUE(q.coeffs().allFinite());
      EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    }
  }
}

TEST(HardeningInterpolation, NlerpWithHugeParameters) {
  // Reference in long double, where (1 - t) q0 + t q1 cannot overflow.
  const auto qs = random_quats<double>(16, 1003);
  for (std::size_t n = 0; n + 1 < qs.size(); n += 2) {
    const Eigen::Quaterniond &q0 = qs[n], &q1 = qs[n + 1];
    const long double sign = q0.coeffs().dot(q1.coeffs()) < 0 ? -1 : 1;
    for (double t : {0.3, 2.0, -5.0, 1e100, -1e300, DBL_MAX, -DBL_MAX}) {
      long double c[4], norm = 0;
      for (int i = 0; i < 4; ++i) {
        c[i] = (1 - static_cast<long double>(t)) * q0.coeffs()[i] + sign * t * q1.coeffs()[i];
        norm += c[i] * c[i];
      }
      norm = std::sqrt(norm);
      const Eigen::Quaterniond ref(static_cast<double>(c[3] / norm), static_cast<double>(c[0] / norm),
                                   static_cast<double>(c[1] / norm), static_cast<double>(c[2] / norm));
      const Eigen::Quaterniond q = nlerp(q0, q1, t);
      ASSERT_TRUE(q.coeffs().allFinite()) << t;
      EXPECT_TRUE(QuatNearEitherSign(q, ref, 1e-15)) << t;
    }
  }
}

TEST(HardeningInterpolation, SquadClampsItsParameterAndRejectsNaN) {
  const auto qs = random_quats<double>(4, 1004);
  for (double t : {1e308, DBL_MAX, 1.5}) {
    EXPECT_LE(angle_between(squad(qs[0], qs[1], qs[2], qs[3], t), squad(qs[0], qs[1], qs[2], qs[3], 1.0)), 1e-15);
    EXPECT_LE(angle_between(squad(qs[0], qs[1], qs[2], qs[3], -t), squad(qs[0], qs[1], qs[2], qs[3], 0.0)), 1e-15);
  }
  EXPECT_THROW(squad(qs[0], qs[1], qs[2], qs[3], std::numeric_limits<double>::quiet_NaN()), InvalidInput);
  // Antipodal keyframes and control points: finite unit results.
  Eigen::Quaterniond neg = qs[0];
  neg.coeffs() = -neg.coeffs();
  for (double t : {0.0, 0.3, 0.5, 1.0}) {
    const Eigen::Quaterniond q = squad(qs[0], neg, qs[0], neg, t);
    ASSERT_TRUE(q.coeffs().allFinite());
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LE(angle_between(q, qs[0]), 1e-15);
  }
}

}  // namespace
}  // namespace rotkit::test
