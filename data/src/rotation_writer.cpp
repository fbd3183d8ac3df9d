#include "rotkit/data/rotation_writer.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/euler.h"

namespace rotkit {
namespace data {

std::string format_exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

namespace {

// Every number a writer puts in a file: the readers refuse inf and NaN, so
// a value that is not finite (a translation that overflowed when moved to
// another frame, an information entry doubled past DBL_MAX) is refused
// here rather than written into a file that cannot be read back.
std::string finite_text(double v) {
  if (!std::isfinite(v)) throw InvalidInput("a value to write is " + format_number(v) + ", not a finite number");
  return format_exact(v);
}

class LineWriter : public RotationWriter {
 public:
  LineWriter(std::ostream& out, const RotationWriterOptions& options) : out_(out), options_(options) {}

 protected:
  double time_of(const RotationSample& s) const { return std::isnan(s.time) ? static_cast<double>(count_) : s.time; }
  Eigen::Vector3d translation_of(const RotationSample& s) const {
    return s.has_translation ? s.translation : Eigen::Vector3d::Zero();
  }
  void require_pose(const RotationSample& s, const char* format) const {
    if (s.is_edge()) {
      throw InvalidInput(std::string("line ") + std::to_string(s.line) + ": an edge (relative rotation " +
                         std::to_string(s.from_id) + " -> " + std::to_string(s.to_id) + ") cannot be written as a " +
                         format + " pose; write edges as g2o, toro, egs or csv");
    }
  }
  void put(std::string& line, double v, char sep) {
    if (!line.empty()) line += sep;
    line += finite_text(v);
  }
  void emit(std::string& line) {
    line += '\n';
    out_ << line;
    line.clear();
    ++count_;
  }
  std::ostream& out_;
  RotationWriterOptions options_;
  std::string line_;
  bool header_done_ = false;
};

class CsvWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    const Representation& rep = options_.representation;
    if (!header_done_ && options_.csv_header) {
      std::string h = "# ";
      if (options_.times) h += "t,";
      h += rep.name();
      if (rep.kind == Representation::Kind::quat) h += std::string(" ") + to_string(options_.values.order);
      if (options_.weights) h += ",weight";
      out_ << h << '\n';
    }
    header_done_ = true;
    double v[9];
    values_from_rotation(s.rotation, rep, options_.values, v);
    if (options_.times) put(line_, time_of(s), ',');
    for (int k = 0; k < rep.size(); ++k) put(line_, v[k], ',');
    if (options_.weights) put(line_, s.weight, ',');
    emit(line_);
  }
};

class TumWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    require_pose(s, "TUM");
    if (!header_done_ && options_.header) out_ << "# timestamp tx ty tz qx qy qz qw\n";
    header_done_ = true;
    const Eigen::Quaterniond q = canonical(s.rotation);
    const Eigen::Vector3d t = translation_of(s);
    put(line_, time_of(s), ' ');
    for (int k = 0; k < 3; ++k) put(line_, t[k], ' ');
    for (double c : {q.x(), q.y(), q.z(), q.w()}) put(line_, c, ' ');
    emit(line_);
  }
};

class EurocWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    require_pose(s, "EuRoC");
    if (!header_done_ && options_.header) {
      out_ << "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
    }
    header_done_ = true;
    long long ns;
    if (s.time_ns != RotationSample::kNoTimeNs) {
      ns = s.time_ns;
    } else {
      const double t = time_of(s);
      // EuRoC's integer nanoseconds are int64 (|t| < 9.2e9 s, to the year
      // 2262): a time beyond cannot be written, and is refused rather than
      // wrapped to another number.
      if (!(std::abs(t) < 9.2e9)) {
        throw InvalidInput("line " + std::to_string(s.line) + ": time " + format_number(t) +
                           " s does not fit EuRoC's signed 64-bit nanoseconds (|t| < 9.2e9 s)");
      }
      // Whole seconds and the fraction apart, so that ~1e9 s keeps its ns.
      const double whole = std::floor(t);
      ns = static_cast<long long>(whole) * 1000000000LL + std::llround((t - whole) * 1e9);
    }
    line_ = std::to_string(ns);
    const Eigen::Quaterniond q = canonical(s.rotation);
    const Eigen::Vector3d t = translation_of(s);
    for (int k = 0; k < 3; ++k) put(line_, t[k], ',');
    for (double c : {q.w(), q.x(), q.y(), q.z()}) put(line_, c, ',');
    emit(line_);
  }
};

class KittiWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    require_pose(s, "KITTI");
    const Eigen::Matrix3d r = matrix_from_quat(canonical(s.rotation));
    const Eigen::Vector3d t = translation_of(s);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) put(line_, r(i, j), ' ');
      put(line_, t[i], ' ');
    }
    emit(line_);
  }
};

