// Rotation between two central camera viewpoints from bearing-vector
// correspondences, through OpenGV (kept out of this header).
//
// Frames: source_i is a bearing vector in the SOURCE viewpoint (OpenGV's
// viewpoint 2), target_i the same scene point seen from the TARGET viewpoint
// (OpenGV's viewpoint 1). R maps source to target, target_i ~ R * source_i
// (+ t for the eigensolver): OpenGV's R12, "rotation from viewpoint 2 back to
// viewpoint 1". Inputs are normalized; zero or non-finite vectors throw.
#pragma once

#include <Eigen/Core>

#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {

/// Pure rotation between the viewpoints: OpenGV's
/// relative_pose::rotationOnly, Arun's SVD on the bearing vectors. Note that
/// OpenGV centers the bearing vectors before the SVD, so with noise its answer
/// differs (slightly) from Wahba's optimum (davenport_q_method on the same
/// vectors); both are exact on noise-free data. Unweighted: weights throw
/// InvalidInput. Needs >= 3 correspondences with a unique answer
/// (DegenerateInput otherwise). rmse is over |target_i - R source_i|.
FitResult bearing_rotation_only(PointsView source_bearings, PointsView target_bearings,
                                const FitOptions& options = {});

/// FitOptions' fields by inheritance, as every Options struct of
/// rotkit::estimate: weights (relative; inverse_variances is not used, the
/// eigensolver reports no covariance); estimate_translation and
/// degeneracy_tolerance do not apply (the translation direction is always
/// estimated; the local iteration has no degeneracy test). Validated by
/// bearing_eigensolver (InvalidInput naming the field).
struct EigensolverOptions : FitOptions {
  /// Starting rotation (source to target) of the local iteration.
  Eigen::Matrix3d initial_rotation = Eigen::Matrix3d::Identity();
  /// The smallest eigenvalue of M(R) has local minima a few degrees from the
  /// answer: from starts 3.4 degrees off, OpenGV's iteration stopped in one
  /// in 9 of 300 noise-free omnidirectional cases. The solve is repeated from
  /// initial_rotation * Exp(+-restart_radius_rad e_k) (k = x, y, z; 6 more
  /// starts) and the lowest minimum kept; that found all 9. 0 = one start.
  int restarts = 6;
  double restart_radius_rad = 0.1;
};

/// Rotation between two viewpoints that also translate: OpenGV's
/// relative_pose::eigensolver (Kneip and Lynen, "Direct optimization of
/// frame-to-frame rotation", ICCV 2013) minimizes the smallest eigenvalue of
/// M(R) = sum_i w_i (f1_i x R f2_i)(f1_i x R f2_i)^T, independent of the
/// translation. Local: start within ~30 degrees. The translation direction
/// (unit, in the target frame, scale unknown) is returned;
/// FitResult::epipolar_eigenvalues holds M's eigenvalues (descending; the
/// smallest is the residual), conditioning their ratio lambda2 / lambda1,
/// FitResult::starts the local starts run (iterations is 0: OpenGV does not
/// report it). Needs >= 5 correspondences.
FitResult bearing_eigensolver(PointsView source_bearings, PointsView target_bearings,
                              const EigensolverOptions& options = {});

}  // namespace estimate
}  // namespace rotkit
