// Certified chordal L2 rotation averaging: the Riemannian staircase and the
// certificate of SE-Sync (Rosen, Carlone, Bandeira, Leonard, "SE-Sync: A
// certifiably correct algorithm for synchronization over the special
// Euclidean group", IJRR 2019), restricted to rotations (as Shonan averaging,
// Dellaert et al., ECCV 2020). The math is in certified.h.
//
// What is reported (ComponentSolution):
//   cost             sum kappa ||R_j - R_i R_ij||_F^2 of the rounded answer R
//                    (= tr(R Q R^T), no factor 1/2: the same numbers as
//                    SE-Sync's published optimal values);
//   lambda_min       the minimum eigenvalue of S(R) = Q - SymBlockDiag(Q R^T R)
//                    at the answer itself (after the staircase, the rounded
//                    answer is refined at rank 3 and certified there); if that
//                    fails but the staircase's higher-rank point certified,
//                    the latter's lambda_min;
//   certified        lambda_min(S(R)) >= -eta, eta = 1e-6 (1 + ||S||_2), at the
//                    answer R itself;
//   suboptimality_bound
//                    f(R) - lower_bound, where lower_bound = f(Y) - 3n max(0,
//                    -lambda_min(S(Y))) for the certified point Y (weak
//                    duality: Lambda(Y) - mu I is dual feasible when mu >=
//                    -lambda_min, and its dual value is tr(Lambda(Y)) - 3n mu =
//                    f(Y) - 3n mu). So f(R) - f* <= bound always (up to the
//                    eigensolver's accuracy); for a certified R it is 3n
//                    max(0, -lambda_min) <= 3n eta, and 0 when lambda_min >= 0;
//   staircase_rank   the largest rank p the staircase reached;
//   iterations       trust-region iterations summed over the ranks;
//   converged        every local solve reached its gradient tolerance.
// GraphOptions: max_iterations limits the trust-region iterations of each
// local solve (default 300); tolerance is the absolute Riemannian gradient
// norm at which a local solve has converged (default 1e-9 d_max sqrt(n),
// d_max the largest weighted degree: about the rounding floor of Y Q; the
// costs then agree with SE-Sync's published optima to better than 1e-10
// relative on the shared graphs).
//
// Start rank: 3, from the chordal relaxation. Starting at p = 5 (SE-Sync's
// default) from the same point would follow the same path (the gradient's
// extra rows are zero while Y's are) at 5/3 the cost per iteration; on every
// shared graph the staircase certifies at rank 3.
#include "certified.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Spectra/SymEigsSolver.h>

#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"

