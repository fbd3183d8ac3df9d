// Wahba's problem: the attitude from vector observations.
//
// Every function returns R mapping SOURCE directions to TARGET directions,
//     target_i = R * source_i,
// minimizing sum_i w_i |target_i - R source_i|^2 over rotations. In attitude
// terms (Shuster and Oh 1981) source = reference vectors r_i, target = body
// measurements b_i and R = A, the attitude matrix, in the Hamilton convention
// (rotkit's; Shuster writes JPL quaternions, whose K has the opposite sign of
// z below). The inputs are normalized; a zero vector throws InvalidInput.
//
// Shared construction: the attitude profile matrix B = sum_i w_i t_i s_i^T and
// Davenport's symmetric traceless 4x4 matrix, for q = (w, x, y, z),
//     K = [ tr B          z^T              ]    z = vee(B - B^T)
//         [ z      B + B^T - tr(B) I       ],
// whose largest eigenvalue lambda_max is the maximum of tr(R^T B) and whose
// eigenvector is q. The result's covariance is Shuster's
//     P = (sum_i sigma_i^-2 (I - s_i s_i^T))^-1     (right tangent space)
// (see attitude_covariance), scaled by the residual variance unless the
// weights are inverse variances.
//
// Scale-free: vectors of any length (1e-300 .. 1e300) are normalized
// without squaring them, and the weights are divided by (a power of two
// near) the largest, so that w and c w give the same rotation.
//
// Errors: DegenerateInput for fewer than 2 non-parallel directions (the
// rotation is not unique); InvalidInput for NaN/Inf, zero vectors and bad
// weights. FitOptions::estimate_translation is ignored (never estimated).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {

/// Davenport's q-method (1968): q = eigenvector of K's largest eigenvalue
/// (SelfAdjointEigenSolver). The reference solution: robust at every angle.
FitResult davenport_q_method(PointsView source, PointsView target,
                             const FitOptions& options = {});

struct QuestOptions : FitOptions {
  /// Iterations on the characteristic equation (Halley's, from lambda = sum w,
  /// an upper bound, where it converges monotonically; the name is QUEST's
  /// classic Newton iteration, kept for the API).
  int max_newton_iterations = 20;
};

/// QUEST (Shuster and Oh, "Three-axis attitude determination from vector
/// observations", J. Guidance 1981): lambda_max as the largest root of the
/// characteristic equation of K, from Shuster's start sum w, by Halley's
/// method (cubic where Shuster's Newton is quadratic: one step on ordinary
/// data, stopped when the error bound 6 e^3 / gap^2 of the step proves
/// convergence, gap = K's eigen-gap 2 (s2 + d s3) from B's closed-form
/// singular values), safeguarded by bisection on [0, sum w]; then
/// q = (gamma, x) with gamma = det(rho I - S),
/// x = adj(rho I - S) z, rho = lambda + tr B (the adjugate form, no division).
/// Cheng and Shuster ("Robustness and accuracy of the QUEST algorithm",
/// AAS 2007) show the classic Gibbs-vector form loses precision as gamma -> 0
/// (rotation angle -> pi). Shuster's method of sequential rotations solves in
/// the one of four frames (identity, pi about x, y, z) with the largest
/// |gamma|; those four (gamma, x) are the columns of adj(lambda I - K), so
/// rotkit takes the column with the largest diagonal entry directly (the
/// same vector, no second solve and no rotation back).
///
/// Ill-conditioning fallback: the characteristic polynomial evaluated in
/// the power basis puts the root off by ~eps lambda^2 / gap and q by
/// ~eps / conditioning^2 rad (2e-5 rad on two pairs weighted 1e6 : 1), where
/// an eigensolver is off by eps / conditioning. Below conditioning 1e-2
/// (FitResult::conditioning: a small eigen-gap against lambda_max, e.g.
/// extreme weight ratios or nearly parallel pairs) QUEST returns the
/// q-method's eigenvector (SelfAdjointEigenSolver) with iterations = 0;
/// ordinary data keeps the Newton iteration and its speed.
FitResult quest(PointsView source, PointsView target, const QuestOptions& options = {});

/// Markley, "Attitude determination using vector observations and the
/// singular value decomposition", J. Astronaut. Sci. 36(3) 1988:
/// B = U S V^T, R = U diag(1, 1, det U det V) V^T.
FitResult wahba_svd(PointsView source, PointsView target,
                    const FitOptions& options = {});

/// FLAE: Wu, Zhou, Fourati, Li, Liu, "Fast linear quaternion attitude
/// estimator using vector observations", IEEE T-ASE 15(1) 2018: lambda_max
/// from the analytic roots of the characteristic quartic
///     lambda^4 + tau1 lambda^2 + tau2 lambda + tau3 = 0,
///     tau1 = -2 ||B||_F^2, tau2 = -8 det B, tau3 = det K,
/// (Ferrari's resolvent cubic, solved in trigonometric form because all four
/// roots are real), one Newton polish, then q as the null vector of K - lambda I.
/// Below conditioning 1e-2 the q-method's eigenvector, as QUEST (same reason).
FitResult flae(PointsView source, PointsView target, const FitOptions& options = {});

/// Shuster's attitude covariance for unit source directions s_i with
/// measurement noise sigma_i (radians, one per observation):
///     P = (sum_i sigma_i^-2 (I - s_i s_i^T))^-1,   3x3, rad^2,
/// in the right tangent space (R_true = R exp(e), P = E[e e^T]). Throws
/// DegenerateInput when the directions are all parallel (P unbounded).
Eigen::Matrix3d attitude_covariance(PointsView source_directions, const std::vector<double>& sigmas_rad);

}  // namespace estimate
}  // namespace rotkit
