// Unit quaternions at interfaces: named component orders, the canonical sign,
// checked normalization.
//
// Hamilton convention, q = (w, x, y, z) = (cos(theta/2), sin(theta/2) n).
// Eigen stores x, y, z, w but its constructor takes (w, x, y, z): rotkit never
// passes raw buffers between the two; use from_buffer / to_buffer with an
// explicit QuatOrder.
#pragma once

#include <cmath>
#include <string>
#include <string_view>

#include "rotkit/core/error.h"
#include "rotkit/core/types.h"

namespace rotkit {

/// Component order of a quaternion stored as four numbers.
enum class QuatOrder { wxyz, xyzw };

/// Parses "wxyz" or "xyzw"; throws InvalidInput otherwise.
QuatOrder parse_quat_order(std::string_view name);
const char* to_string(QuatOrder order);

/// Reads four numbers in the given order. No normalization.
template <typename T>
Quaternion<T> quat_from_buffer(const T* data, QuatOrder order) {
  return order == QuatOrder::wxyz ? Quaternion<T>(data[0], data[1], data[2], data[3])
                                  : Quaternion<T>(data[3], data[0], data[1], data[2]);
}

/// Writes four numbers in the given order.
template <typename T>
void quat_to_buffer(const Quaternion<T>& q, T* out, QuatOrder order) {
  if (order == QuatOrder::wxyz) {
    out[0] = q.w(); out[1] = q.x(); out[2] = q.y(); out[3] = q.z();
  } else {
    out[0] = q.x(); out[1] = q.y(); out[2] = q.z(); out[3] = q.w();
  }
}

/// (w, x, y, z) as a 4-vector.
template <typename T>
Vector4<T> to_wxyz(const Quaternion<T>& q) {
  return Vector4<T>(q.w(), q.x(), q.y(), q.z());
}
/// (x, y, z, w) as a 4-vector (Eigen's storage order, ROS, scipy, TUM).
template <typename T>
Vector4<T> to_xyzw(const Quaternion<T>& q) {
  return Vector4<T>(q.x(), q.y(), q.z(), q.w());
}
template <typename T>
Quaternion<T> from_wxyz(const Vector4<T>& v) {
  return Quaternion<T>(v[0], v[1], v[2], v[3]);
}
template <typename T>
Quaternion<T> from_xyzw(const Vector4<T>& v) {
  return Quaternion<T>(v[3], v[0], v[1], v[2]);
}

/// The canonical representative of {q, -q}: w > 0, or for w == 0 the first
/// non-zero of x, y, z positive (CONVENTIONS.md). Every rotkit output is
/// canonical.
template <typename T>
Quaternion<T> canonical(const Quaternion<T>& q) {
  // Multiply by +-1 (exact) instead of branching on the flip: for random
  // rotations the sign is a coin toss and a branch would mispredict.
  T sign;
  if (q.w() != T(0)) {
    sign = q.w() < T(0) ? T(-1) : T(1);
  } else if (q.x() != T(0)) {
    sign = q.x() < T(0) ? T(-1) : T(1);
  } else if (q.y() != T(0)) {
    sign = q.y() < T(0) ? T(-1) : T(1);
  } else {
    sign = q.z() < T(0) ? T(-1) : T(1);
  }
  return Quaternion<T>(sign * q.w(), sign * q.x(), sign * q.y(), sign * q.z());
}

/// Default tolerance on | |q| - 1 | for quaternions read from users: rounding
/// noise from text files with 6+ significant digits passes and is projected;
/// anything farther from unit norm is not taken as a rotation.
inline constexpr double kUnitNormTolerance = 1e-6;

/// Returns q / |q|. Throws InvalidInput if q has a NaN/Inf component or zero
/// norm. `what` names the input in the message.
template <typename T>
Quaternion<T> normalize_quaternion(const Quaternion<T>& q, const std::string& what = "quaternion") {
  using std::isfinite;
  for (int i = 0; i < 4; ++i) {
    if (!isfinite(scalar_value(q.coeffs()[i]))) {
      throw InvalidInput(what + " has a non-finite component");
    }
  }
  Quaternion<T> out = q;
  T n = out.coeffs().norm();
  if (!(scalar_value(n) > 0) || !isfinite(scalar_value(n))) {
    // The sum of squares under- or overflowed (components below ~1e-154 or
    // above ~1e154 in double): rescale by the largest magnitude first.
    using std::abs;
    T largest = T(0);
    for (int i = 0; i < 4; ++i) {
      if (scalar_value(abs(out.coeffs()[i])) > scalar_value(largest)) largest = abs(out.coeffs()[i]);
    }
    if (!(scalar_value(largest) > 0)) throw InvalidInput(what + " has zero norm");
    out.coeffs() /= largest;
    n = out.coeffs().norm();
  }
  out.coeffs() /= n;
  return out;
}

/// As normalize_quaternion, and also throws when | |q| - 1 | > tolerance:
/// for input that claims to be a unit quaternion.
template <typename T>
Quaternion<T> checked_unit_quaternion(const Quaternion<T>& q, double tolerance = kUnitNormTolerance,
                                      const std::string& what = "quaternion") {
  const Quaternion<T> unit = normalize_quaternion(q, what);
  const double n = static_cast<double>(scalar_value(q.coeffs().norm()));
  if (std::abs(n - 1.0) > tolerance) {
    throw InvalidInput(what + " has norm " + format_number(n) + ", not 1 (tolerance " +
                       format_number(tolerance) + ")");
  }
  return unit;
}

}  // namespace rotkit
