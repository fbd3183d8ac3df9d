// xyz: one point per row, at least 3 numbers (x y z first), the same count
// on every row; '#' lines are comments.
#include "format_support.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

std::unique_ptr<PointCloudReader> open_xyz(const std::string& path, bool lenient) {
  PointCloudLayout layout;
  layout.comment_lines = true;  // columns 0: the first row's count
  return std::make_unique<PointCloudReader>(TextLineReader::open(path), std::move(layout), lenient);
}

}  // namespace

FileFormat xyz_format() {
  FileFormat f;
  f.name = "xyz";
  f.extensions = ".xyz";
  f.summary = "a row `x y z [...]`, the same count on every row";
  f.traits.point_clouds = true;
  f.point_cloud_reader = open_xyz;
  f.point_cloud_writer = write_point_rows;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
