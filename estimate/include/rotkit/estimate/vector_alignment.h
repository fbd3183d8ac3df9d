// scipy's Rotation.align_vectors (behind rotkit.Rotation.align_vectors): the
// rotation C minimizing sum_i w_i |a_i - C b_i|^2 (Wahba's problem with
// target a, source b, vectors NOT normalized: their lengths weight the pairs,
// as scipy), with scipy's outputs. Unlike wahba.h's solvers (unit directions,
// canonical quaternion, FitResult), this keeps scipy's conventions exactly:
// the quaternion has the sign of scipy's from_matrix (Shepperd's pivot
// positive), rssd is sqrt of the minimized sum, the sensitivity is scipy's.
// Inputs are n rows of 3 (a, b) and n weights, read in place; the caller has
// checked shapes, finiteness and weights (scipy's messages).
#pragma once

#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rotkit {
namespace estimate {

struct VectorAlignment {
  Eigen::Quaterniond rotation;  ///< C: a ~ C b, scipy's sign (not canonical)
  double rssd = 0;              ///< sqrt(sum_i w_i |a_i - C b_i|^2)
  /// scipy's sensitivity matrix (Markley's covariance up to the noise
  /// variance): mean(w) / zeta (kappa I + B B^T), B = sum w a b^T with
  /// singular values s (the smallest negated when det B < 0),
  /// zeta = (s0+s1)(s1+s2)(s2+s0), kappa = s0 s1 + s1 s2 + s2 s0. Zero for
  /// the primary solve.
  Eigen::Matrix3d sensitivity = Eigen::Matrix3d::Zero();
  /// s1 + s2 < 1e-16 s0: fewer than two independent directions, C not unique
  /// (scipy warns).
  bool poorly_defined = false;
};

/// Kabsch / Markley (1988) SVD of B = sum w_i a_i b_i^T (n >= 1):
/// C = U diag(1, 1, det U V^T) V^T, then one Newton step on SO(3) that
/// makes C^T B symmetric to rounding (the SVD's singular vectors carry an
/// error ~ eps s0 / (s1 - s2) under weights over many orders of magnitude),
/// taken only when the problem is well defined and the step is < 1e-6 rad.
/// rssd from the residuals (a second pass: scipy's closed form
/// sum w (|a|^2 + |b|^2) - 2 sum s cancels to ~sqrt(eps) |a| for exact data).
/// Throws InvalidInput for n == 0.
VectorAlignment align_vectors_svd(const double* a, const double* b, const double* weights, std::size_t n);

/// The infinite-weight case (scipy: one weight inf, or a single pair): pair
/// `primary` is aligned exactly by the shortest rotation from b_p to a_p
/// (angle atan2(|b x a|, b . a) about b x a; an antiparallel pair turns by pi
/// about scipy's axis, orthogonal to a_p from its smallest component), then
/// the rotation phi about a_p that best aligns the other pairs (a planar
/// Wahba problem: phi = atan2(sum w (c x a) . a_p, sum w (c . a - (c . a_p)(a . a_p)))
/// with c = R_p b). `drop_primary_from_rssd`: the primary's term is left out
/// of rssd (an infinite weight; a lone finite-weight pair keeps its own).
/// Throws InvalidInput for a primary index out of range or a zero primary vector.
VectorAlignment align_vectors_primary(const double* a, const double* b, const double* weights, std::size_t n,
                                      std::size_t primary, bool drop_primary_from_rssd);

}  // namespace estimate
}  // namespace rotkit
