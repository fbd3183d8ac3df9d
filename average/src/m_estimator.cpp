// The geodesic M-estimators' sums, the subsample start and Weiszfeld's
// iteration (m_estimator.h).
#include "m_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include "rotkit/core/detail/loss_slope.h"
#include "rotkit/core/detail/residual_kernels.h"

#include "simd_lanes.h"

namespace rotkit {
namespace average {
namespace detail {

namespace {

// omega(theta) = f'(theta) / theta and omega'(theta) / theta for each cost.
struct Derivatives {
  double omega;
  double omega_prime_over_r;
};
// Called with theta and its reciprocal (computed once per sample: the
// Hessian needs it too; +inf at theta = 0, where only L1 would read it, and
// L1 leaves coincident samples out).
struct L1Omega {
  static constexpr bool kSkipsCoincident = true;
  Derivatives operator()(double, double inv) const { return {inv, -inv * inv * inv}; }
};
template <LossKind K>
struct RobustOmega {
  static constexpr bool kSkipsCoincident = false;
  double scale, c2;
  Derivatives operator()(double r, double inv) const {
    if constexpr (K == LossKind::huber) {
      // loss_slope's huber with the residual's norm at hand (no square root,
      // no division).
      if (!(r > scale)) return {1.0, 0.0};
      const double d1 = scale * inv;
      return {d1 > std::numeric_limits<double>::min() ? d1 : 0.0, -d1 * inv * inv};
    }
    const rotkit::detail::LossSlope d = rotkit::detail::loss_slope<K>(r * r, scale, c2);
    // irls_weight's rule: a weight below the smallest normal double is none.
    return {d.d1 > std::numeric_limits<double>::min() ? d.d1 : 0.0, 2.0 * d.d2};
  }
};

template <typename F>
decltype(auto) with_omega(const Influence& f, F&& fn) {
  if (f.l1) return fn(L1Omega{});
  const double scale = f.loss.scale, c2 = scale * scale;
  return rotkit::detail::with_loss_kind(f.loss.kind, [&](auto tag) {
    return fn(RobustOmega<decltype(tag)::kind>{scale, c2});
  });
}

// One chunk into the accumulator: rotvecs / angles of samples q[0 .. len)
// with weights w (null: all 1); half_cot[k] = (theta_k/2) cot(theta_k/2)
// (core's kernel, residual_rotvecs_soa; read with kHessian only).
template <bool kHessian, bool kSandwich, typename Omega>
ROTKIT_SIMD_INLINE void accumulate(const Omega& omega, RotvecArrays rotvecs, const double* angles,
                                   const double* half_cot, const double* w, std::size_t len, MAccumulator* acc) {
  MAccumulator a = *acc;  // locals: the stores of the caller cannot alias them
  for (std::size_t k = 0; k < len; ++k) {
    const double wk = w ? w[k] : 1.0;
    if (wk == 0) continue;
    const double r = angles[k];
    if (Omega::kSkipsCoincident && r < kCoincidentRad) {
      a.eta += wk;
      continue;
    }
    const double ex = rotvecs.x[k], ey = rotvecs.y[k], ez = rotvecs.z[k];
    const double inv_r = 1.0 / r;
    const Derivatives d = omega(r, inv_r);
    const double wo = wk * d.omega;
    a.px += wo * ex;
    a.py += wo * ey;
    a.pz += wo * ez;
    a.omega_sum += wo;
    if (kHessian) {
      if (r < kCoincidentRad) {
        a.h_iso += wo;  // the limit of the bracket at theta = 0: omega I
      } else {
        const double across = d.omega * half_cot[k];
        const double rho2 = d.omega + r * r * d.omega_prime_over_r;  // f''(theta)
        const double coef = wk * (rho2 - across) * (inv_r * inv_r);
        a.h_iso += wk * across;
        a.hxx += coef * ex * ex; a.hxy += coef * ex * ey; a.hxz += coef * ex * ez;
        a.hyy += coef * ey * ey; a.hyz += coef * ey * ez; a.hzz += coef * ez * ez;
      }
    }
    if (kSandwich) {
      const double wa = wk * d.omega_prime_over_r;
      a.a_iso += wo;
      a.axx += wa * ex * ex; a.axy += wa * ex * ey; a.axz += wa * ex * ez;
      a.ayy += wa * ey * ey; a.ayz += wa * ey * ez; a.azz += wa * ez * ez;
      const double wb = wo * wo;  // (w omega)^2 = w^2 omega^2
      a.bxx += wb * ex * ex; a.bxy += wb * ex * ey; a.bxz += wb * ex * ez;
      a.byy += wb * ey * ey; a.byz += wb * ey * ez; a.bzz += wb * ez * ez;
    }
  }
  *acc = a;
}

#if ROTKIT_SIMD_HAVE_AVX2_FMA
// The same sums 4 samples at a time (AVX2 + FMA), without a branch: every
// case of the scalar loop above (a loss's regions, theta below 0.02 or below
// kCoincidentRad, zero weights) is a lane mask and a blend, so that the
// readings' spread (half of them beyond a Huber scale, say) costs no
// mispredicted branch. The loss's omega and omega' / theta are the scalar
// expressions (loss_slope) on 4 lanes; the results differ from the scalar
// loop's only by rounding (FMA contraction and the order of the sums).
struct Lanes {
  __m256d omega, omega_prime_over_r;
};

template <LossKind K>
ROTKIT_SIMD_TARGET_AVX2_FMA ROTKIT_SIMD_INLINE Lanes robust_lanes(__m256d r, __m256d inv, double scale, double c2) {
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d tiny = _mm256_set1_pd(std::numeric_limits<double>::min());
  const __m256d c = _mm256_set1_pd(scale), cc = _mm256_set1_pd(c2), inv_cc = _mm256_set1_pd(1.0 / c2);
  const __m256d s = _mm256_mul_pd(r, r);
  __m256d d1, d2;
  if constexpr (K == LossKind::none) {
    return {one, zero};
  } else if constexpr (K == LossKind::huber) {
    // As RobustOmega<huber>: 1 within the scale, c / theta beyond.
    const __m256d beyond = _mm256_cmp_pd(r, c, _CMP_GT_OQ);
    __m256d w = _mm256_mul_pd(c, inv);
    w = _mm256_and_pd(w, _mm256_cmp_pd(w, tiny, _CMP_GT_OQ));
    const __m256d slope = _mm256_mul_pd(_mm256_sub_pd(zero, w), _mm256_mul_pd(inv, inv));
    return {_mm256_blendv_pd(one, w, beyond), _mm256_and_pd(slope, beyond)};
  } else if constexpr (K == LossKind::soft_l1) {
    const __m256d sum = _mm256_fmadd_pd(s, inv_cc, one);
    d1 = _mm256_div_pd(one, _mm256_sqrt_pd(sum));
    d2 = _mm256_div_pd(_mm256_mul_pd(_mm256_set1_pd(-0.5), _mm256_mul_pd(d1, inv_cc)), sum);
  } else if constexpr (K == LossKind::cauchy) {
    const __m256d v = _mm256_div_pd(one, _mm256_fmadd_pd(s, inv_cc, one));
    d1 = v;
    d2 = _mm256_mul_pd(_mm256_sub_pd(zero, _mm256_mul_pd(v, inv_cc)), v);
  } else if constexpr (K == LossKind::arctan) {
    const __m256d x = _mm256_mul_pd(s, inv_cc);
    const __m256d v = _mm256_div_pd(one, _mm256_fmadd_pd(x, x, one));
    d1 = v;
    d2 = _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(-2.0), x), _mm256_mul_pd(_mm256_mul_pd(v, v), inv_cc));
  } else if constexpr (K == LossKind::geman_mcclure) {
    const __m256d d = _mm256_add_pd(cc, s);
    const __m256d ratio = _mm256_div_pd(cc, d);
    d1 = _mm256_mul_pd(ratio, ratio);
    d2 = _mm256_div_pd(_mm256_mul_pd(_mm256_set1_pd(-2.0), d1), d);
  } else if constexpr (K == LossKind::tukey) {
    const __m256d in = _mm256_cmp_pd(s, cc, _CMP_LE_OQ);
    const __m256d v = _mm256_fnmadd_pd(s, inv_cc, one);
    d1 = _mm256_and_pd(_mm256_mul_pd(v, v), in);
    d2 = _mm256_and_pd(_mm256_mul_pd(_mm256_set1_pd(-2.0 / c2), v), in);
  } else {
    static_assert(K == LossKind::truncated_least_squares, "every LossKind is handled");
    d1 = _mm256_and_pd(one, _mm256_cmp_pd(s, cc, _CMP_LE_OQ));
    d2 = zero;
  }
  // irls_weight's rule: a weight at or below the smallest normal double is none.
  return {_mm256_and_pd(d1, _mm256_cmp_pd(d1, tiny, _CMP_GT_OQ)), _mm256_mul_pd(_mm256_set1_pd(2.0), d2)};
}

struct LaneSums {
  __m256d px, py, pz, omega_sum, eta;
  __m256d h_iso, hxx, hxy, hxz, hyy, hyz, hzz;
  __m256d a_iso, axx, axy, axz, ayy, ayz, azz;
  __m256d bxx, bxy, bxz, byy, byz, bzz;
};


// The sums of accumulate<kHessian, kSandwich> over samples [0, len4) of the
// chunk (len4 a multiple of 4), added to *acc. `l1`: f = theta (Weiszfeld's
// omega = 1 / theta, coincident samples left out); otherwise the loss K.
template <bool kHessian, bool kSandwich, bool kL1, LossKind K>
ROTKIT_SIMD_TARGET_AVX2_FMA void accumulate_avx2(double scale, RotvecArrays rotvecs, const double* angles,
                                                 const double* half_cot, const double* w, std::size_t len4,
                                                 MAccumulator* acc) {
  const double c2 = scale * scale;
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d coincident = _mm256_set1_pd(kCoincidentRad);
  LaneSums a{};
  for (std::size_t k = 0; k < len4; k += 4) {
    const __m256d r = _mm256_loadu_pd(angles + k);
    const __m256d ex = _mm256_loadu_pd(rotvecs.x + k), ey = _mm256_loadu_pd(rotvecs.y + k),
                  ez = _mm256_loadu_pd(rotvecs.z + k);
    __m256d wk = w ? _mm256_loadu_pd(w + k) : one;
    const __m256d apart = _mm256_cmp_pd(r, coincident, _CMP_GE_OQ);  // theta >= kCoincidentRad
    // 1 / theta where theta >= kCoincidentRad, 0 below (no inf, no NaN).
    const __m256d inv = _mm256_and_pd(_mm256_div_pd(one, _mm256_max_pd(r, coincident)), apart);
    Lanes d;
    if constexpr (kL1) {
      a.eta = _mm256_add_pd(a.eta, _mm256_andnot_pd(apart, wk));
      wk = _mm256_and_pd(wk, apart);
      d = {inv, _mm256_sub_pd(zero, _mm256_mul_pd(inv, _mm256_mul_pd(inv, inv)))};
    } else {
      d = robust_lanes<K>(r, inv, scale, c2);
    }
    const __m256d wo = _mm256_mul_pd(wk, d.omega);
    a.px = _mm256_fmadd_pd(wo, ex, a.px);
    a.py = _mm256_fmadd_pd(wo, ey, a.py);
    a.pz = _mm256_fmadd_pd(wo, ez, a.pz);
    a.omega_sum = _mm256_add_pd(a.omega_sum, wo);
    const __m256d xx = _mm256_mul_pd(ex, ex), xy = _mm256_mul_pd(ex, ey), xz = _mm256_mul_pd(ex, ez);
    const __m256d yy = _mm256_mul_pd(ey, ey), yz = _mm256_mul_pd(ey, ez), zz = _mm256_mul_pd(ez, ez);
    if constexpr (kHessian) {
      // (theta/2) cot(theta/2) from core's kernel (residual_rotvecs_soa).
      const __m256d t2 = _mm256_mul_pd(r, r);
      const __m256d across = _mm256_mul_pd(d.omega, _mm256_loadu_pd(half_cot + k));
      const __m256d rho2 = _mm256_fmadd_pd(t2, d.omega_prime_over_r, d.omega);  // f''(theta)
      // Below kCoincidentRad the bracket's limit omega I (inv = 0 drops e e^T).
      const __m256d coef = _mm256_mul_pd(_mm256_mul_pd(wk, _mm256_sub_pd(rho2, across)), _mm256_mul_pd(inv, inv));
      a.h_iso = _mm256_fmadd_pd(wk, across, a.h_iso);
      a.hxx = _mm256_fmadd_pd(coef, xx, a.hxx);
      a.hxy = _mm256_fmadd_pd(coef, xy, a.hxy);
      a.hxz = _mm256_fmadd_pd(coef, xz, a.hxz);
      a.hyy = _mm256_fmadd_pd(coef, yy, a.hyy);
      a.hyz = _mm256_fmadd_pd(coef, yz, a.hyz);
      a.hzz = _mm256_fmadd_pd(coef, zz, a.hzz);
    }
    if constexpr (kSandwich) {
      const __m256d wa = _mm256_mul_pd(wk, d.omega_prime_over_r);
      a.a_iso = _mm256_add_pd(a.a_iso, wo);
      a.axx = _mm256_fmadd_pd(wa, xx, a.axx);
      a.axy = _mm256_fmadd_pd(wa, xy, a.axy);
      a.axz = _mm256_fmadd_pd(wa, xz, a.axz);
      a.ayy = _mm256_fmadd_pd(wa, yy, a.ayy);
      a.ayz = _mm256_fmadd_pd(wa, yz, a.ayz);
      a.azz = _mm256_fmadd_pd(wa, zz, a.azz);
      const __m256d wb = _mm256_mul_pd(wo, wo);
      a.bxx = _mm256_fmadd_pd(wb, xx, a.bxx);
      a.bxy = _mm256_fmadd_pd(wb, xy, a.bxy);
      a.bxz = _mm256_fmadd_pd(wb, xz, a.bxz);
      a.byy = _mm256_fmadd_pd(wb, yy, a.byy);
      a.byz = _mm256_fmadd_pd(wb, yz, a.byz);
      a.bzz = _mm256_fmadd_pd(wb, zz, a.bzz);
    }
  }
  acc->px += lane_sum(a.px); acc->py += lane_sum(a.py); acc->pz += lane_sum(a.pz);
  acc->omega_sum += lane_sum(a.omega_sum);
  acc->eta += lane_sum(a.eta);
  if constexpr (kHessian) {
    acc->h_iso += lane_sum(a.h_iso);
    acc->hxx += lane_sum(a.hxx); acc->hxy += lane_sum(a.hxy); acc->hxz += lane_sum(a.hxz);
    acc->hyy += lane_sum(a.hyy); acc->hyz += lane_sum(a.hyz); acc->hzz += lane_sum(a.hzz);
  }
  if constexpr (kSandwich) {
    acc->a_iso += lane_sum(a.a_iso);
    acc->axx += lane_sum(a.axx); acc->axy += lane_sum(a.axy); acc->axz += lane_sum(a.axz);
    acc->ayy += lane_sum(a.ayy); acc->ayz += lane_sum(a.ayz); acc->azz += lane_sum(a.azz);
    acc->bxx += lane_sum(a.bxx); acc->bxy += lane_sum(a.bxy); acc->bxz += lane_sum(a.bxz);
    acc->byy += lane_sum(a.byy); acc->byz += lane_sum(a.byz); acc->bzz += lane_sum(a.bzz);
  }
}
#endif  // ROTKIT_SIMD_HAVE_AVX2_FMA

// One chunk with the fastest path: the 4-lane sums where AVX2 + FMA runs,
// the scalar loop for the rest (the tail of fewer than 4, or every sample).
template <bool kHessian, bool kSandwich, typename Omega>
void accumulate_chunk(const Influence& f, const Omega& omega, RotvecArrays rotvecs, const double* angles,
                      const double* half_cot, const double* w, std::size_t len, MAccumulator* acc) {
  std::size_t done = 0;
  (void)f;  // only the 4-lane path reads the loss as a run-time value
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx2_fma()) {
    done = len - len % 4;
    if (done > 0) {
      if (f.l1) {
        accumulate_avx2<kHessian, kSandwich, true, LossKind::none>(1.0, rotvecs, angles, half_cot, w, done, acc);
      } else {
        rotkit::detail::with_loss_kind(f.loss.kind, [&](auto tag) {
          accumulate_avx2<kHessian, kSandwich, false, decltype(tag)::kind>(f.loss.scale, rotvecs, angles, half_cot,
                                                                           w, done, acc);
          return 0;
        });
      }
    }
  }
#endif
  if (done < len) {
    accumulate<kHessian, kSandwich>(omega, RotvecArrays{rotvecs.x + done, rotvecs.y + done, rotvecs.z + done},
                                    angles + done, half_cot ? half_cot + done : nullptr, w ? w + done : nullptr,
                                    len - done, acc);
  }
}

Eigen::Matrix3d symmetric(double iso, double xx, double xy, double xz, double yy, double yz, double zz) {
  Eigen::Matrix3d m;
  m << xx + iso, xy, xz, xy, yy + iso, yz, xz, yz, zz + iso;
  return m;
}

}  // namespace

