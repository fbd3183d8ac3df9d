// Robust M-estimate of a rotation by IRLS on the manifold.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "m_estimator.h"
#include "mean_internal.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace average {

namespace detail {

IterationOutcome robust_irls(const Prepared& in, const Eigen::Quaterniond& start, const RobustMeanOptions& options) {
  return robust_irls(in, start, options, nearly_uniform(in), true);
}

IterationOutcome robust_irls(const Prepared& in, const Eigen::Quaterniond& start, const RobustMeanOptions& options,
                             bool stop_when_stalled, bool refine) {
  const Influence f{false, options.loss};
  // IRLS converges linearly: with contraction q = |step_k| / |step_k-1| the
  // estimate is still about |step_k| q / (1 - q) from the fixed point, which
  // for slow contraction (q near 1: Geman-McClure, tls near the scale)
  // exceeds the step. Stop when both are below the tolerance, so that the
  // answer, not only the last step, is resolved to tolerance_rad.
  StopRule rule = stop_rule(options, /*use_contraction_estimate=*/true);
  // Nearly uniform samples (the bound from K, as for Karcher and the L1
  // median): stop, not converged, once three updates have not halved the
  // step, rather than wander for every allowed iteration (200 passes on
  // uniform readings). An inlier cluster among the uniform readings still
  // contracts, and converges as before.
  rule.stop_when_stalled = stop_when_stalled;
  IterationOutcome out = iterate(start, rule, [&](const Eigen::Quaterniond& mean) {
    // Weighted Karcher step with omega_i = rho'(theta_i^2) frozen at the
    // current estimate; sum w omega e is minus the gradient of sum w rho / 2.
    const MSums sums = m_estimator_sums(in, mean, f, false);
    StepAt s;
    s.gradient = sums.pull.norm() / in.weight_sum;
    s.no_support = sums.omega_sum == 0;  // tls: every sample beyond the scale
    if (!s.no_support) s.step = sums.pull / sums.omega_sum;
    return s;
  });
  // The stopping point of a linearly convergent iteration depends on where
  // it started and on rounding (weights w versus c w); Newton steps from there
  // land on the minimizer itself.
  if (refine && out.converged) out.mean = newton_refine(in, options.loss, out.mean, &out.gradient);
  return out;
}

IterationOutcome accelerated_irls(const Prepared& in, const Eigen::Quaterniond& start, const RobustMeanOptions& options,
                                  bool stop_when_stalled, double settle_rad) {
  const Influence f{false, options.loss};
  struct Eval {
    Eigen::Vector3d x = Eigen::Vector3d::Zero(), g = Eigen::Vector3d::Zero();  // chart point and its IRLS image
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    double cost = 0, step_norm = 0, gradient = 0;
    bool no_support = false;
  };
  auto evaluate = [&](const Eigen::Vector3d& x) {
    Eval e;
    e.x = x;
    e.q = start * so3::exp_quat(x);
    e.q.normalize();
    const MSums sums = m_estimator_sums(in, e.q, f, false, true);
    e.cost = sums.cost;
    e.gradient = sums.pull.norm() / in.weight_sum;
    e.no_support = !(sums.omega_sum > 0);
    if (e.no_support) return e;
    const Eigen::Vector3d step = sums.pull / sums.omega_sum;
    e.step_norm = step.norm();
    e.g = so3::log_quat(Eigen::Quaterniond(start.conjugate() * (e.q * so3::exp_quat(step))));
    return e;
  };
  IterationOutcome out;
  out.mean = start;
  std::vector<Eval> history{evaluate(Eigen::Vector3d::Zero())};  // kept points since the last restart, oldest first
  double applied[3] = {0, 0, 0};  // norms of the last three IRLS steps kept, as iterate's stall rule
  int kept = 0;
  double moved[2] = {0, 0};  // how far the last two kept points moved (moved[kept % 2] for the last)
  for (;;) {
    const Eval& a = history.back();
    out.mean = a.q;
    out.gradient = a.gradient;
    if (a.no_support) {
      out.no_support = true;
      break;
    }
    // The proposal: the extrapolation of the last kept points' images with
    // the combination whose residuals f = g - x cancel best (least squares).
    Eigen::Vector3d trial = a.g;
    bool accelerated = false;
    const int h = std::min<int>(kAndersonMemory, static_cast<int>(history.size()) - 1);
    if (h > 0) {
      Eigen::MatrixXd df(3, h), dg(3, h);
      const std::size_t first = history.size() - 1 - static_cast<std::size_t>(h);
      for (int j = 0; j < h; ++j) {
        const Eval& u = history[first + static_cast<std::size_t>(j)];
        const Eval& v = history[first + static_cast<std::size_t>(j) + 1];
        df.col(j) = (v.g - v.x) - (u.g - u.x);
        dg.col(j) = v.g - u.g;
      }
      const Eigen::VectorXd gamma = df.colPivHouseholderQr().solve(a.g - a.x);
      const Eigen::Vector3d t = a.g - dg * gamma;
      if (t.allFinite()) {
        trial = t;
        accelerated = true;
      }
    }
    // Distance still to go: to the extrapolated point (a secant estimate of
    // the fixed point); without history, the step (as iterate's first check).
    const double remaining = accelerated ? (trial - a.x).norm() : a.step_norm;
    if (a.step_norm <= options.tolerance_rad && remaining <= options.tolerance_rad) {
      out.converged = true;
      break;
    }
    if (stop_when_stalled && kept >= 3 && a.step_norm > 0.5 * applied[(kept - 2) % 3]) {
      out.stalled = true;
      break;
    }
    if (settle_rad > 0 && kept >= 2 && std::max(moved[0], moved[1]) <= settle_rad && a.step_norm <= settle_rad) {
      out.settled = true;
      break;
    }
    if (out.iterations >= options.max_iterations) break;
    Eval e = evaluate(trial);
    ++out.iterations;
    if (accelerated && (e.no_support || !(e.cost <= a.cost + kCostRounding * std::abs(a.cost)))) {
      // Rejected: restart from the last kept point with its plain IRLS step.
      const Eval last = a;
      history.assign(1, last);
      if (out.iterations >= options.max_iterations) break;
      e = evaluate(last.g);
      ++out.iterations;
    }
    out.last_step = (e.x - history.back().x).norm();
    history.push_back(e);
    if (history.size() > static_cast<std::size_t>(kAndersonMemory) + 1) history.erase(history.begin());
    ++kept;
    applied[kept % 3] = e.step_norm;
    moved[kept % 2] = out.last_step;
  }
  if (out.converged) out.mean = newton_refine(in, options.loss, out.mean, &out.gradient);
  return out;
}

// The subsample's iteration: IRLS steps, replaced by the Newton step
// H^-1 (sum w omega e) where H is positive definite and that step is within
// kNewtonTrustRad and half the loss scale (near a strict minimum, where Newton
// converges quadratically and IRLS only linearly: Tukey's biweight with a
// scale well below the spread contracts by ~0.99 per IRLS update). Elsewhere
// the IRLS step (a majorize-minimize step: it never increases the cost).
IterationOutcome robust_subsample_iterate(const Prepared& sub, const Eigen::Quaterniond& start,
                                          const RobustMeanOptions& options, bool stop_when_stalled) {
  const Influence f{false, options.loss};
  StopRule rule = stop_rule(options, /*use_contraction_estimate=*/true);
  rule.stop_when_stalled = stop_when_stalled;
  return iterate(start, rule, [&](const Eigen::Quaterniond& mean) {
    const MSums sums = m_estimator_sums(sub, mean, f, true);
    StepAt s;
    s.gradient = sums.pull.norm() / sub.weight_sum;
    s.no_support = sums.omega_sum == 0;
    if (s.no_support) return s;
    s.step = sums.pull / sums.omega_sum;
    const Eigen::LLT<Eigen::Matrix3d> llt(sums.hessian);
    if (llt.info() == Eigen::Success) {
      const Eigen::Vector3d newton = llt.solve(sums.pull);
      if (newton.allFinite() && newton.norm() <= std::min(kNewtonTrustRad, 0.5 * options.loss.scale)) s.step = newton;
    }
    return s;
  });
}

}  // namespace detail

