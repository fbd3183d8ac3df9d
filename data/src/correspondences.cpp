// Correspondence tables "x y z x' y' z' [weight]" on the number-table reader.
#include "rotkit/data/correspondences.h"

#include <cmath>

#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/data/number_table.h"

namespace rotkit {
namespace data {

namespace {

std::string seventh_column_hint(const CorrespondenceOptions& options) {
  return " (use " + (options.weights_switch.empty() ? std::string("weighted") : options.weights_switch) +
         " for a 7th column)";
}

Correspondences read_rows(NumberTableReader& reader, const CorrespondenceOptions& options) {
  const std::size_t columns = options.weighted ? 7 : 6;
  std::vector<Eigen::Vector3d> source, target;
  Correspondences out;
  out.source_name = reader.source();
  NumberRow row;
  while (reader.next(row)) {
    if (row.values.size() != columns) {
      reader.fail(row.line, "expected " + std::to_string(columns) + " numbers (x y z x' y' z'" +
                                (options.weighted ? " weight" : "") + "), found " + std::to_string(row.values.size()) +
                                (!options.weighted && row.values.size() == 7 ? seventh_column_hint(options) : ""));
    }
    const Eigen::Vector3d s(row.values[0], row.values[1], row.values[2]);
    const Eigen::Vector3d t(row.values[3], row.values[4], row.values[5]);
    if (options.directions) {
      if (!(s.norm() > 0.0)) reader.fail(row.line, "source direction is the zero vector");
      if (!(t.norm() > 0.0)) reader.fail(row.line, "target direction is the zero vector");
    }
    if (options.weighted) {
      const double w = row.values[6];
      if (!(std::isfinite(w) && w > 0.0)) {
        reader.fail(row.line, "weight " + format_number(w) + " must be finite and > 0");
      }
      out.weights.push_back(w);
    }
    source.push_back(s);
    target.push_back(t);
    out.lines.push_back(row.line);
  }
  if (source.empty()) throw InvalidInput(reader.source() + ": no correspondences");
  out.source.resize(3, static_cast<Eigen::Index>(source.size()));
  out.target.resize(3, static_cast<Eigen::Index>(target.size()));
  for (std::size_t i = 0; i < source.size(); ++i) {
    out.source.col(static_cast<Eigen::Index>(i)) = source[i];
    out.target.col(static_cast<Eigen::Index>(i)) = target[i];
  }
  return out;
}

}  // namespace

Correspondences read_correspondences(const std::string& path, const CorrespondenceOptions& options) {
  const auto reader = NumberTableReader::open(path);
  return read_rows(*reader, options);
}

Correspondences read_correspondences(std::istream& in, const std::string& source_name,
                                     const CorrespondenceOptions& options) {
  NumberTableReader reader(in, source_name);
  return read_rows(reader, options);
}

}  // namespace data
}  // namespace rotkit
