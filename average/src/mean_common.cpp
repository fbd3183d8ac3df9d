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

namespace {
[[noreturn]] void invalid_option(const char* where, const char* field, const char* rule, double value) {
  throw InvalidInput(std::string(where) + ": " + field + " must be " + rule + ", not " + format_number(value));
}
}  // namespace

void validate(const MeanOptions& options, const char* where) {
  if (!(options.unit_norm_tolerance >= 0) || !std::isfinite(options.unit_norm_tolerance)) {
    invalid_option(where, "unit_norm_tolerance", "finite and >= 0", options.unit_norm_tolerance);
  }
  if (options.max_iterations < 0) invalid_option(where, "max_iterations", ">= 0", options.max_iterations);
  if (!(options.tolerance_rad >= 0) || !std::isfinite(options.tolerance_rad)) {
    invalid_option(where, "tolerance_rad", "finite and >= 0", options.tolerance_rad);
  }
}

void validate(const RobustMeanOptions& options, const char* where) {
  validate(static_cast<const MeanOptions&>(options), where);
  if (!options.loss.robust()) {
    throw InvalidInput(std::string(where) +
                       ": loss must be a robust loss, not none (the mean without a loss is karcher_mean)");
  }
  if (!(options.loss.scale > 0) || !std::isfinite(options.loss.scale)) {
    throw InvalidInput(std::string(where) + ": loss.scale (the scale of the " + to_string(options.loss.kind) +
                       " loss) must be finite and > 0, not " + format_number(options.loss.scale));
  }
  if (!(options.outlier_threshold_rad >= 0) || !std::isfinite(options.outlier_threshold_rad)) {
    invalid_option(where, "outlier_threshold_rad", "finite and >= 0", options.outlier_threshold_rad);
  }
}

namespace detail {

namespace {
constexpr double kHalfPi = 1.5707963267948966;
constexpr double kPiRad = 3.141592653589793;
// Open-ball test with a margin for rounding: two samples exactly pi apart have
// an enclosing radius of pi/2 up to rounding and must fail it.
constexpr double kBallMarginRad = 1e-9;
constexpr int kBadoiuClarksonSteps = 100;
// Rule (4) of the robust means: delta <= this * shift counts as a tie.
constexpr double kCutLocusTieFactor = 1.05;
}  // namespace

Eigen::Quaterniond checked_unit_sample(const Eigen::Quaterniond& q, double tolerance, const std::string& what) {
  const Eigen::Quaterniond unit = normalize_quaternion(q, what);  // throws for NaN/Inf and zero
  // stableNorm: the norm of (1e-300, 0, 0, 0) is 1e-300, not an underflowed 0.
  const double norm = q.coeffs().stableNorm();
  if (!(std::abs(norm - 1.0) <= tolerance + kNormRoundingSlack)) {
    throw InvalidInput(what + " has norm " + format_number(norm) + ", not 1 (tolerance " + format_number(tolerance) +
                       "): not a unit quaternion");
  }
  return unit;
}

Prepared prepare(SampleSpan samples, const Weights& weights, const char* method, const MeanOptions& options) {
  const std::string m(method);
  validate(options, method);
  if (samples.empty()) throw InvalidInput(m + ": no samples");
  if (!weights.empty() && weights.size() != samples.size()) {
    throw InvalidInput(m + ": " + std::to_string(weights.size()) + " weights for " + std::to_string(samples.size()) +
                       " samples");
  }
  Prepared out;
  out.input = samples;
  // | |q| - 1 | <= tol  <=>  (1 - tol)^2 <= |q|^2 <= (1 + tol)^2; the zero
  // quaternion always fails the lower bound.
  const double tol = options.unit_norm_tolerance + kNormRoundingSlack;
  const double low_sq = tol < 1 ? (1 - tol) * (1 - tol) : std::numeric_limits<double>::min();
  // Capped so that an overflowed |q|^2 (components beyond 1e154) is never "in range".
  const double high_sq = std::min((1 + tol) * (1 + tol), std::numeric_limits<double>::max());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double norm_sq = samples[i].coeffs().squaredNorm();
    Eigen::Quaterniond unit;
    bool exact_unit = false;
    if (!(norm_sq >= low_sq && norm_sq <= high_sq)) {  // NaN fails too
      unit = checked_unit_sample(samples[i], options.unit_norm_tolerance, m + ": samples[" + std::to_string(i) + "]");
    } else if (std::abs(norm_sq - 1.0) > 4 * std::numeric_limits<double>::epsilon()) {
      unit.coeffs() = samples[i].coeffs() / std::sqrt(norm_sq);
    } else {
      exact_unit = true;
    }
    if (exact_unit) continue;
    if (!out.use_copy) {
      out.normalized_copy.assign(samples.begin(), samples.end());
      out.use_copy = true;
    }
    out.normalized_copy[i] = unit;
  }
  // Weights: checked, then divided by the largest (see Prepared).
  double largest = 0;
  bool all_equal = true;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    const double w = weights[i];
    if (!std::isfinite(w) || w < 0) {
      throw InvalidInput(m + ": weights[" + std::to_string(i) + "] is " + format_number(w) +
                         ": weights must be finite and >= 0");
    }
    all_equal = all_equal && w == weights[0];
    largest = std::max(largest, w);
  }
  const double n = static_cast<double>(samples.size());
  if (weights.empty() || (all_equal && largest > 0)) {
    out.unit_weights = true;
    out.weight_scale = weights.empty() ? 1.0 : largest;
    out.weight_sum = n;
    out.weight_sq_sum = n;
    return out;
  }
  if (!(largest > 0)) throw InvalidInput(m + ": all weights are zero");
  out.weight_scale = largest;
  out.scaled_weights.resize(weights.size());
  double sum = 0, sq_sum = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    // Division, not multiplication by 1 / largest: that reciprocal overflows
    // for a subnormal largest weight.
    const double w = weights[i] / largest;
    out.scaled_weights[i] = w;
    sum += w;
    sq_sum += w * w;
  }
  out.weight_sum = sum;
  out.weight_sq_sum = sq_sum;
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
  if (!u->within_uniqueness_ball) {
    if (ball_decides_uniqueness) u->unique = false;
    if (!u->reason.empty()) u->reason += "; ";
    u->reason += "the samples do not lie in a geodesic ball of radius less than 90 degrees (smallest found: " +
                 format_number(radius * kDegreesPerRadian) +
                 " degrees), the condition for a unique geodesic mean (Hartley et al., IJCV 2013)";
  }
}

