// Euler angles in all 12 sequences, intrinsic and extrinsic.
//
// Naming follows scipy: "XYZ" (upper case) is intrinsic, rotations about the
// moving axes, R = R_X(a) R_Y(b) R_Z(c); "xyz" (lower case) is extrinsic,
// rotations about the fixed axes applied in order, R = R_z(c) R_y(b) R_x(a).
// Ranges of the result: first and third angle in (-pi, pi]; second in
// [0, pi] for proper Euler sequences (XYX, ...), [-pi/2, pi/2] for
// Tait-Bryan ones (XYZ, ...).
//
// Quaternion to angles by Bernardes and Viollet, "Quaternion to Euler angles
// conversion: a direct, general and computationally efficient method",
// PLoS ONE 2022 (the method scipy >= 1.11 uses): one formula for every
// sequence, atan2 throughout, no acos/asin, so no precision loss near the
// limits of the second angle.
//
// Gimbal lock (second angle at 0 or pi for proper sequences, +-pi/2 for
// Tait-Bryan): the third angle is set to 0, the first carries the whole
// rotation about the locked axis, and EulerAngles::gimbal_lock is true.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <string_view>

#include "rotkit/core/convert.h"
#include "rotkit/core/types.h"

namespace rotkit {

/// An Euler sequence: three axes (0 = x, 1 = y, 2 = z), consecutive axes
/// different, intrinsic or extrinsic.
struct EulerSequence {
  std::array<int, 3> axes{{2, 1, 0}};
  bool intrinsic = true;

