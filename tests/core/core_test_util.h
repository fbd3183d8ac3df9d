// Shared helpers of the core tests: per-type tolerances, seeded samples over
// the hard regimes, and sign-agnostic comparisons of rotations.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/so3.h"
#include "rotkit/core/types.h"

namespace rotkit::test {

using ScalarTypes = ::testing::Types<float, double>;

/// k units of the scalar's machine epsilon: 2.2e-16 k for double, 1.2e-7 k
/// for float. Tolerances in the tests are written this way so that one test
/// body serves both types.
template <typename T>
T eps_tol(double k) {
  return static_cast<T>(k * static_cast<double>(epsilon<T>()));
}

/// Geodesic angle between two quaternions, computed in double whatever T is
/// (so that the measurement does not add T's rounding to the error).
template <typename T>
double angle_between(const Quaternion<T>& a, const Quaternion<T>& b) {
  const Eigen::Quaterniond ad = a.template cast<double>().normalized();
  const Eigen::Quaterniond bd = b.template cast<double>().normalized();
  const Eigen::Quaterniond d = ad.conjugate() * bd;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

/// Geodesic angle between two (nearly) rotation matrices via Shepperd's
/// quaternion in double.
template <typename T>
double angle_between(const Matrix3<T>& a, const Matrix3<T>& b) {
  const Eigen::Matrix3d rel = a.template cast<double>().transpose() * b.template cast<double>();
  return 2.0 * std::asin(std::min(1.0, (rel - Eigen::Matrix3d::Identity()).norm() / (2.0 * std::sqrt(2.0))));
}

/// q and -q are the same rotation: true when a is within tol of b or of -b.
template <typename T>
::testing::AssertionResult QuatNearEitherSign(const Quaternion<T>& a, const Quaternion<T>& b, double tol) {
  const double d = std::min((a.coeffs() - b.coeffs()).template cast<double>().norm(),
                            (a.coeffs() + b.coeffs()).template cast<double>().norm());
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "quaternions (w,x,y,z) (" << a.w() << ", " << a.x() << ", " << a.y()
                                       << ", " << a.z() << ") and (" << b.w() << ", " << b.x() << ", " << b.y()
                                       << ", " << b.z() << ") differ by " << d << " > " << tol;
}

/// The largest T not above pi: double(pi) is below pi, float(pi) is above it
/// (3.14159274), so for float this is the float just below.
template <typename T>
T largest_not_above_pi() {
  const T nearest = static_cast<T>(pi<double>());
  return static_cast<long double>(nearest) > 3.141592653589793238462643383279502884L
             ? std::nextafter(nearest, T(0))
             : nearest;
}

/// A rotation vector sample with a label for failure messages.
template <typename T>
struct RotvecSample {
  Vector3<T> w;
  std::string regime;
};

template <typename T>
Vector3<T> random_unit_vector(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  } while (v.norm() < 1e-3);
  return v.normalized().cast<T>();
}

/// Shrinks w by ulps until its computed norm is at most max_angle (a unit axis
/// times pi can have norm pi (1 + eps), an angle beyond pi).
template <typename T>
Vector3<T> clamp_angle(Vector3<T> w, T max_angle) {
  while (w.norm() > max_angle) w *= T(1) - epsilon<T>();
  return w;
}

/// Rotation vectors across every regime the conventions name: identity, near
/// identity (1e-8, 1e-12), small, random angles in [0, pi], near pi
/// (pi - 1e-6, pi - 1e-12) and exactly pi (the representable value nearest
/// below pi in T; for float that is pi - 8.7e-8), along coordinate axes and
/// random axes. `random_count` extra uniformly distributed rotations are
/// appended. Seeded: every run sees the same samples.
template <typename T>
std::vector<RotvecSample<T>> rotvec_samples(int random_count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<RotvecSample<T>> out;
  out.push_back({Vector3<T>::Zero(), "identity"});
  const T pi_below = largest_not_above_pi<T>();
  const std::vector<std::pair<double, std::string>> angles = {
      {1e-12, "near identity 1e-12"}, {1e-8, "near identity 1e-8"},   {1e-4, "small 1e-4"},
      {1e-2, "small 1e-2"},           {0.5, "0.5"},                   {2.0, "2.0"},
      {pi<double>() - 1e-6, "pi - 1e-6"}, {pi<double>() - 1e-12, "pi - 1e-12"}};
  std::vector<Vector3<T>> axes = {Vector3<T>::UnitX(), Vector3<T>::UnitY(), Vector3<T>::UnitZ(),
                                  Vector3<T>(T(-1), T(0), T(0))};
  for (int k = 0; k < 6; ++k) axes.push_back(random_unit_vector<T>(rng));
  for (const auto& axis : axes) {
    for (const auto& [angle, name] : angles) {
      T a = static_cast<T>(angle);
      if (a > pi_below) a = pi_below;  // float: pi - 1e-12 rounds to pi
      out.push_back({clamp_angle(Vector3<T>(axis * a), pi_below), name});
    }
    out.push_back({clamp_angle(Vector3<T>(axis * pi_below), pi_below), "exactly pi"});
  }
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int k = 0; k < random_count; ++k) {
    // Angle density of the Haar measure, (1 - cos theta) / pi, by rejection.
    double theta;
    do {
      theta = pi<double>() * uniform(rng);
    } while (uniform(rng) * 2.0 > 1.0 - std::cos(theta));
    T a = static_cast<T>(theta);
    if (a > pi_below) a = pi_below;
    out.push_back({clamp_angle(Vector3<T>(random_unit_vector<T>(rng) * a), pi_below), "random"});
  }
  return out;
}

/// Uniform random unit quaternions in double (Shoemake), independent of
/// rotkit's random.h so that the tests of random.h do not test themselves.
inline Eigen::Quaterniond independent_uniform_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector4d v;
  do {
    v = Eigen::Vector4d(normal(rng), normal(rng), normal(rng), normal(rng));
  } while (v.norm() < 1e-6);
  v.normalize();
  return Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
}

template <typename T>
std::vector<Quaternion<T>> random_quats(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Quaternion<T>> out;
  for (int k = 0; k < count; ++k) out.push_back(independent_uniform_quat(rng).cast<T>().normalized());
  return out;
}

}  // namespace rotkit::test
