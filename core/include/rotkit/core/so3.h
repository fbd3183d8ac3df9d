// The Lie group SO(3): hat/vee, exponential and logarithm, Jacobians, adjoint.
//
// Conventions (docs/conventions.md): rotation vector w = theta * n with theta in
// [0, pi]; right perturbation R (+) d = R * exp(d). All functions are
// templates on the scalar and work with double, float and ceres::Jet.
//
// Small-angle branches: each closed form with a removable singularity at
// theta = 0 switches to its Taylor series in theta^2 below a per-type
// threshold, so that values keep full precision and Jet derivatives at
// exactly zero are right (no sqrt of 0 is differentiated). See Sola, Deray,
// Atchuthan, "A micro Lie theory for state estimation in robotics" (2018),
// Eqs. (143)-(146) for the Jacobians.
#pragma once

#include <cmath>
#include <limits>

#include "rotkit/core/error.h"
#include "rotkit/core/types.h"

namespace rotkit {
namespace so3 {

/// Below this theta^2 the exp/log coefficients use their Taylor series. The
/// truncation error there is O(theta^4 * theta^2) and far below epsilon.
template <typename T>
constexpr RealScalarT<T> small_angle_sq() {
  return std::sqrt(epsilon<T>());
}

/// hat(w) = [w]_x, the skew-symmetric matrix with hat(w) * v = w x v.
template <typename T>
Matrix3<T> hat(const Vector3<T>& w) {
  Matrix3<T> m;
  m << T(0), -w.z(), w.y(),
       w.z(), T(0), -w.x(),
       -w.y(), w.x(), T(0);
  return m;
}

/// vee(hat(w)) = w. Reads the skew part as (M - M^T) / 2 so that a matrix
/// that is skew only up to rounding still maps to the nearest vector.
template <typename T>
Vector3<T> vee(const Matrix3<T>& m) {
  return Vector3<T>(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)) * T(0.5);
}

namespace detail {
/// exp_quat for |w| whose square overflows (> 1.3e154 in double): the norm of
/// w * 2^-e (exact) gives the axis, theta = 2^e |w 2^-e|. sin and cos of the
/// half angle are taken directly: glibc reduces huge arguments against the
/// true pi, so an exactly representable angle such as 1e300 gives the exact
/// rotation (its angle modulo 2 pi), not rounding noise.
template <typename T>
Quaternion<T> exp_quat_huge(const Vector3<T>& w) {
  using std::cos;
  using std::sin;
  const int e = binary_exponent(max_abs_value(w));
  const Vector3<T> scaled = scaled_by_power_of_two(w, -e);
  const T scaled_norm = scaled.norm();
  const Vector3<T> axis = scaled / scaled_norm;
  const T half = times_power_of_two(scaled_norm, e - 1);
  const T s = sin(half);
  return Quaternion<T>(cos(half), s * axis.x(), s * axis.y(), s * axis.z());
}
}  // namespace detail

/// Exponential map to the unit quaternion: q = (cos(theta/2), sin(theta/2) n).
/// The result has w >= 0 for theta <= pi. Defined for every finite w: a
/// rotation vector of any norm is a rotation (its angle modulo 2 pi); tiny
/// and subnormal w take the Taylor branch (theta^2 underflowing to 0 there is
/// harmless, the series is exact to first order), huge w the scaled branch.
template <typename T>
Quaternion<T> exp_quat(const Vector3<T>& w) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = w.squaredNorm();
  if (!(scalar_value(theta_sq) <= std::numeric_limits<RealScalarT<T>>::max()) &&
      std::isfinite(max_abs_value(w))) {
    return detail::exp_quat_huge(w);  // theta^2 overflowed
  }
  T real, k;  // q = (real, k * w)
  if (theta_sq > T(small_angle_sq<T>())) {
    const T theta = sqrt(theta_sq);
    const T half = T(0.5) * theta;
    real = cos(half);
    k = sin(half) / theta;
  } else {
    // cos(t/2) = 1 - t^2/8 + t^4/384;  sin(t/2)/t = 1/2 - t^2/48 + t^4/3840.
    // (Products with rounded reciprocals: the terms are below 1e-8 relative,
    // so the coefficients' rounding is invisible, and no division is paid.)
    real = T(1) - theta_sq * T(1.0 / 8) + theta_sq * theta_sq * T(1.0 / 384);
    k = T(0.5) - theta_sq * T(1.0 / 48) + theta_sq * theta_sq * T(1.0 / 3840);
  }
  return Quaternion<T>(real, k * w.x(), k * w.y(), k * w.z());
}

