// The chordal relaxation (Martinec and Pajdla, "Robust rotation and
// translation estimation in multiview reconstruction", CVPR 2007): drop the
// constraint X_i in SO(3), solve the linear least squares
//     min sum_e w_e ||X_j - X_i R_ij||_F^2,   X_anchor = I,
// then project every block onto SO(3) (core closest_rotation).
//
// With X = [X_1 ... X_n] (3 x 3n) the cost is tr(X Q X^T), Q the connection
// Laplacian (laplacian.h), and each of X's three rows is its own problem with
// the same matrix: splitting the views into free (f) and anchor (a),
//     Q_ff X_f^T = -Q_fa X_a^T = -Q_fa   (X_a = I),
// one factorization of Q_ff for 3 right-hand sides. Q_ff is positive definite
// on a connected component (Q's null space, the global rotations, is removed
// by fixing the anchor). Sparse graphs: a sparse Cholesky factor in the
// views' AMD order (laplacian.h). Dense graphs, whose factor would fill in
// (view_ordering's flop test), are solved by conjugate gradients preconditioned
// by Q_ff's diagonal, which is block Jacobi here (the diagonal blocks are
// multiples of I_3), from the spanning-tree rotations: such graphs are
// expanders, well conditioned, and CG converges in a few dozen iterations.
#include <algorithm>
#include <cmath>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>

#include "laplacian.h"
#include "problem.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace graph {
namespace detail {

GroundedLaplacian ground_laplacian(const ComponentProblem& problem, const SparseMatrix& q) {
  const int n = static_cast<int>(problem.size());
  const int a = problem.anchor;
  GroundedLaplacian g;
  // Q_ff (Q without the anchor's rows and columns) and -Q_fa, 3(n-1) x 3.
  const int free_size = 3 * (n - 1);
  auto reduced = [&](int row) { return row < 3 * a ? row : row - 3; };
  g.q_ff.resize(free_size, free_size);
  g.q_ff.reserve(q.nonZeros());
  g.minus_q_fa = Eigen::MatrixXd::Zero(free_size, 3);
  for (int col = 0; col < q.cols(); ++col) {
    const bool anchor_col = col / 3 == a;
    if (!anchor_col) g.q_ff.startVec(reduced(col));
    for (SparseMatrix::InnerIterator it(q, col); it; ++it) {
      const int row = static_cast<int>(it.index());
      const bool anchor_row = row / 3 == a;
      if (anchor_row && anchor_col) continue;
      if (anchor_col) {
        g.minus_q_fa(reduced(row), col - 3 * a) = -it.value();
      } else if (!anchor_row) {
        g.q_ff.insertBack(reduced(row), reduced(col)) = it.value();
      }
    }
  }
  g.q_ff.finalize();
  g.ordering = view_ordering(problem);
  if (g.ordering.affordable && free_size > 0) {
    auto factor = std::make_shared<PatternFactor>();
    factor->analyze(g.q_ff, scalar_order(g.ordering.order, a));
    // A zero-weight cut leaves Q_ff singular: no factor, CG instead.
    if (factor->factor(g.q_ff)) g.factor = std::move(factor);
  }
  return g;
}

std::vector<Eigen::Matrix3d> chordal_from_grounded(const ComponentProblem& problem, const GroundedLaplacian& grounded,
                                                   const std::vector<double>& weights) {
  const int n = static_cast<int>(problem.size());
  const int a = problem.anchor;
  std::vector<Eigen::Matrix3d> rotations(n, Eigen::Matrix3d::Identity());
  if (n <= 1) return rotations;
  const int free_size = 3 * (n - 1);
  auto reduced = [&](int row) { return row < 3 * a ? row : row - 3; };
  Eigen::MatrixXd x_t(free_size, 3);  // X_f^T: block i is X_i^T
  bool solved = false;
  if (grounded.factor) {
    x_t = grounded.factor->solve(grounded.minus_q_fa);
    solved = x_t.allFinite();
  }
  if (!solved) {
    // Conjugate gradients from the spanning tree, to a tight residual: the
    // answer is a least-squares solution, not an initial guess to be refined.
    const std::vector<Eigen::Matrix3d> tree = spanning_tree_rotations(problem, weights);
    Eigen::MatrixXd guess(free_size, 3);
    for (int v = 0; v < n; ++v) {
      if (v != a) guess.middleRows(reduced(3 * v), 3) = tree[v].transpose();
    }
    Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg;
    cg.setTolerance(1e-12);
    cg.setMaxIterations(std::max(200, std::min(5000, 3 * n)));
    cg.compute(grounded.q_ff);
    x_t = cg.solveWithGuess(grounded.minus_q_fa, guess);
    if (!x_t.allFinite()) throw Error("chordal: the relaxation's linear system has no finite solution");
  }
  for (int v = 0; v < n; ++v) {
    if (v == a) continue;
    rotations[v] = project_to_rotation(Eigen::Matrix3d(x_t.middleRows(reduced(3 * v), 3).transpose()));
  }
  return rotations;
}

std::vector<Eigen::Matrix3d> chordal_rotations(const ComponentProblem& problem, const std::vector<double>& weights) {
  if (!weights.empty() && weights.size() != problem.edges.size()) {
    throw Error("chordal_rotations: " + std::to_string(weights.size()) + " weights for " +
                std::to_string(problem.edges.size()) + " edges");
  }
  for (double w : weights) {
    if (!(w >= 0) || !std::isfinite(w)) throw Error("chordal_rotations: an edge weight is negative or not finite");
  }
  if (problem.size() <= 1) return std::vector<Eigen::Matrix3d>(problem.size(), Eigen::Matrix3d::Identity());
  return chordal_from_grounded(problem, ground_laplacian(problem, connection_laplacian(problem, weights)), weights);
}

ComponentSolution solve_chordal(const ComponentProblem& problem, const GraphOptions&) {
  ComponentSolution s;
  s.rotations = chordal_rotations(problem);
  s.cost = component_chordal_cost(problem, s.rotations);
  return s;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
