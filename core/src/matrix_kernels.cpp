// Batched matrix -> quaternion (detail/matrix_kernels.h).
//
// Per matrix R (Shepperd 1978; the same four branches as so3::quat_from_matrix):
//
//   pivot = the first maximum of (R00, R11, R22, trace)   (scipy's argmax order)
//   d     = 4 q_p^2 = 1 + trace for w, else 1 - trace + 2 R_ii for i = x, y, z
//           (= 1 + R_ii - R_jj - R_kk; scipy's form, one FMA)
//   c     = 4 q_p q:
//     w pivot: (w, x, y, z) = (d, R21 - R12, R02 - R20, R10 - R01)
//     x pivot: (R21 - R12, d, R01 + R10, R02 + R20)
//     y pivot: (R02 - R20, R01 + R10, d, R12 + R21)
//     z pivot: (R10 - R01, R02 + R20, R12 + R21, d)
//   q     = c / |c|   (times -1 for w_nonnegative when c_w < 0)
//
// The four candidates of d sum to 4 for every matrix, so the largest is >= 1:
// |c| >= d >= 1, no division by a small number and no underflow, whatever
// the input. |R|_F <= 2^340 keeps every intermediate finite (|c|^2 <=
// 16 * 2^680, the determinant's triple products <= 6 * 2^1020); above that
// a matrix goes through convert_one's rescaled path.
//
// The pivot and the signs are selects (the AVX2 block computes all six
// off-diagonal sums and differences and blends); the baseline runs the same
// operations per matrix with ?: (GCC turns those into branches or cmovs, and
// a branch on the pivot is what random input mispredicts, but the baseline
// is not the hot path where the AVX2 one exists).
//
// The checks: G = R R^T by rows (G_ab = row_a . row_b), det by cofactors of
// the first row; the range test on |R|_F^2 = G00 + G11 + G22 (the Gram
// diagonal the checks need anyway). With FMA on the AVX2 path their rounding
// differs from the baseline's by an ulp, which moves a result only for a
// matrix within an ulp of a tolerance (or of the range threshold, where the
// rescaled and the direct conversion agree to rounding).
#include "rotkit/core/detail/matrix_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "rotkit/core/detail/simd_dispatch.h"

#if ROTKIT_SIMD_HAVE_AVX2_FMA
#include <immintrin.h>
#endif

