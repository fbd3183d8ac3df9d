// The representation scorecard of the seed lecture notes (3x3 matrices, Euler
// angles, axis-angle, quaternions, exponential coordinates rated on compact,
// ensure a rotation, compose, inverse, transform points, interpolate,
// blend/average, other linear operations, singularities), measured: storage,
// ns per operation, drift after 10^6 compositions without renormalization,
// interpolation angular-rate uniformity, averaging error and behaviour at the
// singularities (gimbal lock, angle pi), with Ceres' rotation.h timed beside
// rotkit's conversions.
//
// Two layers: measure_scorecard() returns the measured numbers as plain data
// (no Markdown, no JSON); scorecard_markdown() and scorecard_json() render
// that data, and nothing else, so a hand-built ScorecardData renders too.
#pragma once

#include <string>
#include <vector>

#include "rotkit/bench/report.h"

namespace rotkit {
namespace bench {

/// How one operation of a representation was done: `method`, and where a
/// cheaper way was timed beside it, that way and its time (e.g. Gram-Schmidt
/// beside the SVD projection); `note` qualifies the timing.
struct Technique {
  std::string method;
  std::string alternative;          ///< "" when none was timed
  double alternative_ns = 0;        ///< per call (per sample for averaging)
  std::string note;                 ///< "" when none
};

/// Storage and time per operation of one representation (ns per call;
/// averaging per sample of a set of `ScorecardData::average_timing_n`).
struct OperationCosts {
  std::string representation;
  std::string storage;
  double ensure_ns = 0, compose_ns = 0, inverse_ns = 0, transform_ns = 0, interpolate_ns = 0,
         average_ns_per_sample = 0;
  Technique ensure, interpolate, average;
};

/// After `ScorecardData::compositions` products R <- R S without
/// renormalization: the distance from a rotation (`off_manifold`, measured
/// as `off_manifold_measure` says) and the angle to the exact power of S.
struct CompositionDrift {
  std::string representation;
  double off_manifold = 0;
  double angle_error_rad = 0;
  std::string off_manifold_measure;
};

/// One interpolation method between random pairs `angle_deg` apart: rate
/// ratio max/min angular speed along t (1 = uniform), path ratio path length
/// / geodesic angle (1 = the geodesic); means over the pairs.
struct InterpolationUniformity {
  std::string method;
  double angle_deg = 0;
  double rate_ratio = 0;
  double path_ratio = 0;
};

/// RMS angular error of one representation's averaging method.
struct AveragingError {
  std::string method;
  double rms_deg = 0;
};

/// Euler ZYX at `distance_deg` from gimbal lock: the largest change of the
/// three angles per radian of rotation.
struct GimbalLockAmplification {
  double distance_deg = 0;
  double amplification = 0;
};

/// matrix -> rotation vector round trip at angle pi - delta: the worst angle
/// error over the axes, rotkit and Ceres.
struct NearPiPrecision {
  double delta = 0;
  double rotkit_error_rad = 0;
  double ceres_error_rad = 0;
};

/// One conversion or operation timed in rotkit and in Ceres' rotation.h.
struct CeresComparison {
  std::string operation;
  double rotkit_ns = 0;
  double ceres_ns = 0;
};

/// Everything the scorecard measured, and the parameters it measured with.
struct ScorecardData {
  MachineInfo machine;
  int inputs = 0;                  ///< random inputs each operation cycles over
  int average_timing_n = 0;        ///< set size of the averaging timings
  std::vector<OperationCosts> operations;
  long compositions = 0;
  std::vector<CompositionDrift> drift;
  int interpolation_pairs = 0;
  int interpolation_steps = 0;
  std::vector<std::string> interpolation_methods;  ///< in the order of the table
  std::vector<double> interpolation_angles_deg;
  std::vector<InterpolationUniformity> interpolation;  ///< methods x angles
  /// Linear blend midpoint of two rotations 90 degrees apart (means over the
  /// pairs): ||M^T M - I||_F of the matrix blend, |q| of the quaternion blend.
  double matrix_blend_off_manifold = 0;
  double quaternion_blend_norm = 0;
  int averaging_n = 0;
  double averaging_sigma_deg = 0;
  int averaging_trials = 0;
  double averaging_limit_deg = 0;  ///< sqrt(3) sigma / sqrt(N)
  std::vector<AveragingError> averaging;
  std::vector<GimbalLockAmplification> gimbal_lock;
  double gimbal_lock_roundtrip_rad = 0;  ///< rotation error of the round trip at the lock
  /// Two rotations rotation_change_rad apart on either side of angle pi: how
  /// far apart their rotation vectors, canonical quaternions and Euler angles are.
  double angle_pi_rotation_change_rad = 0;
  double angle_pi_rotvec_jump = 0;
  double angle_pi_quaternion_jump = 0;
  double angle_pi_euler_jump = 0;
  int near_pi_axes = 0;
  std::vector<NearPiPrecision> near_pi;
  std::vector<CeresComparison> ceres;
};

/// Measures everything. quick: fewer repetitions and 10^5 instead of 10^6
/// compositions (for tests).
ScorecardData measure_scorecard(bool quick);

/// The whole docs/scorecard.md.
std::string scorecard_markdown(const ScorecardData& data);
/// The measured numbers (docs/benchmarks/scorecard.json).
std::string scorecard_json(const ScorecardData& data);

}  // namespace bench
}  // namespace rotkit
