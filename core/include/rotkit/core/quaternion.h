// Unit quaternions at interfaces: named component orders, the canonical sign,
// checked normalization.
//
// Hamilton convention, q = (w, x, y, z) = (cos(theta/2), sin(theta/2) n).
// Eigen stores x, y, z, w but its constructor takes (w, x, y, z): rotkit never
// passes raw buffers between the two; use from_buffer / to_buffer with an
// explicit QuatOrder.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>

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
/// non-zero of x, y, z positive (docs/conventions.md). Every rotkit output is
/// canonical.
template <typename T>
Quaternion<T> canonical(const Quaternion<T>& q) {
  // Multiply by +-1 (exact) instead of branching on the flip: for random
  // rotations the sign is a coin toss and a branch would mispredict. The
  // leading non-zero component is picked by selects, then tested once: an
  // if-chain testing the sign inside each arm compiled to branches (GCC 12
  // -O3, 1e5 random quaternions: 5.5 ns each, against 2.8 ns this way).
  const T lead = q.w() != T(0) ? q.w() : (q.x() != T(0) ? q.x() : (q.y() != T(0) ? q.y() : q.z()));
  const T sign = lead < T(0) ? T(-1) : T(1);
  return Quaternion<T>(sign * q.w(), sign * q.x(), sign * q.y(), sign * q.z());
}

/// Default tolerance on | |q| - 1 | for quaternions read from users: rounding
/// noise from text files with 6+ significant digits passes and is projected;
/// anything farther from unit norm is not taken as a rotation.
inline constexpr double kUnitNormTolerance = 1e-6;

/// |q|^2 within this of 1 counts as unit norm to rounding: a unit
/// quaternion's components, rounded to doubles, give |q|^2 = 1 to a few ulp,
/// so such a sample is used as it is (no division by |q|^2, no normalized
/// copy). One bound for every reader of samples (the accumulators, the batch
/// means' preparation, the Python bindings), so they agree on which samples
/// are already unit.
inline constexpr double kUnitNormToRounding = 4 * std::numeric_limits<double>::epsilon();

/// Largest accepted tolerance of every "is this a unit quaternion / rotation
/// matrix" test (checked_unit_quaternion, is_rotation, checked_rotation, the
/// unit-axis check of axis-angle input): tolerances must lie in [0, 1).
/// Why 1: | |q| - 1 | <= tol < 1 implies |q| > 0, and for matrices
/// |det M - 1| <= tol < 1 implies det M > 0 and ||M^T M - I||_F <= tol < 1
/// implies every singular value is in (0, sqrt 2): full rank, no reflection.
/// At 1 or above the test would accept the zero quaternion, the zero matrix
/// or a reflection, so such a tolerance is refused rather than clamped: a
/// caller asking for "anything goes" gets told, not a silently different test.
inline constexpr double kMaxUnitTolerance = 1.0;

/// Throws InvalidInput unless 0 <= tolerance < kMaxUnitTolerance (NaN is
/// refused too). `what` names the test in the message.
inline void check_unit_tolerance(double tolerance, const std::string& what) {
  if (!(tolerance >= 0.0 && tolerance < kMaxUnitTolerance)) {
    throw InvalidInput(what + ": tolerance " + format_number(tolerance) +
                       " is outside [0, 1): at 1 or above the test would accept zero, singular or "
                       "reflected input as a rotation");
  }
}

namespace detail {
/// q / |q| for a finite q of largest component `largest` > 0: scaled by a
/// power of two first (exact) when its squares would under- or overflow.
template <typename T, typename Largest>
Quaternion<T> unit_of_finite(const Quaternion<T>& q, const Largest& largest) {
  Quaternion<T> out = q;
  if (!in_square_safe_range(largest)) out.coeffs() = scaled_by_power_of_two(q.coeffs(), -binary_exponent(largest));
  out.coeffs() /= out.coeffs().norm();
  return out;
}

/// The accepting path of checked_unit_quaternion, without any message: true
/// with *unit = q / |q| when q is finite, non-zero and | |q| - 1 | <= tolerance.
template <typename T>
bool unit_within_tolerance(const Quaternion<T>& q, double tolerance, Quaternion<T>* unit) {
  using std::isfinite;
  for (int i = 0; i < 4; ++i) {
    if (!isfinite(scalar_value(q.coeffs()[i]))) return false;
  }
  const auto largest = max_abs_value(q.coeffs());
  if (!(largest > 0)) return false;
  const double n = static_cast<double>(scalar_value(norm_scale_free(q.coeffs())));
  if (!(std::abs(n - 1.0) <= tolerance)) return false;
  *unit = unit_of_finite(q, largest);
  return true;
}
}  // namespace detail

/// Returns q / |q|. Throws InvalidInput if q has a NaN/Inf component or zero
/// norm. `what` names the input in the message. Scale free: components of
/// any finite magnitude (1e-300, subnormal, 1e300) are first scaled by a
/// power of two (exact), so (1e-300, 0, 0, 0) normalizes to the identity.
template <typename T>
Quaternion<T> normalize_quaternion(const Quaternion<T>& q, const std::string& what = "quaternion") {
  using std::isfinite;
  for (int i = 0; i < 4; ++i) {
    if (!isfinite(scalar_value(q.coeffs()[i]))) {
      throw InvalidInput(what + " has a non-finite component");
    }
  }
  const auto largest = max_abs_value(q.coeffs());
  if (!(largest > 0)) throw InvalidInput(what + " has zero norm");
  return detail::unit_of_finite(q, largest);
}

/// As normalize_quaternion, and also throws when | |q| - 1 | > tolerance:
/// for input that claims to be a unit quaternion. The norm is measured scale
/// free (1e-300 is reported as 1e-300, not 0). The tolerance must be in
/// [0, 1) (check_unit_tolerance): with it, a quaternion of norm 0 or 1e-300
/// is never accepted. No message is built unless the check fails (this runs
/// once per row of a file or an array).
template <typename T>
Quaternion<T> checked_unit_quaternion(const Quaternion<T>& q, double tolerance = kUnitNormTolerance,
                                      const std::string& what = "quaternion") {
  if (!(tolerance >= 0.0 && tolerance < kMaxUnitTolerance)) check_unit_tolerance(tolerance, what + " unit-norm check");
  Quaternion<T> unit;
  if (detail::unit_within_tolerance(q, tolerance, &unit)) return unit;
  normalize_quaternion(q, what);  // throws for a non-finite or zero q
  const double n = static_cast<double>(scalar_value(norm_scale_free(q.coeffs())));
  throw InvalidInput(what + " has norm " + format_number(n) + ", not 1 (tolerance " + format_number(tolerance) + ")");
}

/// The same with the name made by `what()` (a callable returning a
/// std::string) only when the check fails: for callers whose name costs a
/// string per call ("quaternions[17]"). Same result, same messages.
template <typename T, typename MakeName,
          typename = std::enable_if_t<std::is_invocable_r_v<std::string, MakeName&>>>
Quaternion<T> checked_unit_quaternion(const Quaternion<T>& q, double tolerance, MakeName&& what) {
  Quaternion<T> unit;
  if (tolerance >= 0.0 && tolerance < kMaxUnitTolerance && detail::unit_within_tolerance(q, tolerance, &unit)) {
    return unit;
  }
  return checked_unit_quaternion(q, tolerance, std::string(what()));
}

}  // namespace rotkit