/// Logarithm of a unit quaternion: the rotation vector with theta in [0, pi].
/// theta = 2 atan2(|v|, |w|) (never acos: full precision near 0 and near pi);
/// q and -q give the same result. Scale invariant: a non-zero q of any norm
/// gives the log of q / |q| (components outside the square-safe range are
/// rescaled by a power of two first, so 1e-300 or 1e300 work as well as 1).
/// Throws InvalidInput for the zero quaternion, which is no rotation.
template <typename T>
Vector3<T> log_quat(const Quaternion<T>& q) {
  using std::atan2;
  using std::sqrt;
  const auto largest = max_abs_value(q.coeffs());
  if (!in_square_safe_range(largest)) {
    if (largest == 0) throw InvalidInput("log_quat: the zero quaternion is not a rotation");
    if (std::isfinite(largest)) {
      return log_quat(Quaternion<T>(scaled_by_power_of_two(q.coeffs(), -binary_exponent(largest))));
    }
  }
  const Vector3<T> v = q.vec();
  const T sin_sq = v.squaredNorm();
  // Fold the sign so that w >= 0, which puts theta in [0, pi].
  const T w = q.w() < T(0) ? T(-q.w()) : q.w();
  const T sign = q.w() < T(0) ? T(-1) : T(1);
  T k;  // rotation vector = k * v
  // The branch compares (|v| / w)^2 with the threshold, so that it does not
  // depend on the norm of q (for unit q, |v|^2 and (|v|/w)^2 differ by a
  // factor 1 + 1.5e-8 at the threshold).
  if (sin_sq > T(small_angle_sq<T>()) * (w * w)) {
    const T sin_half = sqrt(sin_sq);
    k = T(2) * atan2(sin_half, w) / sin_half;
  } else {
    // 2 atan(s/w)/s = (2/w) (1 - s^2/(3 w^2) + s^4/(5 w^4)); here s/w is small.
    const T r = sin_sq / (w * w);
    k = (T(2) / w) * (T(1) - r * T(1.0 / 3) + r * r * T(1.0 / 5));
  }
  return (sign * k) * v;
}

/// Exponential map to the rotation matrix (Rodrigues' formula through the
/// quaternion, which keeps full precision at every angle).
template <typename T>
Matrix3<T> exp(const Vector3<T>& w) {
  return exp_quat(w).toRotationMatrix();
}

/// Matrix to quaternion by Shepperd's largest-component method (Shepperd
/// 1978): the branch of the largest of (trace, R00, R11, R22), i.e. of the
/// largest |q_i|, so 4 q_i^2 >= 1 and the divisor is >= 1/2 in every branch:
/// well conditioned at every angle, including pi. (Eigen takes the trace
/// branch whenever trace > 0, which is as fast and slightly less precise.)
/// Each branch forms the four components of 4 q_i q (e.g. for the trace
/// branch (1 + trace, R21 - R12, R02 - R20, R10 - R01)) and scales all four by
/// one reciprocal 1 / (4 q_i) = 0.5 / sqrt(...): one sqrt, one division, and
/// the rounding of the scale is common to the four components, so it changes
/// the norm (by an ulp) but not the rotation. The sign is folded so that
/// w >= 0; the w == 0 tie is left to canonical() (quaternion.h). Not
/// renormalized: for a rotation matrix the norm is 1 to a few eps, and
/// log_quat is scale invariant. Precondition: R is a rotation.
template <typename T>
Quaternion<T> quat_from_matrix(const Matrix3<T>& r) {
  using std::sqrt;
  const T trace = r(0, 0) + r(1, 1) + r(2, 2);
  T w, x, y, z;  // 4 q_i q, scaled below
  T d;           // 4 q_i^2
  if (trace >= r(0, 0) && trace >= r(1, 1) && trace >= r(2, 2)) {
    d = trace + T(1);
    w = d;
    x = r(2, 1) - r(1, 2);
    y = r(0, 2) - r(2, 0);
    z = r(1, 0) - r(0, 1);
  } else if (r(0, 0) >= r(1, 1) && r(0, 0) >= r(2, 2)) {
    d = r(0, 0) - r(1, 1) - r(2, 2) + T(1);
    w = r(2, 1) - r(1, 2);
    x = d;
    y = r(0, 1) + r(1, 0);
    z = r(0, 2) + r(2, 0);
  } else if (r(1, 1) >= r(2, 2)) {
    d = r(1, 1) - r(0, 0) - r(2, 2) + T(1);
    w = r(0, 2) - r(2, 0);
    x = r(0, 1) + r(1, 0);
    y = d;
    z = r(1, 2) + r(2, 1);
  } else {
    d = r(2, 2) - r(0, 0) - r(1, 1) + T(1);
    w = r(1, 0) - r(0, 1);
    x = r(0, 2) + r(2, 0);
    y = r(1, 2) + r(2, 1);
    z = d;
  }
  // Entries above ~4e307 (no rotation, but finite) overflow the sums (one
  // test of their sum catches any of them; a spurious overflow of the sum
  // only costs the rescaled recomputation): take
  // the quaternion of R * 2^-e instead (finite, like every answer for finite
  // input; still not a rotation's, see the precondition).
  if (!std::isfinite(scalar_value(d) + scalar_value(w) + scalar_value(x) + scalar_value(y) + scalar_value(z))) {
    const auto largest = max_abs_value(r);
    if (std::isfinite(largest)) return quat_from_matrix(Matrix3<T>(scaled_by_power_of_two(r, -binary_exponent(largest))));
  }
  // 1 / (4 q_i), with the sign that makes w >= 0 (a select rather than a
  // branch: outside the trace branch the sign of w is a coin toss).
  const T scale = (w < T(0) ? T(-0.5) : T(0.5)) / sqrt(d);
  return Quaternion<T>(scale * w, scale * x, scale * y, scale * z);
}

