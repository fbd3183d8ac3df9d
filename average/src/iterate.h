// The one iteration driver of the iterative means (not installed): Karcher
// (Gauss-Newton), L1 (Weiszfeld) and the robust means (IRLS) are all
//   R_{k+1} = R_k exp(step(R_k))
// with a step function of their own and the same stop rules and reporting.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/average/mean.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace average {
namespace detail {

/// What a step function computes at the current estimate.
struct StepAt {
  /// The update, a right tangent vector: R <- R exp(step).
  Eigen::Vector3d step = Eigen::Vector3d::Zero();
  /// Norm of the (normalized) Riemannian gradient, or the smallest
  /// subgradient, of the cost at the current estimate.
  double gradient = 0;
  /// The current estimate is a fixed point: stop, converged, `step` unused
  /// (Weiszfeld at a sample the others cannot pull away).
  bool fixed_point = false;
  /// No sample supports an update: stop, not converged, `step` unused (IRLS
  /// with every robust weight 0).
  bool no_support = false;
};

/// How an iteration stops (MeanOptions' controls plus the rule).
struct StopRule {
  double tolerance_rad = 1e-12;
  int max_iterations = 200;
  /// Also require the distance still to go, estimated from the contraction
  /// q = |step_k| / |step_k-1| of a linearly convergent iteration as
  /// |step_k| q / (1 - q), to be within tolerance_rad (IRLS: for slow
  /// contraction, q near 1, that distance exceeds the step). Without it the
  /// step alone decides (Gauss-Newton and Weiszfeld).
  bool use_contraction_estimate = false;
  /// Stop, not converged, once three updates have not halved the step
  /// (|step_k| > |step_k-3| / 2, k >= 3): the iteration wanders instead of
  /// contracting. Only for an ill-posed cost (the Karcher mean of samples
  /// spread nearly uniformly over the group, see karcher_mean), where nothing
  /// guarantees convergence and another hundred passes would buy nothing.
  bool stop_when_stalled = false;
};

/// The outcome of iterate(), as MeanResult reports it.
struct IterationOutcome {
  Eigen::Quaterniond mean = Eigen::Quaterniond::Identity();
  int iterations = 0;       ///< updates applied (<= max_iterations)
  double last_step = 0;     ///< norm of the last update applied (0 when none)
  double gradient = 0;      ///< StepAt::gradient at `mean`
  bool converged = false;   ///< stopped by the tolerance or at a fixed point
  bool no_support = false;  ///< stopped by StepAt::no_support
  bool stalled = false;     ///< stopped by StopRule::stop_when_stalled
  bool settled = false;     ///< stopped by accelerated_irls' settle_rad (not converged)
};

/// Iterates `step_at` (StepAt(const Eigen::Quaterniond& estimate)) from
/// `start`: at each estimate, stop if it is a fixed point or has no support;
/// stop converged when the update is at most tolerance_rad (and, with the
/// contraction estimate, so is the distance still to go); stop unconverged
/// after max_iterations updates; otherwise apply the update.
template <typename StepFunction>
IterationOutcome iterate(const Eigen::Quaterniond& start, const StopRule& rule, StepFunction&& step_at) {
  IterationOutcome out;
  out.mean = start;
  double applied[3] = {0, 0, 0};  // norms of the last three updates, applied[k % 3] for update k
  for (;;) {
    const StepAt s = step_at(static_cast<const Eigen::Quaterniond&>(out.mean));
    out.gradient = s.gradient;
    if (s.fixed_point) {
      out.converged = true;
      break;
    }
    if (s.no_support) {
      out.no_support = true;
      break;
    }
    const double step_norm = s.step.norm();
    double remaining = 0;
    if (rule.use_contraction_estimate) {
      const double q = out.last_step > 0 ? step_norm / out.last_step : 0.0;
      remaining = q < 1 ? step_norm * q / (1 - q) : step_norm;
    }
    if (step_norm <= rule.tolerance_rad && remaining <= rule.tolerance_rad) {
      out.converged = true;
      break;
    }
    if (rule.stop_when_stalled && out.iterations >= 3 && step_norm > 0.5 * applied[(out.iterations - 2) % 3]) {
      out.stalled = true;  // applied[(k - 2) % 3] is update k - 2, three before this one
      break;
    }
    if (out.iterations >= rule.max_iterations) break;
    out.mean = out.mean * so3::exp_quat(s.step);
    out.mean.normalize();
    out.last_step = step_norm;
    ++out.iterations;
    applied[out.iterations % 3] = step_norm;
  }
  return out;
}

/// The stop rule of MeanOptions (tolerance_rad, max_iterations).
inline StopRule stop_rule(const MeanOptions& options, bool use_contraction_estimate = false) {
  StopRule rule;
  rule.tolerance_rad = options.tolerance_rad;
  rule.max_iterations = options.max_iterations;
  rule.use_contraction_estimate = use_contraction_estimate;
  return rule;
}

/// Copies an outcome into MeanResult's iteration report.
inline void report_iterations(const IterationOutcome& o, MeanResult* out) {
  out->iterations = o.iterations;
  out->final_step_rad = o.last_step;
  out->final_gradient_norm = o.gradient;
  out->converged = o.converged;
}

}  // namespace detail
}  // namespace average
}  // namespace rotkit
