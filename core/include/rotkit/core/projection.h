// Closest rotation to a 3x3 matrix, and the rotation test.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/SVD>

#include "rotkit/core/error.h"
#include "rotkit/core/types.h"

namespace rotkit {

/// The rotation nearest to M in the Frobenius norm (Wahba/Kabsch projection):
/// M = U S V^T, R = U diag(1, 1, det(U V^T)) V^T. Defined for every finite M;
/// for rank < 2 the answer is not unique and one of the minimizers is returned.
template <typename T>
Matrix3<T> closest_rotation(const Matrix3<T>& m) {
  const Eigen::JacobiSVD<Matrix3<T>> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Matrix3<T> u = svd.matrixU();
  const Matrix3<T> v = svd.matrixV();
  Vector3<T> d(T(1), T(1), (u * v.transpose()).determinant() < T(0) ? T(-1) : T(1));
  return u * d.asDiagonal() * v.transpose();
}

/// Orthogonal polar factor of M by Higham's scaled Newton iteration
/// X <- (g X + X^-T / g) / 2. It equals closest_rotation() when det(M) > 0;
/// when det(M) <= 0 the polar factor is a reflection (or undefined), and this
/// throws InvalidInput rather than return a non-rotation.
template <typename T>
Matrix3<T> closest_rotation_polar(const Matrix3<T>& m, int max_iterations = 100) {
  using std::abs;
  using std::pow;
  using std::sqrt;
  if (!(m.determinant() > T(0))) {
    throw InvalidInput("closest_rotation_polar: det(M) <= 0, the polar factor is not a rotation");
  }
  Matrix3<T> x = m;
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
/// rotation (use closest_rotation for that). Throws for rank < 2.
template <typename T>
Matrix3<T> closest_rotation_gram_schmidt(const Matrix3<T>& m) {
  Vector3<T> c1 = m.col(0);
  const T n1 = c1.norm();
  if (!(n1 > T(0))) throw InvalidInput("closest_rotation_gram_schmidt: first column is zero");
  c1 /= n1;
  Vector3<T> c2 = m.col(1) - c1 * c1.dot(m.col(1));
  const T n2 = c2.norm();
  if (!(n2 > T(0))) {
    throw InvalidInput("closest_rotation_gram_schmidt: the first two columns are parallel");
  }
  c2 /= n2;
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

/// True when every entry is finite, ||M^T M - I||_F <= tolerance and
/// |det(M) - 1| <= tolerance.
template <typename T>
bool is_rotation(const Matrix3<T>& m, double tolerance = default_rotation_tolerance<T>()) {
  using std::abs;
  using std::isfinite;
  for (int n = 0; n < 9; ++n) {
    if (!isfinite(static_cast<double>(scalar_value(m.data()[n])))) return false;
  }
  const double ortho = static_cast<double>(scalar_value((m.transpose() * m - Matrix3<T>::Identity()).norm()));
  const double det = static_cast<double>(scalar_value(m.determinant()));
  return ortho <= tolerance && abs(det - 1.0) <= tolerance;
}

/// For input that claims to be a rotation: throws InvalidInput saying which
/// test failed (non-finite, det < 0, not orthonormal), else returns the
/// nearest rotation (removing the rounding noise). `what` names the input.
template <typename T>
Matrix3<T> checked_rotation(const Matrix3<T>& m, double tolerance = default_rotation_tolerance<T>(),
                            const std::string& what = "matrix") {
  using std::abs;
  using std::isfinite;
  for (int n = 0; n < 9; ++n) {
    if (!isfinite(static_cast<double>(scalar_value(m.data()[n])))) {
      throw InvalidInput(what + " has a non-finite entry");
    }
  }
  const double det = static_cast<double>(scalar_value(m.determinant()));
  if (det < 0) throw InvalidInput(what + " has det " + format_number(det) + " < 0 (a reflection)");
  const double ortho = static_cast<double>(scalar_value((m.transpose() * m - Matrix3<T>::Identity()).norm()));
  if (ortho > tolerance || abs(det - 1.0) > tolerance) {
    throw InvalidInput(what + " is not orthonormal: ||M^T M - I|| = " + format_number(ortho) +
                       " (tolerance " + format_number(tolerance) + ")");
  }
  return closest_rotation(m);
}

}  // namespace rotkit
