// ply: the Stanford polygon format (Turk 1994; "PLY - Polygon File
// Format", paulbourke.net/dataformats/ply): "format ascii 1.0",
// "binary_little_endian 1.0" or "binary_big_endian 1.0"; the vertex element
// with scalar properties x, y, z (nx, ny, nz read too), any of PLY's scalar
// type names. Elements before the vertices are passed over (binary: row by
// row, list properties by their counts), those after (faces) not read. NaN
// is an error. List properties of the vertices are refused.
#include <cstdint>

#include "point_cloud_support.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

// The type names of the PLY description and their sized aliases.
bool ply_scalar(const std::string& name, PointScalar* out) {
  static const std::pair<const char*, PointScalar> kNames[] = {
      {"char", PointScalar::int8},      {"int8", PointScalar::int8},       {"uchar", PointScalar::uint8},
      {"uint8", PointScalar::uint8},    {"short", PointScalar::int16},     {"int16", PointScalar::int16},
      {"ushort", PointScalar::uint16},  {"uint16", PointScalar::uint16},   {"int", PointScalar::int32},
      {"int32", PointScalar::int32},    {"uint", PointScalar::uint32},     {"uint32", PointScalar::uint32},
      {"float", PointScalar::float32},  {"float32", PointScalar::float32}, {"double", PointScalar::float64},
      {"float64", PointScalar::float64},
  };
  for (const auto& [n, type] : kNames) {
    if (name == n) {
      *out = type;
      return true;
    }
  }
  return false;
}

PointScalar checked_type(TextLineReader& lines, const std::string& name) {
  PointScalar type = PointScalar::float64;
  if (!ply_scalar(name, &type)) {
    lines.fail(lines.line(), "unknown PLY type " + quote_for_message(name) +
                                 " (expected char uchar short ushort int uint float double or int8 ... float64)");
  }
  return type;
}

