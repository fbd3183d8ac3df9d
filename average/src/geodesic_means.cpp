// Geodesic means: the L2 (Karcher) mean and the L1 median (Weiszfeld).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include "m_estimator.h"
#include "mean_internal.h"
#include "rotkit/average/accumulator.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace average {

namespace {

// The chordal mean of prepared samples (from K, no pass): the starting point
// of the iterations. `gap`: the relative eigengap of sum w q q^T (reported by
// every mean).
Eigen::Quaterniond chordal_start(const detail::Prepared& in, double* gap) { return detail::quaternion_mean(in, gap); }

// 2 acos(sqrt(1/3)): the enclosing-ball lower bound of lambda_max / sum w = 1/3.
const double kNearlyUniformBallRad = 2.0 * std::acos(std::sqrt(1.0 / 3.0));

// Samples on one geodesic through the median whose weighted 1-D median is a
// whole interval: then every point of that arc minimizes the L1 cost.
//
// Bounded without a sort: along a geodesic through the median m with signed
// positions t_i (t = 0 at m), the L1 cost f(t) = sum w_i |t - t_i| has the
// one-sided derivatives f'(0+) = W_- + W_0 - W_+ and f'(0-) = W_- - W_0 - W_+
// (W_-, W_0, W_+ the weight at t < 0, t = 0, t > 0). m minimizes f, and the
// minimizers form an interval that extends beyond m to the right iff
// f'(0+) = 0, i.e. W_+ = sum w / 2, and to the left iff W_- = sum w / 2.
// Collinearity first, from the scatter S = sum w e e^T of the statistics pass
// (no pass): if every e_i is within 1e-9 |e|_max of the line of a unit u,
// then v^T S v <= 1e-18 |e|_max^2 sum w for every unit v orthogonal to u, so
// the second eigenvalue of S is that small (Courant-Fischer). Only then does
// one pass test the residuals against u, S's top eigenvector: in practice only
// for sets on one geodesic (two samples, or a handful on one axis).
bool l1_median_is_an_arc(const detail::Prepared& in, const MeanResult& stats) {
  const double scale = stats.max_residual_rad;
  if (!(scale > 0)) return false;  // every sample at the median
  const Eigen::Matrix3d s = stats.scatter_covariance * in.weight_sum;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(s);
  const Eigen::Vector3d lambda = solver.eigenvalues();  // ascending
  if (lambda[1] > 1e-18 * scale * scale * in.weight_sum + 1e-14 * std::abs(lambda[2])) return false;
  const Eigen::Vector3d u = solver.eigenvectors().col(2);
  const Eigen::Quaterniond m_conj = stats.rotation.conjugate();
  double below = 0, above = 0;
  for (std::size_t i = 0; i < in.samples().size(); ++i) {
    if (in.weight(i) == 0) continue;
    const Eigen::Vector3d e = detail::residual(m_conj, in.samples()[i]);
    // Collinear to 1e-9 of the spread: the tangent vectors of points of one
    // geodesic through the median are exactly parallel.
    if (e.cross(u).norm() > 1e-9 * scale) return false;
    const double t = e.dot(u);
    if (t < -1e-9 * scale) below += in.weight(i);
    if (t > 1e-9 * scale) above += in.weight(i);
  }
  const double half = 0.5 * in.weight_sum, tie = 1e-12 * in.weight_sum;
  return std::abs(below - half) <= tie || std::abs(above - half) <= tie;
}

// The weight at the sample of positive weight nearest to the estimate (that
// sample and every copy of its rotation, to kCoincidentRad). A copy R_i of
// R_k has |theta_i - theta_k| <= theta(R_i, R_k) < kCoincidentRad (triangle
// inequality), so only those residuals are looked at more closely: a pass
// over residuals_rad, not the samples.
// Without residuals_rad (keep_residuals false) only the samples of the lowest
// bins are recomputed (PassResiduals): the nearest is in the lowest non-empty
// bin, its copies within 2 kCoincidentRad of it.
double majority_sample_weight(const detail::Prepared& in, const detail::PassResiduals& residuals) {
  double theta_k = 0;
  const std::size_t nearest = residuals.smallest(&theta_k);
  if (nearest == detail::PassSummary::npos) return 0;
  const Eigen::Quaterniond k_conj = in.samples()[nearest].conjugate();
  double weight = 0;
  residuals.for_each_upto(theta_k + 2 * detail::kCoincidentRad, [&](std::size_t i, double r) {
    if (std::abs(r - theta_k) < 2 * detail::kCoincidentRad &&
        detail::residual(k_conj, in.samples()[i]).norm() < detail::kCoincidentRad) {
      weight += in.weight(i);
    }
  });
  return weight;
}

// sum_i w_i e_i, summed from the statistics pass's chunks.
class ResidualSum : public detail::ResidualChunkConsumer {
 public:
  explicit ResidualSum(const detail::Prepared& in) : in_(in) {}
  void consume(std::size_t first, std::size_t n, detail::RotvecArrays rotvecs, const double*,
               const double*) override {
    for (std::size_t k = 0; k < n; ++k) sum += in_.weight(first + k) * rotvecs[k];
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();

 private:
  const detail::Prepared& in_;
};

}  // namespace

MeanResult karcher_mean(const Samples& samples, const Weights& weights, const MeanOptions& options) {
  return karcher_mean(SampleSpan(samples), weights, options);
}

MeanResult karcher_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options) {
  const detail::Prepared in = detail::prepare(samples, weights, "karcher_mean", options);
  double eigengap = 0;
  const Eigen::Quaterniond start = chordal_start(in, &eigengap);
  const double inv_weight = 1.0 / in.weight_sum;
  // Nearly uniform samples (lambda_max(K) / sum w <= 1/3, where a point mass
  // has 1 and the uniform distribution 1/4; equivalently every ball holding
  // them has a radius of at least 2 acos(sqrt(1/3)) = 109.5 degrees, the
  // bound from K, no pass): the Karcher mean is far from unique and
  // Gauss-Newton wanders with steps of ~1/sqrt(N) instead of converging. Stop
  // once it stops contracting rather than run every allowed iteration for
  // nothing. Wide but concentrated sets (60 degrees per axis: ~0.47) keep
  // the full iteration, whose early steps may plateau before converging.
  const double ball_lower_bound = detail::ball_lower_bound_from_moments(in);
  detail::StopRule rule = detail::stop_rule(options);
  rule.stop_when_stalled = ball_lower_bound >= kNearlyUniformBallRad;
  // The last evaluation of the step (the one that finds it below the
  // tolerance) is made at the returned rotation, as is the statistics pass:
  // when Gauss-Newton's linear contraction q = |step_k| / |step_k-1| predicts
  // that the next step is within tolerance (|step_k| q <= tolerance_rad), the
  // next evaluation is the statistics pass itself, its residuals summed on the
  // way. A wrong prediction costs that pass once more; a right one saves a pass.
  // Newton rather than Gauss-Newton, at no pass: the Riemannian Hessian of
  // theta^2 / 2 at a residual e is (theta/2) cot(theta/2) I + (1 - (theta/2)
  // cot(theta/2)) e e^T / theta^2 = I - (theta^2 I - e e^T) / 12 + O(theta^4)
  // (e.g. Manton 2004; Hartley et al., IJCV 2013), so the mean Hessian is
  // H = I - (tr(S) I - S) / 12 with S = sum w e e^T / sum w. S comes from K:
  // in the start's frame d = start^-1 q = (w, v) with e = 2 v (1 + O(theta^2)),
  // so S = 4 sum w v v^T / sum w + O(theta^4), the x, y, z block of K rotated
  // into that frame. Gauss-Newton contracts by O(theta^2) per update, this by
  // O(theta^4): one or two updates fewer on clustered readings. Only for
  // spreads where the expansion holds (tr S < 0.25 rad^2, an RMS residual
  // below ~29 degrees); the plain step otherwise.
  Eigen::Matrix3d newton = Eigen::Matrix3d::Identity();
  {
    Eigen::Matrix4d left;  // coefficients of start^-1 * q as left * q.coeffs()
    const Eigen::Quaterniond start_conj = start.conjugate();
    for (int j = 0; j < 4; ++j) {
      Eigen::Quaterniond basis;
      basis.coeffs() = Eigen::Vector4d::Unit(j);
      left.col(j) = (start_conj * basis).coeffs();
    }
    const Eigen::Matrix3d spread = 4.0 * inv_weight * (left * in.k * left.transpose()).topLeftCorner<3, 3>();
    const double trace = spread.trace();
    if (trace < 0.25) {
      const Eigen::Matrix3d hessian = Eigen::Matrix3d::Identity() - (trace * Eigen::Matrix3d::Identity() - spread) / 12.0;
      newton = hessian.inverse();
    }
  }
  MeanResult fused;
  detail::PassSummary fused_summary;
  Eigen::Quaterniond fused_at(0, 0, 0, 0);
  // Nearly uniform samples on a large input: Gauss-Newton on the subsample
  // first (m_estimator.h), where it stalls as it would on every sample, at a
  // fraction of the passes; the full iteration continues only from a
  // subsample estimate that converged (an inlier cluster among uniform readings).
  Eigen::Quaterniond full_start = start;
  detail::IterationOutcome sub_outcome;
  bool sub_stalled = false;
  if (rule.stop_when_stalled && detail::use_subsample(in, options)) {
    const detail::Prepared sub = detail::subsample(in);
    if (sub.weight_sum > 0) {
      detail::StopRule sub_rule = rule;
      sub_rule.tolerance_rad = std::max(rule.tolerance_rad, detail::kSubsampleToleranceRad);
      sub_outcome = detail::iterate(start, sub_rule, [&](const Eigen::Quaterniond& mean) {
        detail::StepAt s;
        const Eigen::Vector3d gradient = detail::weighted_residual_sum(mean.conjugate(), sub) / sub.weight_sum;
        s.step = newton * gradient;
        s.gradient = gradient.norm();
        return s;
      });
      sub_stalled = sub_outcome.stalled;
      full_start = sub_outcome.mean;
      rule.max_iterations = std::max(0, rule.max_iterations - sub_outcome.iterations);
    }
  }
  double last_norm = 0, previous_norm = 0;
  auto full_iteration = [&]() {
    return detail::iterate(full_start, rule, [&](const Eigen::Quaterniond& mean) {
    // The gradient: the weighted mean of the residuals (the negative
    // Riemannian gradient of sum w theta^2 / (2 sum w) under right
    // perturbation); the step: the Newton step H^-1 g (above).
    detail::StepAt s;
    const bool predicted_last = !options.rotation_only && previous_norm > 0 &&
                                last_norm * (last_norm / previous_norm) <= options.tolerance_rad;
    Eigen::Vector3d gradient;
    if (predicted_last) {
      ResidualSum sum(in);
      detail::fill_statistics(in, mean, &fused, &fused_summary, &sum);
      fused_at = mean;
      gradient = sum.sum * inv_weight;
    } else {
      gradient = detail::weighted_residual_sum(mean.conjugate(), in) * inv_weight;
    }
    s.step = newton * gradient;
    s.gradient = gradient.norm();
    previous_norm = last_norm;
    last_norm = s.gradient;
    return s;
    });
  };
  detail::IterationOutcome it;
  if (sub_stalled) {
    it = sub_outcome;
  } else {
    it = full_iteration();
    it.iterations += sub_outcome.iterations;
    if (it.iterations == sub_outcome.iterations) it.last_step = sub_outcome.last_step;
  }
  MeanResult out;
  if (options.rotation_only) {
    detail::fill_rotation_only(in, it.mean, false, &out);
  } else {
    detail::PassSummary summary;
    if (!sub_stalled && fused_at.coeffs() == it.mean.coeffs()) {
      out = std::move(fused);
      summary = std::move(fused_summary);
    } else {
      ResidualSum sum(in);
      detail::fill_statistics(in, it.mean, &out, &summary, &sum);
      // The gradient at the returned rotation over every sample (the
      // subsample's own is not the data's).
      if (sub_stalled) it.gradient = (sum.sum * inv_weight).norm();
    }
    out.uniqueness.eigengap = eigengap;
    detail::decide_ball(in, out, summary, &out.uniqueness, true);
  }
  detail::report_iterations(it, &out);
  if (it.stalled) {
    out.uniqueness.unique = false;
    if (!out.uniqueness.reason.empty()) out.uniqueness.reason += "; ";
    out.uniqueness.reason += "Gauss-Newton stopped after " + std::to_string(it.iterations) + " updates" +
                             (sub_stalled ? " on an evenly spaced subsample of " +
                                                std::to_string(detail::kSubsampleCount) + " readings"
                                          : std::string()) +
                             ", not converged: three updates did not halve the step (last " +
                             format_number(it.last_step) +
                             " rad) on samples spread nearly uniformly (every ball holding them has a radius of at least " +
                             format_number(ball_lower_bound * kDegreesPerRadian) +
                             " degrees), where the Karcher mean is not unique and the iteration does not settle";
  }
  return out;
}

