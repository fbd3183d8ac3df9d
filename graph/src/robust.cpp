// Robust multiple rotation averaging: l1-irls (Chatterjee and Govindu,
// "Robust relative rotation averaging", TPAMI 2018) and gnc-tls (Yang,
// Antonante, Tzoumas, Carlone, "Graduated Non-Convexity for Robust Spatial
// Perception", RA-L 2020). Both minimize a robust function of the residual
// angles |r_ij| = |log(R_ij^T R_i^T R_j)| by weighted least squares steps in the
// tangent space (tangent.h), the anchor held fixed.
#include <algorithm>
#include <cmath>
#include <string>

#include "problem.h"
#include "rotkit/core/error.h"
#include "rotkit/core/types.h"
#include "tangent.h"

namespace rotkit {
namespace graph {
namespace detail {

namespace {

constexpr double kDegree = 3.141592653589793238462643383279502884 / 180.0;

/// Defaults (GraphOptions::loss, max_iterations, tolerance unset).
constexpr double kDefaultGemanMcClureScaleRad = 5.0 * kDegree;   // Chatterjee and Govindu's sigma
constexpr double kDefaultTlsThresholdRad = 5.0 * kDegree;        // the driver's outlier threshold
// Enough for IRLS's linear convergence on real SfM graphs (Madrid
// Metropolis needs about 300 from its L1 solution).
constexpr int kDefaultIrlsIterations = 500;
constexpr int kDefaultGncOuterIterations = 200;
constexpr double kDefaultUpdateToleranceRad = 1e-10;

/// L1RA stage: the L1 cost is only the initializer of the IRLS stage
/// (Chatterjee and Govindu run a few L1 iterations), so it stops at a loose
/// update tolerance or after this many steps.
constexpr int kL1Iterations = 30;
constexpr double kL1UpdateToleranceRad = 1e-4;
/// The L1 cost's IRLS weight 1 / |r| is capped at 1 / kL1MinResidualRad
/// (Weiszfeld's iteration is undefined at r = 0).
constexpr double kL1MinResidualRad = 1e-6;

/// l1-irls outlier rule: an edge whose final IRLS weight rho'(|r|^2) is below
/// this carries less than a tenth of an inlier's weight in the last weighted
/// least squares, i.e. it no longer shapes the answer. One rule for every
/// loss kind, read from the weight the result reports (edge_weight); for the
/// default Geman-McClure with sigma = 5 deg it is |r| > 1.47 sigma = 7.4 deg
/// (w = (c^2 / (c^2 + r^2))^2), for Cauchy |r| > 3c, for Tukey |r| > 0.83c,
/// for TLS |r| > c. With loss none (every weight 1) the driver's rule holds
/// (residual above outlier_threshold_rad).
constexpr double kOutlierWeight = 0.1;

/// Inner Gauss-Newton iterations of gnc-tls for one value of mu (warm
/// started, so a few suffice until the last one, which runs to tolerance).
constexpr int kGncInnerIterations = 5;
/// Yang et al. 2020: mu <- 1.4 mu for TLS. (Their GNC-GM schedule starts
/// from 2 r_max^2 / c^2 and divides by 1.4; TLS's mu is the reciprocal
/// parametrization, the surrogate convex at mu -> 0 and TLS at mu -> inf, so
/// the same graduation multiplies.)
constexpr double kGncMuFactor = 1.4;

struct Residuals {
  std::vector<Eigen::Vector3d> r;
  std::vector<double> angle;
};

/// The edges' R_ij as unit quaternions (the loops work on quaternions).
std::vector<Eigen::Quaterniond> edge_quaternions(const ComponentProblem& p) {
  std::vector<Eigen::Quaterniond> q(p.edges.size());
  for (std::size_t k = 0; k < p.edges.size(); ++k) q[k] = Eigen::Quaterniond(p.edges[k].R_ij).normalized();
  return q;
}

std::vector<Eigen::Quaterniond> to_quaternions(const std::vector<Eigen::Matrix3d>& R) {
  std::vector<Eigen::Quaterniond> q(R.size());
  for (std::size_t v = 0; v < R.size(); ++v) q[v] = Eigen::Quaterniond(R[v]).normalized();
  return q;
}

std::vector<Eigen::Matrix3d> to_matrices(const std::vector<Eigen::Quaterniond>& q) {
  std::vector<Eigen::Matrix3d> R(q.size());
  for (std::size_t v = 0; v < q.size(); ++v) R[v] = q[v].toRotationMatrix();
  return R;
}

void compute_residuals(const ComponentProblem& p, const std::vector<Eigen::Quaterniond>& q_ij,
                       const std::vector<Eigen::Quaterniond>& R, Residuals* out) {
  out->r.resize(p.edges.size());
  out->angle.resize(p.edges.size());
  for (std::size_t k = 0; k < p.edges.size(); ++k) {
    const ComponentEdge& e = p.edges[k];
    out->r[k] = geodesic_residual(q_ij[k], R[e.i], R[e.j]);
    out->angle[k] = out->r[k].norm();
  }
}

double max_norm(const std::vector<Eigen::Vector3d>& u) {
  double m = 0;
  for (const Eigen::Vector3d& x : u) m = std::max(m, x.norm());
  return m;
}

struct LoopResult {
  int iterations = 0;
  bool converged = false;
  bool solver_failed = false;
};

/// Iteratively reweighted least squares on cost(angles) = sum_e f_e(|r_e|),
/// each step the weighted Laplacian solve of tangent.h with the weights
/// weight_of(angles) (the majorizer's: f'(|r|) / |r|), accepted after
/// halving until the cost does not increase (a step of the linearized model
/// may overshoot where residuals are large). Stops when the largest update is
/// below `tolerance` radians (converged) or after `max_iterations`.
template <typename Cost, typename Weights>
LoopResult irls(const ComponentProblem& p, const std::vector<Eigen::Quaterniond>& q_ij, TangentLaplacianSolver* solver,
                int max_iterations, double tolerance, const Cost& cost_of, const Weights& weights_of,
                std::vector<Eigen::Quaterniond>* R) {
  LoopResult out;
  Residuals res, trial_res;
  compute_residuals(p, q_ij, *R, &res);
  double cost = cost_of(res.angle);
  std::vector<double> w;
  std::vector<Eigen::Vector3d> u;
  std::vector<Eigen::Quaterniond> trial;
  for (int it = 0; it < max_iterations; ++it) {
    weights_of(res.angle, &w);
    if (!solver->solve(w, res.r, *R, &u)) {
      out.solver_failed = true;
      return out;
    }
    ++out.iterations;
    const double step = max_norm(u);
    if (step < tolerance) {
      out.converged = true;
      return out;
    }
    double t = 1;
    bool accepted = false;
    for (int halving = 0; halving < 30; ++halving, t *= 0.5) {
      trial = *R;
      apply_world_update(u, t, &trial);
      compute_residuals(p, q_ij, trial, &trial_res);
      const double trial_cost = cost_of(trial_res.angle);
      // A relative slack of 1e-14 lets a step at the rounding floor through.
      if (trial_cost <= cost + 1e-14 * std::abs(cost)) {
        *R = std::move(trial);
        std::swap(res, trial_res);
        cost = trial_cost;
        accepted = true;
        break;
      }
    }
    if (!accepted || t * step < tolerance) {
      // No step of length >= tolerance decreases the cost: a stationary point
      // to the resolution of the cost.
      out.converged = true;
      return out;
    }
  }
  return out;
}

RobustLoss l1_irls_loss(const GraphOptions& o) {
  return o.loss ? *o.loss : RobustLoss{LossKind::geman_mcclure, kDefaultGemanMcClureScaleRad};
}

}  // namespace

ComponentSolution solve_l1_irls(const ComponentProblem& problem, const GraphOptions& options) {
  const RobustLoss loss = l1_irls_loss(options);
  const double tolerance = options.tolerance > 0 ? options.tolerance : kDefaultUpdateToleranceRad;
  const int max_iterations = options.max_iterations > 0 ? options.max_iterations : kDefaultIrlsIterations;
  std::vector<double> omega(problem.edges.size());
  for (std::size_t k = 0; k < problem.edges.size(); ++k) omega[k] = isotropic_information(problem.edges[k]);

  ComponentSolution s;
  std::vector<Eigen::Quaterniond> R = to_quaternions(spanning_tree_rotations(problem));
  const std::vector<Eigen::Quaterniond> q_ij = edge_quaternions(problem);
  TangentLaplacianSolver solver(problem);

  // L1RA (Chatterjee and Govindu): min sum omega |r_ij|, the
  // geodesic L1 cost, by Weiszfeld-type IRLS (weights omega / |r|).
  auto l1_cost = [&](const std::vector<double>& a) {
    double c = 0;
    for (std::size_t k = 0; k < a.size(); ++k) c += omega[k] * a[k];
    return c;
  };
  auto l1_weights = [&](const std::vector<double>& a, std::vector<double>* w) {
    w->resize(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) (*w)[k] = omega[k] / std::max(a[k], kL1MinResidualRad);
  };
  const LoopResult l1 = irls(problem, q_ij, &solver, kL1Iterations, kL1UpdateToleranceRad, l1_cost, l1_weights, &R);

  // IRLS: min sum omega rho(|r|^2) / 2, weights omega rho'(|r|^2).
  auto robust_cost = [&](const std::vector<double>& a) {
    double c = 0;
    for (std::size_t k = 0; k < a.size(); ++k) c += omega[k] * loss.rho(a[k] * a[k]);
    return 0.5 * c;
  };
  auto robust_weights = [&](const std::vector<double>& a, std::vector<double>* w) {
    w->resize(a.size());
    for (std::size_t k = 0; k < a.size(); ++k) (*w)[k] = omega[k] * loss.weight(a[k] * a[k]);
  };
  const LoopResult irls_stage =
      l1.solver_failed ? l1 : irls(problem, q_ij, &solver, max_iterations, tolerance, robust_cost, robust_weights, &R);

  Residuals res;
  compute_residuals(problem, q_ij, R, &res);
  s.rotations = to_matrices(R);
  s.cost = robust_cost(res.angle);
  s.iterations = l1.iterations + irls_stage.iterations;
  s.converged = irls_stage.converged && !irls_stage.solver_failed;
  s.edge_weight.resize(problem.edges.size());
  s.edge_outlier.resize(problem.edges.size());
  for (std::size_t k = 0; k < problem.edges.size(); ++k) {
    s.edge_weight[k] = loss.weight(res.angle[k] * res.angle[k]);
    s.edge_outlier[k] = loss.robust() ? static_cast<std::uint8_t>(s.edge_weight[k] < kOutlierWeight)
                                      : static_cast<std::uint8_t>(res.angle[k] > options.outlier_threshold_rad);
  }
  if (l1.solver_failed || irls_stage.solver_failed) {
    s.warnings.push_back("l1-irls: the sparse Cholesky factorization failed; the answer is the last accepted iterate");
  } else if (!s.converged) {
    s.warnings.push_back("l1-irls: stopped at the iteration limit (" + std::to_string(max_iterations) +
                         ") before the update fell below " + format_number(tolerance) + " rad");
  }
  return s;
}

ComponentSolution solve_gnc_tls(const ComponentProblem& problem, const GraphOptions& options) {
  if (options.loss && options.loss->kind != LossKind::truncated_least_squares) {
    throw InvalidInput(std::string("gnc-tls: the loss must be tls[:THRESHOLD] (truncated least squares), not ") +
                       to_string(*options.loss));
  }
  const double c = options.loss ? options.loss->scale : kDefaultTlsThresholdRad;
  const double c2 = c * c;
  const double tolerance = options.tolerance > 0 ? options.tolerance : kDefaultUpdateToleranceRad;
  const int max_outer = options.max_iterations > 0 ? options.max_iterations : kDefaultGncOuterIterations;
  const std::size_t m = problem.edges.size();
  std::vector<double> omega(m);
  for (std::size_t k = 0; k < m; ++k) omega[k] = isotropic_information(problem.edges[k]);

  ComponentSolution s;
  // The initial estimate with every weight 1. INITIALIZER: switch to
  // chordal_rotations(problem) once chordal.cpp is merged (a global, not a
  // local, solution of the L2 problem is what GNC starts from).
  std::vector<Eigen::Quaterniond> R = to_quaternions(spanning_tree_rotations(problem));
  const std::vector<Eigen::Quaterniond> q_ij = edge_quaternions(problem);
  TangentLaplacianSolver solver(problem);

  // The weighted non-minimal solver of GNC (Yang et al., Algorithm 1):
  // min sum_e w_e omega_e |r_e|^2 / 2 by Gauss-Newton on the geodesic cost,
  // warm started from the previous estimate.
  std::vector<double> gnc_weight(m, 1.0);
  auto weighted_cost = [&](const std::vector<double>& a) {
    double cost = 0;
    for (std::size_t k = 0; k < m; ++k) cost += gnc_weight[k] * omega[k] * a[k] * a[k];
    return 0.5 * cost;
  };
  auto fixed_weights = [&](const std::vector<double>&, std::vector<double>* w) {
    w->resize(m);
    for (std::size_t k = 0; k < m; ++k) (*w)[k] = gnc_weight[k] * omega[k];
  };
  int iterations = 0;
  LoopResult inner = irls(problem, q_ij, &solver, max_outer, tolerance, weighted_cost, fixed_weights, &R);
  iterations += inner.iterations;

  Residuals res;
  compute_residuals(problem, q_ij, R, &res);
  double r2_max = 0;
  for (double a : res.angle) r2_max = std::max(r2_max, a * a);
  // mu_0 = c^2 / (2 r_max^2 - c^2) (Yang et al.): the surrogate is convex
  // over every residual; if every residual is already below c the
  // problem is plain least squares (all weights 1).
  bool converged = inner.converged;
  if (2 * r2_max > c2 && !inner.solver_failed) {
    double mu = c2 / (2 * r2_max - c2);
    converged = false;
    for (int outer = 0; outer < max_outer; ++outer) {
      // Weight update (Yang et al.), the closed-form minimizer of the
      // GNC-TLS surrogate with parameter mu for each residual.
      bool binary = true;
      for (std::size_t k = 0; k < m; ++k) {
        const double r2 = res.angle[k] * res.angle[k];
        const double lower = mu / (mu + 1) * c2, upper = (mu + 1) / mu * c2;
        if (r2 <= lower) {
          gnc_weight[k] = 1;
        } else if (r2 >= upper) {
          gnc_weight[k] = 0;
        } else {
          gnc_weight[k] = c / res.angle[k] * std::sqrt(mu * (mu + 1)) - mu;
          binary = false;
        }
      }
      inner = irls(problem, q_ij, &solver, kGncInnerIterations, tolerance, weighted_cost, fixed_weights, &R);
      iterations += inner.iterations;
      if (inner.solver_failed) break;
      compute_residuals(problem, q_ij, R, &res);
      // Converged (Yang et al.): every weight is 0 or 1, i.e. the
      // surrogate equals TLS at every residual.
      if (binary) {
        converged = true;
        break;
      }
      mu *= kGncMuFactor;
    }
  }
  // The final answer: the inliers' weighted least squares to tolerance, the
  // weights 0 or 1 by the TLS rule |r| <= c at the last GNC estimate (the
  // refit moves residuals by about the noise over the degree, so an edge
  // within that of c may end on the other side of it; its weight is the one
  // the refit used).
  if (!inner.solver_failed) {
    for (std::size_t k = 0; k < m; ++k) gnc_weight[k] = res.angle[k] * res.angle[k] <= c2 ? 1.0 : 0.0;
    inner = irls(problem, q_ij, &solver, kDefaultIrlsIterations, tolerance, weighted_cost, fixed_weights, &R);
    iterations += inner.iterations;
    converged = converged && inner.converged;
    compute_residuals(problem, q_ij, R, &res);
  }

  // The TLS cost sum omega min(|r|^2, c^2) / 2 at the answer.
  double cost = 0;
  for (std::size_t k = 0; k < m; ++k) cost += omega[k] * std::min(res.angle[k] * res.angle[k], c2);
  s.rotations = to_matrices(R);
  s.cost = 0.5 * cost;
  s.iterations = iterations;
  s.converged = converged && !inner.solver_failed;
  s.edge_weight = gnc_weight;
  s.edge_outlier.resize(m);
  for (std::size_t k = 0; k < m; ++k) s.edge_outlier[k] = static_cast<std::uint8_t>(gnc_weight[k] == 0);
  if (inner.solver_failed) {
    s.warnings.push_back("gnc-tls: the sparse Cholesky factorization failed; the answer is the last accepted iterate");
  } else if (!s.converged) {
    s.warnings.push_back("gnc-tls: stopped at the iteration limit before every weight was 0 or 1");
  }
  return s;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
