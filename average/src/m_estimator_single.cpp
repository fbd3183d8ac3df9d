// Newton's sums in single precision (m_estimator.h: m_estimator_sums_single):
// the early full-data Newton passes of the robust means, whose step needs
// only ~1e-3 relative accuracy, at 8 float lanes with AVX2 + FMA (a portable
// float loop elsewhere), the samples converted on the fly.
//
// Per sample, with d = b^-1 q = (w, v), the sign folded (a = |w|, v times
// sign(w)), s = |v| and theta / 2 = atan2(s, a):
//
//   range      t = tan(.)          theta / 2
//   direct     s / a               atan(t)              (s <= T a)
//   near pi    a / s               pi/2 - atan(t)       (a <= T s)
//   middle     (s - a) / (s + a)   pi/4 + atan(t)
//
// with T = tan(pi/8), so |t| <= T and atan(t) = t g, g = 1 + z P(z), z = t^2,
// P a degree 4 polynomial fitted here (least squares in the relative error
// with Lawson reweighting towards minimax over z in [0, T^2]: relative error
// 7e-10 in exact arithmetic, below float's rounding, so that the float
// residuals carry no systematic error beyond rounding).
//
// The Newton sums of m_estimator.h in terms of v (e = (theta / s) v):
//   pull    += w omega (theta / s) v
//   hessian += w [omega c I + (f'' - omega c) / s^2 v v^T],
// c = (theta/2) cot(theta/2) = (theta/2) a / s, f'' = omega + theta^2 omega'/theta.
// In the direct range (theta up to pi/4, s down to 0) both are written without
// a division by s: theta / s = 2 g / a, c = atan(t) / t = g, and
// (f'' - omega c) / s^2 = (4 g^2 omega'/theta - omega P) / a^2 (from
// 1 - g = -z P and theta^2 = 4 z g^2), so the identity needs no series.
//
// Accuracy: each sample's terms carry float rounding (~1e-7 relative),
// random from sample to sample; partial sums of 32 terms per lane go into
// double sums, so a sum over 10^6 samples keeps ~1e-7 / sqrt(N) relative
// error in its random part. The residuals are those of b = the estimate
// rounded to float (then normalized in double): every formula is invariant
// to the scale of d, so the sums are those at b exactly, and the caller
// steps from b; the estimate's rounding (~6e-8 rad) never enters the step.
#include <algorithm>
#include <cmath>
#include <limits>

#include "m_estimator.h"
#include "rotkit/core/detail/loss_slope.h"
#include "simd_lanes.h"

