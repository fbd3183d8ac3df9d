// xyz: one point per row, at least 3 numbers (x y z first), commas and/or
// white space (the CSV point tables of `rotkit fit` read the same way), the
// same count on every row; '#' lines are comments. A first row without any
// number is a header naming the columns: x, y, z (else a title line: the
// first three) and nx ny nz or normal_x normal_y normal_z for normals. A
// first row of one whole number is a PTS file's point count. A .xyzn file
// (Open3D) has the normals in columns 4 to 6.
#include "point_cloud_support.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

std::unique_ptr<PointCloudReader> open_xyz(const std::string& path, bool lenient) {
  PointCloudLayout layout;
  layout.comment_lines = true;  // columns 0: the first row's count
  layout.header_row = true;
  // Open3D's .xyzn: "x y z nx ny nz" rows without a header.
  if (path.size() >= 5 && path.compare(path.size() - 5, 5, ".xyzn") == 0) {
    layout.columns = 6;
    layout.has_normals = true;
    layout.inx = 3;
    layout.iny = 4;
    layout.inz = 5;
  }
  return std::make_unique<PointCloudReader>(TextLineReader::open(path), std::move(layout), lenient);
}

// Rows "x y z"; with normals a header row "x y z nx ny nz" first, so that
// they read back as normals (without one the columns would be anonymous).
void write_xyz(std::ostream& out, const PointCloud& cloud, const PointCloudWriteOptions& options) {
  check_writable(cloud, "xyz");
  if (options.encoding != PointCloudEncoding::ascii) refuse_encoding("xyz", options.encoding, "ascii");
  if (cloud.has_normals()) out << "x y z nx ny nz\n";
  write_text_rows(out, cloud, options.single_precision);
}

}  // namespace

FileFormat xyz_format() {
  FileFormat f;
  f.name = "xyz";
  f.extensions = ".xyz .txt .csv";
  f.summary = "a row `x y z [...]` (commas or white space), the same count on every row; an optional header row "
              "naming x y z (nx ny nz)";
  f.traits.point_clouds = true;
  f.point_cloud_reader = open_xyz;
  f.point_cloud_writer = write_xyz;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
