// vector_attitude.h: direction statistics of raw sensor readings, the
// two-vector (gravity + magnetic field) attitude with Shuster's covariance,
// the calibration of a world reference from a known attitude, and the
// attitude error against a reference with its prediction.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "rotkit/core/core.h"
#include "rotkit/estimate/vector_attitude.h"
#include "rotkit/estimate/wahba.h"
#include "test_util.h"

namespace est = rotkit::estimate;

namespace {

// A unit vector turned by a small random angle: Exp of a tangent vector with
// N(0, sigma^2) components on the two axes perpendicular to `u`.
Eigen::Vector3d perturbed(const Eigen::Vector3d& u, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, sigma);
  const Eigen::Vector3d a = u.unitOrthogonal(), b = u.cross(a);
  return rotkit::so3::exp(Eigen::Vector3d(normal(rng) * a + normal(rng) * b)) * u;
}

std::vector<Eigen::Vector3d> readings(const Eigen::Vector3d& u, double sigma, double length, int n,
                                      std::mt19937_64& rng) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) out.push_back(length * perturbed(u, sigma, rng));
  return out;
}

const Eigen::Vector3d kUp(0, 0, 1);
const Eigen::Vector3d kField = Eigen::Vector3d(0.4, 0.1, -0.9).normalized();

}  // namespace

TEST(DirectionStatistics, MeanAndNoiseOfNoisyReadings) {
  std::mt19937_64 rng(71);
  const Eigen::Vector3d u = Eigen::Vector3d(1, -2, 0.5).normalized();
  for (double length : {9.81, 1e-300, 1e300}) {
    const est::DirectionStatistics s = est::direction_statistics(readings(u, 0.01, length, 4000, rng));
    EXPECT_EQ(s.count, 4000u);
    EXPECT_TRUE(s.has_direction());
    EXPECT_NEAR(s.mean.norm(), 1.0, 1e-15);
    // The mean of 4000 readings is off by ~sigma / sqrt(n) = 1.6e-4 rad.
    EXPECT_LT(std::acos(std::min(1.0, s.mean.dot(u))), 1e-3) << length;
    EXPECT_NEAR(s.sigma_rad / 0.01, 1.0, 0.05) << length;
  }
}

TEST(DirectionStatistics, ZeroNonFiniteAndCancellingReadingsHaveNoDirection) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(est::direction_statistics({}).has_direction());
  const est::DirectionStatistics zeros = est::direction_statistics({Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  EXPECT_FALSE(zeros.has_direction());
  EXPECT_EQ(zeros.count, 0u);
  EXPECT_EQ(zeros.sigma_rad, 0.0);
  const est::DirectionStatistics cancel = est::direction_statistics({kUp, -kUp});
  EXPECT_FALSE(cancel.has_direction());
  EXPECT_EQ(cancel.count, 2u);
  // Zero and NaN readings are left out; the rest decide.
  const est::DirectionStatistics mixed =
      est::direction_statistics({Eigen::Vector3d(0, 0, 5), Eigen::Vector3d::Zero(), Eigen::Vector3d(nan, 0, 1),
                                 Eigen::Vector3d(0, 0, 2)});
  EXPECT_EQ(mixed.count, 2u);
  EXPECT_EQ(mixed.mean, kUp);
  EXPECT_EQ(mixed.sigma_rad, 0.0);
}

TEST(ImuAttitude, RecoversTheAttitudeWithShustersCovariance) {
  std::mt19937_64 rng(72);
  const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(0.3, -0.5, 1.2));  // world = R body
  const double sigma_acc = 0.02, sigma_mag = 0.05;
  const est::DirectionStatistics acc =
      est::direction_statistics(readings(truth.transpose() * kUp, sigma_acc, 9.81, 500, rng));
  const est::DirectionStatistics mag =
      est::direction_statistics(readings(truth.transpose() * kField, sigma_mag, 48.0, 500, rng));
  const est::ImuAttitude a = est::imu_attitude(acc, mag, kUp, kField);
  ASSERT_TRUE(a.available) << a.unavailable_reason;
  rotkit_test::expect_proper(a.fit);
  // Each mean is off by ~sigma / sqrt(500) per axis (1e-3, 2e-3 rad): the
  // attitude within a few of its predicted 1-sigma angle.
  EXPECT_LT(rotkit_test::angle_between(a.fit.rotation, truth), 4.0 * std::sqrt(a.fit.covariance.trace()));
  EXPECT_LT(std::sqrt(a.fit.covariance.trace()), 1e-2);
  // The covariance is Shuster's P of the two body directions with the
  // standard errors of their means (computed independently here).
  ASSERT_TRUE(a.fit.has_covariance);
  Eigen::Matrix3Xd body(3, 2);
  body.col(0) = acc.mean;
  body.col(1) = mag.mean;
  const Eigen::Matrix3d p = est::attitude_covariance(
      body, {acc.sigma_rad / std::sqrt(500.0), mag.sigma_rad / std::sqrt(500.0)});
  EXPECT_LT((a.fit.covariance - p).norm(), 1e-9 * p.norm());
  // attitude_error: the angle to the truth and sqrt(trace P).
  const est::AttitudeError e = est::attitude_error(a.fit, Eigen::Quaterniond(truth));
  EXPECT_NEAR(e.error_rad, rotkit_test::angle_between(a.fit.rotation, truth), 1e-12);
  EXPECT_NEAR(e.predicted_rad, std::sqrt(p.trace()), 1e-9 * std::sqrt(p.trace()));
}

