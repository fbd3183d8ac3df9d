// The text point readers (xyz / csv points, ASCII PCD and PLY bodies) on the
// block scanner of number_table.h: the same points, normals, line numbers,
// counts and messages for every block size (boundaries inside and between
// every pair of rows) and 1 or 2 parsing threads, as an independent line
// reader written below with the rules of point_cloud.h: comments (xyz only),
// a header row, rows before the vertices (PLY), the declared count (PCD
// exact, PLY a minimum), CRLF, a byte-order mark, no final newline, NaN
// points (PCD: PCL's invalid points), bad rows strict and lenient.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/point_cloud.h"

// A named namespace: the tests are compiled as one unity source.
namespace rotkit_point_block_test {

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::write_text;

std::uint64_t bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

struct PointOutcome {
  struct Row {
    std::size_t line;
    std::vector<std::uint64_t> value_bits;  // point, then normal
    bool operator==(const Row& o) const { return line == o.line && value_bits == o.value_bits; }
  };
  std::vector<Row> rows;
  std::string error;
  std::vector<std::string> skipped;
  std::size_t skipped_count = 0, invalid = 0;
  bool normals = false;
  std::size_t last_line = 0;
};

void expect_same(const PointOutcome& a, const PointOutcome& b, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    EXPECT_TRUE(a.rows[k] == b.rows[k]) << "row " << k << " (line " << a.rows[k].line << " vs " << b.rows[k].line << ")";
  }
  EXPECT_EQ(a.error, b.error);
  EXPECT_EQ(a.skipped, b.skipped);
  EXPECT_EQ(a.skipped_count, b.skipped_count);
  EXPECT_EQ(a.invalid, b.invalid);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.last_line, b.last_line);
}

PointOutcome read_blocks(const std::string& path, const char* format, bool lenient, unsigned threads,
                         std::size_t block) {
  PointOutcome out;
  try {
    auto reader = PointCloudReader::open(path, format, lenient);
    reader->set_text_reading(threads, block);
    CloudPoint p;
    try {
      while (reader->next(p)) {
        PointOutcome::Row r;
        r.line = reader->line();
        for (int k = 0; k < 3; ++k) r.value_bits.push_back(bits(p.point[k]));
        for (int k = 0; k < 3; ++k) r.value_bits.push_back(bits(p.normal[k]));
        out.rows.push_back(r);
      }
      out.last_line = reader->line();
    } catch (const ParseError& e) {
      out.error = e.what();
    }
    out.skipped = reader->skipped_messages();
    out.skipped_count = reader->skipped() - reader->invalid_points();
    out.invalid = reader->invalid_points();
    out.normals = reader->has_normals();
  } catch (const ParseError& e) {
    out.error = e.what();  // the header
  }
  return out;
}

// What the reference needs to know of the header (the real reader reads it).
struct Rules {
  std::size_t header_lines = 0;  // lines of the PCD/PLY header
  bool comment_lines = false, header_row = false;
  std::size_t rows_before = 0;
  bool counted = false, exact_count = false, nan_invalid = false;
  std::size_t declared = 0;
  std::size_t columns = 0, ix = 0, iy = 1, iz = 2;
  bool normals = false;
  std::size_t inx = 0, iny = 0, inz = 0;
};

int name_at(const std::vector<std::string>& names, const std::string& want) {
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::string lower = names[k];
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower == want) return static_cast<int>(k);
  }
  return -1;
}

