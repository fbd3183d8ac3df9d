// Input checks, residual statistics and the uniqueness ball shared by every mean.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>
#include <type_traits>
#include <utility>

#include <Eigen/Eigenvalues>

#include "m_estimator.h"
#include "simd_lanes.h"
#include "mean_internal.h"
#include "rotkit/core/detail/loss_slope.h"
#include "rotkit/core/detail/residual_kernels.h"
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
  out.keep_residuals = options.keep_residuals;
  // Weights first (a pass over the weights, not the samples): checked, then
  // divided by the largest (see Prepared), so that the one pass over the
  // samples below can form K with the scaled weights.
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
  } else {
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
  }
  // The one pass over the samples: the unit-norm rule and K = sum w q q^T.
  // | |q| - 1 | <= tol  <=>  (1 - tol)^2 <= |q|^2 <= (1 + tol)^2; the zero
  // quaternion always fails the lower bound.
  const double tol = options.unit_norm_tolerance + kNormRoundingSlack;
  const double low_sq = tol < 1 ? (1 - tol) * (1 - tol) : std::numeric_limits<double>::min();
  // Capped so that an overflowed |q|^2 (components beyond 1e154) is never "in range".
  const double high_sq = std::min((1 + tol) * (1 + tol), std::numeric_limits<double>::max());
  // K as a full 4x4 outer-product sum: Eigen vectorizes q q^T column by
  // column, which beats the 10 scalar products of the upper triangle.
  Eigen::Matrix4d k = Eigen::Matrix4d::Zero();
  // A sample off unit norm by more than rounding (rare) is handled out of the
  // loop: a call inside it made GCC keep the 4x4 sum in memory, a load and a
  // store per column and sample (4.4 against 1.6 ns per sample).
  const auto normalize_slowly = [&](std::size_t i) -> Eigen::Vector4d {
    const Eigen::Vector4d q = samples[i].coeffs();
    const double norm_sq = q.squaredNorm();
    Eigen::Quaterniond unit;
    if (!(norm_sq >= low_sq && norm_sq <= high_sq)) {  // NaN fails too
      unit = checked_unit_sample(samples[i], options.unit_norm_tolerance, m + ": samples[" + std::to_string(i) + "]");
    } else {
      unit.coeffs() = q / std::sqrt(norm_sq);
    }
    if (!out.use_copy) {
      out.normalized_copy.assign(samples.data(), samples.data() + samples.size());
      out.use_copy = true;
    }
    out.normalized_copy[i] = unit;
    return unit.coeffs();
  };
  const Eigen::Quaterniond* data = samples.data();
  const std::size_t count = samples.size();
  const double* scaled = out.unit_weights ? nullptr : out.scaled_weights.data();
  simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
    Eigen::Matrix4d sum = Eigen::Matrix4d::Zero();
    std::size_t i = 0;
    while (i < count) {
      // The run of samples of unit norm to rounding, summed in registers.
      Eigen::Matrix4d run = Eigen::Matrix4d::Zero();
      for (; i < count; ++i) {
        const Eigen::Vector4d q = data[i].coeffs();
        if (!(std::abs(q.squaredNorm() - 1.0) <= kUnitNormToRounding)) break;  // NaN breaks too
        if (scaled) {
          run.noalias() += (scaled[i] * q) * q.transpose();
        } else {
          run.noalias() += q * q.transpose();
        }
      }
      sum += run;
      if (i < count) {
        const Eigen::Vector4d q = normalize_slowly(i);
        sum.noalias() += ((scaled ? scaled[i] : 1.0) * q) * q.transpose();
        ++i;
      }
    }
    k = sum;
  });
  // Exactly symmetric (the two triangles are the same products, but keep
  // the eigensolver's input free of any doubt).
  out.k = 0.5 * (k + k.transpose());
  return out;
}

double relative_eigengap(const Prepared& in) {
  double gap = 0;
  dominant_eigenvector(in.k, in.weight_sum, &gap);
  return gap;
}

Eigen::Quaterniond quaternion_mean(const Prepared& in, double* relative_gap) {
  return dominant_eigenvector(in.k, in.weight_sum, relative_gap);
}

double ball_lower_bound_from_moments(const Prepared& in) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(in.k, Eigen::EigenvaluesOnly);
  const double top = std::min(1.0, std::max(0.0, solver.eigenvalues()[3] / in.weight_sum));
  return 2.0 * std::acos(std::sqrt(top));
}

namespace {

// The smallest-ball search of one set of samples (all of positive weight, or
// those of a mask) in the one ball pass. Every radius it reports is measured:
// max_i theta(c, R_i) = 2 acos(min_i |c . q_i|) for a center c fixed before
// the pass (a ball about c of that radius holds every sample: sound upper
// bound), and for c = R_f, itself a sample, half of it is a sound lower bound
// (theta(R_f, R_i) <= theta(R_f, c*) + theta(c*, R_i) <= 2 r* for the center c*
// of any ball of radius r* holding them).
//
// The centers: the mean m (its radius D = theta(m, R_f) is known from the
// statistics pass, R_f its farthest sample), then candidates fixed before the
// pass, in the spirit of Badoiu and Clarkson's core sets ("Smaller core-sets
// for balls", SODA 2003: the smallest ball of a few extreme points nearly
// holds them all): the kCoreSet samples farthest from m (a scan of
// residuals_rad, not of the samples) are the core set; Badoiu-Clarkson steps
// on those few (move 1/(k+1) of the way to the farthest, no pass over the
// samples) give a center c_S; the candidates are points of the geodesics from
// m toward c_S (t = 1/4 .. 1) and toward R_f (s = D j / 14, j = 1 .. 7, up
// to the midpoint of m and R_f). All are measured against every sample in the
// one pass; where none brings the radius below pi/2, the bounds say how far
// the answer is from decided.
constexpr std::size_t kCoreSet = 16;
constexpr int kCoreSetSteps = 200;
constexpr int kTowardCoreSet = 4;
constexpr int kTowardFarthest = 7;
constexpr int kBallCandidates = kTowardCoreSet + kTowardFarthest;
constexpr int kBallCenters = kBallCandidates + 1;  // plus the anchor R_f
using CenterMatrix = Eigen::Matrix<double, kBallCenters, 4>;
using CenterVector = Eigen::Matrix<double, kBallCenters, 1>;

struct BallProbe {
  const std::vector<bool>* include = nullptr;  // nullptr: every sample of positive weight
  bool active = false;                         // needs the pass (its mean's ball is not enough)
  double mean_radius = 0;                      // D
  double lower = 0;                            // lower bound known before the pass
  CenterMatrix centers;                        // rows: candidates, then the anchor R_f
  CenterVector min_abs_dot = CenterVector::Ones();
};

// Sets up `probe` for the samples it includes (`include`, nullptr: all of
// positive weight), from the mean, their largest residual D, the sample R_f
// at that distance and their residuals.
void setup_probe(const Prepared& in, const Eigen::Quaterniond& mean, std::size_t farthest, double mean_radius,
                 double lower, const PassResiduals& residuals, const std::vector<bool>* include,
                 BallProbe* probe) {
  probe->include = include;
  probe->mean_radius = mean_radius;
  probe->lower = lower;
  // No pass when the mean's own ball is within pi/2, nor when the lower bound
  // known beforehand already excludes every ball below pi/2 (readings spread
  // over the whole group: the bound from K decides, no search can change it).
  probe->active = !(mean_radius < kHalfPi - kBallMarginRad) && !(lower >= kHalfPi - kBallMarginRad) &&
                  farthest != PassSummary::npos;
  if (!probe->active) return;
  // The core set: the kCoreSet largest residuals (kept sorted, descending).
  std::vector<std::pair<double, std::size_t>> core;
  core.reserve(kCoreSet + 1);
  // Over a superset of the kCoreSet largest, in index order: the same core
  // set as a scan of every sample (a sample left out is below all of them).
  residuals.for_each_top(kCoreSet, include, [&](std::size_t i, double r) {
    if (core.size() == kCoreSet && !(r > core.back().first)) return;
    auto at = std::upper_bound(core.begin(), core.end(), std::make_pair(r, i),
                               [](const auto& a, const auto& b) { return a.first > b.first; });
    core.insert(at, {r, i});
    if (core.size() > kCoreSet) core.pop_back();
  });
  auto radius_over_core = [&](const Eigen::Quaterniond& c, std::size_t* far) {
    double best = -1;
    for (const auto& p : core) {
      const double d = 2.0 * std::acos(std::min(1.0, std::abs(c.coeffs().dot(in.samples()[p.second].coeffs()))));
      if (d > best) {
        best = d;
        *far = p.second;
      }
    }
    return best;
  };
  Eigen::Quaterniond c = mean, core_center = mean;
  std::size_t far = farthest;
  double core_radius = radius_over_core(c, &far);
  for (int k = 1; k <= kCoreSetSteps; ++k) {
    const Eigen::Vector3d toward = residual(c.conjugate(), in.samples()[far]);
    c = c * so3::exp_quat(Eigen::Vector3d(toward / (k + 1.0)));
    c.normalize();
    const double r = radius_over_core(c, &far);
    if (r < core_radius) {
      core_radius = r;
      core_center = c;
    }
  }
  const Eigen::Vector3d to_core = residual(mean.conjugate(), core_center);
  int row = 0;
  for (int j = 1; j <= kTowardCoreSet; ++j) {
    Eigen::Quaterniond candidate = mean * so3::exp_quat(Eigen::Vector3d(to_core * (j / double(kTowardCoreSet))));
    candidate.normalize();
    probe->centers.row(row++) = candidate.coeffs().transpose();
  }
  const Eigen::Quaterniond& far_sample = in.samples()[farthest];
  const Eigen::Vector3d toward = residual(mean.conjugate(), far_sample);
  const double d = toward.norm();
  const Eigen::Vector3d unit = d > 0 ? Eigen::Vector3d(toward / d) : Eigen::Vector3d::UnitX();
  for (int j = 1; j <= kTowardFarthest; ++j) {
    const double step = mean_radius * j / (2.0 * kTowardFarthest);
    Eigen::Quaterniond candidate = mean * so3::exp_quat(Eigen::Vector3d(step * unit));
    candidate.normalize();
    probe->centers.row(row++) = candidate.coeffs().transpose();
  }
  probe->centers.row(kBallCandidates) = far_sample.coeffs().transpose();
}

// Bounds from a probe after the pass (or without one).
BallBounds probe_bounds(const BallProbe& probe) {
  BallBounds b;
  b.upper = probe.mean_radius;
  b.lower = probe.lower;
  if (!probe.active) return b;
  for (int j = 0; j < kBallCenters; ++j) {
    // min |c . q| in [0, 1] up to rounding; the radius of c's ball.
    const double radius = 2.0 * std::acos(std::min(1.0, probe.min_abs_dot[j]));
    if (j < kBallCandidates) {
      b.upper = std::min(b.upper, radius);
    } else {
      b.upper = std::min(b.upper, radius);  // the anchor is a center too
      b.lower = std::max(b.lower, 0.5 * radius);
    }
  }
  return b;
}

// The ball pass: every active probe's minima in one pass over the samples,
// and `per_sample(i)` for every sample of positive weight (the robust means'
// cut-locus test rides on it). Dot products only: 4 multiply-adds per center.
template <typename PerSample>
void ball_pass(const Prepared& in, BallProbe* probes, int probe_count, PerSample&& per_sample) {
  simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
    const SampleSpan samples = in.samples();
    for (int p = 0; p < probe_count; ++p) {
      BallProbe& probe = probes[p];
      if (!probe.active) continue;
      CenterVector mins = CenterVector::Constant(std::numeric_limits<double>::infinity());
      const CenterMatrix c = probe.centers;
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (in.weight(i) == 0 || (probe.include && !(*probe.include)[i])) continue;
        const CenterVector dots = c * samples[i].coeffs();
        mins = mins.cwiseMin(dots.cwiseAbs());
      }
      probe.min_abs_dot = mins;
    }
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (in.weight(i) != 0) per_sample(i);
    }
  });
}

