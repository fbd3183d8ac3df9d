// OpenGV's rotationOnly and eigensolver behind rotkit's types.
#include "rotkit/estimate/bearing.h"

#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/relative_pose/CentralRelativeWeightingAdapter.hpp>
#include <opengv/relative_pose/methods.hpp>

#include <algorithm>
#include <cmath>

#include "fit_detail.h"
#include "opengv_adapters.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/so3.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {

FitResult bearing_rotation_only(PointsView source_bearings, PointsView target_bearings,
                                const FitOptions& options) {
  detail::check_inputs(source_bearings, target_bearings, options.weights, "rotation-only");
  detail::check_fit_options(options, "rotation-only");
  if (!options.weights.values.empty()) {
    throw InvalidInput("rotation-only: OpenGV's rotationOnly is unweighted; use davenport_q_method for weights");
  }
  if (source_bearings.cols() < 3) {
    throw DegenerateInput("rotation-only: OpenGV's rotationOnly needs at least 3 bearing vectors");
  }
  // Viewpoint 1 = target, viewpoint 2 = source: OpenGV returns R12 with f1 ~ R12 f2.
  const opengv::bearingVectors_t f1 = detail::to_bearings(target_bearings, "target");
  const opengv::bearingVectors_t f2 = detail::to_bearings(source_bearings, "source");
  // OpenGV centers the bearings (Arun on the centered sets): condition on those.
  Eigen::Matrix3Xd s(3, f2.size()), t(3, f1.size());
  for (std::size_t i = 0; i < f1.size(); ++i) {
    s.col(static_cast<Eigen::Index>(i)) = f2[i];
    t.col(static_cast<Eigen::Index>(i)) = f1[i];
  }
  const detail::Moments centered = detail::accumulate(s, t, options.weights, true);
  FitResult result;
  result.method = "rotation-only";
  detail::set_conditioning(detail::fast_singular_values(centered.cross), centered.cross.determinant(), centered, options,
                           "rotation-only: the centered bearing vectors do not fix a unique rotation", &result);
  const opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2);
  detail::set_rotation(Eigen::Matrix3d(opengv::relative_pose::rotationOnly(adapter)), &result);
  const detail::Moments about_origin = detail::accumulate_directions(s, t, options.weights);
  detail::direction_statistics(s, t, about_origin, options, &result);
  return result;
}

FitResult bearing_eigensolver(PointsView source_bearings, PointsView target_bearings,
                              const EigensolverOptions& options) {
  detail::check_inputs(source_bearings, target_bearings, options.weights, "eigensolver");
  if (source_bearings.cols() < 5) {
    throw DegenerateInput("eigensolver: needs at least 5 bearing-vector correspondences");
  }
  if (!is_rotation(options.initial_rotation)) throw InvalidInput("eigensolver: initial_rotation is not a rotation");
  const opengv::bearingVectors_t f1 = detail::to_bearings(target_bearings, "target");
  const opengv::bearingVectors_t f2 = detail::to_bearings(source_bearings, "source");
  // Weights over their largest (the answer does not change; M's entries
  // sum w |f1 x R f2|^2 would overflow for weights ~1e300).
  std::vector<double> weights = options.weights.values;
  if (weights.empty()) weights.assign(f1.size(), 1.0);
  const double largest = *std::max_element(weights.begin(), weights.end());
  for (double& w : weights) w /= largest;
  if (options.restarts < 0 || options.restarts > 6) throw InvalidInput("eigensolver: restarts must be 0 to 6");
  if (!(std::isfinite(options.restart_radius_rad) && options.restart_radius_rad > 0.0)) {
    throw InvalidInput("eigensolver: restart_radius_rad must be finite and > 0");
  }
  const opengv::relative_pose::CentralRelativeWeightingAdapter adapter(f1, f2, weights, options.initial_rotation);
  // The overload with an output starts from output.rotation (not the
  // adapter's R12, which only the output-less overloads read), and leaves
  // its answer there (it also returns it).
  const auto solve_from = [&](const Eigen::Matrix3d& start) {
    opengv::eigensolverOutput_t out;
    out.rotation = start;
    opengv::relative_pose::eigensolver(adapter, out, true);
    return out;
  };
  const auto finite = [](const opengv::eigensolverOutput_t& o) {
    return o.rotation.allFinite() && o.eigenvalues.allFinite();
  };
  opengv::eigensolverOutput_t output = solve_from(options.initial_rotation);
  for (int k = 0; k < options.restarts; ++k) {
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    offset(k / 2) = (k % 2 ? -1.0 : 1.0) * options.restart_radius_rad;
    const opengv::eigensolverOutput_t other = solve_from(options.initial_rotation * so3::exp(offset));
    if (finite(other) && (!finite(output) || other.eigenvalues.minCoeff() < output.eigenvalues.minCoeff())) {
      output = other;
    }
  }
  FitResult result;
  result.method = "eigensolver";
  if (!finite(output)) throw DegenerateInput("eigensolver: OpenGV returned a non-finite rotation");
  detail::set_rotation(Eigen::Matrix3d(closest_rotation(Eigen::Matrix3d(output.rotation))), &result);
  const Eigen::Vector3d ev = output.eigenvalues;
  Eigen::Vector3d sorted = ev;
  std::sort(sorted.data(), sorted.data() + 3, [](double a, double b) { return a > b; });
  result.epipolar_eigenvalues = sorted;
  result.conditioning = sorted(0) > 0.0 ? sorted(1) / sorted(0) : 0.0;
  result.has_translation = true;
  result.translation = output.translation.normalized();
  // rmse of the epipolar residual: lambda_min = sum_i w_i (t . (f1_i x R f2_i))^2 / (weights).
  double w_sum = 0.0;
  for (double w : weights) w_sum += w;
  result.rmse = std::sqrt(std::max(sorted(2), 0.0) / w_sum);
  result.starts = 1 + options.restarts;
  result.iterations = 0;  // OpenGV does not report its iteration count
  result.converged = true;
  return result;
}

}  // namespace estimate
}  // namespace rotkit