// The rules of point_cloud.h, line by line over the whole text (no blocks,
// no threads); strict mode stops at the first bad row.
PointOutcome line_by_line(const std::string& path, const std::string& text, Rules r, bool lenient) {
  PointOutcome out;
  out.normals = r.normals;
  std::size_t line = 0, begin = 0, rows = 0;
  bool stop = false;
  auto reject = [&](const std::string& what) {
    const std::string m = path + ":" + std::to_string(line) + ": " + what;
    if (!lenient) {
      out.error = m;
      stop = true;
      return;
    }
    ++out.skipped_count;
    if (out.skipped.size() < BadRowPolicy::kKeptMessages) out.skipped.push_back(m);
  };
  auto number = [](const std::string& s, double* v) { return parse_number(s, v); };
  while (begin < text.size() && !stop) {
    const std::size_t nl = text.find('\n', begin);
    const bool unterminated = nl == std::string::npos;
    std::string l = text.substr(begin, unterminated ? std::string::npos : nl - begin);
    begin = unterminated ? text.size() : nl + 1;
    ++line;
    if (line <= r.header_lines) continue;
    if (line == 1 && l.compare(0, 3, "\xEF\xBB\xBF") == 0) l.erase(0, 3);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    const std::string_view trimmed = trim_ascii_space(l);
    if (trimmed.empty()) continue;
    if (r.counted && rows >= r.declared) {
      if (r.exact_count) {
        out.error = path + ":" + std::to_string(line) + ": a row after the " + std::to_string(r.declared) +
                    " points the header declares (POINTS, WIDTH x HEIGHT)";
      } else {
        out.last_line = line - 1;  // the reader stops before this line
      }
      return out;
    }
    if (r.comment_lines && trimmed[0] == '#') continue;
    const std::vector<std::string> t = split_fields(l);
    if (r.rows_before > 0) {
      --r.rows_before;
      continue;
    }
    double ignored;
    if (r.header_row) {
      r.header_row = false;
      if (std::none_of(t.begin(), t.end(), [&](const std::string& s) { return number(s, &ignored); })) {
        if (t.size() < 3) {
          reject("a header row needs at least 3 columns (x y z), found " + std::to_string(t.size()));
        } else {
          r.columns = t.size();
          const int x = name_at(t, "x"), y = name_at(t, "y"), z = name_at(t, "z");
          if (x >= 0 && y >= 0 && z >= 0) {
            r.ix = static_cast<std::size_t>(x), r.iy = static_cast<std::size_t>(y), r.iz = static_cast<std::size_t>(z);
          }
          const int a = name_at(t, "nx"), b = name_at(t, "ny"), c = name_at(t, "nz");
          if (a >= 0 && b >= 0 && c >= 0) {
            r.normals = out.normals = true;
            r.inx = static_cast<std::size_t>(a), r.iny = static_cast<std::size_t>(b), r.inz = static_cast<std::size_t>(c);
          }
        }
        continue;
      }
    }
    if (r.counted) ++rows;
    if (r.columns == 0) {
      if (t.size() < 3) {
        reject("a point needs at least 3 numbers (x y z), found " + std::to_string(t.size()));
        continue;
      }
      r.columns = t.size();
    }
    if (t.size() != r.columns) {
      reject(std::string(unterminated ? "truncated last line: " : "") + "a point row has " +
             std::to_string(r.columns) + " values, found " + std::to_string(t.size()));
      continue;
    }
    std::vector<double> v(t.size());
    bool ok = true;
    for (std::size_t k = 0; k < t.size() && ok; ++k) {
      if (!number(t[k], &v[k])) {
        reject("column " + std::to_string(k + 1) + " " + quote_for_message(t[k]) + " is not a number");
        ok = false;
      }
    }
    if (!ok) continue;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double p[6] = {v[r.ix], v[r.iy], v[r.iz], r.normals ? v[r.inx] : nan, r.normals ? v[r.iny] : nan,
                         r.normals ? v[r.inz] : nan};
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) {
      if (r.nan_invalid && (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2]))) {
        ++out.invalid;
        continue;
      }
      reject("the point has a non-finite coordinate");
      continue;
    }
    PointOutcome::Row row;
    row.line = line;
    for (double c : p) row.value_bits.push_back(bits(c));
    out.rows.push_back(row);
  }
  if (stop) return out;
  if (r.counted && rows < r.declared) {
    out.error = path + ":" + std::to_string(line) + ": truncated: the header declares " + std::to_string(r.declared) +
                " points, the file has " + std::to_string(rows);
    return out;
  }
  out.last_line = line;
  return out;
}

