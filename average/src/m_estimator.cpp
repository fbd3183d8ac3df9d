// The geodesic M-estimators' sums, the subsample start and Weiszfeld's
// iteration (m_estimator.h).
#include "m_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "rotkit/core/detail/loss_slope.h"
#include "rotkit/core/detail/residual_kernels.h"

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

// (theta/2) cot(theta/2) from theta and c = |m . q| = cos(theta/2) (the scalar
// part of m^-1 q, a 4-term dot product: no cos or sin call). Below 0.02 rad
// the series 1 - t^2/12 - t^4/720 - t^6/30240 (next term ~t^8 / 1.2e6, below
// rounding); above, sin(theta/2) = sqrt(1 - c^2) has a relative error below
// 1e-11, which costs the Newton step nothing (an approximate Hessian only
// slows quadratic convergence to linear at that rate).
ROTKIT_SIMD_INLINE double half_angle_cot(double r, double c) {
  if (r < 0.02) {
    const double t2 = r * r;
    return 1.0 - t2 * (1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0)));
  }
  return 0.5 * r * c / std::sqrt(std::max(1.0 - c * c, 1e-300));
}

// One chunk into the accumulator: rotvecs / angles of samples q[0 .. len)
// with weights w (null: all 1) against the estimate of coefficients m.
template <bool kHessian, bool kSandwich, typename Omega>
ROTKIT_SIMD_INLINE void accumulate(const Omega& omega, const double* rotvecs, const double* angles,
                                   const Eigen::Quaterniond* q, const double* w, std::size_t len,
                                   const Eigen::Vector4d& m, MAccumulator* acc) {
  MAccumulator a = *acc;  // locals: the stores of the caller cannot alias them
  for (std::size_t k = 0; k < len; ++k) {
    const double wk = w ? w[k] : 1.0;
    if (wk == 0) continue;
    const double r = angles[k];
    if (Omega::kSkipsCoincident && r < kCoincidentRad) {
      a.eta += wk;
      continue;
    }
    const double ex = rotvecs[3 * k], ey = rotvecs[3 * k + 1], ez = rotvecs[3 * k + 2];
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
        const double c = std::abs(m.dot(q[k].coeffs()));
        const double across = d.omega * half_angle_cot(r, c);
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

MSums m_estimator_sums(const Prepared& in, const Eigen::Quaterniond& mean, const Influence& f, bool hessian) {
  const Eigen::Quaterniond m_conj = mean.conjugate();
  const Eigen::Vector4d m = mean.coeffs();
  const SampleSpan samples = in.samples();
  const std::size_t n = samples.size();
  const double* weights = in.unit_weights ? nullptr : in.scaled_weights.data();
  return with_omega(f, [&](const auto& omega) {
    return simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
      MAccumulator acc;
      alignas(64) double rotvecs[3 * kResidualChunk];
      alignas(64) double angles[kResidualChunk];
      for (std::size_t first = 0; first < n; first += kResidualChunk) {
        const std::size_t len = std::min(kResidualChunk, n - first);
        rotkit::detail::residual_rotvecs(m_conj, samples.data() + first, len, rotvecs, angles);
        const double* w = weights ? weights + first : nullptr;
        if (hessian) {
          accumulate<true, false>(omega, rotvecs, angles, samples.data() + first, w, len, m, &acc);
        } else {
          accumulate<false, false>(omega, rotvecs, angles, samples.data() + first, w, len, m, &acc);
        }
      }
      return acc.sums();
    });
  });
}

void MSumsConsumer::consume(std::size_t first, std::size_t n, const double* rotvecs, const double* angles) {
  const double* w = in_.unit_weights ? nullptr : in_.scaled_weights.data() + first;
  const Eigen::Quaterniond* q = in_.samples().data() + first;
  with_omega(f_, [&](const auto& omega) {
    return simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
      if (hessian_) {
        accumulate<true, true>(omega, rotvecs, angles, q, w, n, mean_coeffs_, &acc_);
      } else {
        accumulate<false, true>(omega, rotvecs, angles, q, w, n, mean_coeffs_, &acc_);
      }
      return 0;
    });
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
