// The token formats (g2o, COLMAP) read their lines from number_table.h's
// blocks: for every block size (boundaries inside and between every pair of
// lines) and 1 or 2 threads, the records, line numbers and messages are the
// ones the generator below knows it wrote: comments, blank and white-space
// lines, CRLF, COLMAP's empty and '#'-led POINTS2D lines, bad records, a
// last line without '\n'.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/data/rotation_reader.h"

// A named namespace: the tests are compiled as one unity source.
namespace rotkit_token_block_test {

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;
using rotkit_data_test::write_text;

struct Expected {
  std::vector<std::size_t> lines;
  std::vector<long long> ids;
  std::vector<Eigen::Quaterniond> rotations;  // as written (not yet canonical)
  std::vector<std::string> names;
  std::vector<std::string> messages;  // "LINE: what", in order
};

struct Got {
  std::vector<RotationSample> samples;
  std::vector<std::string> messages;
  std::string error;
};

Got read_all(const std::string& path, const char* format, bool lenient, unsigned threads, std::size_t block) {
  RotationReaderOptions o;
  o.lenient = lenient;
  o.parse_threads = threads;
  o.parse_block_bytes = block;
  if (std::string(format) == "g2o") o.graph = GraphElements::vertices;
  Got g;
  auto reader = open_rotation_reader(path, format, o);
  RotationSample s;
  try {
    while (reader->next(s)) g.samples.push_back(s);
  } catch (const ParseError& e) {
    g.error = e.what();
  }
  g.messages = reader->skipped_messages();
  return g;
}

void expect_as_written(const Got& g, const Expected& e, const std::string& path, bool lenient, const std::string& what) {
  SCOPED_TRACE(what);
  std::size_t rows = e.lines.size();
  if (!lenient) {
    // Strict: the records before the first bad one, then its message.
    ASSERT_FALSE(e.messages.empty());
    const std::size_t bad_line = std::stoul(e.messages[0]);
    rows = 0;
    while (rows < e.lines.size() && e.lines[rows] < bad_line) ++rows;
    EXPECT_EQ(g.error, path + ":" + e.messages[0]);
  } else {
    ASSERT_EQ(g.messages.size(), e.messages.size());
    for (std::size_t k = 0; k < e.messages.size(); ++k) EXPECT_EQ(g.messages[k], path + ":" + e.messages[k]);
  }
  ASSERT_EQ(g.samples.size(), rows);
  for (std::size_t k = 0; k < rows; ++k) {
    EXPECT_EQ(g.samples[k].line, e.lines[k]) << k;
    EXPECT_EQ(g.samples[k].id, e.ids[k]) << k;
    EXPECT_LE(angle_between(g.samples[k].rotation, e.rotations[k]), 1e-15) << k;
    if (!e.names.empty()) {
      EXPECT_EQ(g.samples[k].name, e.names[k]) << k;
    }
  }
}

void for_every_block(const std::string& path, const char* format, const Expected& e, std::size_t size) {
  std::vector<std::size_t> blocks = {0, 64, 97, 256, 4096};
  for (std::size_t b = 1; b <= std::min<std::size_t>(size + 1, 40); ++b) blocks.push_back(b);
  for (bool lenient : {false, true}) {
    for (unsigned threads : {1u, 2u}) {
      for (std::size_t b : blocks) {
        expect_as_written(read_all(path, format, lenient, threads, b), e, path, lenient,
                          std::string(format) + (lenient ? " lenient" : " strict") + ", threads " +
                              std::to_string(threads) + ", block " + std::to_string(b));
      }
    }
  }
}

Eigen::Quaterniond random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0, 1);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  return q.normalized();
}