// Every small block size and a few large ones, 1 and 2 threads, strict and
// lenient: all equal to the line reader. Returns the lenient outcome.
PointOutcome same_for_every_block(const std::string& name, const char* format, const std::string& text,
                                  const Rules& rules) {
  const std::string path = write_text(name, text);
  PointOutcome lenient_reference;
  for (bool lenient : {false, true}) {
    const PointOutcome reference = line_by_line(path, text, rules, lenient);
    if (lenient) lenient_reference = reference;
    PointOutcome serial = read_blocks(path, format, lenient, 1, 0);
    // A strict reader stops at the error: its line() is not compared then.
    if (!reference.error.empty()) serial.last_line = reference.last_line;
    expect_same(serial, reference, std::string(format) + (lenient ? " lenient" : " strict") + ", default block");
    std::vector<std::size_t> blocks;
    for (std::size_t b = 1; b <= std::min<std::size_t>(text.size() + 1, 40); ++b) blocks.push_back(b);
    for (std::size_t b : {64, 97, 256, 4096}) blocks.push_back(b);
    for (unsigned threads : {1u, 2u}) {
      for (std::size_t b : blocks) {
        PointOutcome o = read_blocks(path, format, lenient, threads, b);
        if (!reference.error.empty()) o.last_line = reference.last_line;
        expect_same(o, reference, std::string(format) + (lenient ? " lenient" : " strict") + ", threads " +
                                      std::to_string(threads) + ", block " + std::to_string(b));
      }
    }
  }
  std::remove(path.c_str());
  return lenient_reference;
}

TEST(DataPointBlockBoundaries, XyzHeaderCommentsCrlfBomAndBadRows) {
  const std::string text =
      "\xEF\xBB\xBF# a scan\r\nZ, x ,y, nz,ny,nx\r\n3 1 2 1 0 0\r\n\r\n6,4,5,0,1,0\n  # 1 2 3 4 5 6\n9 7 8 0 0 1\n"
      "1 2 bad 0 0 1\n1 2 3\nnan 1 2 0 0 1\n1 2 3 nan inf -0\n+1 2 3 0 0 1\n1e-400 2 3 0 0 1\n,1,2,3,4,5\n"
      "1 2 3 4 5 6\n\t1.5e3\t-2.5\t0\t0\t0\t0   \n0x10 1 2 3 4 5\n1 2";
  Rules r;
  r.comment_lines = r.header_row = true;
  const PointOutcome o = same_for_every_block("xyz_blocks.xyz", "xyz", text, r);
  EXPECT_TRUE(o.normals);
  ASSERT_EQ(o.rows.size(), 8u);
  EXPECT_EQ(o.rows[0].line, 3u);
  EXPECT_EQ(o.rows[0].value_bits[0], bits(1.0));  // x is the second column
  EXPECT_EQ(o.rows[0].value_bits[3], bits(0.0));  // nx is the sixth
  EXPECT_EQ(o.rows[0].value_bits[5], bits(1.0));
  EXPECT_EQ(o.rows[2].line, 7u);
  ASSERT_GE(o.skipped.size(), 5u);
  const std::string path = rotkit_data_test::scratch("xyz_blocks.xyz");
  EXPECT_EQ(o.skipped[0], path + ":8: column 3 'bad' is not a number");
  EXPECT_EQ(o.skipped[1], path + ":9: a point row has 6 values, found 3");
  EXPECT_EQ(o.skipped[2], path + ":10: the point has a non-finite coordinate");
  EXPECT_EQ(o.skipped.back(), path + ":18: truncated last line: a point row has 6 values, found 2");
}

TEST(DataPointBlockBoundaries, CsvPointsWithoutHeaderAndTheFirstRowsCount) {
  // The first row fixes the count; a short first row is refused first.
  const std::string text = "1,2\n0.5,0.25,0.125\n1,2,3,4\n-1e300,2e-300,3\n#\n1,,3\n4, 5 ,6\n7 8 9,";
  Rules r;
  r.comment_lines = r.header_row = true;
  const PointOutcome o = same_for_every_block("points_blocks.csv", "xyz", text, r);
  ASSERT_EQ(o.rows.size(), 3u);
  EXPECT_EQ(o.rows[2].line, 7u);
  const std::string path = rotkit_data_test::scratch("points_blocks.csv");
  ASSERT_EQ(o.skipped.size(), 4u);
  EXPECT_EQ(o.skipped[0], path + ":1: a point needs at least 3 numbers (x y z), found 2");
  EXPECT_EQ(o.skipped[2], path + ":6: column 2 '' is not a number");
  EXPECT_EQ(o.skipped[3], path + ":8: truncated last line: a point row has 3 values, found 4");
}

std::string pcd_header(std::size_t points, bool normals) {
  return std::string("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z") + (normals ? " normal_x normal_y normal_z" : "") +
         "\nWIDTH " + std::to_string(points) + "\nHEIGHT 1\nPOINTS " + std::to_string(points) + "\nDATA ascii\n";
}

