// The block reader of number tables (number_table.cpp): numbers bit-identical
// to strtod in every printf spelling, the number syntax kept as it was (hex
// refused, nan/inf as before, overflow refused, underflow to strtod's value),
// and the same rows, header, line numbers and messages whatever the block
// size and the number of parsing threads (block boundaries inside and
// between every pair of lines, CRLF, no final newline, comments and bad rows
// at a boundary), from a stream, a file, standard input and a pipe alike. The
// csv quaternion fast path gives core's bits.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "data_test_util.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/representation.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/rotation_reader.h"

namespace {

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::FailingBuffer;
using rotkit_data_test::write_text;

std::uint64_t bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

double strtod_reference(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

// Everything a reader delivers, to compare two ways of reading.
struct Outcome {
  struct Row {
    std::size_t line;
    std::vector<std::uint64_t> value_bits;
    std::vector<std::string> fields;
    std::string text;
    bool unterminated;
    bool operator==(const Row& o) const {
      return line == o.line && value_bits == o.value_bits && fields == o.fields && text == o.text &&
             unterminated == o.unterminated;
    }
  };
  std::vector<Row> rows;
  std::vector<std::string> header;
  std::size_t header_line = 0;
  std::string error;  // what() of the exception that stopped the reading
  std::size_t error_line = 0;
  std::vector<std::string> skipped;
  std::size_t skipped_count = 0;
  std::size_t last_line = 0;  // line() at the end
};

void expect_same(const Outcome& a, const Outcome& b, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    EXPECT_TRUE(a.rows[k] == b.rows[k]) << "row " << k << " (line " << a.rows[k].line << " vs " << b.rows[k].line << ")";
  }
  EXPECT_EQ(a.header, b.header);
  EXPECT_EQ(a.header_line, b.header_line);
  EXPECT_EQ(a.error, b.error);
  EXPECT_EQ(a.error_line, b.error_line);
  EXPECT_EQ(a.skipped, b.skipped);
  EXPECT_EQ(a.skipped_count, b.skipped_count);
  EXPECT_EQ(a.last_line, b.last_line);
}

Outcome drain(NumberTableReader& reader) {
  Outcome out;
  NumberRow row;
  try {
    while (reader.next(row)) {
      Outcome::Row r;
      r.line = row.line;
      r.unterminated = row.unterminated;
      for (std::size_t k = 0; k < row.values.size(); ++k) {
        r.value_bits.push_back(bits(row.values[k]));
        r.fields.emplace_back(reader.field_text(k));
      }
      r.text = reader.current_line_text();
      out.rows.push_back(r);
    }
  } catch (const ParseError& e) {
    out.error = e.what();
    out.error_line = e.line();
  }
  out.header = reader.header();
  out.header_line = reader.header_line();
  out.skipped = reader.skipped_messages();
  out.skipped_count = reader.skipped();
  out.last_line = reader.line();
  return out;
}

Outcome read_stream(const std::string& text, NumberTableReader::Options o) {
  std::istringstream in(text);
  NumberTableReader reader(in, "mem", o);
  return drain(reader);
}

NumberTableReader::Options options(unsigned threads, std::size_t block, bool lenient = false,
                                   bool non_finite = false) {
  NumberTableReader::Options o;
  o.threads = threads;
  o.block_bytes = block;
  o.lenient = lenient;
  o.allow_non_finite = non_finite;
  return o;
}

// An independent reference: the line-by-line rules of number_table.h
// written out again (lines at '\n', the BOM of line 1 and one trailing '\r'
// removed, blank and '#' lines skipped, split_fields, parse_number, a first
// line of non-numbers as the header, non-finite values refused), without
// blocks or threads. Strict mode stops at the first bad row.
Outcome line_by_line(const std::string& text, const NumberTableReader::Options& o) {
  Outcome out;
  bool seen_data = false;
  std::size_t line = 0, begin = 0;
  auto reject = [&](const std::string& what) {
    if (!o.lenient) {
      out.error = "mem:" + std::to_string(line) + ": " + what;
      out.error_line = line;
      return false;
    }
    ++out.skipped_count;
    if (out.skipped.size() < BadRowPolicy::kKeptMessages) out.skipped.push_back("mem:" + std::to_string(line) + ": " + what);
    return true;
  };
  while (begin < text.size()) {
    const std::size_t nl = text.find('\n', begin);
    const bool unterminated = nl == std::string::npos;
    std::string l = text.substr(begin, unterminated ? std::string::npos : nl - begin);
    begin = unterminated ? text.size() : nl + 1;
    ++line;
    if (line == 1 && l.compare(0, 3, "\xEF\xBB\xBF") == 0) l.erase(0, 3);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    const std::string_view trimmed = trim_ascii_space(l);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const std::vector<std::string> fields = split_fields(l);
    Outcome::Row r;
    r.line = line;
    r.unterminated = unterminated;
    r.text = l;
    r.fields = fields;
    std::size_t bad = fields.size();
    bool any_number = false, finite = true;
    std::vector<double> values(fields.size());
    for (std::size_t k = 0; k < fields.size(); ++k) {
      const bool number = parse_number(fields[k], &values[k]);
      any_number = any_number || number;
      if (!number && bad == fields.size()) bad = k;
    }
    if (bad < fields.size()) {
      if (!seen_data && out.header.empty() && o.allow_header && !any_number) {
        out.header = fields;
        out.header_line = line;
        continue;
      }
      const std::string what = fields[bad].empty() ? "column " + std::to_string(bad + 1) + " is empty"
                                                   : "column " + std::to_string(bad + 1) + " " +
                                                         quote_for_message(fields[bad]) + " is not a number";
      if (!reject(what)) break;
      continue;
    }
    for (std::size_t k = 0; k < values.size() && finite; ++k) {
      if (!o.allow_non_finite && !std::isfinite(values[k])) {
        finite = false;
        if (!reject("column " + std::to_string(k + 1) + " is " + quote_for_message(fields[k]) + ", not a finite number")) {
          out.last_line = line;
          return out;
        }
      }
    }
    if (!finite) continue;
    for (double v : values) r.value_bits.push_back(bits(v));
    out.rows.push_back(r);
    seen_data = true;
  }
  out.last_line = line;
  return out;
}

// The text read with every small block size (boundaries at every byte of
// short texts) and a few large ones, 1 and 2 threads: all the same as one
// thread with the default block, which is returned.
Outcome same_for_every_block(const std::string& text, bool lenient = false, bool non_finite = false) {
  const Outcome reference = read_stream(text, options(1, 0, lenient, non_finite));
  Outcome independent = line_by_line(text, options(1, 0, lenient, non_finite));
  // A strict reader stops at the error: line() is then the line before it.
  if (!independent.error.empty()) independent.last_line = reference.last_line;
  expect_same(reference, independent, "the line-by-line rules");
  std::vector<std::size_t> blocks;
  for (std::size_t b = 1; b <= std::min<std::size_t>(text.size() + 1, 48); ++b) blocks.push_back(b);
  for (std::size_t b : {64, 97, 256, 4096}) blocks.push_back(b);
  for (unsigned threads : {1u, 2u}) {
    for (std::size_t b : blocks) {
      expect_same(read_stream(text, options(threads, b, lenient, non_finite)), reference,
                  "threads " + std::to_string(threads) + ", block " + std::to_string(b));
    }
  }
  return reference;
}

// ---- numbers ------------------------------------------------------------------

// Random doubles over the whole exponent range (random bit patterns), and
// values of every magnitude a rotation file has.
std::vector<double> random_doubles(std::size_t n) {
  std::mt19937_64 rng(20261220);
  std::vector<double> out;
  while (out.size() < n) {
    const std::uint64_t b = rng();
    double v;
    std::memcpy(&v, &b, sizeof v);
    if (std::isfinite(v)) out.push_back(v);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    out.push_back(unit(rng));
    out.push_back(unit(rng) * 1e3);
  }
  out.resize(n);
  return out;
}

std::vector<std::string> spellings(double v) {
  const char* formats[] = {"%.17g", "%.16g", "%.15g", "%.6g", "%g", "%.17e", "%.3e", "%.25e", "%E", "%.17G", "%a"};
  std::vector<std::string> out;
  char buffer[512];
  for (const char* f : formats) {
    if (std::strcmp(f, "%a") == 0) continue;  // hexadecimal: refused, tested below
    std::snprintf(buffer, sizeof buffer, f, v);
    out.push_back(buffer);
  }
  if (std::abs(v) < 1e20 && std::abs(v) > 1e-12) {
    for (const char* f : {"%.20f", "%f", "%.0f", "%.30f"}) {
      std::snprintf(buffer, sizeof buffer, f, v);
      out.push_back(buffer);
    }
  }
  return out;
}

TEST(DataBlockNumbers, BitIdenticalToStrtodInEveryPrintfSpelling) {
  std::vector<std::string> tokens;
  for (double v : random_doubles(3000)) {
    for (const std::string& s : spellings(v)) tokens.push_back(s);
  }
  // Hand-picked spellings: no leading digit, no fraction, signs, upper case,
  // long exponents, leading zeros, negative zero.
  for (const char* s : {".5", "5.", "-.5e-3", "1E+05", "1e-0005", "1e0000000000000000000005", "00012.5000",
                        "-0", "-0.0e0", "0e0", "+1.5", "+0.25e+2", "123456789012345678901234567890",
                        "0.000000000000000000000000000000000000000001234", "9007199254740993",
                        "2.2250738585072011e-308", "2.2250738585072014e-308", "1.7976931348623157e308",
                        "4.9406564584124654e-324", "2.4703282292062328e-324", "2.4703282292062327e-324",
                        "1e-320", "-1e-310", "1e-400", "-1e-400"}) {
    tokens.push_back(s);
  }
  // One token per line through the table (the block scan; '+' and
  // underflow take the line-by-line path), four per line too.
  std::string one_per_line, four_per_line;
  for (std::size_t k = 0; k < tokens.size(); ++k) {
    one_per_line += tokens[k] + "\n";
    const bool last_of_row = k % 4 == 3 || k + 1 == tokens.size();
    four_per_line += tokens[k] + (last_of_row ? "\n" : k % 2 ? " , " : ",");
  }
  const Outcome one = read_stream(one_per_line, options(2, 4096));
  ASSERT_TRUE(one.error.empty()) << one.error;
  ASSERT_EQ(one.rows.size(), tokens.size());
  std::size_t checked = 0;
  for (std::size_t k = 0; k < tokens.size(); ++k) {
    const double expected = strtod_reference(tokens[k]);
    ASSERT_EQ(one.rows[k].value_bits.size(), 1u);
    EXPECT_EQ(one.rows[k].value_bits[0], bits(expected)) << tokens[k];
    double via_parse_number = 0;
    ASSERT_TRUE(parse_number(tokens[k], &via_parse_number)) << tokens[k];
    EXPECT_EQ(bits(via_parse_number), bits(expected)) << tokens[k];
    ++checked;
  }
  const Outcome four = read_stream(four_per_line, options(2, 1000));
  ASSERT_TRUE(four.error.empty()) << four.error;
  std::size_t k = 0;
  for (const Outcome::Row& r : four.rows) {
    for (std::uint64_t b : r.value_bits) {
      ASSERT_LT(k, tokens.size());
      EXPECT_EQ(b, bits(strtod_reference(tokens[k]))) << tokens[k];
      ++k;
    }
  }
  EXPECT_EQ(k, tokens.size());
  EXPECT_GT(checked, 30000u);
}

TEST(DataBlockNumbers, HexadecimalFloatsAreRefusedAsBefore) {
  // parse_number takes from_chars' general format: no "0x" (strtod would).
  for (const char* s : {"0x1p3", "0x1.8p+1", "-0X1P-2", "0x10"}) {
    double v;
    EXPECT_FALSE(parse_number(s, &v)) << s;
    const Outcome o = read_stream(std::string("1,") + s + ",0,0\n", options(1, 0));
    EXPECT_EQ(o.error, std::string("mem:1: column 2 '") + s + "' is not a number");
  }
  char hex[64];
  std::snprintf(hex, sizeof hex, "%a", 0.1);
  // After a data row (before one, a line of non-numbers is a header).
  const Outcome o = read_stream(std::string("# hex\n1\n") + hex + "\n", options(2, 3));
  EXPECT_EQ(o.error, std::string("mem:3: column 1 '") + hex + "' is not a number");
}

TEST(DataBlockNumbers, NanAndInfAreRefusedByDefaultAndReadWhenAllowed) {
  const std::string text = "1,2,3\n4,nan,6\ninf,-inf,infinity\nnan(123),-nan,-Infinity\n7,8,9";
  const Outcome strict = same_for_every_block(text);
  EXPECT_EQ(strict.error, "mem:2: column 2 is 'nan', not a finite number");
  ASSERT_EQ(strict.rows.size(), 1u);
  const Outcome lenient = same_for_every_block(text, /*lenient=*/true);
  ASSERT_EQ(lenient.rows.size(), 2u);
  EXPECT_EQ(lenient.rows[1].line, 5u);
  EXPECT_TRUE(lenient.rows[1].unterminated);
  ASSERT_EQ(lenient.skipped.size(), 3u);
  EXPECT_EQ(lenient.skipped[1], "mem:3: column 1 is 'inf', not a finite number");
  EXPECT_EQ(lenient.skipped[2], "mem:4: column 1 is 'nan(123)', not a finite number");
  const Outcome allowed = same_for_every_block(text, false, /*non_finite=*/true);
  ASSERT_EQ(allowed.rows.size(), 5u);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(allowed.rows[2].value_bits, (std::vector<std::uint64_t>{bits(inf), bits(-inf), bits(inf)}));
  for (std::uint64_t b : {allowed.rows[1].value_bits[1], allowed.rows[3].value_bits[0], allowed.rows[3].value_bits[1]}) {
    double v;
    std::memcpy(&v, &b, sizeof v);
    EXPECT_TRUE(std::isnan(v));
  }
}

TEST(DataBlockNumbers, OverflowIsRefusedAndUnderflowGivesStrtodsValue) {
  const std::string text =
      "1.7976931348623157e308,-1.7976931348623157e308\n4.9406564584124654e-324,1e-400\n1.8e308,0\n-1e309,0\n";
  const Outcome lenient = same_for_every_block(text, true);
  ASSERT_EQ(lenient.rows.size(), 2u);
  EXPECT_EQ(lenient.rows[0].value_bits, (std::vector<std::uint64_t>{bits(DBL_MAX), bits(-DBL_MAX)}));
  EXPECT_EQ(lenient.rows[1].value_bits,
            (std::vector<std::uint64_t>{bits(std::numeric_limits<double>::denorm_min()), bits(0.0)}));
  ASSERT_EQ(lenient.skipped.size(), 2u);
  EXPECT_EQ(lenient.skipped[0], "mem:3: column 1 '1.8e308' is not a number");
  EXPECT_EQ(lenient.skipped[1], "mem:4: column 1 '-1e309' is not a number");
}

// ---- block boundaries and threads ----------------------------------------------

TEST(DataBlockBoundaries, HeaderCommentsCrlfAndNoFinalNewline) {
  const std::string text =
      "\xEF\xBB\xBF# made by a test\r\nw, x, y, z\r\n1,0,0,0\r\n0,1,0,0\r\n\r\n# comment, 1,2\n  0.5 0.5\t0.5,0.5  \n"
      " \t\r\n0,0,1,0";
  const Outcome o = same_for_every_block(text);
  EXPECT_TRUE(o.error.empty()) << o.error;
  EXPECT_EQ(o.header, (std::vector<std::string>{"w", "x", "y", "z"}));
  EXPECT_EQ(o.header_line, 2u);
  ASSERT_EQ(o.rows.size(), 4u);
  EXPECT_EQ(o.rows[0].line, 3u);
  EXPECT_EQ(o.rows[0].text, "1,0,0,0");  // the '\r' is not part of the line
  EXPECT_EQ(o.rows[2].line, 7u);
  EXPECT_EQ(o.rows[2].fields, (std::vector<std::string>{"0.5", "0.5", "0.5", "0.5"}));
  EXPECT_EQ(o.rows[3].line, 9u);
  EXPECT_TRUE(o.rows[3].unterminated);
  EXPECT_FALSE(o.rows[2].unterminated);
  EXPECT_EQ(o.last_line, 9u);
}

TEST(DataBlockBoundaries, ABadRowAtEveryPositionIsReportedAtItsLine) {
  // Rows of different lengths so that block boundaries fall everywhere.
  for (std::size_t bad = 1; bad <= 24; ++bad) {
    std::string text;
    for (std::size_t line = 1; line <= 24; ++line) {
      if (line == bad) {
        text += "0.25,oops,0,0\r\n";
      } else if (line % 5 == 0) {
        text += "# comment at line " + std::to_string(line) + "\n";
      } else {
        text += std::to_string(line) + "," + std::string(line % 7, '0') + "1.5,-2e-3,4\n";
      }
    }
    const Outcome strict = same_for_every_block(text);
    EXPECT_EQ(strict.error_line, bad);
    EXPECT_EQ(strict.error, "mem:" + std::to_string(bad) + ": column 2 'oops' is not a number");
    const Outcome lenient = same_for_every_block(text, true);
    ASSERT_EQ(lenient.skipped.size(), 1u);
    EXPECT_EQ(lenient.skipped[0], "mem:" + std::to_string(bad) + ": column 2 'oops' is not a number");
    EXPECT_EQ(lenient.last_line, 24u);
  }
}

TEST(DataBlockBoundaries, EmptyFieldsAndSeparatorsAsTheLineRulesHaveThem) {
  const std::string text = "1,,2\n,1\n1,\n1 ,, 2\n1 , 2\n1, ,2\n1,,\n,\n1 2,3\n+1,+-2\n1.5x,2\n";
  const Outcome o = same_for_every_block(text, true);
  ASSERT_EQ(o.rows.size(), 2u);
  EXPECT_EQ(o.rows[0].line, 5u);
  EXPECT_EQ(o.rows[0].fields, (std::vector<std::string>{"1", "2"}));
  EXPECT_EQ(o.rows[1].line, 9u);
  EXPECT_EQ(o.rows[1].fields, (std::vector<std::string>{"1", "2", "3"}));
  ASSERT_EQ(o.skipped_count, 9u);
  EXPECT_EQ(o.skipped[0], "mem:1: column 2 is empty");
  EXPECT_EQ(o.skipped[1], "mem:2: column 1 is empty");
  EXPECT_EQ(o.skipped[2], "mem:3: column 2 is empty");
  EXPECT_EQ(o.skipped[7], "mem:10: column 2 '+-2' is not a number");
  EXPECT_EQ(o.skipped[8], "mem:11: column 1 '1.5x' is not a number");
}

TEST(DataBlockBoundaries, ALineLongerThanTheBlockAndEmptyInputs) {
  std::string wide;
  for (int k = 0; k < 300; ++k) wide += (k ? "," : "") + std::to_string(k) + ".125";
  const Outcome o = same_for_every_block("1,2\n" + wide + "\n3,4\n");
  ASSERT_EQ(o.rows.size(), 3u);
  EXPECT_EQ(o.rows[1].value_bits.size(), 300u);
  EXPECT_EQ(o.rows[2].line, 3u);
  for (const std::string& text : {std::string(), std::string("\n\n\n"), std::string("# only\n# comments"),
                                  std::string(" \t\r\n\r\n\v\f\n\t")}) {
    const Outcome e = same_for_every_block(text);
    EXPECT_TRUE(e.rows.empty());
    EXPECT_TRUE(e.error.empty()) << e.error;
  }
  EXPECT_EQ(read_stream("\n\n\n", options(2, 1)).last_line, 3u);
}

TEST(DataBlockBoundaries, TwoThreadsOnManyBlocksGiveTheSerialRowsAndErrorLines) {
  // 6000 rows in blocks of 512 bytes: the helper thread parses most blocks.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::string text = "# t,w,x,y,z\n";
  for (int k = 0; k < 6000; ++k) {
    char line[200];
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g%s", u(rng), u(rng), u(rng), u(rng),
                  k % 3 == 0 ? "\r\n" : "\n");
    text += line;
    if (k % 997 == 0) text += "# a comment\n\n";
  }
  const Outcome serial = read_stream(text, options(1, 0));
  expect_same(serial, line_by_line(text, options(1, 0)), "the line-by-line rules");
  ASSERT_TRUE(serial.error.empty());
  ASSERT_EQ(serial.rows.size(), 6000u);
  for (std::size_t block : {512, 4096, 65536}) {
    expect_same(read_stream(text, options(2, block)), serial, "block " + std::to_string(block));
  }
  // A bad row deep in the input: the same line from both paths.
  const std::size_t at = text.find('\n', text.size() * 2 / 3) + 1;
  std::string worse = text;
  worse.insert(at, "1,2,x,4\n");
  const Outcome worse_serial = read_stream(worse, options(1, 0));
  const std::size_t expected_line =
      static_cast<std::size_t>(std::count(worse.begin(), worse.begin() + static_cast<long>(at), '\n')) + 1;
  EXPECT_EQ(worse_serial.error_line, expected_line);
  for (std::size_t block : {512, 4096}) {
    expect_same(read_stream(worse, options(2, block)), worse_serial, "bad row, block " + std::to_string(block));
  }
}

