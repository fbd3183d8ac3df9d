// Wahba's problem: q-method, QUEST, SVD, FLAE (target = R source).
#include "rotkit/estimate/wahba.h"

#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "fit_detail.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {

namespace {

constexpr const char* kParallel = "fewer than 2 non-parallel directions: the rotation is not unique";

detail::Moments wahba_moments(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                              const FitOptions& options, const char* method) {
  detail::check_inputs(source, target, options.weights, method);
  return detail::accumulate_directions(source, target, options.weights);
}

FitResult finish(const detail::Moments& m, const FitOptions& options, FitResult result) {
  detail::direction_statistics(m, options, &result);
  return result;
}

// The characteristic polynomial of Davenport's K (Shuster and Oh 1981,
// Eqs. 70-72, in Hamilton form): f(l) = l^4 - (a + b) l^2 - c l + (a b + c sigma - d),
// a = sigma^2 - kappa, b = sigma^2 + z^T z, c = Delta + z^T S z, d = z^T S^2 z,
// S = B + B^T, sigma = tr B, kappa = tr adj S, Delta = det S.
struct QuestPolynomial {
  double sigma, a, b, c, d;
  Eigen::Matrix3d s;
  Eigen::Vector3d z;
  explicit QuestPolynomial(const Eigen::Matrix3d& bm) {
    s = bm + bm.transpose();
    sigma = bm.trace();
    z = Eigen::Vector3d(bm(2, 1) - bm(1, 2), bm(0, 2) - bm(2, 0), bm(1, 0) - bm(0, 1));
    const double kappa = s(1, 1) * s(2, 2) - s(1, 2) * s(2, 1) + s(0, 0) * s(2, 2) - s(0, 2) * s(2, 0) +
                         s(0, 0) * s(1, 1) - s(0, 1) * s(1, 0);
    const Eigen::Vector3d sz = s * z;
    a = sigma * sigma - kappa;
    b = sigma * sigma + z.squaredNorm();
    c = s.determinant() + z.dot(sz);
    d = sz.squaredNorm();
  }
  double value(double l) const {
    const double l2 = l * l;
    return (l2 - (a + b)) * l2 - c * l + (a * b + c * sigma - d);
  }
  double derivative(double l) const { return 4.0 * l * l * l - 2.0 * (a + b) * l - c; }
};

// Largest root of the characteristic polynomial by Newton from an upper
// bound (f is convex and increasing right of its largest root, so the
// iterates fall monotonically onto it), bisection whenever a step leaves
// [lower, upper] or fails to decrease.
double newton_largest_root(const QuestPolynomial& p, double upper, int max_iterations, int* iterations,
                           bool* converged) {
  double lower = 0.0;  // tr K = 0, so lambda_max >= 0
  double l = upper;
  *converged = false;
  for (int it = 1; it <= max_iterations; ++it) {
    *iterations = it;
    const double f = p.value(l), df = p.derivative(l);
    double next = df > 0.0 ? l - f / df : 0.5 * (lower + l);
    if (!(next < l)) {
      // No decrease: f(l) <= 0 to rounding, l is the root (noise-free data
      // has lambda_max == upper exactly).
      *converged = true;
      break;
    }
    if (next < lower) next = 0.5 * (lower + l);  // safeguard: stay in the bracket
    const double step = l - next;
    l = next;
    if (step <= 4.0 * 2.2e-16 * upper) {
      *converged = true;
      break;
    }
  }
  return l;
}

// The QUEST quaternion for a given lambda in the adjugate form (Shuster and
// Oh Eqs. 66-69): q ~ (gamma, x), gamma = det(rho I - S), x = adj(rho I - S) z,
// rho = lambda + sigma. Returns the unnormalized (gamma, x).
Eigen::Vector4d quest_vector(const QuestPolynomial& p, double lambda) {
  const double rho = lambda + p.sigma;
  const Eigen::Matrix3d m = rho * Eigen::Matrix3d::Identity() - p.s;
  Eigen::Matrix3d adj;
  adj << m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1), m(0, 2) * m(2, 1) - m(0, 1) * m(2, 2),
      m(0, 1) * m(1, 2) - m(0, 2) * m(1, 1), m(1, 2) * m(2, 0) - m(1, 0) * m(2, 2),
      m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0), m(0, 2) * m(1, 0) - m(0, 0) * m(1, 2),
      m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0), m(0, 1) * m(2, 0) - m(0, 0) * m(2, 1),
      m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
  const double gamma = m.row(0).dot(adj.col(0));  // det(m)
  const Eigen::Vector3d x = adj * p.z;
  return Eigen::Vector4d(gamma, x(0), x(1), x(2));
}

