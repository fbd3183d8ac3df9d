// Fixed-size Eigen aliases used across rotkit, and the scalar traits that let
// the core templates run on double, float and ceres::Jet alike.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

namespace rotkit {

template <typename T> using Vector3 = Eigen::Matrix<T, 3, 1>;
template <typename T> using Vector4 = Eigen::Matrix<T, 4, 1>;
template <typename T> using Matrix3 = Eigen::Matrix<T, 3, 3>;
template <typename T> using Matrix4 = Eigen::Matrix<T, 4, 4>;
template <typename T> using Matrix3X = Eigen::Matrix<T, 3, Eigen::Dynamic>;
/// Unit quaternion, Hamilton convention. Eigen stores it as x, y, z, w; use
/// the named conversions in quaternion.h at every buffer boundary.
template <typename T> using Quaternion = Eigen::Quaternion<T>;

/// The real number type beneath a scalar: double for double and for
/// ceres::Jet<double, N> (detected through Jet's scalar part `a`).
template <typename T, typename = void>
struct RealScalar {
  using type = T;
};
template <typename T>
struct RealScalar<T, std::void_t<decltype(std::declval<T>().a)>> {
  using type = typename RealScalar<std::decay_t<decltype(std::declval<T>().a)>>::type;
};
template <typename T> using RealScalarT = typename RealScalar<T>::type;

/// Machine epsilon of the real scalar beneath T.
template <typename T>
constexpr RealScalarT<T> epsilon() {
  return std::numeric_limits<RealScalarT<T>>::epsilon();
}

/// pi in the real scalar beneath T.
template <typename T>
constexpr RealScalarT<T> pi() {
  return static_cast<RealScalarT<T>>(3.141592653589793238462643383279502884L);
}

/// Unit conversions, named for what they multiply: angle_rad = angle_deg *
/// kRadiansPerDegree, angle_deg = angle_rad * kDegreesPerRadian. (One name
/// per direction: a bare `kDeg` has meant either in different files.)
inline constexpr double kRadiansPerDegree = 3.141592653589793238462643383279502884 / 180.0;
inline constexpr double kDegreesPerRadian = 180.0 / 3.141592653589793238462643383279502884;

/// The scalar part of T as a plain real (the value of a Jet, the number itself
/// otherwise); used to take branches and to report, never inside derivatives.
template <typename T>
RealScalarT<T> scalar_value(const T& x) {
  if constexpr (std::is_same_v<RealScalarT<T>, T>) {
    return x;
  } else {
    return scalar_value(x.a);
  }
}


// ---- scale-free helpers ------------------------------------------------------
//
// Squaring a component overflows above ~1.3e154 and underflows below ~1.5e-154
// in double (1.8e19 / 1.1e-19 in float), so every norm of user input is taken
// after an exact rescaling by a power of two (x * 2^-e changes no significand
// bit). The branch is on the scalar value, so Jets keep their derivatives
// (the factor is a constant).

/// Largest |x_i| of a fixed-size vector or matrix, as a plain real (NaN if
/// any entry is NaN, inf if any is infinite).
template <typename Derived>
RealScalarT<typename Derived::Scalar> max_abs_value(const Eigen::MatrixBase<Derived>& x) {
  using Real = RealScalarT<typename Derived::Scalar>;
  Real m = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const Real a = std::abs(scalar_value(x.derived().coeff(i)));
    if (std::isnan(a)) return a;
    if (a > m) m = a;
  }
  return m;
}

/// True when squares of magnitudes up to m (and down to m * 2^-8) can be
/// summed in the real type without over- or underflow: m in [2^-B, 2^B] with
/// B = max_exponent / 2 - 8 (504 for double, 56 for float).
template <typename Real>
bool in_square_safe_range(Real m) {
  constexpr int kBound = std::numeric_limits<Real>::max_exponent / 2 - 8;
  static const Real kHigh = std::ldexp(Real(1), kBound);
  static const Real kLow = std::ldexp(Real(1), -kBound);
  return m >= kLow && m <= kHigh;
}

/// The exponent e with 2^e <= m < 2^(e+1) for finite m > 0 (0 otherwise).
template <typename Real>
int binary_exponent(Real m) {
  if (!(m > 0) || !std::isfinite(m)) return 0;
  return std::ilogb(m);
}

