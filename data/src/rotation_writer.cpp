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
    // The same text as %.17g (the standard defines to_chars with a precision
    // as printf's in the "C" locale), without printf's multi-precision digit
    // generation, which dominated writing 250k-edge graphs.
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
    return std::string(buf, r.ptr);
  }
  std::snprintf(buf, sizeof buf, "%.17g", v);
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
