// Interpolation in the rotation vectors of keyframe differences, as
// scipy.spatial.transform's Slerp and RotationSpline define it (behind
// rotkit.Slerp / rotkit.RotationSpline). Keyframes are unit quaternions in
// scalar-LAST rows (x, y, z, w: scipy's storage), n >= 2 of them at strictly
// increasing times; results keep the sign of the product q_k exp(r) (scipy
// does not canonicalize). The buffers are read in place (the Python front end
// passes numpy memory); the caller has checked shapes and times.
//
// Slerp: on segment k, q(t) = q_k exp(alpha r_k), r_k = log(q_k^-1 q_{k+1})
// (canonical cover, |r_k| <= pi), alpha = (t - t_k) / (t_{k+1} - t_k).
//
// RotationSpline (N. Mayorov, "Smooth attitude interpolation", scipy #10029):
// on segment k, q(t) = q_k exp(r(tau)), r(tau) = c3 tau^3 + c2 tau^2 + c1 tau,
// tau = t - t_k, a cubic per segment with r(dt_k) = r_k and a C2 angular rate
// omega = J_r(r) r'. The interior rates solve a block-tridiagonal system
// (block Thomas elimination) that is linear but for the angular acceleration's
// quadratic term, which is iterated (at most 10 times, to
// |delta| < 1e-9 (1 + |rate|), scipy's rule).
#pragma once

#include <cstddef>

#include <Eigen/Core>

namespace rotkit {

/// Coefficients of the quadratic term of the angular acceleration
///   d/dt (J_r(r)) r' = (r . r') (k1 (r x r') + k2 r x (r x r')) + k3 r' x (r x r'),
///   k1 = (2 (1 - cos t) - t sin t) / t^4,  k2 = (3 sin t - t cos t - 2 t) / t^5,
///   k3 = (t - sin t) / t^3  (t = |r|),
/// by their Taylor series below t = 2 (the closed forms cancel as t -> 0: k2
/// loses every digit near 1e-4), the closed forms above.
struct AccelerationCoefficients {
  double k1, k2, k3;
};
AccelerationCoefficients rotvec_acceleration_coefficients(double theta);

/// The quadratic term d/dt (J_r(r)) r' above.
Eigen::Vector3d rotvec_acceleration_term(const Eigen::Vector3d& r, const Eigen::Vector3d& r_dot);

/// r_k = log(q_k^-1 q_{k+1}) of consecutive keyframes, k < n - 1, into
/// (n - 1) rows of 3 (nothing for n < 2).
void keyframe_rotvecs(const double* keys_xyzw, std::size_t n, double* rotvecs);

/// Slerp at m times t (each within [t_0, t_{n-1}]; t_0 belongs to segment 0,
/// as scipy's searchsorted(side='left') - 1) into m scalar-last rows.
void slerp_evaluate(const double* times, const double* keys_xyzw, const double* rotvecs, std::size_t n,
                    const double* t, std::size_t m, double* out_xyzw);

/// RotationSpline's coefficients: (n - 1) blocks of 3 rows (c3, c2, c1) of 3,
/// as scipy's PPoly holds them. Throws InvalidInput for n < 2.
void rotvec_spline_fit(const double* times, const double* keys_xyzw, std::size_t n, double* coefficients);

/// RotationSpline at m times: order 0 the quaternions (m rows of 4, xyzw),
/// 1 the body angular rate J_r(r) r' (rad/s), 2 the angular acceleration
/// J_r(r) r'' + rotvec_acceleration_term(r, r') (m rows of 3). Segment k holds
/// t_k <= t < t_{k+1} (searchsorted side='right'); outside [t_0, t_{n-1}]
/// the first / last cubic extrapolates, as PPoly. Throws InvalidInput for an
/// order other than 0, 1, 2 or n < 2.
void rotvec_spline_evaluate(const double* times, const double* keys_xyzw, const double* coefficients, std::size_t n,
                            const double* t, std::size_t m, int order, double* out);

}  // namespace rotkit
