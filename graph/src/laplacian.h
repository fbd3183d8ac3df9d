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

#include <memory>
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

/// The elimination order of the views for sparse Cholesky factors of
/// matrices with the pattern of the component's connection Laplacian:
/// approximate minimum degree (Eigen's AMD) on the n x n view graph, each
/// view's 3 rows kept together (ordering the 3n x 3n matrix itself gives the
/// same fill at several times the cost). `affordable`: the factor's fill,
/// counted on the view graph in that order (elimination-tree column counts,
/// stopped once over budget, so the test itself costs at most the budget),
/// keeps the factorization's flop count (27 sum_k c_k^2 for 3x3 blocks) under
/// about 4e8, a few tenths of a second (1e10 for graphs of mean degree at
/// most 16, on which CG converges too slowly to be an alternative). Dense, well-connected graphs (SfM
/// graphs with hundreds of edges per view) fail it: their factor is nearly
/// full, and conjugate gradients converge fast on them instead (the
/// Laplacian of an expander is well conditioned).
struct ViewOrdering {
  std::vector<int> order;  ///< order[k]: the view eliminated k-th
  bool affordable = false;
};
ViewOrdering view_ordering(const ComponentProblem& problem);

/// The scalar elimination order of a 3n x 3n matrix from a view order,
/// leaving out view `skip` (>= 0: the anchor's rows, removed from the matrix;
/// the indices after it shift down by 3).
std::vector<int> scalar_order(const std::vector<int>& view_order, int skip = -1);

/// The Cholesky factor (Eigen's simplicial LL^T, in a given elimination
/// order) of matrices with one fixed pattern: analyze once, factor many
/// times. Eigen's LL^T was measured as fast as or faster than its LDL^T on
/// the shared graphs (sphere2500: 0.043 s against 0.083 s per factorization),
/// and as fast as CHOLMOD's simplicial and supernodal factorizations with
/// the ATLAS BLAS of this machine; it stops at the first non-positive pivot,
/// which is the certificate's test of positive definiteness.
class PatternFactor {
 public:
  /// `order[k]`: the row/column eliminated k-th (empty: natural order).
  void analyze(const SparseMatrix& a, const std::vector<int>& order);
  /// False if `a` is not positive definite to working precision (a pivot <= 0).
  bool factor(const SparseMatrix& a);
  /// The last factor() succeeded.
  bool ok() const { return ok_; }
  /// a^-1 b for the last factored a.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;

 private:
  SparseMatrix permuted(const SparseMatrix& a) const;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> permutation_;  // indices()[old] = new
  Eigen::SimplicialLLT<SparseMatrix, Eigen::Lower, Eigen::NaturalOrdering<int>> llt_;
  bool ok_ = false;
};

/// The chordal relaxation's linear system, grounded at the anchor
/// (chordal.cpp): G is Q with the anchor's off-diagonal blocks set to zero
/// (kept in the pattern) and its diagonal block d_a I, so that G is positive
/// definite on a connected component, has Q's pattern, and G X^T = B with
/// B = [-Q_fa; d_a I] gives X_anchor = I and the free views' normal
/// equations Q_ff X_f^T = -Q_fa, without copying Q_ff out. The certified
/// solver reuses G's factor as its preconditioner. `factor` is null where the
/// factor is not affordable (the system is then solved by conjugate
/// gradients).
struct GroundedLaplacian {
  SparseMatrix g;
  Eigen::MatrixXd rhs;  ///< B, 3n x 3
  std::shared_ptr<PatternFactor> factor;
  ViewOrdering ordering;
};
GroundedLaplacian ground_laplacian(const ComponentProblem& problem, SparseMatrix&& q);

/// The view the chordal system is grounded at: the one of largest summed
/// kappa (ties: lowest index), not the caller's anchor. The relaxed blocks
/// X_i are not rotations, so grounding at another view is not a change of
/// gauge (X_b^-1 X_i is not the solution grounded at b): grounding at a view
/// chosen from the graph alone keeps the projected answer, and everything
/// started from it, equivariant under the choice of anchor (the driver then
/// moves the anchor to the identity). The best-connected view also gives the
/// best-conditioned grounded system.
int grounding_view(const ComponentProblem& problem);

/// How the chordal relaxation's system was solved: the factor (0
/// iterations, converged), or conjugate gradients (their iterations, and
/// whether they reached the relative residual 1e-12).
struct ChordalSolveInfo {
  int iterations = 0;
  bool converged = true;
};

/// The chordal relaxation's rotations from a grounded system (chordal.cpp).
std::vector<Eigen::Matrix3d> chordal_from_grounded(const ComponentProblem& problem, const GroundedLaplacian& grounded,
                                                   const std::vector<double>& weights, ChordalSolveInfo* info = nullptr);
/// chordal_rotations with kappa, saying how the system was solved.
std::vector<Eigen::Matrix3d> chordal_rotations(const ComponentProblem& problem, ChordalSolveInfo& info);

/// A rotation closest to `m` in the Frobenius norm (core closest_rotation);
/// for a block the relaxation left degenerate (rank < 2, or a tie), the SVD's
/// own choice instead of an exception: a relaxation block carries no promise
/// of being near a rotation.
Eigen::Matrix3d project_to_rotation(const Eigen::Matrix3d& m);

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
