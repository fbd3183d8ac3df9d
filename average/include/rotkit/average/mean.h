// Single rotation averaging: many noisy readings of one orientation in, one
// rotation with its spread, its uncertainty and a uniqueness diagnosis out.
//
// Every function takes unit quaternions (any sign: q and -q are the same
// rotation; each sample is normalized, a zero or non-finite one is an error)
// and optional weights (finite, >= 0, not all zero; empty means all 1), and
// returns a MeanResult. The means and what they minimize over R in SO(3), with
// theta_i = |log(R^T R_i)| the geodesic angle from the mean to sample i:
//   chordal_mean            sum w_i ||R - R_i||_F^2        (closed form, SVD)
//   quaternion_eigen_mean   max q^T (sum w_i q_i q_i^T) q  (Markley et al. 2007)
//   karcher_mean            sum w_i theta_i^2              (geodesic L2, iterative)
//   l1_median               sum w_i theta_i                (geodesic L1, Weiszfeld)
//   nlerp_mean              normalized sum of hemisphere-aligned quaternions
//   robust_mean(_ceres)     sum w_i rho(theta_i)           (Huber, Cauchy, Geman-McClure, TLS)
// ||R - R_i||_F^2 = 8 sin^2(theta_i/2) = 8 (1 - (q . q_i)^2), so the chordal
// mean and the quaternion-eigen mean are the same rotation (Markley et al. 2007
// show the same); both are kept because one is computed
// from the matrix sum and one from the quaternion outer products.
//
// Frames: samples R_i and the mean map the same body frame to the same world
// frame (p_world = R p_body). Residuals and covariances live in the RIGHT
// (body) tangent space of the mean: e_i = log(R^T R_i), R_i = R exp(e_i)
// (CONVENTIONS.md), in radians.
//
// Weights are reliability weights: scaling them all by one factor changes
// nothing; the standard error of the mean uses Kish's effective sample size
// n_eff = (sum w)^2 / sum w^2. Integer weights give the same rotation,
// residual statistics and scatter as duplicated samples; the standard error
// then differs because n_eff counts the distinct samples.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rotkit {
namespace average {

/// Options of the iterative means (karcher_mean, l1_median, the robust means).
/// Closed-form means ignore them.
struct MeanOptions {
  /// Cap on the number of updates of the estimate.
  int max_iterations = 200;
  /// Stop when the norm of the update (a right tangent vector) is below this.
  double tolerance_rad = 1e-12;
};

enum class RobustLoss { huber, cauchy, geman_mcclure, truncated_least_squares };

/// "huber", "cauchy", "geman-mcclure", "tls"; throws InvalidInput otherwise.
RobustLoss parse_robust_loss(std::string_view name);
const char* to_string(RobustLoss loss);

/// Options of robust_mean and robust_mean_ceres. With r = theta_i and
/// c = scale_rad the per-sample cost rho(r) is (Yang et al., RA-L 2020, Table I;
/// all equal to r^2/2 for r << c):
///   huber          r^2/2 for r <= c,  c r - c^2/2 beyond (convex)
///   cauchy         c^2/2 log(1 + r^2/c^2)
///   geman_mcclure  (r^2/2) c^2 / (c^2 + r^2)
///   tls            min(r^2, c^2)/2  (samples beyond c have no influence)
struct RobustMeanOptions : MeanOptions {
  RobustLoss loss = RobustLoss::huber;
  /// The loss scale c, in radians (default 5 degrees).
  double scale_rad = 0.08726646259971647;
  /// A sample is flagged as an outlier when its residual angle exceeds this.
  /// 0 (default) means scale_rad for tls and 3 * scale_rad for the others.
  double outlier_threshold_rad = 0;
};

/// Is the mean unique, and why (not).
struct UniquenessDiagnosis {
  bool unique = true;
  /// chordal and quaternion-eigen means: (lambda_1 - lambda_2) / sum w, the
  /// gap between the two largest eigenvalues of sum w_i q_i q_i^T, in [0, 1].
  /// 0 means a whole circle of rotations is optimal. NaN for other methods.
  double eigengap = std::numeric_limits<double>::quiet_NaN();
  /// An upper bound on the radius of the smallest geodesic ball holding every
  /// sample of positive weight (inliers only for robust means), in radians.
  double enclosing_radius_rad = std::numeric_limits<double>::quiet_NaN();
  /// enclosing_radius_rad < pi/2: the samples lie in an open ball of radius
  /// pi/2, where the geodesic L2 (Karcher) mean is unique and the L1 cost is
  /// convex (Hartley et al., IJCV 2013, section on the uniqueness of the L2 mean;
  /// Afsari, Proc. AMS 2011: convexity radius of SO(3) with the angle metric).
  bool within_uniqueness_ball = true;
  /// Empty when unique; otherwise why the answer is not (or may not be) unique.
  std::string reason;
};

/// Everything a mean reports.
struct MeanResult {
  /// The mean, canonical (w >= 0).
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  std::size_t count = 0;         ///< samples given, zero-weight ones included
  double total_weight = 0;       ///< sum w_i
  double effective_count = 0;    ///< Kish's n_eff = (sum w)^2 / sum w^2
  /// theta_i = |log(R^T R_i)| in [0, pi], one per sample, in input order.
  std::vector<double> residuals_rad;
  /// Weighted RMS, weighted median and max (over positive weights) of theta_i.
  double rms_residual_rad = 0;
  double median_residual_rad = 0;
  double max_residual_rad = 0;
  /// Weighted scatter sum w_i e_i e_i^T / sum w_i of the residuals
  /// e_i = log(R^T R_i): 3x3, rad^2, right tangent space of the mean.
  Eigen::Matrix3d scatter_covariance = Eigen::Matrix3d::Zero();
  /// Standard error (covariance) of the mean, 3x3, rad^2, right tangent space
  /// of the mean, to first order in the spread: scatter / (n_eff - 1) for the
  /// L2 means; the M-estimator sandwich A^-1 B A^-1 * n_eff / (n_eff - 1) for
  /// l1_median and the robust means. NaN entries when n_eff <= 1.
  Eigen::Matrix3d mean_covariance = Eigen::Matrix3d::Zero();
  /// Iterative methods: updates applied, norm of the last update, norm of the
  /// Riemannian gradient of the normalized cost at the returned rotation (for
  /// the L2 mean: |sum w_i e_i| / sum w_i), and whether the update fell below
  /// tolerance_rad before max_iterations. Closed forms: 0, 0, 0, true.
  int iterations = 0;
  double final_step_rad = 0;
  double final_gradient_norm = 0;
  bool converged = true;
  UniquenessDiagnosis uniqueness;
  /// Robust means only (empty otherwise): the final IRLS weight factor
  /// rho'(theta_i) / theta_i of each sample (1 for a perfect inlier), the
  /// outlier flag of each sample and the indices of the flagged ones.
  std::vector<double> robust_weights;
  std::vector<bool> outliers;
  std::vector<std::size_t> outlier_indices;
};

using Samples = std::vector<Eigen::Quaterniond>;
using Weights = std::vector<double>;

/// Chordal L2 mean: the rotation nearest (Frobenius) to sum w_i R_i, by SVD with
/// the determinant fix (Hartley et al. IJCV 2013, chordal L2 mean). Bi-invariant:
/// mean(A R_i B) = A mean(R_i) B. Unique iff the eigengap is positive.
MeanResult chordal_mean(const Samples& samples, const Weights& weights = {});

/// Markley, Cheng, Crassidis, Oshman, "Averaging Quaternions" (J. Guidance
/// 2007): the eigenvector of the largest eigenvalue of
/// sum w_i q_i q_i^T. Sign-invariant by construction; the same rotation as
/// chordal_mean and as scipy's Rotation.mean.
MeanResult quaternion_eigen_mean(const Samples& samples, const Weights& weights = {});

/// Geodesic L2 (Karcher / Frechet) mean by Riemannian Gauss-Newton from the
/// chordal mean: R <- R exp(sum w_i log(R^T R_i) / sum w_i) (Hartley et al.
/// IJCV 2013, Alg. 1; Manton, ICARCV 2004). Bi-invariant.
MeanResult karcher_mean(const Samples& samples, const Weights& weights = {}, const MeanOptions& options = {});

/// Geodesic L1 median by Weiszfeld's algorithm on SO(3) (Hartley, Aftab,
/// Trumpf, CVPR 2011), started from the chordal mean:
///   R <- R exp(sum w_i e_i / theta_i / sum w_i / theta_i).
/// When the estimate coincides with samples (theta_i < 1e-14 rad) they are left
/// out of the step and the step is shortened by max(0, 1 - eta / |r|) (Vardi and
/// Zhang, PNAS 2000), eta their weight and r = sum w_i e_i / theta_i over the
/// others; |r| <= eta means that sample is the median. Bi-invariant; breakdown
/// point 50%. For samples on one geodesic the median may be a whole arc: then
/// uniqueness.unique is false.
MeanResult l1_median(const Samples& samples, const Weights& weights = {}, const MeanOptions& options = {});

/// NLERP average: normalize(sum w_i s_i q_i) with s_i = +-1 putting q_i in the
/// hemisphere of the first sample, then once more in the hemisphere of that
/// result (so that the answer does not depend on which sample came first unless
/// samples are ~90 degrees from the mean). The cheap approximation of the
/// quaternion L2 mean; close to the others for small spread.
MeanResult nlerp_mean(const Samples& samples, const Weights& weights = {});

/// Robust M-estimate min sum w_i rho(theta_i) by iteratively reweighted least
/// squares on the manifold, started from l1_median:
///   R <- R exp(sum w_i omega_i e_i / sum w_i omega_i), omega_i = rho'(theta_i)/theta_i.
/// Its fixed points are exactly the stationary points of the robust cost (the
/// gradient of theta_i^2/2 under right perturbation is -e_i). Huber is convex in
/// the uniqueness ball; the others are not, so the answer is the stationary
/// point reached from the L1 start.
MeanResult robust_mean(const Samples& samples, const Weights& weights = {}, const RobustMeanOptions& options = {});

/// The same problem as robust_mean solved by Ceres (Levenberg-Marquardt,
/// residual e_i = log(R^T R_i) with the robust loss, rotkit::SO3Manifold with
/// right perturbation), from the same L1 start. Agrees with robust_mean to
/// about 1e-9 rad. Reports Ceres' iteration count.
MeanResult robust_mean_ceres(const Samples& samples, const Weights& weights = {},
                             const RobustMeanOptions& options = {});

}  // namespace average
}  // namespace rotkit
