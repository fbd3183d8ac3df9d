// Wahba's problem: q-method, QUEST, SVD, FLAE (target = R source).
#include "rotkit/estimate/wahba.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "fit_detail.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {

namespace {

constexpr const char* kParallel = "fewer than 2 non-parallel directions: the rotation is not unique";

// Below this conditioning QUEST and FLAE take the q-method's eigenvector.
// Their lambda_max is a root of the characteristic quartic, whose evaluation
// in the power basis carries rounding ~eps lambda^4 against a slope
// f'(lambda_max) = prod_j (lambda_max - lambda_j) ~ gap (2 lambda)^2: the root
// is off by ~eps lambda^2 / gap and the eigenvector by that over the gap,
// eps / conditioning^2 rad (measured: 2e-5 rad at conditioning 5e-7, two
// pairs weighted 1e6 : 1), where a backward-stable eigensolver is off by
// eps / conditioning. Above 1e-2 the quartic's error is below ~1e-11 rad.
constexpr double kEigenFallbackConditioning = 1e-2;

Eigen::Vector4d davenport_eigenvector(const Eigen::Matrix3d& b) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(detail::davenport_matrix(b));
  return eig.eigenvectors().col(3);
}

// The singular values of B and sign(det B), for the degeneracy test.
struct Spectrum {
  Eigen::Vector3d singular_values;
  double determinant;
};

Spectrum fast_spectrum(const Eigen::Matrix3d& b) {
  Spectrum s;
  s.singular_values = detail::fast_singular_values(b, &s.determinant);
  return s;
}

// The one step sequence of the four Wahba solvers (as point_fit is for the
// point fits): check the inputs and weights, form B of the normalized
// directions, test B's spectrum for degeneracy (DegenerateInput) and record
// the conditioning, let the solver set the rotation (and iterations), then
// the statistics (rmse, Shuster's covariance). Only `spectrum` (B's singular
// values: closed form, or the solver's own SVD) and `solve` differ. (QUEST
// takes the same steps in another order: see quest().)
template <typename SpectrumStep, typename SolveStep>
FitResult wahba_fit(PointsView source, PointsView target, const FitOptions& options,
                    const char* method, SpectrumStep spectrum, SolveStep solve) {
  detail::check_inputs(source, target, options.weights, method);
  detail::check_fit_options(options, method);
  const detail::Moments m = detail::accumulate_directions(source, target, options.weights);
  FitResult result;
  result.method = method;
  const Spectrum b_spectrum = spectrum(m.cross);
  const detail::Geometry geometry{&source, &target, true, false, &options.weights};
  detail::set_conditioning(b_spectrum.singular_values, b_spectrum.determinant, m, options, kParallel, &result,
                           &geometry);
  solve(m, &result);
  detail::direction_statistics(source, target, m, options, &result);
  return result;
}

void set_quaternion_wxyz(const Eigen::Vector4d& q, FitResult* result) { detail::set_rotation_from_vector(q, result); }

// The characteristic polynomial of Davenport's K (Shuster and Oh 1981,
// Eqs. 70-72, in Hamilton form): f(l) = l^4 - (a + b) l^2 - c l + (a b + c sigma - d),
// a = sigma^2 - kappa, b = sigma^2 + z^T z, c = Delta + z^T S z, d = z^T S^2 z,
// S = B + B^T, sigma = tr B, kappa = tr adj S, Delta = det S.
struct QuestPolynomial {
  double sigma, a, b, c, d, e;  // e = a b + c sigma - d, the constant term
  explicit QuestPolynomial(const Eigen::Matrix3d& bm) {
    const Eigen::Matrix3d s = bm + bm.transpose();
    sigma = bm.trace();
    const Eigen::Vector3d z(bm(2, 1) - bm(1, 2), bm(0, 2) - bm(2, 0), bm(1, 0) - bm(0, 1));
    const double kappa = s(1, 1) * s(2, 2) - s(1, 2) * s(2, 1) + s(0, 0) * s(2, 2) - s(0, 2) * s(2, 0) +
                         s(0, 0) * s(1, 1) - s(0, 1) * s(1, 0);
    const Eigen::Vector3d sz = s * z;
    a = sigma * sigma - kappa;
    b = sigma * sigma + z.squaredNorm();
    c = s.determinant() + z.dot(sz);
    d = sz.squaredNorm();
    e = a * b + c * sigma - d;
  }
};

