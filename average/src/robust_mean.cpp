// Robust M-estimate of a rotation by IRLS on the manifold.
#include <cmath>
#include <string>

#include "mean_internal.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace average {

namespace detail {

IterationOutcome robust_irls(const Prepared& in, const Eigen::Quaterniond& start, const RobustMeanOptions& options) {
  const RobustLoss& loss = options.loss;
  const std::size_t n = in.samples().size();
  // IRLS converges linearly: with contraction q = |step_k| / |step_k-1| the
  // estimate is still about |step_k| q / (1 - q) from the fixed point, which
  // for slow contraction (q near 1: Geman-McClure, tls near the scale)
  // exceeds the step. Stop when both are below the tolerance, so that the
  // answer, not only the last step, is resolved to tolerance_rad.
  StopRule rule = stop_rule(options, /*use_contraction_estimate=*/true);
  // Nearly uniform samples (the bound from K, as for Karcher and the L1
  // median): stop, not converged, once three updates have not halved the
  // step, rather than wander for every allowed iteration (200 passes of ~40 ns
  // per sample on uniform readings). An inlier cluster among the uniform
  // readings still contracts, and converges as before.
  rule.stop_when_stalled = ball_lower_bound_from_moments(in) >= 2.0 * std::acos(std::sqrt(1.0 / 3.0));
  IterationOutcome out = iterate(start, rule, [&](const Eigen::Quaterniond& mean) {
    // Weighted Karcher step with omega_i = rho'(theta_i^2) frozen at the
    // current estimate; sum w omega e is minus the gradient of sum w rho / 2.
    const Eigen::Quaterniond m_conj = mean.conjugate();
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    double omega_sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (in.weight(i) == 0) continue;
      const Eigen::Vector3d e = residual(m_conj, in.samples()[i]);
      const double wo = in.weight(i) * irls_weight(loss, e.squaredNorm());
      weighted += wo * e;
      omega_sum += wo;
    }
    StepAt s;
    s.gradient = weighted.norm() / in.weight_sum;
    s.no_support = omega_sum == 0;  // tls: every sample beyond the scale
    if (!s.no_support) s.step = weighted / omega_sum;
    return s;
  });
  // The stopping point of a linearly convergent iteration depends on where
  // it started and on rounding (weights w versus c w); Newton steps from there
  // land on the minimizer itself.
  if (out.converged) out.mean = newton_refine(in, loss, out.mean, &out.gradient);
  return out;
}

}  // namespace detail

MeanResult robust_mean(const Samples& samples, const Weights& weights, const RobustMeanOptions& options) {
  return robust_mean(SampleSpan(samples), weights, options);
}

MeanResult robust_mean(SampleSpan samples, const Weights& weights, const RobustMeanOptions& options) {
  validate(options, "robust_mean");
  const detail::Prepared in = detail::prepare(samples, weights, "robust_mean", options);
  // The L1 median is the robust start (breakdown point 50%): the non-convex
  // losses then settle in the basin of the majority.
  const Eigen::Quaterniond start = canonical(detail::l1_median_iteration(in, options).mean);
  const detail::IterationOutcome irls = detail::robust_irls(in, start, options);
  MeanResult out;
  detail::finish_robust(in, irls.mean, options, &out);
  detail::report_iterations(irls, &out);
  if (irls.no_support) detail::mark_flat_robust_cost(options, &out);
  if (irls.stalled) {
    out.uniqueness.unique = false;
    if (!out.uniqueness.reason.empty()) out.uniqueness.reason += "; ";
    out.uniqueness.reason += "IRLS stopped after " + std::to_string(irls.iterations) +
                             " updates, not converged: three updates did not halve the step on samples spread "
                             "nearly uniformly, with no cluster the loss can settle on";
  }
  return out;
}

}  // namespace average
}  // namespace rotkit
