// Input checks, residual statistics and the uniqueness ball shared by every mean.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>

#include "mean_internal.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace average {

RobustLoss parse_robust_loss(std::string_view name) {
  if (name == "huber") return RobustLoss::huber;
  if (name == "cauchy") return RobustLoss::cauchy;
  if (name == "geman-mcclure") return RobustLoss::geman_mcclure;
  if (name == "tls") return RobustLoss::truncated_least_squares;
  throw InvalidInput("unknown robust loss '" + std::string(name) + "' (expected huber, cauchy, geman-mcclure or tls)");
}

const char* to_string(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::huber: return "huber";
    case RobustLoss::cauchy: return "cauchy";
    case RobustLoss::geman_mcclure: return "geman-mcclure";
    case RobustLoss::truncated_least_squares: return "tls";
  }
  return "?";
}

namespace detail {

namespace {
constexpr double kHalfPi = 1.5707963267948966;
// Open-ball test with a margin for rounding: two samples exactly pi apart have
// an enclosing radius of pi/2 up to rounding and must fail it.
constexpr double kBallMarginRad = 1e-9;
constexpr int kBadoiuClarksonSteps = 100;
}  // namespace

Prepared prepare(const Samples& samples, const Weights& weights, const char* method) {
  const std::string m(method);
  if (samples.empty()) throw InvalidInput(m + ": no samples");
  if (!weights.empty() && weights.size() != samples.size()) {
    throw InvalidInput(m + ": " + std::to_string(weights.size()) + " weights for " + std::to_string(samples.size()) +
                       " samples");
  }
  Prepared out;
  out.input = &samples;
  out.given_weights = &weights;
  out.unit_weights = weights.empty();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double norm_sq = samples[i].coeffs().squaredNorm();
    // One test catches NaN/Inf (norm_sq not finite) and zero; the messages
    // are built only on failure.
    if (!(norm_sq > 0) || !std::isfinite(norm_sq)) {
      normalize_quaternion(samples[i], m + ": samples[" + std::to_string(i) + "]");  // throws
    }
    if (!out.use_copy && std::abs(norm_sq - 1.0) > 4 * std::numeric_limits<double>::epsilon()) {
      out.normalized_copy.assign(samples.begin(), samples.end());
      out.use_copy = true;
    }
    if (out.use_copy) out.normalized_copy[i].coeffs() /= std::sqrt(norm_sq);
    const double w = out.weight(i);
    if (!std::isfinite(w) || w < 0) {
      throw InvalidInput(m + ": weights[" + std::to_string(i) + "] is " + format_number(w) +
                         ": weights must be finite and >= 0");
    }
    out.weight_sum += w;
    out.weight_sq_sum += w * w;
  }
  if (!(out.weight_sum > 0)) throw InvalidInput(m + ": all weights are zero");
  if (!std::isfinite(out.weight_sum) || !std::isfinite(out.weight_sq_sum)) {
    throw InvalidInput(m + ": the weights overflow (their sum of squares is not finite)");
  }
  return out;
}

double enclosing_radius(const Prepared& in, const Eigen::Quaterniond& start, const std::vector<bool>& include,
                        const std::vector<double>* distances_from_start) {
  auto farthest = [&](const Eigen::Quaterniond& c, std::size_t* index) {
    double best = -1;
    for (std::size_t i = 0; i < in.samples().size(); ++i) {
      if (in.weight(i) == 0 || (!include.empty() && !include[i])) continue;
      const double d = geodesic_distance(c, in.samples()[i]);
      if (d > best) {
        best = d;
        *index = i;
      }
    }
    return best;
  };
  std::size_t far = 0;
  double radius = -1;
  if (distances_from_start) {
    for (std::size_t i = 0; i < in.samples().size(); ++i) {
      if (in.weight(i) == 0 || (!include.empty() && !include[i])) continue;
      if ((*distances_from_start)[i] > radius) {
        radius = (*distances_from_start)[i];
        far = i;
      }
    }
  } else {
    radius = farthest(start, &far);
  }
  if (radius < 0) return std::numeric_limits<double>::quiet_NaN();  // nothing included
  Eigen::Quaterniond center = start;
  // Badoiu-Clarkson: move 1/(k+1) of the way to the farthest point. In the
  // plane it converges to the minimal enclosing ball; here it is a heuristic
  // that only ever lowers the measured bound.
  for (int k = 1; k <= kBadoiuClarksonSteps && radius >= kHalfPi - kBallMarginRad; ++k) {
    const Eigen::Vector3d toward = so3::log_quat(Eigen::Quaterniond(center.conjugate() * in.samples()[far]));
    center = center * so3::exp_quat(Eigen::Vector3d(toward / (k + 1.0)));
    radius = std::min(radius, farthest(center, &far));
  }
  return radius;
}