namespace rotkit {
namespace graph {
namespace detail {

namespace {

double inner(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return a.cwiseProduct(b).sum(); }

// Lambda_i = sym(Y_i^T (Y Q)_i), stored as 3 x 3n.
Eigen::MatrixXd lambda_blocks(const Eigen::MatrixXd& y, const Eigen::MatrixXd& yq) {
  const Eigen::Index n = y.cols() / 3;
  Eigen::MatrixXd lambda(3, 3 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Matrix3d m = y.middleCols(3 * i, 3).transpose() * yq.middleCols(3 * i, 3);
    lambda.middleCols(3 * i, 3) = 0.5 * (m + m.transpose());
  }
  return lambda;
}

// The orthogonal projection onto the tangent space of St(3, p)^n at Y:
// Z_i - Y_i sym(Y_i^T Z_i).
void project_tangent(const Eigen::MatrixXd& y, Eigen::MatrixXd& z) {
  const Eigen::Index n = y.cols() / 3;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto yi = y.middleCols(3 * i, 3);
    const Eigen::Matrix3d m = yi.transpose() * z.middleCols(3 * i, 3);
    z.middleCols(3 * i, 3) -= yi * (0.5 * (m + m.transpose()));
  }
}

// Z_i -= W_i Lambda_i.
void subtract_block_product(const Eigen::MatrixXd& w, const Eigen::MatrixXd& lambda, Eigen::MatrixXd& z) {
  const Eigen::Index n = w.cols() / 3;
  for (Eigen::Index i = 0; i < n; ++i) {
    z.middleCols(3 * i, 3) -= w.middleCols(3 * i, 3) * lambda.middleCols(3 * i, 3);
  }
}

// The polar retraction, block by block: (Y_i + E_i)((Y_i + E_i)^T (Y_i + E_i))^-1/2.
Eigen::MatrixXd retract(const Eigen::MatrixXd& y, const Eigen::MatrixXd& step) {
  Eigen::MatrixXd moved = y + step;
  const Eigen::Index n = y.cols() / 3;
  for (Eigen::Index i = 0; i < n; ++i) {
    auto block = moved.middleCols(3 * i, 3);
    const Eigen::Matrix3d gram = block.transpose() * block;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(gram);
    const Eigen::Vector3d inv_sqrt = eig.eigenvalues().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    block = block * (eig.eigenvectors() * inv_sqrt.asDiagonal() * eig.eigenvectors().transpose());
  }
  return moved;
}

// y = op(x) for Spectra. The operator is type-erased (std::function) so that
// Spectra's solver is instantiated once for every operator of this file: its
// templates are most of this file's compile time, and one call per Lanczos
// step costs nothing next to the sparse product or solve it wraps.
using ApplyOperator = std::function<void(const Eigen::Map<const Eigen::VectorXd>&, Eigen::Map<Eigen::VectorXd>&)>;
struct LinearOperator {
  using Scalar = double;
  Eigen::Index size;
  ApplyOperator apply;
  Eigen::Index rows() const { return size; }
  Eigen::Index cols() const { return size; }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, size);
    Eigen::Map<Eigen::VectorXd> y(y_out, size);
    apply(x, y);
  }
};

struct Eigenpair {
  double value = 0;
  Eigen::VectorXd vector;
  bool converged = false;
};

// The algebraically largest eigenpair of a symmetric operator, by Spectra's
// implicitly restarted Lanczos.
Eigenpair largest_eigenpair(Eigen::Index size, ApplyOperator apply, double tolerance, int max_restarts) {
  LinearOperator op{size, std::move(apply)};
  const Eigen::Index ncv = std::min<Eigen::Index>(size, 24);
  Spectra::SymEigsSolver<LinearOperator> eigs(op, 1, ncv);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestAlge, max_restarts, tolerance);
  Eigenpair pair;
  if (eigs.info() == Spectra::CompInfo::Successful) {
    pair.value = eigs.eigenvalues()(0);
    pair.vector = eigs.eigenvectors().col(0);
    pair.converged = true;
  }
  return pair;
}

constexpr double kCertificateRelativeTolerance = 1e-6;
// Views up to which the certificate uses a dense symmetric eigensolver.
constexpr int kDenseCertificateViews = 40;

}  // namespace

std::vector<Eigen::Matrix3d> blocks_of(const Eigen::MatrixXd& y3) {
  std::vector<Eigen::Matrix3d> blocks(y3.cols() / 3);
  for (std::size_t i = 0; i < blocks.size(); ++i) blocks[i] = y3.middleCols(3 * i, 3);
  return blocks;
}

RotationSynchronization::RotationSynchronization(const ComponentProblem& problem)
    : n_(static_cast<int>(problem.size())),
      q_(connection_laplacian(problem)),
      grounded_(ground_laplacian(problem, SparseMatrix(q_))) {
  degree_.resize(n_);
  for (int i = 0; i < n_; ++i) degree_[i] = q_.coeff(3 * i, 3 * i);
  max_degree_ = n_ > 0 ? degree_.maxCoeff() : 0.0;
}

std::vector<Eigen::Matrix3d> RotationSynchronization::chordal_start(const ComponentProblem& problem) const {
  return chordal_from_grounded(problem, grounded_, {});
}

double RotationSynchronization::cost(const Eigen::MatrixXd& y) const {
  return inner(y * q_, y);
}

