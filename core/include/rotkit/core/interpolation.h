// Interpolation between unit quaternions: SLERP, NLERP, SQUAD.
// Cumulative B-splines are in spline.h.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/so3.h"

namespace rotkit {

/// Spherical linear interpolation (Shoemake 1985) along the shortest path:
/// q(t) = q0 exp(t log(q0^-1 q1')), q1' = +-q1 in q0's hemisphere. Constant
/// angular rate; exact at t = 0 and t = 1 (up to sign). Written with the
/// exp/log of the relative rotation rather than sin(t a)/sin(a) weights of
/// q0 and q1, so that it keeps full precision for nearly equal and nearly
/// opposite rotations. The exp and log are fused: with delta = (w, v) in the
/// w >= 0 hemisphere, s = |v|, the half angle a is asin(s) for s < w and
/// acos(w) otherwise (each where its derivative is <= sqrt(2), so as precise
/// as atan2(s, w) for unit delta, and together 2x cheaper than atan2), and the
/// step is (cos(t a), sin(t a) v / s): one sqrt, one asin or acos, one sin/cos
/// pair, one division. Below the small-angle threshold the same expressions by
/// their Taylor series in s^2, so that Jet derivatives at q0 == q1 are right.
/// Precondition: unit inputs.
template <typename T>
Quaternion<T> slerp(const Quaternion<T>& q0, const Quaternion<T>& q1, const T& t) {
  using std::acos;
  using std::asin;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Quaternion<T> delta = q0.conjugate() * q1;
  // Shortest path: delta in the w >= 0 hemisphere.
  const T sign = delta.w() < T(0) ? T(-1) : T(1);
  const T w = sign * delta.w();
  const Vector3<T> v = sign * delta.vec();
  const T s_sq = v.squaredNorm();
  T real, k;  // the step exp(t log(delta)) = (real, k v)
  if (s_sq > T(so3::small_angle_sq<T>())) {
    const T s = sqrt(s_sq);
    const T half_angle = s < w ? asin(s) : acos(w);
    T step_half = t * half_angle;
    if (!std::isfinite(scalar_value(step_half))) {
      // |t| near the largest double: t a overflowed. Only t a modulo 2 pi
      // matters, and 2 (t a / 2 mod 2 pi) is t a modulo 4 pi.
      step_half = T(2) * reduce_angle_rad(T(T(0.5) * t) * half_angle);
    }
    real = cos(step_half);
    k = sin(step_half) / s;
  } else {
    // atan(s/w)/s = g = (1 - r/3 + r^2/5)/w with r = s^2/w^2; h = t s g;
    // cos h = 1 - h^2/2 + h^4/24, sin(h)/s = t g (1 - h^2/6 + h^4/120).
    const T r = s_sq / (w * w);
    const T g = (T(1) - r * T(1.0 / 3) + r * r * T(1.0 / 5)) / w;
    const T h_sq = t * t * s_sq * g * g;
    if (scalar_value(h_sq) <= so3::small_angle_sq<T>()) {
      real = T(1) - h_sq * T(0.5) + h_sq * h_sq * T(1.0 / 24);
      k = t * g * (T(1) - h_sq * T(1.0 / 6) + h_sq * h_sq * T(1.0 / 120));
    } else {
      // A small relative rotation but a large |t| (extrapolation): the step
      // angle h = t s g is not small, so its series would be wrong (and
      // t^2 could overflow): cos h and sin(h) / s directly. (s == 0 gets
      // here only when t^2 overflowed; then v = 0 and the step is 1.)
      const T s = sqrt(s_sq);
      if (scalar_value(s) == 0) {
        real = T(1);
        k = std::isfinite(scalar_value(T(t * g))) ? T(t * g) : T(0);
      } else {
        const T h = t * (s * g);
        real = cos(h);
        k = sin(h) / s;
      }
    }
  }
  return canonical(Quaternion<T>(q0 * Quaternion<T>(real, k * v.x(), k * v.y(), k * v.z())));
}

/// Normalized linear interpolation: normalize((1 - t) q0 + t q1'), q1' in q0's
/// hemisphere. Same path as SLERP, non-constant rate (fastest in the middle);
/// cheaper, and commutative for blending.
/// For |t| > 1 (extrapolation) the weights are divided by t, which changes
/// only the overall sign and scale ((1/t - 1) q0 + q1'), so that a huge t
/// cannot overflow; the normalization is scale free.
template <typename T>
Quaternion<T> nlerp(const Quaternion<T>& q0, const Quaternion<T>& q1, const T& t) {
  using std::abs;
  const T s = q0.coeffs().dot(q1.coeffs()) < T(0) ? T(-1) : T(1);
  Quaternion<T> out;
  if (scalar_value(abs(t)) <= 1) {
    out.coeffs() = (T(1) - t) * q0.coeffs() + (s * t) * q1.coeffs();
  } else {
    out.coeffs() = (T(1) / t - T(1)) * q0.coeffs() + s * q1.coeffs();
  }
  return canonical(normalize_quaternion(out, "nlerp"));
}

/// SQUAD inner control point of keyframe q (Shoemake 1985):
/// s = q exp(-(log(q^-1 q_next) + log(q^-1 q_prev)) / 4), with rotation-vector
/// log/exp (the factor is the same as with Shoemake's half-angle log).
template <typename T>
Quaternion<T> squad_control_point(const Quaternion<T>& q_prev, const Quaternion<T>& q,
                                  const Quaternion<T>& q_next) {
  const Vector3<T> a = so3::log_quat(Quaternion<T>(q.conjugate() * q_next));
  const Vector3<T> b = so3::log_quat(Quaternion<T>(q.conjugate() * q_prev));
  return Quaternion<T>(q * so3::exp_quat(Vector3<T>(T(-0.25) * (a + b))));
}

/// Spherical quadrangle interpolation between keyframes q0, q1 with control
/// points s0, s1: slerp(slerp(q0, q1, t), slerp(s0, s1, t), 2 t (1 - t)).
/// C1 across keyframes when the control points come from squad_control_point.
/// The inner slerps do not take the shortest path (Shoemake's definition):
/// callers align the keyframe signs first (`rotkit interpolate` does).
/// SQUAD is a curve on [0, 1] only: t is clamped to [0, 1] (no
/// extrapolation); a NaN t throws InvalidInput.
template <typename T>
Quaternion<T> squad(const Quaternion<T>& q0, const Quaternion<T>& q1, const Quaternion<T>& s0,
                    const Quaternion<T>& s1, const T& t_in) {
  if (std::isnan(scalar_value(t_in))) throw InvalidInput("squad: the parameter t is NaN");
  const T t = scalar_value(t_in) < 0 ? T(0) : (scalar_value(t_in) > 1 ? T(1) : t_in);
  auto slerp_direct = [](const Quaternion<T>& a, const Quaternion<T>& b, const T& u) {
    // log of the relative rotation without hemisphere folding.
    const Quaternion<T> d = a.conjugate() * b;
    using std::atan2;
    const T s = d.vec().norm();
    Vector3<T> half_log = Vector3<T>::Zero();
    if (s > T(0)) half_log = d.vec() * (atan2(s, d.w()) / s);
    // exp of u * 2 * half_log, allowing angles up to 2 pi.
    return Quaternion<T>(a * so3::exp_quat(Vector3<T>(T(2) * u * half_log)));
  };
  const Quaternion<T> a = slerp_direct(q0, q1, t);
  const Quaternion<T> b = slerp_direct(s0, s1, t);
  return canonical(slerp_direct(a, b, T(2) * t * (T(1) - t)));
}

// ---- keyframe times ----------------------------------------------------------
//
// Keyframe times may be any finite numbers, up to +-1.8e308: the difference
// of two of them can overflow (1e308 - (-1e308) = inf), which turned the time
// fraction into inf / inf = NaN. Each function below takes the difference of
// the halves when the plain difference overflows (halving is exact for every
// double whose difference can overflow; the lost half-ulp of a subnormal
// partner is far below the other's ulp).

/// Throws InvalidInput unless every time is finite and the times increase
/// strictly; `what` names the caller ("keyframe 3 of spline: ...").
template <typename T>
void check_keyframe_times(const std::vector<T>& times, const std::string& what) {
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (!std::isfinite(scalar_value(times[k]))) {
      throw InvalidInput(what + ": keyframe time " + std::to_string(k) + " is not finite");
    }
    if (k > 0 && !(times[k] > times[k - 1])) {
      throw InvalidInput(what + ": keyframe times must increase strictly (keyframe " + std::to_string(k) + ")");
    }
  }
}