// Largest real root of the depressed cubic y^3 + P y + Q = 0 (Cardano, or
// the trigonometric form when all three roots are real).
double largest_cubic_root(double pc, double qc) {
  const double disc = qc * qc / 4.0 + pc * pc * pc / 27.0;
  if (pc < 0.0 && disc <= 0.0) {
    const double r = 2.0 * std::sqrt(-pc / 3.0);
    double arg = 3.0 * qc / (pc * r);  // = (3Q / 2P) sqrt(-3/P)
    arg = std::max(-1.0, std::min(1.0, arg));
    return r * std::cos(std::acos(arg) / 3.0);
  }
  const double sq = std::sqrt(std::max(disc, 0.0));
  return std::cbrt(-qc / 2.0 + sq) + std::cbrt(-qc / 2.0 - sq);
}

// Largest root of x^4 + p x^2 + q x + r = 0 with four real roots, by
// Ferrari: the resolvent cubic m^3 + p m^2 + (p^2/4 - r) m - q^2/8 = 0 has a
// root m >= 0 with which the quartic splits into two quadratics
//   x^2 -/+ sqrt(2m) x + (p/2 + m +/- q / (2 sqrt(2m))).
double largest_quartic_root(double p, double q, double r) {
  // Resolvent in depressed form: m = y - p/3.
  const double a2 = p, a1 = p * p / 4.0 - r, a0 = -q * q / 8.0;
  const double pc = a1 - a2 * a2 / 3.0;
  const double qc = 2.0 * a2 * a2 * a2 / 27.0 - a2 * a1 / 3.0 + a0;
  const double m = std::max(largest_cubic_root(pc, qc) - a2 / 3.0, 0.0);
  const double s = std::sqrt(2.0 * m);
  const double shift = s > 0.0 ? q / s : 0.0;
  const double d_plus = -2.0 * m - 2.0 * p - 2.0 * shift;
  const double d_minus = -2.0 * m - 2.0 * p + 2.0 * shift;
  const double x_plus = 0.5 * (s + std::sqrt(std::max(d_plus, 0.0)));
  const double x_minus = 0.5 * (-s + std::sqrt(std::max(d_minus, 0.0)));
  return std::max(x_plus, x_minus);
}

// Cofactor C_ij of a 4x4 matrix: (-1)^(i+j) det(minor without row i, column j).
double cofactor(const Eigen::Matrix4d& a, int i, int j) {
  int rows[3], cols[3];
  for (int k = 0, n = 0; k < 4; ++k) if (k != i) rows[n++] = k;
  for (int k = 0, n = 0; k < 4; ++k) if (k != j) cols[n++] = k;
  Eigen::Matrix3d minor;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) minor(r, c) = a(rows[r], cols[c]);
  return ((i + j) % 2 ? -1.0 : 1.0) * minor.determinant();
}

}  // namespace

FitResult davenport_q_method(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                             const FitOptions& options) {
  const detail::Moments m = wahba_moments(source, target, options, "q-method");
  FitResult result;
  result.method = "q-method";
  detail::set_conditioning(detail::fast_singular_values(m.cross), m.cross.determinant(), options, kParallel,
                           &result);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(detail::davenport_matrix(m.cross));
  const Eigen::Vector4d q = eig.eigenvectors().col(3);
  detail::set_rotation(Eigen::Quaterniond(q(0), q(1), q(2), q(3)), &result);
  return finish(m, options, result);
}

FitResult quest(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const QuestOptions& options) {
  const detail::Moments m = wahba_moments(source, target, options, "quest");
  FitResult result;
  result.method = "quest";
  detail::set_conditioning(detail::fast_singular_values(m.cross), m.cross.determinant(), options, kParallel,
                           &result);
  const QuestPolynomial poly(m.cross);
  // lambda_max <= sum of weights (unit vectors): the Newton start.
  const double lambda =
      newton_largest_root(poly, m.weight_sum, options.max_newton_iterations, &result.iterations, &result.converged);
  // Sequential rotations (Shuster and Oh Sec. V; Cheng and Shuster): gamma
  // vanishes with the scalar part of q (rotation angle pi), where (gamma, x)
  // is lost to rounding. Turning the sources by pi about axis k makes q_k the
  // scalar part; gamma_k = det(rho_k I - S_k) is c q_k^2 with one c for all
  // four frames (it is a diagonal cofactor of lambda I - K), so the frame with
  // the largest |gamma_k| is the best conditioned. B_k = B R_k, R_k = R_k^T.
  int best_frame = -1;
  double best_gamma = -1.0;
  for (int k = -1; k < 3; ++k) {
    Eigen::Vector3d flip = Eigen::Vector3d::Ones();
    if (k >= 0) {
      flip = -flip;
      flip(k) = 1.0;
    }
    const Eigen::Matrix3d b_k = m.cross * flip.asDiagonal();
    const Eigen::Matrix3d s_k = b_k + b_k.transpose();
    const double gamma = std::abs(((lambda + b_k.trace()) * Eigen::Matrix3d::Identity() - s_k).determinant());
    if (gamma > best_gamma) {
      best_gamma = gamma;
      best_frame = k;
    }
  }
  Eigen::Vector4d q;
  if (best_frame < 0) {
    q = quest_vector(poly, lambda);
  } else {
    Eigen::Vector3d flip = -Eigen::Vector3d::Ones();
    flip(best_frame) = 1.0;
    const Eigen::Vector4d q_rotated = quest_vector(QuestPolynomial(m.cross * flip.asDiagonal()), lambda);
    // target = R' (R_k s), so R = R' R_k and q = q' * (0, e_k).
    Eigen::Quaterniond e_k(0.0, 0.0, 0.0, 0.0);
    e_k.coeffs()(best_frame) = 1.0;  // Eigen stores x, y, z, w
    const Eigen::Quaterniond composed =
        Eigen::Quaterniond(q_rotated(0), q_rotated(1), q_rotated(2), q_rotated(3)).normalized() * e_k;
    q = Eigen::Vector4d(composed.w(), composed.x(), composed.y(), composed.z());
  }
  detail::set_rotation(Eigen::Quaterniond(q(0), q(1), q(2), q(3)), &result);
  return finish(m, options, result);
}

