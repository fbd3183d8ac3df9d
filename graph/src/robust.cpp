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
/// update tolerance or after this many steps (100: on the planted-outlier
/// graphs of the tests, 60 to 200 views with 20-40% outliers, 30 left a
/// few graphs short of the inliers' basin).
constexpr int kL1Iterations = 100;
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

/// gnc-tls, one value of mu: Gauss-Newton steps on the surrogate rho_mu with
/// its weights recomputed at every step (majorize-minimize, see
/// solve_gnc_tls) until every view moves by less than kGncStageToleranceC
/// times the threshold c, or kGncStageIterations steps. The weights depend
/// on |r| / c, so a view that moves by less than 3% of c changes them by
/// about that much: the stage has settled enough for the next mu (only the
/// last stage, the inliers' refit, runs to `tolerance`). The cap bounds the
/// cost of a stage whose IRLS converges slowly (linearly). On the
/// planted-outlier graphs of tests/graph/test_robust.cpp (90 graphs, 60 to
/// 200 views, 20-40% outliers) c / 100 and c / 33 give the same flags;
/// c / 33 takes 541 instead of 919 steps on Madrid Metropolis.
constexpr int kGncStageIterations = 50;
constexpr double kGncStageToleranceC = 0.03;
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
  // The L1 stage starts from the geodesic least squares (every weight omega),
  // not from the spanning tree itself: at the tree its n - 1 edges have
  // residual exactly 0 and the L1 weights omega / max(|r|, 1e-6) hold them
  // a million times stronger than any other edge, so an outlier edge in the
  // tree stays satisfied and drags its subtree along (the spanning tree of a
  // graph with 20-40% outliers contains that share of outlier edges). The
  // least squares leaves no edge at 0 and is the L1 stage's start.
  auto l2_cost = [&](const std::vector<double>& a) {
    double c = 0;
    for (std::size_t k = 0; k < a.size(); ++k) c += omega[k] * a[k] * a[k];
    return 0.5 * c;
  };
  auto l2_weights = [&](const std::vector<double>&, std::vector<double>* w) { *w = omega; };
  const LoopResult l2 =
      irls(problem, q_ij, &solver, kDefaultIrlsIterations, kL1UpdateToleranceRad, l2_cost, l2_weights, &R);
  int iterations = l2.iterations;
  LoopResult l1 = l2;  // a failed stage is passed on (solver_failed) and the later ones skipped
  if (!l2.solver_failed) {
    l1 = irls(problem, q_ij, &solver, kL1Iterations, kL1UpdateToleranceRad, l1_cost, l1_weights, &R);
    iterations += l1.iterations;
  }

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
  LoopResult irls_stage = l1;
  if (!l1.solver_failed) {
    irls_stage = irls(problem, q_ij, &solver, max_iterations, tolerance, robust_cost, robust_weights, &R);
    iterations += irls_stage.iterations;
  }

  Residuals res;
  compute_residuals(problem, q_ij, R, &res);
  s.rotations = to_matrices(R);
  s.cost = robust_cost(res.angle);
  s.iterations = iterations;
  s.converged = irls_stage.converged && !irls_stage.solver_failed;
  s.edge_weight.resize(problem.edges.size());
  s.edge_outlier.resize(problem.edges.size());
  for (std::size_t k = 0; k < problem.edges.size(); ++k) {
    s.edge_weight[k] = loss.weight(res.angle[k] * res.angle[k]);
    s.edge_outlier[k] = loss.robust() ? static_cast<std::uint8_t>(s.edge_weight[k] < kOutlierWeight)
                                      : static_cast<std::uint8_t>(res.angle[k] > options.outlier_threshold_rad);
  }
  if (irls_stage.solver_failed) {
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
  // GNC (Yang et al., Algorithm 1) starts from the non-minimal solver with
  // every weight 1, i.e. the plain least squares, and takes mu_0 from its
  // largest residual. INITIALIZER: the least squares is solved here by
  // Gauss-Newton on the geodesic cost from the spanning tree (a local
  // solution). Starting it from chordal_rotations(problem) (the global
  // solution of the chordal L2 problem) was measured on the 90
  // planted-outlier graphs described in tests/graph/test_robust.cpp (60 to
  // 200 views, 20-40% outliers): 1 graph with a misplaced view instead of 0,
  // 12861 instead of 17508 Gauss-Newton steps in all, the same CPU time, and
  // on Madrid Metropolis the same flags; so the tree stays. The first GNC
  // stage (mu_0, the L1-like surrogate) is what removes the outliers'
  // pull, not the start.
  std::vector<Eigen::Quaterniond> R = to_quaternions(spanning_tree_rotations(problem));
  const std::vector<Eigen::Quaterniond> q_ij = edge_quaternions(problem);
  TangentLaplacianSolver solver(problem);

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
  LoopResult inner = irls(problem, q_ij, &solver, kDefaultIrlsIterations, tolerance, weighted_cost, fixed_weights, &R);
  iterations += inner.iterations;

  // The GNC-TLS surrogate of Yang et al. (Black-Rangarajan duality) in
  // s = |r|^2, with the bounds l = mu / (mu + 1) c^2 and u = (mu + 1) / mu c^2:
  //   rho_mu(s) = s                                        s <= l
  //             = 2 c sqrt(s) sqrt(mu (mu + 1)) - mu (c^2 + s)   l < s < u
  //             = c^2                                      s >= u,
  // the scaled L1 cost 2 c sqrt(mu) |r| (convex) as mu -> 0 and TLS as
  // mu -> inf. Its derivative rho_mu'(s) is Yang et al.'s closed-form weight
  // update (1, c sqrt(mu (mu + 1)) / |r| - mu, 0); rho_mu is concave in s, so
  // the weighted least squares with these weights majorizes it and each
  // accepted step of irls() lowers sum omega rho_mu / 2.
  //
  // Root cause of the bug this replaces: one weight update per mu, followed
  // by 5 Gauss-Newton steps with those weights frozen, while mu grew 1.4x per
  // update. The convex (L1-like) early stages never converged from the
  // least-squares start that 20-40% outliers wreck, so by the time mu made
  // the surrogate TLS-like (mu ~ 1, weights 0 beyond sqrt(2) c) the views
  // were still tens of degrees off and the truncation froze a wrong inlier
  // set; the loop then reported converged because the weights had become
  // binary. Each stage now minimizes its surrogate (weights updated every
  // step) before mu grows, as GNC requires.
  double mu = 0;
  auto surrogate_rho = [&](double r2) {
    const double lower = mu / (mu + 1) * c2, upper = (mu + 1) / mu * c2;
    if (r2 <= lower) return r2;
    if (r2 >= upper) return c2;
    return 2 * c * std::sqrt(r2) * std::sqrt(mu * (mu + 1)) - mu * (c2 + r2);
  };
  auto surrogate_weight = [&](double r2) {
    const double lower = mu / (mu + 1) * c2, upper = (mu + 1) / mu * c2;
    if (r2 <= lower) return 1.0;
    if (r2 >= upper) return 0.0;
    return c / std::sqrt(r2) * std::sqrt(mu * (mu + 1)) - mu;
  };
  auto surrogate_cost = [&](const std::vector<double>& a) {
    double cost = 0;
    for (std::size_t k = 0; k < m; ++k) cost += omega[k] * surrogate_rho(a[k] * a[k]);
    return 0.5 * cost;
  };
  auto surrogate_weights = [&](const std::vector<double>& a, std::vector<double>* w) {
    w->resize(m);
    for (std::size_t k = 0; k < m; ++k) (*w)[k] = omega[k] * surrogate_weight(a[k] * a[k]);
  };

  Residuals res;
  compute_residuals(problem, q_ij, R, &res);
  double r2_max = 0;
  for (double a : res.angle) r2_max = std::max(r2_max, a * a);
  // mu_0 = c^2 / (2 r_max^2 - c^2) (Yang et al.): every residual of the
  // start in the surrogate's middle (L1-like) branch, none truncated. If
  // every residual is already below c / sqrt(2), TLS is the plain least
  // squares near this start (all weights 1) and GNC has nothing to do.
  bool schedule_finished = !inner.solver_failed;
  if (2 * r2_max > c2 && !inner.solver_failed) {
    mu = c2 / (2 * r2_max - c2);
    schedule_finished = false;
    for (int stage = 0; stage < max_outer; ++stage) {
      inner = irls(problem, q_ij, &solver, kGncStageIterations, kGncStageToleranceC * c, surrogate_cost,
                   surrogate_weights, &R);
      iterations += inner.iterations;
      if (inner.solver_failed) break;
      compute_residuals(problem, q_ij, R, &res);
      // Yang et al.'s stopping rule: every weight 0 or 1 at the current
      // estimate, i.e. the surrogate equals TLS at every residual.
      bool binary = true;
      for (std::size_t k = 0; k < m && binary; ++k) {
        const double w = surrogate_weight(res.angle[k] * res.angle[k]);
        binary = w == 0.0 || w == 1.0;
      }
      if (binary) {
        schedule_finished = true;
        break;
      }
      mu *= kGncMuFactor;
    }
  }
  // The final answer: the inliers' weighted least squares to tolerance, the
  // weights 0 or 1 by the TLS rule |r| <= c at the last GNC estimate. The
  // refit moves residuals (by about the noise over the degree), so it is
  // repeated with the TLS rule at its own answer while that changes a
  // weight: each round lowers the TLS cost sum w |r|^2 + (1 - w) c^2
  // (alternating minimization over the weights and the rotations). At most
  // kGncRefitRounds rounds; if a weight still changes then (an edge that
  // the refit moves back and forth across c), the answer is not converged.
  constexpr int kGncRefitRounds = 10;
  bool refit_converged = false, weights_stable = false;
  // The TLS rule's weights at the current residuals; true if one changed.
  auto apply_tls_rule = [&]() {
    bool changed = false;
    for (std::size_t k = 0; k < m; ++k) {
      const double w = res.angle[k] * res.angle[k] <= c2 ? 1.0 : 0.0;
      changed = changed || w != gnc_weight[k];
      gnc_weight[k] = w;
    }
    return changed;
  };
  if (!inner.solver_failed) {
    apply_tls_rule();
    for (int round = 0; round < kGncRefitRounds; ++round) {
      inner = irls(problem, q_ij, &solver, kDefaultIrlsIterations, tolerance, weighted_cost, fixed_weights, &R);
      iterations += inner.iterations;
      if (inner.solver_failed) break;
      compute_residuals(problem, q_ij, R, &res);
      // Compared, not applied, after the last round: the weights reported
      // are the ones the answer was fitted with.
      const std::vector<double> fitted = gnc_weight;
      if (!apply_tls_rule()) {
        weights_stable = true;
        break;
      }
      if (round + 1 == kGncRefitRounds) gnc_weight = fitted;
    }
    refit_converged = weights_stable && inner.converged && !inner.solver_failed;
  }
  // Converged only if neither limit stopped the answer: the mu schedule
  // reached binary weights within max_iterations stages, and the refit
  // reached the update tolerance within its iterations. (A converged GNC is
  // a local TLS solution; TLS is not convex, so no certificate of global
  // optimality comes with it.)
  const bool converged = schedule_finished && refit_converged;

  // The TLS cost sum omega min(|r|^2, c^2) / 2 at the answer.
  double cost = 0;
  for (std::size_t k = 0; k < m; ++k) cost += omega[k] * std::min(res.angle[k] * res.angle[k], c2);
  s.rotations = to_matrices(R);
  s.cost = 0.5 * cost;
  s.iterations = iterations;
  s.converged = converged;
  s.edge_weight = gnc_weight;
  s.edge_outlier.resize(m);
  for (std::size_t k = 0; k < m; ++k) s.edge_outlier[k] = static_cast<std::uint8_t>(gnc_weight[k] == 0);
  if (inner.solver_failed) {
    s.warnings.push_back("gnc-tls: the sparse Cholesky factorization failed; the answer is the last accepted iterate");
  } else {
    if (!schedule_finished) {
      s.warnings.push_back("gnc-tls: stopped at the limit of " + std::to_string(max_outer) +
                           " mu stages before every weight was 0 or 1");
    }
    if (!weights_stable) {
      s.warnings.push_back("gnc-tls: after " + std::to_string(kGncRefitRounds) +
                           " refits of the inliers the TLS rule |r| <= c still changes a weight (an edge the refit "
                           "moves across the threshold)");
    } else if (!refit_converged) {
      s.warnings.push_back("gnc-tls: the inliers' refit stopped at the iteration limit (" +
                           std::to_string(kDefaultIrlsIterations) + ") before the update fell below " +
                           format_number(tolerance) + " rad");
    }
  }
  return s;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
