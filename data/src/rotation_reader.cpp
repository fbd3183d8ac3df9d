#include "rotkit/data/rotation_reader.h"

#include <cmath>

#include "rotkit/core/error.h"
#include "rotkit/data/number_table.h"

namespace rotkit {
namespace data {

RotationFormat parse_rotation_format(std::string_view name) {
  if (name == "csv") return RotationFormat::csv;
  throw InvalidInput("unknown format '" + std::string(name) + "' (expected csv)");
}

const char* to_string(RotationFormat format) {
  switch (format) {
    case RotationFormat::csv: return "csv";
  }
  return "?";
}

namespace {

// rotkit's own CSV: one rotation per row in the chosen representation,
// optionally followed by a weight column.
class CsvRotationReader final : public RotationReader {
 public:
  CsvRotationReader(const std::string& path, const RotationReaderOptions& options)
      : table_(NumberTableReader::open(path)), options_(options) {}

  bool next(RotationSample& sample) override {
    if (!table_->next(row_)) return false;
    const int need = options_.representation.size() + (options_.weights ? 1 : 0);
    if (static_cast<int>(row_.values.size()) != need) {
      table_->fail(row_.line, options_.representation.name() + (options_.weights ? " and a weight" : "") +
                                  " need " + std::to_string(need) + " numbers, found " +
                                  std::to_string(row_.values.size()));
    }
    sample.line = row_.line;
    try {
      sample.rotation = rotation_from_values(row_.values.data(), options_.representation, options_.values);
    } catch (const ParseError&) {
      throw;
    } catch (const InvalidInput& e) {
      table_->fail(row_.line, e.what());
    }
    sample.weight = 1.0;
    if (options_.weights) {
      const double w = row_.values[need - 1];
      if (!std::isfinite(w) || w < 0) table_->fail(row_.line, "weight must be finite and >= 0");
      sample.weight = w;
    }
    return true;
  }
  const std::string& source() const override { return table_->source(); }
  std::size_t line() const override { return table_->line(); }

 private:
  std::unique_ptr<NumberTableReader> table_;
  RotationReaderOptions options_;
  NumberRow row_;
};

}  // namespace

std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, RotationFormat format,
                                                     const RotationReaderOptions& options) {
  switch (format) {
    case RotationFormat::csv: return std::make_unique<CsvRotationReader>(path, options);
  }
  throw InvalidInput("unknown format");
}

}  // namespace data
}  // namespace rotkit
