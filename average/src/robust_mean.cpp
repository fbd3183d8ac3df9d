// Robust M-estimate of a rotation by IRLS on the manifold.
#include <cmath>
#include <string>

#include "mean_internal.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace average {

MeanResult robust_mean(const Samples& samples, const Weights& weights, const RobustMeanOptions& options) {
  detail::check_robust_options(options, "robust_mean");
  const detail::Prepared in = detail::prepare(samples, weights, "robust_mean");
  // The L1 median is the robust start (breakdown point 50%): the non-convex
  // losses then settle in the basin of the majority.
  Eigen::Quaterniond mean = l1_median(in.samples(), in.weights(), options).rotation;
  const detail::LossWeight loss{options.loss, options.scale_rad};
  int iterations = 0;
  double last_step = 0, gradient = 0;
  bool converged = false;
  bool no_support = false;
  const std::size_t n = in.samples().size();
  for (;;) {
    // Weighted Karcher step with omega_i = rho'(theta_i) / theta_i frozen at
    // the current estimate; sum w omega e is minus the gradient of sum w rho.
    const Eigen::Quaterniond m_conj = mean.conjugate();
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    double omega_sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (in.weight(i) == 0) continue;
      const Eigen::Vector3d e = detail::residual(m_conj, in.samples()[i]);
      const double wo = in.weight(i) * loss.omega(e.norm());
      weighted += wo * e;
      omega_sum += wo;
    }
    gradient = weighted.norm() / in.weight_sum;
    if (omega_sum == 0) {
      no_support = true;  // tls: every sample beyond the scale
      break;
    }
    const Eigen::Vector3d step = weighted / omega_sum;
    const double step_norm = step.norm();
    if (step_norm <= options.tolerance_rad) {
      converged = true;
      break;
    }
    if (iterations >= options.max_iterations) break;
    mean = mean * so3::exp_quat(step);
    mean.normalize();
    last_step = step_norm;
    ++iterations;
  }
  MeanResult out;
  detail::finish_robust(in, mean, options, &out);
  out.iterations = iterations;
  out.final_step_rad = last_step;
  out.final_gradient_norm = gradient;
  out.converged = converged;
  if (no_support) {
    out.uniqueness.unique = false;
    // Every weight rho'(theta)/theta is 0: beyond the scale for tls, or so many
    // scales away that it underflows for the other losses.
    out.uniqueness.reason = std::string("no sample has weight under the ") + to_string(options.loss) +
                            " loss of scale " + format_number(options.scale_rad) +
                            " rad (every residual is too far beyond it): the cost is flat at the estimate";
  }
  return out;
}

}  // namespace average
}  // namespace rotkit
