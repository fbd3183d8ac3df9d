#include "rotkit/data/rotation_reader.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/projection.h"
#include "rotkit/data/broad.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/text_source.h"

namespace rotkit {
namespace data {

namespace {
struct FormatName {
  RotationFormat format;
  const char* name;
};
constexpr FormatName kFormats[] = {
    {RotationFormat::csv, "csv"},       {RotationFormat::tum, "tum"}, {RotationFormat::euroc, "euroc"},
    {RotationFormat::kitti, "kitti"},   {RotationFormat::colmap, "colmap"}, {RotationFormat::g2o, "g2o"},
    {RotationFormat::toro, "toro"},     {RotationFormat::egs, "egs"}, {RotationFormat::broad, "broad"},
};
}  // namespace

RotationFormat parse_rotation_format(std::string_view name) {
  for (const auto& f : kFormats) {
    if (name == f.name) return f.format;
  }
  throw InvalidInput("unknown format " + quote_for_message(name) + " (expected " + rotation_format_names() + ")");
}

const char* to_string(RotationFormat format) {
  for (const auto& f : kFormats) {
    if (f.format == format) return f.name;
  }
  return "?";
}

const char* rotation_format_names() { return "csv|tum|euroc|kitti|colmap|g2o|toro|egs|broad"; }

std::vector<RotationFormat> all_rotation_formats() {
  std::vector<RotationFormat> out;
  for (const auto& f : kFormats) out.push_back(f.format);
  return out;
}

bool has_rotation_writer(RotationFormat format) { return format != RotationFormat::broad; }

GraphElements parse_graph_elements(std::string_view name) {
  if (name == "auto") return GraphElements::automatic;
  if (name == "vertices") return GraphElements::vertices;
  if (name == "edges") return GraphElements::edges;
  throw InvalidInput("unknown graph part " + quote_for_message(name) + " (expected auto, vertices or edges)");
}

namespace {

// Formats with a fixed text precision (4 to 9 significant digits in the real
// files: TUM RGB-D has 4 decimals) are accepted up to this distance from a
// unit quaternion / rotation matrix, or the caller's looser tolerance.
constexpr double kFileRotationTolerance = 1e-3;

double file_tolerance(const RotationReaderOptions& o) { return std::max(o.values.tolerance, kFileRotationTolerance); }

// Back to the defaults without rebuilding the 6x6 information on every row
// (a hot path at 10^7 rows).
void reset(RotationSample& s) {
  s.line = 0;
  s.rotation = Eigen::Quaterniond::Identity();
  s.weight = 1.0;
  s.time = std::numeric_limits<double>::quiet_NaN();
  s.time_ns = RotationSample::kNoTimeNs;
  s.has_translation = false;
  s.translation.setZero();
  s.id = s.from_id = s.to_id = s.camera_id = -1;
  s.name.clear();
  if (s.has_information) {
    s.has_information = false;
    s.information.setIdentity();
  }
}

// "[truncated last line: ]WHAT_NEEDS [at least ]N numbers, found M"; the
// caller's phrase carries its own verb ("quat needs", "time and quat need").
std::string count_message(const std::string& what_needs, std::size_t need, std::size_t found, bool unterminated,
                          bool at_least) {
  std::string m = unterminated ? "truncated last line: " : "";
  return m + what_needs + " " + (at_least ? "at least " : "") + std::to_string(need) + " numbers, found " +
         std::to_string(found);
}

// Runs `make` (which may throw InvalidInput) and hands its message to
// `reject` (a FILE:LINE error, or a skipped row when lenient). False when
// rejected. Parse errors of the text itself pass through.
template <typename Make, typename Reject>
bool run_checked(Make&& make, Reject&& reject) {
  try {
    make();
    return true;
  } catch (const ParseError&) {
    throw;
  } catch (const InvalidInput& e) {
    reject(e.what());
    return false;
  }
}

// A quaternion (w, x, y, z) as printed in a file: unit to the file's
// precision (file_tolerance), returned canonical; InvalidInput otherwise.
Eigen::Quaterniond file_quaternion(double w, double x, double y, double z, const RotationReaderOptions& o) {
  return canonical(checked_unit_quaternion(Eigen::Quaterniond(w, x, y, z), file_tolerance(o), "quaternion"));
}

// ---- number-table formats: csv, tum, euroc, kitti ----------------------------

class TableRotationReader : public RotationReader {
 public:
  TableRotationReader(const std::string& path, const RotationReaderOptions& options)
      : table_(open_table(path, options)), options_(options) {}
  const std::string& source() const override { return table_->source(); }
  std::size_t line() const override { return table_->line(); }
  std::size_t skipped_rows() const override { return table_->skipped(); }
  const std::vector<std::string>& skipped_messages() const override { return table_->skipped_messages(); }

