// Batched residual angles and rotation vectors (detail/residual_kernels.h).
//
// Per sample, with d = m^-1 q = (w, v) and the sign of w folded (q and -q are
// one rotation, theta in [0, pi]):
//
//   s = |v|,  theta / 2 = atan2(s, |w|) =
//     atan(s / w)                          if s <= 0.66 w         (direct)
//     pi/4 + atan((s - w) / (s + w))       if 0.66 w < s, 0.66 s < w  (middle)
//     pi/2 - atan(w / s)                   if w <= 0.66 s         (near pi)
//
// so atan is only ever needed on [-0.66, 0.66], where Cephes' rational
// atan(t) = t + t z P(z) / Q(z), z = t^2 (S. Moshier, Cephes Math Library,
// atan.c: degree 4 over a monic degree 5, relative error about 1e-16 there)
// is accurate. s - w is exact in the middle range (Sterbenz: s / w in
// (0.66, 1.52) lies in [1/2, 2]), so each reduced argument carries one
// rounding. pi/4 and pi/2 are added as a double plus their rounding error
// (Cephes' MOREBITS), which keeps theta near pi to an ulp and theta <= fl(pi).
//
// The rotation vector is e = sign(w) (theta / s) v, with theta / s written as
// 2 (atan(t) / t) / w = 2 (1 + z P / Q) / w in the direct range: no 0 / 0 at
// the identity and full relative precision for tiny s.
//
// Tiny |v| (every component below 2^-480, i.e. theta below about 1e-144):
// v and w are both scaled by 2^600 first (exact), so |v|^2 neither
// underflows nor goes subnormal; theta depends on the ratio s / w only and
// e on theta / s times v, so nothing is scaled back.
//
// Variants measured and dropped (in cache, 2048 samples, AVX-512, the fastest
// of 4000 alternating runs against this code; 2026-12-22): one division for
// both t and k (1 / (den s) in the middle range, each quotient corrected by an
// FMA residual, bitwise the same results) 10-17% slower: the FMA pipes, not
// the divider, were then the limit; Estrin's scheme for P and Q (a shorter
// chain) and unmasked stores for full blocks: no change (within 2%).
//
// Every step is branch-free (the ranges are selected, not branched on), so
// the AVX2 kernel runs it on 4 samples per register; the baseline runs the
// same operations per sample. On the AVX2 path the tail of n % 4 samples
// goes through the same 4-lane block padded with the identity, so on either
// path a sample's result does not depend on n or on its position.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#if !defined(__clang__)
// GCC 12's AVX-512 intrinsics start from _mm512_undefined_pd(), which its
// -Wmaybe-uninitialized reports inside the header (GCC bug 105593, fixed in
// 13); the state applies to the headers' lines, included below.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif  // x86-64, GCC or Clang

#include "rotkit/core/detail/residual_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "rotkit/core/detail/simd_dispatch.h"


