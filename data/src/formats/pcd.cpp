// pcd: PCL's ASCII point cloud files. The header (VERSION, FIELDS with x y z,
// SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA) is checked;
// DATA must be ascii. NaN points are PCL's invalid points (organized clouds):
// skipped and counted. The number of rows must equal POINTS.
#include "format_support.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

PointCloudLayout read_pcd_header(TextLineReader& lines) {
  PointCloudLayout layout;
  layout.counted = true;
  layout.nan_is_invalid_point = true;
  std::vector<std::string>& fields = layout.fields;
  std::vector<long long> counts;
  bool have_points = false;
  std::string text;
  while (lines.next_line(text)) {
    const auto t = split_whitespace(text);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string& key = t[0];
    if (key == "FIELDS") {
      fields.assign(t.begin() + 1, t.end());
    } else if (key == "COUNT") {
      for (std::size_t k = 1; k < t.size(); ++k) {
        long long c = 0;
        if (!parse_integer(t[k], &c) || c < 1 || c > kMaxValuesPerRow) {
          lines.fail(lines.line(), "COUNT " + quote_for_message(t[k]) + " is not a positive integer up to " +
                                       std::to_string(kMaxValuesPerRow));
        }
        counts.push_back(c);
      }
    } else if (key == "POINTS") {
      long long n = 0;
      if (t.size() != 2 || !parse_integer(t[1], &n) || n < 0) lines.fail(lines.line(), "POINTS needs one count");
      layout.declared = static_cast<std::size_t>(n);
      have_points = true;
    } else if (key == "DATA") {
      if (t.size() != 2 || t[1] != "ascii") {
        lines.fail(lines.line(), "DATA " + (t.size() > 1 ? quote_for_message(t[1]) : std::string("(none)")) +
                                     " is not supported: rotkit reads ASCII PCD (pcl_convert_pcd_ascii_binary "
                                     "converts binary files)");
      }
      if (fields.empty()) lines.fail(lines.line(), "no FIELDS line before DATA");
      if (!have_points) lines.fail(lines.line(), "no POINTS line before DATA");
      if (counts.empty()) counts.assign(fields.size(), 1);
      if (counts.size() != fields.size()) {
        lines.fail(lines.line(), "COUNT has " + std::to_string(counts.size()) + " entries for " +
                                     std::to_string(fields.size()) + " FIELDS");
      }
      // Column of each field: the sum of the COUNTs before it.
      std::vector<std::size_t> column(fields.size());
      layout.columns = 0;
      for (std::size_t k = 0; k < fields.size(); ++k) {
        column[k] = layout.columns;
        layout.columns += static_cast<std::size_t>(counts[k]);
        if (layout.columns > static_cast<std::size_t>(kMaxValuesPerRow)) {
          lines.fail(lines.line(), "COUNT adds up to more than " + std::to_string(kMaxValuesPerRow) +
                                       " values per point");
        }
      }
      const int x = index_of(fields, "x"), y = index_of(fields, "y"), z = index_of(fields, "z");
      if (x < 0 || y < 0 || z < 0) lines.fail(lines.line(), "FIELDS has no x, y and z");
      layout.ix = column[static_cast<std::size_t>(x)];
      layout.iy = column[static_cast<std::size_t>(y)];
      layout.iz = column[static_cast<std::size_t>(z)];
      return layout;
    } else if (key == "VERSION" || key == "SIZE" || key == "TYPE" || key == "WIDTH" || key == "HEIGHT" ||
               key == "VIEWPOINT") {
      // Not needed for reading ASCII coordinates.
    } else {
      lines.fail(lines.line(), "unknown PCD header entry " + quote_for_message(key));
    }
  }
  lines.fail(lines.line(), "the PCD header ends without a DATA line");
}

std::unique_ptr<PointCloudReader> open_pcd(const std::string& path, bool lenient) {
  auto lines = TextLineReader::open(path);
  PointCloudLayout layout = read_pcd_header(*lines);
  return std::make_unique<PointCloudReader>(std::move(lines), std::move(layout), lenient);
}

void write_pcd(std::ostream& out, const Eigen::Matrix3Xd& points) {
  const long long n = points.cols();
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\n"
         "COUNT 1 1 1\nWIDTH "
      << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA ascii\n";
  write_point_rows(out, points);
}

}  // namespace

FileFormat pcd_format() {
  FileFormat f;
  f.name = "pcd";
  f.extensions = ".pcd";
  f.summary = "ASCII PCD (PCL): FIELDS with x y z; NaN points (PCL's invalid points) skipped and counted";
  f.traits.point_clouds = true;
  f.point_cloud_reader = open_pcd;
  f.point_cloud_writer = write_pcd;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
