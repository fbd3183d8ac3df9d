#include "rotkit/core/error.h"

namespace rotkit {

ParseError::ParseError(std::string file, std::size_t line, const std::string& what)
    : InvalidInput(file + ":" + std::to_string(line) + ": " + what),
      file_(std::move(file)),
      line_(line),
      reason_(what) {}

}  // namespace rotkit
