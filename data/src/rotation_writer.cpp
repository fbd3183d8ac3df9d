// make_rotation_writer(): the format's own writer (data/src/formats/, through
// the registry).
#include "rotkit/data/rotation_writer.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "rotkit/core/error.h"

namespace rotkit {
namespace data {

std::string format_exact(double v) {
  char buf[32];
  if (std::isfinite(v)) {
    // The shortest text that reads back as the same double (std::to_chars
    // without a precision: Ryu-style shortest round trip, C++17 [charconv]):
    // 1.3563 stays 1.3563 and the timestamp 1305031098.6758 stays itself,
    // where %.17g wrote 1.3563000000000001 and 1305031098.6758001. -0 is
    // written 0: the same rotation, angle or coordinate, and no diff noise.
    const auto r = std::to_chars(buf, buf + sizeof buf, v == 0.0 ? 0.0 : v);
    return std::string(buf, r.ptr);
  }
  std::snprintf(buf, sizeof buf, "%g", v);  // nan, inf, -inf (the writers refuse them)
  return buf;
}

std::unique_ptr<RotationWriter> make_rotation_writer(std::ostream& out, const FileFormat& format,
                                                     const RotationWriterOptions& options) {
  if (format.rotation_writer == nullptr) {
    return make_rotation_writer(out, std::string_view(format.name), options);  // throws: names the writers
  }
  return format.rotation_writer(out, options);
}

std::unique_ptr<RotationWriter> make_rotation_writer(std::ostream& out, std::string_view format,
                                                     const RotationWriterOptions& options) {
  return file_format(format, FormatUse::write_rotations).rotation_writer(out, options);
}

}  // namespace data
}  // namespace rotkit