Eigen::Vector3d weighted_residual_sum(const Eigen::Quaterniond& m_conj, const Prepared& in) {
  return simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
    const SampleSpan samples = in.samples();
    const double* w = in.weights().data();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    if (in.unit_weights) {
      for (std::size_t i = 0; i < samples.size(); ++i) sum += residual(m_conj, samples[i]);
    } else {
      for (std::size_t i = 0; i < samples.size(); ++i) sum += w[i] * residual(m_conj, samples[i]);
    }
    return sum;
  });
}

void weiszfeld_sums(const Eigen::Quaterniond& m_conj, const Prepared& in, Eigen::Vector3d* pull,
                    double* inverse_distance_sum, double* coincident_weight) {
  return simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
    const SampleSpan samples = in.samples();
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
  });
}

namespace {
// residuals_rad, sum w e e^T, sum w theta^2 and the max over positive weights.
void residual_moments(const Prepared& in, const Eigen::Quaterniond& m_conj, std::vector<double>* residuals,
                      Eigen::Matrix3d* scatter_sum, double* sum_sq, double* max_r) {
  return simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
    const SampleSpan samples = in.samples();
    residuals->resize(samples.size());
    double* out = residuals->data();
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    double sq = 0, mx = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Eigen::Vector3d e = residual(m_conj, samples[i]);
      const double r2 = e.squaredNorm();
      // theta in [0, pi]: the rounding of log near pi may land one ulp above.
      const double r = std::min(std::sqrt(r2), kPiRad);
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
  });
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
  out->total_weight = in.total_weight();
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

void mark_flat_robust_cost(const RobustMeanOptions& options, MeanResult* out) {
  // Every weight rho'(theta^2) is 0: beyond the scale for tls or tukey, or so many
  // scales away that it underflows for the other losses.
  out->uniqueness.unique = false;
  const std::string why = std::string("no sample has weight under the ") + to_string(options.loss.kind) +
                          " loss of scale " + format_number(options.loss.scale) +
                          " rad (every residual is too far beyond it): the cost is flat at the estimate";
  out->uniqueness.reason = out->uniqueness.reason.empty() ? why : why + "; " + out->uniqueness.reason;
}

namespace {
// (theta/2) cot(theta/2): the curvature factor of the distance function on
// SO(3) (constant curvature 1/4 in the angle metric): Hess(theta^2/2) =
// u u^T + (theta/2) cot(theta/2) (I - u u^T). Taylor 1 - theta^2/12 near 0.
double half_angle_cot_factor(double theta) {
  if (theta < 1e-4) return 1.0 - theta * theta / 12.0;
  return 0.5 * theta * std::cos(0.5 * theta) / std::sin(0.5 * theta);
}
}  // namespace

