// Line-by-line text input shared by every reader of the data module: files,
// standard input ("-") and gzip-compressed files (a path ending in ".gz" is
// decompressed on the fly with zlib, so ../shared/data/broad/*.csv.gz reads
// as it is), line numbers for FILE:LINE messages, and the strict / lenient
// handling of bad rows.
#pragma once

#include <cstddef>
#include <istream>
#include <memory>
#include <string>
#include <vector>

namespace rotkit {
namespace data {

/// True when this build can read ".gz" files (zlib was found by CMake).
bool gzip_supported();

/// Reads raw lines and counts them. Holds one line at a time.
class TextLineReader {
 public:
  /// Reads from a stream the caller keeps alive; `source` names it in errors.
  TextLineReader(std::istream& in, std::string source);
  /// Opens a file, standard input for "-", or a gzip file for "*.gz".
  /// Throws rotkit::InvalidInput when the file cannot be opened.
  static std::unique_ptr<TextLineReader> open(const std::string& path);
  ~TextLineReader();

  /// The next line without its '\n' (a trailing '\r' is removed too); false at
  /// the end of input. Throws ParseError on a read error.
  bool next_line(std::string& line);
  /// The last line returned was the last of the input and had no '\n': a
  /// file cut short, unless the row is complete (readers use this to say
  /// "truncated last line" rather than "wrong column count").
  bool unterminated() const { return unterminated_; }
  std::size_t line() const { return line_; }
  const std::string& source() const { return source_; }
  /// Throws ParseError("SOURCE:LINE: what").
  [[noreturn]] void fail(std::size_t line, const std::string& what) const;

 private:
  std::unique_ptr<std::streambuf> owned_buffer_;
  std::unique_ptr<std::istream> owned_;
  std::istream* in_;
  std::string source_;
  std::size_t line_ = 0;
  bool unterminated_ = false;
};

/// What to do with a bad row: stop with FILE:LINE: what (strict, the
/// default everywhere), or skip it and count it (lenient, asked for
/// explicitly). Structural problems (a broken PCD/PLY header, a file that
/// cannot be opened) always stop.
class BadRowPolicy {
 public:
  BadRowPolicy(bool lenient, std::string source) : lenient_(lenient), source_(std::move(source)) {}
  /// Strict: throws ParseError(source, line, what). Lenient: counts the row,
  /// keeps the first kKeptMessages messages, returns (the caller skips it).
  void reject(std::size_t line, const std::string& what);
  bool lenient() const { return lenient_; }
  std::size_t skipped() const { return skipped_; }
  /// "FILE:LINE: what" of the first skipped rows.
  const std::vector<std::string>& messages() const { return messages_; }
  static constexpr std::size_t kKeptMessages = 20;

 private:
  bool lenient_;
  std::string source_;
  std::size_t skipped_ = 0;
  std::vector<std::string> messages_;
};

/// Parses a whole token as a double (strtod, "nan"/"inf" accepted); false for
/// an empty token, trailing characters or overflow.
bool parse_number(const std::string& token, double* out);
/// Parses a whole token as a signed 64-bit integer.
bool parse_integer(const std::string& token, long long* out);
/// Splits at white space only (for formats whose tokens may contain commas).
std::vector<std::string> split_whitespace(const std::string& line);

}  // namespace data
}  // namespace rotkit
