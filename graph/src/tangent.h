// Internal to rotkit::graph (robust.cpp, ceres_refine.cpp): the edge residual
// of the geodesic cost and one weighted Gauss-Newton step for all views at
// once, shared by l1-irls and gnc-tls.
//
// Residual of edge (i, j): r_ij = log(R_ij^T R_i^T R_j), zero when R_j = R_i R_ij.
// With the right update R_i <- R_i exp(d_i) (docs/conventions.md),
//   R_ij^T exp(-d_i) R_i^T R_j exp(d_j) = E exp(d_j - R_j^T R_i d_i) + O(d^2),
// so r_ij(d) = r_ij + J_r^-1(r_ij) (d_j - R_j^T R_i d_i) + O(d^2). Written in
// world-frame increments u_i = R_i d_i (so R_i exp(d_i) = exp(u_i) R_i) and
// with J_r^-1(r) replaced by I (the first-order model of the relative
// rotation error of Chatterjee and Govindu, TPAMI 2018), the weighted least
// squares of the linearized residuals
//   min_u  sum_ij w_ij |R_j r_ij + u_j - u_i|^2
// separates into the three coordinates: one scalar weighted graph Laplacian
// (n - 1 unknowns, the anchor removed), factorized once per step and solved
// for three right-hand sides. Dropping J_r^-1 changes the Hessian only, not
// the gradient: J_r^-1(r)^T r = J_l^-1(r) r = r, so the gradient of
// sum w |r|^2 / 2 is exactly the one of this model and every fixed point of
// the iteration is a stationary point of the geodesic cost (the Hessian of the
// model is the Laplacian, positive definite whatever the residuals, also near
// pi where J_r^-1 blows up).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/OrderingMethods>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "problem.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace graph {
namespace detail {

/// r_ij = log(R_ij^T R_i^T R_j), the right-tangent residual of one edge.
inline Eigen::Vector3d geodesic_residual(const ComponentEdge& e, const Eigen::Matrix3d& R_i,
                                         const Eigen::Matrix3d& R_j) {
  return so3::log(Eigen::Matrix3d(e.R_ij.transpose() * R_i.transpose() * R_j));
}
/// The same with quaternions (q_ij the edge's R_ij), four times cheaper.
inline Eigen::Vector3d geodesic_residual(const Eigen::Quaterniond& q_ij, const Eigen::Quaterniond& q_i,
                                         const Eigen::Quaterniond& q_j) {
  return so3::log_quat(Eigen::Quaterniond((q_i * q_ij).conjugate() * q_j));
}

/// The scalar weight of an edge in the robust methods' cost
/// sum_ij omega_ij rho(|r_ij|^2) / 2: omega = kappa / 2 = 3 / tr(information^-1),
/// the isotropic information with the same mean variance (w for w I). The
/// robust loss acts on the residual angle |r_ij| (its scale is in radians,
/// GraphOptions::loss), so only this scalar of the information is used.
inline double isotropic_information(const ComponentEdge& e) { return 0.5 * e.kappa; }

/// Solves the world-frame Laplacian system above for given edge weights.
/// Sparse LDL^T (AMD ordering, pattern analyzed once) unless the factor
/// fills in to a dense matrix (dense SfM graphs such as Madrid Metropolis, 394
/// views and 120 edges per view; random graphs, whose Laplacians are
/// expanders). Then, up to 1500 views, a dense Cholesky of the same matrix
/// (n^3 / 3 flops per step, below 1e9 there; measured twice as fast as
/// conjugate gradients on Madrid Metropolis, whose robust weights spread over
/// six orders of magnitude and slow CG down); beyond, conjugate gradients with
/// the diagonal preconditioner (O(edges) per product, a few tens of products
/// on expanders, no n^2 memory), tolerance 1e-12 relative to the right-hand
/// side, at most 1000 iterations, else the step fails (reported).
class TangentLaplacianSolver {
 public:
  explicit TangentLaplacianSolver(const ComponentProblem& problem) : problem_(problem) {
    const int n = static_cast<int>(problem.size());
    column_.assign(n, -1);
    int next = 0;
    for (int v = 0; v < n; ++v) {
      if (v != problem.anchor) column_[v] = next++;
    }
    unknowns_ = next;
    if (unknowns_ == 0) return;
    // The pattern: every edge between two non-anchor views (also when its
    // weight becomes 0, so that the pattern stays the one analyzed) and the
    // diagonal; value_of_edge_ is where each edge's entry lives.
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(problem.edges.size() + unknowns_);
    for (const ComponentEdge& e : problem.edges) {
      const int a = column_[e.i], b = column_[e.j];
      if (a >= 0 && b >= 0 && a != b) t.emplace_back(std::max(a, b), std::min(a, b), 1.0);
    }
    for (int c = 0; c < unknowns_; ++c) t.emplace_back(c, c, 1.0);
    laplacian_.resize(unknowns_, unknowns_);
    laplacian_.setFromTriplets(t.begin(), t.end());
    laplacian_.makeCompressed();
    auto locate = [&](int row, int col) -> int {
      const int* rows = laplacian_.innerIndexPtr();
      const int* begin = rows + laplacian_.outerIndexPtr()[col];
      const int* end = rows + laplacian_.outerIndexPtr()[col + 1];
      return static_cast<int>(std::lower_bound(begin, end, row) - rows);
    };
    value_of_edge_.assign(problem.edges.size(), -1);
    for (std::size_t k = 0; k < problem.edges.size(); ++k) {
      const int a = column_[problem.edges[k].i], b = column_[problem.edges[k].j];
      if (a >= 0 && b >= 0 && a != b) value_of_edge_[k] = locate(std::max(a, b), std::min(a, b));
    }
    value_of_diagonal_.resize(unknowns_);
    for (int c = 0; c < unknowns_; ++c) value_of_diagonal_[c] = locate(c, c);
    sparse_.analyzePattern(laplacian_);
    // Dense when a dense factor costs no more than about twice the sparse
    // one's memory: the fill of the sparse factor is read from a first
    // factorization of the pattern.
    fill(std::vector<double>(problem.edges.size(), 1.0));
    sparse_.factorize(laplacian_);
    const double factor_entries = static_cast<double>(sparse_.matrixL().nestedExpression().nonZeros());
    const bool fills_in = factor_entries > 0.25 * 0.5 * double(unknowns_) * double(unknowns_);
    dense_ = fills_in && unknowns_ <= kMaxDenseUnknowns;
    iterative_ = fills_in && !dense_;
    cg_.setTolerance(1e-12);
    cg_.setMaxIterations(1000);
  }