Eigen::MatrixXd RotationSynchronization::precondition(const Eigen::MatrixXd& y, const Eigen::MatrixXd& r) const {
  // An approximate inverse of the Hessian 2 P_Y((.) (Q - Lambda)): (1/2) (Q +
  // sigma I)^-1 applied to the rows, then projected onto the tangent space
  // (symmetric positive definite there, as the trust region needs).
  Eigen::MatrixXd z(r.rows(), r.cols());
  if (grounded_.factor) {
    // G^-1 (Q grounded at the anchor, laplacian.h) on the rows.
    z = 0.5 * grounded_.factor->solve(r.transpose()).transpose();
  } else {
    for (int i = 0; i < n_; ++i) z.middleCols(3 * i, 3) = r.middleCols(3 * i, 3) / (2.0 * std::max(degree_[i], 1e-300));
  }
  project_tangent(y, z);
  return z;
}

LocalSolveResult RotationSynchronization::optimize(Eigen::MatrixXd y, const LocalSolveOptions& options) const {
  LocalSolveResult result;
  const double gradient_tolerance = options.gradient_tolerance > 0
                                        ? options.gradient_tolerance
                                        : 1e-9 * std::max(max_degree_, 1e-300) * std::sqrt(static_cast<double>(n_));
  Eigen::MatrixXd yq = y * q_;
  double f = inner(yq, y);
  Eigen::MatrixXd lambda = lambda_blocks(y, yq);
  // grad f = 2 P_Y(Y Q) = 2 (Y Q - Y Lambda) block by block.
  auto gradient_at = [&](const Eigen::MatrixXd& at, const Eigen::MatrixXd& at_q, const Eigen::MatrixXd& at_lambda) {
    Eigen::MatrixXd g = at_q;
    subtract_block_product(at, at_lambda, g);
    return Eigen::MatrixXd(2.0 * g);
  };
  Eigen::MatrixXd grad = gradient_at(y, yq, lambda);
  double grad_norm = grad.norm();
  // Trust region in the preconditioner's norm ||e||_{P^-1}, in which a
  // Newton step from near the optimum has length about sqrt(2 (f - f*)).
  double radius = std::max(std::sqrt(2.0 * std::max(f, 0.0)), 1e-8);
  const double max_radius = 1e6 * radius;
  const int max_inner = std::max(50, std::min(3 * static_cast<int>(y.size()), 2000));
  int iteration = 0;
  int rejected_in_a_row = 0;
  while (grad_norm > gradient_tolerance && iteration < options.max_iterations) {
    ++iteration;
    // Hess f(Y)[E] = P_Y(2 (E Q - E Lambda)).
    auto hessian = [&](const Eigen::MatrixXd& e) {
      Eigen::MatrixXd h = e * q_;
      subtract_block_product(e, lambda, h);
      h *= 2.0;
      project_tangent(y, h);
      return h;
    };
    // Steihaug-Toint truncated CG on the model <g, e> + 1/2 <e, H e>, the
    // trust region measured in the P^-1 norm (Conn, Gould, Toint 2000,
    // Alg. 7.5.1; Absil et al. 2007).
    Eigen::MatrixXd eta = Eigen::MatrixXd::Zero(y.rows(), y.cols());
    Eigen::MatrixXd h_eta = eta;
    Eigen::MatrixXd r = grad;
    Eigen::MatrixXd z = precondition(y, r);
    double z_r = inner(z, r);
    Eigen::MatrixXd delta = -z;
    double e_pe = 0, e_pd = 0, d_pd = z_r;
    const double r0 = r.norm();
    const double inner_tolerance = r0 * std::min(r0, 0.1);  // superlinear: theta = 1, kappa = 0.1
    for (int j = 0; j < max_inner; ++j) {
      const Eigen::MatrixXd h_delta = hessian(delta);
      const double d_hd = inner(delta, h_delta);
      const double alpha = z_r / d_hd;
      const double e_pe_new = e_pe + 2.0 * alpha * e_pd + alpha * alpha * d_pd;
      if (!(d_hd > 0) || e_pe_new >= radius * radius) {
        const double tau = (-e_pd + std::sqrt(e_pd * e_pd + d_pd * (radius * radius - e_pe))) / d_pd;
        eta += tau * delta;
        h_eta += tau * h_delta;
        break;
      }
      eta += alpha * delta;
      h_eta += alpha * h_delta;
      e_pe = e_pe_new;
      r += alpha * h_delta;
      if (r.norm() <= inner_tolerance) break;
      z = precondition(y, r);
      const double z_r_old = z_r;
      z_r = inner(z, r);
      const double beta = z_r / z_r_old;
      delta = -z + beta * delta;
      e_pd = beta * (e_pd + alpha * d_pd);
      d_pd = z_r + beta * beta * d_pd;
    }
    const Eigen::MatrixXd candidate = retract(y, eta);
    const Eigen::MatrixXd candidate_q = candidate * q_;
    const double f_candidate = inner(candidate_q, candidate);
    const double model_decrease = -(inner(grad, eta) + 0.5 * inner(eta, h_eta));
    // Manopt's regularization of rho against cancellation near the optimum.
    const double guard = 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(f));
    const double rho = (f - f_candidate + guard) / (model_decrease + guard);
    const double step_norm = std::sqrt(std::max(e_pe, 0.0));
    if (rho < 0.25) {
      radius *= 0.25;
    } else if (rho > 0.75 && inner(eta, precondition(y, eta)) >= 0 && step_norm >= 0.99 * radius) {
      radius = std::min(2.0 * radius, max_radius);
    }
    if (rho > 0.1 && model_decrease > 0) {
      y = candidate;
      yq = candidate_q;
      f = f_candidate;
      lambda = lambda_blocks(y, yq);
      grad = gradient_at(y, yq, lambda);
      grad_norm = grad.norm();
      rejected_in_a_row = 0;
    } else if (++rejected_in_a_row > 40) {
      break;  // the radius is 4^-40 of where it was: no progress is possible
    }
  }
  result.y = std::move(y);
  result.cost = f;
  result.gradient_norm = grad_norm;
  result.iterations = iteration;
  result.converged = grad_norm <= gradient_tolerance;
  return result;
}

