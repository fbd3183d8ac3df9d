// rho'(s) and rho''(s) of core's robust losses (robust_loss.h) for a loss
// kind known at compile time, inline: the IRLS and Newton loops of the
// robust means evaluate them once per residual per pass, where an out-of-line
// RobustLoss::evaluate (a call and a switch per residual) would cost more than
// the rest of the loop. The expressions are RobustLoss::evaluate's, for finite
// s >= 0 (tests/core checks that both agree for every kind).
//
// An implementation detail of rotkit's modules (detail/), not part of the API.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "rotkit/core/robust_loss.h"

namespace rotkit {
namespace detail {

template <LossKind K>
struct LossKindTag {
  static constexpr LossKind kind = K;
};

/// rho'(s) (d1) and rho''(s) (d2).
struct LossSlope {
  double d1;
  double d2;
};

/// rho'(s), rho''(s) at a finite s >= 0, with c = scale and c2 = c * c.
/// rho' of huber, soft_l1 and cauchy is clamped at the smallest normal double
/// as in RobustLoss::evaluate (Ceres' convention).
template <LossKind K>
inline LossSlope loss_slope(double s, double scale, double c2) {
  constexpr double kMinWeight = std::numeric_limits<double>::min();
  if constexpr (K == LossKind::none) {
    return {1.0, 0.0};
  } else if constexpr (K == LossKind::huber) {
    if (!(s > c2)) return {1.0, 0.0};
    const double d1 = std::max(kMinWeight, scale / std::sqrt(s));
    return {d1, -d1 / (2.0 * s)};
  } else if constexpr (K == LossKind::soft_l1) {
    const double sum = 1.0 + s / c2;
    const double d1 = std::max(kMinWeight, 1.0 / std::sqrt(sum));
    return {d1, -(d1 / c2) / (2.0 * sum)};
  } else if constexpr (K == LossKind::cauchy) {
    const double inv = 1.0 / (1.0 + s / c2);
    return {std::max(kMinWeight, inv), -(inv / c2) * inv};
  } else if constexpr (K == LossKind::arctan) {
    const double x = s / c2;
    const double inv = 1.0 / (1.0 + x * x);
    return {inv, -2.0 * x * inv * inv / c2};
  } else if constexpr (K == LossKind::geman_mcclure) {
    const double d = c2 + s;
    const double ratio = c2 / d;
    return {ratio * ratio, -2.0 * ratio * ratio / d};
  } else if constexpr (K == LossKind::tukey) {
    if (!(s <= c2)) return {0.0, 0.0};
    const double v = 1.0 - s / c2;
    return {v * v, -2.0 / c2 * v};
  } else {
    static_assert(K == LossKind::truncated_least_squares, "every LossKind is handled");
    return {s <= c2 ? 1.0 : 0.0, 0.0};
  }
}

/// Calls f(LossKindTag<K>{}) for the run-time `kind`: the loop inside f is
/// compiled once per kind.
template <typename F>
decltype(auto) with_loss_kind(LossKind kind, F&& f) {
  switch (kind) {
    case LossKind::huber: return std::forward<F>(f)(LossKindTag<LossKind::huber>{});
    case LossKind::soft_l1: return std::forward<F>(f)(LossKindTag<LossKind::soft_l1>{});
    case LossKind::cauchy: return std::forward<F>(f)(LossKindTag<LossKind::cauchy>{});
    case LossKind::arctan: return std::forward<F>(f)(LossKindTag<LossKind::arctan>{});
    case LossKind::geman_mcclure: return std::forward<F>(f)(LossKindTag<LossKind::geman_mcclure>{});
    case LossKind::tukey: return std::forward<F>(f)(LossKindTag<LossKind::tukey>{});
    case LossKind::truncated_least_squares:
      return std::forward<F>(f)(LossKindTag<LossKind::truncated_least_squares>{});
    case LossKind::none: break;
  }
  return std::forward<F>(f)(LossKindTag<LossKind::none>{});
}

}  // namespace detail
}  // namespace rotkit
