// pcd: PCL's point cloud files (PCD 0.5 to 0.7; PCL's pcd_io.cpp and the
// format description at pointclouds.org): a text header (VERSION, FIELDS,
// SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA), then DATA
// ascii rows, binary little-endian records (the fields of a point one after
// the other), or binary_compressed (two uint32 sizes, then LZF of the
// fields stored column by column). FIELDS needs x y z; normal_x normal_y
// normal_z are read when present. NaN points are PCL's invalid points
// (organized clouds): skipped and counted. WIDTH x HEIGHT must equal POINTS,
// and the data must hold exactly POINTS points.
#include "point_cloud_support.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

// PCD TYPE and SIZE: F 4/8, I and U 1/2/4/8 (PCL's pcl::PCLPointField types).
bool pcd_scalar(const std::string& type, long long size, PointScalar* out) {
  if (type.size() != 1) return false;
  const char t = type[0];
  if (t == 'F' && size == 4) *out = PointScalar::float32;
  else if (t == 'F' && size == 8) *out = PointScalar::float64;
  else if (t == 'I' && size == 1) *out = PointScalar::int8;
  else if (t == 'I' && size == 2) *out = PointScalar::int16;
  else if (t == 'I' && size == 4) *out = PointScalar::int32;
  else if (t == 'I' && size == 8) *out = PointScalar::int64;
  else if (t == 'U' && size == 1) *out = PointScalar::uint8;
  else if (t == 'U' && size == 2) *out = PointScalar::uint16;
  else if (t == 'U' && size == 4) *out = PointScalar::uint32;
  else if (t == 'U' && size == 8) *out = PointScalar::uint64;
  else return false;
  return true;
}

long long header_count(TextLineReader& lines, const std::vector<std::string>& t, const char* key) {
  long long n = 0;
  if (t.size() != 2 || !parse_integer(t[1], &n) || n < 0) {
    lines.fail(lines.line(), std::string(key) + " needs one non-negative count");
  }
  return n;
}