  /// Parses scipy-style names: "ZYX" (intrinsic), "xyz" (extrinsic). Throws
  /// InvalidInput naming the problem for anything else ("XXY", "xYz", "ab").
  static EulerSequence parse(std::string_view name);
  /// The scipy-style name, e.g. "ZYX" or "xyz".
  std::string name() const;
  /// Proper Euler (first axis == third axis) as opposed to Tait-Bryan.
  bool proper() const { return axes[0] == axes[2]; }
  /// All 24 sequences (12 axis orders, intrinsic and extrinsic).
  static std::array<EulerSequence, 24> all();
};

enum class AngleUnit { radians, degrees };

template <typename T>
struct EulerAngles {
  Vector3<T> angles = Vector3<T>::Zero();  ///< in the order of the sequence
  bool gimbal_lock = false;                ///< second angle at a singular value
};

/// |second angle - singular value| at or below which the input is at gimbal
/// lock: 16 epsilon of T (3.6e-15 rad for double, 1.9e-6 for float).
///
/// Why so tight: setting the third angle to 0 at a distance delta from the
/// singular value reproduces the rotation only to 2 delta, whereas the general
/// formula keeps full precision arbitrarily close to the lock (its first and
/// third angles become ill-conditioned, but their errors cancel in the
/// rotation). 16 eps still catches every input that is at the lock up to
/// rounding (e.g. a pitch of exactly 90 degrees); the round trip stays within
/// 1e-14 rad everywhere. A caller who wants a wider band (scipy flags within
/// 1e-7) passes it and accepts the 2 * tolerance reproduction error.
template <typename T>
RealScalarT<T> default_gimbal_tolerance() {
  return RealScalarT<T>(16) * epsilon<T>();
}

/// Quaternion of the elementary rotation by `angle` about axis 0, 1 or 2.
template <typename T>
Quaternion<T> axis_quat(int axis, const T& angle) {
  using std::cos;
  using std::sin;
  Vector3<T> v = Vector3<T>::Zero();
  v[axis] = sin(T(0.5) * angle);
  return Quaternion<T>(cos(T(0.5) * angle), v.x(), v.y(), v.z());
}

/// An angle in the given unit to radians. Degrees are first reduced modulo
/// 360 exactly (std::remainder by the representable 360), so 1e300 degrees
/// is the rotation it names rather than the rounding of 1e300 * pi / 180.
template <typename T>
T angle_to_radians(const T& angle, AngleUnit unit) {
  if (unit == AngleUnit::radians) return angle;
  return remainder_exact(angle, RealScalarT<T>(360)) * T(pi<T>() / 180);
}

/// Quaternion of Euler angles, any finite angles (huge ones are exact: the
/// half-angle sines and cosines reduce against the true pi, degrees modulo
/// 360 first).
template <typename T>
Quaternion<T> quat_from_euler(const Vector3<T>& angles_in, const EulerSequence& seq,
                              AngleUnit unit = AngleUnit::radians) {
  const Vector3<T> a(angle_to_radians(angles_in[0], unit), angle_to_radians(angles_in[1], unit),
                     angle_to_radians(angles_in[2], unit));
  const Quaternion<T> q0 = axis_quat(seq.axes[0], a[0]);
  const Quaternion<T> q1 = axis_quat(seq.axes[1], a[1]);
  const Quaternion<T> q2 = axis_quat(seq.axes[2], a[2]);
  // Intrinsic: R = R0 R1 R2. Extrinsic: R = R2 R1 R0.
  const Quaternion<T> q = seq.intrinsic ? Quaternion<T>(q0 * q1 * q2) : Quaternion<T>(q2 * q1 * q0);
  return canonical(q);
}

template <typename T>
Matrix3<T> matrix_from_euler(const Vector3<T>& angles, const EulerSequence& seq,
                             AngleUnit unit = AngleUnit::radians) {
  return quat_from_euler(angles, seq, unit).toRotationMatrix();
}

namespace detail {
template <typename T>
T wrap_angle(const T& a) {
  // Into (-pi, pi].
  const T p = T(pi<T>());
  if (a > p) return a - T(2) * p;
  if (a <= -p) return a + T(2) * p;
  return a;
}
}  // namespace detail

/// Euler angles of a unit quaternion (Bernardes and Viollet 2022, Algorithm 1).
template <typename T>
EulerAngles<T> euler_from_quat(const Quaternion<T>& q_in, const EulerSequence& seq,
                               AngleUnit unit = AngleUnit::radians,
                               RealScalarT<T> gimbal_tolerance = default_gimbal_tolerance<T>()) {
  using std::atan2;
  using std::sqrt;
  // The algorithm is invariant to the norm of q; components outside the
  // square-safe range are scaled by a power of two so that a*a + b*b below
  // cannot over- or underflow (precondition: unit q; any non-zero finite q
  // gives the angles of q / |q|).
  const auto largest = max_abs_value(q_in.coeffs());
  if (largest == 0) throw InvalidInput("euler_from_quat: the zero quaternion is not a rotation");
  const Quaternion<T> q = in_square_safe_range(largest) || !(largest > 0) || !std::isfinite(largest)
                              ? q_in
                              : Quaternion<T>(scaled_by_power_of_two(q_in.coeffs(), -binary_exponent(largest)));
  // The algorithm is written for extrinsic sequences; an intrinsic sequence
  // ABC with angles (a, b, c) is the extrinsic sequence cba with (c, b, a).
  int i = seq.axes[0], j = seq.axes[1], k = seq.axes[2];
  if (seq.intrinsic) std::swap(i, k);
  const bool proper = i == k;
  if (proper) k = 3 - i - j;
  const int sign = (i - j) * (j - k) * (k - i) / 2;  // Levi-Civita symbol of (i, j, k)
  const T qv[3] = {q.x(), q.y(), q.z()};
  T a = q.w(), b = qv[i], c = qv[j], d = qv[k] * T(sign);
  if (!proper) {
    const T a0 = a, b0 = b, c0 = c, d0 = d;
    a = a0 - c0;
    b = b0 + d0;
    c = c0 + a0;
    d = d0 - b0;
  }
  const T hyp_ab = sqrt(a * a + b * b);
  const T hyp_cd = sqrt(c * c + d * d);
  T theta2 = T(2) * atan2(hyp_cd, hyp_ab);
  const T half_sum = atan2(b, a);
  const T half_diff = atan2(d, c);
  const T tol = T(gimbal_tolerance);
  const bool lock_zero = scalar_value(theta2) <= scalar_value(tol);
  const bool lock_pi = scalar_value(theta2) >= scalar_value(T(pi<T>()) - tol);

  // theta1 about the first applied axis, theta3 about the last (extrinsic).
  T theta1, theta3;
  // The user's third angle is theta3 for extrinsic input and theta1 for
  // intrinsic input (the sequence was reversed above).
  const bool third_is_theta3 = !seq.intrinsic;
  if (lock_zero) {
    if (third_is_theta3) { theta1 = T(2) * half_sum; theta3 = T(0); }
    else { theta1 = T(0); theta3 = T(2) * half_sum; }
  } else if (lock_pi) {
    if (third_is_theta3) { theta1 = T(-2) * half_diff; theta3 = T(0); }
    else { theta1 = T(0); theta3 = T(2) * half_diff; }
  } else {
    theta1 = half_sum - half_diff;
    theta3 = half_sum + half_diff;
  }
  if (!proper) {
    theta3 = theta3 * T(sign);
    theta2 = theta2 - T(pi<T>() / 2);
    if ((lock_zero || lock_pi) && third_is_theta3) theta3 = T(0);  // not -0
  }
  EulerAngles<T> out;
  out.gimbal_lock = lock_zero || lock_pi;
  Vector3<T> angles(detail::wrap_angle(theta1), theta2, detail::wrap_angle(theta3));
  if (seq.intrinsic) std::swap(angles[0], angles[2]);
  if (unit == AngleUnit::degrees) angles *= T(180 / pi<T>());
  out.angles = angles;
  return out;
}

/// Davenport angles (generalized Euler angles, Shuster and Markley 2003) of a
/// unit quaternion about unit axes n1, n2, n3 with n1 _|_ n2 and n2 _|_ n3 (n1
/// and n3 at any angle lambda): the generalization of Bernardes and Viollet
/// 2022 that scipy's as_davenport uses. The sequence is rotated by the
/// rotation lambda about n2 onto an Euler-like one, whose angles come from
/// a = w, b = v.n1, c = v.n2, d = v.(n1 x n2) of q_lambda * q with the same
/// atan2 formulas as euler_from_quat. Ranges (scipy's): first and third angle
/// in [-pi, pi], second in [-|lambda|, pi - |lambda|]. Within
/// gimbal_tolerance of a singular second angle the third angle is 0 and the
/// first carries the rotation about the locked axis (gimbal_lock is true).
/// Preconditions: unit axes as above (checked by the caller), unit q.
template <typename T>
EulerAngles<T> davenport_from_quat(const Quaternion<T>& q, Vector3<T> n1, Vector3<T> n2, Vector3<T> n3,
                                   bool extrinsic, RealScalarT<T> gimbal_tolerance = default_gimbal_tolerance<T>()) {
  using std::atan2;
  using std::cos;
  using std::hypot;
  using std::sin;
  // Written for extrinsic sequences; intrinsic ones reverse the axes.
  if (!extrinsic) std::swap(n1, n3);
  Vector3<T> n_cross = n1.cross(n2);
  T lambda = atan2(n3.dot(n_cross), n3.dot(n1));
  // The alternative set of angles (n2 reversed) keeps lambda >= 0, as for
  // the Tait-Bryan sequences of euler_from_quat.
  const bool reversed = lambda < T(0);
  if (reversed) {
    n2 = -n2;
    n_cross = -n_cross;
    lambda = -lambda;
  }
  const T half = T(0.5) * lambda;
  const Quaternion<T> q_lambda(cos(half), sin(half) * n2.x(), sin(half) * n2.y(), sin(half) * n2.z());
  const Quaternion<T> qt = q_lambda * q;
  const T a = qt.w(), b = qt.vec().dot(n1), c = qt.vec().dot(n2), d = qt.vec().dot(n_cross);
  const T theta2 = T(2) * atan2(hypot(c, d), hypot(a, b));
  const T half_sum = atan2(b, a);
  const T half_diff = atan2(d, c);
  const T tol = T(gimbal_tolerance);
  const bool lock_zero = scalar_value(theta2) <= scalar_value(tol);
  const bool lock_pi = !lock_zero && scalar_value(theta2) >= scalar_value(T(pi<T>()) - tol);
  Vector3<T> angles;
  const int first = extrinsic ? 0 : 2, third = extrinsic ? 2 : 0;
  if (lock_zero || lock_pi) {
    // The user's third angle is 0; the user's first carries the rotation.
    angles[2] = T(0);
    angles[0] = lock_zero ? T(2) * half_sum : T(2) * half_diff * T(extrinsic ? -1 : 1);
  } else {
    angles[first] = half_sum - half_diff;
    angles[third] = half_sum + half_diff;
  }
  angles[1] = theta2 - lambda;
  const T p = T(pi<T>());
  for (int k = 0; k < 3; ++k) {
    if (angles[k] < -p) angles[k] += T(2) * p;
    else if (angles[k] > p) angles[k] -= T(2) * p;
  }
  if (reversed) angles[1] = -angles[1];
  EulerAngles<T> out;
  out.angles = angles;
  out.gimbal_lock = lock_zero || lock_pi;
  return out;
}

template <typename T>
EulerAngles<T> euler_from_matrix(const Matrix3<T>& r, const EulerSequence& seq,
                                 AngleUnit unit = AngleUnit::radians,
                                 RealScalarT<T> gimbal_tolerance = default_gimbal_tolerance<T>()) {
  return euler_from_quat(so3::quat_from_matrix(r), seq, unit, gimbal_tolerance);
}

}  // namespace rotkit
