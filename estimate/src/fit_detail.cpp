#include "fit_detail.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "rotkit/core/convert.h"
#include "rotkit/core/detail/simd_dispatch.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {
namespace detail {

namespace {

std::string index_text(Eigen::Index i) { return std::to_string(static_cast<long long>(i)); }

[[noreturn]] void throw_first_non_finite(PointsView source, PointsView target) {
  for (Eigen::Index i = 0; i < source.cols(); ++i) {
    if (!source.col(i).allFinite()) throw InvalidInput("source point " + index_text(i) + " is not finite");
    if (!target.col(i).allFinite()) throw InvalidInput("target point " + index_text(i) + " is not finite");
  }
  throw InvalidInput("the coordinates overflow: sums of squares are not finite (rescale the data)");
}

}  // namespace

void check_inputs(PointsView source, PointsView target, const FitWeights& weights,
                  const char* method) {
  if (source.cols() != target.cols()) {
    throw InvalidInput(std::string(method) + ": source has " + index_text(source.cols()) + " points, target " +
                       index_text(target.cols()));
  }
  if (source.cols() == 0) throw InvalidInput(std::string(method) + ": no correspondences");
  if (!weights.values.empty()) {
    if (static_cast<Eigen::Index>(weights.values.size()) != source.cols()) {
      throw InvalidInput(std::string(method) + ": " + std::to_string(weights.values.size()) + " weights for " +
                         index_text(source.cols()) + " correspondences");
    }
    for (std::size_t i = 0; i < weights.values.size(); ++i) {
      const double w = weights.values[i];
      if (!(std::isfinite(w) && w > 0.0)) {
        throw InvalidInput(std::string(method) + ": weight " + std::to_string(i) + " is " + format_number(w) +
                           "; weights must be finite and > 0");
      }
    }
  }
}

namespace {

// Four doubles (x, y, z, spare) in one SIMD register: GCC/Clang vector
// extensions, lowered to AVX2/FMA in moment_sums_avx2 (x86-64 only) and to
// the target's baseline (SSE2 pairs, NEON pairs) in moment_sums_default;
// moment_sums picks one at run time (core's simd_dispatch.h).
// Only raw pointers cross the boundary, so the two cannot disagree on
// Eigen's alignment, and no global -march flag is needed.
typedef double v4d __attribute__((vector_size(32)));

// Raw sums about (s0, t0) in one pass: out[0..8] = sum w t' s'^T (row-major),
// out[9..17] = sum w s' s'^T, out[18..20] = sum w s', out[21..23] = sum w t',
// out[24] = sum w |t'|^2, out[25] = sum w. One accumulator per row: nine
// independent FMA chains per point keep the loop at memory/latency speed.
// always_inline: the body is compiled with the target of each caller.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
// kScaled (the rare rescaling pass only): the differences are multiplied by
// inv_scale[0] (source), inv_scale[1] (target) and the weights by
// inv_scale[2] (powers of two: exact), which keeps the products in double's
// normal range for data of any scale. Ordinary data runs the unscaled body.
template <bool kScaled>
ROTKIT_SIMD_INLINE void moment_sums_body(const double* s, const double* t, const double* w, long n,
                                         const double* s0, const double* t0, const double* inv_scale,
                                         double* out) {
  const v4d s0v = {s0[0], s0[1], s0[2], 0.0}, t0v = {t0[0], t0[1], t0[2], 0.0};
  const double inv_s = kScaled ? inv_scale[0] : 1.0, inv_t = kScaled ? inv_scale[1] : 1.0;
  const double inv_w = kScaled ? inv_scale[2] : 1.0;
  v4d b0 = {0, 0, 0, 0}, b1 = b0, b2 = b0, c0 = b0, c1 = b0, c2 = b0, ss = b0, st = b0, tt = b0;
  // A point's x, y, z and the next point's x are loaded as one vector (the
  // spare lane is ignored); the last point is read on its own so that
  // nothing past the end of the data is touched.
  // (A macro rather than a lambda: a lambda is a separate function without
  // the clone's target, and its accumulators would live in memory.)
#define ROTKIT_ADD_POINT(S_IN, T_IN, WEIGHT, WEIGHTED) \
  do {                                                 \
    const v4d sv = kScaled ? ((S_IN) - s0v) * inv_s : (S_IN) - s0v; \
    const v4d tv = kScaled ? ((T_IN) - t0v) * inv_t : (T_IN) - t0v; \
    const v4d sw = (WEIGHTED) ? sv * (WEIGHT) : sv;    \
    const v4d tw = (WEIGHTED) ? tv * (WEIGHT) : tv;    \
    b0 += tv[0] * sw;                                  \
    b1 += tv[1] * sw;                                  \
    b2 += tv[2] * sw;                                  \
    c0 += sv[0] * sw;                                  \
    c1 += sv[1] * sw;                                  \
    c2 += sv[2] * sw;                                  \
    ss += sw;                                          \
    st += tw;                                          \
    tt += tv * tw;                                     \
  } while (0)
  v4d sv_raw, tv_raw;
  if (w) {
    for (long i = 0; i + 1 < n; ++i) {
      __builtin_memcpy(&sv_raw, s + 3 * i, sizeof sv_raw);
      __builtin_memcpy(&tv_raw, t + 3 * i, sizeof tv_raw);
      ROTKIT_ADD_POINT(sv_raw, tv_raw, kScaled ? w[i] * inv_w : w[i], true);
    }
  } else {
    for (long i = 0; i + 1 < n; ++i) {
      __builtin_memcpy(&sv_raw, s + 3 * i, sizeof sv_raw);
      __builtin_memcpy(&tv_raw, t + 3 * i, sizeof tv_raw);
      ROTKIT_ADD_POINT(sv_raw, tv_raw, 1.0, false);
    }
  }
  if (n > 0) {
    const double* sl = s + 3 * (n - 1);
    const double* tl = t + 3 * (n - 1);
    const v4d s_last = {sl[0], sl[1], sl[2], 0.0}, t_last = {tl[0], tl[1], tl[2], 0.0};
    ROTKIT_ADD_POINT(s_last, t_last, w ? (kScaled ? w[n - 1] * inv_w : w[n - 1]) : 1.0, w != nullptr);
  }
#undef ROTKIT_ADD_POINT
  double w_sum = static_cast<double>(n);
  if (w) {
    w_sum = 0.0;
    for (long i = 0; i < n; ++i) w_sum += kScaled ? w[i] * inv_w : w[i];
  }
  for (int k = 0; k < 3; ++k) {
    out[k] = b0[k];
    out[3 + k] = b1[k];
    out[6 + k] = b2[k];
    out[9 + k] = c0[k];
    out[12 + k] = c1[k];
    out[15 + k] = c2[k];
    out[18 + k] = ss[k];
    out[21 + k] = st[k];
  }
  out[24] = tt[0] + tt[1] + tt[2];
  out[25] = w_sum;
}
#pragma GCC diagnostic pop

#if ROTKIT_SIMD_HAVE_AVX2_FMA
ROTKIT_SIMD_TARGET_AVX2_FMA void moment_sums_avx2(const double* s, const double* t, const double* w, long n,
                                                  const double* s0, const double* t0, const double* inv_scale,
                                                  double* out) {
  if (inv_scale) {
    moment_sums_body<true>(s, t, w, n, s0, t0, inv_scale, out);
  } else {
    moment_sums_body<false>(s, t, w, n, s0, t0, inv_scale, out);
  }
}
#endif

void moment_sums_default(const double* s, const double* t, const double* w, long n, const double* s0,
                         const double* t0, const double* inv_scale, double* out) {
  if (inv_scale) {
    moment_sums_body<true>(s, t, w, n, s0, t0, inv_scale, out);
  } else {
    moment_sums_body<false>(s, t, w, n, s0, t0, inv_scale, out);
  }
}

// inv_scale == nullptr: the unscaled sums.
void moment_sums(const double* s, const double* t, const double* w, long n, const double* s0, const double* t0,
                 const double* inv_scale, double* out) {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx2_fma()) return moment_sums_avx2(s, t, w, n, s0, t0, inv_scale, out);
#endif
  moment_sums_default(s, t, w, n, s0, t0, inv_scale, out);
}

// 2^e with e clamped so that both 2^e and 2^-e are finite normal numbers.
double power_of_two(int e) { return std::ldexp(1.0, std::max(-1020, std::min(1020, e))); }

// The exponent of the power of two nearest (within a factor 2) to sqrt(x),
// x >= 0 finite; 0 for x == 0.
int half_exponent(double x) { return x > 0.0 ? std::ilogb(x) / 2 : 0; }

// Largest |coordinate - origin| of a 3xN set, +inf (or NaN) when a
// coordinate or a difference is not finite.
double max_deviation(PointsView m, const Eigen::Vector3d& origin) {
  double largest = 0.0;
  for (Eigen::Index i = 0; i < m.cols(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const double d = std::abs(m(k, i) - origin(k));
      if (!(d <= largest)) largest = d;  // NaN propagates
    }
  }
  return largest;
}

}  // namespace