/// t1 - t0 as the pair (difference, scale) with difference * scale the true
/// value: scale 1 when t1 - t0 is finite, else the difference of the halves
/// and scale 2.
template <typename T>
struct TimeDifference {
  T halved_or_plain;
  bool halved;
};
template <typename T>
TimeDifference<T> time_difference(const T& t0, const T& t1) {
  const T d = t1 - t0;
  if (std::isfinite(scalar_value(d))) return {d, false};
  return {T(0.5) * t1 - T(0.5) * t0, true};
}

/// The fraction (t - t0) / (t1 - t0) of t in the segment [t0, t1], clamped
/// to [0, 1] (interpolation does not extrapolate: a time before t0 gives 0,
/// after t1 gives 1), without overflow for any finite t, t0 < t1.
/// Precondition: t0 < t1 finite (check_keyframe_times); a NaN t throws
/// InvalidInput.
template <typename T>
T time_fraction(const T& t, const T& t0, const T& t1) {
  if (std::isnan(scalar_value(t))) throw InvalidInput("interpolation: the query time is NaN");
  if (!(t > t0)) return T(0);
  if (!(t < t1)) return T(1);
  // Here t0 < t < t1, so |t - t0| <= |t1 - t0|: if the latter is finite so is
  // the former, and halving both keeps the quotient.
  const TimeDifference<T> span = time_difference(t0, t1);
  const T offset = span.halved ? T(T(0.5) * t - T(0.5) * t0) : T(t - t0);
  const T u = offset / span.halved_or_plain;
  return scalar_value(u) > 1 ? T(1) : u;  // rounding of the halves
}

