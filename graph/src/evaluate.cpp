// Errors against truth after the L1 gauge alignment (evaluate.h).
#include "rotkit/graph/evaluate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "rotkit/average/mean.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace graph {

namespace {

Eigen::Quaterniond checked_unit(const Eigen::Quaterniond& q, const std::string& what) {
  const double norm = q.coeffs().norm();
  if (!q.coeffs().allFinite() || !(std::abs(norm - 1.0) <= 1e-6)) {
    throw InvalidInput("compare_to_truth: " + what + " is not a unit quaternion (norm " + format_number(norm) + ")");
  }
  return Eigen::Quaterniond(q.coeffs() / norm);
}

}  // namespace

GraphErrors compare_to_truth(const GraphResult& result, const std::vector<ViewRotation>& truth) {
  std::unordered_map<ViewId, Eigen::Quaterniond> truth_of;
  truth_of.reserve(truth.size());
  for (const ViewRotation& t : truth) {
    const Eigen::Quaterniond q = checked_unit(t.rotation, "truth of view " + std::to_string(t.id));
    if (!truth_of.emplace(t.id, q).second) {
      throw InvalidInput("compare_to_truth: view " + std::to_string(t.id) + " appears twice in the truth");
    }
  }
  if (result.component_of.size() != result.rotations.size()) {
    throw InvalidInput("compare_to_truth: the result has " + std::to_string(result.rotations.size()) +
                       " rotations but " + std::to_string(result.component_of.size()) + " component indices");
  }

  GraphErrors out;
  const std::size_t components = result.components.size();
  // Per component: the samples R_i_true R_i^T (as quaternions) of its matched views.
  std::vector<average::Samples> samples(components);
  std::vector<Eigen::Quaterniond> answer(result.rotations.size());
  std::vector<const Eigen::Quaterniond*> matched(result.rotations.size(), nullptr);
  for (std::size_t k = 0; k < result.rotations.size(); ++k) {
    const ViewRotation& v = result.rotations[k];
    if (result.component_of[k] >= components) {
      throw InvalidInput("compare_to_truth: view " + std::to_string(v.id) + " names component " +
                         std::to_string(result.component_of[k]) + " of " + std::to_string(components));
    }
    answer[k] = checked_unit(v.rotation, "the answer for view " + std::to_string(v.id));
    const auto it = truth_of.find(v.id);
    if (it == truth_of.end()) {
      ++out.missing_in_truth;
      continue;
    }
    matched[k] = &it->second;
    samples[result.component_of[k]].push_back(Eigen::Quaterniond(it->second * answer[k].conjugate()));
  }
  out.unsolved = truth.size();
  for (const auto* m : matched) out.unsolved -= (m != nullptr);

  out.alignment.assign(components, Eigen::Quaterniond::Identity());
  for (std::size_t c = 0; c < components; ++c) {
    if (samples[c].empty()) continue;
    // Weiszfeld from the chordal mean; 1e-13 rad so that an exact gauge
    // (every sample equal) is removed to rounding.
    average::MeanOptions options;
    options.max_iterations = 500;
    options.tolerance_rad = 1e-13;
    out.alignment[c] = canonical(average::l1_median(samples[c], {}, options).rotation);
  }

  out.error_rad.assign(result.rotations.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<double> errors;
  for (std::size_t k = 0; k < result.rotations.size(); ++k) {
    if (!matched[k]) continue;
    const double e =
        geodesic_distance(*matched[k], Eigen::Quaterniond(out.alignment[result.component_of[k]] * answer[k]));
    out.error_rad[k] = e;
    errors.push_back(e);
  }
  out.views = errors.size();
  if (errors.empty()) {
    throw InvalidInput("compare_to_truth: no solved view is in the truth (" + std::to_string(result.rotations.size()) +
                       " solved, " + std::to_string(truth.size()) + " in the truth)");
  }
  double sum = 0, squares = 0;
  for (double e : errors) {
    sum += e;
    squares += e * e;
    out.max_rad = std::max(out.max_rad, e);
  }
  const double count = static_cast<double>(errors.size());
  out.mean_rad = sum / count;
  out.rms_rad = std::sqrt(squares / count);
  const std::size_t mid = errors.size() / 2;
  std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(mid), errors.end());
  out.median_rad = errors[mid];
  if (errors.size() % 2 == 0) {
    out.median_rad = 0.5 * (out.median_rad + *std::max_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return out;
}

}  // namespace graph
}  // namespace rotkit
