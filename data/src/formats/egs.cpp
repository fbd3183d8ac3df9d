// egs: 1DSfM EGs.txt, `i j R_ij(9, row-major) t_ij(3)`. 1DSfM defines
// R_ij = R_i R_j^T for Bundler's world -> camera rotations R_i (Wilson and
// Snavely, ECCV 2014; their SfM_Init scripts/coords_demo.py compares EGs.txt
// with gt_bundle.out by exactly this formula), and t_ij is the direction to
// camera j in camera i's frame. For the camera -> world orientations
// C_i = R_i^T that rotkit's views carry, R_i R_j^T = C_i^T C_j = between(C_i,
// C_j): rotkit's edge rotation, as written, no transpose. The real Madrid
// Metropolis file confirms it: its triangles close as R_ij R_jk = R_ik
// (tests/data/test_view_graph.cpp, EgsTrianglesCloseInRotkitsOrder), not in
// the transposed order. Edges only, no information: weight 1 (information I).
#include "format_support.h"

#include "rotkit/core/convert.h"
#include "rotkit/core/projection.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

class EgsRotationReader final : public TokenRotationReader {
 public:
  using TokenRotationReader::TokenRotationReader;
  bool next(RotationSample& sample) override {
    while (next_record()) {
      if (!field_count(14, "an EGs line (i j R(9) t(3))")) continue;
      long long i, j;
      double v[12];
      if (!signed_integer(0, &i, "camera index") || !signed_integer(1, &j, "camera index") || !numbers(2, 12, v)) continue;
      Eigen::Matrix3d r;
      r << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
      RotationSample s;
      s.line = line();
      if (!checked([&] { s.rotation = quat_from_matrix(checked_rotation(r, file_tolerance(options_), "R_ij")); }))
        continue;
      s.has_translation = true;
      s.translation = Eigen::Vector3d(v[9], v[10], v[11]);
      s.from_id = i;
      s.to_id = j;
      s.edge = true;
      sample = s;
      return true;
    }
    return false;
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

FileFormat egs_format() {
  FileFormat f;
  f.name = "egs";
  f.extensions = ".txt";
  f.summary = "1DSfM EGs.txt `i j R_ij(9, row-major) t_ij(3)`, R_ij = R_i R_j^T of world -> camera R_i, i.e. "
              "between(C_i, C_j) of camera -> world C_i = R_i^T: taken as is";
  f.traits.positions = true;
  f.traits.relative_rotations = true;
  f.traits.rotation = RotationLayout::matrix_row_major;
  f.rotation_reader = open_reader<EgsRotationReader>;
  f.rotation_writer = make_writer<EgsWriter>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
