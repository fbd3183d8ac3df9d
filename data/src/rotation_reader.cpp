// open_rotation_reader(): the options checked against the format's traits,
// then the format's own reader (data/src/formats/, through the registry).
#include "rotkit/data/rotation_reader.h"

#include <cmath>

#include "rotkit/core/error.h"
#include "rotkit/data/number_table.h"

namespace rotkit {
namespace data {

namespace {

// The format's reader with each sample's time taken from a side file
// (RotationReaderOptions::times_path), one number per line.
class SideTimesReader final : public RotationReader {
 public:
  SideTimesReader(std::unique_ptr<RotationReader> inner, const std::string& times_path)
      : inner_(std::move(inner)) {
    NumberTableReader::Options o;
    o.allow_header = true;
    o.threads = 1;
    times_ = NumberTableReader::open(times_path, o);
  }
  bool next(RotationSample& sample) override {
    if (!inner_->next(sample)) {
      if (times_->next(row_)) {
        times_->fail(row_.line, "more times than records: " + inner_->source() + " has " + std::to_string(count_) +
                                    " records");
      }
      return false;
    }
    if (!times_->next(row_)) {
      throw ParseError(inner_->source(), sample.line,
                       "no time for this record: the times file " + times_->source() + " has only " +
                           std::to_string(count_) + " times");
    }
    if (row_.values.size() != 1) {
      times_->fail(row_.line, "a times file has one number per line, found " + std::to_string(row_.values.size()));
    }
    if (!std::isfinite(row_.values[0])) times_->fail(row_.line, "the time is not finite");
    sample.time = row_.values[0];
    sample.time_ns = RotationSample::kNoTimeNs;
    ++count_;
    return true;
  }
  const std::string& source() const override { return inner_->source(); }
  std::size_t line() const override { return inner_->line(); }
  std::size_t skipped_rows() const override { return inner_->skipped_rows(); }
  const std::vector<std::string>& skipped_messages() const override { return inner_->skipped_messages(); }

 private:
  std::unique_ptr<RotationReader> inner_;
  std::unique_ptr<NumberTableReader> times_;
  NumberRow row_;
  std::size_t count_ = 0;
};

}  // namespace

GraphElements parse_graph_elements(std::string_view name) {
  if (name == "auto") return GraphElements::automatic;
  if (name == "vertices") return GraphElements::vertices;
  if (name == "edges") return GraphElements::edges;
  throw InvalidInput("unknown graph part " + quote_for_message(name) + " (expected auto, vertices or edges)");
}

std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, const FileFormat& format,
                                                     const RotationReaderOptions& options) {
  if (format.rotation_reader == nullptr) {
    return open_rotation_reader(path, std::string_view(format.name), options);  // throws: names the readers
  }
  const FormatTraits& traits = format.traits;
  if (!traits.relative_rotations && options.graph != GraphElements::automatic) {
    throw InvalidInput("the graph part (vertices or edges) applies to " +
                       file_format_list(FormatUse::read_rotations, [](const FormatTraits& t) { return t.relative_rotations; }) + ", not " +
                       format.name);
  }
  if (!traits.caller_columns && (options.weights || options.times)) {
    throw InvalidInput("weight and time columns are options of the " +
                       file_format_list(FormatUse::read_rotations, [](const FormatTraits& t) { return t.caller_columns; }) + " format; " +
                       format.name + " has its own columns");
  }
  if (!traits.orientations && options.graph == GraphElements::vertices) {
    throw InvalidInput(path + ": " + format.name +
                       " files hold relative rotations (edges) only, no vertex orientations");
  }
  auto reader = format.rotation_reader(path, options);
  if (!options.times_path.empty()) {
    if (options.times_path == path && path == "-") {
      throw InvalidInput("the records and their times cannot both come from standard input");
    }
    return std::make_unique<SideTimesReader>(std::move(reader), options.times_path);
  }
  return reader;
}

std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, std::string_view format,
                                                     const RotationReaderOptions& options) {
  return open_rotation_reader(path, file_format(format, FormatUse::read_rotations), options);
}

std::vector<RotationSample> read_rotations(const std::string& path, const FileFormat& format,
                                           const RotationReaderOptions& options) {
  auto reader = open_rotation_reader(path, format, options);
  std::vector<RotationSample> out;
  RotationSample s;
  while (reader->next(s)) out.push_back(s);
  return out;
}

std::vector<RotationSample> read_rotations(const std::string& path, std::string_view format,
                                           const RotationReaderOptions& options) {
  return read_rotations(path, file_format(format, FormatUse::read_rotations), options);
}

}  // namespace data
}  // namespace rotkit
