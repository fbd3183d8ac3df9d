#include "rotkit/data/number_table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "rotkit/core/error.h"

namespace rotkit {
namespace data {

namespace {
struct NoDelete {
  void operator()(std::istream*) const {}
};

bool parse_double(const std::string& token, double* out) {
  if (token.empty()) return false;
  const char* begin = token.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end != begin + token.size()) return false;
  if (errno == ERANGE && std::abs(v) > 1.0) return false;  // overflow to inf
  *out = v;
  return true;
}
}  // namespace

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool in_token = false;
  bool after_comma = false;
  for (char ch : line) {
    if (ch == ',') {
      if (in_token || after_comma || out.empty()) out.push_back(cur);
      cur.clear();
      in_token = false;
      after_comma = true;
    } else if (ch == ' ' || ch == '\t' || ch == '\r') {
      if (in_token) {
        out.push_back(cur);
        cur.clear();
        in_token = false;
        after_comma = false;
      }
    } else {
      cur.push_back(ch);
      in_token = true;
    }
  }
  if (in_token || after_comma) out.push_back(cur);
  return out;
}

NumberTableReader::NumberTableReader(std::istream& in, std::string source, Options options)
    : in_(&in), source_(std::move(source)), options_(options) {}

std::unique_ptr<NumberTableReader> NumberTableReader::open(const std::string& path, Options options) {
  if (path == "-") {
    return std::make_unique<NumberTableReader>(std::cin, "<stdin>", options);
  }
  auto file = std::make_unique<std::ifstream>(path);
  if (!*file) throw InvalidInput(path + ": cannot open for reading");
  auto reader = std::make_unique<NumberTableReader>(*file, path, options);
  reader->owned_ = std::move(file);
  return reader;
}

void NumberTableReader::fail(std::size_t line, const std::string& what) const {
  throw ParseError(source_, line, what);
}

bool NumberTableReader::next(NumberRow& row) {
  while (std::getline(*in_, buffer_)) {
    ++line_;
    std::size_t first = buffer_.find_first_not_of(" \t\r");
    if (first == std::string::npos || buffer_[first] == '#') continue;
    const std::vector<std::string> fields = split_fields(buffer_);
    row.line = line_;
    row.values.resize(fields.size());
    bool all_numbers = true;
    std::size_t bad = 0;
    for (std::size_t k = 0; k < fields.size(); ++k) {
      if (!parse_double(fields[k], &row.values[k])) {
        all_numbers = false;
        bad = k;
        break;
      }
    }
    if (!all_numbers) {
      // A header names every column: no field of it is a number.
      bool any_number = false;
      double ignored;
      for (const auto& f : fields) any_number = any_number || parse_double(f, &ignored);
      if (!seen_data_ && header_.empty() && options_.allow_header && !any_number) {
        header_ = fields;
        continue;
      }
      if (fields[bad].empty()) fail(line_, "column " + std::to_string(bad + 1) + " is empty");
      fail(line_, "column " + std::to_string(bad + 1) + " '" + fields[bad] + "' is not a number");
    }
    if (!options_.allow_non_finite) {
      for (std::size_t k = 0; k < row.values.size(); ++k) {
        if (!std::isfinite(row.values[k])) {
          fail(line_, "column " + std::to_string(k + 1) + " is " + fields[k] + ", not a finite number");
        }
      }
    }
    seen_data_ = true;
    return true;
  }
  if (in_->bad()) fail(line_, "read error");
  return false;
}

}  // namespace data
}  // namespace rotkit
