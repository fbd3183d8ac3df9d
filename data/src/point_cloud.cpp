// The text row reader shared by the point-cloud formats (the binary one is
// point_cloud_binary.cpp), the whole-file readers and the writers' dispatch;
// the headers are read by the format definitions (data/src/formats/pcd.cpp,
// ply.cpp, xyz.cpp).
#include "rotkit/data/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rotkit/core/error.h"
#include "formats/point_cloud_support.h"
#include "rotkit/data/number_table.h"

namespace rotkit {
namespace data {

const FileFormat& parse_point_cloud_format(std::string_view name) {
  return file_format(name, FormatUse::read_point_clouds);
}

const FileFormat& point_cloud_format_of(const std::string& path) {
  const FileFormat* format = file_format_of_path(path, FormatUse::read_point_clouds);
  return format != nullptr ? *format : file_format("xyz", FormatUse::read_point_clouds);
}

std::unique_ptr<PointCloudReader> PointCloudReader::open(const std::string& path, const FileFormat& format,
                                                         bool lenient) {
  if (format.point_cloud_reader == nullptr) {
    return open(path, std::string_view(format.name), lenient);  // throws: names the point-cloud formats
  }
  return format.point_cloud_reader(path, lenient);
}

std::unique_ptr<PointCloudReader> PointCloudReader::open(const std::string& path, std::string_view format,
                                                         bool lenient) {
  return file_format(format, FormatUse::read_point_clouds).point_cloud_reader(path, lenient);
}

bool PointCloudReader::next(Eigen::Vector3d& point) {
  CloudPoint p;
  if (!next(p)) return false;
  point = p.point;
  return true;
}

namespace {
// Is `token` a number in the one syntax of every reader?
bool is_number(const std::string& token) {
  double v = 0;
  return parse_number(token, &v);
}
}  // namespace

// A text header row (xyz / csv): the columns of x, y, z (the first three when
// it does not name them) and of the normals when it names all three.
static void read_header_row(std::vector<std::string> names, PointCloudLayout& layout) {
  using formats::index_of_name;
  // CloudCompare writes its header as a comment: "//X,Y,Z,Nx,Ny,Nz".
  if (names[0].rfind("//", 0) == 0) names[0].erase(0, 2);
  if (names[0].empty()) names.erase(names.begin());  // "// X Y Z"
  if (names.size() < 3) return;
  layout.fields = names;
  const int x = index_of_name(names, "x"), y = index_of_name(names, "y"), z = index_of_name(names, "z");
  // A row of words that names no x, y, z is a title (CloudCompare's
  // "// exported ...", a scanner's banner): it fixes no column count, the
  // first data row does, and x y z are the first three columns.
  if (x < 0 || y < 0 || z < 0) return;
  layout.columns = names.size();
  {
    layout.ix = static_cast<std::size_t>(x);
    layout.iy = static_cast<std::size_t>(y);
    layout.iz = static_cast<std::size_t>(z);
  }
  static const char* const kNormalNames[2][3] = {{"nx", "ny", "nz"}, {"normal_x", "normal_y", "normal_z"}};
  for (const auto& set : kNormalNames) {
    const int a = index_of_name(names, set[0]), b = index_of_name(names, set[1]), c = index_of_name(names, set[2]);
    if (a >= 0 && b >= 0 && c >= 0) {
      layout.has_normals = true;
      layout.inx = static_cast<std::size_t>(a);
      layout.iny = static_cast<std::size_t>(b);
      layout.inz = static_cast<std::size_t>(c);
      break;
    }
  }
}

std::size_t PointCloudReader::line() const { return table_ ? table_->line() : lines_->line(); }

// The rows are read in blocks by number_table.h's scanner (parsed ahead on
// a second core for large inputs); a line the fast scan took is a row of
// numbers whose fields are exactly split_fields' tokens, so only the lines it
// did not take are split and parsed here, with the same rules and messages
// as every row had when this reader went line by line.
bool PointCloudReader::next_text(CloudPoint& out) {
  if (!table_) {
    NumberTableReader::Options o;
    o.allow_header = false;      // the header row is this reader's rule (layout_.header_row)
    o.allow_non_finite = true;   // NaN is PCL's invalid point; the coordinates are checked below
    o.comment_lines = layout_.comment_lines;
    o.threads = text_threads_;
    o.block_bytes = text_block_bytes_;
    table_ = std::make_unique<NumberTableReader>(*lines_, o);
  }
  ScannedLine s;
  std::vector<std::string> t;
  while (true) {
    if (layout_.counted && rows_ >= layout_.declared) {
      // PCD: POINTS is the whole file; a further row means the header lies.
      if (layout_.exact_count && table_->next_line(s)) {
        table_->fail(s.line, "a row after the " + std::to_string(layout_.declared) + " points " +
                                 (layout_.declared_by.empty() ? "the header declares (POINTS, WIDTH x HEIGHT)"
                                                              : layout_.declared_by));
      }
      finished_ = true;
      return false;  // PLY: later elements (faces) are not read
    }
    if (!table_->next_line(s)) {
      finished_ = true;
      if (layout_.counted && rows_ < layout_.declared) {
        table_->fail(table_->line(), "truncated: " + (layout_.declared_by.empty() ? std::string("the header declares")
                                                                                   : layout_.declared_by) +
                                         " " + std::to_string(layout_.declared) +
                                         " points, the file has " + std::to_string(rows_));
      }
      return false;
    }
    // Blank lines (and '#' lines when they are comments) never come here.
    std::size_t n = s.count;
    if (!s.fast) {
      t = split_fields(std::string(s.text));
      n = t.size();
    }
    if (layout_.rows_before > 0) {
      --layout_.rows_before;
      continue;
    }
    if (layout_.header_row) {
      layout_.header_row = false;  // only the first row may be one
      if (!s.fast && std::none_of(t.begin(), t.end(), is_number)) {
        if (n < 3) {
          // "1.5;2;3" is one field: rotkit reads commas and white space.
          const bool semicolons = s.text.find(';') != std::string_view::npos;
          bad_.reject(s.line, "a header row needs at least 3 columns (x y z), found " + std::to_string(n) +
                                  (semicolons ? " (fields are separated by commas or white space, not ';')" : ""));
        } else {
          read_header_row(t, layout_);
        }
        continue;
      }
      // PTS (Leica, Open3D): a first row of one whole number >= 0 is the
      // count of the points that follow (checked at the end); a point needs 3.
      double count = -1.0;
      if (n == 1 && !layout_.counted && (s.fast ? (count = s.values[0], true) : parse_number(t[0], &count)) &&
          count >= 0.0 && count == std::floor(count) && count < 9.0e18) {
        layout_.counted = true;
        layout_.exact_count = true;
        layout_.declared = static_cast<std::size_t>(count);
        layout_.declared_by = "line " + std::to_string(s.line) + " declares";
        continue;
      }
    }
    if (layout_.counted) ++rows_;
    if (layout_.columns == 0) {
      if (n < 3) {
        bad_.reject(s.line, "a point needs at least 3 numbers (x y z), found " + std::to_string(n));
        continue;
      }
      layout_.columns = n;
    }
    if (n != layout_.columns) {
      bad_.reject(s.line, std::string(s.unterminated ? "truncated last line: " : "") + "a point row has " +
                              std::to_string(layout_.columns) + " values, found " + std::to_string(n));
      continue;
    }
    const double* values = s.values;
    if (!s.fast) {
      values_.resize(n);
      bool ok = true;
      for (std::size_t k = 0; k < n && ok; ++k) {
        if (!parse_number(t[k], &values_[k])) {
          bad_.reject(s.line, "column " + std::to_string(k + 1) + " " + quote_for_message(t[k]) + " is not a number");
          ok = false;
        }
      }
      if (!ok) continue;
      values = values_.data();
    }
    out.point = Eigen::Vector3d(values[layout_.ix], values[layout_.iy], values[layout_.iz]);
    out.normal = layout_.has_normals ? Eigen::Vector3d(values[layout_.inx], values[layout_.iny], values[layout_.inz])
                                     : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    if (!out.point.allFinite()) {
      if (layout_.nan_is_invalid_point && out.point.hasNaN()) {
        ++skipped_nan_;  // PCL marks invalid points with NaN
        continue;
      }
      bad_.reject(s.line, "the point has a non-finite coordinate");
      continue;
    }
    return true;
  }
}

namespace {
// The header's count is only a hint (a hostile POINTS 9e18 must not be
// allocated up front): reserve at most 2^16 points, the vectors grow past
// with the points actually read.
constexpr std::size_t kReserveAtMost = std::size_t(1) << 16;

Eigen::Matrix3Xd to_matrix(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = v[k];
  return out;
}
}  // namespace

Eigen::Matrix3Xd read_point_cloud(const std::string& path, const FileFormat& format) {
  auto reader = PointCloudReader::open(path, format);
  std::vector<Eigen::Vector3d> points;
  points.reserve(std::min(reader->declared_points(), kReserveAtMost));
  Eigen::Vector3d p;
  while (reader->next(p)) points.push_back(p);
  return to_matrix(points);
}

Eigen::Matrix3Xd read_point_cloud(const std::string& path, std::string_view format) {
  return read_point_cloud(path, parse_point_cloud_format(format));
}

Eigen::Matrix3Xd read_point_cloud(const std::string& path) { return read_point_cloud(path, point_cloud_format_of(path)); }

PointCloud read_point_cloud_with_normals(const std::string& path, const FileFormat& format, PointCloudReadReport* report) {
  auto reader = PointCloudReader::open(path, format);
  std::vector<Eigen::Vector3d> points, normals;
  CloudPoint p;
  bool more = reader->next(p);
  // Known after the first row: a text header row names the normal columns.
  const bool with_normals = reader->has_normals();
  points.reserve(std::min(reader->declared_points(), kReserveAtMost));
  if (with_normals) normals.reserve(points.capacity());
  std::size_t bad_normals = 0;
  std::size_t first_bad = 0;
  std::size_t first_bad_line = 0;
  for (; more; more = reader->next(p)) {
    if (with_normals) {
      // A unit normal, or none: NaN (PCL: too few neighbours), inf, zero.
      const double n = p.normal.norm();
      if (std::isfinite(n) && n > 0.0) {
        normals.push_back(p.normal / n);
      } else {
        if (bad_normals == 0) {
          first_bad = points.size();
          first_bad_line = reader->line();
        }
        ++bad_normals;
        normals.push_back(Eigen::Vector3d::Zero());
      }
    }
    points.push_back(p.point);
  }
  PointCloud cloud;
  cloud.points = to_matrix(points);
  if (with_normals && bad_normals == 0) cloud.normals = to_matrix(normals);
  if (report != nullptr) {
    *report = PointCloudReadReport{};
    report->source = reader->source();
    report->encoding = reader->encoding();
    report->declared_points = reader->declared_points();
    report->invalid_points = reader->invalid_points();
    report->file_has_normals = with_normals;
    report->dropped_normals = bad_normals;
    if (bad_normals > 0) {
      report->note = reader->source() + ": " + std::to_string(bad_normals) + " of " + std::to_string(points.size()) +
                     " points have a NaN, infinite or zero normal (the first: point " + std::to_string(first_bad) +
                     (reader->encoding() == PointCloudEncoding::ascii ? ", line " + std::to_string(first_bad_line) : "") +
                     "); the cloud's normals were dropped";
    }
  }
  return cloud;
}

PointCloud read_point_cloud_with_normals(const std::string& path, std::string_view format, PointCloudReadReport* report) {
  return read_point_cloud_with_normals(path, parse_point_cloud_format(format), report);
}

PointCloud read_point_cloud_with_normals(const std::string& path) {
  return read_point_cloud_with_normals(path, point_cloud_format_of(path));
}

void write_point_cloud(std::ostream& out, const PointCloud& cloud, const FileFormat& format,
                       const PointCloudWriteOptions& options) {
  const FileFormat& f = format.point_cloud_writer != nullptr
                            ? format
                            : file_format(format.name, FormatUse::write_point_clouds);  // throws: names the writers
  f.point_cloud_writer(out, cloud, options);
}

void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, const FileFormat& format,
                       const PointCloudWriteOptions& options) {
  PointCloud cloud;
  cloud.points = points;
  write_point_cloud(out, cloud, format, options);
}

void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, std::string_view format,
                       const PointCloudWriteOptions& options) {
  write_point_cloud(out, points, file_format(format, FormatUse::write_point_clouds), options);
}

}  // namespace data
}  // namespace rotkit
