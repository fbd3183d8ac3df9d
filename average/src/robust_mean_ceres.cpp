// The robust mean as a Ceres problem: one residual log(R^T R_i) per sample
// under the robust loss, the rotation on rotkit::SO3Manifold.
#include <cmath>
#include <memory>
#include <vector>

#include <ceres/ceres.h>

#include "m_estimator.h"
#include "mean_internal.h"
#include "rotkit/core/ceres_loss.h"
#include "rotkit/core/ceres_manifold.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace average {

namespace {

// e_i = log(R^-1 R_i) with R the parameter block (x, y, z, w).
struct GeodesicResidual {
  explicit GeodesicResidual(const Eigen::Quaterniond& sample) : sample_(sample) {}
  template <typename T>
  bool operator()(const T* rotation_xyzw, T* residual_out) const {
    const Eigen::Map<const Eigen::Quaternion<T>> mean(rotation_xyzw);
    const Eigen::Quaternion<T> d = mean.conjugate() * sample_.template cast<T>();
    Eigen::Map<Eigen::Matrix<T, 3, 1>> residual(residual_out);
    residual = so3::log_quat(d);
    return true;
  }
  Eigen::Quaterniond sample_;
};

// rho(s) - rho(s_start): the same minimizer, but a cost near 0 instead of
// sum rho, so that Ceres' cost-change tests (function_tolerance, step
// acceptance) resolve the last digits. Without the shift they stop about
// 1e-8 rad short because the decrease of a step is below the rounding of the
// total cost.
class ShiftedLoss final : public ceres::LossFunction {
 public:
  ShiftedLoss(const ceres::LossFunction* inner, double weight, double offset)
      : inner_(inner), weight_(weight), offset_(offset) {}
  void Evaluate(double s, double rho[3]) const override {
    inner_->Evaluate(s, rho);
    rho[0] = weight_ * rho[0] - offset_;
    rho[1] *= weight_;
    rho[2] *= weight_;
  }

 private:
  const ceres::LossFunction* inner_;
  double weight_, offset_;
};

}  // namespace

MeanResult robust_mean_ceres(const Samples& samples, const Weights& weights, const RobustMeanOptions& options) {
  return robust_mean_ceres(SampleSpan(samples), weights, options);
}

MeanResult robust_mean_ceres(SampleSpan samples, const Weights& weights, const RobustMeanOptions& options) {
  validate(options, "robust_mean_ceres");
  const detail::Prepared in = detail::prepare(samples, weights, "robust_mean_ceres", options);
  const Eigen::Quaterniond start = canonical(detail::l1_median_iteration(in, options).mean);
  double rotation[4] = {start.x(), start.y(), start.z(), start.w()};

  // Core's loss (Ceres' rho(s), s = |e|^2): the same rho as the IRLS of robust_mean.
  const std::unique_ptr<ceres::LossFunction> loss = make_ceres_loss(options.loss);
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  SO3Manifold manifold;
  for (std::size_t i = 0; i < in.samples().size(); ++i) {
    if (in.weight(i) == 0) continue;
    auto* cost = new ceres::AutoDiffCostFunction<GeodesicResidual, 3, 4>(new GeodesicResidual(in.samples()[i]));
    // w_i rho(|e_i|^2), shifted by its value at the start (the problem owns it).
    double rho_start[3];
    loss->Evaluate(detail::residual(start.conjugate(), in.samples()[i]).squaredNorm(), rho_start);
    problem.AddResidualBlock(cost, new ShiftedLoss(loss.get(), in.weight(i), in.weight(i) * rho_start[0]),
                             rotation);
  }
  problem.SetManifold(rotation, &manifold);

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = 1e-20;
  solver_options.gradient_tolerance = 1e-20;
  solver_options.parameter_tolerance = options.tolerance_rad;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);

  Eigen::Quaterniond mean(rotation[3], rotation[0], rotation[1], rotation[2]);
  if (!mean.coeffs().allFinite() || !(mean.coeffs().norm() > 0)) mean = start;  // never hand on a broken solve
  mean.normalize();
  // Polish: Levenberg-Marquardt accepts steps on cost decrease, and the cost
  // is flat to rounding within ~sqrt(eps) (1e-8 rad) of the minimizer, so
  // Ceres stops up to ~1e-9 rad short and the stopping point depends on the
  // rounding of the weights (w and c w). The IRLS fixed-point iteration of
  // robust_mean is driven by the gradient, which resolves the minimizer to
  // tolerance_rad: from Ceres' answer it needs a few steps.
  const detail::IterationOutcome polish = detail::robust_irls(in, mean, options);
  MeanResult out;
  detail::finish_robust(in, polish.mean, options, &out);
  out.final_gradient_norm = polish.gradient;
  out.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps + polish.iterations;
  out.final_step_rad = polish.iterations > 0 ? polish.last_step
                       : summary.iterations.empty() ? 0.0
                                                    : summary.iterations.back().step_norm;
  out.converged = polish.converged;
  if (polish.no_support) detail::mark_flat_robust_cost(options, &out);
  return out;
}

}  // namespace average
}  // namespace rotkit
