// Random rotations and noise models, from a caller-seeded generator so that
// every experiment is reproducible (e.g. std::mt19937_64 rng(seed)).
//
// Noise is a right perturbation (docs/conventions.md): R_noisy = R exp(e), e in the
// body tangent space.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/so3.h"

namespace rotkit {

/// Uniform (Haar) random rotation, Shoemake, "Uniform random rotations",
/// Graphics Gems III (1992): q = (sqrt(1-u1) sin 2pi u2, sqrt(1-u1) cos 2pi u2,
/// sqrt(u1) sin 2pi u3, sqrt(u1) cos 2pi u3).
template <typename T = double, typename Rng>
Quaternion<T> uniform_rotation(Rng& rng) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double u1 = uniform(rng), u2 = uniform(rng), u3 = uniform(rng);
  const double two_pi = 2.0 * pi<double>();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const Quaternion<double> q(b * std::cos(two_pi * u3), a * std::sin(two_pi * u2),
                             a * std::cos(two_pi * u2), b * std::sin(two_pi * u3));
  return canonical(Quaternion<T>(q.normalized().template cast<T>()));
}

namespace detail {
inline void check_noise_scale(double value, const char* what) {
  if (!(value >= 0) || !std::isfinite(value)) {
    throw InvalidInput(std::string(what) + " must be finite and >= 0, not " + format_number(value));
  }
}
}  // namespace detail

/// A tangent vector with i.i.d. N(0, sigma^2) components (sigma in radians per
/// axis): the isotropic Gaussian noise model, E|e|^2 = 3 sigma^2. Drawn as
/// sigma * N(0, 1) (the same numbers as std::normal_distribution(0, sigma)),
/// so sigma = 0 gives exactly 0. Throws InvalidInput for a negative or
/// non-finite sigma, or when sigma is so large (near the largest double)
/// that a sample overflows.
template <typename T = double, typename Rng>
Vector3<T> gaussian_tangent(double sigma_rad, Rng& rng) {
  detail::check_noise_scale(sigma_rad, "gaussian_tangent: sigma_rad");
  std::normal_distribution<double> normal(0.0, 1.0);
  const double x = sigma_rad * normal(rng), y = sigma_rad * normal(rng), z = sigma_rad * normal(rng);
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
    throw InvalidInput("gaussian_tangent: sigma_rad " + format_number(sigma_rad) + " makes a sample overflow");
  }
  return Vector3<T>(T(x), T(y), T(z));
}

/// R exp(e), e isotropic Gaussian with per-axis sigma (radians). Any finite
/// sigma >= 0 gives a unit quaternion (exp of a tangent of any finite norm is
/// a rotation, see so3::exp_quat). The draws are those of gaussian_tangent
/// (same generator stream), so that results are reproducible across the
/// two; where sigma * z overflows (sigma near the largest double) the
/// rotation is still exp(sigma z): the half angle sigma |z| / 2 is formed as
/// 2^m u with u finite and its sine and cosine taken by m angle doublings
/// (the angle modulo 2 pi of such a sample is rounding noise either way; its
/// distribution, the push-forward of the Gaussian, is the same as for every
/// other large sigma: axis uniform, angle uniform in [0, pi]). Throws
/// InvalidInput for a negative or non-finite sigma.
template <typename T, typename Rng>
Quaternion<T> perturb_gaussian(const Quaternion<T>& q, double sigma_rad, Rng& rng) {
  detail::check_noise_scale(sigma_rad, "perturb_gaussian: sigma_rad");
  std::normal_distribution<double> normal(0.0, 1.0);
  // Sequenced declarations (not constructor arguments, whose evaluation
  // order is unspecified): the same draws, in the same order, as gaussian_tangent.
  const double z_x = normal(rng), z_y = normal(rng), z_z = normal(rng);
  const Eigen::Vector3d z(z_x, z_y, z_z);
  const Eigen::Vector3d e = sigma_rad * z;
  if (e.allFinite()) return canonical(Quaternion<T>(q * so3::exp_quat(Eigen::Vector3d(e)).template cast<T>()));
  const double z_norm = z.norm();  // > 1 here, as sigma_rad * |z_i| overflowed
  double u = 0.5 * sigma_rad;
  int doublings = 0;
  while (!std::isfinite(u * z_norm)) {
    u *= 0.5;
    ++doublings;
  }
  u *= z_norm;
  double c = std::cos(u), s = std::sin(u);
  for (int k = 0; k < doublings; ++k) {
    const double c2 = c * c - s * s, s2 = 2 * s * c;
    const double n = std::hypot(c2, s2);
    c = c2 / n;
    s = s2 / n;
  }
  const Eigen::Vector3d axis = z / z_norm;
  const Quaternion<double> step(c, s * axis.x(), s * axis.y(), s * axis.z());
  return canonical(Quaternion<T>(q * step.template cast<T>()));
}

/// A tangent vector with a uniformly random axis and an angle uniform in
/// [0, max_angle_rad]: the bounded-angle noise model (no error ever exceeds
/// max_angle_rad; E[angle] = max/2). Any finite max_angle_rad >= 0 (its
/// exp is then a unit rotation, see so3::exp_quat); InvalidInput otherwise.
template <typename T = double, typename Rng>
Vector3<T> bounded_tangent(double max_angle_rad, Rng& rng) {
  detail::check_noise_scale(max_angle_rad, "bounded_tangent: max_angle_rad");
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d axis;
  do {
    axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  } while (axis.squaredNorm() < 1e-12);
  // u * max rather than uniform_real_distribution(0, max): the same numbers,
  // and also defined for max = 0.
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  return (axis.normalized() * (uniform(rng) * max_angle_rad)).template cast<T>();
}

template <typename T, typename Rng>
Quaternion<T> perturb_bounded(const Quaternion<T>& q, double max_angle_rad, Rng& rng) {
  return canonical(Quaternion<T>(q * so3::exp_quat(bounded_tangent<T>(max_angle_rad, rng))));
}

}  // namespace rotkit