MeanResult robust_mean(const Samples& samples, const Weights& weights, const RobustMeanOptions& options) {
  return robust_mean(SampleSpan(samples), weights, options);
}

namespace {

// tukey and tls on large inputs: Newton (IRLS where Newton fails) over the
// active samples alone (active_subset), screened again around the estimate
// when it moved farther than the margin (at most three screenings).
// `valid`: the estimate is closer than the margin to the last screening's
// centre, so that it is the full data's stationary point (to rounding) and
// `converged` says so for the full data.
struct ActiveOutcome {
  Eigen::Quaterniond mean = Eigen::Quaterniond::Identity();
  int updates = 0;
  double last_step = 0;
  double gradient = 0;
  bool converged = false;
  bool newton_failed = false;  ///< Newton did not apply (newton_only: nothing else was tried)
  bool valid = false;
};

// The narrowing of iterate_on_active_set's IRLS (tls): settled when its
// last moves are below margin / kSettleFraction, then on the samples within
// scale + margin / kNarrowing of its estimate. Measured at 10^6 10-degree
// readings, tls at 5 degrees (bench/python_means_vs_scipy.py's clustered
// case): 32 updates on 107,541 active samples (margin 0.05; 30,700 within
// the scale), the last 26 of them moving 1e-3 rad in all; narrowed after 6
// to margin 0.00625, ~38,000 samples.
constexpr double kSettleFraction = 16;
constexpr double kNarrowing = 8;

ActiveOutcome iterate_on_active_set(const detail::Prepared& in, const Eigen::Quaterniond& start,
                                    const RobustMeanOptions& options, int max_updates, bool stop_when_stalled,
                                    bool newton_only) {
  const detail::Influence f{false, options.loss};
  ActiveOutcome out;
  Eigen::Quaterniond center = start;
  for (int round = 0; round < 4; ++round) {
    detail::Prepared active;
    // The copy's storage goes back to the thread for the next screening.
    struct Recycle {
      detail::Prepared* p;
      ~Recycle() { detail::recycle_active_copy(p); }
    } recycle{&active};
    double margin = 0;
    if (!detail::active_subset(in, center, options.loss, &active, &margin)) return out;
    const int left = std::max(0, max_updates - out.updates);
    const detail::NewtonOutcome nt = detail::newton_iterate(
        active, center, f, options.tolerance_rad, std::min(left, detail::kMaxNewtonUpdates), false,
        [](const Eigen::Quaterniond&) { return detail::MSums{}; }, false, margin);
    if (nt.left_region) {
      // Out of the active set's validity: screen again around the estimate.
      out.mean = nt.mean;
      out.updates += nt.updates;
      out.last_step = nt.last_step;
      center = nt.mean;
      continue;
    }
    out.mean = nt.mean;
    out.updates += nt.updates;
    if (nt.updates > 0) out.last_step = nt.last_step;
    out.converged = nt.converged;
    out.gradient = nt.gradient;
    out.newton_failed = nt.failed;
    if (nt.failed && !newton_only) {
      // IRLS; once it settles (moves below margin / kSettleFraction), on the
      // set narrowed around its estimate to margin / kNarrowing, where the
      // rest of its updates cost a fraction (the same fixed point: the
      // validity test below then uses the narrow set's centre and margin).
      bool narrowed = false;
      for (;;) {
        RobustMeanOptions rest = options;
        rest.max_iterations = std::max(0, max_updates - out.updates);
        const detail::IterationOutcome it = detail::accelerated_irls(active, out.mean, rest, stop_when_stalled,
                                                                     narrowed ? 0.0 : margin / kSettleFraction);
        if (it.no_support) return out;
        out.mean = it.mean;
        out.updates += it.iterations;
        if (it.iterations > 0) out.last_step = it.last_step;
        out.converged = it.converged;
        out.gradient = it.gradient;
        if (!it.settled) break;
        narrowed = true;
        const double narrow = margin / kNarrowing;
        if (rotkit::geodesic_distance(out.mean, center) + narrow <= margin) {
          detail::narrow_active_subset(&active, out.mean, options.loss, narrow);
          center = out.mean;
          margin = narrow;
        }
      }
    }
    if (rotkit::geodesic_distance(out.mean, center) < margin) {
      out.valid = true;
      return out;
    }
    center = out.mean;
  }
  return out;
}

// Large inputs (m_estimator.h): the L1 median and IRLS on the subsample, then
// Newton on every sample, its last evaluation the statistics pass. False
// (nothing reported) where the plain iteration must decide: no subsampled
// sample with weight or with IRLS support, or Newton does not apply.
bool robust_mean_from_subsample(const detail::Prepared& in, const RobustMeanOptions& options, MeanResult* out) {
  const detail::Prepared sub = detail::subsample(in);
  if (!(sub.weight_sum > 0)) return false;
  double gap = 0;
  const Eigen::Quaterniond start = detail::quaternion_mean(in, &gap);
  const bool uniform = detail::nearly_uniform(in);
  RobustMeanOptions sub_options = options;
  sub_options.tolerance_rad = std::max(options.tolerance_rad, detail::kSubsampleToleranceRad);
  detail::StopRule rule = detail::stop_rule(sub_options);
  rule.tolerance_rad = std::max(options.tolerance_rad, detail::kSubsampleStartToleranceRad);
  rule.stop_when_stalled = uniform;
  const detail::IterationOutcome median = detail::weiszfeld_iterate(sub, start, rule);
  sub_options.max_iterations = std::max(0, options.max_iterations - median.iterations);
  const detail::IterationOutcome irls =
      detail::robust_subsample_iterate(sub, canonical(median.mean), sub_options, uniform);
  if (irls.no_support) return false;
  int sub_updates = median.iterations + irls.iterations;
  detail::MSums sums;
  if (irls.stalled) {
    sums = detail::finish_robust(in, irls.mean, options, out);
    detail::report_iterations(irls, out);
    out->iterations = sub_updates;
    out->converged = false;
    // The gradient over every sample (the subsample's is not the data's).
    if (!options.rotation_only) out->final_gradient_norm = sums.pull.norm() / in.weight_sum;
    out->uniqueness.unique = false;
    if (!out->uniqueness.reason.empty()) out->uniqueness.reason += "; ";
    out->uniqueness.reason += "IRLS stopped after " + std::to_string(sub_updates) +
                              " updates on an evenly spaced subsample of " + std::to_string(detail::kSubsampleCount) +
                              " readings, not converged: three updates did not halve the step on samples spread "
                              "nearly uniformly, with no cluster the loss can settle on";
    return true;
  }
  const detail::Influence f{false, options.loss};
  int left = std::max(0, options.max_iterations - sub_updates);
  // tukey and tls: the iterations over the active samples first; a valid
  // converged answer needs one full pass, the statistics pass (Newton's first
  // evaluation, fused), to confirm it.
  Eigen::Quaterniond newton_start = irls.mean;
  detail::MSums fused_sums;
  // Samples spread nearly uniformly: Newton rarely applies there (below), so
  // its first evaluation is the statistics pass, which saves a pass where it
  // fails at once. Not under tls: its Hessian within the scale is sum w I,
  // positive definite wherever a sample is within it, so its first step is
  // always taken.
  bool fuse_first = uniform && options.loss.kind != LossKind::truncated_least_squares;
  double active_last_step = 0, active_gradient = 0;
  // tls on samples spread nearly uniformly: Newton alone over the active
  // samples (tukey's fused first evaluation is cheaper there); where it
  // fails within the margin, it fails on every sample (the same sums).
  const bool tls = options.loss.kind == LossKind::truncated_least_squares;
  bool newton_failed_on_active = false;
  if (detail::may_cut_first_step(f) && (!uniform || tls)) {
    const ActiveOutcome a = iterate_on_active_set(in, irls.mean, options, left, uniform, /*newton_only=*/uniform);
    if (a.valid && (a.converged || (uniform && a.newton_failed))) {
      newton_start = a.mean;
      fuse_first = a.converged;
      newton_failed_on_active = !a.converged;
      sub_updates += a.updates;
      left = std::max(0, left - a.updates);
      active_last_step = a.last_step;
      active_gradient = a.gradient;
    }
  }
  detail::NewtonOutcome nt;
  if (newton_failed_on_active) {
    nt.mean = newton_start;
    nt.failed = true;
    nt.gradient = active_gradient;
  } else {
    nt = detail::newton_iterate(
        in, newton_start, f, options.tolerance_rad, std::min(left, detail::kMaxNewtonUpdates), !options.rotation_only,
        [&](const Eigen::Quaterniond& mean) {
          *out = MeanResult{};
          fused_sums = detail::finish_robust(in, mean, options, out);
          return fused_sums;
        },
        fuse_first, std::numeric_limits<double>::infinity(),
        // Not on samples spread nearly uniformly: Newton fails there at its
        // first evaluation, which a single-precision pass would only repeat.
        /*single_precision=*/!uniform);
  }
  const double before_last_step = active_last_step > 0 ? active_last_step : irls.last_step;
  if (nt.failed && uniform) {
    // Samples spread nearly uniformly: the subsample's minimum is one of many
    // shallow ones made by sampling noise, and the full cost has no strict
    // minimum near it (Newton does not apply). Stop there, not converged and
    // not unique, rather than run IRLS on every sample for an estimate that
    // is no more meaningful.
    if (!nt.fused) {
      *out = MeanResult{};
      fused_sums = detail::finish_robust(in, nt.mean, options, out);
    }
    const detail::MSums& sums = fused_sums;
    out->iterations = sub_updates + nt.updates;
    out->final_step_rad = nt.updates > 0 ? nt.last_step : before_last_step;
    out->final_gradient_norm = options.rotation_only ? nt.gradient : sums.pull.norm() / in.weight_sum;
    out->converged = false;
    out->uniqueness.unique = false;
    if (!out->uniqueness.reason.empty()) out->uniqueness.reason += "; ";
    out->uniqueness.reason += "stopped after " + std::to_string(out->iterations) +
                              " updates, not converged: IRLS settled on an evenly spaced subsample of " +
                              std::to_string(detail::kSubsampleCount) +
                              " readings, but the cost over every sample has no strict minimum there (Newton's step "
                              "does not apply) on samples spread nearly uniformly";
    return true;
  }
  if (nt.failed) {
    // Newton does not apply here (tls: its cost's gradient jumps where a
    // sample crosses the scale, so Newton is no faster than IRLS): IRLS on
    // every sample from Newton's estimate, as the plain path would finish.
    RobustMeanOptions rest = options;
    rest.max_iterations = std::max(0, left - nt.updates);
    const detail::IterationOutcome full = detail::robust_irls(in, nt.mean, rest, uniform, /*refine=*/true);
    *out = MeanResult{};
    detail::finish_robust(in, full.mean, options, out);
    detail::report_iterations(full, out);
    out->iterations += sub_updates + nt.updates;
    if (full.iterations == 0) out->final_step_rad = nt.updates > 0 ? nt.last_step : before_last_step;
    if (full.no_support) detail::mark_flat_robust_cost(options, out);
    if (full.stalled) {
      out->uniqueness.unique = false;
      if (!out->uniqueness.reason.empty()) out->uniqueness.reason += "; ";
      out->uniqueness.reason += "IRLS stopped after " + std::to_string(out->iterations) +
                                " updates, not converged: three updates did not halve the step on samples spread "
                                "nearly uniformly, with no cluster the loss can settle on";
    }
    return true;
  }
  if (!nt.fused) {
    *out = MeanResult{};
    detail::finish_robust(in, nt.mean, options, out);
  }
  out->iterations = sub_updates + nt.updates;
  out->final_step_rad = nt.updates > 0 ? nt.last_step : before_last_step;
  out->final_gradient_norm = nt.gradient;
  out->converged = nt.converged;
  return true;
}

}  // namespace

