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

namespace {

// The format's writer, and each sample's time on a side stream
// (RotationWriterOptions::times_out): shortest round-trip text, one per line.
class SideTimesWriter final : public RotationWriter {
 public:
  SideTimesWriter(std::unique_ptr<RotationWriter> inner, std::ostream& times) : inner_(std::move(inner)), times_(times) {}
  void write(const RotationSample& sample) override {
    const double t = std::isnan(sample.time) ? static_cast<double>(count_) : sample.time;
    if (!std::isfinite(t)) throw InvalidInput("line " + std::to_string(sample.line) + ": the time is not finite");
    inner_->write(sample);  // first: a sample the format refuses takes no time
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, t);
    times_.write(buf, r.ptr - buf);
    times_.put('\n');
    ++count_;
  }

 private:
  std::unique_ptr<RotationWriter> inner_;
  std::ostream& times_;
};

std::unique_ptr<RotationWriter> with_side_times(std::unique_ptr<RotationWriter> writer,
                                                const RotationWriterOptions& options) {
  if (options.times_out == nullptr) return writer;
  return std::make_unique<SideTimesWriter>(std::move(writer), *options.times_out);
}

}  // namespace

std::unique_ptr<RotationWriter> make_rotation_writer(std::ostream& out, const FileFormat& format,
                                                     const RotationWriterOptions& options) {
  if (format.rotation_writer == nullptr) {
    return make_rotation_writer(out, std::string_view(format.name), options);  // throws: names the writers
  }
  return with_side_times(format.rotation_writer(out, options), options);
}

std::unique_ptr<RotationWriter> make_rotation_writer(std::ostream& out, std::string_view format,
                                                     const RotationWriterOptions& options) {
  return with_side_times(file_format(format, FormatUse::write_rotations).rotation_writer(out, options), options);
}

}  // namespace data
}  // namespace rotkit