void apply_ball(double radius, UniquenessDiagnosis* u, bool ball_decides_uniqueness) {
  u->enclosing_radius_rad = radius;
  u->within_uniqueness_ball = radius < kHalfPi - kBallMarginRad;
  if (!u->within_uniqueness_ball && ball_decides_uniqueness) {
    u->unique = false;
    if (!u->reason.empty()) u->reason += "; ";
    u->reason += "the samples do not lie in a geodesic ball of radius less than 90 degrees (smallest found: " +
                 format_number(radius * 180.0 / 3.141592653589793) +
                 " degrees), so the mean is not guaranteed unique (Hartley et al., IJCV 2013)";
  }
}

ROTKIT_AVERAGE_HOT
Eigen::Vector3d weighted_residual_sum(const Eigen::Quaterniond& m_conj, const Prepared& in) {
  const Samples& samples = in.samples();
  const double* w = in.weights().data();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  if (in.unit_weights) {
    for (std::size_t i = 0; i < samples.size(); ++i) sum += residual(m_conj, samples[i]);
  } else {
    for (std::size_t i = 0; i < samples.size(); ++i) sum += w[i] * residual(m_conj, samples[i]);
  }
  return sum;
}

ROTKIT_AVERAGE_HOT
void weiszfeld_sums(const Eigen::Quaterniond& m_conj, const Prepared& in, Eigen::Vector3d* pull,
                    double* inverse_distance_sum, double* coincident_weight) {
  const Samples& samples = in.samples();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double inv = 0, eta = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double w = in.weight(i);
    if (w == 0) continue;
    const Eigen::Vector3d e = residual(m_conj, samples[i]);
    const double r = e.norm();
    if (r < kCoincidentRad) {
      eta += w;
    } else {
      const double wr = w / r;
      p += wr * e;
      inv += wr;
    }
  }
  *pull = p;
  *inverse_distance_sum = inv;
  *coincident_weight = eta;
}

namespace {
// residuals_rad, sum w e e^T, sum w theta^2 and the max over positive weights.
ROTKIT_AVERAGE_HOT
void residual_moments(const Prepared& in, const Eigen::Quaterniond& m_conj, std::vector<double>* residuals,
                      Eigen::Matrix3d* scatter_sum, double* sum_sq, double* max_r) {
  const Samples& samples = in.samples();
  residuals->resize(samples.size());
  double* out = residuals->data();
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  double sq = 0, mx = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3d e = residual(m_conj, samples[i]);
    const double r2 = e.squaredNorm();
    const double r = std::sqrt(r2);
    out[i] = r;
    const double w = in.weight(i);
    if (w == 0) continue;
    s.noalias() += (w * e) * e.transpose();
    sq += w * r2;
    mx = std::max(mx, r);
  }
  *scatter_sum = s;
  *sum_sq = sq;
  *max_r = mx;
}
}  // namespace

namespace {
// Median (the mean of the two middle values for an even count) of values[i]
// over the samples of positive weight, without a copy of all N (at 10^6
// samples a fresh 8 MB buffer costs more in page faults than the selection):
// a histogram of 4096 equal bins over [min, max] finds the bins of the two
// middle ranks, and only their values are copied and selected. Exact: the bin
// index floor((v - min) * scale) is monotone in v, so bins hold consecutive
// ranks. (Values clustered in one bin degrade to the full copy, never to a
// wrong answer.)
double unweighted_median(const std::vector<double>& values, const Prepared& in) {
  const std::size_t n = values.size();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (in.weight(i) == 0) continue;
    lo = std::min(lo, values[i]);
    hi = std::max(hi, values[i]);
    ++count;
  }
  if (!(hi > lo)) return lo;  // one value (or all equal)
  constexpr std::size_t kBins = 4096;
  const double scale = static_cast<double>(kBins) / (hi - lo);
  const auto bin = [&](double v) { return std::min(kBins - 1, static_cast<std::size_t>((v - lo) * scale)); };
  std::vector<std::size_t> histogram(kBins, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (in.weight(i) != 0) ++histogram[bin(values[i])];
  }
  const std::size_t lower_rank = (count - 1) / 2, upper_rank = count / 2;  // equal for odd counts
  // The bins holding the two ranks, and how many values precede the first.
  std::size_t lower_bin = 0, before = 0;
  while (before + histogram[lower_bin] <= lower_rank) before += histogram[lower_bin++];
  std::size_t upper_bin = lower_bin, upper_before = before;
  while (upper_before + histogram[upper_bin] <= upper_rank) upper_before += histogram[upper_bin++];
  std::vector<double> selected;
  selected.reserve(histogram[lower_bin] + (upper_bin != lower_bin ? histogram[upper_bin] : 0));
  for (std::size_t i = 0; i < n; ++i) {
    if (in.weight(i) == 0) continue;
    const std::size_t b = bin(values[i]);
    if (b == lower_bin || b == upper_bin) selected.push_back(values[i]);
  }
  // Ranks within `selected`: it starts at global rank `before`, and the
  // upper bin (if different) follows the lower one directly in rank.
  const auto lower_at = selected.begin() + static_cast<std::ptrdiff_t>(lower_rank - before);
  std::nth_element(selected.begin(), lower_at, selected.end());
  const double lower = *lower_at;
  const double upper = upper_rank == lower_rank ? lower : *std::min_element(lower_at + 1, selected.end());
  return 0.5 * (lower + upper);
}
}  // namespace

