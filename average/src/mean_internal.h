// Shared pieces of the averaging implementations (not installed).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "rotkit/average/mean.h"
#include "rotkit/core/detail/simd_dispatch.h"
#include "rotkit/core/so3.h"

#include "iterate.h"

namespace rotkit {
namespace average {
namespace detail {

/// The hot loops run through core's SIMD dispatch (an AVX2 + FMA build of
/// the loop where the CPU has it: about 1.4x faster residuals; the baseline
/// build otherwise). Results differ between the paths only by rounding (FMA
/// contraction).

/// Below this residual angle a sample coincides with the estimate: Weiszfeld
/// leaves it out of the step (its 1/theta weight would be infinite).
inline constexpr double kCoincidentRad = 1e-14;
/// Added to every unit-norm tolerance: the rounding of |q| (or |q|^2) itself,
/// so that a tolerance of 0 still accepts unit quaternions to rounding.
inline constexpr double kNormRoundingSlack = 8 * std::numeric_limits<double>::epsilon();
/// Relative eigengap below which the chordal / quaternion-eigen mean is taken
/// as not unique (a gap at rounding level means a circle of equal optima).
inline constexpr double kMinRelativeEigengap = 1e-9;

/// Validated input: unit samples (the caller's own when they are already of
/// unit norm to rounding, which saves a copy of N quaternions; a normalized
/// copy otherwise) and weights divided by the largest one, with their sums.
///
/// Scale-free weights: every statistic is computed from w_i / max_j w_j, in
/// [0, 1] with the largest exactly 1, so sum w >= 1 and sum w^2 >= 1 never
/// underflow (weights of 1e-320), never overflow (1e300 each) and n_eff =
/// (sum w)^2 / sum w^2 stays right at any ratio (1 : 1e300 gives n_eff = 1).
/// Scaling every weight by c gives the same scaled weights up to one rounding
/// (exactly the same for equal weights or a power-of-two c).
struct Prepared {
  SampleSpan samples() const { return use_copy ? SampleSpan(normalized_copy) : input; }
  SampleSpan input{nullptr, 0};
  Samples normalized_copy;
  bool use_copy = false;
  /// Scaled weight of sample i. Equal weights (or none given) keep no copy:
  /// at 10^6 samples a fresh 8 MB vector costs more in page faults than the
  /// closed-form mean itself.
  double weight(std::size_t i) const { return unit_weights ? 1.0 : scaled_weights[i]; }
  /// The scaled weights; empty when they are all 1.
  const Weights& weights() const { return scaled_weights; }
  Weights scaled_weights;
  bool unit_weights = false;  ///< every scaled weight is 1 (equal or no weights given)
  double weight_scale = 1;    ///< the largest given weight (1 when none were given)
  double weight_sum = 0;      ///< sum of the scaled weights, >= 1
  double weight_sq_sum = 0;   ///< sum of their squares, >= 1
  double effective_count() const { return weight_sum * weight_sum / weight_sq_sum; }
  /// sum w_i in the caller's units (+inf only if that exceeds the largest double).
  double total_weight() const { return weight_sum * weight_scale; }
  /// K = sum w_i q_i q_i^T over the scaled weights (Eigen's coefficient order
  /// x, y, z, w), formed in the same pass as the input checks: the chordal
  /// and quaternion-eigen means, the iterations' start, the eigengap and a
  /// lower bound on the enclosing ball all come from it.
  Eigen::Matrix4d k = Eigen::Matrix4d::Zero();
  /// MeanOptions::keep_residuals: fill_statistics stores residuals_rad.
  bool keep_residuals = true;
  /// An active subset of another Prepared (robust_mean's screening for tukey
  /// and tls): sum w f(theta) of the samples left out, every one beyond the
  /// loss's scale (f constant there), so that m_estimator_sums' cost is the
  /// whole input's. 0 otherwise.
  double excluded_cost = 0;
};

/// Validates `options` (validate(options, method)), then checks and
/// normalizes; throws InvalidInput("METHOD: what") for no samples,
/// a non-finite or zero quaternion or one whose norm is farther from 1 than
/// options.unit_norm_tolerance, a weight count mismatch, a negative or
/// non-finite weight, or all weights zero.
Prepared prepare(SampleSpan samples, const Weights& weights, const char* method, const MeanOptions& options);

/// q / |q| for a sample claimed to be a unit quaternion; throws InvalidInput
/// ("WHAT has a non-finite component / has zero norm / has norm N, not 1")
/// when it is not one to within `tolerance`.
Eigen::Quaterniond checked_unit_sample(const Eigen::Quaterniond& q, double tolerance, const std::string& what);

/// Residual e = log(m^-1 q) in m's right tangent space (sign of q irrelevant),
/// the inner operation of every iterative mean; m_conj = m^-1.
///
/// With d = m^-1 q = (w, v), w >= 0, s = |v|: theta/2 = atan(s / w), so
/// e = (2 atan(x) / x) v / w with x = s / w. For x <= 0.66 (theta <= 66.8 deg)
/// atan(x) / x = 1 + z P(z) / Q(z), z = x^2, with the degree 4/5 rational of
/// Cephes' atan (S. Moshier, Cephes Math Library, atan.c; relative error near
/// 1e-16 on that range): no sqrt, no atan2, two divisions, and exact scale
/// invariance in d. Larger angles take so3::log_quat.
inline Eigen::Vector3d residual(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond d = m_conj * q;
  const double w = d.w() < 0 ? -d.w() : d.w();
  const double sign = d.w() < 0 ? -1.0 : 1.0;
  const Eigen::Vector3d v = d.vec();
  const double s2 = v.squaredNorm();
  if (s2 <= 0.4356 * w * w) {  // x <= 0.66
    const double inv_w = 1.0 / w;
    const double z = s2 * inv_w * inv_w;
    const double p = (((-8.750608600031904122785e-1 * z - 1.615753718733365076637e1) * z -
                       7.500855792314704667340e1) * z - 1.228866684490136173410e2) * z -
                     6.485021904942025371773e1;
    const double den = ((((z + 2.485846490142306297962e1) * z + 1.650270098316988542046e2) * z +
                         4.328810604912902668951e2) * z + 4.853903996359136964868e2) * z +
                       1.945506571482613964425e2;
    return (sign * 2.0 * inv_w * (1.0 + z * p / den)) * v;
  }
  return so3::log_quat(d);
}

/// Hot loops, compiled also for AVX2 + FMA with run-time dispatch where the
/// compiler and target support it (core's simd_dispatch.h).
/// sum_i w_i e_i over all samples (e_i = residual(m_conj, q_i)).
Eigen::Vector3d weighted_residual_sum(const Eigen::Quaterniond& m_conj, const Prepared& in);
/// The statistics pass's per-sample median bins (2 bytes each, written by
/// the pass before any is read, so never zero-filled), in storage that is
/// reused by the next pass on the same thread instead of freed. Why: a fresh
/// 2 MB block (10^6 samples) is new pages to the kernel whenever the heap was
/// trimmed in between (e.g. after scipy's Rotation.mean in the same process:
/// ~490 page faults per call measured, +5 to 6 ns per sample on this VM,
/// where a fault costs ~12 us). Each thread keeps at most one block, of at
/// most kMaxKeptSamples bins (16 MB); a second PassBins alive at the same
/// time, or a larger one, allocates its own.
class PassBins {
 public:
  static constexpr std::size_t kMaxKeptSamples = std::size_t(1) << 23;
  PassBins() = default;
  PassBins(PassBins&& other) noexcept { *this = std::move(other); }
  PassBins& operator=(PassBins&& other) noexcept {
    release();
    storage_ = std::move(other.storage_);
    capacity_ = std::exchange(other.capacity_, 0);
    size_ = std::exchange(other.size_, 0);
    return *this;
  }
  PassBins(const PassBins&) = delete;
  PassBins& operator=(const PassBins&) = delete;
  ~PassBins() { release(); }
  /// Room for n bins (contents unspecified until written).
  void allocate(std::size_t n);
  std::uint16_t* data() { return storage_.get(); }
  const std::uint16_t* data() const { return storage_.get(); }
  bool empty() const { return size_ == 0; }