LargestWeight largest_weight(const FitWeights& weights) {
  LargestWeight largest;
  if (weights.values.empty()) return largest;
  largest.value = weights.values[0];
  for (std::size_t i = 1; i < weights.values.size(); ++i) {
    if (weights.values[i] > largest.value) {
      largest.value = weights.values[i];
      largest.index = static_cast<Eigen::Index>(i);
    }
  }
  return largest;
}

double scale_free_norm(const double* v) {
  const double m = std::max(std::abs(v[0]), std::max(std::abs(v[1]), std::abs(v[2])));
  if (!(m > 0.0) || !std::isfinite(m)) return std::isnan(v[0] + v[1] + v[2]) ? v[0] + v[1] + v[2] : m;
  const double x = v[0] / m, y = v[1] / m, z = v[2] / m;
  return m * std::sqrt(x * x + y * y + z * z);
}

Moments accumulate(PointsView source, PointsView target, const FitWeights& weights,
                   bool center) {
  const Eigen::Index n = source.cols();
  const LargestWeight heaviest = largest_weight(weights);
  // Shift by the point of largest weight w_h (or by 0 about the origin): raw
  // moments about a point inside the set keep their digits, and the
  // centering below loses at most log10(N + 1) of them: with d_i = s_i - s_h
  // and the centroid offset ds, raw = centered + W |ds|^2 while centered >=
  // w_h |ds|^2 (the heavy point's own term), so raw / centered <= 1 + W / w_h
  // <= N + 1. (About the first point instead, a light first point and a heavy
  // rest lose log10 of the weight ratio.)
  const Eigen::Vector3d s0 = center ? Eigen::Vector3d(source.col(heaviest.index)) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d t0 = center ? Eigen::Vector3d(target.col(heaviest.index)) : Eigen::Vector3d::Zero();
  double scale_s = 1.0, scale_t = 1.0, scale_w = 1.0;
  double sums[26];
  const double* w = weights.values.empty() ? nullptr : weights.values.data();
  moment_sums(source.data(), target.data(), w, static_cast<long>(n), s0.data(), t0.data(), nullptr, sums);
  // Ordinary data: one pass, unscaled. When the sums of squares about s0 / t0
  // (weighted) or the weight sum are out of [2^-900, 2^900] (or not finite)
  // the squares have underflowed to subnormals, or may overflow, or the data
  // is not finite: a second pass over the differences and weights divided
  // by powers of two near their largest magnitudes. Inside the window each
  // product's absolute rounding (at most ~5e-324 at the bottom of the range)
  // is ~1e-50 of the sums, i.e. nothing.
  const double lowest = std::ldexp(1.0, -900), highest = std::ldexp(1.0, 900);
  const auto in_window = [&](double x) { return x >= lowest && x <= highest; };
  if (!(in_window(sums[9] + sums[13] + sums[17]) && in_window(sums[24]) && in_window(sums[25]))) {
    const double dev_s = max_deviation(source, s0), dev_t = max_deviation(target, t0);
    if (!(std::isfinite(dev_s) && std::isfinite(dev_t))) {
      if (!source.allFinite() || !target.allFinite()) throw_first_non_finite(source, target);
      throw InvalidInput("the point coordinates differ by more than the largest double (differences overflow)");
    }
    if (dev_s > 0.0) scale_s = power_of_two(std::ilogb(dev_s));
    if (dev_t > 0.0) scale_t = power_of_two(std::ilogb(dev_t));
    if (w) scale_w = power_of_two(std::ilogb(heaviest.value));
    const double inv_scale[3] = {1.0 / scale_s, 1.0 / scale_t, 1.0 / scale_w};
    moment_sums(source.data(), target.data(), w, static_cast<long>(n), s0.data(), t0.data(), inv_scale, sums);
  } else {
    // Weights over a power of two near their sum (exact): W in [1, 2).
    scale_w = power_of_two(std::ilogb(sums[25]));
    const double inv_w = 1.0 / scale_w;  // exact: a power of two
    for (double& x : sums) x *= inv_w;
  }
  Moments m;
  m.count = static_cast<int>(n);
  m.weight_sum = sums[25];
  m.weight_scale = scale_w;
  const double w_sum = sums[25];
  const Eigen::Vector3d sum_s(sums[18], sums[19], sums[20]), sum_t(sums[21], sums[22], sums[23]);
  m.cross = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(sums);
  m.source_scatter = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(sums + 9);
  m.target_spread = sums[24];
  m.mean_source = s0;
  m.mean_target = t0;
  if (center) {
    const Eigen::Vector3d ds = sum_s / w_sum, dt = sum_t / w_sum;
    m.cross -= w_sum * dt * ds.transpose();
    m.source_scatter -= w_sum * ds * ds.transpose();
    m.target_spread -= w_sum * dt.squaredNorm();
    m.mean_source = s0 + ds * scale_s;
    m.mean_target = t0 + dt * scale_t;
  }
  if (!(std::isfinite(m.cross.sum()) && std::isfinite(m.source_scatter.sum()) && std::isfinite(m.target_spread) &&
        m.mean_source.allFinite() && m.mean_target.allFinite())) {
    throw_first_non_finite(source, target);
  }
  // Normalize to RMS spread ~1 by powers of two (exact): B^T B, det B and the
  // quartics of the solvers are then safe whatever the data's scale.
  const int es = half_exponent(std::max(m.source_scatter.trace(), 0.0) / w_sum);
  const int et = half_exponent(std::max(m.target_spread, 0.0) / w_sum);
  const double fs = power_of_two(-es), ft = power_of_two(-et);
  m.cross *= fs;
  m.cross *= ft;
  m.source_scatter *= fs;
  m.source_scatter *= fs;
  m.target_spread *= ft;
  m.target_spread *= ft;
  m.source_scale = scale_s / fs;
  m.target_scale = scale_t / ft;
  return m;
}

