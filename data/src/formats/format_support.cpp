#include "format_support.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "rotkit/core/convert.h"
#include "rotkit/core/projection.h"
#include "rotkit/data/pose_graph.h"

namespace rotkit {
namespace data {
namespace formats {

double file_tolerance(const RotationReaderOptions& o) { return std::max(o.values.tolerance, kFileRotationTolerance); }

void reset(RotationSample& s) {
  s.line = 0;
  s.rotation = Eigen::Quaterniond::Identity();
  s.weight = 1.0;
  s.time = std::numeric_limits<double>::quiet_NaN();
  s.time_ns = RotationSample::kNoTimeNs;
  s.has_translation = false;
  s.translation.setZero();
  s.id = s.from_id = s.to_id = s.camera_id = -1;
  s.edge = s.has_id = false;
  s.name.clear();
  if (s.has_information) {
    s.has_information = false;
    s.information.setIdentity();
  }
}

std::string count_message(const std::string& what_needs, std::size_t need, std::size_t found, bool unterminated,
                          bool at_least) {
  std::string m = unterminated ? "truncated last line: " : "";
  return m + what_needs + " " + (at_least ? "at least " : "") + std::to_string(need) + " numbers, found " +
         std::to_string(found);
}

Eigen::Quaterniond file_quaternion(double w, double x, double y, double z, const RotationReaderOptions& o) {
  return canonical(checked_unit_quaternion(Eigen::Quaterniond(w, x, y, z), file_tolerance(o), "quaternion"));
}

// ---- TableRotationReader ----------------------------------------------------------

namespace {
std::unique_ptr<NumberTableReader> open_table(const std::string& path, const RotationReaderOptions& o) {
  NumberTableReader::Options t;
  t.lenient = o.lenient;
  t.threads = o.parse_threads;
  t.block_bytes = o.parse_block_bytes;
  return NumberTableReader::open(path, t);
}
}  // namespace

TableRotationReader::TableRotationReader(const std::string& path, const RotationReaderOptions& options)
    : table_(open_table(path, options)), options_(options) {}

bool TableRotationReader::next_row(RotationSample& sample, std::size_t need, const std::string& what_needs,
                                   bool at_least) {
  while (table_->next(row_)) {
    const std::size_t found = row_.values.size();
    if (found == need || (at_least && found > need)) {
      reset(sample);
      sample.line = row_.line;
      return true;
    }
    table_->reject(row_.line, count_message(what_needs, need, found, row_.unterminated, at_least));
  }
  return false;
}

// ---- TokenRotationReader ----------------------------------------------------------

namespace {
std::unique_ptr<NumberTableReader> open_lines(const std::string& path, const RotationReaderOptions& o) {
  NumberTableReader::Options t;
  t.threads = o.parse_threads;
  t.block_bytes = o.parse_block_bytes;
  t.comment_lines = false;  // next_record() skips them; the raw line reader must see them
  t.blank_lines = true;
  t.scan_numbers = false;
  return NumberTableReader::open(path, t);
}
}  // namespace

TokenRotationReader::TokenRotationReader(const std::string& path, const RotationReaderOptions& options)
    : table_(open_lines(path, options)), options_(options), bad_(options.lenient, table_->source()) {}

bool TokenRotationReader::next_raw_line(std::string_view* text) {
  tokens_.clear();
  ScannedLine s;
  if (!table_->next_line(s)) return false;
  text_ = *text = s.text;
  unterminated_ = s.unterminated;
  return true;
}

bool TokenRotationReader::next_record() {
  std::string_view text;
  while (next_raw_line(&text)) {
    const std::string_view record = trim_ascii_space(text);
    if (record.empty() || record[0] == '#') continue;
    // split_whitespace, as views.
    std::size_t i = 0;
    const std::size_t n = record.size();
    while (i < n) {
      while (i < n && is_ascii_space(record[i])) ++i;
      if (i >= n) break;
      std::size_t j = i;
      while (j < n && !is_ascii_space(record[j])) ++j;
      tokens_.push_back(record.substr(i, j - i));
      i = j;
    }
    return true;
  }
  return false;
}

bool TokenRotationReader::numbers(std::size_t first, std::size_t n, double* out) {
  for (std::size_t k = 0; k < n; ++k) {
    const std::string_view t = token(first + k);
    if (!parse_number(t, &out[k])) {
      bad_.reject(line(), "field " + std::to_string(first + k + 1) + " " + quote_for_message(t) + " is not a number");
      return false;
    }
    if (!std::isfinite(out[k])) {
      bad_.reject(line(), "field " + std::to_string(first + k + 1) + " is " + quote_for_message(t) +
                                      ", a finite number is required");
      return false;
    }
  }
  return true;
}

bool TokenRotationReader::integer(std::size_t k, long long* out, const char* what) {
  const std::string_view t = token(k);
  if (!parse_integer(t, out) || *out < 0) {
    const bool digits = !t.empty() && t.find_first_not_of("+0123456789") == std::string_view::npos;
    bad_.reject(line(), std::string(what) + " " + quote_for_message(t) +
                                    (digits ? " is out of range (ids are at most 9223372036854775807)"
                                            : " is not a non-negative integer"));
    return false;
  }
  return true;
}

bool TokenRotationReader::signed_integer(std::size_t k, long long* out, const char* what) {
  const std::string_view t = token(k);
  if (!parse_integer(t, out)) {
    const bool digits = !t.empty() && t.find_first_not_of("+-0123456789") == std::string_view::npos;
    bad_.reject(line(), std::string(what) + " " + quote_for_message(t) +
                                    (digits ? " is out of range (ids are 64-bit: -9223372036854775808 to "
                                              "9223372036854775807)"
                                            : " is not an integer"));
    return false;
  }
  return true;
}

bool TokenRotationReader::field_count(std::size_t need, const std::string& what, bool at_least) {
  if (tokens_.size() == need || (at_least && tokens_.size() > need)) return true;
  std::string m = unterminated_ ? "truncated last line: " : "";
  bad_.reject(line(), m + what + " has " + (at_least ? "at least " : "") + std::to_string(need) +
                                  " fields, found " + std::to_string(tokens_.size()));
  return false;
}

// ---- GraphRotationReader ----------------------------------------------------------

GraphRotationReader::GraphRotationReader(const std::string& path, const RotationReaderOptions& options)
    : TokenRotationReader(path, options), want_(options.graph) {}

bool GraphRotationReader::wanted(bool is_edge) {
  if (want_ == GraphElements::both) return true;
  if (want_ == GraphElements::automatic) want_ = is_edge ? GraphElements::edges : GraphElements::vertices;
  return is_edge ? want_ == GraphElements::edges : want_ == GraphElements::vertices;
}

bool GraphRotationReader::set_information(RotationSample& s, const double* upper21, double rotation_scale) {
  Eigen::Matrix<double, 6, 6> info;
  int k = 0;
  for (int r = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c) info(r, c) = info(c, r) = upper21[k++];
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) info(r, c) *= (r >= 3 ? rotation_scale : 1.0) * (c >= 3 ? rotation_scale : 1.0);
  double weight = 0;
  if (!rotation_weight_from_information(info, &weight)) {
    bad_.reject(line(), "information matrix: its rotation part is not positive definite");
    return false;
  }
  s.has_information = true;
  s.information = info;
  s.weight = weight;
  return true;
}

bool GraphRotationReader::set_planar_information(RotationSample& s, const Eigen::Matrix3d& info) {
  Eigen::Matrix<double, 6, 6> full = Eigen::Matrix<double, 6, 6>::Zero();
  const int at[3] = {0, 1, 5};  // x -> t_x, y -> t_y, theta -> e_z
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) full(at[r], at[c]) = info(r, c);
  full(2, 2) = full(3, 3) = full(4, 4) = info(2, 2);
  double upper[21];
  int k = 0;
  for (int r = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c) upper[k++] = full(r, c);
  return set_information(s, upper, 1.0);
}

RotationSample GraphRotationReader::planar_pose(const double* v) const {
  RotationSample s;
  s.line = line();
  s.rotation = canonical(Eigen::Quaterniond(std::cos(v[2] / 2), 0, 0, std::sin(v[2] / 2)));
  s.has_translation = true;
  s.translation = Eigen::Vector3d(v[0], v[1], 0);
  return s;
}

bool GraphRotationReader::deliver_vertex(RotationSample& s, long long id, RotationSample& out) {
  s.id = id;
  s.has_id = true;
  if (!wanted(false)) return false;
  out = s;
  return true;
}

bool GraphRotationReader::deliver_edge(RotationSample& s, long long from, long long to, RotationSample& out) {
  s.from_id = from;
  s.to_id = to;
  s.edge = true;
  if (!wanted(true)) return false;
  out = s;
  return true;
}

// ---- writers ----------------------------------------------------------------------

std::string finite_text(double v) {
  if (!std::isfinite(v)) throw InvalidInput("a value to write is " + format_number(v) + ", not a finite number");
  return format_exact(v);
}

std::string edge_writer_names() {
  std::vector<std::string> names;
  for (const FileFormat& f : file_formats(FormatUse::write_rotations)) {
    if (f.traits.relative_rotations) names.push_back(f.name);
  }
  for (const FileFormat& f : file_formats(FormatUse::write_rotations)) {
    if (f.traits.caller_columns && !f.traits.relative_rotations) names.push_back(f.name);
  }
  std::string out;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (k > 0) out += k + 1 == names.size() ? " or " : ", ";
    out += names[k];
  }
  return out;
}