struct NoPerSample {
  void operator()(std::size_t) const {}
};

// The reason of a ball that was not shown to be within pi/2.
std::string ball_reason(const char* who, const BallBounds& b) {
  const std::string upper = format_number(b.upper * kDegreesPerRadian);
  const std::string lower = format_number(b.lower * kDegreesPerRadian);
  if (b.lower >= kHalfPi - kBallMarginRad) {
    return std::string(who) + " do not lie in any geodesic ball of radius less than 90 degrees (every ball holding them "
           "has a radius of at least " + lower + " degrees; smallest found: " + upper + " degrees)";
  }
  return std::string(who) + " were not shown to lie in a geodesic ball of radius less than 90 degrees: the smallest "
         "ball found in one pass has a radius of " + upper + " degrees, and no ball holding them is smaller than " +
         lower + " degrees (undecided in between; the exact smallest ball was not searched)";
}

void set_ball(const BallBounds& b, UniquenessDiagnosis* u, bool ball_decides_uniqueness) {
  u->enclosing_radius_rad = b.upper;
  u->within_uniqueness_ball = b.upper < kHalfPi - kBallMarginRad;
  if (u->within_uniqueness_ball) return;
  if (ball_decides_uniqueness) u->unique = false;
  if (!u->reason.empty()) u->reason += "; ";
  u->reason += ball_reason("the samples", b) +
               ", the condition for a unique geodesic mean (Hartley et al., IJCV 2013)";
}

}  // namespace

void decide_ball(const Prepared& in, const MeanResult& stats, const PassSummary& summary, UniquenessDiagnosis* u,
                 bool ball_decides_uniqueness) {
  BallProbe probe;
  const double lower = ball_lower_bound_from_moments(in);
  setup_probe(in, stats.rotation, summary.farthest, stats.max_residual_rad, lower,
              PassResiduals(in, stats, summary), nullptr, &probe);
  if (probe.active) ball_pass(in, &probe, 1, NoPerSample{});
  set_ball(probe_bounds(probe), u, ball_decides_uniqueness);
}


