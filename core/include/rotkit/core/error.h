// rotkit's error types. Programmer errors (broken preconditions of hot
// per-element functions) are debug-build asserts; bad data at a public
// boundary throws one of these with a message that says what and where.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace rotkit {

/// Base of every error rotkit throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The input is not what the function needs (empty set, NaN/Inf, a zero
/// quaternion, a matrix that is not a rotation, a degenerate point set).
class InvalidInput : public Error {
 public:
  using Error::Error;
};

/// The data is well formed but the answer is not unique or not defined
/// (e.g. collinear points for a rotation fit).
class DegenerateInput : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};

/// A problem at a place in a file: formats its message as `FILE:LINE: what`.
class ParseError : public InvalidInput {
 public:
  ParseError(std::string file, std::size_t line, const std::string& what);
  const std::string& file() const noexcept { return file_; }
  std::size_t line() const noexcept { return line_; }
  /// The message without the `FILE:LINE: ` prefix.
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string file_;
  std::size_t line_;
  std::string reason_;
};

/// A number for an error message: %.6g ("2", "1e-06", "0.9999").
std::string format_number(double value);

/// A piece of input (a field, a record tag, a name) for an error message, in
/// single quotes: printable ASCII as is, '\\' and '\'' escaped with a
/// backslash, tab / CR / LF as \t \r \n and every other byte as \xNN (so a
/// UTF-8 byte-order mark shows as \xEF\xBB\xBF and a NUL cannot cut the
/// message short). Input longer than `max_bytes` shows its first `max_bytes`
/// bytes and then "... (N bytes)", so a 10 MB field gives a short message.
std::string quote_for_message(std::string_view field, std::size_t max_bytes = 40);

/// `text` as a JSON string literal (RFC 8259): in double quotes, with '"',
/// '\\' and the control characters escaped (\n \t \r, others \u00XX); other
/// bytes as they are. One escaper for every JSON rotkit writes (the command
/// line's summaries, the benchmark reports).
std::string json_string_literal(std::string_view text);

/// As quote_for_message, without the quotes (and '\'' left as is): for a
/// name that starts a message, such as a path in `PATH: cannot write: ...`.
std::string printable_for_message(std::string_view field, std::size_t max_bytes = 40);

}  // namespace rotkit
