// The row reader shared by the point-cloud formats; their headers are read
// by the format definitions (data/src/formats/pcd.cpp, ply.cpp, xyz.cpp).
#include "rotkit/data/point_cloud.h"

#include <algorithm>
#include <cmath>

#include "rotkit/core/error.h"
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

PointCloudReader::PointCloudReader(std::unique_ptr<TextLineReader> lines, PointCloudLayout layout, bool lenient)
    : lines_(std::move(lines)), layout_(std::move(layout)), bad_(lenient, lines_->source()) {}

PointCloudReader::~PointCloudReader() = default;

bool PointCloudReader::next(Eigen::Vector3d& p) {
  if (finished_) return false;
  static thread_local std::vector<double> values;
  while (true) {
    if (layout_.counted && rows_ >= layout_.declared) {
      finished_ = true;
      return false;  // PLY: later elements (faces) are not read
    }
    if (!lines_->next_line(text_)) {
      finished_ = true;
      if (layout_.counted && rows_ < layout_.declared) {
        lines_->fail(lines_->line(), "truncated: the header declares " + std::to_string(layout_.declared) +
                                         " points, the file has " + std::to_string(rows_));
      }
      return false;
    }
    if (layout_.comment_lines && trim_ascii_space(text_).substr(0, 1) == "#") continue;
    const auto t = split_fields(text_);
    if (t.empty()) continue;
    if (layout_.rows_before > 0) {
      --layout_.rows_before;
      continue;
    }
    if (layout_.counted) ++rows_;
    if (layout_.columns == 0) {
      if (t.size() < 3) {
        bad_.reject(lines_->line(), "a point needs at least 3 numbers (x y z), found " + std::to_string(t.size()));
        continue;
      }
      layout_.columns = t.size();
    }
    if (t.size() != layout_.columns) {
      bad_.reject(lines_->line(), std::string(lines_->unterminated() ? "truncated last line: " : "") +
                                      "a point row has " + std::to_string(layout_.columns) + " values, found " +
                                      std::to_string(t.size()));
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
    p = Eigen::Vector3d(values[layout_.ix], values[layout_.iy], values[layout_.iz]);
    if (!p.allFinite()) {
      if (layout_.nan_is_invalid_point && p.hasNaN()) {
        ++skipped_nan_;  // PCL marks invalid points with NaN
        continue;
      }
      bad_.reject(lines_->line(), "the point has a non-finite coordinate");
      continue;
    }
    return true;
  }
}

Eigen::Matrix3Xd read_point_cloud(const std::string& path, const FileFormat& format) {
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

Eigen::Matrix3Xd read_point_cloud(const std::string& path, std::string_view format) {
  return read_point_cloud(path, parse_point_cloud_format(format));
}

Eigen::Matrix3Xd read_point_cloud(const std::string& path) { return read_point_cloud(path, point_cloud_format_of(path)); }

void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, const FileFormat& format) {
  if (format.point_cloud_writer == nullptr) {
    write_point_cloud(out, points, std::string_view(format.name));  // throws: names the point-cloud formats
    return;
  }
  format.point_cloud_writer(out, points);
}

void write_point_cloud(std::ostream& out, const Eigen::Matrix3Xd& points, std::string_view format) {
  file_format(format, FormatUse::write_point_clouds).point_cloud_writer(out, points);
}

}  // namespace data
}  // namespace rotkit
