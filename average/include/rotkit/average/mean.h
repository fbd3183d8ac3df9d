// Single rotation averaging: many noisy readings of one orientation in, one
// rotation with its spread, its uncertainty and a uniqueness diagnosis out.
//
// Input rules, the same for every mean here and for the accumulators of
// accumulator.h (a violation throws rotkit::InvalidInput naming the method and
// the row, e.g. "karcher_mean: samples[3] has norm 2, not 1 (tolerance 1e-06)"):
//   - samples are unit quaternions of either sign (q and -q are the same
//     rotation). A NaN/Inf component, zero norm, or a norm farther from 1 than
//     MeanOptions::unit_norm_tolerance (core's kUnitNormTolerance, 1e-6, by
//     default: the command line's rule) is refused; a sample within the
//     tolerance is used as q / |q|. Callers holding arbitrary 4-vectors that
//     they mean as rotations normalize them first (rotkit::normalize_quaternion).
//   - weights (optional; empty means all 1) are finite and >= 0, one per
//     sample, not all zero.
// The means and what they minimize over R in SO(3), with
// theta_i = |log(R^T R_i)| the geodesic angle from the mean to sample i:
//   chordal_mean            sum w_i ||R - R_i||_F^2        (closed form, SVD)
//   quaternion_eigen_mean   max q^T (sum w_i q_i q_i^T) q  (Markley et al. 2007)
//   karcher_mean            sum w_i theta_i^2              (geodesic L2, iterative)
//   l1_median               sum w_i theta_i                (geodesic L1, Weiszfeld)
//   nlerp_mean              normalized sum of hemisphere-aligned quaternions
//   robust_mean(_ceres)     sum w_i rho(theta_i^2) / 2     (core's robust losses: Huber, Cauchy, ...)
// ||R - R_i||_F^2 = 8 sin^2(theta_i/2) = 8 (1 - (q . q_i)^2), so the chordal
// mean and the quaternion-eigen mean are the same rotation (Markley et al. 2007
// show the same); both are kept because one is computed
// from the matrix sum and one from the quaternion outer products.
//
// Frames: samples R_i and the mean map the same body frame to the same world
// frame (p_world = R p_body). Residuals and covariances live in the RIGHT
// (body) tangent space of the mean: e_i = log(R^T R_i), R_i = R exp(e_i)
// (docs/conventions.md), in radians.
//
// Weights are reliability weights and scale-free: weights w and c w (any
// c > 0 with c w finite) give the same rotation and statistics; only
// total_weight scales by c. Internally every weight is divided by the largest
// one once, at the boundary, so that no sum of weights or of their squares
// under- or overflows (weights of 1e-320, or a ratio of 1e300, are fine). The
// standard error of the mean uses Kish's effective sample size
// n_eff = (sum w)^2 / sum w^2 (1 for one dominant weight, N for equal ones).
// Integer weights give the same rotation, residual statistics and scatter as
// duplicated samples; the standard error then differs because n_eff counts the
// distinct samples.
//
// Uniqueness (MeanResult::uniqueness), one rule per kind of cost:
//   - within_uniqueness_ball, for every batch mean alike: all samples of
//     positive weight lie in an open geodesic ball of radius pi/2 (Hartley,
//     Trumpf, Dai, Li, "Rotation Averaging", IJCV 2013, on the uniqueness of
//     the L2 mean: there the geodesic L2 mean is unique and the L1 cost
//     convex; Afsari, Proc. AMS 2011).
//   - chordal / quaternion-eigen: unique iff the relative eigengap
//     (lambda_1 - lambda_2) / sum w of sum w q q^T exceeds 1e-9, which is
//     necessary and sufficient for a unique minimizer of their cost (the
//     projection of sum w R_i = U S V^T onto SO(3) is unique iff
//     s_2 + d s_3 > 0, d = sign det(U V^T)).
//     These may be unique outside the ball.
//   - karcher, nlerp: unique iff within_uniqueness_ball (nlerp: and the
//     aligned sum is not zero). A sufficient condition: false means "not
//     guaranteed unique", and the reason says why.
//   - l1_median: unique iff within_uniqueness_ball and the samples do not lie
//     on one geodesic with the median on a flat arc; or when the median is a
//     sample holding more than half of the weight (then, by the triangle
//     inequality, cost(R) >= cost(R_k) + (2 w_k - sum w) theta(R, R_k)).
//   - robust means: unique iff (1) the inliers (residual <= the outlier
//     threshold) carry more than half of the weight, (2) they lie in an open
//     ball of radius pi/2, (3) the Riemannian Hessian of the robust cost at the
//     estimate is positive definite (no flat direction, as for Huber between
//     two far samples) and (4) no sample that still pulls on the estimate sits
//     on its cut locus, where the pull could point either way (a sample at
//     exactly pi from the centre of the others gives two mirror minima):
//     tested as pi - theta_i > 1.05 w_i rho'(theta_i^2) theta_i / (u_i^T H u_i),
//     the shift that sample's pull causes (u_i its direction). For
//     the non-convex losses this certifies a strict minimum supported by a
//     majority, not a global optimum in every conceivable configuration.
//   The ball is decided from bounds, in at most one pass over the samples
//   (none when the mean's farthest sample is within pi/2 of it): an upper
//   bound, the measured radius of the best of a few balls fixed before the
//   pass (the mean, points toward its farthest sample and toward the center
//   of a core set of the farthest samples), and lower bounds that need no
//   search (2 acos sqrt(lambda_max / sum w) from sum w q q^T, half the angle
//   from the farthest sample to every other). within_uniqueness_ball is true
//   only when the upper bound is below pi/2 (sound); when the lower bound
//   reaches pi/2 the reason says the samples lie in no such ball; in between
//   the reason says the one pass could not decide, with both bounds.
//   Statistics cost: one pass over the samples for the input checks and
//   sum w q q^T (the closed forms' rotation and every start), one for the
//   residual statistics (the median from a histogram filled on the way), at
//   most one for the ball; iterations add one pass each (on large inputs the
//   iterative means start on a subsample and finish with a few full Newton
//   passes, the last one the statistics pass: MeanOptions::subsample_min_count).
//   karcher_mean on samples spread nearly uniformly over the group (every
//   ball holding them at least 109.5 degrees, i.e. lambda_max / sum w <= 1/3)
//   stops, not converged, once three updates have not halved the step: its
//   mean is not unique there and Gauss-Newton wanders (the reason says so).
//   Every degenerate set (two opposite readings of equal weight, the identity
//   with the three rotations by pi about x, y, z, readings spread evenly over
//   a circle or the group) is reported not unique by every method. Readings
//   drawn at random over the whole group are another matter: their chordal
//   mean is unique almost surely (small but positive eigengap), while the
//   geodesic and robust means fail their conditions.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/quaternion.h"
#include "rotkit/core/robust_loss.h"
#include "rotkit/core/types.h"