Eigen::Vector3d weighted_residual_sum(const Eigen::Quaterniond& m_conj, const Prepared& in) {
  // With AVX2 + FMA, core's 4-lane kernel (no branch, no libm call) is faster
  // than the fused loop below (measured by rotkit_bench_average_speed, Karcher
  // per update); without it the fused loop's Cephes rational is the faster.
  if (simd::use_avx2_fma()) {
    const SampleSpan samples = in.samples();
    return rotkit::detail::residual_sums(m_conj, samples.data(), samples.size(),
                                         in.unit_weights ? nullptr : in.weights().data())
        .rotvec_sum;
  }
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

std::size_t farthest_sample(const Prepared& in, const PassResiduals& residuals, const std::vector<bool>* include) {
  std::size_t best = PassSummary::npos;
  if (const double* values = residuals.values()) {
    // The stored residuals scanned directly: the same first largest as the
    // top-1 below, without a std::function call per sample (on uniform
    // input, where the ball needs the farthest sample, that call cost
    // ~1.5 ns per sample of the statistics pass). Residuals are >= 0, so
    // -1 makes the first wanted sample the start.
    double largest = -1;
    const std::size_t n = in.samples().size();
    for (std::size_t i = 0; i < n; ++i) {
      if (values[i] > largest && in.weight(i) != 0 && (!include || (*include)[i])) {
        best = i;
        largest = values[i];
      }
    }
    return best;
  }
  double largest = 0;
  residuals.for_each_top(1, include, [&](std::size_t i, double r) {
    if (best == PassSummary::npos || r > largest) {
      best = i;
      largest = r;
    }
  });
  (void)in;
  return best;
}

namespace {

// The median's histogram: bins by the leading bits of the double theta (11
// exponent bits and the top 7 of the mantissa), which order positive doubles
// exactly as their values, so bins hold consecutive ranks; each bin spans a
// relative width of at most 1/128 of its values, whatever the spread (1e-7 rad
// or pi), in one fixed table of ~5,400 bins. theta < 2^-40 shares bin 0.
constexpr int kMedianMantissaBits = 7;
constexpr int kMedianShift = 52 - kMedianMantissaBits;
constexpr double kMedianFloor = 0x1p-40;
std::uint64_t double_bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
const std::uint64_t kMedianFloorKey = double_bits(kMedianFloor) >> kMedianShift;
const std::size_t kMedianBins = static_cast<std::size_t>((double_bits(4.0) >> kMedianShift) - kMedianFloorKey + 1);
inline std::size_t median_bin(double theta) {
  if (!(theta >= kMedianFloor)) return 0;
  return static_cast<std::size_t>((double_bits(theta) >> kMedianShift) - kMedianFloorKey) + 1;
}
// The samples of bins [a, b] (a <= b) as one unsigned compare of the
// double's bits (bins are its leading bits): a <= median_bin(theta) <= b
// exactly when bits(theta) - lo < width, for a >= 1 (bin 0 also holds -0,
// NaN and everything below kMedianFloor, so it keeps median_bin). One
// compare, not theta >= lo && theta < hi: at the median the first of those
// is a coin toss per sample, and its mispredicted branch cost ~4 ns per
// sample at 10^6.
struct BinRange {
  std::uint64_t lo, width;
  bool holds(double theta) const { return double_bits(theta) - lo < width; }
};
inline BinRange bin_range(std::size_t a, std::size_t b) {
  const std::uint64_t lo = static_cast<std::uint64_t>(a - 1 + kMedianFloorKey) << kMedianShift;
  const std::uint64_t hi = static_cast<std::uint64_t>(b + kMedianFloorKey) << kMedianShift;
  return {lo, hi - lo};
}
// The first i in [start, n) whose values[i] lies in `range` (n if none).
// A median's bins hold ~1% of the samples, so the scan is nearly all misses:
// 8 values per test with AVX2 (the unsigned compare bits - lo < width as a
// signed one of both sides with the sign bit flipped), where the scalar loop
// with its branch per value cost ~0.7 ns per sample at 10^6 (perf: a third
// of the statistics pass beyond the kernel); at memory speed it is ~0.2.
#if ROTKIT_SIMD_HAVE_AVX2_FMA
ROTKIT_SIMD_TARGET_AVX2_FMA std::size_t next_in_range_avx2(const double* values, std::size_t start, std::size_t n,
                                                           BinRange range) {
  const __m256i flip = _mm256_set1_epi64x(static_cast<long long>(std::uint64_t{1} << 63));
  const __m256i lo = _mm256_set1_epi64x(static_cast<long long>(range.lo));
  const __m256i width = _mm256_xor_si256(_mm256_set1_epi64x(static_cast<long long>(range.width)), flip);
  std::size_t i = start;
  for (; i + 8 <= n; i += 8) {
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(values + i));
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(values + i + 4));
    const __m256i in_a = _mm256_cmpgt_epi64(width, _mm256_xor_si256(_mm256_sub_epi64(a, lo), flip));
    const __m256i in_b = _mm256_cmpgt_epi64(width, _mm256_xor_si256(_mm256_sub_epi64(b, lo), flip));
    const int mask = _mm256_movemask_pd(_mm256_castsi256_pd(in_a)) | (_mm256_movemask_pd(_mm256_castsi256_pd(in_b)) << 4);
    if (mask != 0) return i + static_cast<std::size_t>(__builtin_ctz(static_cast<unsigned>(mask)));
  }
  for (; i < n; ++i) {
    if (range.holds(values[i])) return i;
  }
  return n;
}
#endif
std::size_t next_in_range(const double* values, std::size_t start, std::size_t n, BinRange range) {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx2_fma()) return next_in_range_avx2(values, start, n, range);
#endif
  for (std::size_t i = start; i < n; ++i) {
    if (range.holds(values[i])) return i;
  }
  return n;
}

// Below this many samples a copy and a selection (or sort) beat the histogram.
constexpr std::size_t kMedianHistogramMin = 4096;

#if ROTKIT_SIMD_HAVE_AVX2_FMA
// samples_in_bins' scan, 16 bins at a time (one compare per bin value and a
// mask; the loop of one test per sample took ~1.4 ns per sample, 6% of a
// chordal mean's whole call at 10^6 readings); returns where it stopped (a
// multiple of 16).
ROTKIT_SIMD_TARGET_AVX2_FMA std::size_t samples_in_bins_avx2(const Prepared& in, const std::uint16_t* bins,
                                                             std::size_t n, std::uint16_t a, std::uint16_t b,
                                                             std::vector<std::size_t>* at) {
  const __m256i va = _mm256_set1_epi16(static_cast<short>(a)), vb = _mm256_set1_epi16(static_cast<short>(b));
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bins + i));
    // Two mask bits per 2-byte bin: the lower one marks it.
    unsigned mask = static_cast<unsigned>(
                        _mm256_movemask_epi8(_mm256_or_si256(_mm256_cmpeq_epi16(x, va), _mm256_cmpeq_epi16(x, vb)))) &
                    0x55555555u;
    for (; mask != 0; mask &= mask - 1) {
      const std::size_t j = i + static_cast<std::size_t>(__builtin_ctz(mask)) / 2;
      if (in.weight(j) != 0) at->push_back(j);
    }
  }
  return i;
}
#endif

// The samples of positive weight whose bin is `a` or `b`, in index order
// (a scan of the 2-byte bins, not of the samples).
std::vector<std::size_t> samples_in_bins(const Prepared& in, const std::uint16_t* bins, std::size_t a,
                                         std::size_t b) {
  std::vector<std::size_t> at;
  const std::size_t n = in.samples().size();
  std::size_t i = 0;
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  // Bins are stored in 2 bytes (a bin number beyond them matches none).
  if (simd::use_avx2_fma() && a <= 0xFFFF && b <= 0xFFFF) {
    i = samples_in_bins_avx2(in, bins, n, static_cast<std::uint16_t>(a), static_cast<std::uint16_t>(b), &at);
  }
#endif
  for (; i < n; ++i) {
    if ((bins[i] == a || bins[i] == b) && in.weight(i) != 0) at.push_back(i);
  }
  return at;
}

// theta[j] = pass_residual(m_conj, samples[at[j]]), bitwise (core's kernel
// gives each sample the same result whatever its position in the batch). The
// samples are scattered over the whole input (one cache line each, ~1% of
// them for the median's bins), so one at a time each is a DRAM miss the core
// waits for (~300 ns each measured at 1e6 samples, 2 ns per sample of the
// whole call); copied into a chunk with prefetches kPrefetchAhead samples
// ahead, the misses overlap, and the kernel runs 4 lanes at a time.
void pass_residuals_at(const Eigen::Quaterniond& m_conj, SampleSpan samples, const std::vector<std::size_t>& at,
                       double* theta) {
  constexpr std::size_t kPrefetchAhead = 16;
  alignas(64) Eigen::Quaterniond gathered[kResidualChunk];
  alignas(64) double rotvecs[3 * kResidualChunk];
  const Eigen::Quaterniond* data = samples.data();
  for (std::size_t first = 0; first < at.size(); first += kResidualChunk) {
    const std::size_t len = std::min(kResidualChunk, at.size() - first);
    for (std::size_t k = 0; k < len; ++k) {
#if defined(__GNUC__) || defined(__clang__)
      if (first + k + kPrefetchAhead < at.size()) __builtin_prefetch(data + at[first + k + kPrefetchAhead]);
#endif
      gathered[k] = data[at[first + k]];
    }
    rotkit::detail::residual_rotvecs(m_conj, gathered, len, rotvecs, theta + first);
    for (std::size_t k = 0; k < len; ++k) theta[first + k] = std::min(theta[first + k], kPiRad);
  }
}

// The weighted median rule on (theta, w) pairs sorted by theta, with the
// cumulative weight before them: the smallest theta whose cumulative weight
// reaches half; when it lands exactly on half, the midpoint with the next one.
double weighted_median_of_sorted(const std::vector<std::pair<double, double>>& sorted, double before, double half) {
  double cumulative = before;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    cumulative += sorted[k].second;
    if (cumulative >= half) {
      if (cumulative == half && k + 1 < sorted.size()) return 0.5 * (sorted[k].first + sorted[k + 1].first);
      return sorted[k].first;
    }
  }
  return sorted.back().first;  // rounding kept the sum just below half
}