 protected:
  static std::unique_ptr<NumberTableReader> open_table(const std::string& path, const RotationReaderOptions& o) {
    NumberTableReader::Options t;
    t.lenient = o.lenient;
    return NumberTableReader::open(path, t);
  }
  template <typename F>
  bool checked(F&& make) {
    return run_checked(make, [&](const char* what) { table_->reject(row_.line, what); });
  }
  // The next row of `need` numbers (`at_least` need: more are ignored); rows
  // of another count are rejected with count_message(what_needs, ...). The
  // sample is reset to its defaults and stamped with the row's line.
  bool next_row(RotationSample& sample, std::size_t need, const std::string& what_needs, bool at_least = false) {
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
  std::unique_ptr<NumberTableReader> table_;
  RotationReaderOptions options_;
  NumberRow row_;
};

// rotkit's own CSV: [time,] rotation in the chosen representation [, weight].
class CsvRotationReader final : public TableRotationReader {
 public:
  using TableRotationReader::TableRotationReader;
  CsvRotationReader(const std::string& path, const RotationReaderOptions& options)
      : TableRotationReader(path, options) {
    what_needs_ = options_.representation.name();
    if (options_.times) what_needs_ = "time and " + what_needs_;
    if (options_.weights) what_needs_ += " and a weight";
    what_needs_ += options_.times || options_.weights ? " need" : " needs";
  }
  bool next(RotationSample& sample) override {
    const std::size_t need = static_cast<std::size_t>(options_.representation.size()) + (options_.weights ? 1 : 0) +
                             (options_.times ? 1 : 0);
    while (next_row(sample, need, what_needs_)) {
      const double* v = row_.values.data() + (options_.times ? 1 : 0);
      if (!checked([&] {
            // core's conversions are scale-free: any finite row is a rotation.
            sample.rotation = canonical(rotation_from_values(v, options_.representation, options_.values));
          }))
        continue;
      if (options_.times) sample.time = row_.values[0];
      if (options_.weights) {
        const double w = row_.values[need - 1];
        if (!(w >= 0)) {
          table_->reject(row_.line, "weight must be finite and >= 0, found " + format_number(w));
          continue;
        }
        sample.weight = w;
      }
      return true;
    }
    return false;
  }

