// Streaming reader of text tables of numbers: the common layer under every
// text format rotkit reads.
//
// One record per line; values separated by commas and/or white space; blank
// lines and lines whose first non-blank character is '#' are skipped. With
// Options::allow_header, a first data line in which no field is a number is
// taken as a header. Every problem throws rotkit::ParseError("FILE:LINE: what"),
// or with Options::lenient the row is skipped and counted (skipped()).
// Paths ending in ".gz" are decompressed on the fly (text_source.h).
#pragma once

#include <cstddef>
#include <fstream>
#include <istream>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "rotkit/data/text_source.h"

namespace rotkit {
namespace data {

/// One line of numbers and where it came from (1-based line number).
struct NumberRow {
  std::size_t line = 0;
  std::vector<double> values;
  /// The row is the last of the input and has no '\n' (possibly cut short).
  bool unterminated = false;
};

class NumberTableReader {
 public:
  struct Options {
    /// Take a first non-comment line with a non-number as column names.
    bool allow_header = true;
    /// Accept "nan"/"inf" tokens as numbers (they are rejected by default:
    /// a rotation with a NaN is an error, reported with its line).
    bool allow_non_finite = false;
    /// Skip and count rows with a field that is not a (finite) number
    /// instead of stopping at the first.
    bool lenient = false;
  };

  /// Reads from a stream the caller keeps alive; `source` names it in errors.
  NumberTableReader(std::istream& in, std::string source, Options options);
  NumberTableReader(std::istream& in, std::string source) : NumberTableReader(in, std::move(source), Options{}) {}
  /// Opens a file, or standard input for "-". Throws rotkit::InvalidInput
  /// when the file cannot be opened.
  static std::unique_ptr<NumberTableReader> open(const std::string& path, Options options);
  static std::unique_ptr<NumberTableReader> open(const std::string& path) { return open(path, Options{}); }

  /// Reads the next data row into `row`; false at the end of input.
  bool next(NumberRow& row);

  /// Column names when a header line was found (empty otherwise).
  const std::vector<std::string>& header() const { return header_; }
  /// Line of the header (0 when there is none).
  std::size_t header_line() const { return header_line_; }
  /// The text of the last line read (for formats that need a field's exact
  /// digits, such as EuRoC's integer nanoseconds).
  const std::string& current_line_text() const { return buffer_; }
  /// Field k (0-based) of the last row returned, as written; empty when the
  /// row has fewer fields.
  std::string_view field_text(std::size_t k) const;
  const std::string& source() const { return lines_->source(); }
  /// Line number of the last line read.
  std::size_t line() const { return lines_->line(); }

  /// Throws ParseError at `line` of this source.
  [[noreturn]] void fail(std::size_t line, const std::string& what) const;
  /// Lenient mode: the rows skipped so far, and the first messages.
  std::size_t skipped() const { return bad_rows_.skipped(); }
  const std::vector<std::string>& skipped_messages() const { return bad_rows_.messages(); }
  /// Strict: fail(line, what). Lenient: count the row as skipped.
  void reject(std::size_t line, const std::string& what) { bad_rows_.reject(line, what); }

 private:
  explicit NumberTableReader(std::unique_ptr<TextLineReader> lines, Options options);
  std::unique_ptr<TextLineReader> lines_;
  Options options_;
  BadRowPolicy bad_rows_;
  std::vector<std::string> header_;
  std::size_t header_line_ = 0;
  bool seen_data_ = false;
  std::string buffer_;
  std::vector<std::pair<std::size_t, std::size_t>> spans_;  // the fields of buffer_, [begin, end)
};

/// Splits a line at commas and white space (empty fields between two commas
/// are kept as empty tokens so that they can be reported).
std::vector<std::string> split_fields(const std::string& line);

}  // namespace data
}  // namespace rotkit
