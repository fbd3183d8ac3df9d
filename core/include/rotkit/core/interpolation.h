// Interpolation between unit quaternions: SLERP, NLERP, SQUAD.
// Cumulative B-splines are in spline.h.
#pragma once

#include <cmath>

#include "rotkit/core/convert.h"
#include "rotkit/core/so3.h"

namespace rotkit {

/// Spherical linear interpolation (Shoemake 1985) along the shortest path:
/// q(t) = q0 exp(t log(q0^-1 q1')), q1' = +-q1 in q0's hemisphere. Constant
/// angular rate; exact at t = 0 and t = 1 (up to sign). Written with exp/log
/// rather than sin(t a)/sin(a) weights so that it keeps full precision for
/// nearly equal and nearly opposite rotations.
template <typename T>
Quaternion<T> slerp(const Quaternion<T>& q0, const Quaternion<T>& q1, const T& t) {
  const Quaternion<T> delta = q0.conjugate() * q1;  // log_quat folds the sign: shortest path
  return canonical(Quaternion<T>(q0 * so3::exp_quat(Vector3<T>(t * so3::log_quat(delta)))));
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
/// callers align the keyframe signs first (SquadInterpolator does).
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
