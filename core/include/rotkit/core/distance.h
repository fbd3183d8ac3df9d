// Distances between rotations (docs/conventions.md):
//   geodesic  theta(A, B) = |log(A^T B)| in [0, pi]
//   chordal   ||A - B||_F = 2 sqrt(2) sin(theta / 2)
//   quaternion min(|q1 - q2|, |q1 + q2|) = sqrt(2 - 2 |q1 . q2|) = 2 sin(theta / 4)
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "rotkit/core/convert.h"

namespace rotkit {

namespace detail {
/// q scaled by a power of two so that its largest component is in [1, 2)
/// when it is outside the square-safe range (exact; the rotation of q is
/// unchanged). Throws InvalidInput for the zero quaternion, which is none.
template <typename T>
Quaternion<T> scale_safe_quaternion(const Quaternion<T>& q, const char* what) {
  const auto largest = max_abs_value(q.coeffs());
  if (in_square_safe_range(largest) || !std::isfinite(largest)) return q;
  if (!(largest > 0)) throw InvalidInput(std::string(what) + ": the zero quaternion is not a rotation");
  return Quaternion<T>(scaled_by_power_of_two(q.coeffs(), -binary_exponent(largest)));
}
}  // namespace detail

/// Rotation angle of a quaternion, in [0, pi]: 2 atan2(|v|, |w|) (full
/// precision at 0 and at pi; the norm of v without underflow), i.e.
/// geodesic_distance from the identity without the product. Any non-zero
/// finite q gives the angle of q / |q| (atan2 is scale invariant; components
/// beyond the square-safe range are handled by norm_scale_free).
template <typename T>
T rotation_angle(const Quaternion<T>& q) {
  using std::abs;
  using std::atan2;
  return T(2) * atan2(norm_scale_free(q.vec()), abs(q.w()));
}

/// Geodesic angle between two unit quaternions, in [0, pi]:
/// 2 atan2(|vec(q1^-1 q2)|, |w(q1^-1 q2)|), full precision at 0 and at pi.
/// atan2 of the two parts is invariant to the norms, so non-unit inputs give
/// the angle between the rotations of q1 / |q1| and q2 / |q2|, for every
/// finite magnitude (rescaled by powers of two first when tiny or huge).
/// Throws InvalidInput for a zero quaternion.
///
/// Derivatives (ceres::Jet): at coincident rotations the angle is a cone,
/// theta(a, a exp(t u)) = |t| |u|, with no gradient; the derivative returned
/// there is 0 (its minimum-norm subgradient, so a minimizer at the cone's tip
/// is a stationary point), never the NaN of d|v|/dv at v = 0. Elsewhere the
/// derivative is the exact one (|v| without underflow: norm_scale_free).
template <typename T>
T geodesic_distance(const Quaternion<T>& a_in, const Quaternion<T>& b_in) {
  using std::abs;
  using std::atan2;
  const Quaternion<T> a = detail::scale_safe_quaternion(a_in, "geodesic_distance");
  const Quaternion<T> b = detail::scale_safe_quaternion(b_in, "geodesic_distance");
  const Quaternion<T> d = a.conjugate() * b;
  const Vector3<T> v = d.vec();
  if (max_abs_value(v) == 0 && std::isfinite(scalar_value(d.w()))) return T(0);
  return T(2) * atan2(norm_scale_free(v), abs(d.w()));
}

/// Geodesic angle between two rotation matrices, in [0, pi].
/// Precondition: rotations (a non-rotation gives a finite but meaningless
/// angle; project with closest_rotation first).
template <typename T>
T geodesic_distance(const Matrix3<T>& a, const Matrix3<T>& b) {
  return so3::log(Matrix3<T>(a.transpose() * b)).norm();
}

/// Chordal (Frobenius) distance ||A - B||_F between rotation matrices
/// (computed without overflow for any finite entries).
template <typename T>
T chordal_distance(const Matrix3<T>& a, const Matrix3<T>& b) {
  const auto largest = std::max(max_abs_value(a), max_abs_value(b));
  if (in_square_safe_range(largest) || !std::isfinite(largest) || !(largest > 0)) return (a - b).norm();
  if (largest < 1) return norm_scale_free(Matrix3<T>(a - b));
  // a - b may overflow when both are near the largest double: halve first.
  return T(2) * norm_scale_free(Matrix3<T>(T(0.5) * a - T(0.5) * b));
}
template <typename T>
T chordal_distance(const Quaternion<T>& a, const Quaternion<T>& b) {
  // 2 sqrt(2) sin(theta/2), from the geodesic angle: avoids forming matrices
  // and keeps precision for tiny angles.
  using std::sin;
  using std::sqrt;
  return T(2) * sqrt(T(2)) * sin(T(0.5) * geodesic_distance(a, b));
}

/// Antipodal-aware quaternion distance min(|q1 - q2|, |q1 + q2|), of the
/// 4-vectors as given (for unit inputs 2 sin(theta / 4); it is not scale
/// invariant, so normalize non-unit input first). No overflow for huge
/// components (scale-free norms of the halved sum and difference).
template <typename T>
T quaternion_distance(const Quaternion<T>& a, const Quaternion<T>& b) {
  const auto largest = std::max(max_abs_value(a.coeffs()), max_abs_value(b.coeffs()));
  if (in_square_safe_range(largest) || !std::isfinite(largest) || !(largest > 0)) {
    const T minus = (a.coeffs() - b.coeffs()).norm();
    const T plus = (a.coeffs() + b.coeffs()).norm();
    return minus < plus ? minus : plus;
  }
  if (largest < 1) {
    const T minus = norm_scale_free(Vector4<T>(a.coeffs() - b.coeffs()));
    const T plus = norm_scale_free(Vector4<T>(a.coeffs() + b.coeffs()));
    return minus < plus ? minus : plus;
  }
  const Vector4<T> half_a = T(0.5) * a.coeffs(), half_b = T(0.5) * b.coeffs();
  const T minus = norm_scale_free(Vector4<T>(half_a - half_b));
  const T plus = norm_scale_free(Vector4<T>(half_a + half_b));
  return T(2) * (minus < plus ? minus : plus);
}

}  // namespace rotkit