TEST(DataPointBlockBoundaries, AsciiPcdBodiesInvalidPointsAndTheDeclaredCount) {
  const std::string body = "1 2 3 0 0 1\r\nnan nan nan nan nan nan\n\n4 5 6 1 0 0\n# not a comment\n7 8 9 0 1 0\n";
  Rules r;
  r.header_lines = 7;
  r.counted = r.exact_count = r.nan_invalid = r.normals = true;
  r.columns = 6, r.inx = 3, r.iny = 4, r.inz = 5;
  r.declared = 5;
  const PointOutcome exact = same_for_every_block("blocks_exact.pcd", "pcd", pcd_header(5, true) + body, r);
  ASSERT_EQ(exact.rows.size(), 3u);
  EXPECT_EQ(exact.rows[1].line, 11u);
  EXPECT_EQ(exact.invalid, 1u);
  ASSERT_EQ(exact.skipped.size(), 1u);
  const std::string path = rotkit_data_test::scratch("blocks_exact.pcd");
  EXPECT_EQ(exact.skipped[0], path + ":12: a point row has 6 values, found 4");
  // A row after the declared points; too few rows.
  r.declared = 4;
  const PointOutcome extra = same_for_every_block("blocks_extra.pcd", "pcd", pcd_header(4, true) + body, r);
  EXPECT_EQ(extra.error, rotkit_data_test::scratch("blocks_extra.pcd") +
                             ":13: a row after the 4 points the header declares (POINTS, WIDTH x HEIGHT)");
  r.declared = 7;
  const PointOutcome short_file = same_for_every_block("blocks_short.pcd", "pcd", pcd_header(7, true) + body, r);
  EXPECT_EQ(short_file.error,
            rotkit_data_test::scratch("blocks_short.pcd") + ":13: truncated: the header declares 7 points, the file has 5");
}

TEST(DataPointBlockBoundaries, AsciiPlyRowsBeforeTheVerticesAndFacesAfter) {
  const std::string header =
      "ply\nformat ascii 1.0\ncomment rows before and after\nelement camera 2\nproperty float f\n"
      "element vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty float nx\n"
      "property float ny\nproperty float nz\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
  // Rows before the vertices may be anything; after the vertices nothing is read.
  const std::string body = "not numbers at all\n0.5\n1 2 3 0 0 1\n# 4 5 6 0 0 1\n4 5 6 0 0 1\n7 8 9 1 0 0\n"
                           "3 0 1 2\nfaces, not numbers\n";
  Rules r;
  r.header_lines = 15;
  r.rows_before = 2;
  r.counted = r.normals = true;
  r.columns = 6, r.inx = 3, r.iny = 4, r.inz = 5;
  r.declared = 4;
  const PointOutcome o = same_for_every_block("blocks.ply", "ply", header + body, r);
  ASSERT_EQ(o.rows.size(), 3u);
  EXPECT_EQ(o.rows.back().line, 21u);
  ASSERT_EQ(o.skipped.size(), 1u);
  EXPECT_EQ(o.skipped[0], rotkit_data_test::scratch("blocks.ply") + ":19: a point row has 6 values, found 7");
  EXPECT_EQ(o.last_line, 21u);
}

TEST(DataPointBlockBoundaries, ManyBlocksOnTwoThreadsGiveTheSerialPoints) {
  std::string text = "x,y,z\n";
  for (int k = 0; k < 5000; ++k) {
    char line[160];
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g%s", k * 0.001, -k * 1e-7, std::sqrt(k + 0.5),
                  k % 3 ? "\n" : "\r\n");
    text += line;
    if (k == 4321) text += "1,2,oops\n";
  }
  const std::string path = write_text("blocks_many.csv", text);
  Rules r;
  r.comment_lines = r.header_row = true;
  for (bool lenient : {false, true}) {
    const PointOutcome reference = line_by_line(path, text, r, lenient);
    for (std::size_t block : {std::size_t(0), std::size_t(512), std::size_t(4096)}) {
      for (unsigned threads : {1u, 2u}) {
        PointOutcome o = read_blocks(path, "xyz", lenient, threads, block);
        if (!reference.error.empty()) o.last_line = reference.last_line;
        expect_same(o, reference, "block " + std::to_string(block) + " threads " + std::to_string(threads));
      }
    }
    EXPECT_EQ(reference.rows.size(), lenient ? 5000u : 4322u);
  }
  std::remove(path.c_str());
}

}  // namespace rotkit_point_block_test