namespace rotkit {
namespace average {

/// Options of every mean. The iteration controls apply to the iterative means
/// (karcher_mean, l1_median, the robust means); the closed forms ignore them.
struct MeanOptions {
  /// Largest accepted | |q_i| - 1 | of an input quaternion (see the input
  /// rules above), on top of 8 eps for the rounding of the norm itself (so 0
  /// accepts exactly the quaternions of unit norm to rounding); finite, >= 0.
  double unit_norm_tolerance = kUnitNormTolerance;
  /// Cap on the number of updates of the estimate.
  int max_iterations = 200;
  /// Stop when the norm of the update (a right tangent vector) is below this
  /// (robust means: also the distance still to go estimated from the
  /// contraction of successive updates, |step| q / (1 - q), before a final
  /// Newton polish).
  double tolerance_rad = 1e-12;
  /// Compute the rotation alone (every method, and every entry of the
  /// registry in methods.h, honours it): no residual pass, no uniqueness ball.
  /// Reported: rotation, count, total_weight, effective_count, the iteration
  /// report and the eigengap (free: it comes from sum w q q^T, which every
  /// mean forms to start). Not computed: residuals_rad (empty), rms, median
  /// and max residual, scatter_covariance and mean_covariance (NaN),
  /// robust_weights and outliers (empty); uniqueness.enclosing_radius_rad is
  /// NaN and within_uniqueness_ball false, as for the streams. `unique` is
  /// then decided by the eigengap for the chordal and quaternion-eigen means
  /// (their own rule, nothing lost) and is false for the others, with the
  /// reason "not diagnosed (rotation_only)": never a claim the data do not
  /// support.
  bool rotation_only = false;
  /// Store MeanResult::residuals_rad (N doubles). false: residuals_rad is
  /// left empty and every statistic is the same number (the median exactly:
  /// the pass keeps each sample's 2-byte histogram bin instead, and the few
  /// samples of the median's bin are recomputed by the same kernel, bitwise
  /// the pass's values), for a front end that keeps the samples and the
  /// rotation and gives the residuals on demand (rotkit's Python results):
  /// the call's memory then stays within ~0.07 times the input (32 bytes per
  /// sample) beyond it.
  bool keep_residuals = true;
  /// Inputs of at least this many samples (and of at least 16384) start the
  /// iterative means on an evenly spaced subsample of 8192 of them: l1_median
  /// and the robust means iterate there (Weiszfeld, IRLS) to ~1e-9 rad, then
  /// finish with Newton steps on every sample (gradient and Riemannian
  /// Hessian in one pass each; quadratic convergence), the last of which is
  /// the statistics pass itself (huber, soft_l1, cauchy, arctan and
  /// Geman-McClure take their early passes, while the step is predicted to
  /// be at least 1e-5 rad, in single precision, 8 float lanes with AVX2: the
  /// passes that decide convergence are always double); karcher_mean on
  /// samples spread nearly uniformly tries the subsample first. The answer
  /// is the same minimizer to tolerance_rad (Newton stops when its step is
  /// at most tolerance_rad); where Newton does not apply (a flat or
  /// indefinite Hessian, steps that do not shrink, an L1 median at a sample)
  /// the full iteration takes over.
  /// tukey and tls (no influence beyond the scale) iterate over the active
  /// samples alone: those within the scale plus a margin of 0.2 to 0.025 rad
  /// (at most 1/8 of the input, copied), screened by a quaternion dot product
  /// and screened again when the estimate leaves the margin, so that every
  /// sum is the full data's; there Newton's first steps may be cut to 0.05
  /// rad (each kept only if the cost fell), and where Newton fails IRLS runs
  /// with safeguarded Anderson acceleration; a converged answer costs one
  /// full pass, the statistics pass, which confirms it (Tukey at its default
  /// 5 degrees on 10-degree readings: a minimum at the readings' mode, 3% of
  /// them within the scale; 22 updates over ~11% of 10^6 readings, where 200
  /// plain IRLS passes over all of them did not converge).
  /// `iterations` then counts the subsample's updates plus the full ones.
  /// The largest std::size_t disables it.
  std::size_t subsample_min_count = 16384;
};

/// Options of robust_mean and robust_mean_ceres (MeanOptions' iteration
/// controls plus the loss; composed by inheritance, so that a
/// RobustMeanOptions is a MeanOptions wherever one is expected). The loss is
/// core's rotkit::RobustLoss (robust_loss.h): with r = theta_i and c =
/// loss.scale (radians) the per-sample cost is (1/2) rho(r^2) in Ceres'
/// convention, i.e. (Yang et al., RA-L 2020, Table I; all equal to r^2/2 for
/// r << c):
///   huber          r^2/2 for r <= c,  c r - c^2/2 beyond (convex)
///   soft_l1        c^2 (sqrt(1 + r^2/c^2) - 1)            (convex)
///   cauchy         c^2/2 log(1 + r^2/c^2)
///   arctan         c^2/2 atan(r^2/c^2)
///   geman_mcclure  (r^2/2) c^2 / (c^2 + r^2)
///   tukey          c^2/6 (1 - (1 - r^2/c^2)^3) for r <= c, c^2/6 beyond
///   tls            min(r^2, c^2)/2  (samples beyond c have no influence)
/// and the IRLS weight of sample i is loss.weight(theta_i^2) = rho'(theta_i^2).
/// LossKind::none is refused (that is karcher_mean).
struct RobustMeanOptions : MeanOptions {
  /// Default: Huber with c = 5 degrees.
  RobustLoss loss{LossKind::huber, 5.0 * kRadiansPerDegree};
  /// A sample is flagged as an outlier when its residual angle exceeds this.
  /// 0 (default) means loss.scale for the losses under which a sample beyond
  /// the scale has no influence (tls, tukey) and 3 * loss.scale for the others.
  double outlier_threshold_rad = 0;
  /// Fill MeanResult::robust_weights (N doubles). They are a function of
  /// residuals_rad and the loss alone (robust_weights_of): a front end that
  /// gives them on demand sets this false and keeps the call's peak memory
  /// one array (residuals_rad) above the input, as for every other mean.
  bool keep_robust_weights = true;
  /// Fill MeanResult::outlier_indices (8 bytes per outlier: up to N of them
  /// when the scale is far below the spread). false: left empty; they are
  /// the set entries of outlier_flags (1 bit per sample), always filled.
  bool keep_outlier_indices = true;
};

/// The IRLS weights rho'(theta_i^2) of residual angles under `loss`, as
/// MeanResult::robust_weights (a weight below the smallest normal double is 0).
std::vector<double> robust_weights_of(const std::vector<double>& residuals_rad, const RobustLoss& loss);

/// Throw InvalidInput ("WHERE: FIELD must be ..., not VALUE") unless every
/// field is valid: MeanOptions: unit_norm_tolerance finite and >= 0,
/// max_iterations >= 0, tolerance_rad finite and >= 0; RobustMeanOptions also:
/// loss robust (not none) with a finite scale > 0, outlier_threshold_rad
/// finite and >= 0. Every mean calls these first; front ends need not check.
void validate(const MeanOptions& options, const char* where);
void validate(const RobustMeanOptions& options, const char* where);

/// Is the mean unique, and why (not).
struct UniquenessDiagnosis {
  bool unique = true;
  /// (lambda_1 - lambda_2) / sum w, the gap between the two largest
  /// eigenvalues of sum w_i q_i q_i^T, in [0, 1]: a property of the data,
  /// reported by every mean and accumulator alike. 0 means a whole circle of
  /// rotations is an optimal chordal mean; it decides `unique` for the
  /// chordal and quaternion-eigen means only.
  double eigengap = std::numeric_limits<double>::quiet_NaN();
  /// An upper bound on the radius of the smallest geodesic ball holding every
  /// sample of positive weight (all of them, robust means included), in
  /// radians: the measured radius of the best ball found in one pass (above).
  double enclosing_radius_rad = std::numeric_limits<double>::quiet_NaN();
  /// enclosing_radius_rad < pi/2 (every batch mean alike; false for the
  /// accumulators, which cannot test it): the samples lie in an open ball of radius
  /// pi/2, where the geodesic L2 (Karcher) mean is unique and the L1 cost is
  /// convex (Hartley et al., IJCV 2013, section on the uniqueness of the L2 mean;
  /// Afsari, Proc. AMS 2011: convexity radius of SO(3) with the angle metric).
  bool within_uniqueness_ball = true;
  /// Empty when unique and within the ball; otherwise why the answer is not
  /// (or may not be) unique, or why the ball test failed.
  std::string reason;
};

/// Everything a mean reports.
struct MeanResult {
  /// The mean, canonical (w >= 0).
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  std::size_t count = 0;         ///< samples given, zero-weight ones included
  /// sum w_i as given (+inf only when the true sum exceeds the largest double;
  /// every other statistic is computed from weights divided by the largest).
  double total_weight = 0;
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
  /// Robust means only (empty otherwise): the final IRLS weight
  /// loss.weight(theta_i^2) = rho'(theta_i^2) of each sample (1 for a perfect
  /// inlier), the outlier flag of each sample and the indices of the flagged
  /// ones (Python: outlier_flags, outlier_indices; the command line's JSON and
  /// Python's older `outliers` are the indices).
  std::vector<double> robust_weights;
  std::vector<bool> outlier_flags;
  std::vector<std::size_t> outlier_indices;
  /// Robust means only (count 0 and NaN otherwise, and with rotation_only):
  /// the residual statistics above over the inliers alone (samples of
  /// positive weight not flagged as outliers), so that the spread of the
  /// data the mean rests on is not inflated by the samples it rejected:
  /// their number, weighted RMS and max of theta_i, and the weighted scatter
  /// sum w_i e_i e_i^T / sum w_i over them (3x3, rad^2, right tangent space
  /// of the mean). mean_covariance (the sandwich) already discounts the
  /// outliers through their IRLS weights.
  std::size_t inlier_count = 0;
  double inlier_rms_residual_rad = std::numeric_limits<double>::quiet_NaN();
  double inlier_max_residual_rad = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix3d inlier_scatter_covariance = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

using Samples = std::vector<Eigen::Quaterniond>;
using Weights = std::vector<double>;

/// Samples held elsewhere, read in place: a Samples vector, or N quaternions
/// laid out as Eigen stores them (x, y, z, w) in a caller's buffer (a numpy
/// array: rows.h). Every mean below also takes one (the same rules; the
/// buffer must outlive the call and stay unchanged during it).
class SampleSpan {
 public:
  SampleSpan(const Samples& samples) : data_(samples.data()), size_(samples.size()) {}  // NOLINT: implicit by design
  SampleSpan(const Eigen::Quaterniond* data, std::size_t size) : data_(data), size_(size) {}
  const Eigen::Quaterniond& operator[](std::size_t i) const { return data_[i]; }
  const Eigen::Quaterniond* data() const { return data_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const Eigen::Quaterniond* begin() const { return data_; }
  const Eigen::Quaterniond* end() const { return data_ + size_; }

 private:
  const Eigen::Quaterniond* data_;
  std::size_t size_;
};

/// Chordal L2 mean: the rotation nearest (Frobenius) to sum w_i R_i, by SVD with
/// the determinant fix (Hartley et al. IJCV 2013, chordal L2 mean). Bi-invariant:
/// mean(A R_i B) = A mean(R_i) B. Unique iff the eigengap is positive.
MeanResult chordal_mean(const Samples& samples, const Weights& weights = {});
MeanResult chordal_mean(const Samples& samples, const Weights& weights, const MeanOptions& options);

/// Markley, Cheng, Crassidis, Oshman, "Averaging Quaternions" (J. Guidance
/// 2007): the eigenvector of the largest eigenvalue of
/// sum w_i q_i q_i^T. Sign-invariant by construction; the same rotation as
/// chordal_mean and as scipy's Rotation.mean.
MeanResult quaternion_eigen_mean(const Samples& samples, const Weights& weights = {});
MeanResult quaternion_eigen_mean(const Samples& samples, const Weights& weights, const MeanOptions& options);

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
MeanResult nlerp_mean(const Samples& samples, const Weights& weights, const MeanOptions& options);

/// Robust M-estimate min sum w_i rho(theta_i^2) / 2 by iteratively reweighted
/// least squares on the manifold, started from the L1 median (the Weiszfeld
/// iteration of l1_median, without its statistics):
///   R <- R exp(sum w_i omega_i e_i / sum w_i omega_i), omega_i = rho'(theta_i^2).
/// Its fixed points are exactly the stationary points of the robust cost (the
/// gradient of theta_i^2/2 under right perturbation is -e_i). Huber is convex in
/// the uniqueness ball; the others are not, so the answer is the stationary
/// point reached from the L1 start.
MeanResult robust_mean(const Samples& samples, const Weights& weights = {}, const RobustMeanOptions& options = {});

/// The same problem as robust_mean solved by Ceres (Levenberg-Marquardt,
/// residual e_i = log(R^T R_i) with the robust loss, rotkit::SO3Manifold with
/// right perturbation), from the same L1 start, then polished by the IRLS
/// iteration of robust_mean: Levenberg-Marquardt accepts steps on cost
/// decrease and stops up to ~1e-9 rad short (the cost is flat to rounding
/// there); the gradient-driven polish resolves the minimizer to tolerance_rad.
/// Reports Ceres' iterations plus the polishing ones; converged is the
/// polish's. Agrees with robust_mean when both reach the same minimum.
MeanResult robust_mean_ceres(const Samples& samples, const Weights& weights = {},
                             const RobustMeanOptions& options = {});

/// The means over samples read in place (SampleSpan): the same as above.
MeanResult chordal_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options);
MeanResult quaternion_eigen_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options);
MeanResult karcher_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options);
MeanResult l1_median(SampleSpan samples, const Weights& weights, const MeanOptions& options);
MeanResult nlerp_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options);
MeanResult robust_mean(SampleSpan samples, const Weights& weights, const RobustMeanOptions& options);
MeanResult robust_mean_ceres(SampleSpan samples, const Weights& weights, const RobustMeanOptions& options);

}  // namespace average
}  // namespace rotkit
