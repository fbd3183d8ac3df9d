// Nonlinear refinement of a rotation fit with Ceres, from any closed form,
// with robust losses and the covariance from ceres::Covariance.
//
// Frames as everywhere in rotkit::estimate: target_i = R * source_i (+ t).
// The cost is sum_i rho(w_i |target_i - (R source_i + t)|^2) (residuals.h).
#pragma once

#include <Eigen/Core>

#include "rotkit/core/robust_loss.h"
#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {

/// The rotation's parameterization during the solve.
enum class RotationManifold {
  /// rotkit::SO3Manifold: q * Exp(d), right perturbation (docs/conventions.md).
  so3_right,
  /// ceres::EigenQuaternionManifold: [cos|d|, sin|d| d/|d|] * q, left
  /// perturbation with a half-angle tangent; for comparison. Its covariance
  /// is converted to the right tangent: C_right = 4 R^T C_ceres R.
  ceres_eigen_quaternion,
};

/// FitOptions' fields (weights, estimate_translation, degeneracy_tolerance)
/// by inheritance, as every Options struct of rotkit::estimate; validated by
/// refine_rotation (InvalidInput naming the field).
struct RefineOptions : FitOptions {
  /// Treat the columns as directions (normalized; no translation): Wahba's cost.
  bool directions = false;
  /// The robust loss (rotkit::RobustLoss, core/robust_loss.h: every core
  /// loss; parse "NAME:SCALE" with rotkit::parse_robust_loss), its scale in
  /// the units of the residual norm sqrt(w)|r| (data units for points,
  /// ~radians for unit directions). Applied through rotkit::make_ceres_loss
  /// (core/ceres_loss.h): huber, cauchy, tukey and soft_l1 are Ceres'
  /// HuberLoss(c), CauchyLoss(c), TukeyLoss(c), SoftLOneLoss(c); note that
  /// arctan:c is ceres::ArctanLoss(c^2), since the scale is a residual norm
  /// like every other loss (before rotkit 14, estimate's arctan:c was
  /// ArctanLoss(c)); geman-mcclure and tls have no Ceres counterpart and use
  /// rotkit's rho.
  RobustLoss loss;
  RotationManifold manifold = RotationManifold::so3_right;
  int max_iterations = 100;
  double function_tolerance = 1e-15;
  double gradient_tolerance = 1e-15;
  double parameter_tolerance = 1e-14;
  /// A correspondence is an inlier when its residual norm sqrt(w)|r| is at
  /// most this; 0 means 3 x loss scale (the loss scale itself for Tukey and
  /// tls, which give zero weight beyond it). Reported for robust losses only.
  double inlier_threshold = 0.0;
  bool compute_covariance = true;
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
FitResult refine_rotation(PointsView source, PointsView target, const FitResult& initial,
                          const RefineOptions& options = {});

/// Kabsch (or the q-method for directions) on all correspondences, then
/// refine_rotation. method = "ceres".
FitResult ceres_fit(PointsView source, PointsView target,
                    const RefineOptions& options = {});

}  // namespace estimate
}  // namespace rotkit
