#include "rotkit/data/number_table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "rotkit/core/error.h"

namespace rotkit {
namespace data {

namespace {

bool is_blank(char ch) { return ch == ' ' || ch == '\t' || ch == '\r'; }

// The fields of one line as [begin, end) offsets, with the same rules as
// split_fields (commas and/or white space; an empty field between two commas
// is kept so that it can be reported). No allocation once `spans` has grown.
void field_spans(const std::string& line, std::vector<std::pair<std::size_t, std::size_t>>& spans) {
  spans.clear();
  bool in_token = false;
  bool after_comma = false;
  std::size_t start = 0;
  const std::size_t n = line.size();
  for (std::size_t i = 0; i < n; ++i) {
    const char ch = line[i];
    if (ch == ',') {
      if (in_token) {
        spans.emplace_back(start, i);
      } else if (after_comma || spans.empty()) {
        spans.emplace_back(i, i);
      }
      in_token = false;
      after_comma = true;
    } else if (is_blank(ch)) {
      if (in_token) {
        spans.emplace_back(start, i);
        in_token = false;
        after_comma = false;
      }
    } else if (!in_token) {
      start = i;
      in_token = true;
    }
  }
  if (in_token) {
    spans.emplace_back(start, n);
  } else if (after_comma) {
    spans.emplace_back(n, n);
  }
}

// strtod on a span of the line (the character after it is a separator or the
// terminating NUL, so strtod stops there by itself).
bool parse_span(const std::string& line, std::size_t b, std::size_t e, double* out) {
  if (b == e) return false;
  const char* begin = line.c_str() + b;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end != line.c_str() + e) return false;
  if (errno == ERANGE && std::abs(v) > 1.0) return false;  // overflow to inf
  *out = v;
  return true;
}

}  // namespace

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  field_spans(line, spans);
  std::vector<std::string> out;
  out.reserve(spans.size());
  for (const auto& s : spans) out.emplace_back(line, s.first, s.second - s.first);
  return out;
}

NumberTableReader::NumberTableReader(std::unique_ptr<TextLineReader> lines, Options options)
    : lines_(std::move(lines)), options_(options), bad_rows_(options.lenient, lines_->source()) {}

NumberTableReader::NumberTableReader(std::istream& in, std::string source, Options options)
    : NumberTableReader(std::make_unique<TextLineReader>(in, std::move(source)), options) {}

std::unique_ptr<NumberTableReader> NumberTableReader::open(const std::string& path, Options options) {
  return std::unique_ptr<NumberTableReader>(new NumberTableReader(TextLineReader::open(path), options));
}

void NumberTableReader::fail(std::size_t line, const std::string& what) const { lines_->fail(line, what); }

bool NumberTableReader::next(NumberRow& row) {
  static thread_local std::vector<std::pair<std::size_t, std::size_t>> spans;
  while (lines_->next_line(buffer_)) {
    const std::size_t line = lines_->line();
    const std::size_t first = buffer_.find_first_not_of(" \t\r");
    if (first == std::string::npos || buffer_[first] == '#') continue;
    field_spans(buffer_, spans);
    row.line = line;
    row.unterminated = lines_->unterminated();
    row.values.resize(spans.size());
    std::size_t bad = spans.size();
    for (std::size_t k = 0; k < spans.size(); ++k) {
      if (!parse_span(buffer_, spans[k].first, spans[k].second, &row.values[k])) {
        bad = k;
        break;
      }
    }
    if (bad < spans.size()) {
      // A header names every column: no field of it is a number.
      bool any_number = false;
      double ignored;
      for (const auto& s : spans) any_number = any_number || parse_span(buffer_, s.first, s.second, &ignored);
      if (!seen_data_ && header_.empty() && options_.allow_header && !any_number) {
        header_ = split_fields(buffer_);
        header_line_ = line;
        continue;
      }
      const std::string field = buffer_.substr(spans[bad].first, spans[bad].second - spans[bad].first);
      if (field.empty()) {
        bad_rows_.reject(line, "column " + std::to_string(bad + 1) + " is empty");
      } else {
        bad_rows_.reject(line, "column " + std::to_string(bad + 1) + " '" + field + "' is not a number");
      }
      continue;  // lenient: skipped
    }
    if (!options_.allow_non_finite) {
      bool finite = true;
      for (std::size_t k = 0; k < row.values.size() && finite; ++k) {
        if (!std::isfinite(row.values[k])) {
          finite = false;
          const std::string field = buffer_.substr(spans[k].first, spans[k].second - spans[k].first);
          bad_rows_.reject(line, "column " + std::to_string(k + 1) + " is " + field + ", not a finite number");
        }
      }
      if (!finite) continue;
    }
    seen_data_ = true;
    return true;
  }
  return false;
}

}  // namespace data
}  // namespace rotkit