// The largest root lambda_1 of the characteristic polynomial f by Halley's
// method from an upper bound, falling back to bisection whenever a step
// leaves [lower, upper] or fails to decrease.
//
// Why Halley and when to stop: write f(l) = prod_j (l - lambda_j), e = l - lambda_1
// > 0, g = lambda_1 - lambda_2 (the eigen-gap of K, 2 (s2 + d s3): Markley 1988),
// a = sum_{j>1} 1 / (l - lambda_j) <= 3 / g, b = sum_{j>1} 1 / (l - lambda_j)^2 <= 3 / g^2.
// With f'/f = 1/e + a and f''/f = (1/e + a)^2 - (1/e^2 + b), Halley's iterate
// l - 2 f f' / (2 f'^2 - f f'') has the error
//     e' = e^3 (a^2 + b) / (2 + 2 a e + (a^2 + b) e^2),   0 <= e' <= 6 e^3 / g^2
// (so it falls monotonically onto lambda_1, cubically), and Newton's step
// delta = f / f' satisfies 1/delta = 1/e + a, so e <= 2 delta once 6 delta <= g.
// Hence 6 f <= g f' and 48 f^3 <= tol g^2 f'^3 prove e' <= tol before the next
// evaluation: on ordinary data (W - lambda_1 ~ W sigma^2) one step suffices
// where Newton needs three (two, and one more to see the step vanish).
// The stop test needs g (B's spectrum), the step does not: HalleyRoot keeps
// a step's facts so that the test can be decided after the step (QUEST takes
// its first step before the spectrum is known; see quest()).
struct HalleyRoot {
  double l = 0.0, lower = 0.0;  // the iterate; tr K = 0, so lambda_max >= 0
  double tol = 0.0;             // on lambda: 2 eps upper
  int iterations = 0;
  // The last step: f and f' where it started, a Halley step inside the
  // bracket (the error bound holds), its length, or no decrease at all.
  double f = 0.0, df = 0.0, step = 0.0;
  bool clean = false, stalled = false;

  explicit HalleyRoot(double upper)
      : l(upper), tol(2.0 * std::numeric_limits<double>::epsilon() * upper) {}

  void take_step(const QuestPolynomial& p) {
    ++iterations;
    const double l2 = l * l;
    f = (l2 - (p.a + p.b)) * l2 - p.c * l + p.e;
    df = (4.0 * l2 - 2.0 * (p.a + p.b)) * l - p.c;
    const double ddf = 12.0 * l2 - 2.0 * (p.a + p.b);
    const double den = 2.0 * df * df - f * ddf;
    const bool halley = df > 0.0 && den > 0.0;
    double next = halley ? l - 2.0 * f * df / den : 0.5 * (lower + l);
    // No decrease: f(l) <= 0 to rounding, l is the root (noise-free data has
    // lambda_max == upper exactly).
    stalled = !(next < l);
    if (stalled) return;
    const bool bracketed = next >= lower;
    if (!bracketed) next = 0.5 * (lower + l);  // safeguard: stay in the bracket
    clean = halley && bracketed;
    step = l - next;
    l = next;
  }

  // `gap_lower`: a lower bound on g (0 if none).
  bool done(double gap_lower) const {
    return stalled || step <= 2.0 * tol ||
           (clean && 6.0 * f <= gap_lower * df && 48.0 * f * f * f <= gap_lower * gap_lower * tol * df * df * df);
  }
};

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