TEST(DataBlockBoundaries, AReadErrorComesAfterTheGoodRowsAtItsLine) {
  for (std::size_t block : {1, 5, 16, 0}) {
    for (unsigned threads : {1u, 2u}) {
      FailingBuffer buffer("1,0,0,0\n# c\n0,1,0,0\n0,0,1");  // the partial line is lost with the error
      std::istream in(&buffer);
      NumberTableReader table(in, "mem", options(threads, block));
      const Outcome o = drain(table);
      ASSERT_EQ(o.rows.size(), 2u) << block;
      EXPECT_EQ(o.rows[1].line, 3u);
      EXPECT_EQ(o.error_line, 4u);
      EXPECT_NE(o.error.find("mem:4: read error: simulated EIO"), std::string::npos) << o.error;
    }
  }
}

// ---- file, standard input, pipe ------------------------------------------------

// Runs `read` with fd 0 taken from `path` or from a pipe a thread fills with
// `text` in small pieces (short reads, as from a slow producer).
template <typename F>
Outcome with_stdin(const std::string& path, const std::string* pipe_text, F read) {
  const int saved = ::dup(0);
  std::thread writer;
  if (pipe_text == nullptr) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    ::dup2(fd, 0);
    ::close(fd);
  } else {
    int p[2];
    EXPECT_EQ(::pipe(p), 0);
    writer = std::thread([text = *pipe_text, out = p[1]] {
      for (std::size_t k = 0; k < text.size();) {
        const std::size_t piece = std::min<std::size_t>(text.size() - k, 1 + (k * 7919) % 3000);
        const ssize_t w = ::write(out, text.data() + k, piece);
        if (w <= 0) break;
        k += static_cast<std::size_t>(w);
      }
      ::close(out);
    });
    ::dup2(p[0], 0);
    ::close(p[0]);
  }
  Outcome o = read();
  if (writer.joinable()) writer.join();
  ::dup2(saved, 0);
  ::close(saved);
  return o;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) s.replace(p, from.size(), to);
  return s;
}