 private:
  std::string what_needs_;
};

// TUM RGB-D trajectories: `timestamp tx ty tz qx qy qz qw`, camera -> world.
class TumRotationReader final : public TableRotationReader {
 public:
  using TableRotationReader::TableRotationReader;
  bool next(RotationSample& sample) override {
    while (next_row(sample, 8, "a TUM pose (t tx ty tz qx qy qz qw) needs")) {
      const auto& v = row_.values;
      if (!checked([&] { sample.rotation = file_quaternion(v[7], v[4], v[5], v[6], options_); })) continue;
      sample.time = v[0];
      sample.has_translation = true;
      sample.translation = Eigen::Vector3d(v[1], v[2], v[3]);
      return true;
    }
    return false;
  }
};

// EuRoC ground truth: `timestamp_ns, p_RS_R (3), q_RS (w x y z), ...` with
// further columns (velocity, biases) ignored. q_RS maps sensor (body) S to
// the reference (world) R.
class EurocRotationReader final : public TableRotationReader {
 public:
  using TableRotationReader::TableRotationReader;
  bool next(RotationSample& sample) override {
    while (next_row(sample, 8, "a EuRoC pose (timestamp_ns, p xyz, q wxyz) needs", true)) {
      const auto& v = row_.values;
      if (!checked([&] { sample.rotation = file_quaternion(v[4], v[5], v[6], v[7], options_); })) continue;
      // The exact integer nanoseconds from the text (a double keeps ~16
      // digits). They are kept as int64 (|t| <= 2^63 - 1 ns, to the year
      // 2262; -2^63 is the "no time" mark): a timestamp beyond is refused,
      // never wrapped, and so is a non-integer time (e.g. 1.4e18) whose
      // nanoseconds do not fit.
      const std::string_view text = table_->field_text(0);
      long long ns = 0;
      if (parse_integer(text, &ns) && ns != RotationSample::kNoTimeNs) {
        sample.time_ns = ns;
        sample.time = static_cast<double>(ns / 1000000000) + static_cast<double>(ns % 1000000000) * 1e-9;
      } else if (!(std::abs(v[0]) < 9.2e18) || parse_integer(text, &ns)) {  // beyond int64, or its minimum
        table_->reject(row_.line, "timestamp " + quote_for_message(text) +
                                      " is out of range: EuRoC nanoseconds must fit a signed 64-bit integer "
                                      "(|t| <= 9223372036854775807)");
        continue;
      } else {
        sample.time = v[0] * 1e-9;
      }
      sample.has_translation = true;
      sample.translation = Eigen::Vector3d(v[1], v[2], v[3]);
      return true;
    }
    return false;
  }
};

// KITTI odometry poses: 12 numbers, the 3x4 matrix [R | t] row-major, the
// pose of camera i in the frame of camera 0 (camera -> world).
class KittiRotationReader final : public TableRotationReader {
 public:
  using TableRotationReader::TableRotationReader;
  bool next(RotationSample& sample) override {
    while (next_row(sample, 12, "a KITTI pose (3x4 row-major) needs")) {
      const auto& v = row_.values;
      Eigen::Matrix3d r;
      r << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
      if (!checked([&] { sample.rotation = quat_from_matrix(checked_rotation(r, file_tolerance(options_), "rotation")); }))
        continue;
      sample.id = static_cast<long long>(count_++);
      sample.has_translation = true;
      sample.translation = Eigen::Vector3d(v[3], v[7], v[11]);
      return true;
    }
    return false;
  }

 private:
  std::size_t count_ = 0;
};

// ---- token formats: colmap, g2o, toro, egs ------------------------------------

class TokenRotationReader : public RotationReader {
 public:
  TokenRotationReader(const std::string& path, const RotationReaderOptions& options)
      : lines_(TextLineReader::open(path)), options_(options), bad_(options.lenient, lines_->source()) {}
  const std::string& source() const override { return lines_->source(); }
  std::size_t line() const override { return lines_->line(); }
  std::size_t skipped_rows() const override { return bad_.skipped(); }
  const std::vector<std::string>& skipped_messages() const override { return bad_.messages(); }

