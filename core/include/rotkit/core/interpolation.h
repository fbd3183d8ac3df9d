// Interpolation between unit quaternions: SLERP, NLERP, SQUAD.
// Cumulative B-splines are in spline.h.
#pragma once

#include <cmath>

#include "rotkit/core/convert.h"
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
    const T step_half = t * (s < w ? asin(s) : acos(w));
    real = cos(step_half);
    k = sin(step_half) / s;
  } else {
    // atan(s/w)/s = g = (1 - r/3 + r^2/5)/w with r = s^2/w^2; h = t s g;
    // cos h = 1 - h^2/2 + h^4/24, sin(h)/s = t g (1 - h^2/6 + h^4/120).
    const T r = s_sq / (w * w);
    const T g = (T(1) - r * T(1.0 / 3) + r * r * T(1.0 / 5)) / w;
    const T h_sq = t * t * s_sq * g * g;
    real = T(1) - h_sq * T(0.5) + h_sq * h_sq * T(1.0 / 24);
    k = t * g * (T(1) - h_sq * T(1.0 / 6) + h_sq * h_sq * T(1.0 / 120));
  }
  return canonical(Quaternion<T>(q0 * Quaternion<T>(real, k * v.x(), k * v.y(), k * v.z())));
}

/// Normalized linear interpolation: normalize((1 - t) q0 + t q1'), q1' in q0's
/// hemisphere. Same path as SLERP, non-constant rate (fastest in the middle);
/// cheaper, and commutative for blending.
template <typename T>
Quaternion<T> nlerp(const Quaternion<T>& q0, const Quaternion<T>& q1, const T& t) {
  const T s = q0.coeffs().dot(q1.coeffs()) < T(0) ? T(-1) : T(1);
  Quaternion<T> out;
  out.coeffs() = (T(1) - t) * q0.coeffs() + (s * t) * q1.coeffs();
  out.coeffs() /= out.coeffs().norm();
  return canonical(out);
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
template <typename T>
Quaternion<T> squad(const Quaternion<T>& q0, const Quaternion<T>& q1, const Quaternion<T>& s0,
                    const Quaternion<T>& s1, const T& t) {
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

}  // namespace rotkit
