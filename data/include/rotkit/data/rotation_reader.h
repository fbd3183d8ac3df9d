// Streaming readers of rotations from the file formats users have. Every
// subcommand that reads rotations goes through open_rotation_reader(), so
// that `--format` works the same everywhere.
//
// Each format documents its quaternion order and frame direction; the
// rotation delivered is always a canonical unit quaternion in rotkit's
// convention (active, p_world = R p_body).
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "rotkit/core/representation.h"

namespace rotkit {
namespace data {

/// One rotation read from a file, with where it came from.
struct RotationSample {
  std::size_t line = 0;  ///< 1-based line in the source
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  double weight = 1.0;
  double time = std::numeric_limits<double>::quiet_NaN();  ///< NaN where the format has none
};

enum class RotationFormat { csv };

/// Parses a --format name; throws InvalidInput listing the known names.
RotationFormat parse_rotation_format(std::string_view name);
const char* to_string(RotationFormat format);

struct RotationReaderOptions {
  /// csv: the representation of each row (default: a quaternion).
  Representation representation;
  /// Quaternion order, angle unit and unit-norm tolerance for csv rows.
  RepresentationOptions values;
  /// csv: one more column after the rotation is its weight (finite, >= 0).
  bool weights = false;
};

class RotationReader {
 public:
  virtual ~RotationReader() = default;
  /// Next rotation; false at the end. Throws ParseError("FILE:LINE: what").
  virtual bool next(RotationSample& sample) = 0;
  virtual const std::string& source() const = 0;
  /// Line of the last line read (for "no data" errors at the end).
  virtual std::size_t line() const = 0;
};

/// Opens `path` ("-" for standard input) in the given format.
std::unique_ptr<RotationReader> open_rotation_reader(const std::string& path, RotationFormat format,
                                                     const RotationReaderOptions& options);

}  // namespace data
}  // namespace rotkit