namespace rotkit {
namespace detail {
namespace {

/// Above this |R|_F^2 a matrix is converted after rescaling (see above):
/// below it every |R_ij| <= 2^340.
constexpr double kHugeFrobeniusSq = 0x1p680;

/// Index of R(i, j) among a matrix's 9 doubles.
template <MatrixLayout L>
constexpr int at(int i, int j) {
  return L == MatrixLayout::row_major ? 3 * i + j : i + 3 * j;
}

/// The conversion of one matrix with entries r[at(i, j)] (no range test):
/// the same operations as a lane of the AVX2 block.
template <MatrixLayout L>
ROTKIT_SIMD_INLINE void convert_plain(const double* r, bool fold_w, double* q) {
  const double r00 = r[at<L>(0, 0)], r01 = r[at<L>(0, 1)], r02 = r[at<L>(0, 2)];
  const double r10 = r[at<L>(1, 0)], r11 = r[at<L>(1, 1)], r12 = r[at<L>(1, 2)];
  const double r20 = r[at<L>(2, 0)], r21 = r[at<L>(2, 1)], r22 = r[at<L>(2, 2)];
  const double trace = (r00 + r11) + r22;
  // Priority: w if m3, else z if m2, else y if m1, else x (the first maximum).
  const bool m1 = r11 > r00;
  double best = m1 ? r11 : r00;
  const bool m2 = r22 > best;
  best = m2 ? r22 : best;
  const bool m3 = trace > best;
  const double rest = 1.0 - trace;
  const double d = m3 ? trace + 1.0 : m2 ? rest + 2.0 * r22 : m1 ? rest + 2.0 * r11 : rest + 2.0 * r00;
  const double a = r21 - r12, b = r02 - r20, c = r10 - r01;
  const double s01 = r01 + r10, s02 = r02 + r20, s12 = r12 + r21;
  const double w = m3 ? d : m2 ? c : m1 ? b : a;
  const double x = m3 ? a : m2 ? s02 : m1 ? s01 : d;
  const double y = m3 ? b : m2 ? s12 : m1 ? d : s01;
  const double z = m3 ? c : m2 ? d : m1 ? s12 : s02;
  const double norm_sq = ((w * w + x * x) + y * y) + z * z;
  double scale = 1.0 / std::sqrt(norm_sq);
  if (fold_w && w < 0) scale = -scale;
  q[0] = scale * x;
  q[1] = scale * y;
  q[2] = scale * z;
  q[3] = scale * w;
}

/// det(R) by cofactors of the first row (the AVX2 block's order).
template <MatrixLayout L>
ROTKIT_SIMD_INLINE double determinant(const double* r) {
  const double c0 = r[at<L>(1, 1)] * r[at<L>(2, 2)] - r[at<L>(1, 2)] * r[at<L>(2, 1)];
  const double c1 = r[at<L>(1, 0)] * r[at<L>(2, 2)] - r[at<L>(1, 2)] * r[at<L>(2, 0)];
  const double c2 = r[at<L>(1, 0)] * r[at<L>(2, 1)] - r[at<L>(1, 1)] * r[at<L>(2, 0)];
  return (r[at<L>(0, 0)] * c0 - r[at<L>(0, 1)] * c1) + r[at<L>(0, 2)] * c2;
}

/// The MatrixStatus bits of R (entries up to kHugeEntry: nothing overflows).
template <MatrixLayout L>
ROTKIT_SIMD_INLINE std::uint8_t check_plain(const double* r, const GramTolerance& tol) {
  double g[3][3];
  for (int a = 0; a < 3; ++a) {
    for (int b = a; b < 3; ++b) {
      g[a][b] = (r[at<L>(a, 0)] * r[at<L>(b, 0)] + r[at<L>(a, 1)] * r[at<L>(b, 1)]) + r[at<L>(a, 2)] * r[at<L>(b, 2)];
    }
  }
  const bool orthogonal = std::abs(g[0][0] - 1) <= tol.diagonal && std::abs(g[1][1] - 1) <= tol.diagonal &&
                          std::abs(g[2][2] - 1) <= tol.diagonal && std::abs(g[0][1]) <= tol.off_diagonal &&
                          std::abs(g[0][2]) <= tol.off_diagonal && std::abs(g[1][2]) <= tol.off_diagonal;
  std::uint8_t status = orthogonal ? kMatrixOk : kNotOrthogonal;
  if (determinant<L>(r) <= 0) status |= kNonPositiveDeterminant;
  return status;
}

/// |R|_F^2 by rows (the Gram diagonal's order).
template <MatrixLayout L>
ROTKIT_SIMD_INLINE double frobenius_sq(const double* r) {
  double rows[3];
  for (int a = 0; a < 3; ++a) {
    rows[a] = (r[at<L>(a, 0)] * r[at<L>(a, 0)] + r[at<L>(a, 1)] * r[at<L>(a, 1)]) + r[at<L>(a, 2)] * r[at<L>(a, 2)];
  }
  return (rows[0] + rows[1]) + rows[2];
}

/// One matrix, every input: the baseline's loop body, and the AVX2 block's
/// path for a lane with a huge or non-finite entry.
template <MatrixLayout L, bool kCheck>
ROTKIT_SIMD_INLINE void convert_one(const double* r, bool fold_w, double* q, const GramTolerance& tol,
                                    std::uint8_t* status) {
  if (frobenius_sq<L>(r) <= kHugeFrobeniusSq) {  // false for NaN, inf and overflow
    convert_plain<L>(r, fold_w, q);
    if (kCheck) *status = check_plain<L>(r, tol);
    return;
  }
  double largest = 0;
  bool finite = true;
  for (int k = 0; k < 9; ++k) {
    const double v = std::abs(r[k]);
    finite = finite && v <= std::numeric_limits<double>::max();  // false for NaN and inf
    largest = v > largest ? v : largest;
  }
  if (!finite) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    q[0] = q[1] = q[2] = q[3] = nan;
    if (kCheck) *status = static_cast<std::uint8_t>(kNotOrthogonal | (determinant<L>(r) <= 0 ? kNonPositiveDeterminant : 0));
    return;
  }
  // R * 2^-e, 2^e <= largest < 2^(e+1): exact, largest scaled entry in [1, 2)
  // (as so3::quat_from_matrix). Such a matrix is never orthogonal (G_aa >= 2^680 / 3).
  const double factor = std::ldexp(1.0, -std::ilogb(largest));
  double scaled[9];
  for (int k = 0; k < 9; ++k) scaled[k] = r[k] * factor;
  convert_plain<L>(scaled, fold_w, q);
  if (kCheck) *status = static_cast<std::uint8_t>(kNotOrthogonal | (determinant<L>(scaled) <= 0 ? kNonPositiveDeterminant : 0));
}

template <MatrixLayout L, bool kCheck>
std::size_t convert_baseline(const double* m, std::size_t n, bool fold_w, double* q, const GramTolerance& tol,
                             std::uint8_t* status) {
  std::size_t first = n;
  for (std::size_t i = 0; i < n; ++i) {
    convert_one<L, kCheck>(m + 9 * i, fold_w, q + 4 * i, tol, kCheck ? status + i : nullptr);
    if (kCheck && status[i] != kMatrixOk && first == n) first = i;
  }
  return first;
}

#if ROTKIT_SIMD_HAVE_AVX2_FMA

/// Byte j of kSpread[mask] is bit j of mask (4 lanes' flags to 4 status bytes).
constexpr std::uint32_t kSpread[16] = {0x00000000, 0x00000001, 0x00000100, 0x00000101, 0x00010000, 0x00010001,
                                       0x00010100, 0x00010101, 0x01000000, 0x01000001, 0x01000100, 0x01000101,
                                       0x01010000, 0x01010001, 0x01010100, 0x01010101};

/// 4 matrices (36 consecutive doubles at p) -> e[k] = entry k of each, one lane per matrix.
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void load_transposed(const double* p, __m256d e[9]) {
  for (int half = 0; half < 2; ++half) {
    const int o = 4 * half;
    const __m256d a0 = _mm256_loadu_pd(p + o), a1 = _mm256_loadu_pd(p + 9 + o);
    const __m256d a2 = _mm256_loadu_pd(p + 18 + o), a3 = _mm256_loadu_pd(p + 27 + o);
    const __m256d u0 = _mm256_unpacklo_pd(a0, a1), u1 = _mm256_unpackhi_pd(a0, a1);
    const __m256d u2 = _mm256_unpacklo_pd(a2, a3), u3 = _mm256_unpackhi_pd(a2, a3);
    e[o + 0] = _mm256_permute2f128_pd(u0, u2, 0x20);
    e[o + 1] = _mm256_permute2f128_pd(u1, u3, 0x20);
    e[o + 2] = _mm256_permute2f128_pd(u0, u2, 0x31);
    e[o + 3] = _mm256_permute2f128_pd(u1, u3, 0x31);
  }
  e[8] = _mm256_set_pd(p[35], p[26], p[17], p[8]);
}

/// Converts the 4 matrices at p into out[16] (x, y, z, w each); with kCheck,
/// returns the lanes' flags as (det bits) | (not-orthogonal bits) << 4, and
/// always the lanes needing convert_one in bits 8..11.
template <MatrixLayout L, bool kCheck>
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE int block4(const double* p, __m256d fold_mask, const GramTolerance& tol,
                                                          double* out) {
  __m256d e[9];
  load_transposed(p, e);
  const __m256d r00 = e[at<L>(0, 0)], r01 = e[at<L>(0, 1)], r02 = e[at<L>(0, 2)];
  const __m256d r10 = e[at<L>(1, 0)], r11 = e[at<L>(1, 1)], r12 = e[at<L>(1, 2)];
  const __m256d r20 = e[at<L>(2, 0)], r21 = e[at<L>(2, 1)], r22 = e[at<L>(2, 2)];
  const __m256d sign_bit = _mm256_set1_pd(-0.0);
  const __m256d one = _mm256_set1_pd(1.0);

  // The Gram diagonal (rows' squared norms): the range test of every lane,
  // and the checks' first three entries.
  const __m256d g00 = _mm256_fmadd_pd(r02, r02, _mm256_fmadd_pd(r01, r01, _mm256_mul_pd(r00, r00)));
  const __m256d g11 = _mm256_fmadd_pd(r12, r12, _mm256_fmadd_pd(r11, r11, _mm256_mul_pd(r10, r10)));
  const __m256d g22 = _mm256_fmadd_pd(r22, r22, _mm256_fmadd_pd(r21, r21, _mm256_mul_pd(r20, r20)));
  // Lanes above kHugeFrobeniusSq, NaN, inf or overflowed: convert_one.
  const int huge = _mm256_movemask_pd(_mm256_cmp_pd(_mm256_add_pd(_mm256_add_pd(g00, g11), g22),
                                                    _mm256_set1_pd(kHugeFrobeniusSq), _CMP_NLE_UQ));

  const __m256d trace = _mm256_add_pd(_mm256_add_pd(r00, r11), r22);
  const __m256d m1 = _mm256_cmp_pd(r11, r00, _CMP_GT_OQ);
  __m256d best = _mm256_blendv_pd(r00, r11, m1);
  const __m256d m2 = _mm256_cmp_pd(r22, best, _CMP_GT_OQ);
  best = _mm256_blendv_pd(best, r22, m2);
  const __m256d m3 = _mm256_cmp_pd(trace, best, _CMP_GT_OQ);
  // d = 1 + trace (w), else 1 - trace + 2 R_ii (scipy's form of 1 + R_ii - R_jj - R_kk).
  const __m256d rest = _mm256_sub_pd(one, trace), two = _mm256_set1_pd(2.0);
  const __m256d d = _mm256_blendv_pd(
      _mm256_blendv_pd(_mm256_blendv_pd(_mm256_fmadd_pd(two, r00, rest), _mm256_fmadd_pd(two, r11, rest), m1),
                       _mm256_fmadd_pd(two, r22, rest), m2),
      _mm256_add_pd(trace, one), m3);
  const __m256d a = _mm256_sub_pd(r21, r12), b = _mm256_sub_pd(r02, r20), c = _mm256_sub_pd(r10, r01);
  const __m256d s01 = _mm256_add_pd(r01, r10), s02 = _mm256_add_pd(r02, r20), s12 = _mm256_add_pd(r12, r21);
  // x pivot value, replaced by y's where m1, z's where m2, w's where m3.
  const __m256d w = _mm256_blendv_pd(_mm256_blendv_pd(_mm256_blendv_pd(a, b, m1), c, m2), d, m3);
  const __m256d x = _mm256_blendv_pd(_mm256_blendv_pd(_mm256_blendv_pd(d, s01, m1), s02, m2), a, m3);
  const __m256d y = _mm256_blendv_pd(_mm256_blendv_pd(_mm256_blendv_pd(s01, d, m1), s12, m2), b, m3);
  const __m256d z = _mm256_blendv_pd(_mm256_blendv_pd(_mm256_blendv_pd(s02, s12, m1), d, m2), c, m3);
  const __m256d norm_sq = _mm256_fmadd_pd(z, z, _mm256_fmadd_pd(y, y, _mm256_fmadd_pd(x, x, _mm256_mul_pd(w, w))));
  __m256d scale = _mm256_div_pd(one, _mm256_sqrt_pd(norm_sq));
  scale = _mm256_xor_pd(scale, _mm256_and_pd(_mm256_cmp_pd(w, _mm256_setzero_pd(), _CMP_LT_OQ), fold_mask));
  const __m256d qx = _mm256_mul_pd(scale, x), qy = _mm256_mul_pd(scale, y);
  const __m256d qz = _mm256_mul_pd(scale, z), qw = _mm256_mul_pd(scale, w);
  // (x, y, z, w) lanes to 4 rows.
  const __m256d t0 = _mm256_unpacklo_pd(qx, qy), t1 = _mm256_unpackhi_pd(qx, qy);
  const __m256d t2 = _mm256_unpacklo_pd(qz, qw), t3 = _mm256_unpackhi_pd(qz, qw);
  _mm256_storeu_pd(out, _mm256_permute2f128_pd(t0, t2, 0x20));
  _mm256_storeu_pd(out + 4, _mm256_permute2f128_pd(t1, t3, 0x20));
  _mm256_storeu_pd(out + 8, _mm256_permute2f128_pd(t0, t2, 0x31));
  _mm256_storeu_pd(out + 12, _mm256_permute2f128_pd(t1, t3, 0x31));

  int flags = huge << 8;
  if (kCheck) {
    const __m256d g01 = _mm256_fmadd_pd(r02, r12, _mm256_fmadd_pd(r01, r11, _mm256_mul_pd(r00, r10)));
    const __m256d g02 = _mm256_fmadd_pd(r02, r22, _mm256_fmadd_pd(r01, r21, _mm256_mul_pd(r00, r20)));
    const __m256d g12 = _mm256_fmadd_pd(r12, r22, _mm256_fmadd_pd(r11, r21, _mm256_mul_pd(r10, r20)));
    const __m256d td = _mm256_set1_pd(tol.diagonal), to = _mm256_set1_pd(tol.off_diagonal);
    // The largest deviation of each kind against its tolerance (exact: a
    // max of absolute values; G is finite in every lane that keeps this result).
    const __m256d abs = sign_bit;
    const __m256d diag = _mm256_max_pd(_mm256_max_pd(_mm256_andnot_pd(abs, _mm256_sub_pd(g00, one)),
                                                     _mm256_andnot_pd(abs, _mm256_sub_pd(g11, one))),
                                       _mm256_andnot_pd(abs, _mm256_sub_pd(g22, one)));
    const __m256d off = _mm256_max_pd(_mm256_max_pd(_mm256_andnot_pd(abs, g01), _mm256_andnot_pd(abs, g02)),
                                      _mm256_andnot_pd(abs, g12));
    const __m256d ok = _mm256_and_pd(_mm256_cmp_pd(diag, td, _CMP_LE_OQ), _mm256_cmp_pd(off, to, _CMP_LE_OQ));
    const __m256d c0 = _mm256_fmsub_pd(r11, r22, _mm256_mul_pd(r12, r21));
    const __m256d c1 = _mm256_fmsub_pd(r10, r22, _mm256_mul_pd(r12, r20));
    const __m256d c2 = _mm256_fmsub_pd(r10, r21, _mm256_mul_pd(r11, r20));
    const __m256d det = _mm256_fmadd_pd(r02, c2, _mm256_fnmadd_pd(r01, c1, _mm256_mul_pd(r00, c0)));
    const int det_bits = _mm256_movemask_pd(_mm256_cmp_pd(det, _mm256_setzero_pd(), _CMP_LE_OQ));
    const int not_orthogonal = _mm256_movemask_pd(ok) ^ 0xF;
    flags |= det_bits | (not_orthogonal << 4);
  }
  return flags;
}

template <MatrixLayout L, bool kCheck>
ROTKIT_SIMD_TARGET_AVX2_FMA std::size_t convert_avx2(const double* m, std::size_t n, bool fold_w, double* q,
                                                     const GramTolerance& tol, std::uint8_t* status) {
  const __m256d fold_mask = _mm256_set1_pd(fold_w ? -0.0 : 0.0);
  std::size_t first = n;
  double padded[36];
  alignas(32) double tail_out[16];
  for (std::size_t i = 0; i < n; i += 4) {
    const std::size_t valid = std::min<std::size_t>(4, n - i);
    const double* src = m + 9 * i;
    double* dst = q + 4 * i;
    if (valid < 4) {
      // The tail: padded with identities, results copied out for the valid lanes.
      for (std::size_t j = 0; j < 4; ++j) {
        for (int k = 0; k < 9; ++k) padded[9 * j + k] = j < valid ? src[9 * j + k] : (k % 4 == 0 ? 1.0 : 0.0);
      }
      src = padded;
      dst = tail_out;
    }
    const int flags = block4<L, kCheck>(src, fold_mask, tol, dst);
    std::uint32_t bytes = 0;
    if (kCheck) bytes = kSpread[flags & 0xF] | (kSpread[(flags >> 4) & 0xF] << 1);
    if (flags >> 8) {
      std::uint8_t lane_status[4];
      std::memcpy(lane_status, &bytes, 4);
      for (int j = 0; j < 4; ++j) {
        if ((flags >> (8 + j)) & 1) convert_one<L, kCheck>(src + 9 * j, fold_w, dst + 4 * j, tol, lane_status + j);
      }
      std::memcpy(&bytes, lane_status, 4);
    }
    if (valid < 4) {
      std::copy(tail_out, tail_out + 4 * valid, q + 4 * i);
      bytes &= (std::uint32_t{1} << (8 * valid)) - 1;
    }
    if (kCheck) {
      if (valid == 4) {
        std::memcpy(status + i, &bytes, 4);
      } else {
        for (std::size_t j = 0; j < valid; ++j) status[i + j] = static_cast<std::uint8_t>(bytes >> (8 * j));
      }
      if (bytes != 0 && first == n) {
        std::size_t j = 0;
        while (((bytes >> (8 * j)) & 0xFF) == 0) ++j;
        first = i + j;
      }
    }
  }
  return first;
}

#endif  // ROTKIT_SIMD_HAVE_AVX2_FMA

template <MatrixLayout L, bool kCheck>
std::size_t convert(const double* m, std::size_t n, bool fold_w, double* q, const GramTolerance& tol,
                    std::uint8_t* status) {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx2_fma()) return convert_avx2<L, kCheck>(m, n, fold_w, q, tol, status);
#endif
  return convert_baseline<L, kCheck>(m, n, fold_w, q, tol, status);
}

}  // namespace

std::size_t quats_from_matrices(const double* matrices, std::size_t n, MatrixLayout layout, QuatSign sign,
                                double* quats, const GramTolerance* tolerance, std::uint8_t* status) {
  const bool fold_w = sign == QuatSign::w_nonnegative;
  const GramTolerance none;
  if (status != nullptr) {
    const GramTolerance& tol = tolerance != nullptr ? *tolerance : none;
    return layout == MatrixLayout::row_major
               ? convert<MatrixLayout::row_major, true>(matrices, n, fold_w, quats, tol, status)
               : convert<MatrixLayout::column_major, true>(matrices, n, fold_w, quats, tol, status);
  }
  if (layout == MatrixLayout::row_major) {
    convert<MatrixLayout::row_major, false>(matrices, n, fold_w, quats, none, nullptr);
  } else {
    convert<MatrixLayout::column_major, false>(matrices, n, fold_w, quats, none, nullptr);
  }
  return n;
}

}  // namespace detail
}  // namespace rotkit
