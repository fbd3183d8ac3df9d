// Correlated standard errors: Geyer's initial monotone sequence estimator on
// the per-axis tangent residual series (effective_sample_size.h has the
// formulas and the choices).
#include "rotkit/average/effective_sample_size.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>

#include "rotkit/core/error.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace average {

namespace {

using Complex = std::complex<double>;

// In-place iterative radix-2 FFT (Cooley-Tukey), a.size() a power of two.
// sign -1: forward, +1: inverse (unscaled).
void fft(std::vector<Complex>& a, int sign) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  // The n/2 roots exp(sign 2 pi i k / n) from cos/sin each (not a running
  // product): the rounding stays O(eps log n) for long series.
  const double pi = 3.14159265358979323846;
  std::vector<Complex> roots(n / 2);
  for (std::size_t k = 0; k < n / 2; ++k) {
    const double angle = sign * 2 * pi * static_cast<double>(k) / static_cast<double>(n);
    roots[k] = Complex(std::cos(angle), std::sin(angle));
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const std::size_t stride = n / len;
    for (std::size_t start = 0; start < n; start += len) {
      for (std::size_t k = 0; k < len / 2; ++k) {
        const Complex u = a[start + k];
        // The product written out: std::complex's operator* checks for
        // inf/NaN (__muldc3), several times slower, and every value is finite.
        const Complex b = a[start + k + len / 2], w = roots[k * stride];
        const Complex v(b.real() * w.real() - b.imag() * w.imag(), b.real() * w.imag() + b.imag() * w.real());
        a[start + k] = u + v;
        a[start + k + len / 2] = u - v;
      }
    }
  }
}

// gamma(k) for k = 0 .. n-1, divisor n (the biased estimator Geyer uses: the
// sequence is positive definite). Zero padding to >= 2n makes the circular
// correlation of the FFT the linear one: O(n log n).
std::vector<double> autocovariance(const std::vector<double>& x, double mean) {
  const std::size_t n = x.size();
  std::size_t size = 1;
  while (size < 2 * n) size <<= 1;
  std::vector<Complex> a(size, Complex(0, 0));
  for (std::size_t i = 0; i < n; ++i) a[i] = Complex(x[i] - mean, 0);
  fft(a, -1);
  for (auto& c : a) c = Complex(std::norm(c), 0);
  fft(a, +1);
  std::vector<double> gamma(n);
  const double scale = 1.0 / (static_cast<double>(size) * static_cast<double>(n));
  for (std::size_t k = 0; k < n; ++k) gamma[k] = a[k].real() * scale;
  return gamma;
}

// gamma(0 .. lags-1) by the sum itself (divisor n, as above).
std::vector<double> direct_autocovariance(const std::vector<double>& x, double mean, std::size_t lags) {
  const std::size_t n = x.size();
  std::vector<double> centred(n);
  for (std::size_t i = 0; i < n; ++i) centred[i] = x[i] - mean;
  std::vector<double> gamma(lags, 0.0);
  for (std::size_t k = 0; k < lags; ++k) {
    double sum = 0;
    for (std::size_t i = 0; i + k < n; ++i) sum += centred[i] * centred[i + k];
    gamma[k] = sum / static_cast<double>(n);
  }
  return gamma;
}

// Whether Geyer's initial positive sequence ends inside these lags (a pair
// gamma(2m) + gamma(2m+1) <= 0 with 2m+1 < lags), or the lags are all of
// the series: then they are all the estimator reads.
bool stops_within(const std::vector<double>& gamma) {
  if (!(gamma[0] > 0)) return true;
  for (std::size_t m = 0; 2 * m + 1 < gamma.size(); ++m) {
    if (!(gamma[2 * m] + gamma[2 * m + 1] > 0)) return true;
  }
  return false;
}

}  // namespace

