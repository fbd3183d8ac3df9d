// The spectral relaxation of rotation synchronization (Singer, "Angular
// synchronization by eigenvectors and semidefinite programming", ACHA 2011;
// Arie-Nachimson, Kovalsky, Kemelmacher-Shlizerman, Singer, Basri, 3DIMPVT
// 2012; Hartley, Trumpf, Dai, Li, IJCV 2013, sec. 6).
//
// The chordal cost sum kappa_ij ||R_j - R_i R_ij||_F^2 equals a constant minus
// 2 tr(Y W Y^T), with Y = [R_1 ... R_n] (3 x 3n) and W the connection matrix:
// the symmetric 3n x 3n matrix whose block (i, j) is sum kappa_ij R_ij over
// the edges i -> j (and block (j, i) its transpose). Relaxing "every block of
// Y^T is a rotation" to "Y Y^T = n I" leaves an eigenvalue problem: the top-3
// eigenvectors. With D = blockdiag(d_i I), d_i = sum of kappa over the edges
// at i, the noise-free Y^T satisfies W Y^T = D Y^T, so we take Singer's
// normalized form M = D^-1/2 W D^-1/2 (eigenvalues in [-1, 1]; the
// noise-free D^1/2 Y^T is its eigenspace of eigenvalue 1, the top one) and
// read the rotations from x = D^-1/2 v.
//
// The top eigenvalue is exactly threefold on noise-free data (and nearly so
// on noisy data), which a single-vector Krylov method (Lanczos) cannot
// resolve reliably: a Krylov space of one start vector holds one direction of
// a degenerate eigenspace. So the eigensolver is Spectra's block Davidson
// (Spectra::DavidsonSymEigsSolver on Spectra::SparseSymMatProd of M; M's
// diagonal is zero, so its DPR correction is the block residual itself),
// started from the maximum-weight spanning tree's rotations (exact on
// noise-free data, close otherwise) plus three random vectors. Small
// components (3n <= 300) use a dense symmetric eigensolver instead.
//
// Davidson converges at a rate set by the relative gap between the third and
// fourth eigenvalues, which is ~1/n^2 on long cycles and paths (10,000 views:
// 2000 iterations were not enough). Such graphs are sparse, and their sparse
// factorization is cheap: when Davidson has not converged within
// kDavidsonBeforeShiftInvert iterations and the LDL^T factor of
// N + sigma I (N = I - M, the normalized connection Laplacian, PSD; sigma =
// 1e-10 keeps it definite) fits kMaxFactorNonzeros / kMaxFactorFlops, the
// solve switches to block inverse iteration with a Rayleigh-Ritz step
// (subspace iteration on (N + sigma I)^-1, block of 6, from Davidson's Ritz
// vectors; Saad, "Numerical Methods for Large Eigenvalue Problems", ch. 5),
// whose convergence rate per step is (lambda_3 + sigma) / (lambda_7 + sigma)
// in N's eigenvalues. Convergence is always judged by the residual
// ||M v - theta v|| of the unit Ritz vectors against the tolerance.
//
// Projection: each 3x3 block x_i^T is projected onto SO(3). The eigenvectors
// are defined up to V -> V Q, Q in O(3); a Q with det -1 turns every block
// into a reflection, so V is negated when fewer than half of the blocks have
// a positive determinant (Arie-Nachimson et al. 2012, sec. 3).
#include <Spectra/DavidsonSymEigsSolver.h>
#include <Spectra/MatOp/SparseSymMatProd.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "measured_ldlt.h"
#include "problem.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"

