// The chordal relaxation (Martinec and Pajdla, "Robust rotation and
// translation estimation in multiview reconstruction", CVPR 2007): drop the
// constraint X_i in SO(3), solve the linear least squares
//     min sum_e w_e ||X_j - X_i R_ij||_F^2,   X_a = I,
// then project every block onto SO(3) (core closest_rotation). The view a
// held at I is grounding_view() (laplacian.h), chosen from the graph, not the
// caller's anchor: the answer is then the same in every gauge.
//
// With X = [X_1 ... X_n] (3 x 3n) the cost is tr(X Q X^T), Q the connection
// Laplacian (laplacian.h), and each of X's three rows is its own problem with
// the same matrix: splitting the views into free (f) and anchor (a),
//     Q_ff X_f^T = -Q_fa X_a^T = -Q_fa   (X_a = I),
// one factorization for 3 right-hand sides, solved in the grounded form G
// X^T = B of laplacian.h (Q's pattern, no copy of Q_ff). Q_ff is positive
// definite on a connected component (Q's null space, the global rotations,
// is removed by fixing the anchor). Sparse graphs: a sparse Cholesky factor
// in the views' AMD order (laplacian.h). Dense graphs, whose factor would
// fill in (view_ordering's flop test), are solved by conjugate gradients
// preconditioned by the diagonal, from the spanning-tree rotations: such
// graphs are expanders, well conditioned, and CG converges in a few dozen
// iterations (27 on 5000 views with 250k random edges).
#include <algorithm>
#include <cmath>

#include <Eigen/SparseCholesky>

