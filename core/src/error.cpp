#include "rotkit/core/error.h"

#include <cstdio>
#include <utility>

namespace rotkit {

ParseError::ParseError(std::string file, std::size_t line, const std::string& what)
    : InvalidInput(file + ":" + std::to_string(line) + ": " + what),
      file_(std::move(file)),
      line_(line),
      reason_(what) {}

std::string format_number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

namespace {

// Shared by quote_for_message and printable_for_message: printable ASCII as
// is, '\\' (and in quotes '\'') escaped, tab / CR / LF as \t \r \n, every
// other byte as \xNN; at most max_bytes of the input shown.
std::string escape_for_message(std::string_view field, std::size_t max_bytes, bool quoted) {
  const std::size_t shown = field.size() > max_bytes ? max_bytes : field.size();
  std::string out;
  out.reserve(shown + 2);
  if (quoted) out += '\'';
  for (std::size_t k = 0; k < shown; ++k) {
    const unsigned char c = static_cast<unsigned char>(field[k]);
    switch (c) {
      case '\\': out += "\\\\"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      case '\n': out += "\\n"; break;
      default:
        if (c == '\'' && quoted) {
          out += "\\'";
        } else if (c >= 0x20 && c < 0x7f) {
          out += static_cast<char>(c);
        } else {
          static const char kHex[] = "0123456789ABCDEF";
          out += "\\x";
          out += kHex[c >> 4];
          out += kHex[c & 0xf];
        }
    }
  }
  if (quoted) out += '\'';
  if (shown < field.size()) out += "... (" + std::to_string(field.size()) + " bytes)";
  return out;
}

}  // namespace

std::string quote_for_message(std::string_view field, std::size_t max_bytes) {
  return escape_for_message(field, max_bytes, true);
}

std::string printable_for_message(std::string_view field, std::size_t max_bytes) {
  return escape_for_message(field, max_bytes, false);
}

std::string json_string_literal(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          static const char kHex[] = "0123456789abcdef";
          out += "\\u00";
          out += kHex[(static_cast<unsigned char>(c) >> 4) & 0xf];
          out += kHex[static_cast<unsigned char>(c) & 0xf];
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace rotkit