namespace rotkit {
namespace graph {
namespace detail {

namespace {

// Components up to this many rows (100 views) are solved densely.
constexpr Eigen::Index kDenseRows = 300;
// Default residual tolerance on the unit eigenvectors, and iteration cap.
constexpr double kDefaultTolerance = 1e-10;
constexpr int kDefaultIterations = 2000;
// Davidson iterations before a sparse graph switches to shift-invert.
constexpr int kDavidsonBeforeShiftInvert = 50;
// Bounds on the LDL^T factor of the shift-invert stage (about 0.5 GB and a
// few seconds at worst); beyond them Davidson continues alone.
constexpr double kMaxFactorNonzeros = 4e7;
constexpr double kMaxFactorFlops = 1e10;
constexpr double kShift = 1e-10;

// The residual norms ||M v_k - theta_k v_k|| of the unit columns of V.
Eigen::VectorXd ritz_residuals(const Eigen::SparseMatrix<double>& M, const Eigen::MatrixXd& V) {
  const Eigen::MatrixXd MV = M * V;
  Eigen::VectorXd out(V.cols());
  for (Eigen::Index k = 0; k < V.cols(); ++k) out[k] = (MV.col(k) - V.col(k).dot(MV.col(k)) * V.col(k)).norm();
  return out;
}

// Orthonormal columns (modified Gram-Schmidt twice); columns that vanish are
// dropped.
Eigen::MatrixXd orthonormal_columns(const Eigen::MatrixXd& a) {
  Eigen::MatrixXd q(a.rows(), 0);
  for (Eigen::Index c = 0; c < a.cols(); ++c) {
    Eigen::VectorXd v = a.col(c);
    const double original = v.norm();
    for (int pass = 0; pass < 2; ++pass) {
      for (Eigen::Index k = 0; k < q.cols(); ++k) v -= q.col(k).dot(v) * q.col(k);
    }
    const double norm = v.norm();
    if (!(norm > 1e-8 * original) || !(norm > 0)) continue;
    q.conservativeResize(Eigen::NoChange, q.cols() + 1);
    q.col(q.cols() - 1) = v / norm;
  }
  return q;
}

}  // namespace

ComponentSolution solve_spectral(const ComponentProblem& problem, const GraphOptions& options) {
  const Eigen::Index n = static_cast<Eigen::Index>(problem.size());
  const Eigen::Index rows = 3 * n;
  ComponentSolution s;

  // The weighted degrees and the normalized connection matrix M.
  Eigen::VectorXd degree = Eigen::VectorXd::Zero(n);
  for (const ComponentEdge& e : problem.edges) {
    degree[e.i] += e.kappa;
    degree[e.j] += e.kappa;
  }
  const Eigen::VectorXd scale = degree.cwiseSqrt().cwiseInverse();
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(18 * problem.edges.size());
  for (const ComponentEdge& e : problem.edges) {
    const double w = e.kappa * scale[e.i] * scale[e.j];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        triplets.emplace_back(3 * e.i + r, 3 * e.j + c, w * e.R_ij(r, c));
        triplets.emplace_back(3 * e.j + c, 3 * e.i + r, w * e.R_ij(r, c));
      }
    }
  }
  Eigen::SparseMatrix<double> M(rows, rows);
  M.setFromTriplets(triplets.begin(), triplets.end());  // parallel edges sum
  triplets = {};