// World -> camera: q_cw = conj(q_wc), t = -R_cw c.
class ColmapWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    require_pose(s, "COLMAP");
    if (!header_done_ && options_.header) {
      out_ << "# Image list with two lines of data per image:\n"
              "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
              "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
              "# Written by rotkit: (Q, T) map world to camera, x_cam = R(Q) x_world + T.\n";
    }
    header_done_ = true;
    const Eigen::Quaterniond q_cw = canonical(Eigen::Quaterniond(s.rotation.conjugate()));
    const Eigen::Vector3d t = -(q_cw * translation_of(s));
    const long long id = s.id >= 0 ? s.id : static_cast<long long>(count_) + 1;
    line_ = std::to_string(id);
    for (double c : {q_cw.w(), q_cw.x(), q_cw.y(), q_cw.z()}) put(line_, c, ' ');
    for (int k = 0; k < 3; ++k) put(line_, t[k], ' ');
    line_ += ' ' + std::to_string(s.camera_id >= 0 ? s.camera_id : 1);
    line_ += ' ' + (s.name.empty() ? "image_" + std::to_string(id) : s.name);
    line_ += '\n';  // the POINTS2D line: none
    emit(line_);
  }
};

Eigen::Matrix<double, 6, 6> information_of(const RotationSample& s) {
  return s.has_information ? s.information : Eigen::Matrix<double, 6, 6>(s.weight * Eigen::Matrix<double, 6, 6>::Identity());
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

class G2oWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    const Eigen::Quaterniond q = canonical(s.rotation);
    const Eigen::Vector3d t = translation_of(s);
    if (s.is_edge()) {
      line_ = "EDGE_SE3:QUAT " + std::to_string(s.from_id) + ' ' + std::to_string(s.to_id);
    } else {
      line_ = "VERTEX_SE3:QUAT " + std::to_string(s.id >= 0 ? s.id : static_cast<long long>(count_));
    }
    for (int k = 0; k < 3; ++k) put(line_, t[k], ' ');
    for (double c : {q.x(), q.y(), q.z(), q.w()}) put(line_, c, ' ');
    // g2o's rotation error q.vec is e/2: I_g2o = S^-1 I S^-1 with S = diag(1,1,1,1/2,1/2,1/2).
    if (s.is_edge()) put_upper_triangle(line_, information_of(s), 2.0);
    emit(line_);
  }
};

class ToroWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    static const EulerSequence kRollPitchYaw = EulerSequence::parse("xyz");
    const Eigen::Vector3d rpy = euler_from_quat(canonical(s.rotation), kRollPitchYaw).angles;
    const Eigen::Vector3d t = translation_of(s);
    if (s.is_edge()) {
      line_ = "EDGE3 " + std::to_string(s.from_id) + ' ' + std::to_string(s.to_id);
    } else {
      line_ = "VERTEX3 " + std::to_string(s.id >= 0 ? s.id : static_cast<long long>(count_));
    }
    for (int k = 0; k < 3; ++k) put(line_, t[k], ' ');
    for (int k = 0; k < 3; ++k) put(line_, rpy[k], ' ');
    if (s.is_edge()) put_upper_triangle(line_, information_of(s), 1.0);
    emit(line_);
  }
};

class EgsWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    if (!s.is_edge()) {
      throw InvalidInput("line " + std::to_string(s.line) +
                         ": egs holds relative rotations (edges i j); this sample is an absolute orientation");
    }
    const Eigen::Matrix3d r = matrix_from_quat(canonical(s.rotation));
    const Eigen::Vector3d t = translation_of(s);
    line_ = std::to_string(s.from_id) + ' ' + std::to_string(s.to_id);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) put(line_, r(i, j), ' ');
    for (int k = 0; k < 3; ++k) put(line_, t[k], ' ');
    emit(line_);
  }
};

}  // namespace

std::unique_ptr<RotationWriter> make_rotation_writer(std::ostream& out, RotationFormat format,
                                                     const RotationWriterOptions& options) {
  switch (format) {
    case RotationFormat::csv: return std::make_unique<CsvWriter>(out, options);
    case RotationFormat::tum: return std::make_unique<TumWriter>(out, options);
    case RotationFormat::euroc: return std::make_unique<EurocWriter>(out, options);
    case RotationFormat::kitti: return std::make_unique<KittiWriter>(out, options);
    case RotationFormat::colmap: return std::make_unique<ColmapWriter>(out, options);
    case RotationFormat::g2o: return std::make_unique<G2oWriter>(out, options);
    case RotationFormat::toro: return std::make_unique<ToroWriter>(out, options);
    case RotationFormat::egs: return std::make_unique<EgsWriter>(out, options);
    case RotationFormat::broad: break;
  }
  throw InvalidInput("there is no broad writer: BROAD is a sensor recording (write the rotations as csv)");
}

}  // namespace data
}  // namespace rotkit
