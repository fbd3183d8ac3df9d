// Nonlinear refinement of a rotation fit with Ceres, from any closed form,
// with robust losses and the covariance from ceres::Covariance.
//
// Frames as everywhere in rotkit::estimate: target_i = R * source_i (+ t).
// The cost is sum_i rho(w_i |target_i - (R source_i + t)|^2) (residuals.h).
#pragma once

#include <string>

#include <Eigen/Core>

#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {

enum class LossKind { none, huber, cauchy, tukey, soft_l1, arctan };

/// A robust loss rho with its scale (in the units of the residual norm:
/// data units for points, ~radians for unit directions). Ceres' losses:
/// HuberLoss(scale), CauchyLoss(scale), TukeyLoss(scale), SoftLOneLoss(scale),
/// ArctanLoss(scale).
struct RobustLoss {
  LossKind kind = LossKind::none;
  double scale = 1.0;
};

/// Parses "none", "huber:SCALE", "cauchy:SCALE", "tukey:SCALE",
/// "soft_l1:SCALE", "arctan:SCALE"; throws InvalidInput otherwise (the scale
/// must be finite and > 0).
RobustLoss parse_robust_loss(const std::string& text);
const char* to_string(LossKind kind);

/// The rotation's parameterization during the solve.
enum class RotationManifold {
  /// rotkit::SO3Manifold: q * Exp(d), right perturbation (docs/conventions.md).
  so3_right,
  /// ceres::EigenQuaternionManifold: [cos|d|, sin|d| d/|d|] * q, left
  /// perturbation with a half-angle tangent; for comparison. Its covariance
  /// is converted to the right tangent: C_right = 4 R^T C_ceres R.
  ceres_eigen_quaternion,
};

struct RefineOptions {
  Weights weights;
  bool estimate_translation = true;
  /// Treat the columns as directions (normalized; no translation): Wahba's cost.
  bool directions = false;
  RobustLoss loss;
  RotationManifold manifold = RotationManifold::so3_right;
  int max_iterations = 100;
  double function_tolerance = 1e-15;
  double gradient_tolerance = 1e-15;
  double parameter_tolerance = 1e-14;
  /// A correspondence is an inlier when its residual norm sqrt(w)|r| is at
  /// most this; 0 means 3 x loss scale (the loss scale itself for Tukey,
  /// which gives zero weight beyond it). Reported for robust losses only.
  double inlier_threshold = 0.0;
  bool compute_covariance = true;
  double degeneracy_tolerance = 1e-7;
};

/// Refines `initial` (rotation, and translation when estimated) by
/// Levenberg-Marquardt. Reports iterations and converged (Ceres'
/// CONVERGENCE); covariance is ceres::Covariance's, 3x3 rad^2 in the right
/// tangent space, scaled by the residual variance over the inliers unless the
/// weights are inverse variances; singular values/conditioning are those of
/// the inliers' cross-covariance. Throws as the closed forms for bad input.
/// Scale-free: Ceres solves on centered data over a power of two near its
/// RMS spread, with weights over the largest (loss scales and the inlier
/// threshold are converted), so the squared residuals never under/overflow.
FitResult refine_rotation(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const FitResult& initial,
                          const RefineOptions& options = {});

/// Kabsch (or the q-method for directions) on all correspondences, then
/// refine_rotation. method = "ceres".
FitResult ceres_fit(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                    const RefineOptions& options = {});

}  // namespace estimate
}  // namespace rotkit