double LineWriter::time_of(const RotationSample& s) const {
  return std::isnan(s.time) ? static_cast<double>(count_) : s.time;
}

void LineWriter::require_pose(const RotationSample& s, const char* format) const {
  if (s.is_edge()) {
    throw InvalidInput(std::string("line ") + std::to_string(s.line) + ": an edge (relative rotation " +
                       std::to_string(s.from_id) + " -> " + std::to_string(s.to_id) + ") cannot be written as a " +
                       format + " pose; write edges as " + edge_writer_names());
  }
}

Eigen::Matrix<double, 6, 6> information_of(const RotationSample& s) {
  return s.has_information ? s.information
                           : Eigen::Matrix<double, 6, 6>(s.weight * Eigen::Matrix<double, 6, 6>::Identity());
}

void put_upper_triangle(std::string& line, const Eigen::Matrix<double, 6, 6>& info, double rotation_scale) {
  for (int r = 0; r < 6; ++r) {
    for (int c = r; c < 6; ++c) {
      const double scale = (r >= 3 ? rotation_scale : 1.0) * (c >= 3 ? rotation_scale : 1.0);
      line += ' ';
      line += finite_text(info(r, c) * scale);
    }
  }
}

// ---- point clouds -----------------------------------------------------------------

int index_of(const std::vector<std::string>& fields, const std::string& name) {
  const auto it = std::find(fields.begin(), fields.end(), name);
  return it == fields.end() ? -1 : static_cast<int>(it - fields.begin());
}

void write_point_rows(std::ostream& out, const Eigen::Matrix3Xd& points) {
  std::string line;
  for (Eigen::Index k = 0; k < points.cols(); ++k) {
    line = format_exact(points(0, k)) + ' ' + format_exact(points(1, k)) + ' ' + format_exact(points(2, k)) + '\n';
    out << line;
  }
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
