#include "rotkit/data/number_table.h"

#include <cmath>

#include "rotkit/core/error.h"

namespace rotkit {
namespace data {

namespace {


// The fields of one line as [begin, end) offsets, with the same rules as
// split_fields (commas and/or white space; an empty field between two commas
// is kept so that it can be reported). No allocation once `spans` has grown.
void field_spans(const std::string& line, std::vector<std::pair<std::size_t, std::size_t>>& spans) {
  spans.clear();
  bool after_comma = false;
  const char* const data = line.data();
  const std::size_t n = line.size();
  std::size_t i = 0;
  while (i < n) {
    const char ch = data[i];
    if (ch == ',') {
      if (after_comma || spans.empty()) spans.emplace_back(i, i);  // ",," or a leading ','
      after_comma = true;
      ++i;
    } else if (is_ascii_space(ch)) {
      ++i;
    } else {
      // A token: scan to the next separator in one tight loop.
      const std::size_t start = i;
      while (i < n && data[i] != ',' && !is_ascii_space(data[i])) ++i;
      spans.emplace_back(start, i);
      after_comma = false;
      // Blanks then a comma end this token; a comma right after the token
      // must not count as an empty field.
      std::size_t j = i;
      while (j < n && is_ascii_space(data[j])) ++j;
      if (j < n && data[j] == ',') {
        i = j + 1;
        after_comma = true;
        // "1," at the end of the line: a trailing empty field.
        std::size_t k = i;
        while (k < n && is_ascii_space(data[k])) ++k;
        if (k == n) spans.emplace_back(n, n);
      } else {
        i = j;
      }
    }
  }
  if (after_comma && (spans.empty() || spans.back().first != n)) {
    // The line ends in a comma not yet closed by an empty field (",,"-style
    // endings and a lone ",").
    if (n == 0 || data[n - 1] == ',' || is_ascii_space(data[n - 1])) spans.emplace_back(n, n);
  }
}

// A span of the line as a double, by the one number parser (text_source.h).
bool parse_span(const std::string& line, std::size_t b, std::size_t e, double* out) {
  return parse_number(std::string_view(line).substr(b, e - b), out);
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

std::string_view NumberTableReader::field_text(std::size_t k) const {
  if (k >= spans_.size()) return {};
  return std::string_view(buffer_).substr(spans_[k].first, spans_[k].second - spans_[k].first);
}

bool NumberTableReader::next(NumberRow& row) {
  auto& spans = spans_;
  while (lines_->next_line(buffer_)) {
    const std::size_t line = lines_->line();
    const std::string_view text = trim_ascii_space(buffer_);
    if (text.empty() || text[0] == '#') continue;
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
      const std::string_view field = field_text(bad);
      if (field.empty()) {
        bad_rows_.reject(line, "column " + std::to_string(bad + 1) + " is empty");
      } else {
        bad_rows_.reject(line, "column " + std::to_string(bad + 1) + " " + quote_for_message(field) + " is not a number");
      }
      continue;  // lenient: skipped
    }
    if (!options_.allow_non_finite) {
      bool finite = true;
      for (std::size_t k = 0; k < row.values.size() && finite; ++k) {
        if (!std::isfinite(row.values[k])) {
          finite = false;
          // The text as written ("nan", "-inf"; "nan(chars)" can be long).
          bad_rows_.reject(line, "column " + std::to_string(k + 1) + " is " + quote_for_message(field_text(k)) +
                                     ", not a finite number");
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
