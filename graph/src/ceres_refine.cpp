// Ceres refinement of a component on rotkit's SO(3) manifold (solve_ceres)
// and the per-view covariance of the information-weighted geodesic L2 cost
// (per_view_covariance), both in the right tangent of each view.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "ceres_edge.h"
#include "problem.h"
#include "rotkit/core/ceres_loss.h"
#include "rotkit/core/ceres_manifold.h"
#include "rotkit/core/error.h"
#include "rotkit/core/so3.h"
#include "tangent.h"

namespace rotkit {
namespace graph {
namespace detail {

namespace {

constexpr int kDefaultCeresIterations = 100;
constexpr double kDefaultCeresTolerance = 1e-12;
/// The outlier rule of ceres with a robust loss: that of l1-irls (robust.cpp),
/// the final weight rho'(|e|^2) below 0.1.
constexpr double kOutlierWeight = 0.1;

/// Limits of per_view_covariance's sparse factor: entries of L (each held twice,
/// L and the selected inverse: 16 bytes per entry with its index, so 2e7 is
/// about 0.5 GB) and multiply-adds of the selected inversion (about 1e10 is
/// 10 s on one core). Beyond either the covariance is not computed (NaN).
constexpr double kMaxFactorEntries = 2e7;
constexpr double kMaxInversionFlops = 1e10;

}  // namespace

ComponentSolution solve_ceres(const ComponentProblem& problem, const GraphOptions& options) {
  const std::size_t n = problem.size();
  const RobustLoss loss = options.loss ? *options.loss : RobustLoss{};
  check_robust_loss(loss, "ceres: loss");

  // From the chordal relaxation (Martinec-Pajdla), the global minimizer of the
  // relaxed L2 problem: near the geodesic optimum at moderate noise, where a
  // spanning tree accumulates error along its longest paths.
  const std::vector<Eigen::Matrix3d> initial = chordal_rotations(problem);

  std::vector<Eigen::Quaterniond> q(n);
  for (std::size_t v = 0; v < n; ++v) q[v] = Eigen::Quaterniond(initial[v]).normalized();

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  SO3Manifold manifold;
  // The loss acts on |e|^2 = r^T information r; its scale is a residual angle
  // (GraphOptions::loss), so each edge's loss is scaled by the square root of
  // its isotropic information omega = kappa / 2 (for information w I:
  // |e| = sqrt(w) |r|, and rho_{c sqrt(w)}(w s) = w rho_c(s) for every kind):
  // the cost is sum omega rho(|r|^2) / 2 as in l1-irls, the loss's scale in
  // radians for every edge.
  std::vector<double> loss_scale(problem.edges.size(), 1.0);
  for (std::size_t k = 0; k < problem.edges.size(); ++k) {
    const ComponentEdge& e = problem.edges[k];
    RobustLoss edge_loss = loss;
    loss_scale[k] = std::sqrt(isotropic_information(e));
    edge_loss.scale = loss.scale * loss_scale[k];
    ceres_problem.AddResidualBlock(new GeodesicEdgeCost(e.R_ij, information_sqrt(e.information)),
                                   make_ceres_loss(edge_loss).release(), q[e.i].coeffs().data(),
                                   q[e.j].coeffs().data());
  }
  for (std::size_t v = 0; v < n; ++v) ceres_problem.SetManifold(q[v].coeffs().data(), &manifold);
  ceres_problem.SetParameterBlockConstant(q[problem.anchor].coeffs().data());

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options.num_threads = 1;
  solver_options.max_num_iterations = options.max_iterations > 0 ? options.max_iterations : kDefaultCeresIterations;
  const double tolerance = options.tolerance > 0 ? options.tolerance : kDefaultCeresTolerance;
  solver_options.function_tolerance = tolerance;
  solver_options.parameter_tolerance = tolerance;
  solver_options.gradient_tolerance = 1e-4 * tolerance;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &ceres_problem, &summary);