 private:
  void release() noexcept;
  std::unique_ptr<std::uint16_t[]> storage_;
  std::size_t capacity_ = 0, size_ = 0;
};

/// What the statistics pass learnt beyond MeanResult's fields, for the
/// diagnosis passes that follow (npos when no sample has positive weight).
struct PassSummary {
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  /// The first sample of positive weight with the largest residual, when that
  /// residual is pi/2 or more (the ball pass needs it); npos otherwise.
  std::size_t farthest = npos;
  /// Without residuals_rad (Prepared::keep_residuals false): the pass's
  /// rotation (conjugated) and, per sample, the median histogram's bin of its
  /// residual (2 bytes; the bins order the residuals: bin(a) < bin(b) implies
  /// a < b), or below kMedianHistogramMin samples the residuals themselves.
  Eigen::Quaterniond m_conj = Eigen::Quaterniond::Identity();
  PassBins bins;
  std::vector<double> small_residuals;
};

/// theta_i as the statistics pass computed it, for sample i alone: core's
/// kernel on that one sample (its lanes are independent, so the value is
/// bitwise the pass's), clamped to pi as the pass does.
double pass_residual(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond& q);

/// The statistics pass's residual angles after it: residuals_rad when it was
/// kept, otherwise recomputed sample by sample (pass_residual), the bins
/// telling which samples can qualify for a selection, so that every
/// diagnosis that reads residuals (the ball's core set, the farthest sample,
/// the cut-locus test) gets the same numbers either way.
class PassResiduals {
 public:
  PassResiduals(const Prepared& in, const MeanResult& stats, const PassSummary& summary);
  double at(std::size_t i) const { return values_ ? values_[i] : pass_residual(m_conj_, in_.samples()[i]); }
  /// False only when theta_i < x for certain (its bin is below x's).
  bool may_reach(std::size_t i, double x) const;
  /// Calls f(i, theta_i), in index order, for a superset of the `k` samples
  /// of positive weight (and include[i]) with the largest residuals, that
  /// holds every sample tied in residual with the k-th.
  void for_each_top(std::size_t k, const std::vector<bool>* include,
                    const std::function<void(std::size_t, double)>& f) const;
  /// Calls f(i, theta_i), in index order, for a superset of the samples of
  /// positive weight with theta_i <= hi (none is left out).
  void for_each_upto(double hi, const std::function<void(std::size_t, double)>& f) const;
  /// The first sample of positive weight with the smallest residual (npos
  /// when none) and that residual.
  std::size_t smallest(double* theta) const;
  /// Every sample's residual (residuals_rad or small_residuals), or null
  /// when the pass kept only their bins.
  const double* values() const { return values_; }

