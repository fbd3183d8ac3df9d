// Reader of correspondence tables: one pair (source_i, target_i) per row,
//     x y z x' y' z' [weight]
// (commas and/or white space; '#' comment lines; a header line is allowed),
// the input of the fits of rotkit::estimate (target_i = R * source_i (+ t)).
// The reader only reads and checks the table; it knows nothing of the fits
// (the modules do not use one another): weights come back as plain values.
//
// Errors: rotkit::ParseError "FILE:LINE: what" for a row with the wrong
// number of columns (saying so when a 7th column would be a weight), a field
// that is not a finite number, a weight that is not finite and > 0, and with
// CorrespondenceOptions::directions a zero source or target vector;
// rotkit::InvalidInput "FILE: no correspondences" for a table without rows,
// and for a file that cannot be opened.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rotkit {
namespace data {

struct CorrespondenceOptions {
  /// Rows carry a 7th column, the weight (finite, > 0); else exactly 6.
  bool weighted = false;
  /// The columns are directions (Wahba's problem, bearing vectors): a zero
  /// source or target vector has no direction and is refused at its line.
  bool directions = false;
  /// How the caller turns the weight column on, named in the message about
  /// a 7-column row read without it ("use --weights for a 7th column");
  /// empty: the message names CorrespondenceOptions::weighted.
  std::string weights_switch;
};

struct Correspondences {
  /// 3xN, column i of one corresponding to column i of the other.
  Eigen::Matrix3Xd source, target;
  /// One per row with CorrespondenceOptions::weighted, else empty.
  std::vector<double> weights;
  /// 1-based line of each row in the input (for messages about a row).
  std::vector<std::size_t> lines;
  /// The input's name in messages (the path, or the stream's name).
  std::string source_name;
};

/// Reads a file, or standard input for "-"; ".gz" is decompressed
/// (text_source.h).
Correspondences read_correspondences(const std::string& path, const CorrespondenceOptions& options = {});
/// Reads from a stream the caller keeps alive; `source_name` names it in errors.
Correspondences read_correspondences(std::istream& in, const std::string& source_name,
                                     const CorrespondenceOptions& options = {});

}  // namespace data
}  // namespace rotkit
