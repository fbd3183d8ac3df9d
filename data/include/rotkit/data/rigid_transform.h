// A rigid transform from a text file: the initial guess of `rotkit register
// --init`, and what `rotkit register -o` writes.
#pragma once

#include <ostream>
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

/// The 4x4 [R t; 0 0 0 1] of `transform`.
Eigen::Matrix4d to_matrix(const RigidTransform& transform);

/// Writes `transform` as read_rigid_transform reads it back: `comment` (when
/// not empty) as one '#' line (newlines in it become spaces), then the 4x4
/// matrix, row-major, one row per line (the last 0 0 0 1), each number the
/// shortest text that reads back to the same double (format_exact). The
/// translation reads back exactly, the rotation within the rounding of the
/// reader's projection onto SO(3) (a few ulps). Throws InvalidInput, before
/// writing anything, when a number is not finite or the rotation block is not
/// a rotation within kRotationTolerance (the reader's check), so that no file holds what the reader
/// would refuse. Writes to `out` only: files are made atomic by the caller
/// (the CLI's -o writes to a temporary file renamed when complete).
void write_rigid_transform(std::ostream& out, const RigidTransform& transform, const std::string& comment = "");

/// The check of a 4x4 transform's last row (read_rigid_transform's, and
/// rotkit.register's for arrays): exactly 0 0 0 1 within 1e-12, else
/// InvalidInput("the last row of a 4x4 transform must be 0 0 0 1, got ...").
void check_rigid_last_row(const double last_row[4]);

}  // namespace data
}  // namespace rotkit