  Eigen::MatrixXd V;  // 3n x 3, the top eigenvectors of M
  if (rows <= kDenseRows) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig{Eigen::MatrixXd(M)};
    if (eig.info() != Eigen::Success) throw Error("spectral: the dense eigensolver failed");
    V = eig.eigenvectors().rightCols(3);  // eigenvalues ascending
    s.iterations = 1;
    s.converged = true;
  } else {
    // Start: the spanning tree's D^1/2 [R_1 ... R_n]^T, plus three random
    // directions so that the first search space is not only the guess.
    const std::vector<Eigen::Matrix3d> tree = spanning_tree_rotations(problem);
    Eigen::MatrixXd start(rows, 6);
    for (Eigen::Index i = 0; i < n; ++i) start.block<3, 3>(3 * i, 0) = tree[i].transpose() / scale[i];
    std::mt19937_64 rng(0x5eed);
    std::normal_distribution<double> normal;
    for (Eigen::Index r = 0; r < rows; ++r)
      for (int c = 3; c < 6; ++c) start(r, c) = normal(rng);
    const Eigen::MatrixXd initial = orthonormal_columns(start);

    const double tolerance = options.tolerance > 0 ? options.tolerance : kDefaultTolerance;
    const int max_iterations = options.max_iterations > 0 ? options.max_iterations : kDefaultIterations;
    Spectra::SparseSymMatProd<double> product(M);
    Spectra::DavidsonSymEigsSolver<Spectra::SparseSymMatProd<double>> solver(product, 3, initial.cols(), 30);
    solver.compute_with_guess(initial, Spectra::SortRule::LargestAlge,
                              std::min(max_iterations, kDavidsonBeforeShiftInvert), tolerance);
    if (solver.info() == Spectra::CompInfo::NumericalIssue) {
      throw Error("spectral: the block Davidson eigensolver hit a numerical issue");
    }
    // Spectra counts from 0: num_iterations() + 1 Rayleigh-Ritz steps ran.
    s.iterations = static_cast<int>(solver.num_iterations()) + 1;
    s.converged = solver.info() == Spectra::CompInfo::Successful;
    V = solver.eigenvectors();
    if (!s.converged && s.iterations < max_iterations) {
      const int budget = max_iterations - s.iterations;
      Eigen::SparseMatrix<double> shifted(rows, rows);
      shifted.setIdentity();
      shifted *= 1.0 + kShift;
      shifted -= M;  // N + sigma I
      MeasuredLDLT ldlt;
      ldlt.analyzePattern(shifted);
      bool factored = false;
      if (ldlt.factor_nonzeros() <= kMaxFactorNonzeros && ldlt.factor_flops() <= kMaxFactorFlops) {
        ldlt.factorize(shifted);
        factored = ldlt.info() == Eigen::Success;
      }
      if (factored) {
        // Block inverse iteration with Rayleigh-Ritz on M (block of 6).
        Eigen::MatrixXd X(rows, 6);
        X.leftCols(3) = V;
        for (Eigen::Index r = 0; r < rows; ++r)
          for (int c = 3; c < 6; ++c) X(r, c) = normal(rng);
        int steps = 0;
        for (; steps < budget && !s.converged; ++steps) {
          const Eigen::MatrixXd Y = ldlt.solve(X);
          const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Y);
          const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(rows, X.cols());
          const Eigen::MatrixXd H = Q.transpose() * (M * Q);
          const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> small(0.5 * (H + H.transpose()));
          X = Q * small.eigenvectors().rowwise().reverse();  // descending eigenvalues of M
          s.converged = ritz_residuals(M, X.leftCols(3)).maxCoeff() < tolerance;
        }
        s.iterations += steps;
        V = X.leftCols(3);
      } else {
        // No cheap factorization: Davidson alone, to the iteration cap.
        solver.compute_with_guess(orthonormal_columns(V), Spectra::SortRule::LargestAlge, budget, tolerance);
        if (solver.info() == Spectra::CompInfo::NumericalIssue) {
          throw Error("spectral: the block Davidson eigensolver hit a numerical issue");
        }
        s.iterations += static_cast<int>(solver.num_iterations()) + 1;
        s.converged = solver.info() == Spectra::CompInfo::Successful;
        V = solver.eigenvectors();
      }
    }
    if (!s.converged) {
      s.warnings.push_back("spectral: the eigensolver stopped after " + std::to_string(s.iterations) +
                           " iterations without reaching the residual tolerance " + std::to_string(tolerance) +
                           " (the answer is its last Ritz vectors, projected)");
    }
  }

  // x = D^-1/2 v; the reflection ambiguity fixed by the majority of block determinants.
  Eigen::Index positive = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (V.block<3, 3>(3 * i, 0).determinant() > 0) ++positive;
  }
  if (2 * positive < n) V = -V;
  s.rotations.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Matrix3d block = V.block<3, 3>(3 * i, 0).transpose() * scale[i];
    s.rotations[static_cast<std::size_t>(i)] = closest_rotation(block);
  }
  s.cost = component_chordal_cost(problem, s.rotations);
  return s;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