Moments accumulate_directions(PointsView source, PointsView target,
                              const FitWeights& weights) {
  Moments m;
  const Eigen::Index n = source.cols();
  m.count = static_cast<int>(n);
  const double* sp = source.data();
  const double* tp = target.data();
  // Unit directions (the usual input): the SIMD moment kernel about the
  // origin gives B and the scatter directly.
  bool all_unit = true;
  for (Eigen::Index i = 0; i < n && all_unit; ++i) {
    const double* si = sp + 3 * i;
    const double* ti = tp + 3 * i;
    const double ns2 = si[0] * si[0] + si[1] * si[1] + si[2] * si[2];
    const double nt2 = ti[0] * ti[0] + ti[1] * ti[1] + ti[2] * ti[2];
    all_unit = std::abs(ns2 - 1.0) <= 8.0 * 2.2e-16 && std::abs(nt2 - 1.0) <= 8.0 * 2.2e-16;
  }
  const double* w = weights.values.empty() ? nullptr : weights.values.data();
  if (all_unit) {
    const double zero[3] = {0.0, 0.0, 0.0};
    double sums[26];
    moment_sums(sp, tp, w, static_cast<long>(n), zero, zero, nullptr, sums);
    if (!w) {
      // Unit weights: B <= N entrywise already.
    } else if (std::ldexp(sums[25], -900) <= 1.0 && std::ldexp(sums[25], 900) >= 1.0) {
      // Weights over a power of two near their sum (exact): W in [1, 2).
      m.weight_scale = power_of_two(std::ilogb(sums[25]));
      const double inv_w = 1.0 / m.weight_scale;  // exact: a power of two
      for (double& x : sums) x *= inv_w;
    } else {
      // Weights whose products under/overflow: again, over the largest.
      m.weight_scale = power_of_two(std::ilogb(largest_weight(weights).value));
      const double inv_scale[3] = {1.0, 1.0, 1.0 / m.weight_scale};
      moment_sums(sp, tp, w, static_cast<long>(n), zero, zero, inv_scale, sums);
    }
    m.weight_sum = sums[25];
    m.cross = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(sums);
    m.source_scatter = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(sums + 9);
    m.target_spread = m.weight_sum;
    return m;
  }
  m.weight_scale = power_of_two(weights.values.empty() ? 0 : std::ilogb(largest_weight(weights).value));
  const double inv_w = 1.0 / m.weight_scale;
  // Directions of any length: each normalized by its scale-free norm (the
  // squares of a 1e-200 vector underflow to 0, of a 1e200 one overflow).
  double b[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, c[6] = {0, 0, 0, 0, 0, 0}, w_sum = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* si = sp + 3 * i;
    const double* ti = tp + 3 * i;
    const double ns = scale_free_norm(si), nt = scale_free_norm(ti);
    if (!(ns > 0.0 && nt > 0.0 && std::isfinite(ns) && std::isfinite(nt))) {
      const bool source_bad = !(ns > 0.0 && std::isfinite(ns));
      const bool finite = source_bad ? std::isfinite(ns) : std::isfinite(nt);
      throw InvalidInput(std::string(source_bad ? "source" : "target") + " direction " + index_text(i) +
                         (finite ? " is the zero vector" : " is not finite"));
    }
    const double wi = weights.values.empty() ? 1.0 : weights.values[static_cast<std::size_t>(i)] * inv_w;
    // Divide by the norm's largest component first: s / |s| without forming
    // a reciprocal that could overflow for |s| ~ 1e-310.
    const double ms = std::max(std::abs(si[0]), std::max(std::abs(si[1]), std::abs(si[2])));
    const double mt = std::max(std::abs(ti[0]), std::max(std::abs(ti[1]), std::abs(ti[2])));
    const double rs = ns / ms, rt = nt / mt;
    const double sx = si[0] / ms / rs, sy = si[1] / ms / rs, sz = si[2] / ms / rs;
    const double tx = wi * (ti[0] / mt / rt), ty = wi * (ti[1] / mt / rt), tz = wi * (ti[2] / mt / rt);
    b[0] += tx * sx; b[1] += tx * sy; b[2] += tx * sz;
    b[3] += ty * sx; b[4] += ty * sy; b[5] += ty * sz;
    b[6] += tz * sx; b[7] += tz * sy; b[8] += tz * sz;
    const double wx = wi * sx, wy = wi * sy, wz = wi * sz;
    c[0] += wx * sx; c[1] += wx * sy; c[2] += wx * sz;
    c[3] += wy * sy; c[4] += wy * sz; c[5] += wz * sz;
    w_sum += wi;
  }
  m.weight_sum = w_sum;
  m.cross = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(b);
  m.source_scatter << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
  m.target_spread = w_sum;
  return m;
}

