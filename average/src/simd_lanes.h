// 4-lane helpers of average's AVX2 + FMA loops (not installed): samples
// read into lanes without gathers, lane sums.
#pragma once

#include "rotkit/core/detail/simd_dispatch.h"

#if ROTKIT_SIMD_HAVE_AVX2_FMA
#include <immintrin.h>

namespace rotkit {
namespace average {
namespace detail {

// (m . q_0, .., m . q_3) for 4 consecutive quaternions (products, then
// horizontal sums of pairs).
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE __m256d dot_lanes(const double* q, __m256d m) {
  const __m256d p0 = _mm256_mul_pd(_mm256_loadu_pd(q), m), p1 = _mm256_mul_pd(_mm256_loadu_pd(q + 4), m);
  const __m256d p2 = _mm256_mul_pd(_mm256_loadu_pd(q + 8), m), p3 = _mm256_mul_pd(_mm256_loadu_pd(q + 12), m);
  const __m256d h01 = _mm256_hadd_pd(p0, p1), h23 = _mm256_hadd_pd(p2, p3);
  return _mm256_add_pd(_mm256_permute2f128_pd(h01, h23, 0x20), _mm256_permute2f128_pd(h01, h23, 0x31));
}

ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE double lane_sum(__m256d v) {
  alignas(32) double l[4];
  _mm256_store_pd(l, v);
  return (l[0] + l[1]) + (l[2] + l[3]);
}

// The six distinct entries of a symmetric 3x3 sum (sum w e e^T), 4 lanes each.
struct SymmetricLanes {
  __m256d xx, xy, xz, yy, yz, zz;
};

ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE SymmetricLanes zero_symmetric_lanes() {
  const __m256d z = _mm256_setzero_pd();
  return {z, z, z, z, z, z};
}

// s += (wx, wy, wz) (ex, ey, ez)^T, its upper triangle: with w = (wx, wy,
// wz) / e the weighted outer product w e e^T of each lane.
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void add_outer(SymmetricLanes* s, __m256d wx, __m256d wy, __m256d wz,
                                                              __m256d ex, __m256d ey, __m256d ez) {
  s->xx = _mm256_fmadd_pd(wx, ex, s->xx);
  s->xy = _mm256_fmadd_pd(wx, ey, s->xy);
  s->xz = _mm256_fmadd_pd(wx, ez, s->xz);
  s->yy = _mm256_fmadd_pd(wy, ey, s->yy);
  s->yz = _mm256_fmadd_pd(wy, ez, s->yz);
  s->zz = _mm256_fmadd_pd(wz, ez, s->zz);
}

// The lane sums into out->xx .. out->zz.
template <typename Out>
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE void store_lane_sums(const SymmetricLanes& s, Out* out) {
  out->xx = lane_sum(s.xx);
  out->xy = lane_sum(s.xy);
  out->xz = lane_sum(s.xz);
  out->yy = lane_sum(s.yy);
  out->yz = lane_sum(s.yz);
  out->zz = lane_sum(s.zz);
}

}  // namespace detail
}  // namespace average
}  // namespace rotkit

#endif  // ROTKIT_SIMD_HAVE_AVX2_FMA
