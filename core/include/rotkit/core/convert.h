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

template <typename T>
Quaternion<T> quat_from_rotvec(const Vector3<T>& w) {
  return canonical(so3::exp_quat(w));
}
/// Rotation vector with theta in [0, pi].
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

template <typename T>
AxisAngle<T> axis_angle_from_rotvec(const Vector3<T>& w) {
  using std::sqrt;
  AxisAngle<T> out;
  const T theta_sq = w.squaredNorm();
  if (theta_sq > T(0)) {
    out.angle = sqrt(theta_sq);
    out.axis = w / out.angle;
  } else {
    out.angle = T(0);
    out.axis = Vector3<T>::UnitX();
  }
  return out;
}
/// Rotation vector angle * axis / |axis|. Throws InvalidInput for a zero or
/// non-finite axis.
template <typename T>
Vector3<T> rotvec_from_axis_angle(const Vector3<T>& axis, const T& angle) {
  using std::isfinite;
  const T n = axis.norm();
  if (!(scalar_value(n) > 0) || !isfinite(scalar_value(n)) || !isfinite(scalar_value(angle))) {
    throw InvalidInput("axis-angle needs a finite non-zero axis and a finite angle");
  }
  return axis * (angle / n);
}
template <typename T>
AxisAngle<T> axis_angle_from_quat(const Quaternion<T>& q) {
  return axis_angle_from_rotvec(rotvec_from_quat(q));
}
template <typename T>
Quaternion<T> quat_from_axis_angle(const Vector3<T>& axis, const T& angle) {
  return quat_from_rotvec(rotvec_from_axis_angle(axis, angle));
}

// ---- modified Rodrigues parameters -----------------------------------------

/// MRP p = n tan(theta/4) = v / (1 + w) for the canonical q (w >= 0), so |p| <= 1
/// (the shadow set is not used).
template <typename T>
Vector3<T> mrp_from_quat(const Quaternion<T>& q) {
  const Quaternion<T> c = canonical(q);
  return c.vec() / (T(1) + c.w());
}
/// q = ((1 - |p|^2), 2 p) / (1 + |p|^2); any p in R^3 (|p| > 1 is the shadow).
template <typename T>
Quaternion<T> quat_from_mrp(const Vector3<T>& p) {
  const T n2 = p.squaredNorm();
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
