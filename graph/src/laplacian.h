// Internal to rotkit::graph: the weighted connection Laplacian of a component
// and the sparse linear algebra the chordal relaxation and the certified
// solver share.
//
// With the views' rotations stacked as Y = [Y_1 ... Y_n] (p x 3n, Y_i p x 3),
// the chordal cost of an edge is w ||Y_j - Y_i R_ij||_F^2, and summed over the
// edges it is tr(Y Q Y^T) (no factor 1/2), with Q the 3n x 3n connection
// Laplacian (Singer 2011; SE-Sync's L(G~) restricted to rotations, Rosen et al.
// IJRR 2019, eq. 13):
//   Q_ii = (sum of w over the edges at i) I_3,  Q_ij = -w R_ij,  Q_ji = -w R_ij^T.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <Eigen/SparseCholesky>

#include "problem.h"

namespace rotkit {
namespace graph {
namespace detail {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// Q for `weights` (one per component edge; empty: kappa). Both triangles are
/// stored, and every diagonal 3x3 block is stored in full (explicit zeros off
/// its diagonal), so that Q - SymBlockDiag(...) and Q + sigma I share Q's
/// pattern and one symbolic factorization.
SparseMatrix connection_laplacian(const ComponentProblem& problem, const std::vector<double>& weights = {});

/// Whether a sparse Cholesky factor of a 3n x 3n matrix with the pattern of
/// the component's connection Laplacian is affordable: the factor's fill is
/// counted on the n x n view graph after an approximate minimum degree
/// ordering (elimination-tree column counts, stopped once over budget, so the
/// test itself costs at most the budget), and the factorization's flop count
/// (27 sum_k c_k^2 for 3x3 blocks) must stay under about 4e8 (a few tenths of
/// a second). Dense, well-connected graphs (SfM graphs with hundreds of edges
/// per view) fail it: their factor is nearly full, and conjugate gradients
/// converge fast on them instead (the Laplacian of an expander is well
/// conditioned).
bool sparse_factor_affordable(const ComponentProblem& problem);

/// The LDL^T factor (Eigen's simplicial, AMD ordering) of matrices with one
/// fixed pattern: analyze once, factor many times.
class PatternFactor {
 public:
  void analyze(const SparseMatrix& pattern) { ldlt_.analyzePattern(pattern); }
  /// False if the factorization broke down (a zero pivot).
  bool factor(const SparseMatrix& a) {
    ldlt_.factorize(a);
    return ldlt_.info() == Eigen::Success;
  }
  /// All pivots positive: the factored matrix is positive definite (up to the
  /// backward error of the factorization).
  bool positive_definite() const { return ldlt_.info() == Eigen::Success && ldlt_.vectorD().minCoeff() > 0; }
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const { return ldlt_.solve(b); }

 private:
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt_;
};

/// A rotation closest to `m` in the Frobenius norm (core closest_rotation);
/// for a block the relaxation left degenerate (rank < 2, or a tie), the SVD's
/// own choice instead of an exception: a relaxation block carries no promise
/// of being near a rotation.
Eigen::Matrix3d project_to_rotation(const Eigen::Matrix3d& m);

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
