// Private helpers shared by the fits: input checks, the one-pass weighted
// moments, the common statistics of a result.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "rotkit/core/error.h"
#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {
namespace detail {

/// Weighted first and second moments of a correspondence set, centered (at
/// the weighted centroids) or about the origin.
///
/// Scale-free: the second moments are those of the NORMALIZED data
/// s_i / source_scale, t_i / target_scale with weights w_i / weight_scale
/// (powers of two near the RMS spreads and the largest weight), so that B,
/// the scatter and what the solvers build from them (B^T B, det B ~ B^3,
/// QUEST's quartic ~ B^4) neither overflow nor underflow for data anywhere
/// in double's range. The rotation maximizing tr(R^T B) does not change
/// under these positive factors; the degeneracy tests are ratios. The means
/// are in data units. In data units B = source_scale * target_scale *
/// weight_scale * cross, and likewise for the other sums.
struct Moments {
  /// sum_i w_i / weight_scale (<= N).
  double weight_sum = 0.0;
  double source_scale = 1.0, target_scale = 1.0, weight_scale = 1.0;
  Eigen::Vector3d mean_source = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_target = Eigen::Vector3d::Zero();
  /// B = sum_i w_i (t_i - mean_t)(s_i - mean_s)^T.
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  /// sum_i w_i (s_i - mean_s)(s_i - mean_s)^T.
  Eigen::Matrix3d source_scatter = Eigen::Matrix3d::Zero();
  /// sum_i w_i |t_i - mean_t|^2.
  double target_spread = 0.0;
  int count = 0;
};

/// Throws InvalidInput unless source and target are 3xN of equal N >= 1 and
/// every weight is finite and > 0 (with the index of the first bad one).
void check_inputs(PointsView source, PointsView target, const FitWeights& weights,
                  const char* method);

/// Throws InvalidInput ("<method>: degeneracy_tolerance must be ...") unless
/// FitOptions' own fields are in range (the weights are check_inputs').
inline void check_fit_options(const FitOptions& options, const char* method) {
  if (!(std::isfinite(options.degeneracy_tolerance) && options.degeneracy_tolerance >= 0.0)) {
    throw InvalidInput(std::string(method) + ": degeneracy_tolerance must be finite and >= 0");
  }
}

/// One pass over the data (two when its weighted sums of squares or the
/// weight sum are outside [2^-900, 2^900]: the second over the differences
/// and weights divided by powers of two near their largest).
/// The sums are taken about the point of largest weight (a shift that
/// removes the cancellation of raw moments far from the origin: the raw sum
/// of squares about it is at most N + 1 times the centered one, whatever
/// the weights) and centered at the end. Throws InvalidInput naming the
/// first non-finite coordinate when a sum is not finite.
Moments accumulate(PointsView source, PointsView target, const FitWeights& weights,
                   bool center);

/// As accumulate, for unit directions: each column normalized first (a zero
/// or non-finite column throws InvalidInput), never centered.
Moments accumulate_directions(PointsView source, PointsView target,
                              const FitWeights& weights);

/// Fills singular_values, determinant_sign, conditioning, coplanar and
/// reflection_fits_better from the singular values of the normalized B
/// (Moments::cross), and throws DegenerateInput with `reason` when the
/// rotation is not unique. Every test is a ratio of singular values, so it
/// does not depend on the scale of the data or of the weights; the reported
/// singular values are converted back to data units (m's scales).
///
/// When the weighted gap is below the tolerance only because of the weights
/// (the same correspondences with equal weights pass, i.e. the points are
/// not collinear, the directions not parallel) the rotation is still unique
/// and is accepted down to the rounding floor gap > kRoundingFloor s1, with
/// `conditioning` telling how well the rounded B determines it (the error of
/// any solver forming B in double is ~eps / conditioning rad). `geometry`
/// (may be null: then the weighted test alone decides) is the data.
struct Geometry {
  const PointsView* source = nullptr;
  const PointsView* target = nullptr;
  bool directions = false;  ///< unit directions (else points)
  bool center = true;       ///< points: centered
  const FitWeights* weights = nullptr;
};
/// 512 eps: below it B's own rounding (~N eps s1) decides the rotation.
constexpr double kRoundingFloor = 512 * 2.220446049250313e-16;
void set_conditioning(const Eigen::Vector3d& singular_values, double det_b, const Moments& m,
                      const FitOptions& options, const char* reason, FitResult* result,
                      const Geometry* geometry = nullptr);

/// max(|x|, |y|, |z|) * sqrt((x/m)^2 + (y/m)^2 + (z/m)^2): the Euclidean norm
/// without the under/overflow of squaring (0 for the zero vector, not finite
/// for a non-finite one).
double scale_free_norm(const double* v);

/// The largest weight (1 when the weights are empty) and its index (0).
struct LargestWeight {
  double value = 1.0;
  Eigen::Index index = 0;
};
LargestWeight largest_weight(const FitWeights& weights);

/// Singular values of a 3x3 matrix from the eigenvalues of B^T B (closed
/// form, no iteration); accurate to ~sqrt(eps) s1 in the smallest ones, which
/// is enough for conditioning reports and the degeneracy test. `det_b`
/// (optional) receives det B, computed on the way.
Eigen::Vector3d fast_singular_values(const Eigen::Matrix3d& b, double* det_b = nullptr);

/// B = U diag(s) V^T (Eigen's JacobiSVD) with d = det(U V^T) = sign(det B):
/// the Kabsch / Markley (1988) rotation is U diag(1, 1, d) V^T. The one SVD
/// solve of the point fits (point_set.cpp) and of align_vectors
/// (vector_alignment.cpp).
struct SvdFactors {
  Eigen::Matrix3d u, v;
  Eigen::Vector3d s;
  double d;
};
SvdFactors cross_svd(const Eigen::Matrix3d& b);

/// Sets rotation and quaternion (canonical) from a unit quaternion.
void set_rotation(const Eigen::Quaterniond& q, FitResult* result);
void set_rotation(const Eigen::Matrix3d& r, FitResult* result);
/// Sets rotation and quaternion (canonical) from a non-zero quaternion
/// v = (w, x, y, z) of any length (a null vector of K - lambda I).
void set_rotation_from_vector(const Eigen::Vector4d& v, FitResult* result);

/// rmse and covariance of a point fit from the moments (no extra pass unless
/// the residual is too small against the spread for the identity
/// sum w |t - cRs|^2 = spread_t + c^2 spread_s - 2 c tr(R^T B) to hold its
/// digits, in which case it is recomputed exactly from the data).
/// `parameters` counts the estimated parameters (3 rotation + 3 translation
/// + 1 scale) for the residual variance.
void point_statistics(PointsView source, PointsView target, const FitWeights& weights,
                      const Moments& m, int parameters, FitResult* result);

/// rmse and covariance of a direction fit: sum w |t - R s|^2 = 2 (W - tr(R^T B))
/// (normalized weights: rmse is a ratio; inverse-variance covariances are
/// divided by weight_scale),
/// residual variance over 2N - 3 degrees of freedom.
/// An exact fit's residual sum, below the identity's rounding, is summed from
/// `source` and `target` (the fit's directions, unnormalized as given).
void direction_statistics(PointsView source, PointsView target, const Moments& m, const FitOptions& options,
                          FitResult* result);

/// Davenport's / Horn's 4x4 matrix K of B (q = (w, x, y, z), Hamilton).
Eigen::Matrix4d davenport_matrix(const Eigen::Matrix3d& b);

}  // namespace detail
}  // namespace estimate
}  // namespace rotkit
