// Point clouds for rotation fitting: ASCII PCD (PCL), ASCII PLY, and XYZ
// text (one point per row, first three columns x y z): the point-cloud
// formats of formats.h (data/src/formats/pcd.cpp, ply.cpp, xyz.cpp). Readers
// stream point by point; coordinates are taken as given (no frame change).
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
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "rotkit/data/formats.h"
#include "rotkit/data/text_source.h"

namespace rotkit {
namespace data {

/// The point-cloud format called `name` (xyz, pcd, ply: the formats of
/// formats.h with a point-cloud reader); throws InvalidInput naming them.
const FileFormat& parse_point_cloud_format(std::string_view name);
/// From the file name's extension (.pcd, .ply; anything else: xyz).
const FileFormat& point_cloud_format_of(const std::string& path);

/// How a cloud's rows are laid out: what its format's header says (the
/// format definitions under data/src/formats/ fill it in).
struct PointCloudLayout {
  std::vector<std::string> fields;   ///< PCD FIELDS / PLY vertex properties, in file order
  std::size_t columns = 0;           ///< values per row; 0: the first row's count (at least 3)
  std::size_t ix = 0, iy = 1, iz = 2;  ///< the columns of x, y, z
  bool counted = false;              ///< the header declares the number of rows (checked at the end)
  std::size_t declared = 0;          ///< that number (PCD POINTS, PLY vertex count)
  std::size_t rows_before = 0;       ///< PLY: rows of elements before the vertices, passed over
  bool comment_lines = false;        ///< '#' lines are comments (xyz)
  bool nan_is_invalid_point = false; ///< NaN coordinates are PCL's invalid points: skipped and counted (pcd)
};

class PointCloudReader {
 public:
  /// Opens and reads the header. Throws ParseError for a bad header,
  /// InvalidInput for a format without a point-cloud reader.
  static std::unique_ptr<PointCloudReader> open(const std::string& path, const FileFormat& format,
                                                bool lenient = false);
  static std::unique_ptr<PointCloudReader> open(const std::string& path, std::string_view format,
                                                bool lenient = false);
  /// The rows after a header already read into `layout`.
  PointCloudReader(std::unique_ptr<TextLineReader> lines, PointCloudLayout layout, bool lenient);
  ~PointCloudReader();
  /// The next point; false at the end (after checking the declared count).
  bool next(Eigen::Vector3d& point);
  /// Points the header declares (PCD POINTS, PLY vertex count); 0 for xyz.
  std::size_t declared_points() const { return layout_.declared; }
  /// PCD invalid (NaN) points and, when lenient, bad rows.
  std::size_t skipped() const { return skipped_nan_ + bad_.skipped(); }
  const std::string& source() const { return lines_->source(); }
  std::size_t line() const { return lines_->line(); }
  /// The FIELDS (PCD) or vertex properties (PLY) in file order.
  const std::vector<std::string>& fields() const { return layout_.fields; }

 private:
  std::unique_ptr<TextLineReader> lines_;
  PointCloudLayout layout_;
  BadRowPolicy bad_;
  std::size_t rows_ = 0;  // data rows read (valid or not)
  std::size_t skipped_nan_ = 0;
  bool finished_ = false;
  std::string text_;
};

/// Reads every point as the columns of a 3xN matrix.
Eigen::Matrix3Xd read_point_cloud(const std::string& path, const FileFormat& format);
Eigen::Matrix3Xd read_point_cloud(const std::string& path, std::string_view format);
Eigen::Matrix3Xd read_point_cloud(const std::string& path);  ///< format from the extension

/// Writes an ASCII cloud, each number in the shortest text that reads back exactly.
void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, const FileFormat& format);
void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, std::string_view format);

}  // namespace data
}  // namespace rotkit
