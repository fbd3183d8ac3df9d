// Shared pieces of the averaging implementations (not installed).
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "rotkit/average/mean.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace average {
namespace detail {

/// Below this residual angle a sample coincides with the estimate: Weiszfeld
/// leaves it out of the step (its 1/theta weight would be infinite).
inline constexpr double kCoincidentRad = 1e-14;
/// Relative eigengap below which the chordal / quaternion-eigen mean is taken
/// as not unique (a gap at rounding level means a circle of equal optima).
inline constexpr double kMinRelativeEigengap = 1e-9;

/// Validated input: normalized samples, explicit weights and their sums.
struct Prepared {
  Samples samples;
  Weights weights;
  double weight_sum = 0;
  double weight_sq_sum = 0;
  double effective_count() const { return weight_sum * weight_sum / weight_sq_sum; }
};

/// Checks and normalizes; throws InvalidInput("METHOD: what") for no samples,
/// a non-finite or zero quaternion, a weight count mismatch, a negative or
/// non-finite weight, or all weights zero.
Prepared prepare(const Samples& samples, const Weights& weights, const char* method);

/// Residual e = log(m^-1 q) in m's right tangent space (sign of q irrelevant).
inline Eigen::Vector3d residual(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond& q) {
  return so3::log_quat(Eigen::Quaterniond(m_conj * q));
}

/// Fills rotation (canonical), count, weights, residuals_rad, rms/median/max
/// (over positive weights), scatter_covariance and the L2 mean_covariance
/// scatter / (n_eff - 1).
void fill_statistics(const Prepared& in, const Eigen::Quaterniond& mean, MeanResult* out);

/// Upper bound on the radius of the smallest geodesic ball holding the samples
/// with positive weight and include[i]: the farthest distance from `start`,
/// improved when that is >= pi/2 by Badoiu-Clarkson steps toward the farthest
/// sample (each candidate's true radius is measured, so the bound is sound).
double enclosing_radius(const Prepared& in, const Eigen::Quaterniond& start, const std::vector<bool>& include);

/// Sets enclosing_radius_rad and within_uniqueness_ball; when outside the
/// ball also clears `unique` and writes the reason.
void apply_ball(double radius, UniquenessDiagnosis* u, bool ball_decides_uniqueness);

/// Dominant eigenvector of K (Eigen order x, y, z, w) as a canonical quaternion
/// and the relative eigengap (lambda_1 - lambda_2) / weight_sum.
Eigen::Quaterniond dominant_eigenvector(const Eigen::Matrix4d& k, double weight_sum, double* relative_gap);

/// Robust loss weights: omega(r) = rho'(r) / r and omega'(r) / r.
struct LossWeight {
  RobustLoss loss;
  double c;
  double omega(double r) const {
    const double c2 = c * c, r2 = r * r;
    switch (loss) {
      case RobustLoss::huber: return r <= c ? 1.0 : c / r;
      case RobustLoss::cauchy: return 1.0 / (1.0 + r2 / c2);
      case RobustLoss::geman_mcclure: {
        const double d = c2 + r2;
        return c2 * c2 / (d * d);
      }
      case RobustLoss::truncated_least_squares: return r <= c ? 1.0 : 0.0;
    }
    return 1.0;
  }
  double omega_prime_over_r(double r) const {
    const double c2 = c * c, r2 = r * r;
    switch (loss) {
      case RobustLoss::huber: return r <= c ? 0.0 : -c / (r2 * r);
      case RobustLoss::cauchy: {
        const double w = omega(r);
        return -2.0 / c2 * w * w;
      }
      case RobustLoss::geman_mcclure: {
        const double d = c2 + r2;
        return -4.0 * c2 * c2 / (d * d * d);
      }
      case RobustLoss::truncated_least_squares: return 0.0;
    }
    return 0.0;
  }
};

/// Sandwich covariance of an M-estimator with influence psi_i = omega_i e_i:
/// A^-1 B A^-T * n_eff / (n_eff - 1), A = sum w_i d psi_i / d e_i,
/// B = sum w_i^2 psi_i psi_i^T, normalized by sum w (Huber 1967). Samples with
/// theta_i < kCoincidentRad are skipped for the L1 median (psi undefined there).
/// `omega(r)` and `omega_prime_over_r(r)` give the loss; NaN when singular.
template <typename Omega, typename OmegaPrime>
Eigen::Matrix3d sandwich_covariance(const Prepared& in, const Eigen::Quaterniond& mean, Omega omega,
                                    OmegaPrime omega_prime_over_r, bool skip_coincident) {
  const Eigen::Quaterniond m_conj = mean.conjugate();
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero(), b = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < in.samples.size(); ++i) {
    const double w = in.weights[i];
    if (w == 0) continue;
    const Eigen::Vector3d e = residual(m_conj, in.samples[i]);
    const double r = e.norm();
    if (skip_coincident && r < kCoincidentRad) continue;
    const double om = omega(r);
    a += w * (om * Eigen::Matrix3d::Identity() + omega_prime_over_r(r) * e * e.transpose());
    const Eigen::Vector3d psi = om * e;
    b += (w * w) * psi * psi.transpose();
  }
  const double n_eff = in.effective_count();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(n_eff > 1)) return Eigen::Matrix3d::Constant(nan);
  Eigen::FullPivLU<Eigen::Matrix3d> lu(a);
  if (!lu.isInvertible()) return Eigen::Matrix3d::Constant(nan);
  const Eigen::Matrix3d a_inv = lu.inverse();
  return a_inv * b * a_inv.transpose() * (n_eff / (n_eff - 1.0));
}

/// robust_mean / robust_mean_ceres: statistics, sandwich covariance, outlier
/// flags and the ball of the inliers at the final rotation.
void finish_robust(const Prepared& in, const Eigen::Quaterniond& mean, const RobustMeanOptions& options,
                   MeanResult* out);

/// Checks the robust options (scale finite and > 0).
void check_robust_options(const RobustMeanOptions& options, const char* method);

}  // namespace detail
}  // namespace average
}  // namespace rotkit
