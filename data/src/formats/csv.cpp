// csv: rotkit's own table, `[time,] rotation [,weight]`, the rotation in any
// representation the caller names (quaternion wxyz or xyzw, matrix, rotvec,
// axis-angle, mrp, euler:SEQ), as written.
#include "format_support.h"

#include <cmath>

#include "rotkit/core/convert.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/types.h"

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
    need_ = static_cast<std::size_t>(options_.representation.size()) + (options_.weights ? 1 : 0) +
            (options_.times ? 1 : 0);
    const double tolerance = options_.values.tolerance;
    quat_fast_path_ = options_.representation.kind == Representation::Kind::quat && tolerance >= 0.0 &&
                      tolerance < kMaxUnitTolerance;
  }
  bool next(RotationSample& sample) override {
    const std::size_t need = need_;
    while (next_row(sample, need, what_needs_)) {
      const double* v = row_.values.data() + (options_.times ? 1 : 0);
      if (!(quat_fast_path_ && unit_quaternion(v, &sample.rotation)) && !checked([&] {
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
  // A quaternion row the common way, without the message strings core's
  // checked_unit_quaternion builds for every call (a heap allocation per row,
  // a quarter of the time of reading a row): the same operations as
  // rotation_from_values -> checked_unit_quaternion -> normalize_quaternion
  // for a finite quaternion whose largest component is in the square-safe
  // range (norm_scale_free is then the plain norm), so the same bits. False
  // for anything else (off unit, tiny or huge components, not finite): the
  // row then takes core's path, which scales or states what is wrong.
  bool unit_quaternion(const double* v, Eigen::Quaterniond* out) const {
    const Eigen::Quaterniond q = quat_from_buffer(v, options_.values.order);
    if (!in_square_safe_range(max_abs_value(q.coeffs()))) return false;  // NaN and inf too
    const double n = q.coeffs().norm();
    if (!(std::abs(n - 1.0) <= options_.values.tolerance)) return false;
    Eigen::Quaterniond unit = q;
    unit.coeffs() /= n;
    *out = canonical(unit);
    return true;
  }

  std::string what_needs_;
  std::size_t need_ = 0;
  bool quat_fast_path_ = false;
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