// Median of the residuals of positive weight (equal_weights: the mean of the
// two middle values for an even count; otherwise the weighted rule above).
// `counts` / `bin_weights`: the histogram of the statistics pass (empty below
// kMedianHistogramMin samples).
// `values`: the residuals, or null with `bins` (the pass kept each sample's
// bin instead): then the samples of the one or two bins selected are
// recomputed (pass_residual, bitwise the pass's values), the rest never read.
double residual_median(const Prepared& in, const double* values, const std::uint16_t* bins,
                       const Eigen::Quaterniond& m_conj, bool equal_weights, std::size_t count,
                       const std::vector<std::uint32_t>& counts, const std::vector<double>& bin_weights) {
  const std::size_t n = in.samples().size();
  if (counts.empty()) {  // small: copy and select
    if (equal_weights) {
      std::vector<double> v;
      v.reserve(count);
      for (std::size_t i = 0; i < n; ++i) {
        if (in.weight(i) != 0) v.push_back(values[i]);
      }
      const std::size_t lower_rank = (count - 1) / 2, upper_rank = count / 2;
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lower_rank), v.end());
      const double lower = v[lower_rank];
      const double upper =
          upper_rank == lower_rank ? lower : *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(upper_rank), v.end());
      return 0.5 * (lower + upper);
    }
    std::vector<std::pair<double, double>> positive;
    positive.reserve(count);
    for (std::size_t i = 0; i < n; ++i) {
      if (in.weight(i) != 0) positive.emplace_back(values[i], in.weight(i));
    }
    std::sort(positive.begin(), positive.end());
    return weighted_median_of_sorted(positive, 0.0, 0.5 * in.weight_sum);
  }
  if (equal_weights) {
    const std::size_t lower_rank = (count - 1) / 2, upper_rank = count / 2;  // equal for odd counts
    // The bins holding the two ranks, and how many values precede the first.
    std::size_t lower_bin = 0, before = 0;
    while (before + counts[lower_bin] <= lower_rank) before += counts[lower_bin++];
    std::size_t upper_bin = lower_bin, upper_before = before;
    while (upper_before + counts[upper_bin] <= upper_rank) upper_before += counts[upper_bin++];
    std::vector<double> selected;
    if (values) {
      // The bins between the two hold no sample of positive weight (the
      // ranks are consecutive), so the value range of [lower_bin, upper_bin]
      // selects the same samples as the two bins: one compare per sample
      // first, the weight only for the ~1% in range.
      selected.reserve(counts[lower_bin] + (upper_bin != lower_bin ? counts[upper_bin] : 0));
      if (lower_bin == 0) {
        for (std::size_t i = 0; i < n; ++i) {
          const std::size_t b = median_bin(values[i]);
          if ((b == lower_bin || b == upper_bin) && in.weight(i) != 0) selected.push_back(values[i]);
        }
      } else {
        const BinRange range = bin_range(lower_bin, upper_bin);
        for (std::size_t i = next_in_range(values, 0, n, range); i < n; i = next_in_range(values, i + 1, n, range)) {
          if (in.weight(i) != 0) selected.push_back(values[i]);
        }
      }
    } else {
      const std::vector<std::size_t> at = samples_in_bins(in, bins, lower_bin, upper_bin);
      selected.resize(at.size());
      pass_residuals_at(m_conj, in.samples(), at, selected.data());
    }
    // Ranks within `selected`: it starts at global rank `before`, and the
    // upper bin (if different) follows the lower one directly in rank.
    const auto lower_at = selected.begin() + static_cast<std::ptrdiff_t>(lower_rank - before);
    std::nth_element(selected.begin(), lower_at, selected.end());
    const double lower = *lower_at;
    const double upper = upper_rank == lower_rank ? lower : *std::min_element(lower_at + 1, selected.end());
    return 0.5 * (lower + upper);
  }
  // Weighted: the bin where the cumulative weight (summed bin by bin) first
  // reaches half, and the next non-empty bin (the "next value" of an exact
  // tie); only their pairs are sorted. The cumulative sums differ from a full
  // sort's only in the order of the additions: an exact tie at half is decided
  // the same whenever the scaled weights sum exactly (integer weights whose
  // largest is a power of two, say), and otherwise to rounding either way.
  const double half = 0.5 * in.weight_sum;
  std::size_t b = 0;
  double before = 0;
  while (b + 1 < kMedianBins && !(before + bin_weights[b] >= half)) before += bin_weights[b++];
  std::size_t next = b + 1;
  while (next < kMedianBins && counts[next] == 0) ++next;
  std::vector<std::pair<double, double>> selected;
  if (values) {
    // As above: the bins between b and next hold no sample of positive weight.
    selected.reserve(counts[b] + (next < kMedianBins ? counts[next] : 0));
    if (b == 0) {
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t k = median_bin(values[i]);
        if ((k == b || k == next) && in.weight(i) != 0) selected.emplace_back(values[i], in.weight(i));
      }
    } else {
      const BinRange range = bin_range(b, std::min(next, kMedianBins - 1));
      for (std::size_t i = next_in_range(values, 0, n, range); i < n; i = next_in_range(values, i + 1, n, range)) {
        if (in.weight(i) != 0) selected.emplace_back(values[i], in.weight(i));
      }
    }
  } else {
    const std::vector<std::size_t> at = samples_in_bins(in, bins, b, next);
    std::vector<double> theta(at.size());
    pass_residuals_at(m_conj, in.samples(), at, theta.data());
    selected.reserve(at.size());
    for (std::size_t j = 0; j < at.size(); ++j) selected.emplace_back(theta[j], in.weight(at[j]));
  }
  std::sort(selected.begin(), selected.end());
  return weighted_median_of_sorted(selected, before, half);
}

}  // namespace

namespace {
// The block a thread keeps between passes (PassBins).
struct KeptBins {
  std::unique_ptr<std::uint16_t[]> storage;
  std::size_t capacity = 0;
};
thread_local KeptBins kept_bins;
}  // namespace

void PassBins::allocate(std::size_t n) {
  release();
  if (n == 0) return;
  if (kept_bins.capacity >= n) {
    storage_ = std::move(kept_bins.storage);
    capacity_ = std::exchange(kept_bins.capacity, 0);
  } else {
    storage_.reset(new std::uint16_t[n]);  // default-initialized: not zero-filled
    capacity_ = n;
  }
  size_ = n;
}

void PassBins::release() noexcept {
  if (storage_ && capacity_ <= kMaxKeptSamples && capacity_ > kept_bins.capacity) {
    kept_bins.storage = std::move(storage_);
    kept_bins.capacity = capacity_;
  }
  storage_.reset();
  capacity_ = size_ = 0;
}

double pass_residual(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond& q) {
  double rotvec[3], theta;
  rotkit::detail::residual_rotvecs(m_conj, &q, 1, rotvec, &theta);
  return std::min(theta, kPiRad);
}

PassResiduals::PassResiduals(const Prepared& in, const MeanResult& stats, const PassSummary& summary)
    : in_(in), m_conj_(summary.m_conj) {
  if (!stats.residuals_rad.empty()) {
    values_ = stats.residuals_rad.data();
  } else if (!summary.small_residuals.empty()) {
    values_ = summary.small_residuals.data();
  } else if (!summary.bins.empty()) {
    bins_ = summary.bins.data();
  }
}

bool PassResiduals::may_reach(std::size_t i, double x) const {
  return !bins_ || bins_[i] >= median_bin(x);
}

void PassResiduals::for_each_top(std::size_t k, const std::vector<bool>* include,
                                 const std::function<void(std::size_t, double)>& f) const {
  const std::size_t n = in_.samples().size();
  auto wanted = [&](std::size_t i) { return in_.weight(i) != 0 && (!include || (*include)[i]); };
  if (!bins_) {
    if (!values_) return;  // no samples
    for (std::size_t i = 0; i < n; ++i) {
      if (wanted(i)) f(i, values_[i]);
    }
    return;
  }
  // The wanted samples' bins from the top until they hold k: every sample
  // of a lower bin is below all of those (bins order the residuals).
  std::vector<std::uint32_t> counts(kMedianBins, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (wanted(i)) ++counts[bins_[i]];
  }
  std::size_t lowest = kMedianBins, held = 0;
  while (lowest > 0 && held < k) held += counts[--lowest];
  for (std::size_t i = 0; i < n; ++i) {
    if (bins_[i] >= lowest && wanted(i)) f(i, pass_residual(m_conj_, in_.samples()[i]));
  }
}

void PassResiduals::for_each_upto(double hi, const std::function<void(std::size_t, double)>& f) const {
  const std::size_t n = in_.samples().size();
  if (!bins_) {
    if (!values_) return;
    for (std::size_t i = 0; i < n; ++i) {
      if (in_.weight(i) != 0 && values_[i] <= hi) f(i, values_[i]);
    }
    return;
  }
  const std::size_t top = median_bin(hi);  // theta <= hi implies bin(theta) <= bin(hi)
  for (std::size_t i = 0; i < n; ++i) {
    if (bins_[i] <= top && in_.weight(i) != 0) f(i, pass_residual(m_conj_, in_.samples()[i]));
  }
}

