// Closest rotation to a 3x3 matrix, and the rotation test.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/SVD>

#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/types.h"

namespace rotkit {

namespace detail {
/// Throws InvalidInput naming `what` if an entry of M is NaN or infinite;
/// returns the largest |M_ij|.
template <typename T>
RealScalarT<T> checked_max_abs(const Matrix3<T>& m, const std::string& what) {
  const auto largest = max_abs_value(m);
  if (!std::isfinite(largest)) throw InvalidInput(what + ": the matrix has a non-finite entry");
  return largest;
}
}  // namespace detail

/// Singular values closer than this (relative to the largest) count as tied,
/// and a second singular value below it counts as zero: 32 epsilon of T, a
/// few times the backward error of the Jacobi SVD.
template <typename T>
RealScalarT<T> degenerate_singular_value_tolerance() {
  return RealScalarT<T>(32) * epsilon<T>();
}

/// The rotation nearest to M in the Frobenius norm (Wahba/Kabsch projection):
/// M = U S V^T, R = U diag(1, 1, det(U V^T)) V^T (Umeyama 1991, Lemma).
/// Unique exactly when rank(M) >= 2 and, for det(M) < 0, the two smallest
/// singular values differ (s2 > s3): otherwise a whole family of rotations is
/// equally near (the zero matrix: all of SO(3); diag(1, 1, -1): every
/// half-turn about an axis in the xy-plane), and this throws DegenerateInput
/// instead of returning one of them as if it were the answer. Ties and zeros
/// are judged relative to the largest singular value
/// (degenerate_singular_value_tolerance). Throws InvalidInput for NaN/Inf
/// entries. Scale free: M is first scaled by a power of two (exact), so
/// 1e-300 R and 1e300 R both give R.
template <typename T>
Matrix3<T> closest_rotation(const Matrix3<T>& m) {
  const auto largest = detail::checked_max_abs(m, "closest_rotation");
  if (!(largest > 0)) {
    throw DegenerateInput("closest_rotation: the zero matrix has no closest rotation (every rotation is equally near)");
  }
  const Matrix3<T> scaled = scaled_by_power_of_two(m, -binary_exponent(largest));
  const Eigen::JacobiSVD<Matrix3<T>> svd(scaled, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Matrix3<T> u = svd.matrixU();
  const Matrix3<T> v = svd.matrixV();
  const Vector3<T> sv = svd.singularValues();  // descending
  const auto s1 = scalar_value(sv[0]), s2 = scalar_value(sv[1]), s3 = scalar_value(sv[2]);
  const auto tol = degenerate_singular_value_tolerance<T>() * s1;
  if (s2 <= tol) {
    throw DegenerateInput("closest_rotation: the matrix has rank < 2 (singular values " + format_number(s1) + ", " +
                          format_number(s2) + ", " + format_number(s3) +
                          " relative), so its closest rotation is not unique");
  }
  const bool flip = scalar_value((u * v.transpose()).determinant()) < 0;
  if (flip && s2 - s3 <= tol) {
    throw DegenerateInput("closest_rotation: det(M) < 0 and the two smallest singular values tie (" +
                          format_number(s2) + ", " + format_number(s3) +
                          " relative), so its closest rotation is not unique");
  }
  const Vector3<T> d(T(1), T(1), flip ? T(-1) : T(1));
  return u * d.asDiagonal() * v.transpose();
}

/// Orthogonal polar factor of M by Higham's scaled Newton iteration
/// X <- (g X + X^-T / g) / 2. It equals closest_rotation() when det(M) > 0;
/// when det(M) <= 0 the polar factor is a reflection (or undefined), and this
/// throws InvalidInput rather than return a non-rotation; DegenerateInput
/// when M is singular to working precision (det of M / 2^e at most 16 eps,
/// with 2^e <= max |M_ij| < 2^(e+1)). NaN/Inf entries throw InvalidInput.
template <typename T>
Matrix3<T> closest_rotation_polar(const Matrix3<T>& m, int max_iterations = 100) {
  using std::abs;
  using std::pow;
  using std::sqrt;
  const auto largest = detail::checked_max_abs(m, "closest_rotation_polar");
  // The polar factor of c M is that of M for c > 0: iterate on M / 2^e so
  // that neither the inverse nor the norms over- or underflow.
  const Matrix3<T> scaled = largest > 0 ? scaled_by_power_of_two(m, -binary_exponent(largest)) : m;
  const auto det = scalar_value(scaled.determinant());
  if (!(det > 0)) {
    throw InvalidInput("closest_rotation_polar: det(M) <= 0, the polar factor is not a rotation");
  }
  if (det <= 16 * epsilon<T>()) {
    throw DegenerateInput("closest_rotation_polar: M is singular to working precision");
  }
  Matrix3<T> x = scaled;
  for (int it = 0; it < max_iterations; ++it) {
    const Matrix3<T> x_inv_t = x.inverse().transpose();
    // Frobenius-norm scaling (Higham 1986) speeds the first steps.
    const T g = sqrt(x_inv_t.norm() / x.norm());
    const Matrix3<T> next = T(0.5) * (g * x + x_inv_t / g);
    const T change = (next - x).norm();
    x = next;
    if (change < T(8) * T(epsilon<T>())) break;
  }
  return x;
}

/// Gram-Schmidt orthonormalization of the columns of M, in order: the first
/// column's direction is kept exactly, the third is c1 x c2 (so det = +1).
/// Cheap and biased toward the first column; not the Frobenius-nearest
/// rotation (use closest_rotation for that). Throws DegenerateInput for rank
/// < 2 (first column zero, or the second parallel to it within 8 eps
/// relative), InvalidInput for NaN/Inf. Scale free (norms without overflow).
template <typename T>
Matrix3<T> closest_rotation_gram_schmidt(const Matrix3<T>& m_in) {
  const auto largest = detail::checked_max_abs(m_in, "closest_rotation_gram_schmidt");
  // The result is invariant to scaling M: work on M / 2^e so that the dot
  // product below cannot overflow.
  const Matrix3<T> m = largest > 0 ? scaled_by_power_of_two(m_in, -binary_exponent(largest)) : m_in;
  const Vector3<T> m1 = m.col(0), m2 = m.col(1);
  if (!(max_abs_value(m1) > 0)) throw DegenerateInput("closest_rotation_gram_schmidt: first column is zero");
  const Vector3<T> c1 = normalized_scale_free(m1);
  Vector3<T> c2 = m2 - c1 * c1.dot(m2);
  if (!(scalar_value(norm_scale_free(c2)) > 8 * epsilon<T>() * scalar_value(norm_scale_free(m2)))) {
    throw DegenerateInput("closest_rotation_gram_schmidt: the first two columns are parallel");
  }
  c2 = normalized_scale_free(c2);
  // Second pass ("twice is enough", Parlett 1980 / Giraud et al. 2005): when
  // m2 is nearly parallel to c1 the first subtraction cancels, leaving c2
  // off orthogonal by eps |m2| / n2; one more projection restores it to eps.
  c2 = normalized_scale_free(Vector3<T>(c2 - c1 * c1.dot(c2)));
  Matrix3<T> r;
  r.col(0) = c1;
  r.col(1) = c2;
  r.col(2) = c1.cross(c2);
  return r;
}

/// Default tolerance of is_rotation for matrices read from users (rounding
/// noise of text with 6+ significant digits passes).
inline constexpr double kRotationTolerance = 1e-6;

/// The default tolerance for scalar T: kRotationTolerance, widened to 128
/// units of T's epsilon when that is larger (float: 1.5e-5), so that a
/// rotation computed in T (rounding ~ 10 eps in ||M^T M - I||_F) passes.
template <typename T>
double default_rotation_tolerance() {
  return std::max(kRotationTolerance, 128.0 * static_cast<double>(epsilon<T>()));
}

namespace detail {
/// The facts is_rotation and checked_rotation judge, measured so that no
/// product overflows: entries above 2 (a rotation's are at most 1, and
/// with a tolerance below 1 at most sqrt(2)) are reported as such before
/// M^T M is formed; det is taken of M / 2^e and scaled back.
struct RotationTest {
  enum class Failure { none, non_finite, det_not_positive, too_large, not_orthonormal };
  Failure failure = Failure::none;
  double largest = 0, det = 0, ortho = 0;
};
template <typename T>
RotationTest test_rotation(const Matrix3<T>& m, double tolerance) {
  RotationTest out;
  out.largest = static_cast<double>(max_abs_value(m));
  if (!std::isfinite(out.largest)) {
    out.failure = RotationTest::Failure::non_finite;
    return out;
  }
  const int e = binary_exponent(out.largest);
  const double scaled_det = static_cast<double>(scalar_value(Matrix3<T>(scaled_by_power_of_two(m, -e)).determinant()));
  out.det = times_power_of_two(times_power_of_two(times_power_of_two(scaled_det, e), e), e);
  // A rank-deficient matrix or a reflection is never a rotation, whatever
  // the tolerance.
  if (!(scaled_det > 0)) {
    out.failure = RotationTest::Failure::det_not_positive;
    return out;
  }
  if (!(out.largest <= 2.0)) {
    out.failure = RotationTest::Failure::too_large;
    return out;
  }
  out.ortho = static_cast<double>(scalar_value((m.transpose() * m - Matrix3<T>::Identity()).norm()));
  if (!(out.ortho <= tolerance) || !(std::abs(out.det - 1.0) <= tolerance)) {
    out.failure = RotationTest::Failure::not_orthonormal;
  }
  return out;
}
}  // namespace detail

/// True when every entry is finite, det(M) > 0, ||M^T M - I||_F <= tolerance
/// and |det(M) - 1| <= tolerance. The tolerance must be in [0, 1)
/// (kMaxUnitTolerance in quaternion.h): a larger one is refused with
/// InvalidInput, because it would let the zero matrix or a reflection pass.
/// Whatever the tolerance, det(M) <= 0 (singular, reflection) is never a
/// rotation. No overflow for huge entries (they are simply not a rotation).
template <typename T>
bool is_rotation(const Matrix3<T>& m, double tolerance = default_rotation_tolerance<T>()) {
  check_unit_tolerance(tolerance, "is_rotation");
  return detail::test_rotation(m, tolerance).failure == detail::RotationTest::Failure::none;
}

/// For input that claims to be a rotation: throws InvalidInput saying which
/// test failed (non-finite, det <= 0, not orthonormal), else returns the
/// nearest rotation (removing the rounding noise). `what` names the input.
/// The tolerance must be in [0, 1), as for is_rotation.
template <typename T>
Matrix3<T> checked_rotation(const Matrix3<T>& m, double tolerance = default_rotation_tolerance<T>(),
                            const std::string& what = "matrix") {
  // The message is built only on failure (see checked_unit_quaternion).
  if (!(tolerance >= 0.0 && tolerance < kMaxUnitTolerance)) check_unit_tolerance(tolerance, what + " rotation check");
  using Failure = detail::RotationTest::Failure;
  const detail::RotationTest test = detail::test_rotation(m, tolerance);
  switch (test.failure) {
    case Failure::none:
      return closest_rotation(m);
    case Failure::non_finite:
      throw InvalidInput(what + " has a non-finite entry");
    case Failure::det_not_positive:
      if (test.det < 0) throw InvalidInput(what + " has det " + format_number(test.det) + " < 0 (a reflection)");
      throw InvalidInput(what + " has det " + format_number(test.det) + " (singular), not a rotation");
    case Failure::too_large:
      throw InvalidInput(what + " is not orthonormal: it has an entry of magnitude " + format_number(test.largest) +
                         " (a rotation's are at most 1)");
    case Failure::not_orthonormal:
      break;
  }
  throw InvalidInput(what + " is not orthonormal: ||M^T M - I|| = " + format_number(test.ortho) + ", det " +
                     format_number(test.det) + " (tolerance " + format_number(tolerance) + ")");
}

}  // namespace rotkit
