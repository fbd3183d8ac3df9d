// Fixed-size Eigen aliases used across rotkit, and the scalar traits that let
// the core templates run on double, float and ceres::Jet alike.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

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

}  // namespace rotkit