SeriesAutocorrelation geyer_autocorrelation(const std::vector<double>& series) {
  const std::size_t n = series.size();
  if (n < 2) throw InvalidInput("autocorrelation: needs at least 2 values, got " + std::to_string(n));
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(series[i])) {
      throw InvalidInput("autocorrelation: value " + std::to_string(i) + " is not finite");
    }
    sum += series[i];
  }
  const double mean = sum / static_cast<double>(n);
  SeriesAutocorrelation out;
  out.count = n;
  // Most series stop within a few lags (white or mildly correlated noise):
  // the first kDirectLags lags directly, O(n kDirectLags); the FFT's
  // O(n log n) for all lags only when the pairs are still positive there.
  constexpr std::size_t kDirectLags = 32;
  std::vector<double> gamma = direct_autocovariance(series, mean, std::min(kDirectLags, n));
  if (!stops_within(gamma)) gamma = autocovariance(series, mean);
  out.variance = gamma[0];
  if (gamma[0] > 0) {
    // Geyer (1992), sec. 3.3: the initial positive sequence of the pair sums
    // Gamma_m = gamma(2m) + gamma(2m+1), made monotone (non-increasing).
    double sigma2 = -gamma[0];
    double previous = std::numeric_limits<double>::infinity();
    std::size_t last_lag = 0;
    for (std::size_t m = 0; 2 * m + 1 < gamma.size(); ++m) {
      double pair = gamma[2 * m] + gamma[2 * m + 1];
      if (!(pair > 0)) break;
      pair = std::min(pair, previous);
      previous = pair;
      sigma2 += 2 * pair;
      last_lag = 2 * m + 1;
    }
    out.lags_used = last_lag;
    // sigma2 >= gamma(0) > 0 whenever the first pair is positive (it is
    // gamma(0) + gamma(1) >= 0 with equality only for an alternating series);
    // an alternating series gives sigma2 = -gamma(0): there the mean is known
    // far better than independence says, bounded by tau >= 1/n.
    const double tau = sigma2 / gamma[0];
    out.autocorrelation_time = std::max(tau, 1.0 / static_cast<double>(n));
  } else {
    out.autocorrelation_time = 1;
  }
  out.effective_sample_size = static_cast<double>(n) / out.autocorrelation_time;

  // Batch means with b = floor(n / floor(sqrt(n))).
  const std::size_t batches = static_cast<std::size_t>(std::floor(std::sqrt(static_cast<double>(n))));
  if (batches >= 4) {
    const std::size_t b = n / batches;
    std::vector<double> means(batches, 0.0);
    double grand = 0;
    for (std::size_t j = 0; j < batches; ++j) {
      double s = 0;
      for (std::size_t i = j * b; i < (j + 1) * b; ++i) s += series[i] - mean;
      means[j] = s / static_cast<double>(b);
      grand += means[j];
    }
    grand /= static_cast<double>(batches);
    double ss = 0;
    for (double m : means) ss += (m - grand) * (m - grand);
    out.batch_means_variance_of_mean = ss / static_cast<double>(batches - 1) / static_cast<double>(batches);
    out.batches = batches;
    out.batch_size = b;
  } else {
    out.batch_means_variance_of_mean = std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

CorrelatedError correlated_standard_error(SampleSpan samples, const Eigen::Quaterniond& mean,
                                          const Eigen::Matrix3d& independent_covariance, const Weights& weights,
                                          const CorrelatedErrorOptions& options) {
  const std::size_t n = samples.size();
  if (n < 2) throw InvalidInput("correlated standard error: needs at least 2 samples, got " + std::to_string(n));
  if (!weights.empty() && weights.size() != n) {
    throw InvalidInput("correlated standard error: " + std::to_string(weights.size()) + " weights for " +
                       std::to_string(n) + " samples");
  }
  if (!(options.warn_ratio > 0)) throw InvalidInput("correlated standard error: warn_ratio must be > 0");
  double weight_mean = 1;
  if (!weights.empty()) {
    double s = 0;
    for (double w : weights) {
      if (!std::isfinite(w) || w < 0) throw InvalidInput("correlated standard error: weights must be finite and >= 0");
      s += w;
    }
    if (!(s > 0)) throw InvalidInput("correlated standard error: all weights are zero");
    weight_mean = s / static_cast<double>(n);
  }
  std::vector<double> axis[3];
  for (auto& a : axis) a.resize(n);
  const Eigen::Quaterniond inverse = mean.conjugate();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d e = so3::log_quat(Eigen::Quaterniond(inverse * samples[i]));
    const double w = weights.empty() ? 1.0 : weights[i] / weight_mean;
    for (int k = 0; k < 3; ++k) axis[k][i] = w * e[k];
  }

  CorrelatedError out;
  out.count = n;
  Eigen::Vector3d variance;
  for (int k = 0; k < 3; ++k) {
    const SeriesAutocorrelation a = geyer_autocorrelation(axis[k]);
    out.autocorrelation_time[k] = a.autocorrelation_time;
    out.effective_sample_size[k] = a.effective_sample_size;
    out.lags_used[k] = static_cast<int>(a.lags_used);
    out.batch_means_standard_error_rad[k] = std::sqrt(a.batch_means_variance_of_mean);
    out.batches = a.batches;
    out.batch_size = a.batch_size;
    variance[k] = a.variance;
  }
  out.effective_count = out.effective_sample_size.minCoeff();

  Eigen::Matrix3d c = independent_covariance;
  if (!c.allFinite() || c.isZero(0)) {
    c = variance.asDiagonal();
    c /= static_cast<double>(n);
  }
  out.independent_covariance = c;
  const Eigen::Vector3d s = out.autocorrelation_time.cwiseSqrt();
  out.correlated_covariance = s.asDiagonal() * c * s.asDiagonal();
  out.independent_standard_error_rad = c.diagonal().cwiseMax(0.0).cwiseSqrt();
  out.correlated_standard_error_rad = out.correlated_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  out.max_ratio = s.maxCoeff();
  int worst = 0;
  s.maxCoeff(&worst);
  out.correlated = out.max_ratio > options.warn_ratio;
  if (out.correlated) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "the readings are correlated: the standard error of the mean about tangent axis %c is %.3g times "
                  "the independent-sample one (effective sample size %.4g of %zu readings)",
                  "xyz"[worst], out.max_ratio, out.effective_sample_size[worst], n);
    out.warning = buf;
  }
  return out;
}

CorrelatedError correlated_standard_error(SampleSpan samples, const MeanResult& result, const Weights& weights,
                                          const CorrelatedErrorOptions& options) {
  return correlated_standard_error(samples, result.rotation, result.mean_covariance, weights, options);
}

}  // namespace average
}  // namespace rotkit