Certificate RotationSynchronization::certify(const Eigen::MatrixXd& y) const {
  Certificate c;
  const Eigen::MatrixXd yq = y * q_;
  const double f = inner(yq, y);
  const Eigen::MatrixXd lambda = lambda_blocks(y, yq);
  SparseMatrix s = q_;
  for (int i = 0; i < n_; ++i) {
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) s.coeffRef(3 * i + a, 3 * i + b) -= lambda(a, 3 * i + b);
  }
  const Eigen::Index size = s.rows();

  if (n_ <= kDenseCertificateViews) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig{Eigen::MatrixXd(s)};
    c.lambda_min = eig.eigenvalues()(0);
    c.eigenvector = eig.eigenvectors().col(0);
    c.s_norm = eig.eigenvalues().cwiseAbs().maxCoeff();
  } else {
    // ||S||_2 by the power method (the Rayleigh quotient after 40 steps from
    // a fixed start: a slight underestimate, a few percent at most on the
    // clustered tops of Laplacian spectra; it only scales the tolerance eta).
    Eigen::VectorXd x = Eigen::VectorXd::Ones(size);
    for (Eigen::Index k = 0; k < size; ++k) x[k] += 0.5 * std::sin(1.0 + 0.37 * static_cast<double>(k));
    x.normalize();
    double rayleigh = 0;
    for (int step = 0; step < 40; ++step) {
      Eigen::VectorXd sx = s * x;
      rayleigh = x.dot(sx);
      const double norm = sx.norm();
      if (!(norm > 0)) break;
      x = sx / norm;
      c.s_norm = std::max(c.s_norm, norm);
    }
    c.s_norm = std::max(c.s_norm, std::abs(rayleigh));
    c.eta = kCertificateRelativeTolerance * (1.0 + c.s_norm);
    bool found = false;
    if (grounded_.ordering.affordable) {
      PatternFactor factor;
      factor.analyze(s, scalar_order(grounded_.ordering.order));
      SparseMatrix shifted = s;
      // gamma = eta, then 4^k eta until S + gamma I is positive definite
      // (at most ||S|| + eta: then it is, by definition of the norm).
      double gamma = c.eta;
      const double gamma_limit = 4.0 * (c.s_norm + c.eta) + 2.0 * max_degree_;
      double applied = 0;
      for (int attempt = 0; attempt < 60 && gamma <= 4.0 * gamma_limit; ++attempt, gamma *= 4.0) {
        for (Eigen::Index k = 0; k < size; ++k) shifted.coeffRef(k, k) += gamma - applied;
        applied = gamma;
        if (factor.factor(shifted)) {
          // Shift and invert: the largest eigenvalue of (S + gamma I)^-1 is
          // 1 / (lambda_min + gamma).
          auto apply_inverse = [&](const Eigen::Map<const Eigen::VectorXd>& x, Eigen::Map<Eigen::VectorXd>& out) {
            out = factor.solve(Eigen::MatrixXd(x));
          };
          const Eigenpair inv = largest_eigenpair(size, apply_inverse, 1e-8, 200);
          if (inv.converged && inv.value > 0) {
            c.lambda_min = 1.0 / inv.value - gamma;
            c.eigenvector = inv.vector;
            found = true;
          }
          break;
        }
      }
    }
    if (!found) {
      // SE-Sync's way: lambda_max I - S has lambda_max - lambda_min on top.
      const double shift = c.s_norm * 1.01 + c.eta;
      auto apply_shifted = [&](const Eigen::Map<const Eigen::VectorXd>& x, Eigen::Map<Eigen::VectorXd>& out) {
        out = shift * x - s * x;
      };
      const Eigenpair bottom = largest_eigenpair(size, apply_shifted, 1e-10, 500);
      c.eigensolver_converged = c.eigensolver_converged && bottom.converged;
      c.lambda_min = bottom.converged ? shift - bottom.value : -std::numeric_limits<double>::infinity();
      c.eigenvector = bottom.converged ? bottom.vector : Eigen::VectorXd::Zero(size);
    }
  }
  c.eta = kCertificateRelativeTolerance * (1.0 + c.s_norm);
  c.certified = c.eigensolver_converged && c.lambda_min >= -c.eta;
  c.lower_bound = f - 3.0 * n_ * std::max(0.0, -c.lambda_min);
  return c;
}