 protected:
  // Next line that is neither blank nor a '#' comment, split at white space.
  // Blank means white space only in the one sense of is_ascii_space, the
  // same as the splitter's, so a record always has a first token.
  bool next_record() {
    while (lines_->next_line(text_)) {
      const std::string_view record = trim_ascii_space(text_);
      if (record.empty() || record[0] == '#') continue;
      tokens_ = split_whitespace(record);
      if (tokens_.empty()) continue;  // not reached: a non-blank line has a token
      return true;
    }
    return false;
  }
  // Token k, or "" past the end (callers check field_count() first; this
  // keeps a missing field a rejected row, never an out-of-bounds read).
  std::string_view token(std::size_t k) const { return k < tokens_.size() ? std::string_view(tokens_[k]) : std::string_view(); }
  // tokens_[first, first + n) as finite numbers; false (row rejected) otherwise.
  bool numbers(std::size_t first, std::size_t n, double* out) {
    for (std::size_t k = 0; k < n; ++k) {
      const std::string_view t = token(first + k);
      if (!parse_number(t, &out[k])) {
        bad_.reject(lines_->line(), "field " + std::to_string(first + k + 1) + " " + quote_for_message(t) + " is not a number");
        return false;
      }
      if (!std::isfinite(out[k])) {
        bad_.reject(lines_->line(), "field " + std::to_string(first + k + 1) + " is " + quote_for_message(t) +
                                        ", a finite number is required");
        return false;
      }
    }
    return true;
  }
  // A non-negative int64 id; digits beyond int64 are refused (never wrapped).
  bool integer(std::size_t k, long long* out, const char* what) {
    const std::string_view t = token(k);
    if (!parse_integer(t, out) || *out < 0) {
      const bool digits = !t.empty() && t.find_first_not_of("+0123456789") == std::string_view::npos;
      bad_.reject(lines_->line(), std::string(what) + " " + quote_for_message(t) +
                                      (digits ? " is out of range (ids are at most 9223372036854775807)"
                                              : " is not a non-negative integer"));
      return false;
    }
    return true;
  }
  bool field_count(std::size_t need, const std::string& what, bool at_least = false) {
    if (tokens_.size() == need || (at_least && tokens_.size() > need)) return true;
    std::string m = lines_->unterminated() ? "truncated last line: " : "";
    bad_.reject(lines_->line(), m + what + " has " + (at_least ? "at least " : "") + std::to_string(need) +
                                    " fields, found " + std::to_string(tokens_.size()));
    return false;
  }
  template <typename F>
  bool checked(F&& make) {
    return run_checked(make, [&](const char* what) { bad_.reject(lines_->line(), what); });
  }

  std::unique_ptr<TextLineReader> lines_;
  RotationReaderOptions options_;
  BadRowPolicy bad_;
  std::string text_;
  std::vector<std::string> tokens_;
};

// COLMAP images.txt: per image two lines,
//   IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME
//   POINTS2D[] as (X Y POINT3D_ID) triples, possibly an empty line
// with (q, t) mapping world to camera, x_cam = R(q) x_world + t. rotkit's
// sample is the camera's orientation camera -> world, q_wc = conj(q), and
// its centre c = -R(q)^T t.
class ColmapRotationReader final : public TokenRotationReader {
 public:
  using TokenRotationReader::TokenRotationReader;
  bool next(RotationSample& sample) override {
    while (true) {
      // The image line: blank and comment lines before it are passed over.
      if (!next_record()) return false;
      const std::size_t image_line = lines_->line();
      const bool image_ok = parse_image(sample);
      // The POINTS2D line always follows, even when empty. A file that ends
      // right after an image line has an empty last POINTS2D line.
      std::string points;
      if (lines_->next_line(points)) {
        const auto t = split_whitespace(points);
        bool ok = t.size() % 3 == 0;
        double d;
        for (std::size_t k = 0; ok && k < t.size(); ++k) ok = parse_number(t[k], &d);
        if (!ok) {
          bad_.reject(lines_->line(), "the POINTS2D line of image line " + std::to_string(image_line) +
                                          " needs (X Y POINT3D_ID) triples of numbers, found " +
                                          std::to_string(t.size()) + " fields");
          continue;
        }
      }
      if (image_ok) return true;
    }
  }

 private:
  bool parse_image(RotationSample& sample) {
    if (!field_count(10, "a COLMAP image line (IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME)", true)) return false;
    long long id = 0, camera = 0;
    double v[7];
    if (!integer(0, &id, "IMAGE_ID") || !numbers(1, 7, v) || !integer(8, &camera, "CAMERA_ID")) return false;
    Eigen::Quaterniond q_cw;
    if (!checked([&] { q_cw = file_quaternion(v[0], v[1], v[2], v[3], options_); })) return false;
    const Eigen::Vector3d centre = -(q_cw.conjugate() * Eigen::Vector3d(v[4], v[5], v[6]));
    if (!centre.allFinite()) {
      // |T| near DBL_MAX: rotating it can overflow.
      bad_.reject(lines_->line(), "the camera centre -R^T T overflows (|T| too large)");
      return false;
    }
    reset(sample);
    sample.line = lines_->line();
    sample.rotation = canonical(q_cw.conjugate());
    sample.has_translation = true;
    sample.translation = centre;
    sample.id = id;
    sample.camera_id = camera;
    // NAME is the rest of the line (it may contain spaces): past 9 tokens
    // and the white space after them (field_count() made sure there is a 10th).
    const std::string_view record = trim_ascii_space(text_);
    std::size_t pos = 0;
    for (int k = 0; k < 9; ++k) {
      while (pos < record.size() && is_ascii_space(record[pos])) ++pos;
      while (pos < record.size() && !is_ascii_space(record[pos])) ++pos;
    }
    while (pos < record.size() && is_ascii_space(record[pos])) ++pos;
    sample.name = std::string(record.substr(pos));
    return true;
  }
};

// Shared by the graph formats: which part to deliver, decided by the first
// record in `automatic` mode.
class GraphRotationReader : public TokenRotationReader {
 public:
  GraphRotationReader(const std::string& path, const RotationReaderOptions& options)
      : TokenRotationReader(path, options), want_(options.graph) {}

