// csv: rotkit's own table, `[time,] rotation [,weight]`, the rotation in any
// representation the caller names (quaternion wxyz or xyzw, matrix, rotvec,
// axis-angle, mrp, euler:SEQ), as written.
#include "format_support.h"

#include "rotkit/core/convert.h"

namespace rotkit {
namespace data {
namespace formats {

namespace {

class CsvRotationReader final : public TableRotationReader {
 public:
  CsvRotationReader(const std::string& path, const RotationReaderOptions& options)
      : TableRotationReader(path, options) {
    what_needs_ = options_.representation.name();
    if (options_.times) what_needs_ = "time and " + what_needs_;
    if (options_.weights) what_needs_ += " and a weight";
    what_needs_ += options_.times || options_.weights ? " need" : " needs";
  }
  bool next(RotationSample& sample) override {
    const std::size_t need = static_cast<std::size_t>(options_.representation.size()) + (options_.weights ? 1 : 0) +
                             (options_.times ? 1 : 0);
    while (next_row(sample, need, what_needs_)) {
      const double* v = row_.values.data() + (options_.times ? 1 : 0);
      if (!checked([&] {
            // core's conversions are scale-free: any finite row is a rotation.
            sample.rotation = canonical(rotation_from_values(v, options_.representation, options_.values));
          }))
        continue;
      if (options_.times) sample.time = row_.values[0];
      if (options_.weights) {
        const double w = row_.values[need - 1];
        if (!(w >= 0)) {
          table_->reject(row_.line, "weight must be finite and >= 0, found " + format_number(w));
          continue;
        }
        sample.weight = w;
      }
      return true;
    }
    return false;
  }

 private:
  std::string what_needs_;
};

class CsvWriter final : public LineWriter {
 public:
  using LineWriter::LineWriter;
  void write(const RotationSample& s) override {
    const Representation& rep = options_.representation;
    if (!header_done_ && options_.csv_header) {
      std::string h = "# ";
      if (options_.times) h += "t,";
      h += rep.name();
      if (rep.kind == Representation::Kind::quat) h += std::string(" ") + to_string(options_.values.order);
      if (options_.weights) h += ",weight";
      out_ << h << '\n';
    }
    header_done_ = true;
    double v[9];
    values_from_rotation(s.rotation, rep, options_.values, v);
    if (options_.times) put(line_, time_of(s), ',');
    for (int k = 0; k < rep.size(); ++k) put(line_, v[k], ',');
    if (options_.weights) put(line_, s.weight, ',');
    emit(line_);
  }
};

}  // namespace

FileFormat csv_format() {
  FileFormat f;
  f.name = "csv";
  f.extensions = ".csv .txt";
  f.summary = "a row `[t,] rotation [,weight]` in any representation (--from/--to, --order), as written";
  f.traits.orientations = true;
  f.traits.caller_columns = true;
  f.traits.rotation = RotationLayout::chosen_by_caller;
  f.rotation_reader = open_reader<CsvRotationReader>;
  f.rotation_writer = make_writer<CsvWriter>;
  return f;
}

}  // namespace formats
}  // namespace data
}  // namespace rotkit