 private:
  const Prepared& in_;
  const double* values_ = nullptr;   // residuals_rad or small_residuals
  const std::uint16_t* bins_ = nullptr;
  Eigen::Quaterniond m_conj_;
};

/// The first sample of positive weight (and include[i], when given) with the
/// largest residual (the top-1 of PassResiduals).
std::size_t farthest_sample(const Prepared& in, const PassResiduals& residuals, const std::vector<bool>* include);

/// One chunk's residual rotation vectors as three arrays, e_k = (x[k], y[k],
/// z[k]): the layout core's kernel computes them in (residual_rotvecs_soa),
/// read back into 4 lanes with plain loads (no transposes either way).
struct RotvecArrays {
  const double* x;
  const double* y;
  const double* z;
  Eigen::Vector3d operator[](std::size_t k) const { return {x[k], y[k], z[k]}; }
};

/// Receives the residuals of the statistics pass chunk by chunk (at most
/// kResidualChunk samples: e[k] = e_{first + k}, angles[k] = theta_{first +
/// k}, and, for a consumer that wants_half_cot(), half_cot[k] = (theta/2)
/// cot(theta/2) of that sample from core's kernel; null otherwise), so that
/// a mean's own sums (sandwich, Hessian) ride on the same pass instead of a
/// pass of their own.
class ResidualChunkConsumer {
 public:
  virtual ~ResidualChunkConsumer() = default;
  virtual void consume(std::size_t first, std::size_t n, RotvecArrays e, const double* angles,
                       const double* half_cot) = 0;
  virtual bool wants_half_cot() const { return false; }
};
inline constexpr std::size_t kResidualChunk = 256;

/// ONE pass over the samples: fills rotation (canonical), count, weights,
/// residuals_rad, rms/median/max (over positive weights), scatter_covariance
/// and the L2 mean_covariance scatter / (n_eff - 1). The residuals come from
/// core's batched kernels (detail/residual_kernels.h) in chunks of
/// kResidualChunk; the median from a histogram filled in the same pass (then
/// one pass over residuals_rad, not the samples, and a selection within one
/// or two bins).
void fill_statistics(const Prepared& in, const Eigen::Quaterniond& mean, MeanResult* out,
                     PassSummary* summary = nullptr, ResidualChunkConsumer* consumer = nullptr);

/// MeanResult of `options.rotation_only`: rotation, count, weights, eigengap;
/// NaN statistics, no ball; unique by the eigengap when `eigengap_decides`,
/// otherwise false with the reason "not diagnosed (rotation_only)".
void fill_rotation_only(const Prepared& in, const Eigen::Quaterniond& mean, bool eigengap_decides, MeanResult* out);

/// Bounds on the radius of the smallest geodesic ball holding a set of
/// samples: `upper` is the measured radius of a ball that holds them all
/// (sound), `lower` a radius below which no ball holds them (sound).
struct BallBounds {
  double upper = std::numeric_limits<double>::quiet_NaN();
  double lower = 0;
};

/// The uniqueness ball of every sample of positive weight, decided in at
/// most ONE pass over the samples (none when the mean's own farthest sample,
/// out->max_residual_rad, is within pi/2): sets enclosing_radius_rad (the
/// upper bound), within_uniqueness_ball, and when not within, the reason
/// (provably outside, or undecided in one pass, with both bounds), clearing
/// `unique` when `ball_decides_uniqueness`. See ball_bounds in mean_common.cpp.
void decide_ball(const Prepared& in, const MeanResult& stats, const PassSummary& summary, UniquenessDiagnosis* u,
                 bool ball_decides_uniqueness);

/// The lower bound on the enclosing radius from K alone (no pass): for any
/// ball of radius r about c holding the samples, |c . q_i| >= cos(r/2), so
/// lambda_max(K) / sum w >= c^T K c / sum w >= cos^2(r/2):
/// r >= 2 acos(sqrt(lambda_max / sum w)).
double ball_lower_bound_from_moments(const Prepared& in);

/// The relative eigengap (lambda_1 - lambda_2) / sum w of K (no pass).
double relative_eigengap(const Prepared& in);

/// The quaternion-eigen (= chordal) mean from K (no pass) and its eigengap.
Eigen::Quaterniond quaternion_mean(const Prepared& in, double* relative_gap);

/// Dominant eigenvector of K (Eigen order x, y, z, w) as a canonical quaternion
/// and the relative eigengap (lambda_1 - lambda_2) / weight_sum.
Eigen::Quaterniond dominant_eigenvector(const Eigen::Matrix4d& k, double weight_sum, double* relative_gap);

/// The sandwich covariance of an M-estimator, A^-1 B A^-T n_eff / (n_eff - 1),
/// from its sums A = sum w d psi / d e and B = sum w^2 psi psi^T (Huber 1967);
/// NaN when n_eff <= 1 or A is singular.
inline Eigen::Matrix3d sandwich_from_sums(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double n_eff) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(n_eff > 1)) return Eigen::Matrix3d::Constant(nan);
  Eigen::FullPivLU<Eigen::Matrix3d> lu(a);
  if (!lu.isInvertible()) return Eigen::Matrix3d::Constant(nan);
  const Eigen::Matrix3d a_inv = lu.inverse();
  return a_inv * b * a_inv.transpose() * (n_eff / (n_eff - 1.0));
}

/// The IRLS weight omega(r) = rho'(r^2) of a residual angle r under `loss`
/// (core's convention: the cost of r is (1/2) rho(r^2), whose derivative in r
/// is rho'(r^2) r), and omega'(r) / r = 2 rho''(r^2), the two numbers the
/// Hessian and the sandwich covariance need.
///
/// Core clamps rho' of huber, soft_l1 and cauchy at the smallest normal
/// double, as Ceres does, so that a Gauss-Newton step stays defined. Here a
/// weight that small is no weight: times a residual below pi its pull
/// underflows anyway, and a sample so far beyond the scale must count as
/// giving no support (the flat-cost diagnosis, robust_weights of 0).
struct LossDerivatives {
  double omega;
  double omega_prime_over_r;
};
inline double irls_weight(double rho_prime) {
  return rho_prime > std::numeric_limits<double>::min() ? rho_prime : 0.0;
}
/// weight[i] = the IRLS weight of residual angle r[i] under `loss`
/// (robust_weights_of's values, from a buffer).
void robust_weights_into(const double* r, std::size_t n, const RobustLoss& loss, double* weight);
inline double irls_weight(const RobustLoss& loss, double r_squared) {
  return irls_weight(loss.weight(r_squared));
}
inline LossDerivatives loss_derivatives(const RobustLoss& loss, double r_squared) {
  double rho[3];
  loss.evaluate(r_squared, rho);
  return {irls_weight(rho[1]), 2.0 * rho[2]};
}

/// Sandwich covariance of an M-estimator with influence psi_i = omega_i e_i:
/// A^-1 B A^-T * n_eff / (n_eff - 1), A = sum w_i d psi_i / d e_i,
/// B = sum w_i^2 psi_i psi_i^T, normalized by sum w (Huber 1967). Samples with
/// theta_i < kCoincidentRad are skipped for the L1 median (psi undefined there).
/// `omega(r)` and `omega_prime_over_r(r)` give the loss; NaN when singular.
/// A consumer of the statistics pass (no pass of its own).
template <typename Omega, typename OmegaPrime>
class SandwichSums : public ResidualChunkConsumer {
 public:
  SandwichSums(const Prepared& in, Omega omega, OmegaPrime omega_prime_over_r, bool skip_coincident)
      : in_(in), omega_(omega), omega_prime_over_r_(omega_prime_over_r), skip_coincident_(skip_coincident) {}
  void consume(std::size_t first, std::size_t n, RotvecArrays rotvecs, const double* angles,
               const double*) override {
    for (std::size_t k = 0; k < n; ++k) {
      const double w = in_.weight(first + k);
      if (w == 0) continue;
      const Eigen::Vector3d e = rotvecs[k];
      const double r = angles[k];
      if (skip_coincident_ && r < kCoincidentRad) continue;
      const double om = omega_(r);
      a_ += w * (om * Eigen::Matrix3d::Identity() + omega_prime_over_r_(r) * e * e.transpose());
      const Eigen::Vector3d psi = om * e;
      b_ += (w * w) * psi * psi.transpose();
    }
  }
  Eigen::Matrix3d covariance() const { return sandwich_from_sums(a_, b_, in_.effective_count()); }