 protected:
  // true when a record of this kind is delivered.
  bool wanted(bool is_edge) {
    if (want_ == GraphElements::automatic) want_ = is_edge ? GraphElements::edges : GraphElements::vertices;
    return is_edge ? want_ == GraphElements::edges : want_ == GraphElements::vertices;
  }
  // Edge information given in the file's error convention (translation,
  // rotation) with `rotation_scale` = d(file's rotation error)/d(e): stored
  // in rotkit's convention, and the weight 3 / trace(Sigma_rot).
  bool set_information(RotationSample& s, const double* upper21, double rotation_scale) {
    Eigen::Matrix<double, 6, 6> info;
    int k = 0;
    for (int r = 0; r < 6; ++r)
      for (int c = r; c < 6; ++c) info(r, c) = info(c, r) = upper21[k++];
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) info(r, c) *= (r >= 3 ? rotation_scale : 1.0) * (c >= 3 ? rotation_scale : 1.0);
    double weight = 0;
    if (!rotation_weight_from_information(info, &weight)) {
      bad_.reject(lines_->line(), "information matrix: its rotation part is not positive definite");
      return false;
    }
    s.has_information = true;
    s.information = info;
    s.weight = weight;
    return true;
  }
  GraphElements want_;
};

// g2o 3D: VERTEX_SE3:QUAT id x y z qx qy qz qw
//         EDGE_SE3:QUAT i j x y z qx qy qz qw I(21, upper triangle row-major)
// Vertex pose T_i maps body to world; the edge measures T_ij = T_i^-1 T_j,
// so R_ij = R_i^T R_j = between(R_i, R_j). The information is for g2o's error
// (t, q.vec) whose rotation part is half the rotation vector.
class G2oRotationReader final : public GraphRotationReader {
 public:
  using GraphRotationReader::GraphRotationReader;
  bool next(RotationSample& sample) override {
    while (next_record()) {
      const std::string& tag = tokens_[0];
      if (tag == "VERTEX_SE3:QUAT") {
        if (!field_count(9, "VERTEX_SE3:QUAT (id x y z qx qy qz qw)")) continue;
        long long id;
        double v[7];
        if (!integer(1, &id, "vertex id") || !numbers(2, 7, v)) continue;
        RotationSample s;
        if (!pose(v, s)) continue;
        s.id = id;
        if (!wanted(false)) continue;
        sample = s;
        return true;
      }
      if (tag == "EDGE_SE3:QUAT") {
        if (!field_count(31, "EDGE_SE3:QUAT (i j x y z qx qy qz qw and 21 information entries)")) continue;
        long long i, j;
        double v[28];
        if (!integer(1, &i, "vertex id") || !integer(2, &j, "vertex id") || !numbers(3, 28, v)) continue;
        RotationSample s;
        if (!pose(v, s)) continue;
        // d(q.vec)/d(e) = 1/2 for q = exp(e) near the identity.
        if (!set_information(s, v + 7, 0.5)) continue;
        s.from_id = i;
        s.to_id = j;
        if (!wanted(true)) continue;
        sample = s;
        return true;
      }
      if (tag == "FIX") continue;  // gauge fixing, no rotation
      if (tag == "VERTEX_SE2" || tag == "EDGE_SE2") {
        bad_.reject(lines_->line(), "2D record " + tag + ": rotkit reads 3D pose graphs (VERTEX_SE3:QUAT, EDGE_SE3:QUAT)");
        continue;
      }
      bad_.reject(lines_->line(),
                  "unknown record type " + quote_for_message(tag) + " (expected VERTEX_SE3:QUAT, EDGE_SE3:QUAT or FIX)");
    }
    return false;
  }

