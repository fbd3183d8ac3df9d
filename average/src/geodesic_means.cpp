// Geodesic means: the L2 (Karcher) mean and the L1 median (Weiszfeld).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "mean_internal.h"
#include "rotkit/average/accumulator.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace average {

namespace {

// The chordal mean of prepared samples: the starting point of the iterations.
// `gap`: the relative eigengap of sum w q q^T (reported by every mean).
Eigen::Quaterniond chordal_start(const detail::Prepared& in, double* gap) {
  QuaternionEigenAccumulator acc;
  for (std::size_t i = 0; i < in.samples().size(); ++i) acc.add(in.samples()[i], in.weight(i));
  return detail::dominant_eigenvector(acc.moments().scaled_matrix(), acc.moments().scaled_total_weight(), gap);
}

// Samples on one geodesic through the median whose weighted 1-D median is a
// whole interval: then every point of that arc minimizes the L1 cost.
bool l1_median_is_an_arc(const detail::Prepared& in, const Eigen::Quaterniond& median) {
  // Residuals recomputed in each pass rather than stored: no per-sample
  // memory unless the samples are collinear (rare: the degenerate case).
  const Eigen::Quaterniond m_conj = median.conjugate();
  const std::size_t n = in.samples().size();
  Eigen::Vector3d longest = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (in.weight(i) == 0) continue;
    const Eigen::Vector3d e = detail::residual(m_conj, in.samples()[i]);
    if (e.norm() > longest.norm()) longest = e;
  }
  const double scale = longest.norm();
  if (scale == 0) return false;  // every sample at the median
  const Eigen::Vector3d u = longest / scale;
  // Collinear to 1e-9 of the spread: the tangent vectors of points of one
  // geodesic through the median are exactly parallel.
  for (std::size_t i = 0; i < n; ++i) {
    if (in.weight(i) == 0) continue;
    if (detail::residual(m_conj, in.samples()[i]).cross(u).norm() > 1e-9 * scale) return false;
  }
  std::vector<std::pair<double, double>> t;
  for (std::size_t i = 0; i < n; ++i) {
    if (in.weight(i) == 0) continue;
    t.emplace_back(detail::residual(m_conj, in.samples()[i]).dot(u), in.weight(i));
  }
  std::sort(t.begin(), t.end());
  double cumulative = 0;
  const double half = 0.5 * in.weight_sum;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    cumulative += t[k].second;
    if (std::abs(cumulative - half) <= 1e-12 * in.weight_sum && t[k + 1].first - t[k].first > 1e-9 * scale) {
      return true;
    }
  }
  return false;
}

// The weight at the sample of positive weight nearest to the estimate (that
// sample and every copy of its rotation, to kCoincidentRad).
double majority_sample_weight(const detail::Prepared& in, const std::vector<double>& residuals) {
  std::size_t nearest = in.samples().size();
  for (std::size_t i = 0; i < in.samples().size(); ++i) {
    if (in.weight(i) > 0 && (nearest == in.samples().size() || residuals[i] < residuals[nearest])) nearest = i;
  }
  const Eigen::Quaterniond k_conj = in.samples()[nearest].conjugate();
  double weight = 0;
  for (std::size_t i = 0; i < in.samples().size(); ++i) {
    if (in.weight(i) > 0 && detail::residual(k_conj, in.samples()[i]).norm() < detail::kCoincidentRad) {
      weight += in.weight(i);
    }
  }
  return weight;
}

}  // namespace

MeanResult karcher_mean(const Samples& samples, const Weights& weights, const MeanOptions& options) {
  return karcher_mean(SampleSpan(samples), weights, options);
}

