// json_string_literal (core/error.h): RFC 8259 section 7 -- quotation mark,
// reverse solidus and the control characters U+0000..U+001F must be escaped;
// every other byte may stand as it is (UTF-8 passes through).
#include <string>

#include <gtest/gtest.h>

#include "rotkit/core/error.h"

namespace {

TEST(JsonStringLiteral, EscapesWhatRfc8259Requires) {
  EXPECT_EQ(rotkit::json_string_literal(""), "\"\"");
  EXPECT_EQ(rotkit::json_string_literal("plain text"), "\"plain text\"");
  EXPECT_EQ(rotkit::json_string_literal("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(rotkit::json_string_literal("\n\t\r"), "\"\\n\\t\\r\"");
  EXPECT_EQ(rotkit::json_string_literal(std::string("\0\x01\x1f", 3)), "\"\\u0000\\u0001\\u001f\"");
  EXPECT_EQ(rotkit::json_string_literal("\x7f/\xc3\xa9"), "\"\x7f/\xc3\xa9\"");  // DEL, '/' and UTF-8 as they are
  // Every byte below 0x20 comes out as six characters \u00XX, none raw.
  for (int c = 0; c < 0x20; ++c) {
    const std::string out = rotkit::json_string_literal(std::string(1, static_cast<char>(c)));
    for (char ch : out) EXPECT_GE(static_cast<unsigned char>(ch), 0x20) << c;
  }
}

}  // namespace
