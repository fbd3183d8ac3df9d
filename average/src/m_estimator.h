// The geodesic M-estimators' sums in one vectorized pass, Newton's method on
// them, and the subsample that starts the iterations on large inputs (not
// installed). Used by l1_median (f = theta) and the robust means
// (f = rho(theta^2) / 2); karcher_mean uses the subsample only.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mean_internal.h"
#include "rotkit/core/robust_loss.h"

namespace rotkit {
namespace average {
namespace detail {

/// The per-sample cost f(theta_i) of a geodesic M-estimator: f = theta (the
/// L1 median, `l1`) or f = rho(theta^2) / 2 under `loss` (LossKind::none:
/// theta^2 / 2, the Karcher mean). omega = f'(theta) / theta is the IRLS
/// weight (1 / theta for L1, rho'(theta^2) otherwise).
struct Influence {
  bool l1 = false;
  RobustLoss loss{LossKind::none, 1.0};
};

/// Sums over the samples of positive weight at an estimate m, e_i = log(m^-1 R_i),
/// theta_i = |e_i|, u_i = e_i / theta_i:
///   pull      = sum w omega e            (minus the Riemannian gradient of sum w f)
///   omega_sum = sum w omega              (the IRLS / Weiszfeld denominator)
///   hessian   = sum w [f'' u u^T + omega (theta/2) cot(theta/2) (I - u u^T)]
///             (the Riemannian Hessian of sum w f under right perturbation; the
///             factor (theta/2) cot(theta/2) is the curvature of SO(3) with the
///             angle metric, e.g. Manton 2004; f'' = omega + theta^2 omega'/theta)
///   a, b      = sum w d(omega e)/de, sum w^2 omega^2 e e^T (sandwich, Huber 1967)
/// L1: samples with theta < kCoincidentRad are left out of every sum, their
/// weight is coincident_weight (Weiszfeld's eta, Vardi and Zhang 2000).
struct MSums {
  Eigen::Vector3d pull = Eigen::Vector3d::Zero();
  double omega_sum = 0;
  double coincident_weight = 0;
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d b = Eigen::Matrix3d::Zero();
  bool has_hessian = true;  ///< false: `hessian` was not summed (MSumsConsumer without it)
  /// sum w f(theta) when asked for (m_estimator_sums with `cost`), NaN otherwise.
  double cost = std::numeric_limits<double>::quiet_NaN();
};

/// f(theta) = rho(theta^2) / 2 for a loss kind known at compile time, from
/// s = theta^2 (RobustLoss::rho's expressions: tests/average checks that they
/// agree): the cost the safeguards of the Newton and accelerated iterations
/// compare. LossKind::none: theta^2 / 2.
template <LossKind K>
inline double half_rho(double s, double scale, double c2) {
  if constexpr (K == LossKind::none) {
    return 0.5 * s;
  } else if constexpr (K == LossKind::huber) {
    return s <= c2 ? 0.5 * s : scale * std::sqrt(s) - 0.5 * c2;
  } else if constexpr (K == LossKind::soft_l1) {
    return s / (std::sqrt(1.0 + s / c2) + 1.0);
  } else if constexpr (K == LossKind::cauchy) {
    return 0.5 * c2 * std::log1p(s / c2);
  } else if constexpr (K == LossKind::arctan) {
    return 0.5 * c2 * std::atan(s / c2);
  } else if constexpr (K == LossKind::geman_mcclure) {
    return 0.5 * s * (c2 / (c2 + s));
  } else if constexpr (K == LossKind::tukey) {
    if (!(s <= c2)) return c2 / 6.0;
    const double v = 1.0 - s / c2;
    return s / 6.0 * (1.0 + v + v * v);
  } else {
    static_assert(K == LossKind::truncated_least_squares, "every LossKind is handled");
    return 0.5 * (s <= c2 ? s : c2);
  }
}

/// ONE pass over the samples (core's batched residual kernel, 4 samples at a
/// time with AVX2, then the loss for its kind compiled into the loop): pull,
/// omega_sum, coincident_weight and, when `hessian`, the Hessian (not a, b);
/// when `cost`, also sum w f(theta) (a scalar loop over the chunk's angles,
/// the same on every instruction set).
MSums m_estimator_sums(const Prepared& in, const Eigen::Quaterniond& mean, const Influence& f, bool hessian,
                       bool cost = false);

/// The same sums, a and b included, from the statistics pass's chunks (no pass
/// of its own). `mean` is the estimate the statistics pass is made at.
/// The running sums of MSums, as scalars (kept in registers by the loops).
struct MAccumulator {
  double px = 0, py = 0, pz = 0, omega_sum = 0, eta = 0;
  double h_iso = 0, hxx = 0, hxy = 0, hxz = 0, hyy = 0, hyz = 0, hzz = 0;
  double a_iso = 0, axx = 0, axy = 0, axz = 0, ayy = 0, ayz = 0, azz = 0;
  double bxx = 0, bxy = 0, bxz = 0, byy = 0, byz = 0, bzz = 0;
  MSums sums() const;
};

class MSumsConsumer : public ResidualChunkConsumer {
 public:
  /// The sums at the estimate whose residuals the pass hands it (the
  /// Hessian's (theta/2) cot(theta/2) comes with them: wants_half_cot()).
  /// `hessian` false: everything but the Hessian (l1_median's statistics:
  /// Newton's last check reuses the Hessian of the evaluation before).
  MSumsConsumer(const Prepared& in, const Influence& f, bool hessian = true) : in_(in), f_(f), hessian_(hessian) {}
  void consume(std::size_t first, std::size_t n, RotvecArrays rotvecs, const double* angles,
               const double* half_cot) override;
  bool wants_half_cot() const override { return hessian_; }
  MSums sums() const {
    MSums s = acc_.sums();
    s.has_hessian = hessian_;
    return s;
  }