MSums MAccumulator::sums() const {
  MSums s;
  s.pull = Eigen::Vector3d(px, py, pz);
  s.omega_sum = omega_sum;
  s.coincident_weight = eta;
  s.hessian = symmetric(h_iso, hxx, hxy, hxz, hyy, hyz, hzz);
  s.a = symmetric(a_iso, axx, axy, axz, ayy, ayz, azz);
  s.b = symmetric(0, bxx, bxy, bxz, byy, byz, bzz);
  return s;
}

namespace {

// sum_k term(k) over [0, len) in four interleaved partial sums, added as
// (s0 + s1) + (s2 + s3): one sum's chain of dependent additions (4 cycles
// each) bounded the cost loop at ~1 ns per sample, against ~0.3 with four
// (the same order on every instruction set, so the cost does not depend on
// the path).
template <typename Term>
ROTKIT_SIMD_INLINE double four_way_sum(std::size_t len, const Term& term) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  std::size_t k = 0;
  for (; k + 4 <= len; k += 4) {
    s0 += term(k);
    s1 += term(k + 1);
    s2 += term(k + 2);
    s3 += term(k + 3);
  }
  for (; k < len; ++k) s0 += term(k);
  return (s0 + s1) + (s2 + s3);
}

// sum w f(theta) over one chunk's angles (w null: all 1).
double chunk_cost(const Influence& f, const double* angles, const double* w, std::size_t len) {
  if (f.l1) {
    if (!w) return four_way_sum(len, [&](std::size_t k) { return angles[k]; });
    return four_way_sum(len, [&](std::size_t k) { return w[k] * angles[k]; });
  }
  const double scale = f.loss.scale, c2 = scale * scale;
  return rotkit::detail::with_loss_kind(f.loss.kind, [&](auto tag) {
    constexpr LossKind K = decltype(tag)::kind;
    if (!w) return four_way_sum(len, [&](std::size_t k) { return half_rho<K>(angles[k] * angles[k], scale, c2); });
    return four_way_sum(len, [&](std::size_t k) { return w[k] * half_rho<K>(angles[k] * angles[k], scale, c2); });
  });
}

}  // namespace