Eigen::MatrixXd RotationSynchronization::round(const Eigen::MatrixXd& y) {
  const Eigen::Index n = y.cols() / 3;
  Eigen::MatrixXd r(3, 3 * n);
  if (y.rows() == 3) {
    r = y;
  } else {
    // Y = U Sigma V^T: the top-3 rows of Sigma V^T are U_3^T Y, U_3 the top-3
    // eigenvectors of the p x p matrix Y Y^T.
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Eigen::MatrixXd(y * y.transpose()));
    r = eig.eigenvectors().rightCols(3).transpose() * y;
  }
  Eigen::Index negative = 0;
  for (Eigen::Index i = 0; i < n; ++i) negative += r.middleCols(3 * i, 3).determinant() < 0;
  if (2 * negative > n) r.row(2) *= -1.0;  // diag(1, 1, -1) R: the other orientation
  for (Eigen::Index i = 0; i < n; ++i) {
    r.middleCols(3 * i, 3) = project_to_rotation(Eigen::Matrix3d(r.middleCols(3 * i, 3)));
  }
  return r;
}

bool RotationSynchronization::escape(const Eigen::MatrixXd& y, const Eigen::VectorXd& v,
                                     Eigen::MatrixXd& escaped) const {
  const Eigen::Index p = y.rows();
  Eigen::MatrixXd lifted = Eigen::MatrixXd::Zero(p + 1, y.cols());
  lifted.topRows(p) = y;
  // [0; v^T] is tangent at [Y; 0] (Y_i^T 0 + 0^T v_i^T = 0), and the second
  // order change of the cost along it is alpha^2 v^T S v < 0.
  Eigen::MatrixXd direction = Eigen::MatrixXd::Zero(p + 1, y.cols());
  direction.row(p) = v.transpose() / std::max(v.norm(), 1e-300);
  const double f = inner(y * q_, y);
  double alpha = std::sqrt(static_cast<double>(n_));
  for (int k = 0; k < 60; ++k, alpha *= 0.5) {
    Eigen::MatrixXd candidate = retract(lifted, alpha * direction);
    if (inner(candidate * q_, candidate) < f) {
      escaped = std::move(candidate);
      return true;
    }
  }
  return false;
}