  bool dense() const { return dense_; }

  /// World-frame increments u (u[anchor] = 0) minimizing
  /// sum_e weight[e] |R_j r_e + u_j - u_i|^2, rotations as unit quaternions.
  /// Returns false if the factorization failed (not expected: the ridge makes
  /// the matrix definite).
  bool solve(const std::vector<double>& weight, const std::vector<Eigen::Vector3d>& residual,
             const std::vector<Eigen::Quaterniond>& rotations, std::vector<Eigen::Vector3d>* u) {
    const int n = static_cast<int>(problem_.size());
    u->assign(n, Eigen::Vector3d::Zero());
    if (unknowns_ == 0) return true;
    rhs_.setZero(unknowns_, 3);
    for (std::size_t k = 0; k < problem_.edges.size(); ++k) {
      const ComponentEdge& e = problem_.edges[k];
      if (weight[k] == 0) continue;
      const Eigen::Vector3d a = weight[k] * (rotations[e.j] * residual[k]);
      // d/du_j = w (u_j - u_i + a), d/du_i = -w (u_j - u_i + a): L u = -b.
      if (column_[e.j] >= 0) rhs_.row(column_[e.j]) -= a.transpose();
      if (column_[e.i] >= 0) rhs_.row(column_[e.i]) += a.transpose();
    }
    // Same weights as the last factorization (gnc-tls's inner iterations at
    // a fixed mu): the factor is reused, only the right-hand side changed.
    if (weight != factorized_weight_) {
      fill(weight);
      if (iterative_) {
        cg_.compute(laplacian_);
      } else if (!factorize()) {
        return false;
      }
      factorized_weight_ = weight;
    }
    if (iterative_) {
      solution_ = cg_.solve(rhs_);
      if (cg_.info() != Eigen::Success) return false;
    } else if (dense_) {
      solution_ = dense_llt_.solve(rhs_);
    } else {
      solution_ = sparse_.solve(rhs_);
    }
    if (!solution_.allFinite()) return false;
    for (int v = 0; v < n; ++v) {
      if (column_[v] >= 0) (*u)[v] = solution_.row(column_[v]).transpose();
    }
    return true;
  }