void fill_statistics(const Prepared& in, const Eigen::Quaterniond& mean, MeanResult* out) {
  const std::size_t n = in.samples().size();
  out->rotation = canonical(mean);
  out->count = n;
  out->total_weight = in.weight_sum;
  out->effective_count = in.effective_count();
  Eigen::Matrix3d scatter;
  double sum_sq = 0, max_r = 0;
  residual_moments(in, out->rotation.conjugate(), &out->residuals_rad, &scatter, &sum_sq, &max_r);
  out->scatter_covariance = scatter / in.weight_sum;
  out->rms_residual_rad = std::sqrt(sum_sq / in.weight_sum);
  out->max_residual_rad = max_r;
  // Weighted median: the smallest theta whose cumulative weight reaches half;
  // when it lands exactly on half, the midpoint with the next one. Equal
  // positive weights (the common case) use selection, O(N), not a sort.
  double first_weight = 0;
  bool equal_weights = true;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = in.weight(i);
    if (w == 0) continue;
    if (first_weight == 0) first_weight = w;
    equal_weights = equal_weights && w == first_weight;
  }
  if (equal_weights) {
    out->median_residual_rad = unweighted_median(out->residuals_rad, in);
  } else {
    std::vector<std::pair<double, double>> positive;  // (theta, w)
    positive.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (in.weight(i) != 0) positive.emplace_back(out->residuals_rad[i], in.weight(i));
    }
    std::sort(positive.begin(), positive.end());
    const double half = 0.5 * in.weight_sum;
    double cumulative = 0;
    out->median_residual_rad = positive.back().first;
    for (std::size_t k = 0; k < positive.size(); ++k) {
      cumulative += positive[k].second;
      if (cumulative >= half) {
        out->median_residual_rad = positive[k].first;
        if (cumulative == half && k + 1 < positive.size()) {
          out->median_residual_rad = 0.5 * (positive[k].first + positive[k + 1].first);
        }
        break;
      }
    }
  }
  const double n_eff = in.effective_count();
  out->mean_covariance = n_eff > 1 ? Eigen::Matrix3d(out->scatter_covariance / (n_eff - 1.0))
                                   : Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

Eigen::Quaterniond dominant_eigenvector(const Eigen::Matrix4d& k, double weight_sum, double* relative_gap) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(k);
  const Eigen::Vector4d lambda = solver.eigenvalues();  // ascending
  *relative_gap = std::max(0.0, (lambda[3] - lambda[2]) / weight_sum);
  const Eigen::Vector4d v = solver.eigenvectors().col(3);
  Eigen::Quaterniond q;
  q.coeffs() = v / v.norm();
  return canonical(q);
}

void check_robust_options(const RobustMeanOptions& options, const char* method) {
  if (!(options.scale_rad > 0) || !std::isfinite(options.scale_rad)) {
    throw InvalidInput(std::string(method) + ": scale_rad must be finite and > 0, not " +
                       format_number(options.scale_rad));
  }
  if (!(options.outlier_threshold_rad >= 0) || !std::isfinite(options.outlier_threshold_rad)) {
    throw InvalidInput(std::string(method) + ": outlier_threshold_rad must be finite and >= 0");
  }
}

void finish_robust(const Prepared& in, const Eigen::Quaterniond& mean, const RobustMeanOptions& options,
                   MeanResult* out) {
  fill_statistics(in, mean, out);
  const LossWeight loss{options.loss, options.scale_rad};
  out->mean_covariance = sandwich_covariance(
      in, out->rotation, [&](double r) { return loss.omega(r); },
      [&](double r) { return loss.omega_prime_over_r(r); }, false);
  const double threshold = options.outlier_threshold_rad > 0 ? options.outlier_threshold_rad
                           : options.loss == RobustLoss::truncated_least_squares ? options.scale_rad
                                                                                  : 3.0 * options.scale_rad;
  const std::size_t n = in.samples().size();
  out->robust_weights.resize(n);
  out->outliers.assign(n, false);
  out->outlier_indices.clear();
  std::vector<bool> inlier(n, true);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = out->residuals_rad[i];
    out->robust_weights[i] = loss.omega(r);
    if (r > threshold) {
      out->outliers[i] = true;
      out->outlier_indices.push_back(i);
      inlier[i] = false;
    }
  }
  if (out->outlier_indices.size() == n || std::none_of(inlier.begin(), inlier.end(), [&](bool b) { return b; })) {
    out->uniqueness.unique = false;
    out->uniqueness.reason = "every sample is flagged as an outlier: no inlier set supports the estimate";
    out->uniqueness.enclosing_radius_rad = std::numeric_limits<double>::quiet_NaN();
    out->uniqueness.within_uniqueness_ball = false;
    return;
  }
  apply_ball(enclosing_radius(in, out->rotation, inlier, &out->residuals_rad), &out->uniqueness, true);
}

}  // namespace detail
}  // namespace average
}  // namespace rotkit