MSums m_estimator_sums(const Prepared& in, const Eigen::Quaterniond& mean, const Influence& f, bool hessian,
                       bool cost) {
  const Eigen::Quaterniond m_conj = mean.conjugate();
  const SampleSpan samples = in.samples();
  const std::size_t n = samples.size();
  const double* weights = in.unit_weights ? nullptr : in.scaled_weights.data();
  return with_omega(f, [&](const auto& omega) {
    return simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
      MAccumulator acc;
      double cost_sum = 0;
      // The rotation vectors as arrays (core's residual_rotvecs_soa): the
      // kernel's lanes, read back into lanes with plain loads.
      alignas(64) double ex[kResidualChunk], ey[kResidualChunk], ez[kResidualChunk];
      alignas(64) double angles[kResidualChunk], half_cot[kResidualChunk];
      const RotvecArrays rotvecs{ex, ey, ez};
      for (std::size_t first = 0; first < n; first += kResidualChunk) {
        const std::size_t len = std::min(kResidualChunk, n - first);
        rotkit::detail::residual_rotvecs_soa(m_conj, samples.data() + first, len, ex, ey, ez, angles,
                                             hessian ? half_cot : nullptr);
        const double* w = weights ? weights + first : nullptr;
        if (hessian) {
          accumulate_chunk<true, false>(f, omega, rotvecs, angles, half_cot, w, len, &acc);
        } else {
          accumulate_chunk<false, false>(f, omega, rotvecs, angles, nullptr, w, len, &acc);
        }
        if (cost) cost_sum += chunk_cost(f, angles, w, len);
      }
      MSums s = acc.sums();
      if (cost) s.cost = cost_sum + in.excluded_cost;
      return s;
    });
  });
}

