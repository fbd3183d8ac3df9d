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

Eigen::Matrix3Xd normalized_columns(PointsView m, const char* what) {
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

// ---- the stages of refine_rotation ----

// Every RefineOptions field in range; InvalidInput names the field.
void check_refine_options(const RefineOptions& o) {
  detail::check_fit_options(o, "ceres");
  check_robust_loss(o.loss, "ceres");
  if (o.manifold != RotationManifold::so3_right && o.manifold != RotationManifold::ceres_eigen_quaternion) {
    throw InvalidInput("ceres: manifold is not a RotationManifold");
  }
  if (o.max_iterations < 1) throw InvalidInput("ceres: max_iterations must be >= 1");
  const std::pair<const char*, double> tolerances[] = {{"function_tolerance", o.function_tolerance},
                                                       {"gradient_tolerance", o.gradient_tolerance},
                                                       {"parameter_tolerance", o.parameter_tolerance},
                                                       {"inlier_threshold", o.inlier_threshold}};
  for (const auto& [name, value] : tolerances) {
    if (!(std::isfinite(value) && value >= 0.0)) {
      throw InvalidInput(std::string("ceres: ") + name + " must be finite and >= 0");
    }
  }
}

// The data of the solve, normalized so that Ceres' squares neither under-
// nor overflow. Ceres squares the residuals: at 1e-200 they underflow, at
// 1e200 they overflow. The solve runs on s' = (s - c_s) / k and
// t' = (t - c_t) / k (c the weighted centroids with translation, 0 without;
// k a power of two near the larger RMS spread; directions unit) with weights
// w' = w / omega (omega a power of two near the largest):
//   sqrt(w) |t - R s - tau| = k sqrt(omega) sqrt(w') |t' - R s' - tau'|,
//   tau' = (tau - c_t + R c_s) / k,
// the same rotation at every scale. Loss scales and the inlier threshold,
// in units of sqrt(w) |r|, are divided by unit = k sqrt(omega).
struct NormalizedData {
  Eigen::Matrix3Xd source, target;
  Eigen::Vector3d center_s = Eigen::Vector3d::Zero(), center_t = Eigen::Vector3d::Zero();
  double k = 1.0, omega = 1.0;
  std::vector<double> weights;  // w / omega
  bool with_translation = false;
  double unit() const { return k * std::sqrt(omega); }
};

NormalizedData normalize_data(PointsView source_in, PointsView target_in,
                              const RefineOptions& options) {
  NormalizedData d;
  d.with_translation = options.estimate_translation && !options.directions;
  if (options.directions) {
    d.source = normalized_columns(source_in, "source");
    d.target = normalized_columns(target_in, "target");
  } else {
    // Also the input check: throws naming a non-finite point.
    const detail::Moments m = detail::accumulate(source_in, target_in, options.weights, d.with_translation);
    if (d.with_translation) {
      d.center_s = m.mean_source;
      d.center_t = m.mean_target;
    }
    d.k = std::max(m.source_scale, m.target_scale);
    d.source = (source_in.colwise() - d.center_s) / d.k;
    d.target = (target_in.colwise() - d.center_t) / d.k;
  }
  // Weights over (a power of two near) the largest: unit weights stay 1, so
  // Ceres' absolute tolerances act as on the data's own scale.
  if (!options.weights.values.empty()) {
    d.omega = std::ldexp(1.0, std::ilogb(detail::largest_weight(options.weights).value));
  }
  const std::size_t n = static_cast<std::size_t>(source_in.cols());
  d.weights.assign(n, 1.0);
  for (std::size_t i = 0; i < n && !options.weights.values.empty(); ++i) {
    d.weights[i] = options.weights.values[i] / d.omega;
  }
  return d;
}

// The Ceres problem: one AlignmentResidual per correspondence, on the
// parameter blocks q (Eigen's (x, y, z, w) order) and t (normalized), held
// here (the problem points into them: neither copied nor moved).
class RefineProblem {
 public:
  RefineProblem(const NormalizedData& d, const FitResult& initial, const RefineOptions& options)
      : q_(initial.quaternion.normalized()) {
    const Eigen::Vector3d t_initial =
        d.with_translation && initial.has_translation ? initial.translation : Eigen::Vector3d::Zero();
    if (d.with_translation) t_ = ((t_initial - d.center_t) + initial.rotation * d.center_s) / d.k;
    // One loss object shared by every residual block, owned here (Ceres would
    // otherwise delete it once per block).
    RobustLoss normalized_loss = options.loss;
    normalized_loss.scale = options.loss.scale / d.k / std::sqrt(d.omega);
    loss_ = make_ceres_loss(normalized_loss);
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_ = std::make_unique<ceres::Problem>(problem_options);
    for (Eigen::Index i = 0; i < d.source.cols(); ++i) {
      auto* cost = new ceres::AutoDiffCostFunction<AlignmentResidual, 3, 4, 3>(
          new AlignmentResidual(d.source.col(i), d.target.col(i), d.weights[static_cast<std::size_t>(i)]));
      problem_->AddResidualBlock(cost, loss_.get(), q_.coeffs().data(), t_.data());
    }
    if (options.manifold == RotationManifold::so3_right) {
      problem_->SetManifold(q_.coeffs().data(), new SO3Manifold);
    } else {
      problem_->SetManifold(q_.coeffs().data(), new ceres::EigenQuaternionManifold);
    }
    if (!d.with_translation) problem_->SetParameterBlockConstant(t_.data());
  }
  RefineProblem(const RefineProblem&) = delete;
  RefineProblem& operator=(const RefineProblem&) = delete;

  ceres::Problem& problem() { return *problem_; }
  const Eigen::Quaterniond& rotation() const { return q_; }
  const Eigen::Vector3d& translation() const { return t_; }
  const double* rotation_block() const { return q_.coeffs().data(); }

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d t_ = Eigen::Vector3d::Zero();
  std::unique_ptr<ceres::LossFunction> loss_;
  std::unique_ptr<ceres::Problem> problem_;
};

ceres::Solver::Summary solve_problem(RefineProblem* problem, const RefineOptions& options) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.logging_type = ceres::SILENT;
  solver.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem->problem(), &summary);
  return summary;
}

