// toro 3D pose graphs:
//   VERTEX3 id x y z roll pitch yaw
//   EDGE3 i j x y z roll pitch yaw I(21, upper triangle row-major)
// R = Rz(yaw) Ry(pitch) Rx(roll) (rotkit's euler "xyz", extrinsic), the same
// frames as g2o. The roll-pitch-yaw error of a small rotation is its rotation
// vector to first order, so the information is taken as is.
#include "format_support.h"

#include "rotkit/core/convert.h"
#include "rotkit/core/euler.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

const EulerSequence& roll_pitch_yaw() {
  static const EulerSequence sequence = EulerSequence::parse("xyz");
  return sequence;
}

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
    s.rotation = canonical(quat_from_euler(Eigen::Vector3d(v[3], v[4], v[5]), roll_pitch_yaw(), AngleUnit::radians));
    s.has_translation = true;
    s.translation = Eigen::Vector3d(v[0], v[1], v[2]);
    return s;
  }
};

class ToroWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    const Eigen::Vector3d rpy = euler_from_quat(canonical(s.rotation), roll_pitch_yaw()).angles;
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

}  // namespace

FileFormat toro_format() {
  FileFormat f;
  f.name = "toro";
  f.extensions = ".graph";
  f.summary = "`VERTEX3 id x y z roll pitch yaw`, `EDGE3 i j ...` + 21 information entries; "
              "R = Rz(yaw) Ry(pitch) Rx(roll), frames as g2o";
  f.traits.orientations = true;
  f.traits.positions = true;
  f.traits.relative_rotations = true;
  f.traits.information = true;
  f.traits.ids = true;
  f.traits.rotation = RotationLayout::roll_pitch_yaw;
  f.rotation_reader = open_reader<ToroRotationReader>;
  f.rotation_writer = make_writer<ToroWriter>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