void MSumsConsumer::consume(std::size_t first, std::size_t n, RotvecArrays rotvecs, const double* angles,
                            const double* half_cot) {
  const double* w = in_.unit_weights ? nullptr : in_.scaled_weights.data() + first;
  with_omega(f_, [&](const auto& omega) {
    if (hessian_) {
      accumulate_chunk<true, true>(f_, omega, rotvecs, angles, half_cot, w, n, &acc_);
    } else {
      accumulate_chunk<false, true>(f_, omega, rotvecs, angles, nullptr, w, n, &acc_);
    }
    return 0;
  });
}

bool use_subsample(const Prepared& in, const MeanOptions& options) {
  return in.samples().size() >= std::max(options.subsample_min_count, 2 * kSubsampleCount);
}

Prepared subsample(const Prepared& in) {
  const SampleSpan samples = in.samples();
  const std::size_t n = samples.size(), m = std::min(kSubsampleCount, n);
  Prepared out;
  out.normalized_copy.resize(m);
  out.use_copy = true;
  out.unit_weights = in.unit_weights;
  out.weight_scale = in.weight_scale;
  if (!in.unit_weights) out.scaled_weights.resize(m);
  double sum = 0, sq_sum = 0;
  Eigen::Matrix4d k = Eigen::Matrix4d::Zero();
  for (std::size_t j = 0; j < m; ++j) {
    // Evenly spaced indices (no randomness: the same input gives the same answer).
    const std::size_t i = static_cast<std::size_t>((static_cast<unsigned long long>(j) * n) / m);
    out.normalized_copy[j] = samples[i];
    const double w = in.weight(i);
    if (!in.unit_weights) out.scaled_weights[j] = w;
    sum += w;
    sq_sum += w * w;
    const Eigen::Vector4d c = samples[i].coeffs();
    k.noalias() += (w * c) * c.transpose();
  }
  out.weight_sum = sum;
  out.weight_sq_sum = sq_sum;
  out.k = 0.5 * (k + k.transpose());
  return out;
}