namespace rotkit {
namespace average {
namespace detail {

namespace {

constexpr float kTanEighthPi = 0.414213562373095f;
constexpr float kHalfPiF = 1.57079632679489662f;
constexpr float kQuarterPiF = 0.785398163397448310f;
// P(z) of atan(t) = t (1 + z P(z)), fitted as the file's comment says.
constexpr float kA0 = -0.3333331550519128f;
constexpr float kA1 = 0.199984894340948f;
constexpr float kA2 = -0.14243848706970183f;
constexpr float kA3 = 0.10596001387365057f;
constexpr float kA4 = -0.06083453023884481f;

// omega = rho'(theta^2) and omega'(theta) / theta = 2 rho''(theta^2) in
// float: loss_slope's expressions, rearranged to one division (soft_l1's
// 1 / sum = d1^2, Geman-McClure's ratio / d = ratio^2 / c^2).
template <LossKind K>
inline void loss_single(float theta, float theta2, float c, float inv_c2, float* omega, float* opr) {
  if constexpr (K == LossKind::huber) {
    if (!(theta > c)) {
      *omega = 1.0f;
      *opr = 0.0f;
    } else {
      *omega = c / theta;
      *opr = -*omega / theta2;
    }
  } else if constexpr (K == LossKind::soft_l1) {
    const float d1 = 1.0f / std::sqrt(1.0f + theta2 * inv_c2);
    *omega = d1;
    *opr = -d1 * d1 * d1 * inv_c2;
  } else if constexpr (K == LossKind::cauchy) {
    const float v = 1.0f / (1.0f + theta2 * inv_c2);
    *omega = v;
    *opr = -2.0f * v * v * inv_c2;
  } else if constexpr (K == LossKind::arctan) {
    const float x = theta2 * inv_c2;
    const float v = 1.0f / (1.0f + x * x);
    *omega = v;
    *opr = -4.0f * x * v * v * inv_c2;
  } else {
    static_assert(K == LossKind::geman_mcclure, "the losses of single_precision_applies");
    const float ratio = 1.0f / (1.0f + theta2 * inv_c2);  // c^2 / (c^2 + theta^2)
    *omega = ratio * ratio;
    *opr = -4.0f * ratio * ratio * ratio * inv_c2;
  }
}

// The portable loop (and the AVX2 path's tail): the same operations per
// sample, each sample's terms added to the double sums.
template <LossKind K>
void accumulate_single(const float* b, float c, const Eigen::Quaterniond* q, const double* w, std::size_t n,
                       MAccumulator* acc) {
  const float inv_c2 = 1.0f / (c * c);
  MAccumulator a = *acc;
  for (std::size_t k = 0; k < n; ++k) {
    const float wk = w ? static_cast<float>(w[k]) : 1.0f;
    if (wk == 0) continue;
    const float qx = static_cast<float>(q[k].x()), qy = static_cast<float>(q[k].y());
    const float qz = static_cast<float>(q[k].z()), qw = static_cast<float>(q[k].w());
    // d = b^-1 q, b = (bw, bx, by, bz) given as its conjugate's coefficients (x, y, z, w).
    const float bx = b[0], by = b[1], bz = b[2], bw = b[3];
    float dw = bw * qw - bx * qx - by * qy - bz * qz;
    float dx = bw * qx + bx * qw + by * qz - bz * qy;
    float dy = bw * qy + by * qw + bz * qx - bx * qz;
    float dz = bw * qz + bz * qw + bx * qy - by * qx;
    if (dw < 0) {
      dw = -dw;
      dx = -dx;
      dy = -dy;
      dz = -dz;
    }
    const float s2 = dx * dx + dy * dy + dz * dz;
    const float s = std::sqrt(s2);
    const float inv_s = 1.0f / std::max(s, std::numeric_limits<float>::min());
    const bool direct = s <= kTanEighthPi * dw;
    const bool near_pi = !direct && dw <= kTanEighthPi * s;
    const float num = direct ? s : near_pi ? dw : s - dw;
    const float den = direct ? dw : near_pi ? s : s + dw;
    const float inv_den = 1.0f / den;
    const float t = num * inv_den, z = t * t;
    const float p = (((kA4 * z + kA3) * z + kA2) * z + kA1) * z + kA0;
    const float g = 1.0f + z * p;
    const float at = t * g;
    const float half = direct ? at : near_pi ? kHalfPiF - at : kQuarterPiF + at;
    const float theta = 2.0f * half, theta2 = theta * theta;
    float omega, opr;
    loss_single<K>(theta, theta2, c, inv_c2, &omega, &opr);
    const float ratio = direct ? 2.0f * g * inv_den : theta * inv_s;  // theta / s
    const float cot = direct ? g : half * dw * inv_s;                 // (theta/2) cot(theta/2)
    const float coef = direct ? (4.0f * g * g * opr - omega * p) * (inv_den * inv_den)
                              : (omega * (1.0f - cot) + theta2 * opr) * (inv_s * inv_s);
    const double wo = static_cast<double>(wk * omega), wr = wo * static_cast<double>(ratio);
    a.px += wr * dx;
    a.py += wr * dy;
    a.pz += wr * dz;
    a.omega_sum += wo;
    a.h_iso += wo * static_cast<double>(cot);
    const double wc = static_cast<double>(wk * coef);
    a.hxx += wc * (dx * dx); a.hxy += wc * (dx * dy); a.hxz += wc * (dx * dz);
    a.hyy += wc * (dy * dy); a.hyz += wc * (dy * dz); a.hzz += wc * (dz * dz);
  }
  *acc = a;
}

#if ROTKIT_SIMD_HAVE_AVX2_FMA
struct SingleLanes {
  __m256 px, py, pz, omega_sum, h_iso, hxx, hxy, hxz, hyy, hyz, hzz;
};

ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void add_lanes(__m256 v, __m256d* acc) {
  acc[0] = _mm256_add_pd(acc[0], _mm256_cvtps_pd(_mm256_castps256_ps128(v)));
  acc[1] = _mm256_add_pd(acc[1], _mm256_cvtps_pd(_mm256_extractf128_ps(v, 1)));
}

// Quaternion i (x, y, z, w doubles) as 4 floats.
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE __m128 quat_floats(const double* q) {
  return _mm256_cvtpd_ps(_mm256_loadu_pd(q));
}

template <LossKind K>
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void loss_lanes(__m256 theta, __m256 theta2, __m256 c, __m256 inv_c2,
                                                               __m256* omega, __m256* opr) {
  const __m256 one = _mm256_set1_ps(1.0f);
  if constexpr (K == LossKind::huber) {
    const __m256 beyond = _mm256_cmp_ps(theta, c, _CMP_GT_OQ);
    const __m256 w = _mm256_div_ps(c, _mm256_max_ps(theta, c));  // 1 within the scale
    *omega = w;
    *opr = _mm256_and_ps(_mm256_div_ps(_mm256_sub_ps(_mm256_setzero_ps(), w), _mm256_max_ps(theta2, _mm256_mul_ps(c, c))),
                         beyond);
  } else if constexpr (K == LossKind::soft_l1) {
    const __m256 d1 = _mm256_div_ps(one, _mm256_sqrt_ps(_mm256_fmadd_ps(theta2, inv_c2, one)));
    *omega = d1;
    *opr = _mm256_sub_ps(_mm256_setzero_ps(), _mm256_mul_ps(_mm256_mul_ps(d1, d1), _mm256_mul_ps(d1, inv_c2)));
  } else if constexpr (K == LossKind::cauchy) {
    const __m256 v = _mm256_div_ps(one, _mm256_fmadd_ps(theta2, inv_c2, one));
    *omega = v;
    *opr = _mm256_mul_ps(_mm256_set1_ps(-2.0f), _mm256_mul_ps(_mm256_mul_ps(v, v), inv_c2));
  } else if constexpr (K == LossKind::arctan) {
    const __m256 x = _mm256_mul_ps(theta2, inv_c2);
    const __m256 v = _mm256_div_ps(one, _mm256_fmadd_ps(x, x, one));
    *omega = v;
    *opr = _mm256_mul_ps(_mm256_set1_ps(-4.0f), _mm256_mul_ps(_mm256_mul_ps(x, inv_c2), _mm256_mul_ps(v, v)));
  } else {
    static_assert(K == LossKind::geman_mcclure, "the losses of single_precision_applies");
    const __m256 ratio = _mm256_div_ps(one, _mm256_fmadd_ps(theta2, inv_c2, one));
    const __m256 r2 = _mm256_mul_ps(ratio, ratio);
    *omega = r2;
    *opr = _mm256_mul_ps(_mm256_set1_ps(-4.0f), _mm256_mul_ps(r2, _mm256_mul_ps(ratio, inv_c2)));
  }
}

// Samples [0, n8) (n8 a multiple of 8), 8 at a time: per lane, the float
// terms of 32 samples at most before they go into the double sums.
template <LossKind K>
ROTKIT_SIMD_TARGET_AVX2_FMA void accumulate_single_avx2(const float* b, float c_scalar, const Eigen::Quaterniond* q,
                                                        const double* w, std::size_t n8, MAccumulator* acc) {
  const __m256 bx = _mm256_set1_ps(b[0]), by = _mm256_set1_ps(b[1]), bz = _mm256_set1_ps(b[2]),
               bw = _mm256_set1_ps(b[3]);
  const __m256 one = _mm256_set1_ps(1.0f), two = _mm256_set1_ps(2.0f), four = _mm256_set1_ps(4.0f);
  const __m256 tan8 = _mm256_set1_ps(kTanEighthPi), sign_bit = _mm256_set1_ps(-0.0f);
  const __m256 c = _mm256_set1_ps(c_scalar), inv_c2 = _mm256_set1_ps(1.0f / (c_scalar * c_scalar));
  const __m256 tiny = _mm256_set1_ps(std::numeric_limits<float>::min());
  const __m256 a0 = _mm256_set1_ps(kA0), a1 = _mm256_set1_ps(kA1), a2 = _mm256_set1_ps(kA2), a3 = _mm256_set1_ps(kA3),
               a4 = _mm256_set1_ps(kA4);
  const double* qd = q->coeffs().data();
  __m256d sums[22];
  for (__m256d& v : sums) v = _mm256_setzero_pd();
  constexpr std::size_t kBlock = 8 * 32;
  for (std::size_t first = 0; first < n8; first += kBlock) {
    const std::size_t last = std::min(n8, first + kBlock);
    const __m256 zero = _mm256_setzero_ps();
    SingleLanes l{zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero};
    for (std::size_t k = first; k < last; k += 8) {
      const double* p = qd + 4 * k;
      // Rows (q_i | q_i+4), then a 4x4 transpose within each 128-bit half:
      // X = (x_k .. x_k+7) in order, and so on.
      const __m256 r04 = _mm256_insertf128_ps(_mm256_castps128_ps256(quat_floats(p)), quat_floats(p + 16), 1);
      const __m256 r15 = _mm256_insertf128_ps(_mm256_castps128_ps256(quat_floats(p + 4)), quat_floats(p + 20), 1);
      const __m256 r26 = _mm256_insertf128_ps(_mm256_castps128_ps256(quat_floats(p + 8)), quat_floats(p + 24), 1);
      const __m256 r37 = _mm256_insertf128_ps(_mm256_castps128_ps256(quat_floats(p + 12)), quat_floats(p + 28), 1);
      const __m256 t0 = _mm256_unpacklo_ps(r04, r15), t1 = _mm256_unpackhi_ps(r04, r15);
      const __m256 t2 = _mm256_unpacklo_ps(r26, r37), t3 = _mm256_unpackhi_ps(r26, r37);
      const __m256 qx = _mm256_shuffle_ps(t0, t2, 0x44), qy = _mm256_shuffle_ps(t0, t2, 0xEE);
      const __m256 qz = _mm256_shuffle_ps(t1, t3, 0x44), qw = _mm256_shuffle_ps(t1, t3, 0xEE);
      __m256 wk = one;
      if (w) {
        wk = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm256_cvtpd_ps(_mm256_loadu_pd(w + k))),
                                  _mm256_cvtpd_ps(_mm256_loadu_pd(w + k + 4)), 1);
      }
      __m256 dw = _mm256_fnmadd_ps(bz, qz, _mm256_fnmadd_ps(by, qy, _mm256_fnmadd_ps(bx, qx, _mm256_mul_ps(bw, qw))));
      __m256 dx = _mm256_fnmadd_ps(bz, qy, _mm256_fmadd_ps(by, qz, _mm256_fmadd_ps(bx, qw, _mm256_mul_ps(bw, qx))));
      __m256 dy = _mm256_fnmadd_ps(bx, qz, _mm256_fmadd_ps(bz, qx, _mm256_fmadd_ps(by, qw, _mm256_mul_ps(bw, qy))));
      __m256 dz = _mm256_fnmadd_ps(by, qx, _mm256_fmadd_ps(bx, qy, _mm256_fmadd_ps(bz, qw, _mm256_mul_ps(bw, qz))));
      const __m256 flip = _mm256_and_ps(dw, sign_bit);  // the sign of w onto every component
      dw = _mm256_xor_ps(dw, flip);
      dx = _mm256_xor_ps(dx, flip);
      dy = _mm256_xor_ps(dy, flip);
      dz = _mm256_xor_ps(dz, flip);
      const __m256 s2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
      const __m256 s = _mm256_sqrt_ps(s2);
      const __m256 inv_s = _mm256_div_ps(one, _mm256_max_ps(s, tiny));
      const __m256 direct = _mm256_cmp_ps(s, _mm256_mul_ps(tan8, dw), _CMP_LE_OQ);
      const __m256 near_pi = _mm256_andnot_ps(direct, _mm256_cmp_ps(dw, _mm256_mul_ps(tan8, s), _CMP_LE_OQ));
      const __m256 num = _mm256_blendv_ps(_mm256_blendv_ps(_mm256_sub_ps(s, dw), dw, near_pi), s, direct);
      const __m256 den = _mm256_blendv_ps(_mm256_blendv_ps(_mm256_add_ps(s, dw), s, near_pi), dw, direct);
      const __m256 inv_den = _mm256_div_ps(one, den);
      const __m256 t = _mm256_mul_ps(num, inv_den), z = _mm256_mul_ps(t, t);
      __m256 poly = _mm256_fmadd_ps(a4, z, a3);
      poly = _mm256_fmadd_ps(poly, z, a2);
      poly = _mm256_fmadd_ps(poly, z, a1);
      poly = _mm256_fmadd_ps(poly, z, a0);
      const __m256 g = _mm256_fmadd_ps(z, poly, one);
      const __m256 at = _mm256_mul_ps(t, g);
      const __m256 half = _mm256_blendv_ps(
          _mm256_blendv_ps(_mm256_add_ps(_mm256_set1_ps(kQuarterPiF), at), _mm256_sub_ps(_mm256_set1_ps(kHalfPiF), at),
                           near_pi),
          at, direct);
      const __m256 theta = _mm256_mul_ps(two, half), theta2 = _mm256_mul_ps(theta, theta);
      __m256 omega, opr;
      loss_lanes<K>(theta, theta2, c, inv_c2, &omega, &opr);
      const __m256 ratio = _mm256_blendv_ps(_mm256_mul_ps(theta, inv_s), _mm256_mul_ps(_mm256_mul_ps(two, g), inv_den),
                                            direct);  // theta / s
      const __m256 cot = _mm256_blendv_ps(_mm256_mul_ps(_mm256_mul_ps(half, dw), inv_s), g, direct);
      const __m256 coef_direct = _mm256_mul_ps(_mm256_fmsub_ps(_mm256_mul_ps(four, _mm256_mul_ps(g, g)), opr,
                                                               _mm256_mul_ps(omega, poly)),
                                               _mm256_mul_ps(inv_den, inv_den));
      const __m256 coef_other = _mm256_mul_ps(_mm256_fmadd_ps(omega, _mm256_sub_ps(one, cot), _mm256_mul_ps(theta2, opr)),
                                              _mm256_mul_ps(inv_s, inv_s));
      const __m256 coef = _mm256_mul_ps(wk, _mm256_blendv_ps(coef_other, coef_direct, direct));
      const __m256 wo = _mm256_mul_ps(wk, omega), wr = _mm256_mul_ps(wo, ratio);
      l.px = _mm256_fmadd_ps(wr, dx, l.px);
      l.py = _mm256_fmadd_ps(wr, dy, l.py);
      l.pz = _mm256_fmadd_ps(wr, dz, l.pz);
      l.omega_sum = _mm256_add_ps(l.omega_sum, wo);
      l.h_iso = _mm256_fmadd_ps(wo, cot, l.h_iso);
      const __m256 cx = _mm256_mul_ps(coef, dx), cy = _mm256_mul_ps(coef, dy);
      l.hxx = _mm256_fmadd_ps(cx, dx, l.hxx);
      l.hxy = _mm256_fmadd_ps(cx, dy, l.hxy);
      l.hxz = _mm256_fmadd_ps(cx, dz, l.hxz);
      l.hyy = _mm256_fmadd_ps(cy, dy, l.hyy);
      l.hyz = _mm256_fmadd_ps(cy, dz, l.hyz);
      l.hzz = _mm256_fmadd_ps(_mm256_mul_ps(coef, dz), dz, l.hzz);
    }
    const __m256 parts[11] = {l.px, l.py, l.pz, l.omega_sum, l.h_iso, l.hxx, l.hxy, l.hxz, l.hyy, l.hyz, l.hzz};
    for (int j = 0; j < 11; ++j) add_lanes(parts[j], sums + 2 * j);
  }
  double* fields[11] = {&acc->px,  &acc->py,  &acc->pz,  &acc->omega_sum, &acc->h_iso, &acc->hxx,
                        &acc->hxy, &acc->hxz, &acc->hyy, &acc->hyz,       &acc->hzz};
  for (int j = 0; j < 11; ++j) *fields[j] += lane_sum(_mm256_add_pd(sums[2 * j], sums[2 * j + 1]));
}
#endif  // ROTKIT_SIMD_HAVE_AVX2_FMA

}  // namespace

bool single_precision_applies(const Influence& f) {
  if (f.l1) return false;
  switch (f.loss.kind) {
    case LossKind::huber:
    case LossKind::soft_l1:
    case LossKind::cauchy:
    case LossKind::arctan:
    case LossKind::geman_mcclure:
      // Scales whose c^2 and the weights' powers stay normal floats with
      // room (theta^4 / c^4 up to ~1e18 at kSingleMinScaleRad).
      return f.loss.scale >= kSingleMinScaleRad && f.loss.scale <= kSingleMaxScaleRad;
    default:
      return false;
  }
}

MSums m_estimator_sums_single(const Prepared& in, const Eigen::Quaterniond& mean, Eigen::Quaterniond* base,
                              const Influence& f) {
  // b: the estimate rounded to float, the point the sums are at.
  const float b[4] = {static_cast<float>(mean.x()), static_cast<float>(mean.y()), static_cast<float>(mean.z()),
                      static_cast<float>(mean.w())};
  *base = Eigen::Quaterniond(b[3], b[0], b[1], b[2]);
  base->normalize();
  const float conj[4] = {-b[0], -b[1], -b[2], b[3]};
  const SampleSpan samples = in.samples();
  const std::size_t n = samples.size();
  const double* weights = in.unit_weights ? nullptr : in.scaled_weights.data();
  const float c = static_cast<float>(f.loss.scale);
  MAccumulator acc;
  rotkit::detail::with_loss_kind(f.loss.kind, [&](auto tag) {
    constexpr LossKind K = decltype(tag)::kind;
    if constexpr (K == LossKind::huber || K == LossKind::soft_l1 || K == LossKind::cauchy || K == LossKind::arctan ||
                  K == LossKind::geman_mcclure) {
      std::size_t done = 0;
#if ROTKIT_SIMD_HAVE_AVX2_FMA
      if (simd::use_avx2_fma()) {
        done = n - n % 8;
        if (done > 0) accumulate_single_avx2<K>(conj, c, samples.data(), weights, done, &acc);
      }
#endif
      if (done < n) accumulate_single<K>(conj, c, samples.data() + done, weights ? weights + done : nullptr, n - done,
                                         &acc);
    }
    return 0;
  });
  return acc.sums();
}

}  // namespace detail
}  // namespace average
}  // namespace rotkit