Eigen::Vector3d fast_singular_values(const Eigen::Matrix3d& b, double* det_b) {
  // s1 from the largest eigenvalue of B^T B (accurate relative to itself);
  // s2 and s3 from the invariants ||adj B||_F^2 = s1^2 s2^2 + s1^2 s3^2 + s2^2 s3^2
  // and |det B| = s1 s2 s3, whose rounding is ~eps s1^2 in absolute terms, so
  // that a rank-1 B gives s2 ~ eps s1 (the eigenvalues of B^T B alone would
  // leave s2 ~ sqrt(eps) s1 and hide parallel directions).
  // Largest eigenvalue of C = B^T B in the trigonometric form of the
  // symmetric 3x3 eigenproblem (Smith 1961): C = q I + p M, det M / 2 = cos 3 phi.
  //
  // Written for a short dependency chain (the chain of divisions, square
  // roots, acos and cos is most of the time of a Wahba solve at N = 10):
  // thirds and sixths are products with the rounded reciprocals (1 ulp), and
  // each division runs beside a square root instead of after it:
  // det / (2 p^3) = det p (1 / p^2)^2 / 2, |det B| / s1 = |det B| s1 / s1^2.
  constexpr double kThird = 1.0 / 3.0, kSixth = 1.0 / 6.0;
  const Eigen::Matrix3d c = b.transpose() * b;
  const double q = (c(0, 0) + c(1, 1) + c(2, 2)) * kThird;
  const double d0 = c(0, 0) - q, d1 = c(1, 1) - q, d2 = c(2, 2) - q;
  const double c01 = c(0, 1), c02 = c(0, 2), c12 = c(1, 2);
  const double p2 = (d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (c01 * c01 + c02 * c02 + c12 * c12)) * kSixth;
  // The cofactors of B (adj B = transpose of the cofactor matrix); det B from
  // its first row.
  const double a00 = b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1), a01 = b(1, 2) * b(2, 0) - b(1, 0) * b(2, 2),
               a02 = b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0), a10 = b(0, 2) * b(2, 1) - b(0, 1) * b(2, 2),
               a11 = b(0, 0) * b(2, 2) - b(0, 2) * b(2, 0), a12 = b(0, 1) * b(2, 0) - b(0, 0) * b(2, 1),
               a20 = b(0, 1) * b(1, 2) - b(0, 2) * b(1, 1), a21 = b(0, 2) * b(1, 0) - b(0, 0) * b(1, 2),
               a22 = b(0, 0) * b(1, 1) - b(0, 1) * b(1, 0);
  const double det = b(0, 0) * a00 + b(0, 1) * a01 + b(0, 2) * a02;
  if (det_b) *det_b = det;
  const double adj_sq = a00 * a00 + a01 * a01 + a02 * a02 + a10 * a10 + a11 * a11 + a12 * a12 + a20 * a20 +
                        a21 * a21 + a22 * a22;
  double largest = q;
  if (p2 > 0.0) {
    const double p = std::sqrt(p2), inv_p2 = 1.0 / p2;
    const double det_m = d0 * (d1 * d2 - c12 * c12) - c01 * (c01 * d2 - c12 * c02) + c02 * (c01 * c12 - d1 * c02);
    const double r = 0.5 * det_m * p * inv_p2 * inv_p2;
    const double phi = std::acos(std::max(-1.0, std::min(1.0, r))) * kThird;
    largest = q + 2.0 * p * std::cos(phi);
  }
  if (!(largest > 0.0)) return Eigen::Vector3d::Zero();
  const double s1 = std::sqrt(largest), inv_largest = 1.0 / largest;
  const double product = std::abs(det) * s1 * inv_largest;                                     // s2 s3
  const double sum_sq = std::max((adj_sq - det * det * inv_largest) * inv_largest, 0.0);       // s2^2 + s3^2
  const double plus = std::sqrt(sum_sq + 2.0 * product);                                       // s2 + s3
  const double minus = std::sqrt(std::max(sum_sq - 2.0 * product, 0.0));                       // s2 - s3
  return Eigen::Vector3d(s1, std::min(0.5 * (plus + minus), s1), std::max(0.5 * (plus - minus), 0.0));
}

