// Conversions among rotation matrix, unit quaternion, rotation vector,
// axis + angle and modified Rodrigues parameters, and the group operations.
// Euler angles are in euler.h.
//
// Every quaternion returned is canonical (w >= 0, see quaternion.h).
// Preconditions (unit quaternion, rotation matrix) are the caller's; use
// checked_unit_quaternion / is_rotation at public boundaries.
#pragma once

#include <cmath>

#include "rotkit/core/quaternion.h"
#include "rotkit/core/so3.h"
#include "rotkit/core/types.h"

namespace rotkit {

// ---- matrix <-> quaternion -------------------------------------------------

/// Rotation matrix of a unit quaternion (R p = q p q^-1).
template <typename T>
Matrix3<T> matrix_from_quat(const Quaternion<T>& q) {
  return q.toRotationMatrix();
}

/// Canonical unit quaternion of a rotation matrix (Shepperd's method, see
/// so3::quat_from_matrix). For a rotation matrix the norm is 1 to a few eps;
/// the result is not renormalized, so project a matrix that is not a rotation
/// first (closest_rotation / checked_rotation).
template <typename T>
Quaternion<T> quat_from_matrix(const Matrix3<T>& r) {
  return canonical(so3::quat_from_matrix(r));
}

// ---- rotation vector -------------------------------------------------------

/// Canonical quaternion of a rotation vector of any finite norm (its angle
/// modulo 2 pi; see so3::exp_quat).
template <typename T>
Quaternion<T> quat_from_rotvec(const Vector3<T>& w) {
  return canonical(so3::exp_quat(w));
}
/// Rotation vector with theta in [0, pi]; scale invariant (the log of q/|q|
/// for any non-zero finite q), throws InvalidInput for the zero quaternion.
template <typename T>
Vector3<T> rotvec_from_quat(const Quaternion<T>& q) {
  return so3::log_quat(q);
}
template <typename T>
Matrix3<T> matrix_from_rotvec(const Vector3<T>& w) {
  return so3::exp(w);
}
template <typename T>
Vector3<T> rotvec_from_matrix(const Matrix3<T>& r) {
  return so3::log(r);
}

// ---- axis + angle ----------------------------------------------------------

/// A unit axis and an angle in radians. From a rotation, angle is in [0, pi];
/// for the identity the axis is (1, 0, 0) by convention.
template <typename T>
struct AxisAngle {
  Vector3<T> axis = Vector3<T>::UnitX();
  T angle = T(0);
};

/// Axis and angle |w| of a rotation vector (the angle is not reduced: it is
/// the norm of the given vector, except where that norm exceeds the largest
/// double (components near DBL_MAX): then the angle is |w| reduced modulo
/// 2 pi into [0, 2 pi), the same rotation). The norm is scale free, so
/// subnormal and huge vectors keep their axis; the zero vector gives angle 0,
/// axis (1, 0, 0).
template <typename T>
AxisAngle<T> axis_angle_from_rotvec(const Vector3<T>& w) {
  AxisAngle<T> out;
  const auto largest = max_abs_value(w);
  if (in_square_safe_range(largest)) {
    out.angle = w.norm();
    out.axis = w / out.angle;
    return out;
  }
  if (!(largest > 0) || !std::isfinite(largest)) {
    out.angle = T(0);
    out.axis = Vector3<T>::UnitX();
    return out;
  }
  const int e = binary_exponent(largest);
  const Vector3<T> scaled = scaled_by_power_of_two(w, -e);
  const T scaled_norm = scaled.norm();
  out.axis = scaled / scaled_norm;
  out.angle = times_power_of_two(scaled_norm, e);
  if (!std::isfinite(scalar_value(out.angle))) {
    // |w| / 2 is finite: 2 (|w| / 2 mod 2 pi) is |w| modulo 4 pi.
    T reduced = T(2) * reduce_angle_rad(times_power_of_two(scaled_norm, e - 1));
    if (scalar_value(reduced) < 0) reduced = reduced + T(2 * pi<T>());
    out.angle = reduced;
  }
  return out;
}

namespace detail {
/// The unit axis of a user's axis: throws InvalidInput for a zero or
/// non-finite one (and for a non-finite angle).
template <typename T>
Vector3<T> checked_unit_axis(const Vector3<T>& axis, const T& angle) {
  using std::isfinite;
  const auto largest = max_abs_value(axis);
  if (!(largest > 0) || !isfinite(largest) || !isfinite(scalar_value(angle))) {
    throw InvalidInput("axis-angle needs a finite non-zero axis and a finite angle");
  }
  // Scale first so that the norm neither over- nor underflows (1e-300 and
  // 1e300 axes are directions like any other).
  const Vector3<T> scaled = scaled_by_power_of_two(axis, -binary_exponent(largest));
  return scaled / scaled.norm();
}
}  // namespace detail

/// Rotation vector of the rotation by `angle` about `axis` (any non-zero
/// length). The angle is first reduced to [-pi, pi] modulo the true 2 pi
/// (reduce_angle_rad, exact to an ulp even for |angle| = 1e300), so the
/// result always has norm <= pi and keeps the rotation: angle * axis itself
/// would have a norm whose rounding (|angle| * 1e-16) is more than a turn
/// for |angle| > 1e17. Throws InvalidInput for a zero or non-finite axis or a
/// non-finite angle.
template <typename T>
Vector3<T> rotvec_from_axis_angle(const Vector3<T>& axis, const T& angle) {
  const Vector3<T> unit = detail::checked_unit_axis(axis, angle);
  return unit * reduce_angle_rad(angle);
}
template <typename T>
AxisAngle<T> axis_angle_from_quat(const Quaternion<T>& q) {
  return axis_angle_from_rotvec(rotvec_from_quat(q));
}
/// (cos(angle/2), sin(angle/2) n) directly: exact for any finite angle (sin
/// and cos reduce against the true pi), canonical.
template <typename T>
Quaternion<T> quat_from_axis_angle(const Vector3<T>& axis, const T& angle) {
  using std::cos;
  using std::sin;
  const Vector3<T> unit = detail::checked_unit_axis(axis, angle);
  const T half = T(0.5) * angle;
  const T s = sin(half);
  return canonical(Quaternion<T>(cos(half), s * unit.x(), s * unit.y(), s * unit.z()));
}

// ---- modified Rodrigues parameters -----------------------------------------

/// MRP p = n tan(theta/4) = v / (1 + w) for the canonical q (w >= 0), so |p| <= 1
/// (the shadow set is not used). Precondition: q has unit norm.
template <typename T>
Vector3<T> mrp_from_quat(const Quaternion<T>& q) {
  const Quaternion<T> c = canonical(q);
  return c.vec() / (T(1) + c.w());
}
/// q = ((1 - |p|^2), 2 p) / (1 + |p|^2); any finite p in R^3 (|p| > 1 is the
/// shadow set; |p| -> infinity is the rotation by 2 pi, the identity).
/// For |p|^2 > 1 / eps^2, where 1 +- |p|^2 rounds to +-|p|^2 anyway, the
/// same quotient is formed with u = 1 / |p| (numerator and denominator
/// divided by |p|^2): q = ((u^2 - 1), 2 u p/|p|) / (u^2 + 1), so that |p|^2
/// never overflows (|p| = 1e200 gives (-1, ~2e-200 n), not NaN).
template <typename T>
Quaternion<T> quat_from_mrp(const Vector3<T>& p) {
  const T n2 = p.squaredNorm();
  const RealScalarT<T> inv_eps = RealScalarT<T>(1) / epsilon<T>();
  if (!(scalar_value(n2) <= inv_eps * inv_eps) && std::isfinite(max_abs_value(p))) {
    // p = 2^e p_s exactly, so u = 2^-e / |p_s| and p / |p| = p_s / |p_s|
    // (|p| itself may exceed the largest double).
    const int e = binary_exponent(max_abs_value(p));
    const Vector3<T> p_scaled = scaled_by_power_of_two(p, -e);
    const T scaled_norm = p_scaled.norm();
    const T u = times_power_of_two(T(T(1) / scaled_norm), -e);
    const T u2 = u * u;
    const T d = u2 + T(1);
    const Vector3<T> v = ((T(2) * u) / d) * Vector3<T>(p_scaled / scaled_norm);
    return canonical(Quaternion<T>((u2 - T(1)) / d, v.x(), v.y(), v.z()));
  }
  const T d = T(1) + n2;
  const Vector3<T> v = (T(2) / d) * p;
  return canonical(Quaternion<T>((T(1) - n2) / d, v.x(), v.y(), v.z()));
}

// ---- group operations ------------------------------------------------------

/// R_ac = R_ab * R_bc.
template <typename T>
Matrix3<T> compose(const Matrix3<T>& r_ab, const Matrix3<T>& r_bc) {
  return r_ab * r_bc;
}
template <typename T>
Quaternion<T> compose(const Quaternion<T>& q_ab, const Quaternion<T>& q_bc) {
  return q_ab * q_bc;
}
/// compose() of unit quaternions, renormalized: |q_ab q_bc| = 1 + d with |d|
/// a few eps, and one Newton step of 1 / sqrt(1 + d), (3 - |r|^2) / 2, takes
/// it to 1 within O(d^2) without a sqrt or a division, so that long chains of
/// products (integration, scipy's Rotation.__mul__) do not drift off unit norm.
/// The sign is kept (no canonicalization).
template <typename T>
Quaternion<T> compose_unit(const Quaternion<T>& q_ab, const Quaternion<T>& q_bc) {
  const Quaternion<T> r = q_ab * q_bc;
  return Quaternion<T>(r.coeffs() * (T(0.5) * (T(3) - r.coeffs().squaredNorm())));
}
template <typename T>
Matrix3<T> inverse(const Matrix3<T>& r) {
  return r.transpose();
}
template <typename T>
Quaternion<T> inverse(const Quaternion<T>& q) {
  return q.conjugate();
}
/// between(A, B) = A^T B: the rotation from A to B, in A's local frame.
template <typename T>
Matrix3<T> between(const Matrix3<T>& a, const Matrix3<T>& b) {
  return a.transpose() * b;
}
template <typename T>
Quaternion<T> between(const Quaternion<T>& a, const Quaternion<T>& b) {
  return a.conjugate() * b;
}

/// p_world = R p_body.
template <typename T>
Vector3<T> rotate(const Matrix3<T>& r, const Vector3<T>& p) {
  return r * p;
}
/// q p q^-1, as Eigen's Quaternion * Vector3 (15 multiplications).
template <typename T>
Vector3<T> rotate(const Quaternion<T>& q, const Vector3<T>& p) {
  return q * p;
}
/// Rotates every column of a 3xN batch: R P.
template <typename T>
Matrix3X<T> rotate(const Matrix3<T>& r, const Matrix3X<T>& points) {
  return r * points;
}
template <typename T>
Matrix3X<T> rotate(const Quaternion<T>& q, const Matrix3X<T>& points) {
  // One matrix build, then a 3x3 by 3xN product: cheaper than N quaternion
  // sandwiches for N > 1.
  return q.toRotationMatrix() * points;
}

}  // namespace rotkit