FitResult wahba_svd(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const FitOptions& options) {
  const detail::Moments m = wahba_moments(source, target, options, "svd");
  FitResult result;
  result.method = "svd";
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU(), v = svd.matrixV();
  const double d = u.determinant() * v.determinant() < 0.0 ? -1.0 : 1.0;
  detail::set_conditioning(svd.singularValues(), d, options, kParallel, &result);
  // Markley 1988, Eq. (13): A = U diag(1, 1, det U det V) V^T.
  detail::set_rotation(Eigen::Matrix3d(u * Eigen::Vector3d(1.0, 1.0, d).asDiagonal() * v.transpose()), &result);
  return finish(m, options, result);
}

FitResult flae(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const FitOptions& options) {
  const detail::Moments m = wahba_moments(source, target, options, "flae");
  FitResult result;
  result.method = "flae";
  const double det_b = m.cross.determinant();
  detail::set_conditioning(detail::fast_singular_values(m.cross), det_b, options, kParallel, &result);
  const Eigen::Matrix4d k = detail::davenport_matrix(m.cross);
  // Wu et al. Eqs. (22)-(24): tau1 = -2 ||B||_F^2, tau2 = -8 det B, tau3 = det K
  // (rotkit's B is the transpose of their H-matrix sum; the invariants agree).
  const double tau1 = -2.0 * m.cross.squaredNorm(), tau2 = -8.0 * det_b, tau3 = k.determinant();
  double lambda = largest_quartic_root(tau1, tau2, tau3);
  // One Newton polish: the analytic root carries the cancellation of the
  // resolvent; a step on the quartic restores full precision for a simple root.
  for (int it = 0; it < 2; ++it) {
    const double l2 = lambda * lambda;
    const double f = (l2 + tau1) * l2 + tau2 * lambda + tau3;
    const double df = 4.0 * l2 * lambda + 2.0 * tau1 * lambda + tau2;
    if (df > 0.0) lambda -= f / df;
  }
  result.iterations = 2;
  // Null vector of K - lambda I: every column of its adjugate is q q_j times
  // a constant; take the column j of the largest diagonal cofactor (largest
  // |q_j|). Wu et al. reach the same vector by Gauss-Jordan elimination.
  const Eigen::Matrix4d n = k - lambda * Eigen::Matrix4d::Identity();
  int best = 0;
  double best_value = -1.0;
  for (int j = 0; j < 4; ++j) {
    const double c = std::abs(cofactor(n, j, j));
    if (c > best_value) {
      best_value = c;
      best = j;
    }
  }
  Eigen::Vector4d q;
  for (int i = 0; i < 4; ++i) q(i) = cofactor(n, i, best);
  detail::set_rotation(Eigen::Quaterniond(q(0), q(1), q(2), q(3)), &result);
  return finish(m, options, result);
}

Eigen::Matrix3d attitude_covariance(const Eigen::Matrix3Xd& source_directions, const std::vector<double>& sigmas_rad) {
  if (static_cast<Eigen::Index>(sigmas_rad.size()) != source_directions.cols()) {
    throw InvalidInput("attitude_covariance: " + std::to_string(sigmas_rad.size()) + " sigmas for " +
                       std::to_string(source_directions.cols()) + " directions");
  }
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < source_directions.cols(); ++i) {
    const double sigma = sigmas_rad[static_cast<std::size_t>(i)];
    const double n = source_directions.col(i).norm();
    if (!(std::isfinite(sigma) && sigma > 0.0)) {
      throw InvalidInput("attitude_covariance: sigma " + std::to_string(i) + " must be finite and > 0");
    }
    if (!(std::isfinite(n) && n > 0.0)) {
      throw InvalidInput("attitude_covariance: direction " + std::to_string(i) + " is zero or not finite");
    }
    const Eigen::Vector3d s = source_directions.col(i) / n;
    h += (Eigen::Matrix3d::Identity() - s * s.transpose()) / (sigma * sigma);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(h, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues()(0) > 1e-12 * eig.eigenvalues()(2))) throw DegenerateInput(kParallel);
  return h.inverse();
}

}  // namespace estimate
}  // namespace rotkit
