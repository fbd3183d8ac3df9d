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
#include <string_view>
#include <vector>

namespace rotkit {
namespace data {

/// True when this build can read ".gz" files (zlib was found by CMake).
bool gzip_supported();

/// The white space of every text format: ' ', \t, \n, \v, \f, \r (C's
/// isspace in the "C" locale, without its locale dependence). Every reader
/// splits and trims with this one definition, so a line of only tabs and
/// carriage returns is blank in every format.
constexpr bool is_ascii_space(char c) { return c == ' ' || (c >= '\t' && c <= '\r'); }
/// `text` without leading and trailing white space.
std::string_view trim_ascii_space(std::string_view text);
/// True when the line has nothing but white space (or nothing at all).
bool is_blank_line(std::string_view text);

/// Reads raw lines and counts them. Holds one line at a time.
///
/// Bytes come straight from read(2) (files, standard input) or zlib, so that a
/// read error is told apart from the end of input: it throws ParseError
/// ("SOURCE:LINE: read error: <strerror text>") instead of looking like a
/// short file (std::cin's stdio buffer reports both as end of file). A UTF-8
/// byte-order mark at the very start of the input (Excel's CSV) is skipped.
class TextLineReader {
 public:
  /// Reads from a stream the caller keeps alive; `source` names it in errors.
  TextLineReader(std::istream& in, std::string source);
  /// Opens a file, standard input for "-", or a gzip file for "*.gz".
  /// Throws rotkit::InvalidInput when the file cannot be opened or is a
  /// directory (with the system's reason).
  static std::unique_ptr<TextLineReader> open(const std::string& path);
  ~TextLineReader();
  TextLineReader(const TextLineReader&) = delete;
  TextLineReader& operator=(const TextLineReader&) = delete;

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

  /// Raw bytes for bulk readers (NumberTableReader parses whole blocks of
  /// lines): the bytes next_line has buffered but not returned first, then
  /// the source's. Returns the count, 0 at the end of input, or -1 on a read
  /// error with `error` set to the reason as next_line would state it
  /// ("read error: <strerror text>", or zlib's "gzip data is corrupt ...");
  /// the caller reports it at its own line count. Does not count lines, skip
  /// a byte-order mark or strip '\r': the caller owns those rules then.
  long read_raw(char* buffer, std::size_t size, std::string* error);

  /// Where the bytes come from (a file descriptor, zlib, a std::istream).
  class ByteSource;

 private:
  TextLineReader(std::unique_ptr<ByteSource> bytes, std::string source);
  bool fill();
  std::unique_ptr<ByteSource> bytes_;
  std::string source_;
  std::vector<char> buffer_;
  std::size_t pos_ = 0, end_ = 0;
  bool at_end_ = false;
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

/// Parses a whole token as a double, the one number syntax of every reader:
/// std::from_chars' decimal and exponent forms (correctly rounded, like
/// strtod), an optional leading '+', "nan"/"inf"/"infinity"; false for an
/// empty token, white space, any other character (hexadecimal floats
/// included) or overflow (|value| beyond DBL_MAX). Underflow gives the
/// nearest denormal or zero.
bool parse_number(std::string_view token, double* out);
/// Parses a whole token as a signed 64-bit integer (optional sign, decimal
/// digits only); false when it is not one or is out of int64 range: a
/// number is never wrapped.
bool parse_integer(std::string_view token, long long* out);
/// Splits at white space (is_ascii_space) only, for formats whose tokens may
/// contain commas.
std::vector<std::string> split_whitespace(std::string_view line);

}  // namespace data
}  // namespace rotkit
