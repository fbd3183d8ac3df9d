// broad: the BROAD IMU CSV (broad.h), read as rotations: the optical
// quaternion (opt_qw..opt_qz, wxyz, sensor -> world) of every row that has
// one; rows without optical data (NaN, marker not visible) are skipped and
// counted in skipped_rows(). A sensor recording: no writer.
#include "format_support.h"

#include "rotkit/data/broad.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

class BroadRotationReader final : public RotationReader {
 public:
  BroadRotationReader(const std::string& path, const RotationReaderOptions& options) {
    BroadReader::Options o;
    o.lenient = options.lenient;
    o.quaternion_tolerance = file_tolerance(options);
    reader_ = BroadReader::open(path, o);
  }
  bool next(RotationSample& sample) override {
    while (reader_->next(broad_)) {
      if (!broad_.has_optical) {
        ++missing_;
        if (messages_.size() < BadRowPolicy::kKeptMessages) {
          messages_.push_back(reader_->source() + ":" + std::to_string(broad_.line) +
                              ": no optical orientation (NaN), row skipped");
        }
        continue;
      }
      reset(sample);
      sample.line = broad_.line;
      sample.rotation = broad_.optical;
      sample.time = broad_.time_s;
      sample.id = static_cast<long long>(broad_.index);
      sample.has_translation = broad_.has_optical_position;
      sample.translation = broad_.optical_position;
      return true;
    }
    return false;
  }
  const std::string& source() const override { return reader_->source(); }
  std::size_t line() const override { return reader_->line(); }
  std::size_t skipped_rows() const override { return reader_->skipped() + missing_; }
  const std::vector<std::string>& skipped_messages() const override {
    all_messages_ = reader_->skipped_messages();
    for (const auto& m : messages_) {
      if (all_messages_.size() < BadRowPolicy::kKeptMessages) all_messages_.push_back(m);
    }
    return all_messages_;
  }

 private:
  std::unique_ptr<BroadReader> reader_;
  BroadSample broad_;
  std::size_t missing_ = 0;
  std::vector<std::string> messages_;
  mutable std::vector<std::string> all_messages_;
};

}  // namespace

FileFormat broad_format() {
  FileFormat f;
  f.name = "broad";
  f.extensions = ".csv";
  f.summary = "BROAD IMU CSV: the optical quaternion (opt_q wxyz, sensor -> world); rows without optical data "
              "(NaN) skipped and counted";
  f.traits.orientations = true;
  f.traits.positions = true;
  f.traits.times = true;
  f.traits.imu = true;
  f.traits.rotation = RotationLayout::quaternion_wxyz;
  f.rotation_reader = open_reader<BroadRotationReader>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
