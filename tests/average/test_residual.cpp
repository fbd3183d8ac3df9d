// The averaging module's inner residual log(m^-1 q) (a rational atan on
// [0, 66.8 deg], so3::log_quat beyond) against core's log_quat and a long
// double reference, over every angle including the switch point.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../../average/src/mean_internal.h"
#include "rotkit/core/core.h"

namespace {

// Rotation vector of d in long double: 2 atan2(|v|, |w|) v / |v|.
Eigen::Vector3d reference_log(const Eigen::Quaterniond& d) {
  const long double x = d.x(), y = d.y(), z = d.z(), w = d.w();
  const long double s = std::sqrt(x * x + y * y + z * z);
  if (s == 0) return Eigen::Vector3d::Zero();
  const long double sign = w < 0 ? -1.0L : 1.0L;
  const long double k = sign * 2.0L * std::atan2(s, std::fabs(w)) / s;
  return Eigen::Vector3d(static_cast<double>(k * x), static_cast<double>(k * y), static_cast<double>(k * z));
}

TEST(Residual, MatchesLogQuatAtEveryAngle) {
  std::mt19937_64 rng(51);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const Eigen::Quaterniond m = rotkit::uniform_rotation(rng);
    // Angles spread over [0, pi], dense near 0, near the 66.8 deg switch and near pi.
    double theta;
    switch (i % 4) {
      case 0: theta = std::uniform_real_distribution<double>(0, M_PI)(rng); break;
      case 1: theta = std::pow(10.0, std::uniform_real_distribution<double>(-12, 0)(rng)); break;
      case 2: theta = 2 * std::atan(0.66) + std::uniform_real_distribution<double>(-1e-6, 1e-6)(rng); break;
      default: theta = M_PI - std::pow(10.0, std::uniform_real_distribution<double>(-9, 0)(rng)); break;
    }
    const Eigen::Vector3d axis = rotkit::gaussian_tangent(1.0, rng).normalized();
    Eigen::Quaterniond q = m * rotkit::so3::exp_quat(Eigen::Vector3d(theta * axis));
    if (i % 3 == 0) q.coeffs() = -q.coeffs();  // the sign of the sample must not matter
    const Eigen::Vector3d fast = rotkit::average::detail::residual(m.conjugate(), q);
    const Eigen::Vector3d ref = reference_log(Eigen::Quaterniond(m.conjugate() * q));
    const double err = (fast - ref).norm() / std::max(ref.norm(), 1e-300);
    worst = std::max(worst, err);
    ASSERT_LT(err, 4e-15) << "theta " << theta;
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
  // Exactly the identity.
  EXPECT_EQ(rotkit::average::detail::residual(Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()).norm(), 0.0);
}

}  // namespace
