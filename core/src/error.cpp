#include "rotkit/core/error.h"

#include <cstdio>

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

}  // namespace rotkit