  ComponentSolution s;
  s.rotations.resize(n);
  for (std::size_t v = 0; v < n; ++v) s.rotations[v] = q[v].normalized().toRotationMatrix();
  s.cost = summary.final_cost;
  s.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  s.converged = summary.termination_type == ceres::CONVERGENCE;
  if (summary.termination_type != ceres::CONVERGENCE) {
    s.warnings.push_back("ceres: " + std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
                         summary.message);
  }
  if (loss.robust()) {
    s.edge_weight.resize(problem.edges.size());
    s.edge_outlier.resize(problem.edges.size());
    for (std::size_t k = 0; k < problem.edges.size(); ++k) {
      const ComponentEdge& e = problem.edges[k];
      const Eigen::Vector3d r = geodesic_residual(e, s.rotations[e.i], s.rotations[e.j]);
      RobustLoss edge_loss = loss;
      edge_loss.scale = loss.scale * loss_scale[k];
      s.edge_weight[k] = edge_loss.weight(r.dot(e.information * r));
      s.edge_outlier[k] = static_cast<std::uint8_t>(s.edge_weight[k] < kOutlierWeight);
    }
  }
  return s;
}

// The Gauss-Newton covariance: H = sum_e w_e J_e^T information_e J_e over the
// non-anchor views (right tangents, the Jacobians of ceres_edge.h), and
// Cov(d_v) = the 3x3 diagonal block v of H^-1 (Boumal et al. 2014 discuss
// this as the Fisher information of synchronization; the anchor's block is 0
// as it is fixed). The blocks are read off the selected inverse
// (Takahashi, Fagan, Chen 1973; Erisman and Tinney 1975): with H = L D L^T
// (unit lower L, a fill-reducing ordering of the views), Z = H^-1 satisfies
//   Z_ij = -sum_{k > j, L_kj != 0} Z_ik L_kj          (i > j, L_ij != 0),
//   Z_jj = 1 / D_j - sum_{k > j, L_kj != 0} Z_kj L_kj,
// column by column from the last, touching only entries on the pattern of L;
// its cost is that of the factorization, not n solves.
std::vector<Eigen::Matrix3d> per_view_covariance(const ComponentProblem& problem,
                                                 const std::vector<Eigen::Matrix3d>& rotations,
                                                 const std::vector<double>& edge_weight) {
  const int n = static_cast<int>(problem.size());
  if (static_cast<int>(rotations.size()) != n) {
    throw Error("per_view_covariance: " + std::to_string(rotations.size()) + " rotations for " + std::to_string(n) +
                " views");
  }
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::vector<Eigen::Matrix3d> out(n, Eigen::Matrix3d::Zero());
  if (n <= 1) return out;

  // Views other than the anchor with at least one edge of positive weight:
  // block index 0..blocks-1. A view whose edges all have weight 0 (rejected
  // by a robust method) is not constrained at all: covariance Inf.
  const double kInf = std::numeric_limits<double>::infinity();
  std::vector<char> weighted(n, 0);
  for (std::size_t k = 0; k < problem.edges.size(); ++k) {
    if (edge_weight.empty() || edge_weight[k] > 0) weighted[problem.edges[k].i] = weighted[problem.edges[k].j] = 1;
  }
  std::vector<int> block(n, -1);
  int blocks = 0;
  for (int v = 0; v < n; ++v) {
    if (v == problem.anchor) continue;
    if (weighted[v]) {
      block[v] = blocks++;
    } else {
      out[v] = Eigen::Matrix3d::Constant(kInf);
    }
  }
  if (blocks == 0) return out;

  // Fill-reducing ordering of the view adjacency (AMD), so that each view's
  // three coordinates stay together.
  Eigen::SparseMatrix<double> adjacency(blocks, blocks);
  {
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(2 * problem.edges.size() + blocks);
    for (int b = 0; b < blocks; ++b) t.emplace_back(b, b, 1.0);
    for (const ComponentEdge& e : problem.edges) {
      const int a = block[e.i], b = block[e.j];
      if (a >= 0 && b >= 0 && a != b) {
        t.emplace_back(a, b, 1.0);
        t.emplace_back(b, a, 1.0);
      }
    }
    adjacency.setFromTriplets(t.begin(), t.end());
  }
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> amd;
  Eigen::AMDOrdering<int>()(adjacency, amd);
  // amd maps old index -> new position (Eigen's convention: P A P^T).
  std::vector<int> position(blocks);
  for (int b = 0; b < blocks; ++b) position[b] = amd.indices()[b];

  // Symbolic count at the view level (elimination tree by Liu's algorithm,
  // then each row's subtree): the column counts of the block factor, in
  // O(nnz(L) / 9) time and O(n) memory, before anything is allocated.
  std::vector<std::vector<int>> lower(blocks);  // lower[k]: neighbours i < k (new order)
  for (int b = 0; b < blocks; ++b) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(adjacency, b); it; ++it) {
      const int i = position[it.row()], k = position[b];
      if (i < k) lower[k].push_back(i);
    }
  }
  std::vector<int> parent(blocks, -1), ancestor(blocks, -1);
  for (int k = 0; k < blocks; ++k) {
    for (int i : lower[k]) {
      while (i != -1 && i < k) {
        const int next = ancestor[i];
        ancestor[i] = k;
        if (next == -1) parent[i] = k;
        i = next;
      }
    }
  }
  std::vector<double> count(blocks, 0.0);
  {
    std::vector<int> mark(blocks, -1);
    double entries = 0;
    for (int k = 0; k < blocks; ++k) {
      mark[k] = k;
      for (int i : lower[k]) {
        for (; mark[i] != k; i = parent[i]) {
          mark[i] = k;
          count[i] += 1;  // L(k, i) != 0
          if (++entries * 9 > kMaxFactorEntries) return std::vector<Eigen::Matrix3d>(n, Eigen::Matrix3d::Constant(kNaN));
        }
      }
    }
  }
  double flops = 0;
  for (double c : count) flops += 3 * (3 * c + 2) * (3 * c + 2);
  if (flops > kMaxInversionFlops) return std::vector<Eigen::Matrix3d>(n, Eigen::Matrix3d::Constant(kNaN));

