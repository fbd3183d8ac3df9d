// Rotation (and translation, scale) between two corresponding point sets.
//
// Every function returns R mapping SOURCE to TARGET:
//     target_i = R * source_i + t          (kabsch, horn)
//     target_i = c * R * source_i + t      (umeyama)
// with `source` and `target` 3xN, column i of one corresponding to column i of
// the other. With FitOptions::estimate_translation = false, t = 0 and the
// points are vectors about the origin. All weighted (FitOptions::weights), all
// det(R) = +1.
//
// Scale-free: the moments are taken about the heaviest point and divided by
// powers of two near the RMS spreads and the largest weight (fit_detail.h),
// so point sets anywhere in double's range (1e-300 .. 1e300, as long as the
// differences of coordinates are finite) give the rotation of scale 1, and
// weights w and c w the same fit.
//
// Errors: InvalidInput for mismatched sizes, NaN/Inf coordinates, bad weights,
// coordinates whose differences overflow;
// DegenerateInput when the rotation is not unique: fewer than 3 non-collinear
// points with translation (2 non-parallel vectors without), or an improper
// best fit whose rotation is ambiguous. A planar point set is accepted and
// reported (FitResult::coplanar), as is a set for which a reflection would fit
// better (FitResult::reflection_fits_better).
#pragma once

#include <Eigen/Core>

#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {

/// Kabsch (1976, 1978): R from the SVD of the weighted cross-covariance
/// B = U S V^T as R = U diag(1, 1, det(U V^T)) V^T, the reflection-safe form.
FitResult kabsch(PointsView source, PointsView target, const FitOptions& options = {});

/// Horn, "Closed-form solution of absolute orientation using unit
/// quaternions", JOSA A 4(4) 1987: q is the eigenvector of the largest
/// eigenvalue of the symmetric 4x4 matrix N built from the cross-covariance
/// (Horn Sec. 4.A). Never returns a reflection: unit quaternions are rotations.
FitResult horn(PointsView source, PointsView target, const FitOptions& options = {});

/// Umeyama, "Least-squares estimation of transformation parameters between
/// two point patterns", PAMI 13(4) 1991: rotation, translation and scale
/// c minimizing sum_i w_i |target_i - (c R source_i + t)|^2 (Eqs. 40-42).
FitResult umeyama(PointsView source, PointsView target, const FitOptions& options = {});

}  // namespace estimate
}  // namespace rotkit