 private:
  bool pose(const double* v, RotationSample& s) {
    s.line = lines_->line();
    if (!checked([&] { s.rotation = file_quaternion(v[6], v[3], v[4], v[5], options_); })) return false;
    s.has_translation = true;
    s.translation = Eigen::Vector3d(v[0], v[1], v[2]);
    return true;
  }
};

// TORO 3D: VERTEX3 id x y z roll pitch yaw
//          EDGE3 i j x y z roll pitch yaw I(21, upper triangle row-major)
// R = Rz(yaw) Ry(pitch) Rx(roll) (rotkit's euler "xyz", extrinsic), the same
// frames as g2o. The roll-pitch-yaw error of a small rotation is its rotation
// vector to first order, so the information is taken as is.
class ToroRotationReader final : public GraphRotationReader {
 public:
  using GraphRotationReader::GraphRotationReader;
  bool next(RotationSample& sample) override {
    while (next_record()) {
      const std::string& tag = tokens_[0];
      if (tag == "VERTEX3") {
        if (!field_count(8, "VERTEX3 (id x y z roll pitch yaw)")) continue;
        long long id;
        double v[6];
        if (!integer(1, &id, "vertex id") || !numbers(2, 6, v)) continue;
        RotationSample s = pose(v);
        s.id = id;
        if (!wanted(false)) continue;
        sample = s;
        return true;
      }
      if (tag == "EDGE3") {
        if (!field_count(30, "EDGE3 (i j x y z roll pitch yaw and 21 information entries)")) continue;
        long long i, j;
        double v[27];
        if (!integer(1, &i, "vertex id") || !integer(2, &j, "vertex id") || !numbers(3, 27, v)) continue;
        RotationSample s = pose(v);
        if (!set_information(s, v + 6, 1.0)) continue;
        s.from_id = i;
        s.to_id = j;
        if (!wanted(true)) continue;
        sample = s;
        return true;
      }
      if (tag == "VERTEX2" || tag == "EDGE2" || tag == "VERTEX" || tag == "EDGE") {
        bad_.reject(lines_->line(), "2D record " + tag + ": rotkit reads 3D TORO graphs (VERTEX3, EDGE3)");
        continue;
      }
      bad_.reject(lines_->line(), "unknown record type " + quote_for_message(tag) + " (expected VERTEX3 or EDGE3)");
    }
    return false;
  }

