// Attitude from averaged vector observations: the IMU side of a still
// segment, where an accelerometer measures gravity and a magnetometer the
// magnetic field, both in the sensor (body) frame, against their directions
// in the world frame (Wahba's problem, solved by Davenport's q-method with
// Shuster's covariance, wahba.h).
//
// Frames: the attitude R maps BODY directions to WORLD directions,
// world = R * body (source = body measurements, target = world references,
// as every fit of rotkit::estimate: target = R * source).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {

/// The mean direction of a set of readings and the angular noise of one
/// reading.
struct DirectionStatistics {
  /// Unit mean of the normalized readings; the zero vector when no reading
  /// has a direction (all zero or non-finite) or they cancel out.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  /// Per-axis angular noise of one reading (radians, small-angle):
  /// sigma^2 = sum_i |u_i - mean|^2 / (2 (n - 1)), n >= 2 (the two tangent
  /// axes share the scatter; n - 1 for the estimated mean).
  double sigma_rad = 0.0;
  /// Readings with a direction (zero and non-finite readings are left out).
  std::size_t count = 0;
  bool has_direction() const { return !mean.isZero(0); }
};

/// Direction statistics of raw readings (any length: normalized without
/// overflow or underflow). Zero or non-finite readings have no direction and
/// are left out; none left, or a sum that cancels to below 1e-12 n, gives
/// the zero mean (has_direction() false) and sigma 0.
DirectionStatistics direction_statistics(const std::vector<Eigen::Vector3d>& readings);

/// The world direction of a body direction under a known attitude,
/// world = R * body: the calibration of a reference the data does not give
/// (e.g. the magnetic field from an optical attitude). Zero when `body` has
/// no direction.
Eigen::Vector3d world_direction(const Eigen::Quaterniond& body_to_world, const DirectionStatistics& body);

/// The IMU attitude of one segment: available, or why not.
struct ImuAttitude {
  bool available = false;
  /// Why not, when !available (no gravity direction, no field direction,
  /// no world field, gravity parallel to the field).
  std::string unavailable_reason;
  /// Davenport's q-method on (gravity, field) with inverse-variance weights
  /// sigma_k^-2, sigma_k = max(sigma_rad / sqrt(count), 1e-9) the standard
  /// error of each mean direction; covariance = Shuster's P (right tangent
  /// space, rad^2), world = R body.
  FitResult fit;
};

/// Wahba's problem on the two mean directions: accelerometer (gravity,
/// pointing `up_world` when still) and magnetometer (field, `field_world`).
/// Never throws for degenerate data: the reason is reported instead.
ImuAttitude imu_attitude(const DirectionStatistics& accelerometer, const DirectionStatistics& magnetometer,
                         const Eigen::Vector3d& up_world, const Eigen::Vector3d& field_world);

/// An attitude estimate against a reference attitude: the actual error and
/// the one predicted by its covariance.
struct AttitudeError {
  /// Geodesic angle between the estimate and the reference, radians.
  double error_rad = 0.0;
  /// sqrt(trace P): the predicted RMS angle error (NaN without covariance).
  double predicted_rad = 0.0;
};
AttitudeError attitude_error(const FitResult& estimate, const Eigen::Quaterniond& reference);

/// RMS of actual and predicted errors over several segments.
struct AttitudeErrorRms {
  void add(const AttitudeError& e);
  int count = 0;
  double sum_sq_error = 0.0, sum_sq_predicted = 0.0;
  /// NaN when count == 0.
  double rms_error_rad() const;
  double rms_predicted_rad() const;
};

}  // namespace estimate
}  // namespace rotkit
