// euroc: EuRoC MAV ground truth, `timestamp_ns, p_RS_R (3), q_RS (w x y z),
// ...` with further columns (velocity, biases) ignored. q_RS maps the sensor
// (body) S to the reference (world) R: as written. The integer nanoseconds
// are kept exactly (RotationSample::time_ns).
#include "format_support.h"

#include <cmath>

#include "rotkit/core/convert.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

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

}  // namespace

FileFormat euroc_format() {
  FileFormat f;
  f.name = "euroc";
  f.extensions = ".csv";
  f.summary = "`timestamp_ns,px,py,pz,qw,qx,qy,qz[,...]`; body (S) -> world (R), as written; exact ns in time_ns";
  f.traits.orientations = true;
  f.traits.positions = true;
  f.traits.times = true;
  f.traits.rotation = RotationLayout::quaternion_wxyz;
  f.rotation_reader = open_reader<EurocRotationReader>;
  f.rotation_writer = make_writer<EurocWriter>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