// The stall rule. Started at the optimum to rounding (a closed form is the
// least-squares optimum), every trust-region step predicts no decrease and
// Ceres stops with FAILURE after max_num_consecutive_invalid_steps; the
// parameters are then the start, which is the answer. (The data is
// normalized, so the gradient test is relative to the problem's own scale.)
bool stalled_at_optimum(const ceres::Solver::Summary& summary, const RefineProblem& problem) {
  return summary.termination_type == ceres::FAILURE && problem.rotation().coeffs().allFinite() &&
         problem.translation().allFinite() && summary.final_cost <= summary.initial_cost &&
         !summary.iterations.empty() &&
         summary.iterations.back().gradient_max_norm <= 1e-8 * std::max(1.0, std::sqrt(summary.initial_cost));
}

// The correspondences the statistics use: all of them for the squared loss,
// those whose residual norm sqrt(w)|r| is within the inlier threshold for a
// robust loss (3 x its scale by default; the scale itself for the losses
// that give zero weight beyond it).
struct InlierSet {
  std::vector<int> indices;
  FitWeights weights;                     // in data units (empty: all 1)
  std::vector<double> residual_norms;  // normalized units
};

InlierSet select_inliers(const NormalizedData& d, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& t,
                         const RefineOptions& options) {
  double threshold = options.inlier_threshold;
  if (!(threshold > 0.0)) {
    const bool hard_cutoff =
        options.loss.kind == LossKind::tukey || options.loss.kind == LossKind::truncated_least_squares;
    threshold = options.loss.scale * (hard_cutoff ? 1.0 : 3.0);
  }
  const double normalized_threshold = threshold / d.k / std::sqrt(d.omega);
  InlierSet set;
  set.weights.inverse_variances = options.weights.inverse_variances;
  for (Eigen::Index i = 0; i < d.source.cols(); ++i) {
    const double w = d.weights[static_cast<std::size_t>(i)];
    const double r = std::sqrt(w) * (d.target.col(i) - rotation * d.source.col(i) - t).norm();
    if (options.loss.kind == LossKind::none || r <= normalized_threshold) {
      set.indices.push_back(static_cast<int>(i));
      if (!options.weights.values.empty()) {
        set.weights.values.push_back(options.weights.values[static_cast<std::size_t>(i)]);
      }
      set.residual_norms.push_back(r);
    }
  }
  const int need = options.directions ? 2 : (d.with_translation ? 3 : 2);
  if (static_cast<int>(set.indices.size()) < need) {
    throw DegenerateInput("ceres: fewer than " + std::to_string(need) + " inliers remain after the robust fit");
  }
  return set;
}

