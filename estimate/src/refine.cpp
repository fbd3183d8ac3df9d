// Ceres refinement on rotkit::SO3Manifold (or Ceres' EigenQuaternionManifold)
// with robust losses, and the covariance from ceres::Covariance.
#include "rotkit/estimate/refine.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>

#include "fit_detail.h"
#include "rotkit/core/ceres_loss.h"
#include "rotkit/core/ceres_manifold.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/residuals.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace estimate {

namespace {

Eigen::Matrix3Xd normalized_columns(const Eigen::Matrix3Xd& m, const char* what) {
  Eigen::Matrix3Xd out = m;
  for (Eigen::Index i = 0; i < m.cols(); ++i) {
    // Scale-free norm: |v|^2 of a 1e-200 vector underflows to 0.
    const double n = detail::scale_free_norm(m.col(i).data());
    if (!(std::isfinite(n) && n > 0.0)) {
      throw InvalidInput(std::string(what) + " direction " + std::to_string(i) + " is zero or not finite");
    }
    const double largest = m.col(i).cwiseAbs().maxCoeff();
    out.col(i) = (m.col(i) / largest) / (n / largest);
  }
  return out;
}

}  // namespace

FitResult refine_rotation(const Eigen::Matrix3Xd& source_in, const Eigen::Matrix3Xd& target_in,
                          const FitResult& initial, const RefineOptions& options) {
  detail::check_inputs(source_in, target_in, options.weights, "ceres");
  const bool with_translation = options.estimate_translation && !options.directions;
  if (!is_rotation(initial.rotation, 1e-6)) throw InvalidInput("ceres: the initial rotation is not a rotation");
  const int n = static_cast<int>(source_in.cols());

  // Ceres squares the residuals: at 1e-200 they underflow, at 1e200 they
  // overflow. The solve runs on normalized data, s' = (s - c_s) / k and
  // t' = (t - c_t) / k (c the weighted centroids with translation, 0
  // without; k a power of two near the larger RMS spread; directions unit)
  // with weights w' = w / omega (omega a power of two near the largest):
  //   sqrt(w) |t - R s - tau| = k sqrt(omega) sqrt(w') |t' - R s' - tau'|,
  //   tau' = (tau - c_t + R c_s) / k,
  // the same rotation at every scale. Loss scales and the inlier threshold,
  // in units of sqrt(w) |r|, are divided by k sqrt(omega).
  Eigen::Matrix3Xd source, target;
  Eigen::Vector3d center_s = Eigen::Vector3d::Zero(), center_t = Eigen::Vector3d::Zero();
  double k = 1.0, omega = 1.0;
  if (options.directions) {
    source = normalized_columns(source_in, "source");
    target = normalized_columns(target_in, "target");

  } else {
    // Also the input check: throws naming a non-finite point.
    const detail::Moments m = detail::accumulate(source_in, target_in, options.weights, with_translation);
    if (with_translation) {
      center_s = m.mean_source;
      center_t = m.mean_target;
    }
    k = std::max(m.source_scale, m.target_scale);

    source = (source_in.colwise() - center_s) / k;
    target = (target_in.colwise() - center_t) / k;
  }
  // Weights over (a power of two near) the largest: unit weights stay 1, so
  // Ceres' absolute tolerances act as on the data's own scale.
  if (!options.weights.values.empty()) {
    omega = std::ldexp(1.0, std::ilogb(detail::largest_weight(options.weights).value));
  }
  const double unit = k * std::sqrt(omega);  // residual units: data = unit * normalized
  std::vector<double> weights(static_cast<std::size_t>(n), 1.0);
  for (int i = 0; i < n && !options.weights.values.empty(); ++i) {
    weights[static_cast<std::size_t>(i)] = options.weights.values[static_cast<std::size_t>(i)] / omega;
  }

  // Parameter blocks: q in Eigen's (x, y, z, w) order, t (normalized).
  Eigen::Quaterniond q = initial.quaternion.normalized();
  const Eigen::Vector3d t_initial =
      with_translation && initial.has_translation ? initial.translation : Eigen::Vector3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  if (with_translation) t = ((t_initial - center_t) + initial.rotation * center_s) / k;
  // One loss object shared by every residual block, owned here (Ceres would
  // otherwise delete it once per block).
  RobustLoss normalized_loss = options.loss;
  normalized_loss.scale = options.loss.scale / k / std::sqrt(omega);
  const std::unique_ptr<ceres::LossFunction> loss = make_ceres_loss(normalized_loss);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem p(problem_options);
  for (int i = 0; i < n; ++i) {
    auto* cost = new ceres::AutoDiffCostFunction<AlignmentResidual, 3, 4, 3>(
        new AlignmentResidual(source.col(i), target.col(i), weights[static_cast<std::size_t>(i)]));
    p.AddResidualBlock(cost, loss.get(), q.coeffs().data(), t.data());
  }
  if (options.manifold == RotationManifold::so3_right) {
    p.SetManifold(q.coeffs().data(), new SO3Manifold);
  } else {
    p.SetManifold(q.coeffs().data(), new ceres::EigenQuaternionManifold);
  }
  if (!with_translation) p.SetParameterBlockConstant(t.data());

  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.logging_type = ceres::SILENT;
  solver.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &p, &summary);
  // Started at the optimum to rounding (a closed form is the least-squares
  // optimum), every trust-region step predicts no decrease and Ceres stops
  // with FAILURE after max_num_consecutive_invalid_steps; the parameters are
  // then the start, which is the answer. (The data is normalized, so the
  // gradient test is relative to the problem's own scale.)
  const bool stalled_at_optimum = summary.termination_type == ceres::FAILURE && q.coeffs().allFinite() &&
                                  t.allFinite() && summary.final_cost <= summary.initial_cost &&
                                  !summary.iterations.empty() &&
                                  summary.iterations.back().gradient_max_norm <=
                                      1e-8 * std::max(1.0, std::sqrt(summary.initial_cost));
  if (!summary.IsSolutionUsable() && !stalled_at_optimum) {
    throw Error("ceres: the solve failed: " + summary.message);
  }

  FitResult result;
  result.method = "ceres";
  detail::set_rotation(q, &result);
  result.has_translation = with_translation;
  if (with_translation) result.translation = k * t + center_t - result.rotation * center_s;
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.converged = summary.termination_type == ceres::CONVERGENCE || stalled_at_optimum;

  // Inliers (robust losses) and the statistics over them, in normalized units.
  double threshold = options.inlier_threshold;
  if (!(threshold > 0.0)) threshold = options.loss.scale * ((options.loss.kind == LossKind::tukey || options.loss.kind == LossKind::truncated_least_squares) ? 1.0 : 3.0);
  const double normalized_threshold = threshold / k / std::sqrt(omega);
  std::vector<int> used;
  Weights used_weights;
  used_weights.inverse_variances = options.weights.inverse_variances;
  std::vector<double> residual_norms;
  for (int i = 0; i < n; ++i) {
    const double w = weights[static_cast<std::size_t>(i)];
    const double r = std::sqrt(w) * (target.col(i) - result.rotation * source.col(i) - t).norm();
    if (options.loss.kind == LossKind::none || r <= normalized_threshold) {
      used.push_back(i);
      used_weights.values.push_back(options.weights.values.empty() ? 1.0
                                                                   : options.weights.values[static_cast<std::size_t>(i)]);
      residual_norms.push_back(r);
    }
  }
  if (options.loss.kind != LossKind::none) result.inliers = used;
  const int need = options.directions ? 2 : (with_translation ? 3 : 2);
  if (static_cast<int>(used.size()) < need) {
    throw DegenerateInput("ceres: fewer than " + std::to_string(need) + " inliers remain after the robust fit");
  }
  // Conditioning on the inliers in data units (the moments are scale-free).
  Eigen::Matrix3Xd s_in(3, used.size()), t_in(3, used.size());
  for (std::size_t j = 0; j < used.size(); ++j) {
    s_in.col(static_cast<Eigen::Index>(j)) = (options.directions ? source : source_in).col(used[j]);
    t_in.col(static_cast<Eigen::Index>(j)) = (options.directions ? target : target_in).col(used[j]);
  }
  if (options.weights.values.empty()) used_weights.values.clear();
  const detail::Moments m = detail::accumulate(s_in, t_in, used_weights, with_translation);
  FitOptions conditioning_options;
  conditioning_options.degeneracy_tolerance = options.degeneracy_tolerance;
  const detail::Geometry geometry{&s_in, &t_in, options.directions, with_translation, &used_weights};
  detail::set_conditioning(detail::fast_singular_values(m.cross), m.cross.determinant(), m, conditioning_options,
                           "ceres: the inliers do not fix a unique rotation", &result, &geometry);
  // Residual sum of squares over the inliers (normalized), variance per dof.
  double ss = 0.0, w_sum = 0.0;
  for (std::size_t j = 0; j < used.size(); ++j) {
    ss += residual_norms[j] * residual_norms[j];
    w_sum += weights[static_cast<std::size_t>(used[j])];
  }
  result.rmse = std::sqrt(ss / w_sum) * k;
  if (options.compute_covariance) {
    ceres::Covariance::Options cov_options;
    cov_options.algorithm_type = ceres::DENSE_SVD;
    cov_options.num_threads = 1;
    ceres::Covariance covariance(cov_options);
    std::vector<std::pair<const double*, const double*>> blocks = {{q.coeffs().data(), q.coeffs().data()}};
    if (covariance.Compute(blocks, &p)) {
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c;
      covariance.GetCovarianceMatrixInTangentSpace({q.coeffs().data()}, c.data());
      Eigen::Matrix3d right = c;
      if (options.manifold == RotationManifold::ceres_eigen_quaternion) {
        // Ceres' tangent d_c: q' = [cos|d_c|, sin|d_c| d_c/|d_c|] q, a left
        // perturbation with half angle: d_right = 2 R^T d_c (ceres_manifold.h).
        right = 4.0 * result.rotation.transpose() * right * result.rotation;
      }
      // Unit-direction residuals have 2 dof each, points 3.
      const int dof = static_cast<int>(used.size()) * (options.directions ? 2 : 3) - (with_translation ? 6 : 3);
      // (J^T J)^-1 of the normalized problem is unit^2 that of the data's;
      // the residual variance carries 1 / unit^2: relative weights cancel it.
      if (options.weights.inverse_variances) {
        right /= unit;
        right /= unit;
      } else {
        right *= dof > 0 ? ss / dof : std::numeric_limits<double>::quiet_NaN();
      }
      result.covariance = right;
      result.has_covariance = result.covariance.allFinite();
    }
  }
  return result;
}

FitResult ceres_fit(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const RefineOptions& options) {
  FitOptions closed = options;
  closed.estimate_translation = options.estimate_translation && !options.directions;
  const FitResult initial =
      options.directions ? davenport_q_method(source, target, closed) : kabsch(source, target, closed);
  return refine_rotation(source, target, initial, options);
}

}  // namespace estimate
}  // namespace rotkit