ComponentSolution solve_certified(const ComponentProblem& problem, const GraphOptions& options) {
  ComponentSolution s;
  s.certificate_computed = true;
  const int n = static_cast<int>(problem.size());
  const RotationSynchronization sync(problem);
  LocalSolveOptions local;
  if (options.max_iterations > 0) local.max_iterations = options.max_iterations;
  if (options.tolerance > 0) local.gradient_tolerance = options.tolerance;

  // Rank 3 from the chordal relaxation (Martinec-Pajdla), as SE-Sync.
  const std::vector<Eigen::Matrix3d> start = sync.chordal_start(problem);
  Eigen::MatrixXd y(3, 3 * n);
  for (int i = 0; i < n; ++i) y.middleCols(3 * i, 3) = start[i];

  constexpr int kMaxRank = 10;
  Certificate certificate;
  bool converged = true;
  int iterations = 0;
  int rank = 3;
  for (;;) {
    LocalSolveResult solved = sync.optimize(std::move(y), local);
    iterations += solved.iterations;
    converged = converged && solved.converged;
    y = std::move(solved.y);
    certificate = sync.certify(y);
    if (options.progress && problem.edges.size() > 100000) {
      options.progress("certified: rank " + std::to_string(rank) + ", cost " + format_number(solved.cost) +
                       ", lambda_min " + format_number(certificate.lambda_min) +
                       (certificate.certified ? ", certified" : ", not certified"));
    }
    if (certificate.certified) break;
    if (!solved.converged) {
      // Not a critical point: S Y^T != 0, and the eigenvector is no escape
      // direction. Report what was reached, with its (valid) bound.
      s.warnings.push_back("certified: the rank-" + std::to_string(rank) +
                           " trust-region solve stopped at its iteration limit before the gradient tolerance");
      break;
    }
    if (rank >= kMaxRank) {
      s.warnings.push_back("certified: the staircase stopped at its maximum rank " + std::to_string(kMaxRank));
      break;
    }
    Eigen::MatrixXd escaped;
    if (!sync.escape(y, certificate.eigenvector, escaped)) {
      s.warnings.push_back("certified: no descent along the certificate's eigenvector at rank " + std::to_string(rank) +
                           " (lambda_min " + format_number(certificate.lambda_min) + "); the staircase stopped");
      break;
    }
    y = std::move(escaped);
    ++rank;
  }
  s.staircase_rank = rank;

  Eigen::MatrixXd answer = RotationSynchronization::round(y);
  // The certificate reported: the answer's own (rank 3), or, if the staircase
  // went higher and the rounded answer does not certify at rank 3, the
  // higher-rank point's, whose lower bound still bounds the answer's gap.
  Certificate reported = certificate;
  bool answer_certified = certificate.certified;
  if (rank > 3) {
    LocalSolveResult refined = sync.optimize(answer, local);
    iterations += refined.iterations;
    answer = refined.y;
    const Certificate own = sync.certify(answer);
    if (own.certified) {
      reported = own;
    } else {
      answer_certified = false;
      s.warnings.push_back("certified: the rounded answer could not be certified at rank 3 (the relaxation at rank " +
                           std::to_string(rank) + " was " + (certificate.certified ? "" : "not ") +
                           "certified); suboptimality_bound includes the rounding gap");
    }
  }
  s.rotations = blocks_of(answer);
  for (Eigen::Matrix3d& r : s.rotations) r = project_to_rotation(r);
  s.cost = component_chordal_cost(problem, s.rotations);
  s.iterations = iterations;
  s.converged = converged;
  s.lambda_min = reported.lambda_min;
  s.certificate_tolerance = reported.eta;
  s.certified = answer_certified;
  s.suboptimality_bound = std::max(0.0, s.cost - reported.lower_bound);
  if (!s.certified) {
    s.warnings.push_back("certified: not certified (lambda_min " + format_number(s.lambda_min) + ", tolerance -" +
                         format_number(reported.eta) + ")");
  }
  return s;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
