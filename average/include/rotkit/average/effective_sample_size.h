// Standard errors of a mean that account for correlated readings.
//
// MeanResult::mean_covariance assumes independent samples: Var(mean) =
// Sigma / n. Readings taken in a row (an optical tracker at 286 Hz on a still
// IMU, a trajectory's poses) are positively correlated, and then the variance
// of their mean is Sigma tau / n with the integrated autocorrelation time
//   tau = 1 + 2 sum_{k>=1} rho(k),
// i.e. the mean is worth an effective sample size n_eff = n / tau samples.
//
// Here tau is estimated from the mean's residuals e_i = log(R_mean^T R_i)
// (rad, the right tangent space of the mean), in input order, one series per
// tangent axis (x, y, z of that space), by Geyer's initial monotone sequence
// estimator (C. J. Geyer, "Practical Markov chain Monte Carlo", Statistical
// Science 7(4), 1992, section 3.3):
//   gamma(k) = 1/n sum_{i<n-k} (x_i - xbar)(x_{i+k} - xbar)  (the first 32
//              lags directly, O(32 n); when the sequence has not stopped by
//              then, all lags by FFT, O(n log n); never the O(n^2) sum)
//   Gamma_m  = gamma(2m) + gamma(2m+1), summed while positive (the initial
//              positive sequence) and forced non-increasing (monotone);
//   sigma^2  = -gamma(0) + 2 sum_m Gamma_m = gamma(0) tau.
// The sum stops where the pairs stop being positive, so noise at long lags is
// never summed (the truncation Geyer justifies: Gamma_m of a reversible chain
// is positive, decreasing and convex). tau is kept >= 1/n (n_eff <= n^2).
//
// Per axis, not on the residual vectors: the axes of a tracker's noise have
// different correlation times (a slow drift about one axis), and a scalar
// ESS of |e| would mix them. The correlated covariance of the mean is
//   C_corr = S C S,  S = diag(sqrt(tau_x), sqrt(tau_y), sqrt(tau_z)),
// the independent one (C, the method's own, or the scatter / n) with each
// axis scaled by its inflation; cross-axis correlation is kept as it was.
// The summary n_eff is the smallest of the three (the most pessimistic axis).
//
// Weights: the weighted mean of e is the plain mean of x_i = w_i e_i / wbar
// (wbar = mean weight), so the series analysed is x; equal weights give e.
//
// Batch means (a cross-check, O(n)): B = floor(sqrt(n)) consecutive batches
// of size b = floor(n / B) (the remainder at the end is left out); the
// variance of the mean is Var(batch means) / B. It is consistent when b grows
// faster than tau (Flegal & Jones 2010, with b = sqrt(n)); with fewer than 4
// batches (n < 16) it is NaN.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/average/mean.h"

namespace rotkit {
namespace average {

/// Geyer's initial monotone sequence estimate for one scalar series.
struct SeriesAutocorrelation {
  std::size_t count = 0;
  double variance = 0;  ///< gamma(0), divisor n
  /// Integrated autocorrelation time tau = sigma^2 / gamma(0) (1 for white
  /// noise, (1 + phi) / (1 - phi) for AR(1) with coefficient phi).
  double autocorrelation_time = 1;
  double effective_sample_size = 0;  ///< n / tau
  /// Largest lag summed (2m + 1 of the last positive pair), for the report.
  std::size_t lags_used = 0;
  /// Batch means: variance of the series' mean (NaN when n < 16).
  double batch_means_variance_of_mean = 0;
  std::size_t batches = 0;
  std::size_t batch_size = 0;
};

/// One series; NaN/Inf or fewer than 2 values: InvalidInput. A constant
/// series has tau = 1 (no information about correlation; variance 0).
SeriesAutocorrelation geyer_autocorrelation(const std::vector<double>& series);

struct CorrelatedErrorOptions {
  /// The warning threshold: correlated / independent standard error on some
  /// axis above this (the 2x).
  double warn_ratio = 2.0;
};

/// The correlated standard error of a mean, beside the independent one.
struct CorrelatedError {
  std::size_t count = 0;
  /// Per tangent axis (x, y, z of the right tangent space of the mean).
  Eigen::Vector3d autocorrelation_time = Eigen::Vector3d::Ones();
  Eigen::Vector3d effective_sample_size = Eigen::Vector3d::Zero();
  Eigen::Vector3i lags_used = Eigen::Vector3i::Zero();
  /// min over the axes of effective_sample_size.
  double effective_count = 0;
  /// The independent covariance of the mean given (the method's), 3x3 rad^2.
  Eigen::Matrix3d independent_covariance = Eigen::Matrix3d::Zero();
  /// S C S (see above), 3x3 rad^2, right tangent space of the mean.
  Eigen::Matrix3d correlated_covariance = Eigen::Matrix3d::Zero();
  /// sqrt of the diagonals, rad.
  Eigen::Vector3d independent_standard_error_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d correlated_standard_error_rad = Eigen::Vector3d::Zero();
  /// Batch means' standard error per axis, rad (NaN when count < 16).
  Eigen::Vector3d batch_means_standard_error_rad = Eigen::Vector3d::Zero();
  std::size_t batches = 0;
  std::size_t batch_size = 0;
  /// max over the axes of correlated / independent standard error
  /// (= sqrt(tau) when the independent covariance is the scatter's).
  double max_ratio = 1;
  /// max_ratio > warn_ratio; `warning` then says which axis and by how much.
  bool correlated = false;
  std::string warning;
};

/// Residuals e_i = log(mean^T R_i) in input order (rad, right tangent space
/// of `mean`), then the per-axis analysis above. `independent_covariance` is
/// the covariance to inflate (MeanResult::mean_covariance); pass a NaN or
/// zero matrix to use scatter / n. Fewer than 2 samples or a weight vector
/// of another size: InvalidInput. Cost O(n log n), memory O(n).
CorrelatedError correlated_standard_error(SampleSpan samples, const Eigen::Quaterniond& mean,
                                          const Eigen::Matrix3d& independent_covariance, const Weights& weights = {},
                                          const CorrelatedErrorOptions& options = {});

/// The same from a MeanResult of these samples (its rotation and mean_covariance).
CorrelatedError correlated_standard_error(SampleSpan samples, const MeanResult& result, const Weights& weights = {},
                                          const CorrelatedErrorOptions& options = {});

}  // namespace average
}  // namespace rotkit
