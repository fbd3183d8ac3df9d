// Attitude from averaged accelerometer and magnetometer directions.
#include "rotkit/estimate/vector_attitude.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace estimate {

DirectionStatistics direction_statistics(const std::vector<Eigen::Vector3d>& readings) {
  DirectionStatistics s;
  std::vector<Eigen::Vector3d> units;
  units.reserve(readings.size());
  for (const auto& v : readings) {
    const double norm = v.stableNorm();  // scaled: no overflow for |v| ~ 1e300, no underflow for 1e-300
    if (norm > 0 && std::isfinite(norm)) units.push_back(v / norm);
  }
  s.count = units.size();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& u : units) sum += u;
  const double sum_norm = sum.norm();
  if (!(sum_norm > 1e-12 * static_cast<double>(units.size()))) return s;
  s.mean = sum / sum_norm;
  // E|u - mean|^2 = 2 sigma^2 for small isotropic angular noise sigma per
  // tangent axis; n - 1 degrees of freedom for the estimated mean.
  double sq = 0;
  for (const auto& u : units) sq += (u - s.mean).squaredNorm();
  s.sigma_rad = std::sqrt(sq / (2.0 * static_cast<double>(std::max<std::size_t>(2, units.size()) - 1)));
  return s;
}

Eigen::Vector3d world_direction(const Eigen::Quaterniond& body_to_world, const DirectionStatistics& body) {
  return body_to_world * body.mean;  // zero stays zero
}

ImuAttitude imu_attitude(const DirectionStatistics& accelerometer, const DirectionStatistics& magnetometer,
                         const Eigen::Vector3d& up_world, const Eigen::Vector3d& field_world) {
  ImuAttitude a;
  if (!accelerometer.has_direction()) {
    a.unavailable_reason = "the accelerometer readings are zero or cancel out: no gravity direction";
    return a;
  }
  if (!magnetometer.has_direction()) {
    a.unavailable_reason = "the magnetometer readings are zero or cancel out: no field direction";
    return a;
  }
  if (!(field_world.allFinite() && !field_world.isZero(0))) {
    a.unavailable_reason = "the calibration segment has no magnetic field direction";
    return a;
  }
  if (!(up_world.allFinite() && !up_world.isZero(0))) {
    throw InvalidInput("imu_attitude: the world up direction is zero or not finite");
  }
  // source = body measurements, target = world directions: world = R body.
  Eigen::Matrix3Xd source(3, 2), target(3, 2);
  source.col(0) = accelerometer.mean;
  source.col(1) = magnetometer.mean;
  target.col(0) = up_world;
  target.col(1) = field_world;
  // Inverse-variance weights: the standard error of each mean direction,
  // sigma / sqrt(n), floored so that a noise-free mean keeps a finite weight.
  const double sa = std::max(accelerometer.sigma_rad / std::sqrt(double(accelerometer.count)), 1e-9);
  const double sm = std::max(magnetometer.sigma_rad / std::sqrt(double(magnetometer.count)), 1e-9);
  FitOptions options;
  options.weights.values = {1 / (sa * sa), 1 / (sm * sm)};
  options.weights.inverse_variances = true;
  try {
    a.fit = davenport_q_method(source, target, options);
    a.available = true;
  } catch (const DegenerateInput&) {
    a.unavailable_reason = "gravity and magnetic field are parallel here, the attitude is not unique";
  }
  return a;
}

AttitudeError attitude_error(const FitResult& estimate, const Eigen::Quaterniond& reference) {
  AttitudeError e;
  e.error_rad = geodesic_distance(estimate.quaternion, reference);
  e.predicted_rad =
      estimate.has_covariance ? std::sqrt(estimate.covariance.trace()) : std::numeric_limits<double>::quiet_NaN();
  return e;
}

void AttitudeErrorRms::add(const AttitudeError& e) {
  sum_sq_error += e.error_rad * e.error_rad;
  sum_sq_predicted += e.predicted_rad * e.predicted_rad;
  ++count;
}

double AttitudeErrorRms::rms_error_rad() const {
  return count ? std::sqrt(sum_sq_error / count) : std::numeric_limits<double>::quiet_NaN();
}

double AttitudeErrorRms::rms_predicted_rad() const {
  return count ? std::sqrt(sum_sq_predicted / count) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace estimate
}  // namespace rotkit