 private:
  const Prepared& in_;
  Influence f_;
  bool hessian_;
  MAccumulator acc_;
};

/// Large inputs start the iterations on a subsample (MeanOptions::subsample_min_count):
/// kSubsampleCount samples of the input at evenly spaced indices, with their
/// weights (unit weights stay unit), K formed over them. The start of the
/// full Newton steps needs only be in the basin of quadratic convergence; its
/// error is the subsample's statistical error, ~ spread / sqrt(kSubsampleCount).
inline constexpr std::size_t kSubsampleCount = 8192;
/// The subsample's iterations stop at this (or the caller's looser) tolerance:
/// their answer is only a start, ~1e-3 rad from the full data's minimizer
/// (its statistical error), whatever the tolerance below that.
inline constexpr double kSubsampleToleranceRad = 1e-7;
/// The robust means' L1 start on the subsample needs only reach the basin of
/// the majority.
inline constexpr double kSubsampleStartToleranceRad = 1e-4;
bool use_subsample(const Prepared& in, const MeanOptions& options);
/// The subsample of `in`; weight_sum 0 when no subsampled sample has weight.
Prepared subsample(const Prepared& in);

/// Samples spread nearly uniformly: lambda_max(K) / sum w <= 1/3, i.e. every
/// ball holding them has a radius of at least 2 acos(sqrt(1/3)) = 109.5
/// degrees (the bound from K, no pass). There the geodesic and robust means
/// are not unique and their iterations wander instead of converging.
bool nearly_uniform(const Prepared& in);

/// Newton's method on sum w f over the full samples from `start`: at each
/// estimate the sums (m_estimator_sums with the cost, or `final_pass` when the
/// quadratic convergence predicts that this evaluation finds a step within
/// tolerance: then the statistics pass is that evaluation, and a right
/// prediction saves a pass), the step H^-1 pull, and the update R exp(step).
/// Stops converged when the step is at most tolerance_rad (the estimate is
/// then within about that of the minimizer: Newton converges quadratically),
/// not converged after max_updates, and `failed` when Newton is not the right
/// tool there (H not positive definite, a step beyond kNewtonTrustRad or not
/// halving the one before, L1 at a sample, or the cost risen beyond rounding:
/// then `mean` is the estimate before that update): the caller then falls
/// back to the plain iteration. Under tukey and tls (may_cut_first_step) the
/// first step alone may exceed kNewtonTrustRad: it is then cut to that length (Tukey's biweight with its
/// scale below the spread: its minimum is the mode of the readings, which a
/// subsample of 8192 places ~0.05 rad off, with a Hessian 50 times flatter
/// than IRLS's weights assume, where Newton's steps from there shrink
/// 0.05, 0.017, 0.003, 2e-4, 1e-6, 2e-11), and the cost check keeps it a
/// descent (a risen cost reverts it).
inline constexpr double kNewtonTrustRad = 0.05;
/// Cap on the full Newton updates (a start in the basin needs 2 to 4; a cut
/// first step 6 or 7).
inline constexpr int kMaxNewtonUpdates = 20;
/// Relative rounding allowance of a cost sum (N terms summed in chunks of
/// four lanes: ~sqrt(N) eps relative for N ~ 1e6, with a margin): a cost
/// within it of the one before has not risen.
inline constexpr double kCostRounding = 1e-12;
/// Newton steps cut to kNewtonTrustRad at most (tukey, tls), each kept only
/// when the cost fell.
inline constexpr int kMaxCutSteps = 4;
/// The losses whose first Newton step may be cut (and whose Newton passes sum
/// the cost for the check): tukey and tls, with compact support and a
/// polynomial cost (summing log1p or atan per sample would cost the others
/// more than the cut saves; they start within the trust radius).
inline bool may_cut_first_step(const Influence& f) {
  return !f.l1 && (f.loss.kind == LossKind::tukey || f.loss.kind == LossKind::truncated_least_squares);
}
struct NewtonOutcome {
  Eigen::Quaterniond mean = Eigen::Quaterniond::Identity();
  int updates = 0;
  double last_step = 0;   ///< norm of the last update applied (0 when none)
  double gradient = 0;    ///< |gradient| / sum w at `mean` (L1: the smallest subgradient)
  bool converged = false;
  bool failed = false;
  bool fused = false;     ///< the last evaluation, at `mean`, was final_pass
  bool left_region = false;  ///< stopped at `mean`, max_travel or more from `start`
};
/// The early Newton passes in single precision (m_estimator_sums_single):
/// huber, soft_l1, cauchy, arctan and Geman-McClure at a scale in
/// [kSingleMinScaleRad, kSingleMaxScaleRad] (where c^2 and the weights'
/// powers stay normal floats).
inline constexpr double kSingleMinScaleRad = 1e-3;
inline constexpr double kSingleMaxScaleRad = 1e3;
bool single_precision_applies(const Influence& f);
/// m_estimator_sums' pull, omega_sum and Hessian (no cost, no a, b) with
/// every per-sample term in float (8 lanes with AVX2 + FMA, a portable float
/// loop otherwise) and partial sums of at most 32 terms per lane added in
/// double. They are the sums at `*base`, the estimate rounded to float and
/// normalized (not at `mean`: ~6e-8 rad apart), so a Newton step from them
/// is taken from `*base`. Accuracy: the terms' float rounding, random from
/// sample to sample (tests/average/test_single_newton.cpp measures the step
/// against the double one); only where single_precision_applies(f).
MSums m_estimator_sums_single(const Prepared& in, const Eigen::Quaterniond& mean, Eigen::Quaterniond* base,
                              const Influence& f);
/// A pass in single precision is taken only where the step it finds is
/// expected to be at least this long: the first one, and a later one where
/// quadratic convergence predicts it (|step_k| ~ C |step_k-1|^2, C from the
/// two steps before, at most 1 / rad: Huber's and soft_l1's first steps
/// shrink irregularly, their C from them up to 50 where the next step came
/// out 100 times below that prediction; a C too small only costs a double
/// pass where a float one would have done). Its error, ~1e-10 rad on 10^6
/// readings (the float rounding of the terms, random), then leaves the next
/// (double) step where it would be: a shorter step would be the one before
/// the last, where that error would cost a pass.
inline constexpr double kSingleMinPredictedStepRad = 1e-5;

template <typename FinalPass>
NewtonOutcome newton_iterate(const Prepared& in, const Eigen::Quaterniond& start, const Influence& f,
                             double tolerance_rad, int max_updates, bool can_fuse, FinalPass&& final_pass,
                             bool fuse_first = false,
                             double max_travel = std::numeric_limits<double>::infinity(),
                             bool single_precision = false) {
  NewtonOutcome out;
  out.mean = start;
  bool predicted_last = can_fuse && fuse_first;
  Eigen::Matrix3d previous_hessian = Eigen::Matrix3d::Zero();
  Eigen::Quaterniond previous_mean = start;
  double previous_cost = std::numeric_limits<double>::quiet_NaN(), previous_gradient = 0;
  const bool cut_first = may_cut_first_step(f);
  int cuts = 0;
  bool last_cut = false;
  // Single precision for the early passes (kSingleMinPredictedStepRad); an
  // outcome that ends the iteration (converged, failed, the cap) is never
  // decided by such a pass: the same estimate is then evaluated again in
  // double, and every later pass is double.
  bool single_allowed = single_precision && single_precision_applies(f);
  double step_before_last = 0;
  for (;;) {
    bool single = false;
    if (single_allowed && !predicted_last) {
      if (out.updates == 0) {
        single = true;
      } else {
        const double c = out.updates >= 2 && step_before_last > 0
                             ? std::min(1.0, out.last_step / (step_before_last * step_before_last))
                             : 1.0;
        single = c * out.last_step * out.last_step >= kSingleMinPredictedStepRad;
      }
      if (!single) single_allowed = false;
    }
    Eigen::Quaterniond base = out.mean;
    MSums s = predicted_last ? final_pass(static_cast<const Eigen::Quaterniond&>(out.mean))
              : single       ? m_estimator_sums_single(in, out.mean, &base, f)
                             : m_estimator_sums(in, out.mean, f, true, cut_first);
    out.fused = predicted_last;
    // The safeguard of a descent method: an update that raised the cost beyond
    // rounding is undone (the fused pass has no cost: it comes after a
    // predicted step of ~1e-7 rad, too small for the cost to resolve).
    if (out.updates > 0 && std::isfinite(s.cost) && std::isfinite(previous_cost) &&
        s.cost > previous_cost + kCostRounding * std::abs(previous_cost)) {
      out.mean = previous_mean;
      out.gradient = previous_gradient;
      out.fused = false;
      out.failed = true;
      break;
    }
    previous_cost = s.cost;
    // A final pass without the Hessian: the one of the evaluation before, a
    // step of |step| ~ 1e-7 rad away, changes the check of a step ~1e-15 by
    // a relative 1e-7 at most.
    if (!s.has_hessian) s.hessian = previous_hessian;
    previous_hessian = s.hessian;
    if (f.l1 && s.coincident_weight > 0) {
      out.failed = true;  // a subgradient, not a gradient: Weiszfeld with Vardi and Zhang's step
      break;
    }
    out.gradient = s.pull.norm() / in.weight_sum;
    const Eigen::LLT<Eigen::Matrix3d> llt(s.hessian);
    Eigen::Vector3d step = llt.solve(s.pull);
    double n = step.norm();
    // A single-precision pass that would end the iteration: again in double.
    if (single && (llt.info() != Eigen::Success || !std::isfinite(n) || n <= tolerance_rad ||
                   n > kNewtonTrustRad || (out.updates > 0 && n > 0.5 * out.last_step) ||
                   out.updates >= max_updates)) {
      single_allowed = false;
      continue;
    }
    if (llt.info() != Eigen::Success) {
      out.failed = true;
      break;
    }
    if (!std::isfinite(n)) {
      out.failed = true;
      break;
    }
    if (n <= tolerance_rad) {
      out.converged = true;
      break;
    }
    // A step beyond the trust radius is cut to it (see above), at most
    // kMaxCutSteps times; the halving test applies to steps after an uncut one.
    const bool cut = cut_first && cuts < kMaxCutSteps && n > kNewtonTrustRad;
    if (cut) {
      step *= kNewtonTrustRad / n;
      n = kNewtonTrustRad;
      ++cuts;
    }
    if (n > kNewtonTrustRad || (out.updates > 0 && !last_cut && n > 0.5 * out.last_step)) {
      out.failed = true;
      break;
    }
    if (out.updates >= max_updates) break;
    // Quadratic convergence: |step_k+1| ~ C |step_k|^2 with C ~ |step_k| / |step_k-1|^2.
    predicted_last = can_fuse && out.updates > 0 && n * n * n <= tolerance_rad * out.last_step * out.last_step;
    previous_mean = out.mean;
    previous_gradient = out.gradient;
    last_cut = cut;
    out.mean = base * so3::exp_quat(step);  // base: the point the sums are at
    out.mean.normalize();
    step_before_last = out.last_step;
    out.last_step = n;
    ++out.updates;
    if (max_travel < std::numeric_limits<double>::infinity() &&
        so3::log_quat(Eigen::Quaterniond(start.conjugate() * out.mean)).norm() >= max_travel) {
      out.left_region = true;
      break;
    }
  }
  return out;
}

/// Screening for the losses with compact support (tukey, tls: a sample at
/// theta >= loss.scale has no gradient, Hessian or weight, and a constant
/// cost): the samples within loss.scale + margin of `center`, found from
/// |center . q| > cos((scale + margin) / 2) (a dot product, no logarithm),
/// copied into `active` with their weights, weight_sum and K of `in` kept
/// and excluded_cost the constant cost of the rest. While an estimate stays
/// closer than `margin` to `center`, every sum of m_estimator_sums over
/// `active` equals the one over `in` (to summation order): the iterations run
/// over the active samples only (e.g. 11% of 10-degree readings under a
/// 5-degree scale). The margin is the largest of 0.2, 0.1, 0.05, 0.025 rad
/// whose active set holds at most 1/8 of the samples (the copy's memory);
/// false when none does (or the loss has no compact support).
bool active_subset(const Prepared& in, const Eigen::Quaterniond& center, const RobustLoss& loss, Prepared* active,
                   double* margin);

/// Narrows `active`, an active subset screened around some centre c with
/// margin m (active_subset), in place to its samples within scale + `margin`
/// of `center`, and updates excluded_cost. Requires d(c, center) + margin <=
/// m: every sample of the full input within scale + margin of `center` is
/// then within scale + m of c (triangle inequality), so the result is the
/// active subset around `center` with that margin, found without a pass over
/// the full input. For the iterations once they settle (tls moves ~1e-3 rad
/// in its last 25 IRLS updates at 10^6 10-degree readings under a 5-degree
/// scale, while a margin of 0.05 keeps 3.5 times the inliers).
void narrow_active_subset(Prepared* active, const Eigen::Quaterniond& center, const RobustLoss& loss, double margin);

/// active_subset's copy of the samples is taken from storage the thread kept
/// from the last screening (recycle_active_copy), so that a screening does
/// not write to fresh pages: after the heap was trimmed (e.g. by scipy's
/// Rotation.mean in the same process) a fresh 3.5 MB copy (tls at 1e6
/// 10-degree readings) faulted ~800 pages per call, +10 ns per sample. At
/// most kMaxKeptActiveSamples quaternions (16 MB) are kept per thread.
inline constexpr std::size_t kMaxKeptActiveSamples = std::size_t(1) << 19;
void recycle_active_copy(Prepared* active);

/// robust_mean / robust_mean_ceres: statistics, sandwich covariance, outlier
/// flags and the ball of the inliers at the final rotation, in one pass (two
/// when the ball needs one). Returns the M-estimator sums of the statistics
/// pass (pull, Hessian at `mean`; empty with rotation_only).
MSums finish_robust(const Prepared& in, const Eigen::Quaterniond& mean, const RobustMeanOptions& options,
                    MeanResult* out);

/// robust_irls with its stall rule given (`stop_when_stalled`: the caller's
/// nearly_uniform of the full data, for a subsample) and Newton's polish
/// (newton_refine) only when `refine`.
IterationOutcome robust_irls(const Prepared& in, const Eigen::Quaterniond& start, const RobustMeanOptions& options,
                             bool stop_when_stalled, bool refine);

/// IRLS with Anderson acceleration (Walker and Ni, SIAM J. Numer. Anal. 2011,
/// type II, memory kAndersonMemory) of its fixed-point map in the chart
/// x -> start exp(x), safeguarded by the cost: an accelerated point is kept
/// only if sum w f did not rise beyond rounding (kCostRounding) over the last
/// kept point; otherwise the plain IRLS step from that point follows (a
/// majorize-minimize step for these losses, rho concave in r^2: it never
/// raises the cost), and the history restarts. Stops as robust_irls (step
/// and distance still to go, here the accelerated point's distance, within
/// tolerance_rad; max_iterations evaluations after the first; the stall
/// rule), then Newton's polish (newton_refine) when converged. For tls,
/// whose IRLS contracts by ~0.95 per update at a scale below the spread.
/// With settle_rad > 0 it also stops (`settled`, not converged) once the
/// last two kept points each moved at most settle_rad and the IRLS step is
/// that short too: where the caller narrows the active set and goes on.
inline constexpr int kAndersonMemory = 3;
IterationOutcome accelerated_irls(const Prepared& in, const Eigen::Quaterniond& start, const RobustMeanOptions& options,
                                  bool stop_when_stalled, double settle_rad = 0);

/// The Weiszfeld iteration of the L1 median from `start` (l1_median_iteration's
/// step), stopping as `rule` says.
IterationOutcome weiszfeld_iterate(const Prepared& in, const Eigen::Quaterniond& start, const StopRule& rule);

}  // namespace detail
}  // namespace average
}  // namespace rotkit
