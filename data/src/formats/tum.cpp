// tum: TUM RGB-D trajectories, `timestamp tx ty tz qx qy qz qw`, the pose of
// the camera in the world (camera -> world), as written.
#include "format_support.h"

#include "rotkit/core/convert.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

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

}  // namespace

FileFormat tum_format() {
  FileFormat f;
  f.name = "tum";
  f.extensions = ".txt .tum";
  f.summary = "`t tx ty tz qx qy qz qw`; camera -> world, as written";
  f.traits.orientations = true;
  f.traits.positions = true;
  f.traits.times = true;
  f.traits.rotation = RotationLayout::quaternion_xyzw;
  f.rotation_reader = open_reader<TumRotationReader>;
  f.rotation_writer = make_writer<TumWriter>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