// Over many segments the predicted and the actual RMS error agree (the
// covariance is consistent): the property the CLI reports.
TEST(ImuAttitude, PredictedErrorMatchesTheActualOne) {
  std::mt19937_64 rng(73);
  est::AttitudeErrorRms rms;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Quaterniond truth = rotkit::uniform_rotation(rng);
    const Eigen::Matrix3d r = truth.toRotationMatrix();
    const est::ImuAttitude a =
        est::imu_attitude(est::direction_statistics(readings(r.transpose() * kUp, 0.02, 9.81, 50, rng)),
                          est::direction_statistics(readings(r.transpose() * kField, 0.04, 48.0, 50, rng)), kUp,
                          kField);
    ASSERT_TRUE(a.available);
    rms.add(est::attitude_error(a.fit, truth));
  }
  EXPECT_EQ(rms.count, 300);
  EXPECT_NEAR(rms.rms_error_rad() / rms.rms_predicted_rad(), 1.0, 0.15);
}

TEST(ImuAttitude, UnavailableCasesSayWhy) {
  const est::DirectionStatistics up = est::direction_statistics({kUp});
  const est::DirectionStatistics field = est::direction_statistics({kField});
  const est::DirectionStatistics none = est::direction_statistics({Eigen::Vector3d::Zero()});
  const auto reason = [](const est::ImuAttitude& a) {
    EXPECT_FALSE(a.available);
    return a.unavailable_reason;
  };
  EXPECT_NE(reason(est::imu_attitude(none, field, kUp, kField)).find("no gravity direction"), std::string::npos);
  EXPECT_NE(reason(est::imu_attitude(up, none, kUp, kField)).find("no field direction"), std::string::npos);
  EXPECT_NE(reason(est::imu_attitude(up, field, kUp, Eigen::Vector3d::Zero())).find("calibration segment"),
            std::string::npos);
  EXPECT_NE(reason(est::imu_attitude(up, up, kUp, kUp)).find("parallel"), std::string::npos);
  EXPECT_THROW(est::imu_attitude(up, field, Eigen::Vector3d::Zero(), kField), rotkit::InvalidInput);
}

TEST(ImuAttitude, WorldDirectionCalibratesTheFieldFromAKnownAttitude) {
  const Eigen::Quaterniond r(rotkit::so3::exp(Eigen::Vector3d(-0.7, 0.2, 0.4)));
  const est::DirectionStatistics body = est::direction_statistics({r.conjugate() * kField});
  EXPECT_LT((est::world_direction(r, body) - kField).norm(), 1e-15);
  EXPECT_TRUE(est::world_direction(r, est::direction_statistics({})).isZero(0));
  // Calibrated on one attitude, the field gives the attitude of another.
  const Eigen::Quaterniond other(rotkit::so3::exp(Eigen::Vector3d(0.1, 0.9, -0.3)));
  const Eigen::Vector3d field_world = est::world_direction(r, body);
  const est::ImuAttitude a = est::imu_attitude(est::direction_statistics({other.conjugate() * kUp}),
                                               est::direction_statistics({other.conjugate() * kField}), kUp,
                                               field_world);
  ASSERT_TRUE(a.available);
  EXPECT_LT(est::attitude_error(a.fit, other).error_rad, 1e-12);
}

TEST(AttitudeErrorRms, EmptyIsNaNAndValuesAreRootMeanSquares) {
  est::AttitudeErrorRms rms;
  EXPECT_TRUE(std::isnan(rms.rms_error_rad()));
  rms.add({3.0, 1.0});
  rms.add({4.0, 1.0});
  EXPECT_DOUBLE_EQ(rms.rms_error_rad(), std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(rms.rms_predicted_rad(), 1.0);
}
