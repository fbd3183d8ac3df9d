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

/// One data line as the block scan saw it, before any table rule (header,
/// empty field, non-finite value) is applied: for readers with rules of
/// their own (the point clouds' rows, point_cloud.cpp).
struct ScannedLine {
  std::size_t line = 0;
  /// The line without its '\n' and one trailing '\r'; valid until the next call.
  std::string_view text;
  /// Every field is a number the fast scan took (split_fields would give
  /// exactly these fields and parse_number these values): `values[0, count)`.
  /// Otherwise only `text` is set and the caller applies its own rules.
  bool fast = false;
  const double* values = nullptr;
  std::size_t count = 0;
  /// The line is the last of the input and has no '\n' (possibly cut short).
  bool unterminated = false;
};

// Reading in blocks: the input is read in blocks of whole lines (about
// 512 KiB; a block ends at a '\n', the partial line carried to the next), and
// the numbers of a block are parsed in one pass (std::from_chars straight
// from the block, no per-line copy). With two threads, a helper parses
// blocks ahead of the caller while the caller reads, parses or consumes the
// others; rows are always delivered in file order, and a block's line
// numbers are counted from its own start and offset when it is consumed, so
// FILE:LINE stays exact. A line the fast scan cannot take as it is (an empty
// field, a non-number, a header, nan/inf, an underflowing value) is handed
// whole, in order, to the line-by-line rules that the first version of this
// reader used: the two paths give the same rows and the same messages.
// Memory stays bounded: at most kWindowBlocks blocks are held.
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
    /// Threads parsing numbers: 0 = automatic (both cores of a two-core
    /// machine, at most kMaxParseThreads), 1 = the calling thread only. The
    /// rows, their line numbers, the header, the messages and the order of
    /// errors are the same for every value (see "Reading in blocks" below).
    unsigned threads = 0;
    /// Bytes per block (0: kDefaultBlockBytes). Tests make it small so that
    /// block boundaries fall between (and inside) every pair of lines; a
    /// line longer than a block makes its block grow to hold it.
    std::size_t block_bytes = 0;
    /// Lines whose first non-blank character is '#' are comments (skipped).
    /// Off for formats in which such a line is data, or an error (PCD, PLY).
    bool comment_lines = true;
    /// Deliver blank lines too (next_line only): COLMAP's POINTS2D line may be empty.
    bool blank_lines = false;
    /// Scan the numbers of each line. Off for the token formats (g2o, TORO,
    /// COLMAP, EGs), whose fields are split at white space only (a ',' is
    /// part of a token there): every line then comes as text (fast = false).
    bool scan_numbers = true;
  };
  static constexpr std::size_t kDefaultBlockBytes = std::size_t(1) << 19;
  /// Blocks read ahead at most (parsed or being parsed): bounds the memory.
  static constexpr std::size_t kWindowBlocks = 4;
  static constexpr unsigned kMaxParseThreads = 2;

  /// Reads from a stream the caller keeps alive; `source` names it in errors.
  NumberTableReader(std::istream& in, std::string source, Options options);
  NumberTableReader(std::istream& in, std::string source) : NumberTableReader(in, std::move(source), Options{}) {}
  /// Opens a file, or standard input for "-". Throws rotkit::InvalidInput
  /// when the file cannot be opened.
  static std::unique_ptr<NumberTableReader> open(const std::string& path, Options options);
  static std::unique_ptr<NumberTableReader> open(const std::string& path) { return open(path, Options{}); }
  /// Reads the rest of `lines`, which the caller keeps alive, after the lines
  /// already taken from it (a PCD or PLY header): line numbers go on from
  /// lines.line(), and a byte-order mark is skipped only at the very start.
  NumberTableReader(TextLineReader& lines, Options options);

  /// Reads the next data row into `row`; false at the end of input.
  bool next(NumberRow& row);
  /// The layer under next(): the next line that is not blank (nor, with
  /// Options::comment_lines, a comment), scanned but with no table rule
  /// applied; false at the end of input. Read errors are thrown as by
  /// next(). A reader uses next() or next_line(), not both.
  bool next_line(ScannedLine& out);

  /// Column names when a header line was found (empty otherwise).
  const std::vector<std::string>& header() const { return header_; }
  /// Line of the header (0 when there is none).
  std::size_t header_line() const { return header_line_; }
  /// The text of the last line read (for formats that need a field's exact
  /// digits, such as EuRoC's integer nanoseconds).
  const std::string& current_line_text() const;
  /// Field k (0-based) of the last row returned, as written; empty when the
  /// row has fewer fields.
  std::string_view field_text(std::size_t k) const;
  const std::string& source() const { return lines_->source(); }
  /// Line number of the last line read (the last line of the input once
  /// next() has returned false).
  std::size_t line() const { return line_; }

  /// Throws ParseError at `line` of this source.
  [[noreturn]] void fail(std::size_t line, const std::string& what) const;
  /// Lenient mode: the rows skipped so far, and the first messages.
  std::size_t skipped() const { return bad_rows_.skipped(); }
  const std::vector<std::string>& skipped_messages() const { return bad_rows_.messages(); }
  /// Strict: fail(line, what). Lenient: count the row as skipped.
  void reject(std::size_t line, const std::string& what) { bad_rows_.reject(line, what); }

  ~NumberTableReader();
  NumberTableReader(const NumberTableReader&) = delete;
  NumberTableReader& operator=(const NumberTableReader&) = delete;

  /// The block pipeline and its blocks (defined in number_table.cpp).
  class Blocks;
  struct Block;
  struct BlockLine;

 private:
  explicit NumberTableReader(std::unique_ptr<TextLineReader> lines, Options options);
  // The next data line of the blocks (nullptr at the end of input), with
  // line_, current_text_ and the lazily copied text set for it.
  const BlockLine* advance();
  // The line-by-line rules for a line the fast scan did not take: true with
  // `row` filled when it is a data row; false when it was a header or a
  // rejected row (lenient: skipped).
  bool slow_line(std::string_view text, std::size_t line, NumberRow& row);
  // The text of the current line, copied on demand.
  void materialize_line() const;

  std::unique_ptr<TextLineReader> owned_;  // null when the caller owns the lines
  TextLineReader* lines_;
  Options options_;
  BadRowPolicy bad_rows_;
  std::unique_ptr<Blocks> blocks_;
  std::vector<std::string> header_;
  std::size_t header_line_ = 0;
  std::size_t line_ = 0;
  bool seen_data_ = false;
  // The block being consumed, its next data line, the line before its first.
  const Block* block_ = nullptr;
  std::size_t next_data_line_ = 0;
  std::size_t first_line_ = 0;
  bool input_failed_ = false;
  // The current line: a view into the block being consumed (valid until the
  // next call of next()), copied into buffer_ and split into spans_ only
  // when current_line_text() or field_text() asks.
  std::string_view current_text_;
  mutable bool buffer_ready_ = true, spans_ready_ = true;
  mutable std::string buffer_;
  mutable std::vector<std::pair<std::size_t, std::size_t>> spans_;  // the fields of buffer_, [begin, end)
};

/// Splits a line at commas and white space (empty fields between two commas
/// are kept as empty tokens so that they can be reported).
std::vector<std::string> split_fields(const std::string& line);

}  // namespace data
}  // namespace rotkit