namespace {

#if ROTKIT_SIMD_HAVE_AVX2_FMA
// active_subset's counts, 4 samples at a time: count[j] += |c . q_i| > t[j]
// over q_0 .. q_{n4-1} (n4 a multiple of 4).
ROTKIT_SIMD_TARGET_AVX2_FMA void count_within_avx2(const double* q, std::size_t n4, const Eigen::Vector4d& c,
                                                   const double* t, std::size_t* count) {
  const __m256d mq = _mm256_setr_pd(c[0], c[1], c[2], c[3]);
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m256d t0 = _mm256_set1_pd(t[0]), t1 = _mm256_set1_pd(t[1]), t2 = _mm256_set1_pd(t[2]),
                t3 = _mm256_set1_pd(t[3]);
  __m256i c0 = _mm256_setzero_si256(), c1 = c0, c2 = c0, c3 = c0;
  for (std::size_t i = 0; i < n4; i += 4) {
    const __m256d d = _mm256_and_pd(dot_lanes(q + 4 * i, mq), abs_mask);
    // A true compare is all ones, -1 as an integer: subtracting it counts.
    c0 = _mm256_sub_epi64(c0, _mm256_castpd_si256(_mm256_cmp_pd(d, t0, _CMP_GT_OQ)));
    c1 = _mm256_sub_epi64(c1, _mm256_castpd_si256(_mm256_cmp_pd(d, t1, _CMP_GT_OQ)));
    c2 = _mm256_sub_epi64(c2, _mm256_castpd_si256(_mm256_cmp_pd(d, t2, _CMP_GT_OQ)));
    c3 = _mm256_sub_epi64(c3, _mm256_castpd_si256(_mm256_cmp_pd(d, t3, _CMP_GT_OQ)));
  }
  alignas(32) long long l[4];
  const __m256i* lanes[4] = {&c0, &c1, &c2, &c3};
  for (int j = 0; j < 4; ++j) {
    _mm256_store_si256(reinterpret_cast<__m256i*>(l), *lanes[j]);
    count[j] += static_cast<std::size_t>(l[0] + l[1] + l[2] + l[3]);
  }
}

// The copy of active_subset, 4 samples at a time: the samples among
// q_0 .. q_{n4-1} with |c . q_i| > t (the same lanes as the count) appended to
// out[*k ..] (at most m of them), their weights to weights (when given);
// returns the weight kept.
ROTKIT_SIMD_TARGET_AVX2_FMA double gather_within_avx2(const Eigen::Quaterniond* samples, std::size_t n4,
                                                      const Eigen::Vector4d& c, double t, const double* w,
                                                      std::size_t m, Eigen::Quaterniond* out, double* out_w,
                                                      std::size_t* k) {
  const __m256d mq = _mm256_setr_pd(c[0], c[1], c[2], c[3]);
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m256d tt = _mm256_set1_pd(t);
  const double* q = samples->coeffs().data();
  double kept = 0;
  std::size_t at = *k;
  for (std::size_t i = 0; i < n4; i += 4) {
    const __m256d d = _mm256_and_pd(dot_lanes(q + 4 * i, mq), abs_mask);
    for (int bits = _mm256_movemask_pd(_mm256_cmp_pd(d, tt, _CMP_GT_OQ)); bits != 0 && at < m; bits &= bits - 1) {
      const std::size_t j = i + static_cast<std::size_t>(__builtin_ctz(static_cast<unsigned>(bits)));
      out[at] = samples[j];
      const double wj = w ? w[j] : 1.0;
      if (out_w) out_w[at] = wj;
      kept += wj;
      ++at;
    }
  }
  *k = at;
  return kept;
}
#endif

}  // namespace

