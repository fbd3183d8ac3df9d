// colmap: COLMAP's images.txt, two lines per image,
//   IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME
//   POINTS2D[] as (X Y POINT3D_ID) triples, possibly an empty line
// with (q, t) mapping world to camera, x_cam = R(q) x_world + t. rotkit's
// sample is the camera's orientation camera -> world, q_wc = conj(q), and
// its centre c = -R(q)^T t; the writer turns them back.
//
// Times: images.txt has no time column. A NAME whose file name is a number,
// whole ("1305031098.6758") or without its last extension
// ("1305031098.6758.png", "frames/000042.jpg" -> 42), gives the sample its
// time (TUM RGB-D and EuRoC name images by their timestamps); any other NAME
// gives none (NaN), and a times side file (RotationReaderOptions::times_path)
// overrides either. The writer names an image without NAME that has a time
// by the time's shortest round-trip text, so TUM -> COLMAP -> TUM keeps t.
#include "format_support.h"

#include <charconv>
#include <cmath>

#include "rotkit/core/convert.h"
#include "rotkit/core/types.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

// q v for any finite v: Eigen's q * v forms 2 w (u x v) and 2 u x (u x v),
// which overflow for |v| near DBL_MAX although the rotated vector (of the
// same norm) does not. v is rotated at 2^-e of its size (the scalings are exact).
Eigen::Vector3d rotate_scale_free(const Eigen::Quaterniond& q, const Eigen::Vector3d& v) {
  const int e = binary_exponent(v.cwiseAbs().maxCoeff());
  return scaled_by_power_of_two(Eigen::Vector3d(q * scaled_by_power_of_two(v, -e)), e);
}

// The time a NAME carries (see the top of this file), NaN when none.
double time_from_name(std::string_view name) {
  const std::size_t slash = name.find_last_of('/');
  if (slash != std::string_view::npos) name.remove_prefix(slash + 1);
  double t = 0;
  if (!name.empty() && parse_number(name, &t) && std::isfinite(t)) return t;
  const std::size_t dot = name.find_last_of('.');
  if (dot != std::string_view::npos && dot > 0 && parse_number(name.substr(0, dot), &t) && std::isfinite(t)) return t;
  return std::numeric_limits<double>::quiet_NaN();
}

class ColmapRotationReader final : public TokenRotationReader {
 public:
  using TokenRotationReader::TokenRotationReader;
  bool next(RotationSample& sample) override {
    while (true) {
      // The image line: blank and comment lines before it are passed over.
      if (!next_record()) return false;
      const std::size_t image_line = line();
      const bool image_ok = parse_image(sample);
      // The POINTS2D line always follows, even when empty. A file that ends
      // right after an image line has an empty last POINTS2D line.
      std::string_view points;
      if (next_raw_line(&points)) {
        // The fields in place (a POINTS2D line can hold thousands).
        std::size_t fields = 0, i = 0;
        bool numbers_only = true;
        double d;
        while (i < points.size()) {
          while (i < points.size() && is_ascii_space(points[i])) ++i;
          if (i == points.size()) break;
          std::size_t j = i;
          while (j < points.size() && !is_ascii_space(points[j])) ++j;
          ++fields;
          if (numbers_only) numbers_only = parse_number(points.substr(i, j - i), &d);
          i = j;
        }
        if (!numbers_only || fields % 3 != 0) {
          bad_.reject(line(), "the POINTS2D line of image line " + std::to_string(image_line) +
                                  " needs (X Y POINT3D_ID) triples of numbers, found " + std::to_string(fields) +
                                  " fields");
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
    const Eigen::Vector3d centre = -rotate_scale_free(q_cw.conjugate(), Eigen::Vector3d(v[4], v[5], v[6]));
    if (!centre.allFinite()) {
      // |T| near DBL_MAX: rotating it can overflow.
      bad_.reject(line(), "the camera centre -R^T T overflows (|T| too large)");
      return false;
    }
    reset(sample);
    sample.line = line();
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
    sample.time = time_from_name(sample.name);
    return true;
  }
};

// NAME for a sample without one: its time when it has one (read back by
// time_from_name), else image_<IMAGE_ID>.
std::string default_name(const RotationSample& s, long long id) {
  if (std::isfinite(s.time)) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, s.time);
    return std::string(buf, r.ptr);
  }
  return "image_" + std::to_string(id);
}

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
    const Eigen::Vector3d t = -rotate_scale_free(q_cw, translation_of(s));
    // Within an ulp of DBL_MAX the centre -R^T T that a reader recovers can
    // round past the largest double: refuse what could not be read back. The
    // check uses the quaternion as the reader rebuilds it from the printed
    // (round-trip exact) digits, renormalized: it can differ from q_cw by an
    // ulp, and that ulp decides overflow at DBL_MAX.
    const Eigen::Quaterniond q_read = file_quaternion(q_cw.w(), q_cw.x(), q_cw.y(), q_cw.z(), RotationReaderOptions{});
    if (!t.allFinite() || !rotate_scale_free(q_read.conjugate(), t).allFinite()) {
      throw InvalidInput("colmap: pose " + std::to_string(count_) +
                         ": the position is too large for COLMAP's T = -R C (the camera centre would overflow)");
    }
    const long long id = s.id >= 0 ? s.id : static_cast<long long>(count_) + 1;
    line_ = std::to_string(id);
    for (double c : {q_cw.w(), q_cw.x(), q_cw.y(), q_cw.z()}) put(line_, c, ' ');
    for (int k = 0; k < 3; ++k) put(line_, t[k], ' ');
    line_ += ' ' + std::to_string(s.camera_id >= 0 ? s.camera_id : 1);
    line_ += ' ' + (s.name.empty() ? default_name(s, id) : s.name);
    line_ += '\n';  // the POINTS2D line: none
    emit(line_);
  }
};

}  // namespace

FileFormat colmap_format() {
  FileFormat f;
  f.name = "colmap";
  f.extensions = ".txt";
  f.summary = "images.txt `IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME` + POINTS2D line; world -> camera: "
              "rotkit takes conj(Q), the centre -R(Q)^T T";
  f.traits.orientations = true;
  f.traits.positions = true;
  f.traits.ids = true;
  f.traits.times_in_names = true;
  f.traits.rotation = RotationLayout::quaternion_wxyz;
  f.rotation_reader = open_reader<ColmapRotationReader>;
  f.rotation_writer = make_writer<ColmapWriter>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
