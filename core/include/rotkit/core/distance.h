// Distances between rotations (CONVENTIONS.md):
//   geodesic  theta(A, B) = |log(A^T B)| in [0, pi]
//   chordal   ||A - B||_F = 2 sqrt(2) sin(theta / 2)
//   quaternion min(|q1 - q2|, |q1 + q2|) = sqrt(2 - 2 |q1 . q2|) = 2 sin(theta / 4)
#pragma once

#include <cmath>

#include "rotkit/core/convert.h"

namespace rotkit {

/// Geodesic angle between two unit quaternions, in [0, pi]:
/// 2 atan2(|vec(q1^-1 q2)|, |w(q1^-1 q2)|), full precision at 0 and at pi.
template <typename T>
T geodesic_distance(const Quaternion<T>& a, const Quaternion<T>& b) {
  using std::abs;
  using std::atan2;
  const Quaternion<T> d = a.conjugate() * b;
  return T(2) * atan2(d.vec().norm(), abs(d.w()));
}

/// Geodesic angle between two rotation matrices, in [0, pi].
template <typename T>
T geodesic_distance(const Matrix3<T>& a, const Matrix3<T>& b) {
  return so3::log(Matrix3<T>(a.transpose() * b)).norm();
}

/// Chordal (Frobenius) distance ||A - B||_F between rotation matrices.
template <typename T>
T chordal_distance(const Matrix3<T>& a, const Matrix3<T>& b) {
  return (a - b).norm();
}
template <typename T>
T chordal_distance(const Quaternion<T>& a, const Quaternion<T>& b) {
  // 2 sqrt(2) sin(theta/2), from the geodesic angle: avoids forming matrices
  // and keeps precision for tiny angles.
  using std::sin;
  using std::sqrt;
  return T(2) * sqrt(T(2)) * sin(T(0.5) * geodesic_distance(a, b));
}

/// Antipodal-aware quaternion distance min(|q1 - q2|, |q1 + q2|).
template <typename T>
T quaternion_distance(const Quaternion<T>& a, const Quaternion<T>& b) {
  using std::min;
  const T minus = (a.coeffs() - b.coeffs()).norm();
  const T plus = (a.coeffs() + b.coeffs()).norm();
  return minus < plus ? minus : plus;
}

}  // namespace rotkit