Eigen::Matrix3d robust_hessian(const Prepared& in, const RobustLoss& loss, const Eigen::Quaterniond& mean,
                               Eigen::Vector3d* descent) {
  // With f(r) = rho(r^2) / 2 the cost of one sample at angle r and
  // omega = rho'(r^2) (so f' = omega r, f'' = omega + r^2 (omega' / r)):
  // H = sum w [f'' u u^T + f'(theta)/theta (theta/2) cot(theta/2) (I - u u^T)];
  // the minus gradient is sum w omega e.
  const Eigen::Quaterniond m_conj = mean.conjugate();
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < in.samples().size(); ++i) {
    const double w = in.weight(i);
    if (w == 0) continue;
    const Eigen::Vector3d e = residual(m_conj, in.samples()[i]);
    const double r = e.norm();
    const LossDerivatives d = loss_derivatives(loss, e.squaredNorm());
    const double omega = d.omega;
    g += (w * omega) * e;
    if (r < kCoincidentRad) {
      h += (w * omega) * Eigen::Matrix3d::Identity();
      continue;
    }
    const Eigen::Vector3d unit = e / r;
    const double rho2 = omega + r * r * d.omega_prime_over_r;
    const double across = omega * half_angle_cot_factor(r);
    h += w * (across * Eigen::Matrix3d::Identity() + (rho2 - across) * unit * unit.transpose());
  }
  if (descent) *descent = g;
  return h;
}

Eigen::Quaterniond newton_refine(const Prepared& in, const RobustLoss& loss, const Eigen::Quaterniond& mean,
                                 double* gradient_norm) {
  // R exp(d) is the Riemannian exponential of the bi-invariant metric, so
  // the Hessian of d -> cost(R exp(d)) at 0 is H: d = H^-1 (-gradient) is the
  // Newton step, quadratically convergent near a strict minimum. Taken only
  // where H is positive definite, the step tiny and the gradient shrinks.
  Eigen::Quaterniond current = mean;
  Eigen::Vector3d descent;
  Eigen::Matrix3d h = robust_hessian(in, loss, current, &descent);
  double g = descent.norm() / in.weight_sum;
  for (int k = 0; k < 2 && g > 0; ++k) {
    const Eigen::LLT<Eigen::Matrix3d> llt(h);
    if (llt.info() != Eigen::Success) break;
    const Eigen::Vector3d step = llt.solve(descent);
    if (!step.allFinite() || !(step.norm() < 1e-6)) break;
    Eigen::Quaterniond candidate = current * so3::exp_quat(step);
    candidate.normalize();
    Eigen::Vector3d candidate_descent;
    const Eigen::Matrix3d candidate_h = robust_hessian(in, loss, candidate, &candidate_descent);
    const double candidate_g = candidate_descent.norm() / in.weight_sum;
    if (!(candidate_g < g)) break;
    current = candidate;
    h = candidate_h;
    descent = candidate_descent;
    g = candidate_g;
  }
  if (gradient_norm) *gradient_norm = g;
  return current;
}

