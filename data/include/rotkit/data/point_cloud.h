// Point clouds for rotation fitting: ASCII PCD (PCL), ASCII PLY, and XYZ
// text (one point per row, first three columns x y z). Readers stream point
// by point; coordinates are taken as given (no frame change).
//
// PCD: the header (VERSION, FIELDS with x y z, SIZE, TYPE, COUNT, WIDTH,
// HEIGHT, VIEWPOINT, POINTS, DATA) is checked; DATA must be ascii (binary PCD
// is refused with a message). Rows with NaN coordinates are PCL's invalid
// points (organized clouds): skipped and counted in skipped(). The number of
// rows must equal POINTS.
// PLY: "format ascii 1.0"; the vertex element with properties x, y, z
// (scalar); other elements (faces) are read past. NaN is an error.
// XYZ: at least 3 numbers per row, the same count on every row.
#pragma once

#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rotkit/data/text_source.h"

namespace rotkit {
namespace data {

enum class PointCloudFormat { xyz, pcd, ply };

/// "xyz", "pcd" or "ply"; throws InvalidInput otherwise.
PointCloudFormat parse_point_cloud_format(const std::string& name);
/// From the file name's extension (.pcd, .ply, anything else: xyz).
PointCloudFormat point_cloud_format_of(const std::string& path);

class PointCloudReader {
 public:
  /// Opens and reads the header. Throws ParseError for a bad header.
  static std::unique_ptr<PointCloudReader> open(const std::string& path, PointCloudFormat format,
                                                bool lenient = false);
  ~PointCloudReader();
  /// The next point; false at the end (after checking the declared count).
  bool next(Eigen::Vector3d& point);
  /// Points the header declares (PCD POINTS, PLY vertex count); 0 for xyz.
  std::size_t declared_points() const { return declared_; }
  /// PCD invalid (NaN) points and, when lenient, bad rows.
  std::size_t skipped() const { return skipped_nan_ + bad_.skipped(); }
  const std::string& source() const { return lines_->source(); }
  std::size_t line() const { return lines_->line(); }
  /// The FIELDS (PCD) or vertex properties (PLY) in file order.
  const std::vector<std::string>& fields() const { return fields_; }

 private:
  PointCloudReader(std::unique_ptr<TextLineReader> lines, PointCloudFormat format, bool lenient);
  void read_pcd_header();
  void read_ply_header();
  std::unique_ptr<TextLineReader> lines_;
  PointCloudFormat format_;
  BadRowPolicy bad_;
  std::vector<std::string> fields_;
  std::size_t columns_ = 0;  // values per row (PCD: sum of COUNT)
  std::size_t ix_ = 0, iy_ = 1, iz_ = 2;
  std::size_t declared_ = 0;
  std::size_t rows_ = 0;  // data rows read (valid or not)
  std::size_t skipped_nan_ = 0;
  std::size_t ply_vertex_first_ = 0;  // PLY: data rows of elements before the vertices
  bool finished_ = false;
  std::string text_;
};

/// Reads every point as the columns of a 3xN matrix.
Eigen::Matrix3Xd read_point_cloud(const std::string& path, PointCloudFormat format);
Eigen::Matrix3Xd read_point_cloud(const std::string& path);  ///< format from the extension

/// Writes an ASCII cloud with 17 significant digits.
void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, PointCloudFormat format);

}  // namespace data
}  // namespace rotkit