 private:
  RotationSample pose(const double* v) {
    RotationSample s;
    s.line = lines_->line();
    static const EulerSequence kRollPitchYaw = EulerSequence::parse("xyz");
    s.rotation = canonical(quat_from_euler(Eigen::Vector3d(v[3], v[4], v[5]), kRollPitchYaw, AngleUnit::radians));
    s.has_translation = true;
    s.translation = Eigen::Vector3d(v[0], v[1], v[2]);
    return s;
  }
};

// 1DSfM EGs.txt: `i j R_ij(9, row-major) t_ij(3)` with R_ij = R_i R_j^T for
// world -> camera rotations R_i (Wilson and Snavely, ECCV 2014, dataset
// notes), i.e. R_ij = between(C_i, C_j) for the camera -> world orientations
// C_i = R_i^T: rotkit's edge rotation as written. t_ij is the position of
// camera j in camera i's frame. No information: weight 1.
class EgsRotationReader final : public TokenRotationReader {
 public:
  using TokenRotationReader::TokenRotationReader;
  bool next(RotationSample& sample) override {
    while (next_record()) {
      if (!field_count(14, "an EGs line (i j R(9) t(3))")) continue;
      long long i, j;
      double v[12];
      if (!integer(0, &i, "camera index") || !integer(1, &j, "camera index") || !numbers(2, 12, v)) continue;
      Eigen::Matrix3d r;
      r << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
      RotationSample s;
      s.line = lines_->line();
      if (!checked([&] { s.rotation = quat_from_matrix(checked_rotation(r, file_tolerance(options_), "R_ij")); }))
        continue;
      s.has_translation = true;
      s.translation = Eigen::Vector3d(v[9], v[10], v[11]);
      s.from_id = i;
      s.to_id = j;
      sample = s;
      return true;
    }
    return false;
  }
};

// BROAD: the optical quaternion of every row that has one.
class BroadRotationReader final : public RotationReader {
 public:
  BroadRotationReader(const std::string& path, const RotationReaderOptions& options) {
    BroadReader::Options o;
    o.lenient = options.lenient;
    o.quaternion_tolerance = file_tolerance(options);
    reader_ = BroadReader::open(path, o);
  }
  bool next(RotationSample& sample) override {
    while (reader_->next(broad_)) {
      if (!broad_.has_optical) {
        ++missing_;
        if (messages_.size() < BadRowPolicy::kKeptMessages) {
          messages_.push_back(reader_->source() + ":" + std::to_string(broad_.line) +
                              ": no optical orientation (NaN), row skipped");
        }
        continue;
      }
      reset(sample);
      sample.line = broad_.line;
      sample.rotation = broad_.optical;
      sample.time = broad_.time_s;
      sample.id = static_cast<long long>(broad_.index);
      sample.has_translation = broad_.has_optical_position;
      sample.translation = broad_.optical_position;
      return true;
    }
    return false;
  }
  const std::string& source() const override { return reader_->source(); }
  std::size_t line() const override { return reader_->line(); }
  std::size_t skipped_rows() const override { return reader_->skipped() + missing_; }
  const std::vector<std::string>& skipped_messages() const override {
    all_messages_ = reader_->skipped_messages();
    for (const auto& m : messages_) {
      if (all_messages_.size() < BadRowPolicy::kKeptMessages) all_messages_.push_back(m);
    }
    return all_messages_;
  }

 private:
  std::unique_ptr<BroadReader> reader_;
  BroadSample broad_;
  std::size_t missing_ = 0;
  std::vector<std::string> messages_;
  mutable std::vector<std::string> all_messages_;
};

}  // namespace

std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, RotationFormat format,
                                                     const RotationReaderOptions& options) {
  const bool graph = format == RotationFormat::g2o || format == RotationFormat::toro || format == RotationFormat::egs;
  if (!graph && options.graph != GraphElements::automatic) {
    throw InvalidInput(std::string("the graph part (vertices or edges) applies to g2o, toro and egs, not ") +
                       to_string(format));
  }
  if (format != RotationFormat::csv && (options.weights || options.times)) {
    throw InvalidInput(std::string("weight and time columns are options of the csv format; ") + to_string(format) +
                       " has its own columns");
  }
  switch (format) {
    case RotationFormat::csv: return std::make_unique<CsvRotationReader>(path, options);
    case RotationFormat::tum: return std::make_unique<TumRotationReader>(path, options);
    case RotationFormat::euroc: return std::make_unique<EurocRotationReader>(path, options);
    case RotationFormat::kitti: return std::make_unique<KittiRotationReader>(path, options);
    case RotationFormat::colmap: return std::make_unique<ColmapRotationReader>(path, options);
    case RotationFormat::g2o: return std::make_unique<G2oRotationReader>(path, options);
    case RotationFormat::toro: return std::make_unique<ToroRotationReader>(path, options);
    case RotationFormat::egs:
      if (options.graph == GraphElements::vertices) {
        throw InvalidInput(path + ": egs files hold relative rotations (edges) only, no vertex orientations");
      }
      return std::make_unique<EgsRotationReader>(path, options);
    case RotationFormat::broad: return std::make_unique<BroadRotationReader>(path, options);
  }
  throw InvalidInput("unknown format");
}

std::vector<RotationSample> read_rotations(const std::string& path, RotationFormat format,
                                           const RotationReaderOptions& options) {
  auto reader = open_rotation_reader(path, format, options);
  std::vector<RotationSample> out;
  RotationSample s;
  while (reader->next(s)) out.push_back(s);
  return out;
}

}  // namespace data
}  // namespace rotkit