/// Logarithm of a rotation matrix, theta in [0, pi], via quat_from_matrix
/// and log_quat (full precision near 0 and near pi).
template <typename T>
Vector3<T> log(const Matrix3<T>& r) {
  return log_quat(quat_from_matrix(r));
}

namespace detail {
// Coefficients of the Jacobians, each with its series near 0:
//   a = (1 - cos t)/t^2          = 1/2 - t^2/24 + t^4/720 - t^6/40320
//   b = (t - sin t)/t^3          = 1/6 - t^2/120 + t^4/5040 - t^6/362880 + t^8/39916800
//   c = 1/t^2 - (1+cos t)/(2 t sin t) = 1/12 + t^2/720 + t^4/30240 + t^6/1209600 + t^8/47900160
// The series is used for t < 0.1 where b and c lose digits to cancellation;
// above it the cancellation error times |hat(w)|^2 stays below epsilon.
template <typename T>
void jacobian_coefficients(const T& theta_sq, T* a, T* b, T* c) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (theta_sq < T(1e-2)) {
    const T t2 = theta_sq, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
    *a = T(0.5) - t2 / T(24) + t4 / T(720) - t6 / T(40320) + t8 / T(3628800);
    *b = T(1.0 / 6) - t2 / T(120) + t4 / T(5040) - t6 / T(362880) + t8 / T(39916800);
    *c = T(1.0 / 12) + t2 / T(720) + t4 / T(30240) + t6 / T(1209600) + t8 / T(47900160);
  } else {
    const T t = sqrt(theta_sq);
    const T s = sin(t);
    const T half_s = sin(T(0.5) * t);
    *a = T(2) * half_s * half_s / theta_sq;
    *b = (t - s) / (theta_sq * t);
    // (1 + cos t) / sin t = cot(t/2); singular only at t = 2 pi.
    using std::tan;
    *c = (T(1) - T(0.5) * t / tan(T(0.5) * t)) / theta_sq;
  }
}
}  // namespace detail

namespace detail {
/// True when the Jacobian coefficients must be taken in the unit-axis form
/// below: theta^2 above 2^674 (double; 2^77 float), or overflowed. There
/// theta^3 (the divisor of b = (t - sin t) / t^3) would overflow, b would
/// come out 0 and the b [w]_x^2 term, of order 1, would be lost.
template <typename T>
bool jacobian_needs_axis_form(const T& theta_sq) {
  using Real = RealScalarT<T>;
  static const Real kLarge = std::ldexp(Real(1), 2 * std::numeric_limits<Real>::max_exponent / 3 - 8);
  return !(scalar_value(theta_sq) <= kLarge);
}

/// The Jacobians in terms of the unit axis n = w / t, [n]_x and the half
/// angle h = t / 2 (no power of t is formed, and h stays finite even where
/// |w| itself exceeds the largest double, so every finite w works):
///   J_r = I - A [n]_x + B [n]_x^2,  A = a t = (1 - cos t)/t = sin(h)^2 / h,
///                                    B = b t^2 = 1 - sin(t)/t = 1 - sin(h) cos(h) / h,
///   J_r^-1 = I + h [n]_x + C [n]_x^2,  C = c t^2 = 1 - h cot(h);
/// J_l and J_l^-1 flip the sign of the odd term. `inverse` picks C over A, B.
/// C has poles at t = 2 pi k (J_r singular there); an inverse that is not
/// finite (at a pole, or beyond the double range) throws InvalidInput.
template <typename T>
Matrix3<T> jacobian_axis_form(const Vector3<T>& w, bool inverse, bool left) {
  using std::cos;
  using std::sin;
  const int e = binary_exponent(max_abs_value(w));
  const Vector3<T> scaled = scaled_by_power_of_two(w, -e);
  const T scaled_norm = scaled.norm();
  const T h = times_power_of_two(scaled_norm, e - 1);
  const Matrix3<T> k = hat(Vector3<T>(scaled / scaled_norm));
  const T odd_sign = T(left ? 1 : -1) * T(inverse ? -1 : 1);
  const T sin_h = sin(h), cos_h = cos(h);
  if (!inverse) {
    const T a_t = sin_h * (sin_h / h);
    const T b_t2 = T(1) - sin_h * (cos_h / h);
    return Matrix3<T>::Identity() + odd_sign * a_t * k + b_t2 * (k * k);
  }
  const T c_t2 = T(1) - h * (cos_h / sin_h);
  const Matrix3<T> out = Matrix3<T>::Identity() + odd_sign * h * k + c_t2 * (k * k);
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(scalar_value(out.data()[i]))) {
      throw InvalidInput("inverse SO(3) Jacobian: not finite for |w| / 2 = " + format_number(static_cast<double>(scalar_value(h))) +
                         " (at a multiple of pi J_r is singular, or the inverse exceeds the double range)");
    }
  }
  return out;
}
}  // namespace detail