/// The k-th of n evenly spaced times from t0 to t1 (k = 0 gives t0, k = n-1
/// exactly t1): t0 + (t1 - t0) k / (n - 1), as the convex combination
/// (1 - f) t0 + f t1 when t1 - t0 overflows. n = 1 gives t0.
template <typename T>
T evenly_spaced_time(const T& t0, const T& t1, long long k, long long n) {
  if (n <= 1 || k <= 0) return t0;
  if (k >= n - 1) return t1;
  const T f = T(static_cast<double>(k)) / T(static_cast<double>(n - 1));
  const TimeDifference<T> span = time_difference(t0, t1);
  if (!span.halved) return t0 + span.halved_or_plain * f;
  return (T(1) - f) * t0 + f * t1;
}

/// The segment of sorted keyframe times holding t and the fraction in it:
/// index i with times[i] <= t < times[i+1] (the first segment for t before
/// the first time, the last for t at or after the last time), fraction by
/// time_fraction (clamped, overflow free). Precondition: at least two times,
/// checked by check_keyframe_times.
template <typename T>
struct KeyframeSegment {
  std::size_t index = 0;
  T fraction = T(0);
};
template <typename T>
KeyframeSegment<T> locate_keyframe_segment(const std::vector<T>& times, const T& t) {
  if (times.size() < 2) throw InvalidInput("interpolation: at least two keyframe times are needed");
  const std::size_t n = times.size();
  std::size_t i = 0;
  if (!(t < times[n - 1])) {
    i = n - 2;
  } else if (t > times[0]) {
    std::size_t lo = 0, hi = n - 1;  // times[lo] <= t < times[hi]
    while (hi - lo > 1) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (times[mid] <= t) lo = mid; else hi = mid;
    }
    i = lo;
  }
  return {i, time_fraction(t, times[i], times[i + 1])};
}

}  // namespace rotkit
