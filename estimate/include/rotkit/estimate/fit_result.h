// What every rotkit fit returns, and the options every fit shares.
//
// Frame convention of the whole module (OpenGV-style, stated once here and on
// every function): correspondence i pairs source_i with target_i, and the fit
// returns R mapping source to target,
//     target_i = R * source_i + t            (kabsch, horn, ceres, ransac)
//     target_i = c * R * source_i + t        (umeyama, scale c)
//     target_i = R * source_i                (no translation; Wahba's problem)
// R is always a proper rotation, det(R) = +1.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rotkit {
namespace estimate {

/// The point sets and directions every fit takes: a read-only 3xN view with
/// contiguous columns. A Matrix3Xd binds to it as before; so does a Map over
/// memory the caller owns (a numpy (N, 3) float64 C-order array is exactly a
/// column-major 3xN matrix), which the fit reads in place instead of copying.
using PointsView = Eigen::Ref<const Eigen::Matrix3Xd>;

/// Per-correspondence weights of a fit (named apart from average::Weights,
/// the weights of a mean, which are plain values). Empty means every weight is 1. Each weight must
/// be finite and > 0 (drop a correspondence rather than give it weight 0): a
/// zero, negative or non-finite weight throws InvalidInput naming its index.
/// When `inverse_variances` is true the weights are w_i = sigma_i^-2 with
/// sigma_i in the units of the data (radians for unit directions), and the
/// covariance uses them as they are; otherwise they are relative and the
/// noise scale is estimated from the residuals.
struct FitWeights {
  std::vector<double> values;
  bool inverse_variances = false;
};

/// Options shared by every fit. The Options structs of the other solvers
/// (QuestOptions, RefineOptions, RansacOptions, EigensolverOptions and the
/// registry's SolverOptions) derive from it, so that these fields are
/// declared once and mean the same everywhere; each solver's documentation
/// says which of them it honors.
struct FitOptions {
  FitWeights weights;
  /// Estimate t (point sets only; Wahba solvers never do). Without it the
  /// points are taken about the origin: target_i = R * source_i.
  bool estimate_translation = true;
  /// The fit is refused (DegenerateInput) when the rotation is not unique to
  /// this relative precision: (s2 + d s3) <= tolerance * s1, with s1 >= s2 >= s3
  /// the singular values of the weighted cross-covariance and d = sign(det).
  /// s2 + d s3 is half the gap between the two largest eigenvalues of the
  /// Davenport/Horn matrix (Markley 1988): zero exactly when the rotation is
  /// not unique (collinear points, parallel directions, an improper best fit
  /// with s2 == s3).
  ///
  /// Every test is a ratio, so it does not depend on the scale of the data
  /// (1e-300 or 1e300 alike) or of the weights (w and c w). When the weighted
  /// gap is small only because of the weights (the same correspondences with
  /// equal weights pass this tolerance: e.g. two points weighted 1e10 and
  /// light ones that fix the rotation about their line) the rotation is
  /// unique and is returned, down to a weighted gap of 512 eps s1, below
  /// which B's own rounding decides it (DegenerateInput saying so). Its
  /// accuracy is then ~eps / conditioning rad for every solver that forms B
  /// in double (scipy's align_vectors included): read `conditioning`.
  double degeneracy_tolerance = 1e-7;
};

/// The outcome of a fit. Everything is reported with every fit; fields that a
/// method does not estimate say so through their has_* flags.
struct FitResult {
  /// R as a canonical unit quaternion (w >= 0, docs/conventions.md).
  Eigen::Quaterniond quaternion = Eigen::Quaterniond::Identity();
  /// R as a matrix, det = +1: target = R * source (+ t).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  bool has_translation = false;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  bool has_scale = false;
  double scale = 1.0;

  /// sqrt(sum_i w_i |target_i - (c R source_i + t)|^2 / sum_i w_i) over the
  /// correspondences used (the inliers when `inliers` is filled).
  double rmse = 0.0;
  /// Indices of the inliers (RANSAC, robust refinement); empty for
  /// least-squares fits, which use every correspondence.
  std::vector<int> inliers;

  /// Covariance of the rotation error, 3x3 in rad^2, in the RIGHT tangent
  /// space (docs/conventions.md): R_true = R * exp(e), covariance = E[e e^T]
  /// (e expressed in the source frame). First-order (Gauss-Newton) value
  /// sigma^2 H^-1, H = sum_i w_i (|s_i|^2 I - s_i s_i^T) for the (centered)
  /// source points s_i, with sigma^2 = 1 for inverse-variance weights and the
  /// residual variance otherwise. For unit directions this is Shuster's
  /// P = (sum_i sigma_i^-2 (I - b_i b_i^T))^-1.
  bool has_covariance = false;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();

  /// Singular values s1 >= s2 >= s3 of the weighted cross-covariance
  /// B = sum_i w_i (t_i - mean_t)(s_i - mean_s)^T (the attitude profile
  /// matrix for directions) and d = sign(det B).
  /// In data units (0 or inf where the true value is outside double's
  /// range, e.g. points at 1e-200: the fit itself is computed on rescaled
  /// data and is not affected).
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();
  double determinant_sign = 1.0;
  /// (s2 + d s3) / (s1 + s2) in [0, 1]: the ratio of the smallest to the
  /// largest curvature of the loss about the optimum (its Hessian has
  /// eigenvalues 2 (s2 + d s3), 2 (s1 + d s3), 2 (s1 + s2); Markley 1988).
  /// 0 when the rotation is not unique, 1 for a perfectly conditioned fit
  /// (isotropic points or directions).
  double conditioning = 0.0;
  /// s3 == 0 to rounding: the points (or directions) span a plane only; the
  /// rotation is still unique, but a reflection would fit exactly as well.
  bool coplanar = false;
  /// d < 0 and s3 > 0: an improper orthogonal matrix (a reflection) would
  /// fit better than any rotation; the rotation returned is the best proper
  /// one (the Kabsch correction), and the data probably has a handedness error.
  bool reflection_fits_better = false;

  /// Iterative methods (QUEST's Halley, Ceres, RANSAC): iterations used and
  /// whether they met their tolerance; closed forms report 0 and true.
  int iterations = 0;
  bool converged = true;
  /// bearing_eigensolver only (zero for every other method): the
  /// eigenvalues of M(R) = sum_i w_i (f1_i x R f2_i)(f1_i x R f2_i)^T at the
  /// answer (weights over their largest), descending; the smallest is the
  /// epipolar residual, minimized over R. (singular_values, of B, stay zero:
  /// the eigensolver forms no cross-covariance.)
  Eigen::Vector3d epipolar_eigenvalues = Eigen::Vector3d::Zero();
  /// bearing_eigensolver only: local starts run (1 + restarts); 0 otherwise.
  int starts = 0;
  /// Name of the method that produced this result ("kabsch", "quest", ...).
  const char* method = "";
};

}  // namespace estimate
}  // namespace rotkit