// The adjugate of a 4x4 matrix from its twelve 2x2 minors (Laplace
// expansion by complementary minors, rows {0,1} against rows {2,3}): every
// cofactor is a 3x3 determinant expanded along one row, ~70 products in all,
// no division, so that a singular matrix (the point here) is no special case.
Eigen::Matrix4d adjugate4(const Eigen::Matrix4d& a) {
  const double s0 = a(0, 0) * a(1, 1) - a(1, 0) * a(0, 1), s1 = a(0, 0) * a(1, 2) - a(1, 0) * a(0, 2);
  const double s2 = a(0, 0) * a(1, 3) - a(1, 0) * a(0, 3), s3 = a(0, 1) * a(1, 2) - a(1, 1) * a(0, 2);
  const double s4 = a(0, 1) * a(1, 3) - a(1, 1) * a(0, 3), s5 = a(0, 2) * a(1, 3) - a(1, 2) * a(0, 3);
  const double c5 = a(2, 2) * a(3, 3) - a(3, 2) * a(2, 3), c4 = a(2, 1) * a(3, 3) - a(3, 1) * a(2, 3);
  const double c3 = a(2, 1) * a(3, 2) - a(3, 1) * a(2, 2), c2 = a(2, 0) * a(3, 3) - a(3, 0) * a(2, 3);
  const double c1 = a(2, 0) * a(3, 2) - a(3, 0) * a(2, 2), c0 = a(2, 0) * a(3, 1) - a(3, 0) * a(2, 1);
  Eigen::Matrix4d b;
  b(0, 0) = a(1, 1) * c5 - a(1, 2) * c4 + a(1, 3) * c3;
  b(0, 1) = -a(0, 1) * c5 + a(0, 2) * c4 - a(0, 3) * c3;
  b(0, 2) = a(3, 1) * s5 - a(3, 2) * s4 + a(3, 3) * s3;
  b(0, 3) = -a(2, 1) * s5 + a(2, 2) * s4 - a(2, 3) * s3;
  b(1, 0) = -a(1, 0) * c5 + a(1, 2) * c2 - a(1, 3) * c1;
  b(1, 1) = a(0, 0) * c5 - a(0, 2) * c2 + a(0, 3) * c1;
  b(1, 2) = -a(3, 0) * s5 + a(3, 2) * s2 - a(3, 3) * s1;
  b(1, 3) = a(2, 0) * s5 - a(2, 2) * s2 + a(2, 3) * s1;
  b(2, 0) = a(1, 0) * c4 - a(1, 1) * c2 + a(1, 3) * c0;
  b(2, 1) = -a(0, 0) * c4 + a(0, 1) * c2 - a(0, 3) * c0;
  b(2, 2) = a(3, 0) * s4 - a(3, 1) * s2 + a(3, 3) * s0;
  b(2, 3) = -a(2, 0) * s4 + a(2, 1) * s2 - a(2, 3) * s0;
  b(3, 0) = -a(1, 0) * c3 + a(1, 1) * c1 - a(1, 2) * c0;
  b(3, 1) = a(0, 0) * c3 - a(0, 1) * c1 + a(0, 2) * c0;
  b(3, 2) = -a(3, 0) * s3 + a(3, 1) * s1 - a(3, 2) * s0;
  b(3, 3) = a(2, 0) * s3 - a(2, 1) * s1 + a(2, 2) * s0;
  return b;
}

// q from the adjugate of K - lambda I at a simple eigenvalue lambda: the
// adjugate is c q q^T, so each column j is c q_j q. The column with the
// largest diagonal entry (largest |q_j|) keeps the most digits.
Eigen::Vector4d null_vector_from_adjugate(const Eigen::Matrix4d& k, double lambda) {
  const Eigen::Matrix4d adj = adjugate4(k - lambda * Eigen::Matrix4d::Identity());
  int best = 0;
  for (int j = 1; j < 4; ++j) {
    if (std::abs(adj(j, j)) > std::abs(adj(best, best))) best = j;
  }
  return adj.col(best);
}

}  // namespace

FitResult davenport_q_method(PointsView source, PointsView target,
                             const FitOptions& options) {
  return wahba_fit(source, target, options, "q-method", fast_spectrum, [](const detail::Moments& m, FitResult* r) {
    set_quaternion_wxyz(davenport_eigenvector(m.cross), r);
  });
}