PointCloudLayout read_ply_header(TextLineReader& lines) {
  PointCloudLayout layout;
  layout.counted = true;
  std::vector<std::string>& fields = layout.fields;
  std::string text;
  if (!lines.next_line(text) || trim_ascii_space(text) != "ply") {
    lines.fail(lines.line(), "a PLY file starts with 'ply'");
  }
  bool in_vertex = false, vertex_seen = false, format_seen = false;
  PointElementSkip* before = nullptr;  // the element before the vertices being declared
  while (lines.next_line(text)) {
    const auto t = split_whitespace(text);
    if (t.empty()) continue;
    const std::string& key = t[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      const std::string f = t.size() > 1 ? t[1] : std::string();
      if (f == "ascii") layout.encoding = PointCloudEncoding::ascii;
      else if (f == "binary_little_endian") layout.encoding = PointCloudEncoding::binary;
      else if (f == "binary_big_endian") layout.encoding = PointCloudEncoding::binary_big_endian;
      else {
        lines.fail(lines.line(), "PLY format " + (t.size() > 1 ? quote_for_message(f) : std::string("(none)")) +
                                     " is not ascii, binary_little_endian or binary_big_endian");
      }
      if (t.size() != 3 || t[2] != "1.0") lines.fail(lines.line(), "PLY format " + f + " needs the version 1.0");
      format_seen = true;
    } else if (key == "element") {
      long long n = 0;
      if (t.size() != 3 || !parse_integer(t[2], &n) || n < 0) lines.fail(lines.line(), "element needs a name and a count");
      in_vertex = t[1] == "vertex";
      before = nullptr;
      if (in_vertex) {
        if (vertex_seen) lines.fail(lines.line(), "a second vertex element");
        vertex_seen = true;
        layout.declared = static_cast<std::size_t>(n);
      } else if (!vertex_seen) {
        // Rows to pass over before the vertices; the sum of several hostile
        // counts must not wrap.
        if (static_cast<std::size_t>(n) > SIZE_MAX - layout.rows_before) {
          lines.fail(lines.line(), "the elements before the vertices have more rows than can be counted");
        }
        layout.rows_before += static_cast<std::size_t>(n);
        layout.elements_before.push_back({t[1], static_cast<std::size_t>(n), {}});
        before = &layout.elements_before.back();
      }
    } else if (key == "property") {
      PointField p;
      if (t.size() >= 2 && t[1] == "list") {
        if (t.size() != 5) lines.fail(lines.line(), "a list property needs a count type, an item type and a name");
        p.list = true;
        p.list_count_type = checked_type(lines, t[2]);
        if (p.list_count_type == PointScalar::float32 || p.list_count_type == PointScalar::float64) {
          lines.fail(lines.line(), "a list's count type must be an integer type, not " + t[2]);
        }
        p.type = checked_type(lines, t[3]);
        p.name = t[4];
      } else {
        if (t.size() != 3) lines.fail(lines.line(), "property needs a type and a name");
        p.type = checked_type(lines, t[1]);
        p.name = t[2];
      }
      if (in_vertex) {
        if (p.list) lines.fail(lines.line(), "list properties of vertices are not supported");
        if (fields.size() >= static_cast<std::size_t>(kMaxValuesPerRow)) {
          lines.fail(lines.line(), "more than " + std::to_string(kMaxValuesPerRow) + " vertex properties");
        }
        fields.push_back(p.name);
        layout.record.push_back(p);
      } else if (before != nullptr) {
        if (before->properties.size() >= static_cast<std::size_t>(kMaxValuesPerRow)) {
          lines.fail(lines.line(), "more than " + std::to_string(kMaxValuesPerRow) + " properties");
        }
        before->properties.push_back(p);
      }
    } else if (key == "end_header") {
      layout.header_line = lines.line();
      if (!format_seen) lines.fail(lines.line(), "no format line in the PLY header");
      if (!vertex_seen) lines.fail(lines.line(), "no vertex element in the PLY header");
      const int x = index_of(fields, "x"), y = index_of(fields, "y"), z = index_of(fields, "z");
      if (x < 0 || y < 0 || z < 0) lines.fail(lines.line(), "the vertex element has no x, y and z properties");
      layout.ix = layout.fx = static_cast<std::size_t>(x);
      layout.iy = layout.fy = static_cast<std::size_t>(y);
      layout.iz = layout.fz = static_cast<std::size_t>(z);
      const int nx = index_of(fields, "nx"), ny = index_of(fields, "ny"), nz = index_of(fields, "nz");
      layout.has_normals = nx >= 0 && ny >= 0 && nz >= 0;
      if (layout.has_normals) {
        layout.inx = layout.fnx = static_cast<std::size_t>(nx);
        layout.iny = layout.fny = static_cast<std::size_t>(ny);
        layout.inz = layout.fnz = static_cast<std::size_t>(nz);
      }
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

void write_ply(std::ostream& out, const PointCloud& cloud, const PointCloudWriteOptions& options) {
  check_writable(cloud, "ply");
  const PointCloudEncoding e = options.encoding;
  if (e == PointCloudEncoding::binary_compressed) refuse_encoding("ply", e, "ascii, binary and binary_big_endian");
  const char* format = e == PointCloudEncoding::ascii    ? "ascii"
                       : e == PointCloudEncoding::binary ? "binary_little_endian"
                                                         : "binary_big_endian";
  const char* type = options.single_precision ? "float" : "double";
  const bool normals = cloud.has_normals();
  std::string header = std::string("ply\nformat ") + format + " 1.0\ncomment written by rotkit\nelement vertex " +
                       std::to_string(cloud.points.cols()) + "\n";
  for (const char* name : {"x", "y", "z", "nx", "ny", "nz"}) {
    if (!normals && name[0] == 'n') break;
    header += std::string("property ") + type + " " + name + "\n";
  }
  header += "end_header\n";
  out << header;
  if (e == PointCloudEncoding::ascii) {
    write_text_rows(out, cloud, options.single_precision);
    return;
  }
  const PointScalar scalar = options.single_precision ? PointScalar::float32 : PointScalar::float64;
  const bool big = e == PointCloudEncoding::binary_big_endian;
  std::string data;
  for (Eigen::Index k = 0; k < cloud.points.cols(); ++k) {
    for (int r = 0; r < 3; ++r) encode_scalar(data, cloud.points(r, k), scalar, big);
    if (normals) {
      for (int r = 0; r < 3; ++r) encode_scalar(data, cloud.normals(r, k), scalar, big);
    }
    if (data.size() >= (1u << 16)) {
      out.write(data.data(), static_cast<std::streamsize>(data.size()));
      data.clear();
    }
  }
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
}

}  // namespace

FileFormat ply_format() {
  FileFormat f;
  f.name = "ply";
  f.extensions = ".ply";
  f.summary = "PLY: ascii, binary_little_endian or binary_big_endian; the vertex element's x, y, z properties "
              "(nx ny nz read too); other elements passed over";
  f.traits.point_clouds = true;
  f.point_cloud_reader = open_ply;
  f.point_cloud_writer = write_ply;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
