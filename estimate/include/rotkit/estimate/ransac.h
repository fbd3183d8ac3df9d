// Outlier-robust fits by RANSAC through OpenGV's sample-consensus machinery,
// each followed by a closed-form least-squares fit on the inliers.
//
// Frames as everywhere in rotkit::estimate: target_i = R * source_i (+ t).
#pragma once

#include <Eigen/Core>

#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {

/// FitOptions' fields by inheritance, as every Options struct of
/// rotkit::estimate: estimate_translation (point clouds only: with
/// translation, OpenGV's PointCloudSacProblem, 3-point samples, threept_arun;
/// without, rotkit's 2-vector problem about the origin on the same machinery)
/// and degeneracy_tolerance (of the final fits). RANSAC is unweighted:
/// weights must be empty. Validated by the functions below (InvalidInput
/// naming the field).
struct RansacOptions : FitOptions {
  /// Inlier test. Point clouds: |target_i - (R source_i + t)| <= threshold,
  /// in the units of the data. Rotation-only bearings: the angle between
  /// target_i and R source_i <= threshold, in radians.
  double threshold = 0.01;
  int max_iterations = 1000;
  /// Stop when the chance of having drawn an all-inlier sample reaches this.
  double probability = 0.99;
  /// Seed of OpenGV's sample generator (std::mt19937): runs are repeatable.
  unsigned seed = 12345;
  /// After consensus: Kabsch on the inliers, re-select the inliers with the
  /// refined model, repeated until the set no longer changes (at most 10).
  bool refine = true;
};

/// RANSAC on corresponding 3-D points. The result's inliers are the final
/// inlier set, rmse is over it, covariance/singular values are those of the
/// Kabsch fit on it, iterations is RANSAC's count and converged says whether
/// the probability target was met before max_iterations. Throws
/// DegenerateInput when no consensus of a unique rotation exists.
/// Scale-free: the consensus runs on centered data over a power of two near
/// its RMS spread (threshold converted), the final fits on the data.
FitResult ransac_point_cloud(PointsView source, PointsView target,
                             const RansacOptions& options = {});

/// RANSAC on bearing vectors of a purely rotating camera: OpenGV's
/// RotationOnlySacProblem (2-vector samples; its score 1 - cos(angle) is fed
/// the threshold 1 - cos(threshold)). Refined with the q-method on the
/// inlier directions.
FitResult ransac_rotation_only(PointsView source_bearings, PointsView target_bearings,
                               const RansacOptions& options = {});

}  // namespace estimate
}  // namespace rotkit