std::string number(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

TEST(DataTokenBlockBoundaries, G2oRecordsCommentsCrlfAndBadRecordsAtTheirLines) {
  std::mt19937_64 rng(5);
  Expected e;
  std::string text;
  std::size_t line = 0;
  auto add = [&](const std::string& l, const char* end = "\n") {
    text += l + end;
    ++line;
  };
  for (int k = 0; k < 40; ++k) {
    if (k % 7 == 1) add("# a comment " + std::to_string(k));
    if (k % 5 == 2) add(k % 2 ? "" : " \t ", "\r\n");
    if (k == 13) {
      add("VERTEX_SE3:QUAT 13 0 0 x 0 0 0 1");
      e.messages.push_back(std::to_string(line) + ": field 5 'x' is not a number");
      continue;
    }
    if (k == 29) {
      add("  FOO 1 2");
      e.messages.push_back(std::to_string(line) +
                           ": unknown record type 'FOO' (expected VERTEX_SE3:QUAT, EDGE_SE3:QUAT, VERTEX_SE2, EDGE_SE2 or FIX)");
      continue;
    }
    const Eigen::Quaterniond q = random_unit(rng);
    add("VERTEX_SE3:QUAT " + std::to_string(k) + " " + number(k * 0.5) + " 0 -1 " + number(q.x()) + "\t" +
            number(q.y()) + " " + number(q.z()) + " " + number(q.w()),
        k % 3 ? "\n" : "\r\n");
    e.lines.push_back(line);
    e.ids.push_back(k);
    e.rotations.push_back(q);
  }
  text += "VERTEX_SE3:QUAT 99 0 0";  // cut short, no '\n'
  ++line;
  e.messages.push_back(std::to_string(line) + ": truncated last line: VERTEX_SE3:QUAT (id x y z qx qy qz qw) has 9 "
                                              "fields, found 4");
  const std::string path = write_text("token_blocks.g2o", text);
  for_every_block(path, "g2o", e, text.size());
  std::remove(path.c_str());
}

TEST(DataTokenBlockBoundaries, ColmapImageAndPoints2dLinesWhateverTheyHold) {
  std::mt19937_64 rng(9);
  Expected e;
  std::string text = "# Image list with two lines of data per image:\n#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n";
  std::size_t line = 2;
  for (int k = 1; k <= 30; ++k) {
    if (k % 6 == 0) {
      text += "\n# between images\n";
      line += 2;
    }
    const Eigen::Quaterniond q = random_unit(rng);
    const std::string name = k % 4 ? "frame " + std::to_string(k) + ".png" : "img" + std::to_string(k) + ".jpg";
    text += std::to_string(k) + " " + number(q.w()) + " " + number(q.x()) + " " + number(q.y()) + " " + number(q.z()) +
            " 1 2 3 7 " + name + (k % 3 ? "\n" : "\r\n");
    const std::size_t image_line = ++line;
    // The POINTS2D line: empty, blank, triples, a '#' line (not a comment
    // here: a bad POINTS2D line), a wrong count.
    std::string points;
    bool bad = false;
    switch (k % 5) {
      case 0: points = ""; break;
      case 1: points = " \t"; break;
      case 2: points = "1.5 2.5 -1 3 4 17"; break;
      case 3: points = k == 8 ? "# 1 2 3" : "10 20 30"; bad = k == 8; break;
      case 4: points = k == 19 ? "1 2" : "0 0 -1"; bad = k == 19; break;
    }
    text += points + "\n";
    ++line;
    if (bad) {
      e.messages.push_back(std::to_string(line) + ": the POINTS2D line of image line " + std::to_string(image_line) +
                           " needs (X Y POINT3D_ID) triples of numbers, found " + (k == 8 ? "4" : "2") + " fields");
      continue;
    }
    e.lines.push_back(image_line);
    e.ids.push_back(k);
    e.rotations.push_back(q.conjugate());  // COLMAP stores world -> camera
    e.names.push_back(name);
  }
  // The last image line has no POINTS2D line and no '\n': read as it is.
  const Eigen::Quaterniond q = random_unit(rng);
  text += "31 " + number(q.w()) + " " + number(q.x()) + " " + number(q.y()) + " " + number(q.z()) + " 0 0 0 1 last.png";
  e.lines.push_back(++line);
  e.ids.push_back(31);
  e.rotations.push_back(q.conjugate());
  e.names.push_back("last.png");
  const std::string path = write_text("token_blocks_images.txt", text);
  for_every_block(path, "colmap", e, text.size());
  std::remove(path.c_str());
}

}  // namespace rotkit_token_block_test