 private:
  bool factorize() {
    if (dense_) {
      dense_matrix_ = Eigen::MatrixXd(laplacian_);  // the lower triangle, all that LLT reads
      dense_llt_.compute(dense_matrix_);
      return dense_llt_.info() == Eigen::Success;
    }
    sparse_.factorize(laplacian_);
    return sparse_.info() == Eigen::Success;
  }

  // The weighted Laplacian with the anchor's row and column removed, plus a
  // ridge of 1e-12 times the largest diagonal so that a view whose edges all
  // have weight 0 (rejected by the robust loss) gets the update 0 instead of
  // a singular matrix. The ridge does not move fixed points (u = 0 solves
  // the system when the right-hand side is 0).
  void fill(const std::vector<double>& weight) {
    double* values = laplacian_.valuePtr();
    std::fill(values, values + laplacian_.nonZeros(), 0.0);
    for (std::size_t k = 0; k < problem_.edges.size(); ++k) {
      const ComponentEdge& e = problem_.edges[k];
      const int a = column_[e.i], b = column_[e.j];
      if (a == b && a >= 0) continue;  // no self-loops in a checked graph
      const double w = weight[k];
      if (a >= 0) values[value_of_diagonal_[a]] += w;
      if (b >= 0) values[value_of_diagonal_[b]] += w;
      if (value_of_edge_[k] >= 0) values[value_of_edge_[k]] -= w;
    }
    double largest = 0;
    for (int c = 0; c < unknowns_; ++c) largest = std::max(largest, values[value_of_diagonal_[c]]);
    const double ridge = largest > 0 ? 1e-12 * largest : 1.0;
    for (int c = 0; c < unknowns_; ++c) values[value_of_diagonal_[c]] += ridge;
  }

  static constexpr int kMaxDenseUnknowns = 1500;
  const ComponentProblem& problem_;
  std::vector<int> column_;
  int unknowns_ = 0;
  bool dense_ = false;
  bool iterative_ = false;
  Eigen::SparseMatrix<double> laplacian_;  // lower triangle
  std::vector<int> value_of_edge_, value_of_diagonal_;
  std::vector<double> factorized_weight_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> sparse_;
  Eigen::MatrixXd dense_matrix_, rhs_, solution_;
  Eigen::LLT<Eigen::MatrixXd> dense_llt_;
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::DiagonalPreconditioner<double>> cg_;
};

/// q_v <- exp(t u_v) q_v for every view (= q_v exp(t R_v^T u_v), the right
/// update), renormalized.
inline void apply_world_update(const std::vector<Eigen::Vector3d>& u, double t,
                               std::vector<Eigen::Quaterniond>* rotations) {
  for (std::size_t v = 0; v < u.size(); ++v) {
    if (u[v].squaredNorm() == 0) continue;
    (*rotations)[v] = (so3::exp_quat(Eigen::Vector3d(t * u[v])) * (*rotations)[v]).normalized();
  }
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
