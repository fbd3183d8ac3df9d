// toro 3D pose graphs:
//   VERTEX3 id x y z roll pitch yaw
//   EDGE3 i j x y z roll pitch yaw I(21, upper triangle row-major)
//   VERTEX2 id x y theta
//   EDGE2 i j dx dy dtheta Ixx Ixy Iyy Itt Ixt Iyt   (TORO's own order)
// R = Rz(yaw) Ry(pitch) Rx(roll) (rotkit's euler "xyz", extrinsic), the same
// frames as g2o. The roll-pitch-yaw error of a small rotation is its rotation
// vector to first order, so the information is taken as is. Planar records
// are rotations about z with positions (x, y, 0), their information placed
// as for g2o's EDGE_SE2 (GraphRotationReader::set_planar_information). Ids
// are any int64. Writing is always 3D (EDGE3).
#include "format_support.h"

#include <cmath>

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
      const std::string_view tag = tokens_[0];
      if (tag == "VERTEX3") {
        if (!field_count(8, "VERTEX3 (id x y z roll pitch yaw)")) continue;
        long long id;
        double v[6];
        if (!signed_integer(1, &id, "vertex id") || !numbers(2, 6, v)) continue;
        RotationSample s = pose(v);
        if (!deliver_vertex(s, id, sample)) continue;
        return true;
      }
      if (tag == "EDGE3") {
        if (!field_count(30, "EDGE3 (i j x y z roll pitch yaw and 21 information entries)")) continue;
        long long i, j;
        double v[27];
        if (!signed_integer(1, &i, "vertex id") || !signed_integer(2, &j, "vertex id") || !numbers(3, 27, v)) continue;
        RotationSample s = pose(v);
        if (!set_information(s, v + 6, 1.0)) continue;
        if (!deliver_edge(s, i, j, sample)) continue;
        return true;
      }
      if (tag == "VERTEX2") {
        if (!field_count(5, "VERTEX2 (id x y theta)")) continue;
        long long id;
        double v[3];
        if (!signed_integer(1, &id, "vertex id") || !numbers(2, 3, v)) continue;
        RotationSample s = planar_pose(v);
        if (!deliver_vertex(s, id, sample)) continue;
        return true;
      }
      if (tag == "EDGE2") {
        if (!field_count(12, "EDGE2 (i j dx dy dtheta and 6 information entries)")) continue;
        long long i, j;
        double v[9];
        if (!signed_integer(1, &i, "vertex id") || !signed_integer(2, &j, "vertex id") || !numbers(3, 9, v)) continue;
        RotationSample s = planar_pose(v);
        // TORO: Ixx Ixy Iyy Itt Ixt Iyt.
        Eigen::Matrix3d info;
        info << v[3], v[4], v[7], v[4], v[5], v[8], v[7], v[8], v[6];
        if (!set_planar_information(s, info)) continue;
        if (!deliver_edge(s, i, j, sample)) continue;
        return true;
      }
      bad_.reject(line(), "unknown record type " + quote_for_message(tag) +
                                      " (expected VERTEX3, EDGE3, VERTEX2 or EDGE2)");
    }
    return false;
  }

 private:
  RotationSample pose(const double* v) {
    RotationSample s;
    s.line = line();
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
      line_ = "VERTEX3 " + std::to_string(s.has_vertex_id() ? s.id : static_cast<long long>(count_));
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
              "R = Rz(yaw) Ry(pitch) Rx(roll), frames as g2o; planar `VERTEX2 id x y theta`, `EDGE2 i j dx dy "
              "dtheta` + 6 in TORO's order (rotations about z); written as 3D";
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
