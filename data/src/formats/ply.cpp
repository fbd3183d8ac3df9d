// ply: ASCII PLY ("format ascii 1.0"), the vertex element with scalar
// properties x, y, z; elements before the vertices are passed over, those
// after (faces) not read. NaN is an error.
#include "format_support.h"

#include <cstdint>

namespace rotkit {
namespace data {
namespace formats {

namespace {

PointCloudLayout read_ply_header(TextLineReader& lines) {
  PointCloudLayout layout;
  layout.counted = true;
  std::vector<std::string>& fields = layout.fields;
  std::string text;
  if (!lines.next_line(text) || trim_ascii_space(text) != "ply") {
    lines.fail(lines.line(), "a PLY file starts with 'ply'");
  }
  bool in_vertex = false, vertex_seen = false, format_seen = false;
  while (lines.next_line(text)) {
    const auto t = split_whitespace(text);
    if (t.empty()) continue;
    const std::string& key = t[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (t.size() < 2 || t[1] != "ascii") {
        lines.fail(lines.line(), "PLY format " + (t.size() > 1 ? quote_for_message(t[1]) : std::string("(none)")) +
                                     " is not supported: rotkit reads ASCII PLY");
      }
      format_seen = true;
    } else if (key == "element") {
      long long n = 0;
      if (t.size() != 3 || !parse_integer(t[2], &n) || n < 0) lines.fail(lines.line(), "element needs a name and a count");
      in_vertex = t[1] == "vertex";
      if (in_vertex) {
        vertex_seen = true;
        layout.declared = static_cast<std::size_t>(n);
      } else if (!vertex_seen) {
        // Rows to pass over before the vertices; the sum of several hostile
        // counts must not wrap.
        if (static_cast<std::size_t>(n) > SIZE_MAX - layout.rows_before) {
          lines.fail(lines.line(), "the elements before the vertices have more rows than can be counted");
        }
        layout.rows_before += static_cast<std::size_t>(n);
      }
    } else if (key == "property") {
      if (in_vertex) {
        if (t.size() >= 2 && t[1] == "list") lines.fail(lines.line(), "list properties of vertices are not supported");
        if (t.size() != 3) lines.fail(lines.line(), "property needs a type and a name");
        if (fields.size() >= static_cast<std::size_t>(kMaxValuesPerRow)) {
          lines.fail(lines.line(), "more than " + std::to_string(kMaxValuesPerRow) + " vertex properties");
        }
        fields.push_back(t[2]);
      }
    } else if (key == "end_header") {
      if (!format_seen) lines.fail(lines.line(), "no format line in the PLY header");
      if (!vertex_seen) lines.fail(lines.line(), "no vertex element in the PLY header");
      const int x = index_of(fields, "x"), y = index_of(fields, "y"), z = index_of(fields, "z");
      if (x < 0 || y < 0 || z < 0) lines.fail(lines.line(), "the vertex element has no x, y and z properties");
      layout.ix = static_cast<std::size_t>(x);
      layout.iy = static_cast<std::size_t>(y);
      layout.iz = static_cast<std::size_t>(z);
      layout.columns = fields.size();
      return layout;
    } else {
      lines.fail(lines.line(), "unknown PLY header line " + quote_for_message(key));
    }
  }
  lines.fail(lines.line(), "the PLY header ends without end_header");
}

std::unique_ptr<PointCloudReader> open_ply(const std::string& path, bool lenient) {
  auto lines = TextLineReader::open(path);
  PointCloudLayout layout = read_ply_header(*lines);
  return std::make_unique<PointCloudReader>(std::move(lines), std::move(layout), lenient);
}

void write_ply(std::ostream& out, const Eigen::Matrix3Xd& points) {
  out << "ply\nformat ascii 1.0\ncomment written by rotkit\nelement vertex " << points.cols()
      << "\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  write_point_rows(out, points);
}

}  // namespace

FileFormat ply_format() {
  FileFormat f;
  f.name = "ply";
  f.extensions = ".ply";
  f.summary = "ASCII PLY: the vertex element's x, y, z properties; other elements passed over";
  f.traits.point_clouds = true;
  f.point_cloud_reader = open_ply;
  f.point_cloud_writer = write_ply;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