PointCloudLayout read_pcd_header(TextLineReader& lines) {
  PointCloudLayout layout;
  layout.counted = true;
  layout.exact_count = true;
  layout.nan_is_invalid_point = true;
  std::vector<std::string>& fields = layout.fields;
  std::vector<long long> counts, sizes;
  std::vector<std::string> types;
  std::size_t sizes_line = 0, types_line = 0;
  bool have_points = false, have_width = false;
  long long width = 0, height = 1, points = 0;
  std::string text;
  while (lines.next_line(text)) {
    const auto t = split_whitespace(text);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string& key = t[0];
    if (key == "FIELDS") {
      if (t.size() - 1 > static_cast<std::size_t>(kMaxValuesPerRow)) lines.fail(lines.line(), "too many FIELDS");
      fields.assign(t.begin() + 1, t.end());
    } else if (key == "COUNT") {
      counts.clear();
      for (std::size_t k = 1; k < t.size(); ++k) {
        long long c = 0;
        if (!parse_integer(t[k], &c) || c < 1 || c > kMaxValuesPerRow) {
          lines.fail(lines.line(), "COUNT " + quote_for_message(t[k]) + " is not a positive integer up to " +
                                       std::to_string(kMaxValuesPerRow));
        }
        counts.push_back(c);
      }
    } else if (key == "SIZE") {
      sizes.clear();
      sizes_line = lines.line();
      for (std::size_t k = 1; k < t.size(); ++k) {
        long long c = 0;
        if (!parse_integer(t[k], &c) || (c != 1 && c != 2 && c != 4 && c != 8)) {
          lines.fail(lines.line(), "SIZE " + quote_for_message(t[k]) + " is not 1, 2, 4 or 8");
        }
        sizes.push_back(c);
      }
    } else if (key == "TYPE") {
      types_line = lines.line();
      types.assign(t.begin() + 1, t.end());
      for (const std::string& type : types) {
        if (type != "F" && type != "I" && type != "U") {
          lines.fail(lines.line(), "TYPE " + quote_for_message(type) + " is not F, I or U");
        }
      }
    } else if (key == "POINTS") {
      points = header_count(lines, t, "POINTS");
      have_points = true;
    } else if (key == "WIDTH") {
      width = header_count(lines, t, "WIDTH");
      have_width = true;
    } else if (key == "HEIGHT") {
      height = header_count(lines, t, "HEIGHT");
    } else if (key == "DATA") {
      const std::string data = t.size() > 1 ? t[1] : std::string();
      if (t.size() != 2 || (data != "ascii" && data != "binary" && data != "binary_compressed")) {
        lines.fail(lines.line(), "DATA " + (t.size() > 1 ? quote_for_message(t[1]) : std::string("(none)")) +
                                     " is not ascii, binary or binary_compressed");
      }
      layout.encoding = data == "ascii"    ? PointCloudEncoding::ascii
                        : data == "binary" ? PointCloudEncoding::binary
                                           : PointCloudEncoding::binary_compressed;
      layout.header_line = lines.line();
      const bool binary = layout.encoding != PointCloudEncoding::ascii;
      if (fields.empty()) lines.fail(lines.line(), "no FIELDS line before DATA");
      // POINTS, or (PCD 0.5 files without it) WIDTH x HEIGHT; both must agree.
      if (have_width) {
        const auto w = static_cast<unsigned long long>(width), h = static_cast<unsigned long long>(height);
        const bool overflow = h != 0 && w > static_cast<unsigned long long>(INT64_MAX) / h;
        if (!have_points && !overflow) points = static_cast<long long>(w * h);
        if (overflow || w * h != static_cast<unsigned long long>(points)) {
          lines.fail(lines.line(), "WIDTH " + std::to_string(w) + " x HEIGHT " + std::to_string(h) +
                                       (have_points ? " is not POINTS " + std::to_string(points) : " overflows"));
        }
      } else if (!have_points) {
        lines.fail(lines.line(), "no POINTS line before DATA");
      }
      layout.declared = static_cast<std::size_t>(points);
      if (counts.empty()) counts.assign(fields.size(), 1);
      if (counts.size() != fields.size()) {
        lines.fail(lines.line(), "COUNT has " + std::to_string(counts.size()) + " entries for " +
                                     std::to_string(fields.size()) + " FIELDS");
      }
      // SIZE and TYPE: needed to decode binary data, checked when given.
      if (binary && sizes.empty()) lines.fail(lines.line(), "DATA " + data + " needs a SIZE line");
      if (binary && types.empty()) lines.fail(lines.line(), "DATA " + data + " needs a TYPE line");
      if (!sizes.empty() && sizes.size() != fields.size()) {
        lines.fail(sizes_line, "SIZE has " + std::to_string(sizes.size()) + " entries for " +
                                   std::to_string(fields.size()) + " FIELDS");
      }
      if (!types.empty() && types.size() != fields.size()) {
        lines.fail(types_line, "TYPE has " + std::to_string(types.size()) + " entries for " +
                                   std::to_string(fields.size()) + " FIELDS");
      }
      layout.record.resize(fields.size());
      std::vector<std::size_t> column(fields.size());
      layout.columns = 0;
      for (std::size_t k = 0; k < fields.size(); ++k) {
        PointField& f = layout.record[k];
        f.name = fields[k];
        f.count = static_cast<std::size_t>(counts[k]);
        if (!sizes.empty() && !types.empty() && !pcd_scalar(types[k], sizes[k], &f.type)) {
          lines.fail(types_line, "field " + quote_for_message(fields[k]) + ": TYPE " + types[k] + " with SIZE " +
                                     std::to_string(sizes[k]) + " is not a PCD type (F4 F8 I1 I2 I4 I8 U1 U2 U4 U8)");
        }
        // Column of each field: the sum of the COUNTs before it.
        column[k] = layout.columns;
        layout.columns += f.count;
        if (layout.columns > static_cast<std::size_t>(kMaxValuesPerRow)) {
          lines.fail(lines.line(), "COUNT adds up to more than " + std::to_string(kMaxValuesPerRow) +
                                       " values per point");
        }
      }
      const int x = index_of(fields, "x"), y = index_of(fields, "y"), z = index_of(fields, "z");
      if (x < 0 || y < 0 || z < 0) lines.fail(lines.line(), "FIELDS has no x, y and z");
      const int nx = index_of(fields, "normal_x"), ny = index_of(fields, "normal_y"), nz = index_of(fields, "normal_z");
      layout.has_normals = nx >= 0 && ny >= 0 && nz >= 0;
      const int wanted[6] = {x, y, z, nx, ny, nz};
      for (int v = 0; v < (layout.has_normals ? 6 : 3); ++v) {
        const auto k = static_cast<std::size_t>(wanted[v]);
        if (counts[k] != 1) {
          lines.fail(lines.line(), "field " + fields[k] + " has COUNT " + std::to_string(counts[k]) + ", not 1");
        }
      }
      layout.ix = column[static_cast<std::size_t>(x)];
      layout.iy = column[static_cast<std::size_t>(y)];
      layout.iz = column[static_cast<std::size_t>(z)];
      layout.fx = static_cast<std::size_t>(x);
      layout.fy = static_cast<std::size_t>(y);
      layout.fz = static_cast<std::size_t>(z);
      if (layout.has_normals) {
        layout.inx = column[static_cast<std::size_t>(nx)];
        layout.iny = column[static_cast<std::size_t>(ny)];
        layout.inz = column[static_cast<std::size_t>(nz)];
        layout.fnx = static_cast<std::size_t>(nx);
        layout.fny = static_cast<std::size_t>(ny);
        layout.fnz = static_cast<std::size_t>(nz);
      }
      return layout;
    } else if (key == "VERSION" || key == "VIEWPOINT") {
      // Not needed for reading the points (rotkit takes coordinates as given).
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

void write_pcd(std::ostream& out, const PointCloud& cloud, const PointCloudWriteOptions& options) {
  check_writable(cloud, "pcd");
  const PointCloudEncoding e = options.encoding;
  if (e == PointCloudEncoding::binary_big_endian) refuse_encoding("pcd", e, "ascii, binary and binary_compressed");
  const long long n = cloud.points.cols();
  const bool normals = cloud.has_normals();
  const int values = normals ? 6 : 3;
  const PointScalar type = options.single_precision ? PointScalar::float32 : PointScalar::float64;
  const std::size_t bytes = scalar_bytes(type);
  std::string header = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z";
  if (normals) header += " normal_x normal_y normal_z";
  const std::string s = " " + std::to_string(bytes);
  header += "\nSIZE";
  for (int v = 0; v < values; ++v) header += s;
  header += "\nTYPE";
  for (int v = 0; v < values; ++v) header += " F";
  header += "\nCOUNT";
  for (int v = 0; v < values; ++v) header += " 1";
  header += "\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) +
            "\nDATA " + to_string(e) + "\n";
  out << header;
  if (e == PointCloudEncoding::ascii) {
    write_text_rows(out, cloud, options.single_precision);
    return;
  }
  auto value = [&](int v, Eigen::Index k) { return v < 3 ? cloud.points(v, k) : cloud.normals(v - 3, k); };
  std::string data;
  data.reserve(static_cast<std::size_t>(n) * values * bytes);
  if (e == PointCloudEncoding::binary) {
    for (Eigen::Index k = 0; k < n; ++k) {
      for (int v = 0; v < values; ++v) encode_scalar(data, value(v, k), type, false);
    }
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    return;
  }
  // binary_compressed: each field's values for all points, then LZF.
  for (int v = 0; v < values; ++v) {
    for (Eigen::Index k = 0; k < n; ++k) encode_scalar(data, value(v, k), type, false);
  }
  if (data.size() > UINT32_MAX) throw InvalidInput("pcd: binary_compressed holds at most 4 GiB of points");
  const std::vector<std::uint8_t> packed =
      lzf_compress(reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
  if (packed.size() > UINT32_MAX) throw InvalidInput("pcd: the compressed points pass 4 GiB");
  std::string sizes;
  encode_scalar(sizes, static_cast<double>(packed.size()), PointScalar::uint32, false);
  encode_scalar(sizes, static_cast<double>(data.size()), PointScalar::uint32, false);
  out.write(sizes.data(), 8);
  out.write(reinterpret_cast<const char*>(packed.data()), static_cast<std::streamsize>(packed.size()));
}

}  // namespace

FileFormat pcd_format() {
  FileFormat f;
  f.name = "pcd";
  f.extensions = ".pcd";
  f.summary = "PCD (PCL): DATA ascii, binary or binary_compressed; FIELDS with x y z (normal_x normal_y normal_z "
              "read too); NaN points (PCL's invalid points) skipped and counted";
  f.traits.point_clouds = true;
  f.point_cloud_reader = open_pcd;
  f.point_cloud_writer = write_pcd;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