namespace rotkit {
namespace detail {
namespace {

// Cephes atan.c, P (degree 4) and Q (monic, degree 5) in z = t^2.
constexpr double kP0 = -8.750608600031904122785e-1;
constexpr double kP1 = -1.615753718733365076637e1;
constexpr double kP2 = -7.500855792314704667340e1;
constexpr double kP3 = -1.228866684490136173410e2;
constexpr double kP4 = -6.485021904942025371773e1;
constexpr double kQ0 = 2.485846490142306297962e1;
constexpr double kQ1 = 1.650270098316988542046e2;
constexpr double kQ2 = 4.328810604912902668951e2;
constexpr double kQ3 = 4.853903996359136964868e2;
constexpr double kQ4 = 1.945506571482613964425e2;

/// The reduction's switch points (Cephes' 0.66): the rational is used on
/// |t| <= 0.66 (the middle range's |t| is at most (1 - 0.66) / 1.66 = 0.21).
constexpr double kDirectLimit = 0.66;
/// pi/2 and pi/4 as a double plus the rest (pi/2 - fl(pi/2) = Cephes' MOREBITS).
constexpr double kHalfPiHi = 1.57079632679489655800e+00;
constexpr double kHalfPiLo = 6.123233995736765886130e-17;
constexpr double kQuarterPiHi = 7.85398163397448278999e-01;
constexpr double kQuarterPiLo = 3.061616997868382943065e-17;
/// Below this largest |v_i|, |v|^2 would lose bits to underflow: scale first.
constexpr double kTinyComponent = 0x1p-480;
constexpr double kTinyScale = 0x1p600;
/// |v|^2 (unscaled) below this for every lane where some component is below
/// kTinyComponent: largest < 2^-480 gives |v|^2 <= 3 largest^2 (1 + 3 eps)
/// < 2^-958. The vector paths test this first and run the exact test and
/// the scaling only for a block with such a lane (almost never), which
/// gives the values of scaling every lane (by 1 where not tiny).
constexpr double kMaybeTinySquare = 0x1p-958;

/// c ? a : b on the bits (branch-free).
inline double select(bool c, double a, double b) {
  std::uint64_t ua, ub;
  std::memcpy(&ua, &a, sizeof ua);
  std::memcpy(&ub, &b, sizeof ub);
  const std::uint64_t mask = 0 - static_cast<std::uint64_t>(c);
  const std::uint64_t r = (ua & mask) | (ub & ~mask);
  double out;
  std::memcpy(&out, &r, sizeof out);
  return out;
}
/// c ? -a : a on the bits.
inline double flip_sign(bool c, double a) {
  std::uint64_t ua;
  std::memcpy(&ua, &a, sizeof ua);
  ua ^= static_cast<std::uint64_t>(c) << 63;
  std::memcpy(&a, &ua, sizeof ua);
  return a;
}

/// The baseline: one sample, the same operations as a lane of the AVX2
/// block, without explicit FMA (a compiler may still contract a * b + c
/// where the baseline target has FMA, as GCC does on aarch64). Writes theta
/// and, when `e` is not null, e and, when `half_cot` is not null too,
/// (theta/2) cot(theta/2).
ROTKIT_SIMD_INLINE void residual_one(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double* theta_out,
                                     double* e, double* half_cot = nullptr) {
  // Hamilton product d = a b (Eigen's component formulas).
  double w = a.w() * b.w() - a.x() * b.x() - a.y() * b.y() - a.z() * b.z();
  double x = a.w() * b.x() + a.x() * b.w() + a.y() * b.z() - a.z() * b.y();
  double y = a.w() * b.y() + a.y() * b.w() + a.z() * b.x() - a.x() * b.z();
  double z = a.w() * b.z() + a.z() * b.w() + a.x() * b.y() - a.y() * b.x();
  const bool w_negative = w < 0;  // -0 counts as +0, as in so3::log_quat
  w = std::abs(w);
  const double largest = std::max(std::abs(x), std::max(std::abs(y), std::abs(z)));
  if (largest < kTinyComponent) {
    w *= kTinyScale;
    x *= kTinyScale;
    y *= kTinyScale;
    z *= kTinyScale;
  }
  const double s = std::sqrt(x * x + y * y + z * z);
  const bool direct = s <= kDirectLimit * w;
  const bool near_pi = w <= kDirectLimit * s;
  // Selects on the bits, not branches: the range changes at random from
  // sample to sample, and a mispredicted branch costs more than the
  // arithmetic (GCC turns ?: on doubles into jumps here).
  const double num = select(direct, s, select(near_pi, w, s - w));  // middle range also for NaN, which propagates
  const double den = select(direct, w, select(near_pi, s, s + w));
  const double base_hi = select(direct, 0.0, select(near_pi, kHalfPiHi, kQuarterPiHi));
  const double base_lo = select(direct, 0.0, select(near_pi, kHalfPiLo, kQuarterPiLo));
  const double t = num / den;
  const double zz = t * t;
  const double p = (((kP0 * zz + kP1) * zz + kP2) * zz + kP3) * zz + kP4;
  const double q = ((((zz + kQ0) * zz + kQ1) * zz + kQ2) * zz + kQ3) * zz + kQ4;
  const double zpq = zz * p / q;  // atan(t) / t - 1
  const double atan_t = t + t * zpq;
  const double half = base_hi + (flip_sign(near_pi && !direct, atan_t) + base_lo);
  const double theta = 2.0 * half;
  *theta_out = theta;
  if (e) {
    const double k_abs = select(direct, 2.0 * (1.0 + zpq), theta) / select(direct, w, s);
    const double k = flip_sign(w_negative, k_abs);
    e[0] = k * x;
    e[1] = k * y;
    e[2] = k * z;
    // (theta/2) cot(theta/2) = (theta/2) |w| / s = |k| |w| / 2 (scale-free:
    // |k| = theta / s scales as 1 / s where w scales as s).
    if (half_cot) *half_cot = (k_abs * w) * 0.5;
  }
}

#if ROTKIT_SIMD_HAVE_AVX2_FMA

// A block of 4 samples in two stages, so that the loops below can run them
// software-pipelined: stage A of block i + 1 (product, |v|, range
// reduction, t = num / den) is issued beside stage B of block i (the atan
// rational, theta, e). Each block's dependency chain is ~150 cycles long
// (a square root, 3 divisions and two Horner chains in sequence) against
// ~90 instructions; run one block after the other, the out-of-order window
// (on AMD Zen 4 the FP scheduler) fills with the waiting instructions of
// about 1.3 blocks, so the loop ran at the chain's latency, not at the
// units' throughput (measured: 5.9 ns per sample in cache; pipelined, 4.7).
// The stages are the same operations in the same order as one block, so
// each sample's result is bitwise the same either way.

/// Stage A's results: what stage B needs of a block of 4 samples.
struct Block4State {
  __m256d t;                 ///< the reduced atan argument num / den
  __m256d s, w, x, y, z;     ///< |v|, |w| and v (all scaled by 2^600 when tiny)
  __m256d base_hi, base_lo;  ///< 0, pi/4 or pi/2 as double + rest
  __m256d w_negative;        ///< sign(w) as the sign bit alone
  __m256d direct, near_pi;   ///< the range masks
};

/// Stage A of 4 samples. `q` points at 4 consecutive quaternions (Eigen
/// order x, y, z, w each).
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void block4_stage_a(const double* m, const double* q, Block4State* out) {
  // Structure of arrays: X = (x0, x1, x2, x3), ... (a 4x4 transpose).
  const __m256d r0 = _mm256_loadu_pd(q), r1 = _mm256_loadu_pd(q + 4);
  const __m256d r2 = _mm256_loadu_pd(q + 8), r3 = _mm256_loadu_pd(q + 12);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  const __m256d bx = _mm256_permute2f128_pd(t0, t2, 0x20), bz = _mm256_permute2f128_pd(t0, t2, 0x31);
  const __m256d by = _mm256_permute2f128_pd(t1, t3, 0x20), bw = _mm256_permute2f128_pd(t1, t3, 0x31);
  const __m256d ax = _mm256_set1_pd(m[0]), ay = _mm256_set1_pd(m[1]);
  const __m256d az = _mm256_set1_pd(m[2]), aw = _mm256_set1_pd(m[3]);

  // d = a b, each component one FMA chain.
  __m256d w = _mm256_fnmadd_pd(az, bz, _mm256_fnmadd_pd(ay, by, _mm256_fnmadd_pd(ax, bx, _mm256_mul_pd(aw, bw))));
  __m256d x = _mm256_fnmadd_pd(az, by, _mm256_fmadd_pd(ay, bz, _mm256_fmadd_pd(ax, bw, _mm256_mul_pd(aw, bx))));
  __m256d y = _mm256_fnmadd_pd(ax, bz, _mm256_fmadd_pd(az, bx, _mm256_fmadd_pd(ay, bw, _mm256_mul_pd(aw, by))));
  __m256d z = _mm256_fnmadd_pd(ay, bx, _mm256_fmadd_pd(ax, by, _mm256_fmadd_pd(az, bw, _mm256_mul_pd(aw, bz))));

  const __m256d sign_bit = _mm256_set1_pd(-0.0);
  // sign(w) as the sign bit alone (w = -0 counts as +, as w < 0 does).
  const __m256d w_negative = _mm256_and_pd(_mm256_cmp_pd(w, _mm256_setzero_pd(), _CMP_LT_OQ), sign_bit);
  w = _mm256_andnot_pd(sign_bit, w);
  // The tiny test in a branch (kMaybeTinySquare): the values are those of
  // the unconditional scaling (a multiplication by 1 elsewhere), with its
  // 9 operations off the usual path.
  __m256d v2 = _mm256_fmadd_pd(z, z, _mm256_fmadd_pd(y, y, _mm256_mul_pd(x, x)));
  if (_mm256_movemask_pd(_mm256_cmp_pd(v2, _mm256_set1_pd(kMaybeTinySquare), _CMP_LT_OQ)) != 0) {
    const __m256d largest = _mm256_max_pd(_mm256_andnot_pd(sign_bit, x),
                                          _mm256_max_pd(_mm256_andnot_pd(sign_bit, y), _mm256_andnot_pd(sign_bit, z)));
    const __m256d scale = _mm256_blendv_pd(_mm256_set1_pd(1.0), _mm256_set1_pd(kTinyScale),
                                           _mm256_cmp_pd(largest, _mm256_set1_pd(kTinyComponent), _CMP_LT_OQ));
    w = _mm256_mul_pd(w, scale);
    x = _mm256_mul_pd(x, scale);
    y = _mm256_mul_pd(y, scale);
    z = _mm256_mul_pd(z, scale);
    v2 = _mm256_fmadd_pd(z, z, _mm256_fmadd_pd(y, y, _mm256_mul_pd(x, x)));
  }
  const __m256d s = _mm256_sqrt_pd(v2);

  const __m256d limit = _mm256_set1_pd(kDirectLimit);
  const __m256d direct = _mm256_cmp_pd(s, _mm256_mul_pd(limit, w), _CMP_LE_OQ);
  const __m256d near_pi = _mm256_andnot_pd(direct, _mm256_cmp_pd(w, _mm256_mul_pd(limit, s), _CMP_LE_OQ));
  // The middle range first, then overwritten where another range holds.
  __m256d num = _mm256_sub_pd(s, w), den = _mm256_add_pd(s, w);
  __m256d base_hi = _mm256_set1_pd(kQuarterPiHi), base_lo = _mm256_set1_pd(kQuarterPiLo);
  num = _mm256_blendv_pd(_mm256_blendv_pd(num, w, near_pi), s, direct);
  den = _mm256_blendv_pd(_mm256_blendv_pd(den, s, near_pi), w, direct);
  base_hi = _mm256_blendv_pd(_mm256_blendv_pd(base_hi, _mm256_set1_pd(kHalfPiHi), near_pi), _mm256_setzero_pd(), direct);
  base_lo = _mm256_blendv_pd(_mm256_blendv_pd(base_lo, _mm256_set1_pd(kHalfPiLo), near_pi), _mm256_setzero_pd(), direct);

  out->t = _mm256_div_pd(num, den);
  out->s = s;
  out->w = w;
  out->x = x;
  out->y = y;
  out->z = z;
  out->base_hi = base_hi;
  out->base_lo = base_lo;
  out->w_negative = w_negative;
  out->direct = direct;
  out->near_pi = near_pi;
}

/// Stage B: theta (and e, in 3 registers, when wanted; and (theta/2)
/// cot(theta/2) with kWantHalfCot) of the block stage A prepared.
template <bool kWantRotvec, bool kWantHalfCot = false>
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void block4_stage_b(const Block4State& a, __m256d* theta_out,
                                                                   __m256d* ex, __m256d* ey, __m256d* ez,
                                                                   __m256d* half_cot) {
  const __m256d sign_bit = _mm256_set1_pd(-0.0);
  const __m256d t = a.t, s = a.s, w = a.w, direct = a.direct, near_pi = a.near_pi;
  const __m256d zz = _mm256_mul_pd(t, t);
  __m256d p = _mm256_fmadd_pd(_mm256_set1_pd(kP0), zz, _mm256_set1_pd(kP1));
  p = _mm256_fmadd_pd(p, zz, _mm256_set1_pd(kP2));
  p = _mm256_fmadd_pd(p, zz, _mm256_set1_pd(kP3));
  p = _mm256_fmadd_pd(p, zz, _mm256_set1_pd(kP4));
  __m256d qq = _mm256_add_pd(zz, _mm256_set1_pd(kQ0));
  qq = _mm256_fmadd_pd(qq, zz, _mm256_set1_pd(kQ1));
  qq = _mm256_fmadd_pd(qq, zz, _mm256_set1_pd(kQ2));
  qq = _mm256_fmadd_pd(qq, zz, _mm256_set1_pd(kQ3));
  qq = _mm256_fmadd_pd(qq, zz, _mm256_set1_pd(kQ4));
  const __m256d zpq = _mm256_div_pd(_mm256_mul_pd(zz, p), qq);
  __m256d atan_t = _mm256_fmadd_pd(t, zpq, t);
  atan_t = _mm256_xor_pd(atan_t, _mm256_and_pd(near_pi, sign_bit));  // pi/2 - atan(w / s)
  const __m256d half = _mm256_add_pd(a.base_hi, _mm256_add_pd(atan_t, a.base_lo));
  const __m256d theta = _mm256_add_pd(half, half);
  *theta_out = theta;
  if (kWantRotvec) {
    const __m256d two = _mm256_set1_pd(2.0);
    const __m256d k_num = _mm256_blendv_pd(theta, _mm256_fmadd_pd(two, zpq, two), direct);
    const __m256d k_den = _mm256_blendv_pd(s, w, direct);
    const __m256d k_abs = _mm256_div_pd(k_num, k_den);
    const __m256d k = _mm256_xor_pd(k_abs, a.w_negative);
    *ex = _mm256_mul_pd(k, a.x);
    *ey = _mm256_mul_pd(k, a.y);
    *ez = _mm256_mul_pd(k, a.z);
    if (kWantHalfCot) *half_cot = _mm256_mul_pd(_mm256_mul_pd(k_abs, w), _mm256_set1_pd(0.5));
  }
}

/// The kLanes quaternions from samples[i]: in place for a full block, else
/// (the tail, `valid` < kLanes of them) a copy padded with the identity in
/// `padded` (4 kLanes doubles).
template <std::size_t kLanes>
inline const double* lane_source(const Eigen::Quaterniond* samples, std::size_t i, std::size_t valid, double* padded) {
  if (valid == kLanes) return samples[i].coeffs().data();
  for (std::size_t j = 0; j < kLanes; ++j) {
    for (int c = 0; c < 4; ++c) padded[4 * j + c] = j < valid ? samples[i + j].coeffs()[c] : (c == 3 ? 1.0 : 0.0);
  }
  return padded;
}

/// `valid` lanes of v to dst (all 4 in one store for a full block).
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void store_lanes4(double* dst, __m256d v, std::size_t valid) {
  if (valid == 4) {
    _mm256_storeu_pd(dst, v);
  } else {
    alignas(32) double out[4];
    _mm256_store_pd(out, v);
    std::copy(out, out + valid, dst);
  }
}

// The pipelined loop, written once: stage A of block i + 1 beside stage B
// of block i over [0, n), each block's lanes handed to a sink (theta and,
// with kWantRotvec, e; `valid` of the 4 lanes are samples i, i + 1, ...).
// Sinks are structs whose operator() carries the target attribute: a
// lambda's body would be compiled for the default target, where the AVX2
// intrinsics do not inline.
template <bool kWantRotvec, class Sink, bool kWantHalfCot = false>
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void for_each_block4(const Eigen::Quaterniond& m_conj,
                                                                    const Eigen::Quaterniond* samples, std::size_t n,
                                                                    Sink& sink) {
  const double* m = m_conj.coeffs().data();
  __m256d theta, ex = _mm256_setzero_pd(), ey = ex, ez = ex, half_cot = ex;
  double padded[16];
  Block4State current{}, next{};
  if (n > 0) block4_stage_a(m, lane_source<4>(samples, 0, std::min<std::size_t>(4, n), padded), &current);
  for (std::size_t i = 0; i < n; i += 4) {
    const std::size_t valid = std::min<std::size_t>(4, n - i);
    if (i + 4 < n) block4_stage_a(m, lane_source<4>(samples, i + 4, std::min<std::size_t>(4, n - i - 4), padded), &next);
    block4_stage_b<kWantRotvec, kWantHalfCot>(current, &theta, &ex, &ey, &ez, &half_cot);
    current = next;
    sink(i, valid, theta, ex, ey, ez, half_cot);
  }
}

/// theta to angles[i].
struct AnglesSink4 {
  double* angles;
  ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void operator()(std::size_t i, std::size_t valid, __m256d theta,
                                                                 __m256d, __m256d, __m256d, __m256d) {
    store_lanes4(angles + i, theta, valid);
  }
};

/// (ex, ey, ez) lanes to 4 rows (e_j, junk) of a 4x4 transpose.
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void rotvec_rows(__m256d ex, __m256d ey, __m256d ez, __m256d rows[4]) {
  const __m256d t0 = _mm256_unpacklo_pd(ex, ey), t1 = _mm256_unpackhi_pd(ex, ey);
  const __m256d t2 = _mm256_unpacklo_pd(ez, ez), t3 = _mm256_unpackhi_pd(ez, ez);
  rows[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  rows[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  rows[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  rows[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/// e interleaved to rotvecs[3 i ..] and, when not null, theta to angles[i].
struct RotvecsSink4 {
  double* rotvecs;
  double* angles;
  ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void operator()(std::size_t i, std::size_t valid, __m256d theta,
                                                                 __m256d ex, __m256d ey, __m256d ez, __m256d) {
    __m256d rows[4];
    rotvec_rows(ex, ey, ez, rows);
    double* out = rotvecs + 3 * i;
    if (valid == 4) {
      // Overlapping stores in order: each row's 4th lane is overwritten by
      // the next row's first; the last row stores 3 lanes only.
      _mm256_storeu_pd(out, rows[0]);
      _mm256_storeu_pd(out + 3, rows[1]);
      _mm256_storeu_pd(out + 6, rows[2]);
      _mm_storeu_pd(out + 9, _mm256_castpd256_pd128(rows[3]));
      _mm_store_sd(out + 11, _mm256_extractf128_pd(rows[3], 1));
    } else {
      alignas(32) double tail[4][4];
      for (int j = 0; j < 4; ++j) _mm256_store_pd(tail[j], rows[j]);
      for (std::size_t j = 0; j < valid; ++j) std::copy(tail[j], tail[j] + 3, out + 3 * j);
    }
    if (angles) store_lanes4(angles + i, theta, valid);
  }
};

/// The rotation vectors as three arrays (structure of arrays): the lanes as
/// they come out of stage B, without RotvecsSink4's transpose, for callers
/// that read them back into lanes (the statistics pass).
/// With kHalfCot, (theta/2) cot(theta/2) to half_cot too.
template <bool kHalfCot>
struct SoaSink4 {
  double *ex_out, *ey_out, *ez_out, *angles, *half_cot_out;
  ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void operator()(std::size_t i, std::size_t valid, __m256d theta,
                                                                 __m256d ex, __m256d ey, __m256d ez,
                                                                 __m256d half_cot) {
    store_lanes4(ex_out + i, ex, valid);
    store_lanes4(ey_out + i, ey, valid);
    store_lanes4(ez_out + i, ez, valid);
    store_lanes4(angles + i, theta, valid);
    if (kHalfCot) store_lanes4(half_cot_out + i, half_cot, valid);
  }
};

/// residual_sums' lanes: sum w e, sum w theta^2, max theta over w > 0.
struct SumsSink4 {
  const double* weights;
  __m256d sx, sy, sz, sq, mx;
  ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void operator()(std::size_t i, std::size_t valid, __m256d theta,
                                                                 __m256d ex, __m256d ey, __m256d ez, __m256d) {
    __m256d w;
    if (valid == 4) {
      w = weights ? _mm256_loadu_pd(weights + i) : _mm256_set1_pd(1.0);
    } else {
      // The padding's lanes get weight 0: they add 0 and leave the max alone.
      alignas(32) double tail[4] = {0, 0, 0, 0};
      for (std::size_t j = 0; j < valid; ++j) tail[j] = weights ? weights[i + j] : 1.0;
      w = _mm256_load_pd(tail);
    }
    sx = _mm256_fmadd_pd(w, ex, sx);
    sy = _mm256_fmadd_pd(w, ey, sy);
    sz = _mm256_fmadd_pd(w, ez, sz);
    sq = _mm256_fmadd_pd(_mm256_mul_pd(w, theta), theta, sq);
    const __m256d positive = _mm256_cmp_pd(w, _mm256_setzero_pd(), _CMP_GT_OQ);
    mx = _mm256_max_pd(mx, _mm256_and_pd(positive, theta));
  }
};

ROTKIT_SIMD_TARGET_AVX2_FMA void residual_angles_avx2(const Eigen::Quaterniond& m_conj,
                                                      const Eigen::Quaterniond* samples, std::size_t n,
                                                      double* angles) {
  AnglesSink4 sink{angles};
  for_each_block4<false>(m_conj, samples, n, sink);
}

ROTKIT_SIMD_TARGET_AVX2_FMA void residual_rotvecs_avx2(const Eigen::Quaterniond& m_conj,
                                                       const Eigen::Quaterniond* samples, std::size_t n,
                                                       double* rotvecs, double* angles) {
  RotvecsSink4 sink{rotvecs, angles};
  for_each_block4<true>(m_conj, samples, n, sink);
}

ROTKIT_SIMD_TARGET_AVX2_FMA void residual_rotvecs_soa_avx2(const Eigen::Quaterniond& m_conj,
                                                           const Eigen::Quaterniond* samples, std::size_t n, double* ex,
                                                           double* ey, double* ez, double* angles, double* half_cot) {
  if (half_cot) {
    SoaSink4<true> sink{ex, ey, ez, angles, half_cot};
    for_each_block4<true, SoaSink4<true>, true>(m_conj, samples, n, sink);
  } else {
    SoaSink4<false> sink{ex, ey, ez, angles, nullptr};
    for_each_block4<true>(m_conj, samples, n, sink);
  }
}

ROTKIT_SIMD_TARGET_AVX2_FMA ResidualSums residual_sums_avx2(const Eigen::Quaterniond& m_conj,
                                                            const Eigen::Quaterniond* samples, std::size_t n,
                                                            const double* weights) {
  const __m256d zero = _mm256_setzero_pd();
  SumsSink4 sink{weights, zero, zero, zero, zero, zero};
  for_each_block4<true>(m_conj, samples, n, sink);
  alignas(32) double lanes[5][4];
  _mm256_store_pd(lanes[0], sink.sx);
  _mm256_store_pd(lanes[1], sink.sy);
  _mm256_store_pd(lanes[2], sink.sz);
  _mm256_store_pd(lanes[3], sink.sq);
  _mm256_store_pd(lanes[4], sink.mx);
  ResidualSums out;
  out.rotvec_sum = Eigen::Vector3d((lanes[0][0] + lanes[0][1]) + (lanes[0][2] + lanes[0][3]),
                                   (lanes[1][0] + lanes[1][1]) + (lanes[1][2] + lanes[1][3]),
                                   (lanes[2][0] + lanes[2][1]) + (lanes[2][2] + lanes[2][3]));
  out.angle_sq_sum = (lanes[3][0] + lanes[3][1]) + (lanes[3][2] + lanes[3][3]);
  out.max_angle = std::max(std::max(lanes[4][0], lanes[4][1]), std::max(lanes[4][2], lanes[4][3]));
  return out;
}

// The AVX-512 refinement (simd::use_avx512()): block4's stages on 8 lanes,
// the same operations in the same order (a mask blend or a masked multiply
// where block4 blends or multiplies by 1), so each sample's theta and e are
// bitwise those of the AVX2 path (tested). On AMD Zen 4 a 512-bit operation
// is one entry of the out-of-order window for 8 samples, so twice the
// samples are in flight: 4.9 -> ~3 ns per rotation vector, in cache.

/// Stage A's results for 8 samples (masks where Block4State has lanes).
struct Block8State {
  __m512d t, s, w, x, y, z, base_hi, base_lo;
  __mmask8 w_negative, direct, near_pi;
};

/// Stage A of 8 samples: `q` points at 8 consecutive quaternions (x, y, z, w each).
ROTKIT_SIMD_TARGET_AVX512 ROTKIT_SIMD_INLINE void block8_stage_a(const double* m, const double* q, Block8State* out) {
  // Structure of arrays: X = (x0, ..., x7), ...: pairs of samples' x and y
  // (z and w) gathered from two registers, then the halves joined.
  const __m512d r0 = _mm512_loadu_pd(q), r1 = _mm512_loadu_pd(q + 8);
  const __m512d r2 = _mm512_loadu_pd(q + 16), r3 = _mm512_loadu_pd(q + 24);
  const __m512i ixy = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13), izw = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);
  const __m512d xy01 = _mm512_permutex2var_pd(r0, ixy, r1), zw01 = _mm512_permutex2var_pd(r0, izw, r1);
  const __m512d xy23 = _mm512_permutex2var_pd(r2, ixy, r3), zw23 = _mm512_permutex2var_pd(r2, izw, r3);
  // (Permutes, not _mm512_shuffle_f64x2, whose header trips GCC 12's -Wmaybe-uninitialized.)
  const __m512i lo = _mm512_setr_epi64(0, 1, 2, 3, 8, 9, 10, 11), hi = _mm512_setr_epi64(4, 5, 6, 7, 12, 13, 14, 15);
  const __m512d bx = _mm512_permutex2var_pd(xy01, lo, xy23), by = _mm512_permutex2var_pd(xy01, hi, xy23);
  const __m512d bz = _mm512_permutex2var_pd(zw01, lo, zw23), bw = _mm512_permutex2var_pd(zw01, hi, zw23);
  const __m512d ax = _mm512_set1_pd(m[0]), ay = _mm512_set1_pd(m[1]);
  const __m512d az = _mm512_set1_pd(m[2]), aw = _mm512_set1_pd(m[3]);
  __m512d w = _mm512_fnmadd_pd(az, bz, _mm512_fnmadd_pd(ay, by, _mm512_fnmadd_pd(ax, bx, _mm512_mul_pd(aw, bw))));
  __m512d x = _mm512_fnmadd_pd(az, by, _mm512_fmadd_pd(ay, bz, _mm512_fmadd_pd(ax, bw, _mm512_mul_pd(aw, bx))));
  __m512d y = _mm512_fnmadd_pd(ax, bz, _mm512_fmadd_pd(az, bx, _mm512_fmadd_pd(ay, bw, _mm512_mul_pd(aw, by))));
  __m512d z = _mm512_fnmadd_pd(ay, bx, _mm512_fmadd_pd(ax, by, _mm512_fmadd_pd(az, bw, _mm512_mul_pd(aw, bz))));
  out->w_negative = _mm512_cmp_pd_mask(w, _mm512_setzero_pd(), _CMP_LT_OQ);
  w = _mm512_abs_pd(w);
  // The tiny test in a branch (kMaybeTinySquare): the values are those of
  // the unconditional scaling, with its 9 operations off the usual path.
  __m512d v2 = _mm512_fmadd_pd(z, z, _mm512_fmadd_pd(y, y, _mm512_mul_pd(x, x)));
  if (_mm512_cmp_pd_mask(v2, _mm512_set1_pd(kMaybeTinySquare), _CMP_LT_OQ) != 0) {
    const __m512d largest = _mm512_max_pd(_mm512_abs_pd(x), _mm512_max_pd(_mm512_abs_pd(y), _mm512_abs_pd(z)));
    const __mmask8 tiny = _mm512_cmp_pd_mask(largest, _mm512_set1_pd(kTinyComponent), _CMP_LT_OQ);
    const __m512d scale = _mm512_set1_pd(kTinyScale);
    w = _mm512_mask_mul_pd(w, tiny, w, scale);
    x = _mm512_mask_mul_pd(x, tiny, x, scale);
    y = _mm512_mask_mul_pd(y, tiny, y, scale);
    z = _mm512_mask_mul_pd(z, tiny, z, scale);
    v2 = _mm512_fmadd_pd(z, z, _mm512_fmadd_pd(y, y, _mm512_mul_pd(x, x)));
  }
  const __m512d s = _mm512_sqrt_pd(v2);
  const __m512d limit = _mm512_set1_pd(kDirectLimit);
  const __mmask8 direct = _mm512_cmp_pd_mask(s, _mm512_mul_pd(limit, w), _CMP_LE_OQ);
  const __mmask8 near_pi = _mm512_kandn(direct, _mm512_cmp_pd_mask(w, _mm512_mul_pd(limit, s), _CMP_LE_OQ));
  __m512d num = _mm512_sub_pd(s, w), den = _mm512_add_pd(s, w);
  num = _mm512_mask_blend_pd(direct, _mm512_mask_blend_pd(near_pi, num, w), s);
  den = _mm512_mask_blend_pd(direct, _mm512_mask_blend_pd(near_pi, den, s), w);
  const __m512d base_hi = _mm512_mask_blend_pd(near_pi, _mm512_set1_pd(kQuarterPiHi), _mm512_set1_pd(kHalfPiHi));
  const __m512d base_lo = _mm512_mask_blend_pd(near_pi, _mm512_set1_pd(kQuarterPiLo), _mm512_set1_pd(kHalfPiLo));
  out->base_hi = _mm512_mask_blend_pd(direct, base_hi, _mm512_setzero_pd());
  out->base_lo = _mm512_mask_blend_pd(direct, base_lo, _mm512_setzero_pd());
  out->t = _mm512_div_pd(num, den);
  out->s = s;
  out->w = w;
  out->x = x;
  out->y = y;
  out->z = z;
  out->direct = direct;
  out->near_pi = near_pi;
}

/// Stage B of 8 samples (block4_stage_b's operations).
template <bool kWantRotvec, bool kWantHalfCot = false>
ROTKIT_SIMD_TARGET_AVX512 ROTKIT_SIMD_INLINE void block8_stage_b(const Block8State& a, __m512d* theta_out, __m512d* ex,
                                                                 __m512d* ey, __m512d* ez, __m512d* half_cot) {
  const __m512d sign_bit = _mm512_set1_pd(-0.0);
  const __m512d t = a.t;
  const __m512d zz = _mm512_mul_pd(t, t);
  __m512d p = _mm512_fmadd_pd(_mm512_set1_pd(kP0), zz, _mm512_set1_pd(kP1));
  p = _mm512_fmadd_pd(p, zz, _mm512_set1_pd(kP2));
  p = _mm512_fmadd_pd(p, zz, _mm512_set1_pd(kP3));
  p = _mm512_fmadd_pd(p, zz, _mm512_set1_pd(kP4));
  __m512d qq = _mm512_add_pd(zz, _mm512_set1_pd(kQ0));
  qq = _mm512_fmadd_pd(qq, zz, _mm512_set1_pd(kQ1));
  qq = _mm512_fmadd_pd(qq, zz, _mm512_set1_pd(kQ2));
  qq = _mm512_fmadd_pd(qq, zz, _mm512_set1_pd(kQ3));
  qq = _mm512_fmadd_pd(qq, zz, _mm512_set1_pd(kQ4));
  const __m512d zpq = _mm512_div_pd(_mm512_mul_pd(zz, p), qq);
  __m512d atan_t = _mm512_fmadd_pd(t, zpq, t);
  atan_t = _mm512_mask_xor_pd(atan_t, a.near_pi, atan_t, sign_bit);  // pi/2 - atan(w / s)
  const __m512d half = _mm512_add_pd(a.base_hi, _mm512_add_pd(atan_t, a.base_lo));
  const __m512d theta = _mm512_add_pd(half, half);
  *theta_out = theta;
  if (kWantRotvec) {
    const __m512d two = _mm512_set1_pd(2.0);
    const __m512d k_num = _mm512_mask_blend_pd(a.direct, theta, _mm512_fmadd_pd(two, zpq, two));
    const __m512d k_den = _mm512_mask_blend_pd(a.direct, a.s, a.w);
    const __m512d k_abs = _mm512_div_pd(k_num, k_den);
    const __m512d k = _mm512_mask_xor_pd(k_abs, a.w_negative, k_abs, sign_bit);
    *ex = _mm512_mul_pd(k, a.x);
    *ey = _mm512_mul_pd(k, a.y);
    *ez = _mm512_mul_pd(k, a.z);
    if (kWantHalfCot) *half_cot = _mm512_mul_pd(_mm512_mul_pd(k_abs, a.w), _mm512_set1_pd(0.5));
  }
}

/// for_each_block4 on 8 lanes; the sinks below store with masks (a tail
/// writes its `valid` lanes only).
template <bool kWantRotvec, class Sink, bool kWantHalfCot = false>
ROTKIT_SIMD_TARGET_AVX512 ROTKIT_SIMD_INLINE void for_each_block8(const Eigen::Quaterniond& m_conj,
                                                                  const Eigen::Quaterniond* samples, std::size_t n,
                                                                  Sink& sink) {
  const double* m = m_conj.coeffs().data();
  __m512d theta, ex = _mm512_setzero_pd(), ey = ex, ez = ex, half_cot = ex;
  double padded[32];
  Block8State current{}, next{};
  if (n > 0) block8_stage_a(m, lane_source<8>(samples, 0, std::min<std::size_t>(8, n), padded), &current);
  for (std::size_t i = 0; i < n; i += 8) {
    const std::size_t valid = std::min<std::size_t>(8, n - i);
    if (i + 8 < n) block8_stage_a(m, lane_source<8>(samples, i + 8, std::min<std::size_t>(8, n - i - 8), padded), &next);
    block8_stage_b<kWantRotvec, kWantHalfCot>(current, &theta, &ex, &ey, &ez, &half_cot);
    current = next;
    sink(i, static_cast<__mmask8>((1u << valid) - 1u), theta, ex, ey, ez, half_cot);
  }
}

struct AnglesSink8 {
  double* angles;
  ROTKIT_SIMD_TARGET_AVX512 ROTKIT_SIMD_INLINE void operator()(std::size_t i, __mmask8 lanes, __m512d theta, __m512d,
                                                               __m512d, __m512d, __m512d) {
    _mm512_mask_storeu_pd(angles + i, lanes, theta);
  }
};

/// (ex, ey, ez) lanes to 24 interleaved doubles: each output register takes
/// its x and y from one two-source permute and its z lanes by mask.
struct RotvecsSink8 {
  double* rotvecs;
  double* angles;
  ROTKIT_SIMD_TARGET_AVX512 ROTKIT_SIMD_INLINE void operator()(std::size_t i, __mmask8 lanes, __m512d theta,
                                                               __m512d ex, __m512d ey, __m512d ez, __m512d) {
    const __m512i ixy0 = _mm512_setr_epi64(0, 8, 0, 1, 9, 0, 2, 10), iz0 = _mm512_setr_epi64(0, 0, 0, 0, 0, 1, 0, 0);
    const __m512i ixy1 = _mm512_setr_epi64(0, 3, 11, 0, 4, 12, 0, 5), iz1 = _mm512_setr_epi64(2, 0, 0, 3, 0, 0, 4, 0);
    const __m512i ixy2 = _mm512_setr_epi64(13, 0, 6, 14, 0, 7, 15, 0), iz2 = _mm512_setr_epi64(0, 5, 0, 0, 6, 0, 0, 7);
    const __m512d o0 = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(ex, ixy0, ey), 0x24, iz0, ez);
    const __m512d o1 = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(ex, ixy1, ey), 0x49, iz1, ez);
    const __m512d o2 = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(ex, ixy2, ey), 0x92, iz2, ez);
    double* out = rotvecs + 3 * i;
    if (lanes == 0xFF) {
      _mm512_storeu_pd(out, o0);
      _mm512_storeu_pd(out + 8, o1);
      _mm512_storeu_pd(out + 16, o2);
    } else {
      alignas(64) double tail[24];
      _mm512_store_pd(tail, o0);
      _mm512_store_pd(tail + 8, o1);
      _mm512_store_pd(tail + 16, o2);
      std::copy(tail, tail + 3 * static_cast<std::size_t>(__builtin_popcount(lanes)), out);
    }
    if (angles) _mm512_mask_storeu_pd(angles + i, lanes, theta);
  }
};

template <bool kHalfCot>
struct SoaSink8 {
  double *ex_out, *ey_out, *ez_out, *angles, *half_cot_out;
  ROTKIT_SIMD_TARGET_AVX512 ROTKIT_SIMD_INLINE void operator()(std::size_t i, __mmask8 lanes, __m512d theta,
                                                               __m512d ex, __m512d ey, __m512d ez, __m512d half_cot) {
    _mm512_mask_storeu_pd(ex_out + i, lanes, ex);
    _mm512_mask_storeu_pd(ey_out + i, lanes, ey);
    _mm512_mask_storeu_pd(ez_out + i, lanes, ez);
    _mm512_mask_storeu_pd(angles + i, lanes, theta);
    if (kHalfCot) _mm512_mask_storeu_pd(half_cot_out + i, lanes, half_cot);
  }
};

ROTKIT_SIMD_TARGET_AVX512 void residual_angles_avx512(const Eigen::Quaterniond& m_conj,
                                                      const Eigen::Quaterniond* samples, std::size_t n,
                                                      double* angles) {
  AnglesSink8 sink{angles};
  for_each_block8<false>(m_conj, samples, n, sink);
}

ROTKIT_SIMD_TARGET_AVX512 void residual_rotvecs_avx512(const Eigen::Quaterniond& m_conj,
                                                       const Eigen::Quaterniond* samples, std::size_t n,
                                                       double* rotvecs, double* angles) {
  RotvecsSink8 sink{rotvecs, angles};
  for_each_block8<true>(m_conj, samples, n, sink);
}

ROTKIT_SIMD_TARGET_AVX512 void residual_rotvecs_soa_avx512(const Eigen::Quaterniond& m_conj,
                                                           const Eigen::Quaterniond* samples, std::size_t n, double* ex,
                                                           double* ey, double* ez, double* angles, double* half_cot) {
  if (half_cot) {
    SoaSink8<true> sink{ex, ey, ez, angles, half_cot};
    for_each_block8<true, SoaSink8<true>, true>(m_conj, samples, n, sink);
  } else {
    SoaSink8<false> sink{ex, ey, ez, angles, nullptr};
    for_each_block8<true>(m_conj, samples, n, sink);
  }
}

#endif  // ROTKIT_SIMD_HAVE_AVX2_FMA

}  // namespace

void residual_angles(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                     double* angles) {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx512()) return residual_angles_avx512(m_conj, samples, n, angles);
  if (simd::use_avx2_fma()) return residual_angles_avx2(m_conj, samples, n, angles);
#endif
  for (std::size_t i = 0; i < n; ++i) residual_one(m_conj, samples[i], angles + i, nullptr);
}

void residual_rotvecs(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                      double* rotvecs, double* angles) {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx512()) return residual_rotvecs_avx512(m_conj, samples, n, rotvecs, angles);
  if (simd::use_avx2_fma()) return residual_rotvecs_avx2(m_conj, samples, n, rotvecs, angles);
#endif
  for (std::size_t i = 0; i < n; ++i) {
    double theta;
    residual_one(m_conj, samples[i], &theta, rotvecs + 3 * i);
    if (angles) angles[i] = theta;
  }
}

void residual_rotvecs_soa(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                          double* ex, double* ey, double* ez, double* angles, double* half_cot) {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx512()) return residual_rotvecs_soa_avx512(m_conj, samples, n, ex, ey, ez, angles, half_cot);
  if (simd::use_avx2_fma()) return residual_rotvecs_soa_avx2(m_conj, samples, n, ex, ey, ez, angles, half_cot);
#endif
  for (std::size_t i = 0; i < n; ++i) {
    double e[3];
    residual_one(m_conj, samples[i], angles + i, e, half_cot ? half_cot + i : nullptr);
    ex[i] = e[0];
    ey[i] = e[1];
    ez[i] = e[2];
  }
}

ResidualSums residual_sums(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                           const double* weights) {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx2_fma()) return residual_sums_avx2(m_conj, samples, n, weights);
#endif
  ResidualSums out;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    double theta, e[3];
    residual_one(m_conj, samples[i], &theta, e);
    out.rotvec_sum += w * Eigen::Vector3d(e[0], e[1], e[2]);
    out.angle_sq_sum += w * theta * theta;
    if (w > 0) out.max_angle = std::max(out.max_angle, theta);
  }
  return out;
}

}  // namespace detail
}  // namespace rotkit