namespace detail {

IterationOutcome l1_median_iteration(const Prepared& in, const MeanOptions& options, double* eigengap) {
  double gap = 0;
  const Eigen::Quaterniond start = chordal_start(in, &gap);
  if (eigengap) *eigengap = gap;
  // On nearly uniform samples (as for Karcher, the bound from K, no pass) the
  // L1 median is far from unique and Weiszfeld wanders instead of converging:
  // stop once three updates have not halved the step rather than run every
  // allowed iteration (200 passes of 30 ns per sample on uniform readings).
  StopRule rule = stop_rule(options);
  rule.stop_when_stalled = nearly_uniform(in);
  return weiszfeld_iterate(in, start, rule);
}

}  // namespace detail

MeanResult l1_median(const Samples& samples, const Weights& weights, const MeanOptions& options) {
  return l1_median(SampleSpan(samples), weights, options);
}

MeanResult l1_median(SampleSpan samples, const Weights& weights, const MeanOptions& options) {
  const detail::Prepared in = detail::prepare(samples, weights, "l1_median", options);
  double eigengap = 0;
  MeanResult out;
  detail::PassSummary summary;
  // The statistics pass at `median` carries the M-estimator sums: the
  // sandwich (and, as Newton's last evaluation, the gradient and Hessian).
  const detail::Influence l1{true, RobustLoss{}};
  auto statistics = [&](const Eigen::Quaterniond& median) {
    detail::MSumsConsumer consumer(in, l1, /*hessian=*/false);
    out = MeanResult{};
    summary = detail::PassSummary{};
    detail::fill_statistics(in, median, &out, &summary, &consumer);
    const detail::MSums sums = consumer.sums();
    out.mean_covariance = detail::sandwich_from_sums(sums.a, sums.b, in.effective_count());
    // Every sample at the median (identical readings): no spread, so no
    // uncertainty, although the sandwich (which skips coincident samples) is empty.
    if (out.max_residual_rad < detail::kCoincidentRad && in.effective_count() > 1) out.mean_covariance.setZero();
    return sums;
  };
  // Large inputs: Weiszfeld on the subsample, Newton on every sample
  // (m_estimator.h); the full Weiszfeld iteration where Newton does not apply.
  detail::IterationOutcome it;
  bool done = false, have_statistics = false, on_subsample = false;
  if (detail::use_subsample(in, options)) {
    const detail::Prepared sub = detail::subsample(in);
    if (sub.weight_sum > 0) {
      const Eigen::Quaterniond start = chordal_start(in, &eigengap);
      detail::StopRule rule = detail::stop_rule(options);
      rule.tolerance_rad = std::max(options.tolerance_rad, detail::kSubsampleToleranceRad);
      rule.stop_when_stalled = detail::nearly_uniform(in);
      const detail::IterationOutcome s = detail::weiszfeld_iterate(sub, start, rule);
      if (s.stalled) {
        it = s;
        done = on_subsample = true;
      } else {
        const int left = std::max(0, options.max_iterations - s.iterations);
        const detail::NewtonOutcome nt = detail::newton_iterate(
            in, s.mean, l1, options.tolerance_rad, std::min(left, detail::kMaxNewtonUpdates), !options.rotation_only,
            statistics);
        if (!nt.failed) {
          it.mean = nt.mean;
          it.iterations = s.iterations + nt.updates;
          it.last_step = nt.updates > 0 ? nt.last_step : s.last_step;
          it.gradient = nt.gradient;
          it.converged = nt.converged;
          have_statistics = nt.fused;
          done = true;
        }
      }
    }
  }
  if (!done) it = detail::l1_median_iteration(in, options, &eigengap);
  const Eigen::Quaterniond& median = it.mean;
  if (options.rotation_only) {
    detail::fill_rotation_only(in, median, false, &out);
    detail::report_iterations(it, &out);
    return out;
  }
  if (!have_statistics) {
    const detail::MSums sums = statistics(median);
    // The smallest subgradient over every sample (the subsample's is not the data's).
    if (on_subsample) it.gradient = std::max(0.0, sums.pull.norm() - sums.coincident_weight) / in.weight_sum;
  }
  detail::report_iterations(it, &out);
  out.uniqueness.eigengap = eigengap;
  detail::decide_ball(in, out, summary, &out.uniqueness, true);
  if (it.stalled) {
    out.uniqueness.unique = false;
    if (!out.uniqueness.reason.empty()) out.uniqueness.reason += "; ";
    out.uniqueness.reason += "Weiszfeld stopped after " + std::to_string(it.iterations) + " updates" +
                             (on_subsample ? " on an evenly spaced subsample of " +
                                                 std::to_string(detail::kSubsampleCount) + " readings"
                                           : std::string()) +
                             ", not converged: three updates did not halve the step (last " +
                             format_number(it.last_step) +
                             " rad) on samples spread nearly uniformly, where the L1 median is not unique and the "
                             "iteration does not settle";
  }
  if (l1_median_is_an_arc(in, out)) {
    out.uniqueness.unique = false;
    if (!out.uniqueness.reason.empty()) out.uniqueness.reason += "; ";
    out.uniqueness.reason +=
        "the samples lie on one geodesic and half the weight is on each side of an arc: every point of that arc "
        "is an L1 median (e.g. two samples)";
  }
  // A sample R_k holding more than half of the weight, at the median, is the
  // unique L1 median wherever the others are: by the triangle inequality
  // theta(R, R_i) >= theta(R_k, R_i) - theta(R, R_k), so
  // cost(R) >= cost(R_k) + (2 w_k - sum w) theta(R, R_k) > cost(R_k) for R != R_k.
  if (!out.uniqueness.unique &&
      majority_sample_weight(in, detail::PassResiduals(in, out, summary)) > 0.5 * in.weight_sum) {
    out.uniqueness.unique = true;
    out.uniqueness.reason =
        "unique although " + out.uniqueness.reason +
        ": the median is a sample holding more than half of the weight (triangle inequality)";
  }
  return out;
}

}  // namespace average
}  // namespace rotkit