MeanResult karcher_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options) {
  const detail::Prepared in = detail::prepare(samples, weights, "karcher_mean", options);
  double eigengap = 0;
  const Eigen::Quaterniond start = chordal_start(in, &eigengap);
  const double inv_weight = 1.0 / in.weight_sum;
  const detail::IterationOutcome it =
      detail::iterate(start, detail::stop_rule(options), [&](const Eigen::Quaterniond& mean) {
        // Gauss-Newton step: the weighted mean of the residuals (the negative
        // Riemannian gradient of sum w theta^2 / (2 sum w) under right perturbation).
        detail::StepAt s;
        s.step = detail::weighted_residual_sum(mean.conjugate(), in) * inv_weight;
        s.gradient = s.step.norm();
        return s;
      });
  MeanResult out;
  detail::fill_statistics(in, it.mean, &out);
  detail::report_iterations(it, &out);
  out.uniqueness.eigengap = eigengap;
  detail::apply_ball(detail::enclosing_radius(in, out.rotation, {}, &out.residuals_rad), &out.uniqueness, true);
  return out;
}

namespace detail {

IterationOutcome l1_median_iteration(const Prepared& in, const MeanOptions& options, double* eigengap) {
  double gap = 0;
  const Eigen::Quaterniond start = chordal_start(in, &gap);
  if (eigengap) *eigengap = gap;
  return iterate(start, stop_rule(options), [&](const Eigen::Quaterniond& median) {
    Eigen::Vector3d pull;              // sum w e / theta over non-coincident samples
    double inverse_distance_sum = 0;   // sum w / theta over the same
    double coincident_weight = 0;      // eta: weight of samples at the estimate
    weiszfeld_sums(median.conjugate(), in, &pull, &inverse_distance_sum, &coincident_weight);
    const double pull_norm = pull.norm();
    StepAt s;
    // Norm of the smallest subgradient of sum w theta / sum w at the estimate.
    s.gradient = std::max(0.0, pull_norm - coincident_weight) / in.weight_sum;
    // The estimate is a sample and the others cannot pull it away.
    s.fixed_point = inverse_distance_sum == 0 || pull_norm <= coincident_weight;
    if (s.fixed_point) return s;
    s.step = pull / inverse_distance_sum;
    if (coincident_weight > 0) s.step *= 1.0 - coincident_weight / pull_norm;  // Vardi and Zhang (2000)
    return s;
  });
}

}  // namespace detail

MeanResult l1_median(const Samples& samples, const Weights& weights, const MeanOptions& options) {
  return l1_median(SampleSpan(samples), weights, options);
}

MeanResult l1_median(SampleSpan samples, const Weights& weights, const MeanOptions& options) {
  const detail::Prepared in = detail::prepare(samples, weights, "l1_median", options);
  double eigengap = 0;
  const detail::IterationOutcome it = detail::l1_median_iteration(in, options, &eigengap);
  const Eigen::Quaterniond& median = it.mean;
  MeanResult out;
  detail::fill_statistics(in, median, &out);
  out.mean_covariance = detail::sandwich_covariance(
      in, out.rotation, [](double r) { return 1.0 / r; }, [](double r) { return -1.0 / (r * r * r); }, true);
  // Every sample at the median (identical readings): no spread, so no
  // uncertainty, although the sandwich (which skips coincident samples) is empty.
  if (out.max_residual_rad < detail::kCoincidentRad && in.effective_count() > 1) {
    out.mean_covariance.setZero();
  }
  detail::report_iterations(it, &out);
  out.uniqueness.eigengap = eigengap;
  detail::apply_ball(detail::enclosing_radius(in, out.rotation, {}, &out.residuals_rad), &out.uniqueness, true);
  if (l1_median_is_an_arc(in, out.rotation)) {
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
  if (!out.uniqueness.unique && majority_sample_weight(in, out.residuals_rad) > 0.5 * in.weight_sum) {
    out.uniqueness.unique = true;
    out.uniqueness.reason =
        "unique although " + out.uniqueness.reason +
        ": the median is a sample holding more than half of the weight (triangle inequality)";
  }
  return out;
}

}  // namespace average
}  // namespace rotkit
