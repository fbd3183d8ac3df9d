// Robust M-estimate of a rotation by IRLS on the manifold.
#include <cmath>
#include <string>

#include "mean_internal.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace average {

namespace detail {

IrlsOutcome robust_irls(const Prepared& in, const Eigen::Quaterniond& start, const RobustMeanOptions& options,
                        int max_iterations) {
  const LossWeight loss{options.loss, options.scale_rad};
  IrlsOutcome out;
  out.mean = start;
  const std::size_t n = in.samples().size();
  for (;;) {
    // Weighted Karcher step with omega_i = rho'(theta_i) / theta_i frozen at
    // the current estimate; sum w omega e is minus the gradient of sum w rho.
    const Eigen::Quaterniond m_conj = out.mean.conjugate();
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    double omega_sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (in.weight(i) == 0) continue;
      const Eigen::Vector3d e = residual(m_conj, in.samples()[i]);
      const double wo = in.weight(i) * loss.omega(e.norm());
      weighted += wo * e;
      omega_sum += wo;
    }
    out.gradient = weighted.norm() / in.weight_sum;
    if (omega_sum == 0) {
      out.no_support = true;  // tls: every sample beyond the scale
      break;
    }
    const Eigen::Vector3d step = weighted / omega_sum;
    const double step_norm = step.norm();
    // IRLS converges linearly: with contraction q = |step_k| / |step_k-1| the
    // estimate is still about |step_k| q / (1 - q) from the fixed point, which
    // for slow contraction (q near 1: Geman-McClure, tls near the scale)
    // exceeds the step. Stop when both are below the tolerance, so that the
    // answer, not only the last step, is resolved to tolerance_rad.
    const double q = out.last_step > 0 ? step_norm / out.last_step : 0.0;
    const double remaining = q < 1 ? step_norm * q / (1 - q) : step_norm;
    if (step_norm <= options.tolerance_rad && remaining <= options.tolerance_rad) {
      out.converged = true;
      break;
    }
    if (out.iterations >= max_iterations) break;
    out.mean = out.mean * so3::exp_quat(step);
    out.mean.normalize();
    out.last_step = step_norm;
    ++out.iterations;
  }
  // The stopping point of a linearly convergent iteration depends on where
  // it started and on rounding (weights w versus c w); Newton steps from there
  // land on the minimizer itself.
  if (out.converged) out.mean = newton_refine(in, loss, out.mean, &out.gradient);
  return out;
}

}  // namespace detail

MeanResult robust_mean(const Samples& samples, const Weights& weights, const RobustMeanOptions& options) {
  detail::check_robust_options(options, "robust_mean");
  const detail::Prepared in = detail::prepare(samples, weights, "robust_mean", options);
  // The L1 median is the robust start (breakdown point 50%): the non-convex
  // losses then settle in the basin of the majority.
  const Eigen::Quaterniond start = l1_median(in.samples(), in.weights(), options).rotation;
  const detail::IrlsOutcome irls = detail::robust_irls(in, start, options, options.max_iterations);
  MeanResult out;
  detail::finish_robust(in, irls.mean, options, &out);
  out.iterations = irls.iterations;
  out.final_step_rad = irls.last_step;
  out.final_gradient_norm = irls.gradient;
  out.converged = irls.converged;
  if (irls.no_support) detail::mark_flat_robust_cost(options, &out);
  return out;
}

}  // namespace average
}  // namespace rotkit
