// g2o pose graphs, 3D and planar:
//   VERTEX_SE3:QUAT id x y z qx qy qz qw
//   EDGE_SE3:QUAT i j x y z qx qy qz qw I(21, upper triangle row-major)
//   VERTEX_SE2 id x y theta
//   EDGE_SE2 i j dx dy dtheta I(6: the upper triangle of (x, y, theta))
// Vertex pose T_i maps body to world; the edge measures T_ij = T_i^-1 T_j,
// so R_ij = R_i^T R_j = between(R_i, R_j). The 3D information is for g2o's
// error (t, q.vec) whose rotation part is half the rotation vector: its
// rotation rows and columns are halved on reading, doubled on writing. A
// planar pose is the rotation Rz(theta) with the position (x, y, 0); g2o's
// SE2 angle error is e_z itself (information taken as is; the tilts, which a
// planar edge does not measure, get theta's entry: see
// set_planar_information). Ids are any int64 (negative ones kept). Writing
// is always 3D (EDGE_SE3:QUAT).
#include "format_support.h"

#include <cmath>

#include "rotkit/core/convert.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

class G2oRotationReader final : public GraphRotationReader {
 public:
  using GraphRotationReader::GraphRotationReader;
  bool next(RotationSample& sample) override {
    while (next_record()) {
      const std::string_view tag = tokens_[0];
      if (tag == "VERTEX_SE3:QUAT") {
        if (!field_count(9, "VERTEX_SE3:QUAT (id x y z qx qy qz qw)")) continue;
        long long id;
        double v[7];
        if (!signed_integer(1, &id, "vertex id") || !numbers(2, 7, v)) continue;
        RotationSample s;
        if (!pose(v, s)) continue;
        if (!deliver_vertex(s, id, sample)) continue;
        return true;
      }
      if (tag == "EDGE_SE3:QUAT") {
        if (!field_count(31, "EDGE_SE3:QUAT (i j x y z qx qy qz qw and 21 information entries)")) continue;
        long long i, j;
        double v[28];
        if (!signed_integer(1, &i, "vertex id") || !signed_integer(2, &j, "vertex id") || !numbers(3, 28, v)) continue;
        RotationSample s;
        if (!pose(v, s)) continue;
        // d(q.vec)/d(e) = 1/2 for q = exp(e) near the identity.
        if (!set_information(s, v + 7, 0.5)) continue;
        if (!deliver_edge(s, i, j, sample)) continue;
        return true;
      }
      if (tag == "VERTEX_SE2") {
        if (!field_count(5, "VERTEX_SE2 (id x y theta)")) continue;
        long long id;
        double v[3];
        if (!signed_integer(1, &id, "vertex id") || !numbers(2, 3, v)) continue;
        RotationSample s = planar_pose(v);
        if (!deliver_vertex(s, id, sample)) continue;
        return true;
      }
      if (tag == "EDGE_SE2") {
        if (!field_count(12, "EDGE_SE2 (i j dx dy dtheta and 6 information entries)")) continue;
        long long i, j;
        double v[9];
        if (!signed_integer(1, &i, "vertex id") || !signed_integer(2, &j, "vertex id") || !numbers(3, 9, v)) continue;
        RotationSample s = planar_pose(v);
        Eigen::Matrix3d info;  // g2o: I11 I12 I13 I22 I23 I33 over (x, y, theta)
        info << v[3], v[4], v[5], v[4], v[6], v[7], v[5], v[7], v[8];
        if (!set_planar_information(s, info)) continue;
        if (!deliver_edge(s, i, j, sample)) continue;
        return true;
      }
      if (tag == "FIX") continue;  // gauge fixing, no rotation
      bad_.reject(line(), "unknown record type " + quote_for_message(tag) +
                                      " (expected VERTEX_SE3:QUAT, EDGE_SE3:QUAT, VERTEX_SE2, EDGE_SE2 or FIX)");
    }
    return false;
  }

 private:
  bool pose(const double* v, RotationSample& s) {
    s.line = line();
    if (!checked([&] { s.rotation = file_quaternion(v[6], v[3], v[4], v[5], options_); })) return false;
    s.has_translation = true;
    s.translation = Eigen::Vector3d(v[0], v[1], v[2]);
    return true;
  }
};

class G2oWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    const Eigen::Quaterniond q = canonical(s.rotation);
    const Eigen::Vector3d t = translation_of(s);
    if (s.is_edge()) {
      line_ = "EDGE_SE3:QUAT " + std::to_string(s.from_id) + ' ' + std::to_string(s.to_id);
    } else {
      line_ = "VERTEX_SE3:QUAT " + std::to_string(s.has_vertex_id() ? s.id : static_cast<long long>(count_));
    }
    for (int k = 0; k < 3; ++k) put(line_, t[k], ' ');
    for (double c : {q.x(), q.y(), q.z(), q.w()}) put(line_, c, ' ');
    // g2o's rotation error q.vec is e/2: I_g2o = S^-1 I S^-1 with S = diag(1,1,1,1/2,1/2,1/2).
    if (s.is_edge()) put_upper_triangle(line_, information_of(s), 2.0);
    emit(line_);
  }
};

}  // namespace

FileFormat g2o_format() {
  FileFormat f;
  f.name = "g2o";
  f.extensions = ".g2o";
  f.summary = "`VERTEX_SE3:QUAT id x y z qx qy qz qw` (body -> world), `EDGE_SE3:QUAT i j ...` + 21 information "
              "entries (R_ij = R_i^T R_j); planar `VERTEX_SE2 id x y theta`, `EDGE_SE2 i j dx dy dtheta` + 6 "
              "(rotations about z); written as 3D";
  f.traits.orientations = true;
  f.traits.positions = true;
  f.traits.relative_rotations = true;
  f.traits.information = true;
  f.traits.ids = true;
  f.traits.rotation = RotationLayout::quaternion_xyzw;
  f.rotation_reader = open_reader<G2oRotationReader>;
  f.rotation_writer = make_writer<G2oWriter>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