TEST(DataBlockSources, FileStandardInputAndPipeGiveTheSameRowsAndLines) {
  std::string text = "w,x,y,z\n";
  for (int k = 0; k < 20000; ++k) text += std::to_string(k) + ".5,0.25,-1e-3," + std::to_string(k % 17) + "\n";
  text += "1,2,bad,4\n5,6,7,8";
  const std::string path = write_text("block_sources.csv", text);
  for (unsigned threads : {1u, 2u}) {
    for (std::size_t block : {0, 3000}) {
      SCOPED_TRACE("threads " + std::to_string(threads) + " block " + std::to_string(block));
      const NumberTableReader::Options o = options(threads, block, /*lenient=*/true);
      auto file_reader = NumberTableReader::open(path, o);
      const Outcome file = drain(*file_reader);
      ASSERT_EQ(file.rows.size(), 20001u);
      ASSERT_EQ(file.skipped.size(), 1u);
      EXPECT_EQ(file.skipped[0], path + ":20002: column 3 'bad' is not a number");
      auto from_stdin = [&] {
        auto r = NumberTableReader::open("-", o);
        EXPECT_EQ(r->source(), "<stdin>");
        return drain(*r);
      };
      Outcome redirected = with_stdin(path, nullptr, from_stdin);
      Outcome piped = with_stdin(path, &text, from_stdin);
      for (Outcome* s : {&redirected, &piped}) {
        for (std::string& m : s->skipped) m = replace_all(m, "<stdin>", path);
        expect_same(*s, file, s == &redirected ? "stdin < file" : "pipe");
      }
      const Outcome stream = read_stream(text, o);
      EXPECT_EQ(stream.rows.size(), file.rows.size());
    }
  }
  std::remove(path.c_str());
}