FitResult quest(PointsView source, PointsView target, const QuestOptions& options) {
  if (options.max_newton_iterations < 1) throw InvalidInput("quest: max_newton_iterations must be >= 1");
  // wahba_fit's steps in another order: the degeneracy test and the choice
  // of the fallback (set_conditioning, which waits for the spectrum's chain
  // of acos, cos and five square roots and divisions) after QUEST's own
  // chain (polynomial, first Halley step, adjugate), which depends on B
  // alone; the first step's stop test waits for the spectrum too. On
  // ordinary data every test passes and nothing is redone; the two chains
  // then overlap in the out-of-order window instead of running one after the
  // other (measured at N = 10: 207 -> 194 ns with the spectrum anywhere
  // before the adjugate and set_conditioning after it; 224 ns with the
  // spectrum after the statistics).
  detail::check_inputs(source, target, options.weights, "quest");
  detail::check_fit_options(options, "quest");
  const detail::Moments m = detail::accumulate_directions(source, target, options.weights);
  FitResult result;
  result.method = "quest";
  const QuestPolynomial poly(m.cross);
  const Eigen::Matrix4d k = detail::davenport_matrix(m.cross);
  // lambda_max <= sum of weights (unit vectors): the start.
  HalleyRoot root(m.weight_sum);
  const Spectrum sp = fast_spectrum(m.cross);
  root.take_step(poly);
  // Sequential rotations (Shuster and Oh Sec. V; Cheng and Shuster): the
  // adjugate form q ~ (gamma, x), gamma = det(rho I - S), x = adj(rho I - S) z,
  // rho = lambda + tr B, loses q to rounding as gamma -> 0 (the scalar part of
  // q vanishes at rotation angle pi). Shuster's remedy solves again with the
  // sources turned by pi about axis k, which makes q_k the scalar part. Those
  // four (gamma_k, x_k) are, up to sign and order, the four columns of
  // adj(lambda I - K) = c q q^T (the cofactors of lambda I - K, Eqs. 66-69),
  // and gamma_k = c q_k^2 is its diagonal: taking the frame with the largest
  // |gamma_k| is taking the column of the largest diagonal cofactor, and that
  // column is q itself, with no rotation back.
  Eigen::Vector4d q = null_vector_from_adjugate(k, root.l);
  const detail::Geometry geometry{&source, &target, true, false, &options.weights};
  detail::set_conditioning(sp.singular_values, sp.determinant, m, options, kParallel, &result, &geometry);
  if (result.conditioning < kEigenFallbackConditioning) {
    // Ill-conditioned (small eigen-gap against lambda_max): the q-method.
    q = davenport_eigenvector(m.cross);
    result.iterations = 0;
    result.converged = true;
  } else {
    // K's gap is 2 (s2 + d s3) in the units of m; half of it bounds it from
    // below whatever the rounding of the closed-form singular values.
    const Eigen::Vector3d& sv = sp.singular_values;
    const double gap_lower = std::max(sv(1) + (sp.determinant < 0.0 ? -sv(2) : sv(2)), 0.0);
    bool converged = root.done(gap_lower);
    if (!converged) {
      while (root.iterations < options.max_newton_iterations) {
        root.take_step(poly);
        if ((converged = root.done(gap_lower))) break;
      }
      q = null_vector_from_adjugate(k, root.l);
    }
    result.iterations = root.iterations;
    result.converged = converged;
  }
  set_quaternion_wxyz(q, &result);
  detail::direction_statistics(source, target, m, options, &result);
  return result;
}

