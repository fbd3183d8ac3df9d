// Random rotations and noise models, from a caller-seeded generator so that
// every experiment is reproducible (e.g. std::mt19937_64 rng(seed)).
//
// Noise is a right perturbation (CONVENTIONS.md): R_noisy = R exp(e), e in the
// body tangent space.
#pragma once

#include <cmath>
#include <random>

#include "rotkit/core/convert.h"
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

/// A tangent vector with i.i.d. N(0, sigma^2) components (sigma in radians per
/// axis): the isotropic Gaussian noise model, E|e|^2 = 3 sigma^2.
template <typename T = double, typename Rng>
Vector3<T> gaussian_tangent(double sigma_rad, Rng& rng) {
  std::normal_distribution<double> normal(0.0, sigma_rad);
  const double x = normal(rng), y = normal(rng), z = normal(rng);
  return Vector3<T>(T(x), T(y), T(z));
}

/// R exp(e), e isotropic Gaussian with per-axis sigma (radians).
template <typename T, typename Rng>
Quaternion<T> perturb_gaussian(const Quaternion<T>& q, double sigma_rad, Rng& rng) {
  return canonical(Quaternion<T>(q * so3::exp_quat(gaussian_tangent<T>(sigma_rad, rng))));
}

/// A tangent vector with a uniformly random axis and an angle uniform in
/// [0, max_angle_rad]: the bounded-angle noise model (no error ever exceeds
/// max_angle_rad; E[angle] = max/2).
template <typename T = double, typename Rng>
Vector3<T> bounded_tangent(double max_angle_rad, Rng& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d axis;
  do {
    axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  } while (axis.squaredNorm() < 1e-12);
  std::uniform_real_distribution<double> uniform(0.0, max_angle_rad);
  return (axis.normalized() * uniform(rng)).template cast<T>();
}

template <typename T, typename Rng>
Quaternion<T> perturb_bounded(const Quaternion<T>& q, double max_angle_rad, Rng& rng) {
  return canonical(Quaternion<T>(q * so3::exp_quat(bounded_tangent<T>(max_angle_rad, rng))));
}

}  // namespace rotkit