namespace {

enum class WeightedGap { unique, not_unique, below_rounding };

// The weighted gap test failed: is that the weights' doing alone? The same
// correspondences with equal weights must pass the tolerance (not collinear,
// not parallel), and the weighted gap must stay above B's rounding.
WeightedGap unique_by_geometry(double s1, double gap, const FitOptions& options, const Geometry* geometry) {
  if (!geometry || !geometry->weights || geometry->weights->values.empty() || !(s1 > 0.0)) {
    return WeightedGap::not_unique;
  }
  const FitWeights equal;
  const Moments g = geometry->directions ? accumulate_directions(*geometry->source, *geometry->target, equal)
                                         : accumulate(*geometry->source, *geometry->target, equal, geometry->center);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(g.cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d gs = svd.singularValues();
  const double d = svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0 ? -1.0 : 1.0;
  if (!(gs(0) > 0.0 && gs(1) + d * gs(2) > options.degeneracy_tolerance * gs(0))) return WeightedGap::not_unique;
  return gap > kRoundingFloor * s1 ? WeightedGap::unique : WeightedGap::below_rounding;
}

}  // namespace

void set_conditioning(const Eigen::Vector3d& sv_in, double det_in, const Moments& m, const FitOptions& options,
                      const char* reason, FitResult* result, const Geometry* geometry) {
  Eigen::Vector3d sv = sv_in;
  double det_b = det_in;
  // A small gap: the closed-form singular values (fast_singular_values) carry
  // det B's rounding ~eps s1^3 into s2 s3 and lose them; Jacobi's SVD keeps
  // each to ~eps s1 (the rare path only).
  if (sv(0) > 0.0 && !(sv(1) + (det_b < 0.0 ? -sv(2) : sv(2)) > 1e-2 * sv(0))) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
    sv = svd.singularValues();
    det_b = svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0 ? -1.0 : 1.0;
  }
  // Reported in data units: B = source_scale target_scale weight_scale cross
  // (0 or inf where the true value is outside double's range).
  result->singular_values = sv * m.source_scale;
  result->singular_values *= m.target_scale;
  result->singular_values *= m.weight_scale;
  result->determinant_sign = det_b < 0.0 ? -1.0 : 1.0;
  const double s1 = sv(0), s2 = sv(1), s3 = sv(2);
  const double gap = s2 + result->determinant_sign * s3;
  // Markley 1988: the loss Hessian about the optimum has eigenvalues
  // s2 + d s3 <= s1 + d s3 <= s1 + s2 (times 2); their ratio is in [0, 1].
  result->conditioning = s1 > 0.0 ? std::max(gap, 0.0) / (s1 + s2) : 0.0;
  result->coplanar = s3 <= options.degeneracy_tolerance * s1;
  result->reflection_fits_better = det_b < 0.0 && !result->coplanar;
  if (s1 > 0.0 && gap > options.degeneracy_tolerance * s1) return;
  const WeightedGap verdict = unique_by_geometry(s1, gap, options, geometry);
  if (verdict == WeightedGap::unique) return;
  std::string why = reason;
  if (verdict == WeightedGap::below_rounding) {
    why = "the weights leave the rotation undetermined in double precision: the weighted cross-covariance's "
          "conditioning " + format_number(result->conditioning) + " is below its rounding (" +
          format_number(kRoundingFloor) + "); the data with equal weights is not degenerate: narrow the weight ratio";
  } else if (s1 > 0.0 && det_b < 0.0 && s2 > options.degeneracy_tolerance * s1) {
    why = "the best orthogonal fit is a reflection with two equal singular values (s2 = s3 = " +
          format_number(result->singular_values(1)) + "): the rotation is not unique";
  }
  throw DegenerateInput(why);
}