FitResult wahba_svd(PointsView source, PointsView target, const FitOptions& options) {
  // The SVD gives both the spectrum and the rotation: computed once.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd;
  double d = 1.0;
  const auto spectrum = [&](const Eigen::Matrix3d& b) {
    svd.compute(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    d = svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0 ? -1.0 : 1.0;
    return Spectrum{svd.singularValues(), d};
  };
  return wahba_fit(source, target, options, "svd", spectrum, [&](const detail::Moments&, FitResult* r) {
    // Markley 1988, Eq. (13): A = U diag(1, 1, det U det V) V^T.
    detail::set_rotation(
        Eigen::Matrix3d(svd.matrixU() * Eigen::Vector3d(1.0, 1.0, d).asDiagonal() * svd.matrixV().transpose()), r);
  });
}

FitResult flae(PointsView source, PointsView target, const FitOptions& options) {
  return wahba_fit(source, target, options, "flae", fast_spectrum, [](const detail::Moments& m, FitResult* r) {
    if (r->conditioning < kEigenFallbackConditioning) {
      // As QUEST: the analytic quartic root squares the conditioning.
      set_quaternion_wxyz(davenport_eigenvector(m.cross), r);
      return;
    }
    const Eigen::Matrix4d k = detail::davenport_matrix(m.cross);
    // Wu et al. Eqs. (22)-(24): tau1 = -2 ||B||_F^2, tau2 = -8 det B, tau3 = det K
    // (rotkit's B is the transpose of their H-matrix sum; the invariants agree).
    const double tau1 = -2.0 * m.cross.squaredNorm(), tau2 = -8.0 * m.cross.determinant(), tau3 = k.determinant();
    double lambda = largest_quartic_root(tau1, tau2, tau3);
    // One Newton polish: the analytic root carries the cancellation of the
    // resolvent; a step on the quartic restores full precision for a simple root.
    for (int it = 0; it < 2; ++it) {
      const double l2 = lambda * lambda;
      const double f = (l2 + tau1) * l2 + tau2 * lambda + tau3;
      const double df = 4.0 * l2 * lambda + 2.0 * tau1 * lambda + tau2;
      if (df > 0.0) lambda -= f / df;
    }
    r->iterations = 2;
    // Null vector of K - lambda I: every column of its adjugate is q q_j times
    // a constant; take the column j of the largest diagonal cofactor (largest
    // |q_j|). Wu et al. reach the same vector by Gauss-Jordan elimination.
    set_quaternion_wxyz(null_vector_from_adjugate(k, lambda), r);
  });
}

Eigen::Matrix3d attitude_covariance(PointsView source_directions, const std::vector<double>& sigmas_rad) {
  if (static_cast<Eigen::Index>(sigmas_rad.size()) != source_directions.cols()) {
    throw InvalidInput("attitude_covariance: " + std::to_string(sigmas_rad.size()) + " sigmas for " +
                       std::to_string(source_directions.cols()) + " directions");
  }
  // P = (sum sigma_i^-2 (I - s s^T))^-1 = sigma_min^2 (sum (sigma_min / sigma_i)^2 (I - s s^T))^-1:
  // the ratios <= 1 keep the sum finite for sigmas anywhere in double's range.
  double sigma_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < sigmas_rad.size(); ++i) {
    const double sigma = sigmas_rad[i];
    if (!(std::isfinite(sigma) && sigma > 0.0)) {
      throw InvalidInput("attitude_covariance: sigma " + std::to_string(i) + " must be finite and > 0");
    }
    sigma_min = std::min(sigma_min, sigma);
  }
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < source_directions.cols(); ++i) {
    const double ratio = sigma_min / sigmas_rad[static_cast<std::size_t>(i)];
    const double n = detail::scale_free_norm(source_directions.col(i).data());
    if (!(std::isfinite(n) && n > 0.0)) {
      throw InvalidInput("attitude_covariance: direction " + std::to_string(i) + " is zero or not finite");
    }
    const double largest = source_directions.col(i).cwiseAbs().maxCoeff();
    const Eigen::Vector3d s = (source_directions.col(i) / largest) / (n / largest);
    h += ratio * ratio * (Eigen::Matrix3d::Identity() - s * s.transpose());
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(h, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues()(0) > 1e-12 * eig.eigenvalues()(2))) throw DegenerateInput(kParallel);
  Eigen::Matrix3d p = h.inverse() * sigma_min;
  return p * sigma_min;
}

}  // namespace estimate
}  // namespace rotkit
