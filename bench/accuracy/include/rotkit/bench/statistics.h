// Error statistics and statistical limits of the accuracy benchmarks.
//
// Every error is the geodesic angle |log(R_true^T R_est)| between an estimate
// and the ground truth, in radians. The limits bound E[|e|^2] for an unbiased
// estimator, with e the right-tangent error (R_est = R_true exp(e)); the
// benchmark compares them with the RMS error sqrt(mean theta^2).
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace rotkit {
namespace bench {

/// RMS, median, 95th percentile and max of a set of angular errors (radians).
struct ErrorStats {
  std::size_t count = 0;
  double rms = 0;
  double mean = 0;
  double median = 0;
  double p95 = 0;
  double max = 0;
};

/// The q-quantile (q in [0, 1]) by linear interpolation between order
/// statistics (numpy's default, "type 7" of Hyndman and Fan 1996):
/// h = (n - 1) q, x[floor h] + (h - floor h) (x[floor h + 1] - x[floor h]).
/// Throws InvalidInput for an empty set or q outside [0, 1].
double quantile(std::vector<double> values, double q);

/// Throws InvalidInput for an empty set or a non-finite error.
ErrorStats summarize_errors(const std::vector<double>& errors_rad);

// ---- limits -----------------------------------------------------------------

/// Averaging N readings R_i = R exp(e_i), e_i ~ N(0, sigma^2 I) (sigma per
/// axis, radians). The Fisher information of the right-tangent parameter is
/// N sigma^-2 I (to first order in sigma), so every unbiased estimator has
/// E|e|^2 >= trace(sigma^2 I / N) = 3 sigma^2 / N: the RMS limit is
///     sqrt(3) sigma / sqrt(N).
/// (Boumal et al. 2014 give the curved-space corrections, O(sigma^4).)
double averaging_gaussian_limit_rad(double sigma_rad, std::size_t n);

/// Degrees of freedom of the heavy-tailed noise model of the benchmark.
inline constexpr double kStudentDof = 3.0;

/// Averaging under multivariate Student-t tangent noise, e = sigma z / sqrt(u / nu),
/// z ~ N(0, I_3), u ~ chi^2_nu (scale matrix sigma^2 I, dimension p = 3).
/// The Fisher information of the location of a multivariate t is
/// (nu + p) / (nu + p + 2) Sigma^-1 per sample (Lange, Little, Taylor,
/// "Robust statistical modeling using the t distribution", JASA 1989), so
///     E|e|^2 >= 3 sigma^2 (nu + 5) / ((nu + 3) N),
/// RMS limit sqrt(3 (nu + 5) / (nu + 3)) sigma / sqrt(N) (= 2 sigma / sqrt(N)
/// for nu = 3). Note the least-squares mean does not reach it: its error is
/// driven by the variance of t, sigma^2 nu / (nu - 2) = 3 sigma^2 per axis.
double averaging_student_limit_rad(double sigma_rad, std::size_t n, double dof = kStudentDof);

/// Cramer-Rao bound of point-set rotation fitting, target_i = R source_i + t
/// + n_i with n_i ~ N(0, s^2 I_3) on each target coordinate (s in data units).
/// Derivation: with R = R0 exp(d) (right perturbation) the residual
/// r_i = y_i - R0 exp(d) x_i - t has dr_i/dd = R0 hat(x_i) at d = 0, dr_i/dt = -I.
/// The Fisher information of (d, t) is s^-2 sum_i J_i^T J_i with J_i = [R0 hat(x_i), -I]:
///     F_dd = s^-2 sum_i hat(x_i)^T hat(x_i) = s^-2 sum_i (|x_i|^2 I - x_i x_i^T),
///     F_dt = -s^-2 sum_i hat(x_i)^T R0^T,   F_tt = s^-2 N I.
/// Eliminating the nuisance t (Schur complement F_dd - F_dt F_tt^-1 F_td)
/// replaces x_i by the centered x_i - mean(x). So
///     Cov(d) >= s^2 H^-1,  H = sum_i (|c_i|^2 I - c_i c_i^T),  c_i = x_i - mean(x)
/// (c_i = x_i without translation), and the RMS limit is sqrt(s^2 trace(H^-1)).
/// A scale factor (Umeyama) does not couple: dr/dc = R0 x_i is orthogonal to
/// the rotation columns (sum x_i^T (x_i x d) = 0), so the bound is the same.
/// For points uniform in [-1, 1]^3, E[H] = (2/3) N I (minus O(1) for
/// centering): limit ~ 3 s / sqrt(2 N). Throws DegenerateInput when H is
/// singular (collinear points).
double point_set_crb_rad(const Eigen::Matrix3Xd& source, double noise_sigma, bool translation);

/// QUEST attitude covariance limit (Shuster and Oh 1981): unit source
/// directions s_i with tangential noise sigma_i (radians) give
///     P = (sum_i sigma_i^-2 (I - s_i s_i^T))^-1,
/// the Cramer-Rao bound of Wahba's problem under the QUEST measurement model;
/// the RMS limit is sqrt(trace P). For N directions uniform on the sphere
/// with one sigma, E[I - s s^T] = (2/3) I: limit ~ 3 sigma / sqrt(2 N).
/// Throws DegenerateInput when the directions are all parallel.
double wahba_quest_limit_rad(const Eigen::Matrix3Xd& source_directions, const std::vector<double>& sigmas_rad);

/// Limits are computed per trial (they depend on the configuration drawn);
/// a cell's limit is the root of the mean of the squared per-trial limits,
/// the bound on the mean squared error over the trials.
double combine_limits_rad(const std::vector<double>& per_trial_limits_rad);

}  // namespace bench
}  // namespace rotkit
