// kitti: KITTI odometry poses, 12 numbers per row, the 3x4 matrix [R | t]
// row-major, the pose of camera i in the frame of camera 0 (camera -> world),
// as written. No time column: samples carry their row index as id, and their
// times come from KITTI's times.txt beside the poses (one time per pose) when
// given (RotationReaderOptions::times_path; written through
// RotationWriterOptions::times_out).
#include "format_support.h"

#include "rotkit/core/convert.h"
#include "rotkit/core/projection.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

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

}  // namespace

FileFormat kitti_format() {
  FileFormat f;
  f.name = "kitti";
  f.extensions = ".txt";
  f.summary = "12 numbers, `[R|t]` 3x4 row-major; camera i -> camera 0 (world), as written; times in a side "
              "file (times.txt)";
  f.traits.orientations = true;
  f.traits.positions = true;
  f.traits.rotation = RotationLayout::matrix_row_major;
  f.rotation_reader = open_reader<KittiRotationReader>;
  f.rotation_writer = make_writer<KittiWriter>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
