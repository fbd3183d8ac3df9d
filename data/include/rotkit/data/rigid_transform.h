// A rigid transform from a text file: the initial guess of `rotkit register
// --init`, and what `rotkit register -o` writes.
#pragma once

#include <string>

#include <Eigen/Core>

namespace rotkit {
namespace data {

/// target = rotation * source + translation.
struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

/// Reads a 4x4 transform (16 numbers, row-major, the last row exactly
/// 0 0 0 1) or a 3x4 [R | t] (12 numbers, row-major) in any arrangement of
/// lines (4 lines of 4, or one KITTI pose line of 12); '#' lines are comments;
/// "-" is standard input, a ".gz" path is decompressed. The rotation block is
/// checked as every rotation read from a user (core's checked_rotation:
/// within kRotationTolerance of a rotation, then projected onto SO(3)).
/// Throws ParseError("FILE:LINE: what") on a wrong count, a last row that is
/// not 0 0 0 1 (a scaled or projective matrix is not silently taken apart) or
/// a block that is not a rotation; InvalidInput when the file cannot be read.
RigidTransform read_rigid_transform(const std::string& path);

/// The check of a 4x4 transform's last row (read_rigid_transform's, and
/// rotkit.register's for arrays): exactly 0 0 0 1 within 1e-12, else
/// InvalidInput("the last row of a 4x4 transform must be 0 0 0 1, got ...").
void check_rigid_last_row(const double last_row[4]);

}  // namespace data
}  // namespace rotkit
