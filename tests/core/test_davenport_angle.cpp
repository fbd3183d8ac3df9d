// davenport_from_quat (euler.h) and rotation_angle (distance.h), added for
// rotkit.Rotation's as_davenport and magnitude (issue 11): properties against
// independent references (euler_from_quat on basis axes, the composition of
// the elementary rotations, a long double angle).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/random.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace {

using Quat = Eigen::Quaterniond;
using Vec = Eigen::Vector3d;

Vec basis(int axis) {
  Vec v = Vec::Zero();
  v[axis] = 1;
  return v;
}

// The rotation of Davenport angles: extrinsic R = R3 R2 R1, intrinsic R1 R2 R3.
Quat from_davenport(const Vec& n1, const Vec& n2, const Vec& n3, const Vec& a, bool extrinsic) {
  const Quat q1 = so3::exp_quat(Vec(a[0] * n1)), q2 = so3::exp_quat(Vec(a[1] * n2)), q3 = so3::exp_quat(Vec(a[2] * n3));
  return extrinsic ? Quat(q3 * q2 * q1) : Quat(q1 * q2 * q3);
}

TEST(DavenportFromQuat, BasisAxesGiveEulerAngles) {
  std::mt19937_64 rng(1);
  for (const EulerSequence& seq : EulerSequence::all()) {
    for (int k = 0; k < 50; ++k) {
      const Quat q = uniform_rotation(rng);
      const EulerAngles<double> euler = euler_from_quat(q, seq, AngleUnit::radians, 1e-7);
      const EulerAngles<double> dav = davenport_from_quat(q, basis(seq.axes[0]), basis(seq.axes[1]),
                                                          basis(seq.axes[2]), !seq.intrinsic, 1e-7);
      EXPECT_EQ(dav.gimbal_lock, euler.gimbal_lock) << seq.name();
      for (int i = 0; i < 3; ++i) {
        // +-pi are the same angle
        EXPECT_NEAR(std::remainder(dav.angles[i] - euler.angles[i], 2 * M_PI), 0.0, 1e-12) << seq.name();
      }
    }
  }
}

TEST(DavenportFromQuat, ArbitraryAxesRoundTripAndRange) {
  std::mt19937_64 rng(2);
  const Vec n1 = Vec(1, 0, 0), n2 = Vec(0, 1, 0), n3 = Vec(1, 0, 1).normalized();  // lambda = pi / 4
  for (bool extrinsic : {true, false}) {
    for (int k = 0; k < 200; ++k) {
      const Quat q = uniform_rotation(rng);
      const EulerAngles<double> e = davenport_from_quat(q, n1, n2, n3, extrinsic, 1e-7);
      EXPECT_LT(geodesic_distance(q, from_davenport(n1, n2, n3, e.angles, extrinsic)), 1e-13);
      EXPECT_LE(std::abs(e.angles[0]), M_PI);
      EXPECT_LE(std::abs(e.angles[2]), M_PI);
    }
  }
}

TEST(DavenportFromQuat, GimbalLockSetsTheThirdAngleToZero) {
  const Vec n1 = Vec(1, 0, 0), n2 = Vec(0, 1, 0), n3 = Vec(1, 0, 1).normalized();
  const double lambda = M_PI / 4;
  for (bool extrinsic : {true, false}) {
    // second angle at its singular values -lambda and pi - lambda (extrinsic);
    // the intrinsic sequence reverses the axes, whose singular values mirror
    for (double second : {-lambda, M_PI - lambda, lambda, lambda - M_PI}) {
      const Quat q = from_davenport(n1, n2, n3, Vec(0.4, second, -0.3), extrinsic);
      const EulerAngles<double> e = davenport_from_quat(q, n1, n2, n3, extrinsic, 1e-7);
      if (!e.gimbal_lock) continue;  // not singular for this order
      EXPECT_EQ(e.angles[2], 0.0);
      EXPECT_LT(geodesic_distance(q, from_davenport(n1, n2, n3, e.angles, extrinsic)), 1e-12);
    }
  }
}

TEST(RotationAngle, MatchesALongDoubleReferenceAtEveryScale) {
  for (double angle : {0.0, 1e-300, 1e-12, 1e-6, 0.5, 2.0, M_PI - 1e-9, M_PI}) {
    const Vec axis = Vec(2, -3, 6) / 7;
    const Quat q = so3::exp_quat(Vec(angle * axis));
    // |v| in long double (its exponent range holds 1e-300 squared)
    const long double x = q.x(), y = q.y(), z = q.z(), w = q.w();
    const long double v = std::sqrt(x * x + y * y + z * z);
    const double reference = static_cast<double>(2 * std::atan2(v, std::fabs(w)));
    EXPECT_NEAR(rotation_angle(q), reference, 4e-16 * std::max(reference, 1e-300));
    EXPECT_EQ(rotation_angle(Quat(-q.coeffs())), rotation_angle(q));  // q and -q
    EXPECT_NEAR(rotation_angle(Quat(q.coeffs() * 1e200)), rotation_angle(q), 4e-16 * std::max(reference, 1e-300));
  }
}

}  // namespace
}  // namespace rotkit