std::size_t PassResiduals::smallest(double* theta) const {
  const std::size_t n = in_.samples().size();
  std::size_t lowest = kMedianBins;
  if (bins_) {
    for (std::size_t i = 0; i < n; ++i) {
      if (in_.weight(i) != 0) lowest = std::min<std::size_t>(lowest, bins_[i]);
    }
  }
  std::size_t best = PassSummary::npos;
  for (std::size_t i = 0; i < n; ++i) {
    if (in_.weight(i) == 0 || (bins_ && bins_[i] != lowest) || (!bins_ && !values_)) continue;
    const double r = at(i);
    if (best == PassSummary::npos || r < *theta) {
      best = i;
      *theta = r;
    }
  }
  return best;
}

namespace {

#if ROTKIT_SIMD_HAVE_AVX2_FMA
// fill_statistics' work on samples [0, len4) of a chunk (len4 a multiple of
// 4), 4 at a time, in ONE loop over the kernel's output (a separate scalar
// loop for the histogram, then this one for the sums, read the chunk twice
// and cost ~1 ns per sample more), theta as core's kernel gives it: sum w e
// e^T (6; sum w |e|^2 is its trace), the max of theta over w > 0, and the median's
// histogram: each sample's bin (median_bin, from the double's bits: exponent
// and top mantissa bits, 0 below kMedianFloor), its count and weight over
// w > 0, the bin stored per sample when `bin_of_sample` (0 for w = 0).
// w null: all 1. The sums are added lane by lane in the order of the scalar
// loop's chunks, so results do not depend on the histogram being kept.
struct ScatterSums {
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0, max = 0;
  bool equal_weights = true;  // every positive w is 1
};
// Compiled apart for weights or none and with the histogram or without, so
// each loop holds only its own accumulators in the 16 AVX2 registers (one
// loop with runtime tests spilled three of them and ran at the latency of a
// store and reload per block); sum w |e|^2 is the trace of sum w e e^T, not
// a sum of its own.
template <bool kWeighted, bool kHistogram>
ROTKIT_SIMD_TARGET_AVX2_FMA void chunk_lanes_avx2_impl(const double* ex_in, const double* ey_in, const double* ez_in,
                                                       double* theta, const double* w, std::size_t len4,
                                                       std::uint32_t* counts, double* bin_weights,
                                                       std::uint16_t* bin_of_sample, ScatterSums* out) {
  SymmetricLanes scatter = zero_symmetric_lanes();
  const __m256d zero = _mm256_setzero_pd();
  __m256d mx = zero, unequal = zero;
  alignas(32) std::uint64_t bin[4];
  for (std::size_t k = 0; k < len4; k += 4) {
    // The rotation vectors as arrays (core's residual_rotvecs_soa): plain loads, no transpose.
    const __m256d ex = _mm256_load_pd(ex_in + k), ey = _mm256_load_pd(ey_in + k), ez = _mm256_load_pd(ez_in + k);
    // theta in [0, fl(pi)] as core's kernel gives it (tested there): no clamp.
    const __m256d r = _mm256_loadu_pd(theta + k);
    if (kWeighted) {
      const __m256d wk = _mm256_loadu_pd(w + k);
      add_outer(&scatter, _mm256_mul_pd(wk, ex), _mm256_mul_pd(wk, ey), _mm256_mul_pd(wk, ez), ex, ey, ez);
      const __m256d positive = _mm256_cmp_pd(wk, zero, _CMP_GT_OQ);
      mx = _mm256_max_pd(mx, _mm256_and_pd(r, positive));
      unequal = _mm256_or_pd(unequal, _mm256_and_pd(positive, _mm256_cmp_pd(wk, _mm256_set1_pd(1.0), _CMP_NEQ_UQ)));
    } else {
      add_outer(&scatter, ex, ey, ez, ex, ey, ez);
      mx = _mm256_max_pd(mx, r);
    }
    if (kHistogram) {
      // bin = (bits >> shift) - floor_key + 1 for theta >= kMedianFloor, else 0.
      const __m256i key = _mm256_sub_epi64(_mm256_srli_epi64(_mm256_castpd_si256(r), kMedianShift),
                                           _mm256_set1_epi64x(static_cast<long long>(kMedianFloorKey) - 1));
      const __m256i in_range = _mm256_castpd_si256(_mm256_cmp_pd(r, _mm256_set1_pd(kMedianFloor), _CMP_GE_OQ));
      _mm256_store_si256(reinterpret_cast<__m256i*>(bin), _mm256_and_si256(key, in_range));
      if (!kWeighted) {
        ++counts[bin[0]];
        ++counts[bin[1]];
        ++counts[bin[2]];
        ++counts[bin[3]];
        if (bin_of_sample) {
          for (int j = 0; j < 4; ++j) bin_of_sample[k + static_cast<std::size_t>(j)] = static_cast<std::uint16_t>(bin[j]);
        }
      } else {
        for (int j = 0; j < 4; ++j) {
          const std::size_t i = k + static_cast<std::size_t>(j);
          const bool positive = w[i] != 0;
          counts[bin[j]] += positive;
          bin_weights[bin[j]] += w[i];  // + 0 for w = 0
          if (bin_of_sample) bin_of_sample[i] = positive ? static_cast<std::uint16_t>(bin[j]) : 0;
        }
      }
    }
  }
  store_lane_sums(scatter, out);
  alignas(32) double m[4];
  _mm256_store_pd(m, mx);
  out->max = std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
  out->equal_weights = _mm256_movemask_pd(unequal) == 0;
}
void chunk_lanes_avx2(const double* ex_in, const double* ey_in, const double* ez_in, double* theta, const double* w,
                      std::size_t len4, std::uint32_t* counts, double* bin_weights, std::uint16_t* bin_of_sample,
                      ScatterSums* out) {
  if (w) {
    if (counts) return chunk_lanes_avx2_impl<true, true>(ex_in, ey_in, ez_in, theta, w, len4, counts, bin_weights, bin_of_sample, out);
    return chunk_lanes_avx2_impl<true, false>(ex_in, ey_in, ez_in, theta, w, len4, counts, bin_weights, bin_of_sample, out);
  }
  if (counts) return chunk_lanes_avx2_impl<false, true>(ex_in, ey_in, ez_in, theta, w, len4, counts, bin_weights, bin_of_sample, out);
  chunk_lanes_avx2_impl<false, false>(ex_in, ey_in, ez_in, theta, w, len4, counts, bin_weights, bin_of_sample, out);
}

// RobustFinishSums' inlier sums over samples [0, len4) of a chunk, 4 at a
// time: the samples of positive weight with theta <= threshold, their
// sum w e e^T (6), sum w theta^2, sum w, count and largest theta.
struct InlierSums {
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0, sq = 0, weight = 0, max = -1;
  std::size_t count = 0;
};
ROTKIT_SIMD_TARGET_AVX2_FMA void inlier_lanes_avx2(RotvecArrays rotvecs, const double* theta, const double* w,
                                                   std::size_t len4, double threshold, InlierSums* out) {
  const __m256d zero = _mm256_setzero_pd(), thr = _mm256_set1_pd(threshold), one = _mm256_set1_pd(1.0);
  SymmetricLanes scatter = zero_symmetric_lanes();
  __m256d sq = zero, ws = zero, cnt = zero;
  __m256d mx = _mm256_set1_pd(-1.0);
  for (std::size_t k = 0; k < len4; k += 4) {
    const __m256d ex = _mm256_loadu_pd(rotvecs.x + k), ey = _mm256_loadu_pd(rotvecs.y + k),
                  ez = _mm256_loadu_pd(rotvecs.z + k);
    const __m256d r = _mm256_loadu_pd(theta + k);
    const __m256d w0 = w ? _mm256_loadu_pd(w + k) : one;
    const __m256d inlier = _mm256_and_pd(_mm256_cmp_pd(r, thr, _CMP_LE_OQ), _mm256_cmp_pd(w0, zero, _CMP_NEQ_OQ));
    const __m256d wk = _mm256_and_pd(w0, inlier);
    const __m256d wx = _mm256_mul_pd(wk, ex), wy = _mm256_mul_pd(wk, ey), wz = _mm256_mul_pd(wk, ez);
    add_outer(&scatter, wx, wy, wz, ex, ey, ez);
    sq = _mm256_fmadd_pd(_mm256_mul_pd(wk, r), r, sq);
    ws = _mm256_add_pd(ws, wk);
    cnt = _mm256_add_pd(cnt, _mm256_and_pd(one, inlier));
    mx = _mm256_max_pd(mx, _mm256_blendv_pd(_mm256_set1_pd(-1.0), r, inlier));
  }
  store_lane_sums(scatter, out);
  out->sq = lane_sum(sq);
  out->weight = lane_sum(ws);
  out->count = static_cast<std::size_t>(lane_sum(cnt));  // exact: at most 256 per chunk
  alignas(32) double m[4];
  _mm256_store_pd(m, mx);
  out->max = std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
}
#endif

}  // namespace