namespace {
thread_local Samples kept_active_copy;  // recycle_active_copy's storage
}  // namespace

void recycle_active_copy(Prepared* active) {
  Samples& copy = active->normalized_copy;
  if (copy.capacity() <= kMaxKeptActiveSamples && copy.capacity() > kept_active_copy.capacity()) {
    kept_active_copy = std::move(copy);
  }
  copy = Samples{};
  active->use_copy = false;
}

namespace {
// f(theta) for theta >= scale of the losses with compact support (tukey:
// c^2 / 6, tls: c^2 / 2); 0 for the others (no active subset).
double cost_beyond_scale(const RobustLoss& loss) {
  if (loss.kind == LossKind::tukey) return loss.scale * loss.scale / 6.0;
  if (loss.kind == LossKind::truncated_least_squares) return loss.scale * loss.scale / 2.0;
  return 0;
}
// |c . q| above this: q within scale + margin of c (theta = 2 acos |c . q|).
double within_threshold(const RobustLoss& loss, double margin) {
  return std::cos(0.5 * std::min(loss.scale + margin, 3.141592653589793));
}
}  // namespace

bool active_subset(const Prepared& in, const Eigen::Quaterniond& center, const RobustLoss& loss, Prepared* active,
                   double* margin) {
  const double beyond = cost_beyond_scale(loss);
  if (!(beyond > 0)) return false;
  constexpr double kMargins[4] = {0.2, 0.1, 0.05, 0.025};
  double threshold[4];
  for (int j = 0; j < 4; ++j) threshold[j] = within_threshold(loss, kMargins[j]);
  const SampleSpan samples = in.samples();
  const std::size_t n = samples.size();
  const Eigen::Vector4d c = center.coeffs();
  // One counting pass (a dot product and four compares per sample, no branch).
  std::size_t count[4] = {0, 0, 0, 0};
  std::size_t done = 0;
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (simd::use_avx2_fma()) {
    done = n - n % 4;
    // x, y, z, w of each sample, consecutive (Eigen's layout).
    if (done > 0) count_within_avx2(samples.data()->coeffs().data(), done, c, threshold, count);
  }
#endif
  for (std::size_t i = done; i < n; ++i) {
    const double d = std::abs(c.dot(samples[i].coeffs()));
    for (int j = 0; j < 4; ++j) count[j] += d > threshold[j];
  }
  int pick = -1;
  for (int j = 0; j < 4 && pick < 0; ++j) {
    if (count[j] <= n / 8) pick = j;
  }
  if (pick < 0) return false;
  const double t = threshold[pick];
  Prepared& a = *active;
  a = Prepared{};
  a.use_copy = true;
  a.unit_weights = in.unit_weights;
  a.weight_scale = in.weight_scale;
  a.weight_sum = in.weight_sum;
  a.weight_sq_sum = in.weight_sq_sum;
  a.k = in.k;
  a.keep_residuals = false;
  // The copy (4 lanes where AVX2 runs, as the count; then the rest), in the
  // thread's kept storage when there is some (recycle_active_copy).
  const std::size_t m = count[pick];
  a.normalized_copy = std::move(kept_active_copy);
  kept_active_copy = Samples{};
  a.normalized_copy.resize(m);
  if (!in.unit_weights) a.scaled_weights.resize(m);
  const double* w = in.unit_weights ? nullptr : in.scaled_weights.data();
  std::size_t k = 0;
  double kept = 0;
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (done > 0) {
    kept = gather_within_avx2(samples.data(), done, c, t, w, m, a.normalized_copy.data(),
                              w ? a.scaled_weights.data() : nullptr, &k);
  }
#endif
  for (std::size_t i = done; i < n && k < m; ++i) {
    if (!(std::abs(c.dot(samples[i].coeffs())) > t)) continue;
    a.normalized_copy[k] = samples[i];
    const double wi = in.weight(i);
    if (w) a.scaled_weights[k] = wi;
    kept += wi;
    ++k;
  }
  a.normalized_copy.resize(k);  // k == m (the same tests as the count)
  if (w) a.scaled_weights.resize(k);
  a.excluded_cost = std::max(0.0, in.weight_sum - kept) * beyond;
  *margin = kMargins[pick];
  return true;
}