namespace {

void not_unique(UniquenessDiagnosis* u, const std::string& why) {
  u->unique = false;
  if (!u->reason.empty()) u->reason += "; ";
  u->reason += why;
}

std::string percent(double fraction) { return format_number(std::round(1000.0 * fraction) / 10.0) + "%"; }

// The robust means' uniqueness rule (mean.h): inlier majority, inlier ball,
// positive definite Riemannian Hessian, nothing pulling from the cut locus.
// `within_uniqueness_ball` (all samples) is already set; this sets `unique`.
void robust_uniqueness(const Prepared& in, const RobustLoss& loss, double threshold, const std::vector<bool>& inlier,
                       MeanResult* out) {
  UniquenessDiagnosis* u = &out->uniqueness;
  u->unique = true;
  // The ball test's reason stays only as information: the rule below decides.
  const bool ball_failed = !u->within_uniqueness_ball;
  const std::string ball_reason = u->reason;
  u->reason.clear();
  const std::size_t n = in.samples().size();
  const Eigen::Quaterniond m_conj = out->rotation.conjugate();

  // (1) A majority of the weight within the outlier threshold: otherwise
  // another set of samples of at least equal weight may support an equally
  // good estimate (two opposite readings, symmetric or uniform sets).
  double inlier_weight = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (inlier[i]) inlier_weight += in.weight(i);
  }
  if (!(inlier_weight > 0.5 * in.weight_sum)) {
    not_unique(u, "the inliers (residual <= " + format_number(threshold * kDegreesPerRadian) +
                      " degrees) carry " + percent(inlier_weight / in.weight_sum) +
                      " of the weight, not a majority: other samples may support an equally good estimate");
  }
  // (2) The inliers in an open ball of radius pi/2 (Hartley et al., IJCV 2013).
  if (inlier_weight > 0) {
    const double r = enclosing_radius(in, out->rotation, inlier, &out->residuals_rad);
    if (!(r < kHalfPi - kBallMarginRad)) {
      not_unique(u, "the inliers do not lie in a geodesic ball of radius less than 90 degrees (smallest found: " +
                        format_number(r * kDegreesPerRadian) + " degrees)");
    }
  }
  // (3) The Riemannian Hessian of the robust cost at the estimate.
  const Eigen::Matrix3d h = robust_hessian(in, loss, out->rotation);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> hessian(h, Eigen::EigenvaluesOnly);
  const double lambda_min = hessian.eigenvalues()[0];
  if (!(lambda_min > 1e-9 * in.weight_sum)) {
    not_unique(u, "the robust cost is flat (or curves down) in some direction at the estimate (smallest Hessian "
                  "eigenvalue " + format_number(lambda_min / in.weight_sum) +
                  " of the weight): a continuum of rotations may be equally good");
  }
  // (4) A sample at theta = pi - delta that still pulls (f'(theta) =
  // rho'(theta^2) theta > 0) moved the estimate by about
  // shift = w f'(theta) / (u^T H u) away from its cut locus (where
  // theta(., R_i) = pi). Its pull could as well have pointed
  // the other way: the mirror estimate on the far side of that cut locus is
  // as good when delta ~ shift (a sample at exactly pi from the centre of the
  // others gives two mirror minima).
  if (lambda_min > 0) {
    for (std::size_t i = 0; i < n; ++i) {
      const double w = in.weight(i);
      const double r = out->residuals_rad[i];
      if (w == 0 || r <= kHalfPi) continue;
      const double pull = w * irls_weight(loss, r * r) * r;
      if (!(pull > 0)) continue;
      const Eigen::Vector3d direction = residual(m_conj, in.samples()[i]).normalized();
      const double shift = pull / direction.dot(h * direction);
      const double delta = 3.141592653589793 - r;
      if (delta <= kCutLocusTieFactor * shift + 1e-9) {
        not_unique(u, "samples[" + std::to_string(i) + "] lies " + format_number(r * kDegreesPerRadian) +
                          " degrees from the estimate, on the cut locus of the others' centre: its pull could point "
                          "either way, and the mirror estimate is as good");
        break;
      }
    }
  }
  if (ball_failed) {
    if (!u->reason.empty()) u->reason += "; ";
    u->reason += (u->unique ? "unique by the robust rule although " : "") + ball_reason;
  }
}

}  // namespace

void finish_robust(const Prepared& in, const Eigen::Quaterniond& mean, const RobustMeanOptions& options,
                   MeanResult* out) {
  fill_statistics(in, mean, out);
  const RobustLoss& loss = options.loss;
  out->mean_covariance = sandwich_covariance(
      in, out->rotation, [&](double r) { return loss_derivatives(loss, r * r).omega; },
      [&](double r) { return loss_derivatives(loss, r * r).omega_prime_over_r; }, false);
  // Under tls and Tukey's biweight a sample beyond the scale has no influence:
  // the scale itself separates inliers from outliers.
  const bool redescends_to_zero =
      loss.kind == LossKind::truncated_least_squares || loss.kind == LossKind::tukey;
  const double threshold = options.outlier_threshold_rad > 0 ? options.outlier_threshold_rad
                           : redescends_to_zero              ? loss.scale
                                                             : 3.0 * loss.scale;
  const std::size_t n = in.samples().size();
  out->robust_weights.resize(n);
  out->outlier_flags.assign(n, false);
  out->outlier_indices.clear();
  std::vector<bool> inlier(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = out->residuals_rad[i];
    out->robust_weights[i] = irls_weight(loss, r * r);
    if (r > threshold) {
      out->outlier_flags[i] = true;
      out->outlier_indices.push_back(i);
    } else {
      inlier[i] = in.weight(i) > 0;
    }
  }
  // The eigengap and the ball of every sample of positive weight, as for every other mean ...
  out->uniqueness.eigengap = relative_eigengap(in);
  apply_ball(enclosing_radius(in, out->rotation, {}, &out->residuals_rad), &out->uniqueness, false);
  // ... and the robust rule for `unique`.
  robust_uniqueness(in, loss, threshold, inlier, out);
}

}  // namespace detail
}  // namespace average
}  // namespace rotkit