void set_rotation(const Eigen::Quaterniond& q, FitResult* result) {
  result->quaternion = canonical(q.normalized());
  result->rotation = result->quaternion.toRotationMatrix();
}

void set_rotation_from_vector(const Eigen::Vector4d& v, FitResult* result) {
  // R(v) = I + (2 / |v|^2) (w [x]_x + [x]_x^2) for v = (w, x) of any length:
  // its one division runs beside the square root of the normalization.
  const double n2 = v.squaredNorm();
  const double inv_norm = 1.0 / std::sqrt(n2), s = 2.0 / n2;
  result->quaternion = canonical(Eigen::Quaterniond(v(0) * inv_norm, v(1) * inv_norm, v(2) * inv_norm, v(3) * inv_norm));
  const double w = v(0), x = v(1), y = v(2), z = v(3);
  const double sx = s * x, sy = s * y, sz = s * z;
  const double xx = sx * x, yy = sy * y, zz = sz * z, xy = sx * y, xz = sx * z, yz = sy * z;
  const double wx = sx * w, wy = sy * w, wz = sz * w;
  Eigen::Matrix3d& r = result->rotation;
  r(0, 0) = 1.0 - (yy + zz);
  r(0, 1) = xy - wz;
  r(0, 2) = xz + wy;
  r(1, 0) = xy + wz;
  r(1, 1) = 1.0 - (xx + zz);
  r(1, 2) = yz - wx;
  r(2, 0) = xz - wy;
  r(2, 1) = yz + wx;
  r(2, 2) = 1.0 - (xx + yy);
}