/// Right Jacobian J_r(w): exp(w + d) ~ exp(w) exp(J_r(w) d).
/// J_r = I - a [w]_x + b [w]_x^2 (Sola et al. Eq. 143). Every finite w (huge
/// |w| through the unit-axis form of detail::jacobian_axis_form).
template <typename T>
Matrix3<T> right_jacobian(const Vector3<T>& w) {
  const T theta_sq = w.squaredNorm();
  if (detail::jacobian_needs_axis_form(theta_sq)) return detail::jacobian_axis_form(w, false, false);
  T a, b, c;
  detail::jacobian_coefficients(theta_sq, &a, &b, &c);
  const Matrix3<T> k = hat(w);
  return Matrix3<T>::Identity() - a * k + b * k * k;
}

/// Left Jacobian J_l(w) = J_r(-w) = J_r(w)^T: exp(w + d) ~ exp(J_l(w) d) exp(w).
template <typename T>
Matrix3<T> left_jacobian(const Vector3<T>& w) {
  const T theta_sq = w.squaredNorm();
  if (detail::jacobian_needs_axis_form(theta_sq)) return detail::jacobian_axis_form(w, false, true);
  T a, b, c;
  detail::jacobian_coefficients(theta_sq, &a, &b, &c);
  const Matrix3<T> k = hat(w);
  return Matrix3<T>::Identity() + a * k + b * k * k;
}

/// Inverse right Jacobian: J_r^-1 = I + [w]_x / 2 + c [w]_x^2 (Sola Eq. 144).
/// Defined for theta < 2 pi, so for every rotation vector with theta <= pi;
/// beyond, except at the poles theta = 2 pi k (InvalidInput where the
/// coefficient is not finite).
template <typename T>
Matrix3<T> right_jacobian_inverse(const Vector3<T>& w) {
  const T theta_sq = w.squaredNorm();
  if (detail::jacobian_needs_axis_form(theta_sq)) return detail::jacobian_axis_form(w, true, false);
  T a, b, c;
  detail::jacobian_coefficients(theta_sq, &a, &b, &c);
  const Matrix3<T> k = hat(w);
  return Matrix3<T>::Identity() + T(0.5) * k + c * k * k;
}

/// Inverse left Jacobian: J_l^-1 = I - [w]_x / 2 + c [w]_x^2.
template <typename T>
Matrix3<T> left_jacobian_inverse(const Vector3<T>& w) {
  const T theta_sq = w.squaredNorm();
  if (detail::jacobian_needs_axis_form(theta_sq)) return detail::jacobian_axis_form(w, true, true);
  T a, b, c;
  detail::jacobian_coefficients(theta_sq, &a, &b, &c);
  const Matrix3<T> k = hat(w);
  return Matrix3<T>::Identity() - T(0.5) * k + c * k * k;
}

/// Adjoint of SO(3): Ad_R = R, so that R exp(d) = exp(Ad_R d) R.
template <typename T>
Matrix3<T> adjoint(const Matrix3<T>& r) {
  return r;
}

/// Right plus and minus (docs/conventions.md): R (+) d = R exp(d), A (-) B = log(B^T A).
template <typename T>
Matrix3<T> plus(const Matrix3<T>& r, const Vector3<T>& d) {
  return r * exp(d);
}
template <typename T>
Vector3<T> minus(const Matrix3<T>& a, const Matrix3<T>& b) {
  return log(Matrix3<T>(b.transpose() * a));
}
template <typename T>
Quaternion<T> plus(const Quaternion<T>& q, const Vector3<T>& d) {
  return q * exp_quat(d);
}
template <typename T>
Vector3<T> minus(const Quaternion<T>& a, const Quaternion<T>& b) {
  return log_quat(Quaternion<T>(b.conjugate() * a));
}

}  // namespace so3
}  // namespace rotkit