void narrow_active_subset(Prepared* active, const Eigen::Quaterniond& center, const RobustLoss& loss, double margin) {
  Prepared& a = *active;
  const double beyond = cost_beyond_scale(loss);
  const double t = within_threshold(loss, margin);
  const Eigen::Vector4d c = center.coeffs();
  Samples& q = a.normalized_copy;
  const bool weighted = !a.unit_weights;
  std::size_t k = 0;
  double kept = 0;
  // In place and in order (a stable compaction): the kept samples keep the
  // order they had, so the sums' rounding does not depend on how the set was
  // reached, and no second copy is allocated.
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (!(std::abs(c.dot(q[i].coeffs())) > t)) continue;
    const double wi = weighted ? a.scaled_weights[i] : 1.0;
    q[k] = q[i];
    if (weighted) a.scaled_weights[k] = wi;
    kept += wi;
    ++k;
  }
  q.resize(k);
  if (weighted) a.scaled_weights.resize(k);
  a.excluded_cost = std::max(0.0, a.weight_sum - kept) * beyond;
}

bool nearly_uniform(const Prepared& in) {
  return ball_lower_bound_from_moments(in) >= 2.0 * std::acos(std::sqrt(1.0 / 3.0));
}

IterationOutcome weiszfeld_iterate(const Prepared& in, const Eigen::Quaterniond& start, const StopRule& rule) {
  const Influence l1{true, RobustLoss{}};
  return iterate(start, rule, [&](const Eigen::Quaterniond& median) {
    const MSums sums = m_estimator_sums(in, median, l1, false);
    const double pull_norm = sums.pull.norm();      // sum w e / theta over non-coincident samples
    const double inverse_distance_sum = sums.omega_sum;  // sum w / theta over the same
    const double coincident_weight = sums.coincident_weight;  // eta: weight of samples at the estimate
    StepAt s;
    // Norm of the smallest subgradient of sum w theta / sum w at the estimate.
    s.gradient = std::max(0.0, pull_norm - coincident_weight) / in.weight_sum;
    // The estimate is a sample and the others cannot pull it away.
    s.fixed_point = inverse_distance_sum == 0 || pull_norm <= coincident_weight;
    if (s.fixed_point) return s;
    s.step = sums.pull / inverse_distance_sum;
    if (coincident_weight > 0) s.step *= 1.0 - coincident_weight / pull_norm;  // Vardi and Zhang (2000)
    return s;
  });
}

}  // namespace detail
}  // namespace average
}  // namespace rotkit