// ---- csv quaternions -----------------------------------------------------------

TEST(DataBlockCsv, QuaternionRowsHaveCoresBitsAndMessages) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> off(-9e-7, 9e-7);
  std::vector<std::array<double, 4>> rows;
  std::string text;
  for (int k = 0; k < 2000; ++k) {
    std::array<double, 4> q{g(rng), g(rng), g(rng), g(rng)};
    double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double scale = (1 + off(rng)) / n;  // within the default 1e-6 of unit
    for (double& v : q) v *= scale;
    if (k == 5) q = {-0.0, 0, -1, 0};  // w = 0: canonical sign from x, y, z
    rows.push_back(q);
    char line[160];
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g\n", q[0], q[1], q[2], q[3]);
    text += line;
  }
  const std::string path = write_text("block_csv.csv", text);
  for (QuatOrder order : {QuatOrder::wxyz, QuatOrder::xyzw}) {
    RotationReaderOptions o;
    o.values.order = order;
    const auto samples = read_rotations(path, "csv", o);
    ASSERT_EQ(samples.size(), rows.size());
    Representation rep;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const Eigen::Quaterniond core = canonical(rotation_from_values(rows[k].data(), rep, o.values));
      for (int c = 0; c < 4; ++c) {
        ASSERT_EQ(bits(samples[k].rotation.coeffs()[c]), bits(core.coeffs()[c])) << "row " << k;
      }
    }
  }
  // Off unit, tiny and huge rows: core's path and message.
  const std::string bad = write_text("block_csv_bad.csv", "1,0,0,0\n2,0,0,0\n1e-300,0,0,0\n");
  RotationReaderOptions lenient;
  lenient.lenient = true;
  auto reader = open_rotation_reader(bad, "csv", lenient);
  RotationSample s;
  std::size_t count = 0;
  while (reader->next(s)) ++count;
  EXPECT_EQ(count, 1u);
  ASSERT_EQ(reader->skipped_messages().size(), 2u);
  Representation rep;
  const double two[4] = {2, 0, 0, 0};
  std::string core_message;
  try {
    rotation_from_values(two, rep, lenient.values);
  } catch (const InvalidInput& e) {
    core_message = e.what();
  }
  EXPECT_EQ(reader->skipped_messages()[0], bad + ":2: " + core_message);
  RotationReaderOptions loose;
  loose.values.tolerance = 0.5;
  loose.lenient = true;
  const auto tiny = read_rotations(write_text("block_csv_scaled.csv", "1.2e-300,0,0,0\n0,0,0,1.3\n"), "csv", loose);
  ASSERT_EQ(tiny.size(), 1u);  // 1.2e-300 is far from unit; 1.3 is within 0.5
  EXPECT_EQ(tiny[0].rotation.coeffs(), Eigen::Quaterniond(0, 0, 0, 1).coeffs());
  std::remove(path.c_str());
}

}  // namespace