/// x * 2^e, exact (two factors, so that each is representable for every
/// exponent of a finite number, subnormals included).
template <typename T>
T times_power_of_two(const T& x, int e) {
  using Real = RealScalarT<T>;
  const int e1 = e / 2;
  return (x * std::ldexp(Real(1), e1)) * std::ldexp(Real(1), e - e1);
}
/// Every entry of a fixed-size vector or matrix times 2^e, exact.
template <typename Derived>
typename Derived::PlainObject scaled_by_power_of_two(const Eigen::MatrixBase<Derived>& x, int e) {
  using Real = RealScalarT<typename Derived::Scalar>;
  const int e1 = e / 2;
  const typename Derived::PlainObject half_way = x * std::ldexp(Real(1), e1);
  return half_way * std::ldexp(Real(1), e - e1);
}

/// Euclidean norm without over- or underflow for every finite input
/// (subnormal to the largest double): sqrt(sum x_i^2) after scaling by a
/// power of two when the magnitudes are outside the square-safe range; the
/// plain norm otherwise (same bits as Eigen's norm()).
template <typename Derived>
typename Derived::Scalar norm_scale_free(const Eigen::MatrixBase<Derived>& x) {
  using std::sqrt;
  const auto m = max_abs_value(x);
  if (in_square_safe_range(m) || !(m > 0) || !std::isfinite(m)) return x.norm();
  const int e = binary_exponent(m);
  using Scalar = typename Derived::Scalar;
  const Scalar scaled_norm = scaled_by_power_of_two(x, -e).norm();
  return times_power_of_two(scaled_norm, e);
}

/// x / |x| for any finite non-zero x, subnormal to the largest double: the
/// quotient is taken of x * 2^-e (exact) by its norm, so it is unit to
/// rounding even where |x| itself would be subnormal (and lose bits) or
/// overflow. Returns x unchanged when x is zero or not finite.
template <typename Derived>
typename Derived::PlainObject normalized_scale_free(const Eigen::MatrixBase<Derived>& x) {
  const auto m = max_abs_value(x);
  if (!(m > 0) || !std::isfinite(m)) return x;
  if (in_square_safe_range(m)) return x / x.norm();
  const typename Derived::PlainObject scaled = scaled_by_power_of_two(x, -binary_exponent(m));
  return scaled / scaled.norm();
}

/// a reduced to (-period/2, period/2] modulo period, exactly (std::remainder is
/// exact: the result is a - n * period with n the nearest integer, computed
/// without rounding). For a Jet the value is reduced and the derivatives are
/// kept (d/da of the reduction is 1). Use with an exactly representable
/// period (360 degrees); for radians use reduce_angle_rad.
template <typename T>
T remainder_exact(const T& a, RealScalarT<T> period) {
  if constexpr (std::is_same_v<RealScalarT<T>, T>) {
    T r = std::remainder(a, period);
    if (r == -period / 2) r = period / 2;  // into (-p/2, p/2]
    return r;
  } else {
    T out = a;
    out.a = remainder_exact(a.a, period);
    return out;
  }
}

/// An angle in radians reduced to [-pi, pi] modulo the true 2 pi (not the
/// rounded double 2 pi: std::remainder(a, 2 * M_PI) is exact arithmetic but
/// with a period off by 2.4e-16, so for |a| = 1e300 it returns an arbitrary
/// angle). atan2(sin a, cos a): glibc's sin and cos reduce their argument
/// against pi to full precision for every finite a (Payne-Hanek), so this is
/// the exact reduction to within an ulp of pi. Angles already in [-pi, pi] are
/// returned unchanged. For a Jet the derivative is 1, as it must be.
template <typename T>
T reduce_angle_rad(const T& a) {
  using std::atan2;
  using std::cos;
  using std::sin;
  const auto v = scalar_value(a);
  if (v >= -pi<T>() && v <= pi<T>()) return a;
  if constexpr (std::is_same_v<RealScalarT<T>, T>) {
    return atan2(sin(a), cos(a));
  } else {
    T out = a;
    out.a = reduce_angle_rad(a.a);
    return out;
  }
}

}  // namespace rotkit
