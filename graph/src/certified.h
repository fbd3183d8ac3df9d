// Internal to rotkit::graph: the pieces of the certified chordal L2 solver
// (certified.cpp), exposed for the tests (a local solve from a chosen start
// and the certificate of an arbitrary point, without the staircase).
//
// Problem (SE-Sync restricted to rotations, Rosen, Carlone, Bandeira, Leonard,
// IJRR 2019, Problem 7 with the translations eliminated; Shonan averaging,
// Dellaert et al. ECCV 2020): min over R in SO(3)^n of
//     sum_e kappa_e ||R_j - R_i R_ij||_F^2 = tr(Y Q Y^T),  Y = [R_1 ... R_n],
// Q the connection Laplacian (laplacian.h). Its rank-p Burer-Monteiro
// relaxation optimizes over Y = [Y_1 ... Y_n] in St(3, p)^n (p x 3n, Y_i^T Y_i
// = I_3), the Riemannian staircase raises p until a second-order critical
// point is certified: with Lambda = SymBlockDiag(Q Y^T Y), i.e. Lambda_i =
// sym(Y_i^T (Y Q)_i), and S = Q - Lambda, Y is globally optimal for the
// semidefinite relaxation iff S is positive semidefinite (SE-Sync Thm. 7).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "laplacian.h"
#include "problem.h"

namespace rotkit {
namespace graph {
namespace detail {

struct LocalSolveOptions {
  /// Riemannian trust-region (outer) iterations.
  int max_iterations = 300;
  /// Stop when ||grad f(Y)||_F <= gradient_tolerance (0: the solver's default,
  /// 1e-9 * d_max * sqrt(n), d_max the largest weighted degree: about where
  /// rounding in Y Q leaves the gradient).
  double gradient_tolerance = 0;
};

struct LocalSolveResult {
  Eigen::MatrixXd y;  ///< p x 3n
  double cost = 0;    ///< tr(Y Q Y^T)
  double gradient_norm = 0;
  int iterations = 0;
  bool converged = false;
};

struct Certificate {
  /// lambda_min(S) >= -eta.
  bool certified = false;
  double lambda_min = 0;
  /// Its eigenvector (3n), the escape direction of the staircase.
  Eigen::VectorXd eigenvector;
  /// ||S||_2 (estimated by Lanczos to 1e-4 relative, or exact for small n).
  double s_norm = 0;
  /// 1e-6 (1 + ||S||_2).
  double eta = 0;
  /// A lower bound on the optimum of the SDP relaxation (hence of the
  /// problem): tr(Lambda) - 3n max(0, -lambda_min) = f(Y) - 3n max(0, -lambda_min),
  /// by weak duality with the dual-feasible Lambda - max(0, -lambda_min) I.
  double lower_bound = 0;
  /// The eigensolver converged.
  bool eigensolver_converged = true;
};

/// One component's problem in matrix form, with the factorizations reused
/// across ranks: Q, and as the preconditioner the Cholesky factor of G, Q
/// grounded at the anchor (laplacian.h), that the chordal initialization
/// computed anyway (SE-Sync preconditions with a Cholesky factor of Q +
/// sigma I; grounding the anchor instead also removes Q's null space, the
/// gauge, and saves a factorization), or where that factor is not
/// affordable, the block Jacobi inverse.
class RotationSynchronization {
 public:
  explicit RotationSynchronization(const ComponentProblem& problem);

  int views() const { return n_; }
  const SparseMatrix& laplacian() const { return q_; }
  double cost(const Eigen::MatrixXd& y) const;

  /// Riemannian trust region with truncated (Steihaug-Toint) preconditioned
  /// conjugate gradients (Absil, Baker, Gallivan 2007; as SE-Sync) on
  /// St(3, p)^n from `y` (p x 3n, blocks with orthonormal columns).
  LocalSolveResult optimize(Eigen::MatrixXd y, const LocalSolveOptions& options) const;

  /// The certificate of `y`: S = Q - SymBlockDiag(Q Y^T Y) and its minimum
  /// eigenvalue. Sparse path: S + eta I is positive definite iff its LDL^T
  /// has positive pivots (certified), and lambda_min comes from Lanczos on
  /// (S + gamma I)^-1 (shift and invert: a handful of iterations) with
  /// gamma = eta, or the first gamma in eta 4^k that makes S + gamma I
  /// positive definite. Dense graphs: Lanczos on S for lambda_max, then on
  /// lambda_max I - S (SE-Sync's way). Small n: a dense eigensolver.
  Certificate certify(const Eigen::MatrixXd& y) const;

  /// Rounding (SE-Sync Alg. 2): the best rank-3 approximation of Y (its
  /// top-3 left singular vectors, from the p x p matrix Y Y^T), the sign of
  /// the rows flipped if most blocks then have det < 0, each block projected
  /// onto SO(3). Returns 3 x 3n.
  static Eigen::MatrixXd round(const Eigen::MatrixXd& y);

  /// The chordal relaxation's rotations (the staircase's start), from the
  /// factor computed in the constructor.
  std::vector<Eigen::Matrix3d> chordal_start(const ComponentProblem& problem) const;

  /// The staircase's escape from a saddle at rank p (SE-Sync sec. 4.2):
  /// Y+ = [Y; 0] moved along [0; v^T] by the largest step alpha (halved from
  /// sqrt(n)) whose retraction lowers the cost; false if none does.
  bool escape(const Eigen::MatrixXd& y, const Eigen::VectorXd& v, Eigen::MatrixXd& escaped) const;

 private:
  Eigen::MatrixXd precondition(const Eigen::MatrixXd& y, const Eigen::MatrixXd& r) const;

  int n_ = 0;
  SparseMatrix q_;
  GroundedLaplacian grounded_;
  double max_degree_ = 0;
  Eigen::VectorXd degree_;  // Q_ii / I_3, for the Jacobi preconditioner
};

std::vector<Eigen::Matrix3d> blocks_of(const Eigen::MatrixXd& y3);

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