void fill_statistics(const Prepared& in, const Eigen::Quaterniond& mean, MeanResult* out, PassSummary* summary,
                     ResidualChunkConsumer* consumer) {
  const std::size_t n = in.samples().size();
  out->rotation = canonical(mean);
  out->count = n;
  out->total_weight = in.total_weight();
  out->effective_count = in.effective_count();
  const Eigen::Quaterniond m_conj = out->rotation.conjugate();
  const bool histogram = n >= kMedianHistogramMin;
  // Without residuals_rad: each sample's bin (2 bytes), or below the
  // histogram's size the residuals in the summary (small).
  const bool keep_bins = !in.keep_residuals && histogram;
  PassBins bins;
  std::vector<double> small;
  if (keep_bins) {
    bins.allocate(n);
  } else if (!in.keep_residuals) {
    small.resize(n);
  }
  // residuals_rad is reserved, not resized, and grows a chunk at a time
  // just before the kernel writes that chunk's residuals into it (the
  // chunk's zero-fill is in L1, then overwritten there): a resize to n first
  // would zero-fill 8 bytes per sample, a pass over memory of its own (~0.5
  // ns per sample at 10^6, against ~5 for the whole statistics pass), and a
  // chunk buffer copied in after (as before) cost ~0.25 ns per sample more.
  out->residuals_rad.clear();
  if (in.keep_residuals) out->residuals_rad.reserve(n);
  std::vector<std::uint32_t> counts(histogram ? kMedianBins : 0, 0);
  std::vector<double> bin_weights(histogram && !in.unit_weights ? kMedianBins : 0, 0.0);
  // Every sum of the pass, in the chunk loop below.
  // (sum w |e|^2 is the trace of sum w e e^T: no sum of its own.)
  double s_xx = 0, s_xy = 0, s_xz = 0, s_yy = 0, s_yz = 0, s_zz = 0, max_r = 0;
  std::size_t positive = 0;
  bool equal_weights = true;  // every positive scaled weight is 1 (the largest)
  const SampleSpan samples = in.samples();
  // The residual angles: stored per sample (small), or per chunk only.
  // (residuals_rad: appended chunk by chunk, read as `stored` after the loop.)
  double* const stored = in.keep_residuals || keep_bins ? nullptr : small.data();
  std::uint16_t* const bin_of_sample = keep_bins ? bins.data() : nullptr;
  alignas(64) double chunk_theta[kResidualChunk];
  // The loop over one chunk, compiled apart for unit weights (no weight
  // loads, no zero-weight test): no index is tracked here (the farthest
  // sample is looked up afterwards in residuals_rad, and only when the ball
  // needs it), so the loop carries only sums and a max.
  // `lanes`: samples [0, lanes) of the chunk are done by the 4-lane loop
  // (AVX2 + FMA: chunk_lanes_avx2); this loop takes the rest of the chunk.
  auto accumulate = [&](auto unit_weights, std::size_t first, std::size_t len, const double* ex_in,
                        const double* ey_in, const double* ez_in, double* theta,
                        std::size_t lanes) ROTKIT_SIMD_LAMBDA_INLINE {
    // Local copies of the sums: the captured ones could alias theta[] (the
    // stores below), which would keep them in memory through the loop.
    double a_xx = 0, a_xy = 0, a_xz = 0, a_yy = 0, a_yz = 0, a_zz = 0, a_max = max_r;
    bool a_equal = equal_weights;
    std::uint32_t* const bin_count = histogram ? counts.data() : nullptr;
    double* const bin_weight = bin_weights.empty() ? nullptr : bin_weights.data();
    const double* const scaled = in.scaled_weights.data();
    for (std::size_t k = lanes; k < len; ++k) {
      const std::size_t i = first + k;
      // theta in [0, fl(pi)] as core's kernel gives it (tested there): no clamp.
      const double r = theta[k];
      double w = 1.0;
      if (!decltype(unit_weights)::value) {
        w = scaled[i];
        if (w == 0) {
          if (bin_of_sample) bin_of_sample[i] = 0;
          continue;
        }
        a_equal = a_equal && w == 1.0;
      }
      {
        const double ex = ex_in[k], ey = ey_in[k], ez = ez_in[k];
        const double wx = w * ex, wy = w * ey, wz = w * ez;
        a_xx += wx * ex; a_xy += wx * ey; a_xz += wx * ez;
        a_yy += wy * ey; a_yz += wy * ez; a_zz += wz * ez;
        a_max = std::max(a_max, r);
      }
      if (bin_count) {
        const std::size_t b = median_bin(r);
        ++bin_count[b];
        if (!decltype(unit_weights)::value) bin_weight[b] += w;
        if (bin_of_sample) bin_of_sample[i] = static_cast<std::uint16_t>(b);
      }
    }
    s_xx += a_xx; s_xy += a_xy; s_xz += a_xz; s_yy += a_yy; s_yz += a_yz; s_zz += a_zz;
    max_r = a_max;
    equal_weights = a_equal;
    if (decltype(unit_weights)::value) positive += len;
    else for (std::size_t k = 0; k < len; ++k) positive += in.scaled_weights[first + k] != 0;
  };
  simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
    // The chunk's rotation vectors as arrays (the kernel's lanes, no
    // transposes either way), interleaved only for a consumer.
    alignas(64) double ex[kResidualChunk], ey[kResidualChunk], ez[kResidualChunk], half_cot[kResidualChunk];
    double* const cot_out = consumer && consumer->wants_half_cot() ? half_cot : nullptr;
    for (std::size_t first = 0; first < n; first += kResidualChunk) {
      const std::size_t len = std::min(kResidualChunk, n - first);
      // core's batched kernel: e_i and theta_i = |e_i| for the chunk.
      double* theta = stored ? stored + first : chunk_theta;
      if (in.keep_residuals) {
        out->residuals_rad.resize(first + len);  // within the reserve: no reallocation
        theta = out->residuals_rad.data() + first;
      }
      rotkit::detail::residual_rotvecs_soa(m_conj, samples.data() + first, len, ex, ey, ez, theta, cot_out);
      std::size_t lanes = 0;
#if ROTKIT_SIMD_HAVE_AVX2_FMA
      if (simd::use_avx2_fma()) lanes = len - len % 4;
#endif
      if (in.unit_weights) {
        accumulate(std::true_type{}, first, len, ex, ey, ez, theta, lanes);
      } else {
        accumulate(std::false_type{}, first, len, ex, ey, ez, theta, lanes);
      }
#if ROTKIT_SIMD_HAVE_AVX2_FMA
      if (lanes > 0) {
        ScatterSums sums;
        chunk_lanes_avx2(ex, ey, ez, theta, in.unit_weights ? nullptr : in.scaled_weights.data() + first, lanes,
                         histogram ? counts.data() : nullptr, bin_weights.empty() ? nullptr : bin_weights.data(),
                         bin_of_sample ? bin_of_sample + first : nullptr, &sums);
        s_xx += sums.xx; s_xy += sums.xy; s_xz += sums.xz; s_yy += sums.yy; s_yz += sums.yz; s_zz += sums.zz;
        max_r = std::max(max_r, sums.max);
        equal_weights = equal_weights && sums.equal_weights;
      }
#endif
      if (consumer) consumer->consume(first, len, RotvecArrays{ex, ey, ez}, theta, cot_out);
    }
  });
  const double* const values = in.keep_residuals ? out->residuals_rad.data() : stored;
  Eigen::Matrix3d scatter;
  scatter << s_xx, s_xy, s_xz, s_xy, s_yy, s_yz, s_xz, s_yz, s_zz;
  out->scatter_covariance = scatter / in.weight_sum;
  out->rms_residual_rad = std::sqrt((s_xx + s_yy + s_zz) / in.weight_sum);
  out->max_residual_rad = max_r;
  out->median_residual_rad = residual_median(in, values, bin_of_sample, m_conj, equal_weights,
                                             positive, counts, bin_weights);
  const double n_eff = in.effective_count();
  out->mean_covariance = n_eff > 1 ? Eigen::Matrix3d(out->scatter_covariance / (n_eff - 1.0))
                                   : Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  // The farthest sample, for the ball pass: only when the mean's own ball is not enough.
  if (summary) {
    summary->m_conj = m_conj;
    summary->bins = std::move(bins);
    summary->small_residuals = std::move(small);
    summary->farthest = PassSummary::npos;
    if (max_r >= kHalfPi - kBallMarginRad) {
      if (values) {
        // farthest_sample's answer (the first sample of positive weight with
        // the largest residual) from the pass's max: the first stored value
        // equal to it, by the vector scan (max_r > 0, so equal bits are equal values).
        const BinRange at_max{double_bits(max_r), 1};
        std::size_t i = next_in_range(values, 0, n, at_max);
        while (i < n && in.weight(i) == 0) i = next_in_range(values, i + 1, n, at_max);
        summary->farthest = i < n ? i : PassSummary::npos;
      } else {
        summary->farthest = farthest_sample(in, PassResiduals(in, *out, *summary), nullptr);
      }
    }
  }
}

