// Rotation representations as rows of numbers: the names the command line and
// the CSV format use ("quat", "matrix", "rotvec", "axis-angle", "mrp",
// "euler:SEQ"), their column counts, and checked reading and writing.
#pragma once

#include <string>
#include <string_view>

#include "rotkit/core/euler.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/types.h"

namespace rotkit {

struct Representation {
  enum class Kind { quat, matrix, rotvec, axis_angle, mrp, euler };
  Kind kind = Kind::quat;
  EulerSequence euler;  ///< for Kind::euler

  /// "quat", "matrix" (9 numbers, row-major), "rotvec", "axis-angle"
  /// (x y z angle), "mrp", "euler:SEQ" (scipy names, e.g. euler:ZYX,
  /// euler:xyz). Throws InvalidInput listing the valid names.
  static Representation parse(std::string_view name);
  std::string name() const;
  /// Numbers per rotation: 4, 9, 3, 4, 3, 3.
  int size() const;
};

struct RepresentationOptions {
  QuatOrder order = QuatOrder::wxyz;       ///< for quat
  AngleUnit unit = AngleUnit::radians;     ///< for euler, rotvec, axis-angle
  /// Accepted distance from a unit quaternion / rotation matrix / unit axis;
  /// inside it the input is projected (normalized or SVD-projected), outside
  /// it is an error. Must be in [0, 1) (check_unit_tolerance, quaternion.h):
  /// a larger one is refused with InvalidInput, as it would accept the zero
  /// matrix, a reflection or a quaternion of norm 1e-300.
  double tolerance = kUnitNormTolerance;
};

/// Reads size() numbers as a rotation. Throws InvalidInput saying what is wrong
/// (non-finite value, zero or non-unit quaternion, non-orthonormal matrix,
/// det < 0, zero axis).
Eigen::Quaterniond rotation_from_values(const double* values, const Representation& rep,
                                        const RepresentationOptions& options);
/// Writes size() numbers. Quaternions are canonical.
void values_from_rotation(const Eigen::Quaterniond& q, const Representation& rep,
                          const RepresentationOptions& options, double* out);

}  // namespace rotkit
