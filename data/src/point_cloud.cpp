#include "rotkit/data/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "rotkit/core/error.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/rotation_writer.h"

namespace rotkit {
namespace data {

PointCloudFormat parse_point_cloud_format(const std::string& name) {
  if (name == "xyz") return PointCloudFormat::xyz;
  if (name == "pcd") return PointCloudFormat::pcd;
  if (name == "ply") return PointCloudFormat::ply;
  throw InvalidInput("unknown point cloud format " + quote_for_message(name) + " (expected xyz, pcd or ply)");
}

PointCloudFormat point_cloud_format_of(const std::string& path) {
  std::string p = path;
  if (p.size() > 3 && p.compare(p.size() - 3, 3, ".gz") == 0) p.resize(p.size() - 3);
  auto ends = [&](const char* ext) {
    const std::string e = ext;
    return p.size() >= e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".pcd")) return PointCloudFormat::pcd;
  if (ends(".ply")) return PointCloudFormat::ply;
  return PointCloudFormat::xyz;
}

PointCloudReader::PointCloudReader(std::unique_ptr<TextLineReader> lines, PointCloudFormat format, bool lenient)
    : lines_(std::move(lines)), format_(format), bad_(lenient, lines_->source()) {}

PointCloudReader::~PointCloudReader() = default;

std::unique_ptr<PointCloudReader> PointCloudReader::open(const std::string& path, PointCloudFormat format,
                                                         bool lenient) {
  std::unique_ptr<PointCloudReader> r(new PointCloudReader(TextLineReader::open(path), format, lenient));
  if (format == PointCloudFormat::pcd) r->read_pcd_header();
  if (format == PointCloudFormat::ply) r->read_ply_header();
  return r;
}

namespace {
int index_of(const std::vector<std::string>& v, const std::string& name) {
  const auto it = std::find(v.begin(), v.end(), name);
  return it == v.end() ? -1 : static_cast<int>(it - v.begin());
}

// Values per point row: far more than any real cloud (PCL's largest
// descriptors, FPFH 33 / SHOT 352 values, fit easily), small enough that the
// column sums cannot overflow and a hostile COUNT is refused, not allocated.
constexpr long long kMaxValuesPerRow = 1 << 20;
}  // namespace

void PointCloudReader::read_pcd_header() {
  std::vector<long long> counts;
  bool have_points = false;
  while (lines_->next_line(text_)) {
    const auto t = split_whitespace(text_);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string& key = t[0];
    if (key == "FIELDS") {
      fields_.assign(t.begin() + 1, t.end());
    } else if (key == "COUNT") {
      for (std::size_t k = 1; k < t.size(); ++k) {
        long long c = 0;
        if (!parse_integer(t[k], &c) || c < 1 || c > kMaxValuesPerRow) {
          lines_->fail(lines_->line(), "COUNT " + quote_for_message(t[k]) + " is not a positive integer up to " +
                                           std::to_string(kMaxValuesPerRow));
        }
        counts.push_back(c);
      }
    } else if (key == "POINTS") {
      long long n = 0;
      if (t.size() != 2 || !parse_integer(t[1], &n) || n < 0) lines_->fail(lines_->line(), "POINTS needs one count");
      declared_ = static_cast<std::size_t>(n);
      have_points = true;
    } else if (key == "DATA") {
      if (t.size() != 2 || t[1] != "ascii") {
        lines_->fail(lines_->line(), "DATA " + (t.size() > 1 ? quote_for_message(t[1]) : std::string("(none)")) +
                                         " is not supported: rotkit reads ASCII PCD (pcl_convert_pcd_ascii_binary "
                                         "converts binary files)");
      }
      if (fields_.empty()) lines_->fail(lines_->line(), "no FIELDS line before DATA");
      if (!have_points) lines_->fail(lines_->line(), "no POINTS line before DATA");
      if (counts.empty()) counts.assign(fields_.size(), 1);
      if (counts.size() != fields_.size()) {
        lines_->fail(lines_->line(), "COUNT has " + std::to_string(counts.size()) + " entries for " +
                                         std::to_string(fields_.size()) + " FIELDS");
      }
      // Column of each field: the sum of the COUNTs before it.
      std::vector<std::size_t> column(fields_.size());
      columns_ = 0;
      for (std::size_t k = 0; k < fields_.size(); ++k) {
        column[k] = columns_;
        columns_ += static_cast<std::size_t>(counts[k]);
        if (columns_ > static_cast<std::size_t>(kMaxValuesPerRow)) {
          lines_->fail(lines_->line(), "COUNT adds up to more than " + std::to_string(kMaxValuesPerRow) +
                                           " values per point");
        }
      }
      const int x = index_of(fields_, "x"), y = index_of(fields_, "y"), z = index_of(fields_, "z");
      if (x < 0 || y < 0 || z < 0) lines_->fail(lines_->line(), "FIELDS has no x, y and z");
      ix_ = column[static_cast<std::size_t>(x)];
      iy_ = column[static_cast<std::size_t>(y)];
      iz_ = column[static_cast<std::size_t>(z)];
      return;
    } else if (key == "VERSION" || key == "SIZE" || key == "TYPE" || key == "WIDTH" || key == "HEIGHT" ||
               key == "VIEWPOINT") {
      // Not needed for reading ASCII coordinates.
    } else {
      lines_->fail(lines_->line(), "unknown PCD header entry " + quote_for_message(key));
    }
  }
  lines_->fail(lines_->line(), "the PCD header ends without a DATA line");
}

void PointCloudReader::read_ply_header() {
  if (!lines_->next_line(text_) || trim_ascii_space(text_) != "ply") {
    lines_->fail(lines_->line(), "a PLY file starts with 'ply'");
  }
  bool in_vertex = false, vertex_seen = false, format_seen = false;
  while (lines_->next_line(text_)) {
    const auto t = split_whitespace(text_);
    if (t.empty()) continue;
    const std::string& key = t[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (t.size() < 2 || t[1] != "ascii") {
        lines_->fail(lines_->line(), "PLY format " + (t.size() > 1 ? quote_for_message(t[1]) : std::string("(none)")) +
                                         " is not supported: rotkit reads ASCII PLY");
      }
      format_seen = true;
    } else if (key == "element") {
      long long n = 0;
      if (t.size() != 3 || !parse_integer(t[2], &n) || n < 0) lines_->fail(lines_->line(), "element needs a name and a count");
      in_vertex = t[1] == "vertex";
      if (in_vertex) {
        vertex_seen = true;
        declared_ = static_cast<std::size_t>(n);
      } else if (!vertex_seen) {
        // Rows to pass over before the vertices; the sum of several hostile
        // counts must not wrap.
        if (static_cast<std::size_t>(n) > SIZE_MAX - ply_vertex_first_) {
          lines_->fail(lines_->line(), "the elements before the vertices have more rows than can be counted");
        }
        ply_vertex_first_ += static_cast<std::size_t>(n);
      }
    } else if (key == "property") {
      if (in_vertex) {
        if (t.size() >= 2 && t[1] == "list") lines_->fail(lines_->line(), "list properties of vertices are not supported");
        if (t.size() != 3) lines_->fail(lines_->line(), "property needs a type and a name");
        if (fields_.size() >= static_cast<std::size_t>(kMaxValuesPerRow)) {
          lines_->fail(lines_->line(), "more than " + std::to_string(kMaxValuesPerRow) + " vertex properties");
        }
        fields_.push_back(t[2]);
      }
    } else if (key == "end_header") {
      if (!format_seen) lines_->fail(lines_->line(), "no format line in the PLY header");
      if (!vertex_seen) lines_->fail(lines_->line(), "no vertex element in the PLY header");
      const int x = index_of(fields_, "x"), y = index_of(fields_, "y"), z = index_of(fields_, "z");
      if (x < 0 || y < 0 || z < 0) lines_->fail(lines_->line(), "the vertex element has no x, y and z properties");
      ix_ = static_cast<std::size_t>(x);
      iy_ = static_cast<std::size_t>(y);
      iz_ = static_cast<std::size_t>(z);
      columns_ = fields_.size();
      return;
    } else {
      lines_->fail(lines_->line(), "unknown PLY header line " + quote_for_message(key));
    }
  }
  lines_->fail(lines_->line(), "the PLY header ends without end_header");
}

bool PointCloudReader::next(Eigen::Vector3d& p) {
  if (finished_) return false;
  static thread_local std::vector<double> values;
  while (true) {
    if (format_ != PointCloudFormat::xyz && rows_ >= declared_) {
      finished_ = true;
      return false;  // PLY: later elements (faces) are not read
    }
    if (!lines_->next_line(text_)) {
      finished_ = true;
      if (format_ != PointCloudFormat::xyz && rows_ < declared_) {
        lines_->fail(lines_->line(), "truncated: the header declares " + std::to_string(declared_) +
                                         " points, the file has " + std::to_string(rows_));
      }
      return false;
    }
    if (format_ == PointCloudFormat::xyz && trim_ascii_space(text_).substr(0, 1) == "#") continue;
    const auto t = split_fields(text_);
    if (t.empty()) continue;
    if (format_ == PointCloudFormat::ply && ply_vertex_first_ > 0) {
      --ply_vertex_first_;
      continue;
    }
    if (format_ != PointCloudFormat::xyz) ++rows_;
    if (format_ == PointCloudFormat::xyz && columns_ == 0) {
      if (t.size() < 3) {
        bad_.reject(lines_->line(), "a point needs at least 3 numbers (x y z), found " + std::to_string(t.size()));
        continue;
      }
      columns_ = t.size();
    }
    if (t.size() != columns_) {
      bad_.reject(lines_->line(), std::string(lines_->unterminated() ? "truncated last line: " : "") + "a point row has " +
                                      std::to_string(columns_) + " values, found " + std::to_string(t.size()));
      continue;
    }
    values.resize(t.size());
    bool ok = true;
    for (std::size_t k = 0; k < t.size() && ok; ++k) {
      if (!parse_number(t[k], &values[k])) {
        bad_.reject(lines_->line(), "column " + std::to_string(k + 1) + " " + quote_for_message(t[k]) + " is not a number");
        ok = false;
      }
    }
    if (!ok) continue;
    p = Eigen::Vector3d(values[ix_], values[iy_], values[iz_]);
    if (!p.allFinite()) {
      if (format_ == PointCloudFormat::pcd && p.hasNaN()) {
        ++skipped_nan_;  // PCL marks invalid points with NaN
        continue;
      }
      bad_.reject(lines_->line(), "the point has a non-finite coordinate");
      continue;
    }
    return true;
  }
}

Eigen::Matrix3Xd read_point_cloud(const std::string& path, PointCloudFormat format) {
  auto reader = PointCloudReader::open(path, format);
  std::vector<Eigen::Vector3d> points;
  // The header's count is only a hint (a hostile POINTS 9e18 must not be
  // allocated up front): reserve at most 2^20 points, the vector grows past.
  points.reserve(std::min<std::size_t>(reader->declared_points(), std::size_t(1) << 20));
  Eigen::Vector3d p;
  while (reader->next(p)) points.push_back(p);
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t k = 0; k < points.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = points[k];
  return out;
}

Eigen::Matrix3Xd read_point_cloud(const std::string& path) { return read_point_cloud(path, point_cloud_format_of(path)); }

void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, PointCloudFormat format) {
  const long long n = points.cols();
  if (format == PointCloudFormat::pcd) {
    out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\n"
           "COUNT 1 1 1\nWIDTH "
        << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA ascii\n";
  } else if (format == PointCloudFormat::ply) {
    out << "ply\nformat ascii 1.0\ncomment written by rotkit\nelement vertex " << n
        << "\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  }
  std::string line;
  for (long long k = 0; k < n; ++k) {
    line = format_exact(points(0, k)) + ' ' + format_exact(points(1, k)) + ' ' + format_exact(points(2, k)) + '\n';
    out << line;
  }
}

}  // namespace data
}  // namespace rotkit