void fill_rotation_only(const Prepared& in, const Eigen::Quaterniond& mean, bool eigengap_decides, MeanResult* out) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out->rotation = canonical(mean);
  out->count = in.samples().size();
  out->total_weight = in.total_weight();
  out->effective_count = in.effective_count();
  out->residuals_rad.clear();
  out->rms_residual_rad = out->median_residual_rad = out->max_residual_rad = nan;
  out->scatter_covariance = Eigen::Matrix3d::Constant(nan);
  out->mean_covariance = Eigen::Matrix3d::Constant(nan);
  UniquenessDiagnosis& u = out->uniqueness;
  u.eigengap = relative_eigengap(in);
  u.enclosing_radius_rad = nan;
  u.within_uniqueness_ball = false;
  if (eigengap_decides) {
    u.unique = u.eigengap > kMinRelativeEigengap;
    u.reason = u.unique ? "" : "the two largest eigenvalues of sum w q q^T are equal (relative gap " +
                                   format_number(u.eigengap) + "): a whole circle of rotations is an equally good mean";
  } else {
    u.unique = false;
    u.reason = "not diagnosed (rotation_only): no residual pass was made, so uniqueness was not tested";
  }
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


Eigen::Matrix3d robust_hessian(const Prepared& in, const RobustLoss& loss, const Eigen::Quaterniond& mean,
                               Eigen::Vector3d* descent) {
  // One vectorized pass (m_estimator.h): with f(r) = rho(r^2) / 2 the cost of
  // one sample at angle r and omega = rho'(r^2) (so f' = omega r,
  // f'' = omega + r^2 (omega' / r)),
  // H = sum w [f'' u u^T + f'(theta)/theta (theta/2) cot(theta/2) (I - u u^T)];
  // the minus gradient is sum w omega e.
  const MSums sums = m_estimator_sums(in, mean, Influence{false, loss}, true);
  if (descent) *descent = sums.pull;
  return sums.hessian;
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

// Index of the lowest set bit of a non-zero word.
inline int lowest_set_bit(std::uint64_t word) {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_ctzll(word);
#else
  int j = 0;
  while (!(word & 1)) {
    word >>= 1;
    ++j;
  }
  return j;
#endif
}

// What finish_robust needs from the statistics pass besides the M-estimator
// sums: the statistics over the inliers (residual <= threshold, positive
// weight), so that no pass of its own is made for them.
class RobustFinishSums : public ResidualChunkConsumer {
 public:
  // The outlier flags (and, when given, the indices and the IRLS weights)
  // are filled here too, from the pass's angles: no array of residuals needed.
  RobustFinishSums(const Prepared& in, const RobustLoss& loss, double threshold, MeanResult* out, bool keep_indices,
                   bool keep_weights)
      : in_(in), m_(in, Influence{false, loss}), loss_(loss), threshold_(threshold), out_(out),
        keep_indices_(keep_indices), keep_weights_(keep_weights) {
    const std::size_t n = in.samples().size();
    out->outlier_flags.assign(n, false);
    out->outlier_indices.clear();
    if (keep_weights) {
      out->robust_weights.resize(n);
    } else {
      out->robust_weights.clear();
    }
  }
  bool wants_half_cot() const override { return m_.wants_half_cot(); }
  void consume(std::size_t first, std::size_t n, RotvecArrays rotvecs, const double* angles,
               const double* half_cot) override {
    m_.consume(first, n, rotvecs, angles, half_cot);
    if (keep_weights_) robust_weights_into(angles, n, loss_, out_->robust_weights.data() + first);
    // Flags in 64-bit words first (no branch on the sample's side of the
    // threshold: half the readings may be on either), then written out a
    // word at a time, where the word is not all inliers.
    std::vector<bool>& flags = out_->outlier_flags;
    for (std::size_t base = 0; base < n; base += 64) {
      const std::size_t len = std::min<std::size_t>(64, n - base);
      std::uint64_t word = 0;
      for (std::size_t j = 0; j < len; ++j) word |= std::uint64_t(angles[base + j] > threshold_) << j;
      if (len == 64 && word == ~std::uint64_t(0)) {  // all outliers (readings far beyond the scale)
        std::fill(flags.begin() + static_cast<std::ptrdiff_t>(first + base),
                  flags.begin() + static_cast<std::ptrdiff_t>(first + base + 64), true);
        if (keep_indices_) {
          for (std::size_t j = 0; j < 64; ++j) out_->outlier_indices.push_back(first + base + j);
        }
        continue;
      }
      // One iteration per set bit, lowest first (no branch on each bit).
      for (; word != 0; word &= word - 1) {
        const std::size_t j = first + base + static_cast<std::size_t>(lowest_set_bit(word));
        flags[j] = true;
        if (keep_indices_) out_->outlier_indices.push_back(j);
      }
    }
    // The inliers' sums with a 0/1 factor per sample, no branch; the farthest
    // inlier looked up only in a chunk whose largest inlier residual is new.
    const double* const scaled = in_.unit_weights ? nullptr : in_.scaled_weights.data() + first;
    double a_xx = 0, a_xy = 0, a_xz = 0, a_yy = 0, a_yz = 0, a_zz = 0, a_sq = 0, a_w = 0, a_max = -1;
    std::size_t a_count = 0;
    std::size_t lanes = 0;
#if ROTKIT_SIMD_HAVE_AVX2_FMA
    if (simd::use_avx2_fma()) {
      lanes = n - n % 4;
      if (lanes > 0) {
        InlierSums l;
        inlier_lanes_avx2(rotvecs, angles, scaled, lanes, threshold_, &l);
        a_xx = l.xx; a_xy = l.xy; a_xz = l.xz; a_yy = l.yy; a_yz = l.yz; a_zz = l.zz;
        a_sq = l.sq;
        a_w = l.weight;
        a_count = l.count;
        a_max = l.max;
      }
    }
#endif
    for (std::size_t k = lanes; k < n; ++k) {
      const double r = angles[k];
      const double w0 = scaled ? scaled[k] : 1.0;
      const bool inlier = (r <= threshold_) & (w0 != 0);
      const double w = inlier ? w0 : 0.0;
      const double ex = rotvecs.x[k], ey = rotvecs.y[k], ez = rotvecs.z[k];
      const double wx = w * ex, wy = w * ey, wz = w * ez;
      a_xx += wx * ex; a_xy += wx * ey; a_xz += wx * ez; a_yy += wy * ey; a_yz += wy * ez; a_zz += wz * ez;
      a_sq += w * r * r;
      a_w += w;
      a_count += inlier;
      a_max = std::max(a_max, inlier ? r : -1.0);
    }
    xx += a_xx; xy += a_xy; xz += a_xz; yy += a_yy; yz += a_yz; zz += a_zz;
    sum_sq += a_sq;
    weight += a_w;
    count += a_count;
    if (a_max > radius) {
      for (std::size_t k = 0; k < n; ++k) {
        const double w0 = scaled ? scaled[k] : 1.0;
        if (angles[k] == a_max && w0 != 0) {
          radius = a_max;
          farthest = first + k;
          break;
        }
      }
    }
  }
  MSums sums() const { return m_.sums(); }
  Eigen::Matrix3d scatter() const {
    Eigen::Matrix3d s;
    s << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    return s;
  }
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0, sum_sq = 0, weight = 0, radius = -1;
  std::size_t count = 0, farthest = PassSummary::npos;

 private:
  const Prepared& in_;
  MSumsConsumer m_;
  RobustLoss loss_;
  double threshold_;
  MeanResult* out_;
  bool keep_indices_, keep_weights_;
};

}  // namespace