  // The Hessian in the new order, scalar index 3 position + axis.
  const int N = 3 * blocks;
  Eigen::SparseMatrix<double> H(N, N);
  {
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(27 * problem.edges.size());
    auto add_block = [&](int a, int b, const Eigen::Matrix3d& m) {
      // lower triangle only: (3a + r, 3b + c) with row >= column
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          if (3 * a + r >= 3 * b + c) t.emplace_back(3 * a + r, 3 * b + c, m(r, c));
    };
    for (std::size_t k = 0; k < problem.edges.size(); ++k) {
      const ComponentEdge& e = problem.edges[k];
      const double w = edge_weight.empty() ? 1.0 : edge_weight[k];
      if (!(w > 0)) continue;
      const Eigen::Vector3d r = geodesic_residual(e, rotations[e.i], rotations[e.j]);
      const Eigen::Matrix3d Jj = so3::right_jacobian_inverse(r);
      const Eigen::Matrix3d Ji = -Jj * (rotations[e.j].transpose() * rotations[e.i]);
      const Eigen::Matrix3d W = w * e.information;
      const int a = block[e.i] >= 0 ? position[block[e.i]] : -1;
      const int b = block[e.j] >= 0 ? position[block[e.j]] : -1;
      if (a >= 0) add_block(a, a, Ji.transpose() * W * Ji);
      if (b >= 0) add_block(b, b, Jj.transpose() * W * Jj);
      if (a >= 0 && b >= 0) {
        if (a > b) add_block(a, b, Ji.transpose() * W * Jj);
        else add_block(b, a, Jj.transpose() * W * Ji);
      }
    }
    // Every diagonal entry present, so that a view without weighted edges is
    // reported as unbounded (Inf) rather than breaking the pattern.
    for (int c = 0; c < N; ++c) t.emplace_back(c, c, 0.0);
    H.setFromTriplets(t.begin(), t.end());
  }
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>> ldlt;
  ldlt.compute(H);
  const Eigen::VectorXd D = ldlt.vectorD();
  bool singular = ldlt.info() != Eigen::Success;
  for (int c = 0; c < N && !singular; ++c) singular = !(D[c] > 0) || !std::isfinite(D[c]);
  if (singular) {
    // The weighted graph does not pin down every view (edge weights of 0 cut
    // a group of views off the anchor, or the information is degenerate):
    // the covariance is unbounded.
    std::vector<Eigen::Matrix3d> unbounded(n, Eigen::Matrix3d::Constant(kInf));
    unbounded[problem.anchor].setZero();
    return unbounded;
  }
  const Eigen::SparseMatrix<double>& L = ldlt.matrixL().nestedExpression();
  const int* Lp = L.outerIndexPtr();
  const int* Li = L.innerIndexPtr();
  const double* Lx = L.valuePtr();
  std::vector<double> Zx(static_cast<std::size_t>(L.nonZeros()), 0.0);  // Z on the pattern of L
  std::vector<double> Zdiag(N, 0.0);
  std::vector<int> slot(N, -1);  // row -> index in the current column's pattern
  std::vector<double> acc;
  for (int j = N - 1; j >= 0; --j) {
    const int begin = Lp[j], end = Lp[j + 1];
    const int size = end - begin;
    acc.assign(size, 0.0);
    for (int p = begin; p < end; ++p) slot[Li[p]] = p - begin;
    // For k in struct(j): the rows of struct(j) beyond k lie in struct(k)
    // (the pattern of a column is a clique of the filled graph), so column k
    // of Z holds every Z_ik needed, i in struct(j), i > k.
    for (int p = begin; p < end; ++p) {
      const int k = Li[p];
      const double L_kj = Lx[p];
      acc[p - begin] -= L_kj * Zdiag[k];
      for (int q = Lp[k]; q < Lp[k + 1]; ++q) {
        const int i = Li[q];
        const int s = slot[i];
        if (s < 0) continue;
        // Z_ik = Z_ki (symmetry): contributes to Z_ij through L_kj and to Z_kj through L_ij.
        acc[s] -= L_kj * Zx[q];
        acc[p - begin] -= Lx[begin + s] * Zx[q];
      }
    }
    double z = 1.0 / D[j];
    for (int p = begin; p < end; ++p) {
      Zx[p] = acc[p - begin];
      z -= Lx[p] * Zx[p];
      slot[Li[p]] = -1;
    }
    Zdiag[j] = z;
  }
  // Read each view's 3x3 block: its diagonal and the two rows below the
  // diagonal in its own first two columns (the smallest rows, so first).
  auto entry = [&](int row, int col) {
    if (row == col) return Zdiag[row];
    for (int p = Lp[col]; p < Lp[col + 1]; ++p) {
      if (Li[p] == row) return Zx[p];
      if (Li[p] > row) break;
    }
    return 0.0;
  };
  for (int v = 0; v < n; ++v) {
    if (block[v] < 0) continue;
    const int base = 3 * position[block[v]];
    Eigen::Matrix3d c;
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col <= r; ++col) c(r, col) = c(col, r) = entry(base + r, base + col);
    out[v] = c;
  }
  return out;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
