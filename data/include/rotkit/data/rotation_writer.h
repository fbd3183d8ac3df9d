// Writers of the rotation-bearing formats (the entries of formats.h with a
// rotation_writer: every rotation format but broad, a sensor recording). Each writes what its reader reads back,
// with the shortest digits that read back exactly (format_exact), so that a
// round trip is exact.
//
// What a writer does with fields the input does not have (documented in
// `rotkit convert --help`):
// - no time (kitti, colmap, g2o, toro, egs input): tum and euroc write the
//   sample's index as the time in seconds (0, 1, 2, ...);
// - no translation (csv, broad without position): 0 0 0;
// - no id: colmap IMAGE_ID = index + 1 (COLMAP ids start at 1), g2o and toro
//   vertex ids = index; colmap CAMERA_ID 1 and NAME "image_<IMAGE_ID>";
// - times into formats without a time column: colmap writes a sample that
//   has a time and no NAME as NAME = the time (shortest round-trip text, e.g.
//   "1305031098.6758"), which its reader takes back as the time; kitti (and
//   any format) writes them to RotationWriterOptions::times_out when given;
// - edges without information: weight * identity (rotkit's convention).
// Edges (relative rotations) go to g2o, toro, egs and csv only; absolute
// orientations go to every format but egs. Anything else throws InvalidInput.
//
// Frame conversions mirror the readers: colmap writes q_cw = conj(q) and
// t = -R_cw c; g2o doubles the rotation rows/columns of the information
// (its error is q.vec ~ e/2); toro writes roll pitch yaw of euler "xyz".
#pragma once

#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>

#include "rotkit/data/rotation_reader.h"

namespace rotkit {
namespace data {

struct RotationWriterOptions {
  /// csv: representation, quaternion order and angle unit of the columns.
  Representation representation;
  RepresentationOptions values;
  /// csv: a time column first (NaN time: the index) / a weight column last.
  bool times = false;
  bool weights = false;
  /// tum, euroc, colmap: the format's '#' comment lines naming the columns.
  bool header = true;
  /// csv: a '#' comment line naming the columns (off, so that the output
  /// feeds other tools unchanged).
  bool csv_header = false;
  /// A side stream of times (KITTI's times.txt): one line per sample written,
  /// its time (NaN: the sample's index, as tum does), shortest round-trip
  /// text. nullptr for none. Any format; kitti and colmap have no time
  /// column of their own (colmap can also carry it in NAME, see below).
  std::ostream* times_out = nullptr;
};

class RotationWriter {
 public:
  virtual ~RotationWriter() = default;
  /// Writes one sample. Throws InvalidInput when the format cannot hold it.
  virtual void write(const RotationSample& sample) = 0;
  /// Samples written so far.
  std::size_t count() const { return count_; }

 protected:
  std::size_t count_ = 0;
};

/// A writer onto `out` (kept alive by the caller). Throws InvalidInput for a
/// format without a rotation writer (broad), naming those with one.
std::unique_ptr<RotationWriter> make_rotation_writer(std::ostream& out, const FileFormat& format,
                                                     const RotationWriterOptions& options = {});
std::unique_ptr<RotationWriter> make_rotation_writer(std::ostream& out, std::string_view format,
                                                     const RotationWriterOptions& options = {});

/// The shortest text that reads back as exactly `v` (std::to_chars' shortest
/// round trip; -0 as 0), written by every writer: 0.1 is "0.1", not
/// "0.10000000000000001".
std::string format_exact(double v);

}  // namespace data
}  // namespace rotkit