// Conditioning (and the degeneracy test) of the inliers in data units (the
// moments are scale-free), and their rmse. Returns the residual sum of
// squares over the inliers, normalized units.
double inlier_statistics(PointsView source_in, PointsView target_in,
                         const NormalizedData& d, const InlierSet& inliers, const RefineOptions& options,
                         FitResult* result) {
  const std::vector<int>& used = inliers.indices;
  Eigen::Matrix3Xd s_in(3, used.size()), t_in(3, used.size());
  const PointsView source_used = options.directions ? PointsView(d.source) : source_in;
  const PointsView target_used = options.directions ? PointsView(d.target) : target_in;
  for (std::size_t j = 0; j < used.size(); ++j) {
    s_in.col(static_cast<Eigen::Index>(j)) = source_used.col(used[j]);
    t_in.col(static_cast<Eigen::Index>(j)) = target_used.col(used[j]);
  }
  const detail::Moments m = detail::accumulate(s_in, t_in, inliers.weights, d.with_translation);
  const PointsView s_view(s_in), t_view(t_in);
  FitOptions conditioning_options;
  conditioning_options.degeneracy_tolerance = options.degeneracy_tolerance;
  const detail::Geometry geometry{&s_view, &t_view, options.directions, d.with_translation, &inliers.weights};
  detail::set_conditioning(detail::fast_singular_values(m.cross), m.cross.determinant(), m, conditioning_options,
                           "ceres: the inliers do not fix a unique rotation", result, &geometry);
  double ss = 0.0, w_sum = 0.0;
  for (std::size_t j = 0; j < used.size(); ++j) {
    ss += inliers.residual_norms[j] * inliers.residual_norms[j];
    w_sum += d.weights[static_cast<std::size_t>(used[j])];
  }
  result->rmse = std::sqrt(ss / w_sum) * d.k;
  return ss;
}

// ceres::Covariance of the rotation block, in the right tangent space, in
// rad^2: scaled by the residual variance over the inliers (ss / dof) unless
// the weights are inverse variances. Leaves has_covariance false when Ceres
// cannot compute it (rank-deficient Jacobian).
void rotation_covariance(RefineProblem* problem, const NormalizedData& d, std::size_t inlier_count, double ss,
                         const RefineOptions& options, FitResult* result) {
  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::DENSE_SVD;
  cov_options.num_threads = 1;
  ceres::Covariance covariance(cov_options);
  const std::vector<std::pair<const double*, const double*>> blocks = {
      {problem->rotation_block(), problem->rotation_block()}};
  if (!covariance.Compute(blocks, &problem->problem())) return;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c;
  covariance.GetCovarianceMatrixInTangentSpace({problem->rotation_block()}, c.data());
  Eigen::Matrix3d right = c;
  if (options.manifold == RotationManifold::ceres_eigen_quaternion) {
    // Ceres' tangent d_c: q' = [cos|d_c|, sin|d_c| d_c/|d_c|] q, a left
    // perturbation with half angle: d_right = 2 R^T d_c (ceres_manifold.h).
    right = 4.0 * result->rotation.transpose() * right * result->rotation;
  }
  // Unit-direction residuals have 2 dof each, points 3.
  const int dof = static_cast<int>(inlier_count) * (options.directions ? 2 : 3) - (d.with_translation ? 6 : 3);
  // (J^T J)^-1 of the normalized problem is unit^2 that of the data's;
  // the residual variance carries 1 / unit^2: relative weights cancel it.
  if (options.weights.inverse_variances) {
    right /= d.unit();
    right /= d.unit();
  } else {
    right *= dof > 0 ? ss / dof : std::numeric_limits<double>::quiet_NaN();
  }
  result->covariance = right;
  result->has_covariance = result->covariance.allFinite();
}

}  // namespace

FitResult refine_rotation(PointsView source_in, PointsView target_in,
                          const FitResult& initial, const RefineOptions& options) {
  detail::check_inputs(source_in, target_in, options.weights, "ceres");
  check_refine_options(options);
  if (!is_rotation(initial.rotation, 1e-6)) throw InvalidInput("ceres: the initial rotation is not a rotation");

  const NormalizedData d = normalize_data(source_in, target_in, options);
  RefineProblem problem(d, initial, options);
  const ceres::Solver::Summary summary = solve_problem(&problem, options);
  const bool stalled = stalled_at_optimum(summary, problem);
  if (!summary.IsSolutionUsable() && !stalled) throw Error("ceres: the solve failed: " + summary.message);

  FitResult result;
  result.method = "ceres";
  detail::set_rotation(problem.rotation(), &result);
  result.has_translation = d.with_translation;
  if (d.with_translation) result.translation = d.k * problem.translation() + d.center_t - result.rotation * d.center_s;
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.converged = summary.termination_type == ceres::CONVERGENCE || stalled;

  const InlierSet inliers = select_inliers(d, result.rotation, problem.translation(), options);
  if (options.loss.kind != LossKind::none) result.inliers = inliers.indices;
  const double ss = inlier_statistics(source_in, target_in, d, inliers, options, &result);
  if (options.compute_covariance) rotation_covariance(&problem, d, inliers.indices.size(), ss, options, &result);
  return result;
}

FitResult ceres_fit(PointsView source, PointsView target, const RefineOptions& options) {
  FitOptions closed = options;
  closed.estimate_translation = options.estimate_translation && !options.directions;
  const FitResult initial =
      options.directions ? davenport_q_method(source, target, closed) : kabsch(source, target, closed);
  return refine_rotation(source, target, initial, options);
}

}  // namespace estimate
}  // namespace rotkit