#include "laplacian.h"
#include "problem.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace graph {
namespace detail {

int grounding_view(const ComponentProblem& problem) {
  std::vector<double> degree(problem.size(), 0.0);
  for (const ComponentEdge& e : problem.edges) {
    degree[e.i] += e.kappa;
    degree[e.j] += e.kappa;
  }
  return static_cast<int>(std::max_element(degree.begin(), degree.end()) - degree.begin());
}

GroundedLaplacian ground_laplacian(const ComponentProblem& problem, SparseMatrix&& q) {
  const int n = static_cast<int>(problem.size());
  const int a = grounding_view(problem);
  GroundedLaplacian grounded;
  grounded.rhs = Eigen::MatrixXd::Zero(3 * n, 3);
  const double anchor_degree = q.coeff(3 * a, 3 * a);
  for (int col = 0; col < q.cols(); ++col) {
    const bool anchor_col = col / 3 == a;
    for (SparseMatrix::InnerIterator it(q, col); it; ++it) {
      const int row = static_cast<int>(it.index());
      const bool anchor_row = row / 3 == a;
      if (anchor_row && anchor_col) {
        it.valueRef() = row == col ? anchor_degree : 0.0;
      } else if (anchor_row || anchor_col) {
        if (anchor_col) grounded.rhs(row, col - 3 * a) = -it.value();
        it.valueRef() = 0.0;
      }
    }
  }
  grounded.rhs.middleRows(3 * a, 3) = anchor_degree * Eigen::Matrix3d::Identity();
  grounded.g.swap(q);  // no copy of the matrix (tens of MB on large graphs)
  grounded.ordering = view_ordering(problem);
  if (grounded.ordering.affordable) {
    auto factor = std::make_shared<PatternFactor>();
    factor->analyze(grounded.g, scalar_order(grounded.ordering.order));
    // A zero-weight cut leaves G singular: no factor, CG instead.
    if (factor->factor(grounded.g)) grounded.factor = std::move(factor);
  }
  return grounded;
}

namespace {

// Conjugate gradients on G X = B for the 3 columns in lockstep (one pass over
// G per iteration for all three: the product is memory bound), preconditioned
// by G's diagonal (block Jacobi here: the diagonal blocks are multiples of
// I_3), to a relative residual of 1e-12 or a bounded number of iterations.
Eigen::MatrixXd conjugate_gradients(const SparseMatrix& g, const Eigen::MatrixXd& b, Eigen::MatrixXd x,
                                    int max_iterations, int& iterations, bool& converged) {
  const Eigen::VectorXd inverse_diagonal = g.diagonal().cwiseMax(1e-300).cwiseInverse();
  Eigen::MatrixXd r = b - g * x;
  Eigen::MatrixXd z = inverse_diagonal.asDiagonal() * r;
  Eigen::MatrixXd p = z;
  Eigen::Array3d rz, target;
  for (int c = 0; c < 3; ++c) {
    rz[c] = r.col(c).dot(z.col(c));
    target[c] = 1e-24 * std::max(b.col(c).squaredNorm(), 1e-300);
  }
  Eigen::MatrixXd gp(b.rows(), 3);
  converged = false;
  for (iterations = 0; iterations <= max_iterations; ++iterations) {
    bool done = true;
    for (int c = 0; c < 3; ++c) done = done && r.col(c).squaredNorm() <= target[c];
    if (done) {
      converged = true;
      break;
    }
    if (iterations == max_iterations) break;
    gp.noalias() = g * p;
    for (int c = 0; c < 3; ++c) {
      const double pgp = p.col(c).dot(gp.col(c));
      if (!(pgp > 0)) continue;
      const double alpha = rz[c] / pgp;
      x.col(c) += alpha * p.col(c);
      r.col(c) -= alpha * gp.col(c);
    }
    z.noalias() = inverse_diagonal.asDiagonal() * r;
    for (int c = 0; c < 3; ++c) {
      const double rz_new = r.col(c).dot(z.col(c));
      const double beta = rz[c] > 0 ? rz_new / rz[c] : 0.0;
      rz[c] = rz_new;
      p.col(c) = z.col(c) + beta * p.col(c);
    }
  }
  return x;
}

}  // namespace

std::vector<Eigen::Matrix3d> chordal_from_grounded(const ComponentProblem& problem, const GroundedLaplacian& grounded,
                                                   const std::vector<double>& weights, ChordalSolveInfo* info) {
  const int n = static_cast<int>(problem.size());
  const int a = grounding_view(problem);
  std::vector<Eigen::Matrix3d> rotations(n, Eigen::Matrix3d::Identity());
  if (n <= 1) return rotations;
  Eigen::MatrixXd x_t;  // X^T: block i is X_i^T
  bool solved = false;
  if (grounded.factor) {
    x_t = grounded.factor->solve(grounded.rhs);
    solved = x_t.allFinite();
  }
  if (!solved) {
    // From the spanning tree, to a tight residual: the answer is a
    // least-squares solution, not an initial guess to be refined.
    const std::vector<Eigen::Matrix3d> tree = spanning_tree_rotations(problem, weights);
    Eigen::MatrixXd guess(3 * n, 3);
    for (int v = 0; v < n; ++v) guess.middleRows(3 * v, 3) = tree[v].transpose();
    int iterations = 0;
    bool converged = false;
    x_t = conjugate_gradients(grounded.g, grounded.rhs, std::move(guess), std::max(200, std::min(5000, 3 * n)),
                              iterations, converged);
    if (info) {
      info->iterations = iterations;
      info->converged = converged;
    }
    if (!x_t.allFinite()) throw Error("chordal: the relaxation's linear system has no finite solution");
  }
  for (int v = 0; v < n; ++v) {
    if (v == a) continue;
    rotations[v] = project_to_rotation(Eigen::Matrix3d(x_t.middleRows(3 * v, 3).transpose()));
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
  SparseMatrix q = connection_laplacian(problem, weights);
  return chordal_from_grounded(problem, ground_laplacian(problem, std::move(q)), weights);
}

std::vector<Eigen::Matrix3d> chordal_rotations(const ComponentProblem& problem, ChordalSolveInfo& info) {
  if (problem.size() <= 1) return std::vector<Eigen::Matrix3d>(problem.size(), Eigen::Matrix3d::Identity());
  SparseMatrix q = connection_laplacian(problem);
  return chordal_from_grounded(problem, ground_laplacian(problem, std::move(q)), {}, &info);
}

ComponentSolution solve_chordal(const ComponentProblem& problem, const GraphOptions&) {
  ComponentSolution s;
  ChordalSolveInfo info;
  s.rotations = chordal_rotations(problem, info);
  s.iterations = info.iterations;
  s.converged = info.converged;
  if (!info.converged) {
    s.warnings.push_back("chordal: conjugate gradients stopped at " + std::to_string(info.iterations) +
                         " iterations before the relative residual 1e-12; the relaxation's solution is approximate");
  }
  s.cost = component_chordal_cost(problem, s.rotations);
  return s;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