void set_rotation(const Eigen::Matrix3d& r, FitResult* result) {
  result->quaternion = quat_from_matrix(r);
  result->rotation = result->quaternion.toRotationMatrix();
}

void point_statistics(PointsView source, PointsView target, const FitWeights& weights,
                      const Moments& m, int parameters, FitResult* result) {
  // Everything in the normalized units of m (data / scale, weights /
  // weight_scale): c_n = c source_scale / target_scale is the scale between
  // normalized source and target, ss_n the normalized residual sum.
  const double c = result->scale;
  const double c_n = c * (m.source_scale / m.target_scale);
  const double spread_s = m.source_scatter.trace();
  const double total = m.target_spread + c_n * c_n * spread_s;
  double ss = total - 2.0 * c_n * result->rotation.cwiseProduct(m.cross).sum();
  // The identity loses ~eps * total to cancellation; below a safe multiple of
  // that, recompute the residuals from the data (divided by target_scale
  // before squaring: the squares of 1e-160 residuals are subnormal).
  if (ss < 1e4 * 2.2e-16 * total) {
    ss = 0.0;
    const Eigen::Matrix3d cr = c * result->rotation;
    const double inv_t = 1.0 / m.target_scale, inv_w = 1.0 / m.weight_scale;
    for (Eigen::Index i = 0; i < source.cols(); ++i) {
      const double wi = weights.values.empty() ? 1.0 : weights.values[static_cast<std::size_t>(i)] * inv_w;
      const Eigen::Vector3d r = target.col(i) - cr * source.col(i) - result->translation;
      ss += wi * (r * inv_t).squaredNorm();
    }
  }
  ss = std::max(ss, 0.0);
  result->rmse = std::sqrt(ss / m.weight_sum) * m.target_scale;
  // H = c^2 sum w (|s|^2 I - s s^T): Gauss-Newton information of the right
  // perturbation, the Jacobian of t - c R exp(e) s being c R [s]_x. In
  // normalized units H = target_scale^2 weight_scale H_n with
  // H_n = c_n^2 (spread_n I - scatter_n); the residual variance carries the
  // same factor, which cancels for relative weights.
  const Eigen::Matrix3d h_n = c_n * c_n * (spread_s * Eigen::Matrix3d::Identity() - m.source_scatter);
  const int dof = 3 * m.count - parameters;
  Eigen::Matrix3d covariance = h_n.inverse();
  if (weights.inverse_variances) {
    covariance /= m.target_scale;
    covariance /= m.target_scale;
    covariance /= m.weight_scale;
  } else {
    covariance *= dof > 0 ? ss / dof : std::numeric_limits<double>::quiet_NaN();
  }
  result->covariance = covariance;
  result->has_covariance = result->covariance.allFinite();
}