 private:
  const Prepared& in_;
  Omega omega_;
  OmegaPrime omega_prime_over_r_;
  bool skip_coincident_;
  Eigen::Matrix3d a_ = Eigen::Matrix3d::Zero(), b_ = Eigen::Matrix3d::Zero();
};

/// Riemannian Hessian (3x3, right tangent of `mean`) of sum w rho(theta_i^2) / 2,
/// and through `descent` minus its gradient, sum w omega_i e_i.
Eigen::Matrix3d robust_hessian(const Prepared& in, const RobustLoss& loss, const Eigen::Quaterniond& mean,
                               Eigen::Vector3d* descent = nullptr);

/// Up to two Riemannian Newton steps from a converged robust estimate (each
/// kept only if H is positive definite, the step below 1e-6 rad and the
/// gradient shrinks): resolves the minimizer to rounding, whatever the
/// stopping point of the iteration before. `gradient_norm`: |gradient| / sum w.
Eigen::Quaterniond newton_refine(const Prepared& in, const RobustLoss& loss, const Eigen::Quaterniond& mean,
                                 double* gradient_norm);

/// The Weiszfeld iteration of l1_median from the chordal mean, rotation only:
/// the robust means' start, without the statistics of the public l1_median.
/// `eigengap` (optional): the relative eigengap of sum w q q^T.
IterationOutcome l1_median_iteration(const Prepared& in, const MeanOptions& options, double* eigengap = nullptr);

/// The IRLS iteration of robust_mean from `start`: its fixed points are the
/// stationary points of sum w rho(theta_i^2). Stops when the step and the
/// distance still to go are at most options.tolerance_rad (converged, then
/// polished by newton_refine), after options.max_iterations updates, or when
/// no sample has a positive IRLS weight (no_support: tls with every sample
/// beyond the scale).
IterationOutcome robust_irls(const Prepared& in, const Eigen::Quaterniond& start, const RobustMeanOptions& options);

/// Marks `out` not unique because no sample has a positive IRLS weight at the
/// estimate (IterationOutcome::no_support), naming the loss and scale used.
void mark_flat_robust_cost(const RobustMeanOptions& options, MeanResult* out);

}  // namespace detail
}  // namespace average
}  // namespace rotkit