MSums finish_robust(const Prepared& in, const Eigen::Quaterniond& mean, const RobustMeanOptions& options,
                    MeanResult* out) {
  const RobustLoss& loss = options.loss;
  if (options.rotation_only) {
    fill_rotation_only(in, mean, false, out);
    return MSums{};
  }
  // Under tls and Tukey's biweight a sample beyond the scale has no influence:
  // the scale itself separates inliers from outliers.
  const bool redescends_to_zero =
      loss.kind == LossKind::truncated_least_squares || loss.kind == LossKind::tukey;
  const double threshold = options.outlier_threshold_rad > 0 ? options.outlier_threshold_rad
                           : redescends_to_zero              ? loss.scale
                                                             : 3.0 * loss.scale;
  // Pass 1 of the diagnosis: the statistics, the sandwich, the Hessian, the
  // gradient and the inliers' statistics.
  RobustFinishSums sums(in, loss, threshold, out, options.keep_outlier_indices,
                        options.keep_robust_weights);
  PassSummary summary;
  fill_statistics(in, mean, out, &summary, &sums);
  const PassResiduals residuals(in, *out, summary);
  const MSums m = sums.sums();
  out->mean_covariance = sandwich_from_sums(m.a, m.b, in.effective_count());
  const std::size_t n = in.samples().size();
  const double inlier_weight = sums.weight, inlier_radius = sums.radius;
  const std::size_t farthest_inlier = sums.farthest;
  out->inlier_count = sums.count;
  if (inlier_weight > 0) {
    out->inlier_scatter_covariance = sums.scatter() / inlier_weight;
    out->inlier_rms_residual_rad = std::sqrt(sums.sum_sq / inlier_weight);
    out->inlier_max_residual_rad = inlier_radius;
  }
  // The inlier mask, only when the inliers' ball needs the pass.
  std::vector<bool> inlier;
  if (inlier_weight > 0 && !(inlier_radius < kHalfPi - kBallMarginRad)) {
    inlier.assign(n, false);
    for (std::size_t i = 0; i < n; ++i) inlier[i] = in.weight(i) > 0 && !out->outlier_flags[i];
  }
  UniquenessDiagnosis* u = &out->uniqueness;
  u->eigengap = relative_eigengap(in);

  // Pass 2 (only where needed): the ball of every sample of positive weight,
  // as for every other mean, the ball of the inliers (rule (2)), and the
  // cut-locus test (rule (4)), together.
  const Eigen::Matrix3d& h = m.hessian;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> hessian(h, Eigen::EigenvaluesOnly);
  const double lambda_min = hessian.eigenvalues()[0];
  BallProbe probes[2];
  setup_probe(in, out->rotation, summary.farthest, out->max_residual_rad, ball_lower_bound_from_moments(in),
              residuals, nullptr, &probes[0]);
  if (inlier_weight > 0) {
    setup_probe(in, out->rotation, farthest_inlier, inlier_radius, 0.0, residuals, &inlier, &probes[1]);
  }
  // (4) A sample at theta = pi - delta that still pulls (f'(theta) =
  // rho'(theta^2) theta > 0) moved the estimate by about
  // shift = w f'(theta) / (u^T H u) away from its cut locus (where
  // theta(., R_i) = pi). Its pull could as well have pointed the other way:
  // the mirror estimate on the far side of that cut locus is as good when
  // delta ~ shift (a sample at exactly pi from the centre of the others gives
  // two mirror minima). Only samples beyond pi/2 are candidates, so this needs
  // the pass only when the mean's ball exceeds pi/2, as the ball does.
  std::size_t cut_locus_sample = PassSummary::npos;
  double cut_locus_angle = 0;
  const Eigen::Quaterniond m_conj = out->rotation.conjugate();
  auto cut_locus = [&](std::size_t i) {
    if (cut_locus_sample != PassSummary::npos || !(lambda_min > 0) || !residuals.may_reach(i, kHalfPi)) return;
    const double r = residuals.at(i);
    if (r <= kHalfPi) return;
    const double pull = in.weight(i) * irls_weight(loss, r * r) * r;
    if (!(pull > 0)) return;
    const Eigen::Vector3d direction = residual(m_conj, in.samples()[i]).normalized();
    const double shift = pull / direction.dot(h * direction);
    if (kPiRad - r <= kCutLocusTieFactor * shift + 1e-9) {
      cut_locus_sample = i;
      cut_locus_angle = r;
    }
  };
  if (probes[0].active || probes[1].active) ball_pass(in, probes, 2, cut_locus);
  const BallBounds all = probe_bounds(probes[0]);
  set_ball(all, u, false);

  // The robust rule for `unique`: the ball test's reason stays only as information.
  const bool ball_failed = !u->within_uniqueness_ball;
  const std::string ball_text = u->reason;
  u->unique = true;
  u->reason.clear();
  // (1) A majority of the weight within the outlier threshold: otherwise
  // another set of samples of at least equal weight may support an equally
  // good estimate (two opposite readings, symmetric or uniform sets).
  if (!(inlier_weight > 0.5 * in.weight_sum)) {
    not_unique(u, "the inliers (residual <= " + format_number(threshold * kDegreesPerRadian) +
                      " degrees) carry " + percent(inlier_weight / in.weight_sum) +
                      " of the weight, not a majority: other samples may support an equally good estimate");
  }
  // (2) The inliers in an open ball of radius pi/2 (Hartley et al., IJCV 2013).
  if (inlier_weight > 0) {
    const BallBounds inliers = probe_bounds(probes[1]);
    if (!(inliers.upper < kHalfPi - kBallMarginRad)) not_unique(u, ball_reason("the inliers", inliers));
  }
  // (3) The Riemannian Hessian of the robust cost at the estimate.
  if (!(lambda_min > 1e-9 * in.weight_sum)) {
    not_unique(u, "the robust cost is flat (or curves down) in some direction at the estimate (smallest Hessian "
                  "eigenvalue " + format_number(lambda_min / in.weight_sum) +
                  " of the weight): a continuum of rotations may be equally good");
  }
  if (cut_locus_sample != PassSummary::npos) {
    not_unique(u, "samples[" + std::to_string(cut_locus_sample) + "] lies " +
                      format_number(cut_locus_angle * kDegreesPerRadian) +
                      " degrees from the estimate, on the cut locus of the others' centre: its pull could point "
                      "either way, and the mirror estimate is as good");
  }
  if (ball_failed) {
    if (!u->reason.empty()) u->reason += "; ";
    u->reason += (u->unique ? "unique by the robust rule although " : "") + ball_text;
  }
  return m;
}

}  // namespace detail

namespace detail {

void robust_weights_into(const double* r, std::size_t n, const RobustLoss& loss, double* weight) {
  // The loss compiled into the loop.
  const double scale = loss.scale, c2 = scale * scale;
  rotkit::detail::with_loss_kind(loss.kind, [&](auto tag) {
    for (std::size_t i = 0; i < n; ++i) {
      weight[i] = irls_weight(rotkit::detail::loss_slope<decltype(tag)::kind>(r[i] * r[i], scale, c2).d1);
    }
    return 0;
  });
}

}  // namespace detail

std::vector<double> robust_weights_of(const std::vector<double>& residuals_rad, const RobustLoss& loss) {
  std::vector<double> out(residuals_rad.size());
  detail::robust_weights_into(residuals_rad.data(), out.size(), loss, out.data());
  return out;
}

}  // namespace average
}  // namespace rotkit