MeanResult robust_mean(SampleSpan samples, const Weights& weights, const RobustMeanOptions& options) {
  validate(options, "robust_mean");
  const detail::Prepared in = detail::prepare(samples, weights, "robust_mean", options);
  MeanResult out;
  if (detail::use_subsample(in, options) && robust_mean_from_subsample(in, options, &out)) return out;
  // The L1 median is the robust start (breakdown point 50%): the non-convex
  // losses then settle in the basin of the majority.
  const Eigen::Quaterniond start = canonical(detail::l1_median_iteration(in, options).mean);
  const detail::IterationOutcome irls = detail::robust_irls(in, start, options);
  out = MeanResult{};
  detail::finish_robust(in, irls.mean, options, &out);
  detail::report_iterations(irls, &out);
  if (irls.no_support) detail::mark_flat_robust_cost(options, &out);
  if (irls.stalled) {
    out.uniqueness.unique = false;
    if (!out.uniqueness.reason.empty()) out.uniqueness.reason += "; ";
    out.uniqueness.reason += "IRLS stopped after " + std::to_string(irls.iterations) +
                             " updates, not converged: three updates did not halve the step on samples spread "
                             "nearly uniformly, with no cluster the loss can settle on";
  }
  return out;
}

}  // namespace average
}  // namespace rotkit