void direction_statistics(PointsView source, PointsView target, const Moments& m, const FitOptions& options,
                          FitResult* result) {
  // H = W I - S (S = sum w s s^T) is symmetric: its inverse is adj(H) / det H
  // with the six distinct cofactors, and only moments go into it, so that its
  // one division runs beside the solve. sigma^2 / det H is one product after
  // the residual sum (1 / dof is a constant).
  const double w = m.weight_sum;
  const Eigen::Matrix3d& s = m.source_scatter;
  const double h00 = w - s(0, 0), h11 = w - s(1, 1), h22 = w - s(2, 2);
  const double h01 = -s(0, 1), h02 = -s(0, 2), h12 = -s(1, 2);
  const double a00 = h11 * h22 - h12 * h12, a11 = h00 * h22 - h02 * h02, a22 = h00 * h11 - h01 * h01;
  const double a01 = h02 * h12 - h01 * h22, a02 = h01 * h12 - h02 * h11, a12 = h01 * h02 - h00 * h12;
  const double inv_det = 1.0 / (h00 * a00 + h01 * a01 + h02 * a02);
  const double inv_w = 1.0 / w;
  // tr(R^T B) as the sum of the elementwise product: 9 products, not 27.
  double ss = 2.0 * (w - result->rotation.cwiseProduct(m.cross).sum());
  // The identity loses ~eps * 2W to cancellation, which would report an
  // exact fit's rmse as ~1e-8 instead of ~1e-16: below a safe multiple of
  // that, the residuals of the unit directions are summed from the data (N
  // is small wherever a fit is exact enough to get here, and noisy data never do).
  if (ss < 1e4 * 2.2e-16 * 2.0 * w) {
    ss = 0.0;
    const double inv_scale = 1.0 / m.weight_scale;
    const FitWeights& weights = options.weights;
    for (Eigen::Index i = 0; i < source.cols(); ++i) {
      const double wi = weights.values.empty() ? 1.0 : weights.values[static_cast<std::size_t>(i)] * inv_scale;
      if (wi == 0) continue;
      const Eigen::Vector3d r =  // stableNormalized: directions of length 1e-300 are valid input
          target.col(i).stableNormalized() - result->rotation * source.col(i).stableNormalized();
      ss += wi * r.squaredNorm();
    }
  }
  ss = std::max(ss, 0.0);
  result->rmse = std::sqrt(ss * inv_w);
  const int dof = 2 * m.count - 3;
  double sigma_sq = 1.0 / m.weight_scale;  // inverse variances: H = weight_scale H_n
  if (!options.weights.inverse_variances) {
    sigma_sq = dof > 0 ? ss * (1.0 / dof) : std::numeric_limits<double>::quiet_NaN();
  }
  const double f = sigma_sq * inv_det;
  Eigen::Matrix3d& p = result->covariance;
  p(0, 0) = f * a00;
  p(1, 1) = f * a11;
  p(2, 2) = f * a22;
  p(0, 1) = p(1, 0) = f * a01;
  p(0, 2) = p(2, 0) = f * a02;
  p(1, 2) = p(2, 1) = f * a12;
  result->has_covariance = p.allFinite();
}

Eigen::Matrix4d davenport_matrix(const Eigen::Matrix3d& b) {
  const double trace = b.trace();
  const Eigen::Vector3d z(b(2, 1) - b(1, 2), b(0, 2) - b(2, 0), b(1, 0) - b(0, 1));
  Eigen::Matrix4d k;
  k(0, 0) = trace;
  k.block<1, 3>(0, 1) = z.transpose();
  k.block<3, 1>(1, 0) = z;
  k.block<3, 3>(1, 1) = b + b.transpose() - trace * Eigen::Matrix3d::Identity();
  return k;
}

SvdFactors cross_svd(const Eigen::Matrix3d& b) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
  SvdFactors f{svd.matrixU(), svd.matrixV(), svd.singularValues(), 1.0};
  f.d = (f.u * f.v.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return f;
}

}  // namespace detail
}  // namespace estimate
}  // namespace rotkit
