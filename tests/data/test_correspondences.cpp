// data::read_correspondences: the table of "x y z x' y' z' [weight]" rows the
// fits read, with ParseError FILE:LINE for every bad row.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/data/correspondences.h"

using namespace rotkit;
using namespace rotkit::data;

namespace {

Correspondences correspondences_from_text(const std::string& text, const CorrespondenceOptions& options = CorrespondenceOptions()) {
  std::istringstream in(text);
  return rotkit::data::read_correspondences(in, "pairs.txt", options);
}

// The message of the ParseError that reading `text` throws ("" if none).
std::string parse_error(const std::string& text, const CorrespondenceOptions& options = CorrespondenceOptions()) {
  try {
    correspondences_from_text(text, options);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

CorrespondenceOptions plain() { return CorrespondenceOptions(); }

CorrespondenceOptions weighted() {
  CorrespondenceOptions o;
  o.weighted = true;
  return o;
}

CorrespondenceOptions directions() {
  CorrespondenceOptions o;
  o.directions = true;
  return o;
}

}  // namespace

TEST(Correspondences, RoundTripOfPrintedRowsIsExact) {
  std::mt19937_64 rng(61);
  std::normal_distribution<double> normal(0.0, 1e3);
  std::uniform_real_distribution<double> weight(0.1, 10.0);
  Eigen::Matrix3Xd s(3, 25), t(3, 25);
  std::vector<double> w;
  std::string text = "# a comment\nx,y,z,x2,y2,z2,w\n";
  char buf[256];
  for (int i = 0; i < 25; ++i) {
    s.col(i) = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    t.col(i) = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    w.push_back(weight(rng));
    // Commas on even rows, white space on odd ones.
    const char* f = i % 2 ? "%.17g %.17g\t%.17g  %.17g %.17g %.17g %.17g\n" : "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n";
    std::snprintf(buf, sizeof buf, f, s(0, i), s(1, i), s(2, i), t(0, i), t(1, i), t(2, i), w.back());
    text += buf;
    if (i == 10) text += "\n# between rows\n";
  }
  const Correspondences c = correspondences_from_text(text, weighted());
  EXPECT_EQ(c.source, s);
  EXPECT_EQ(c.target, t);
  EXPECT_EQ(c.weights, w);
  EXPECT_EQ(c.source_name, "pairs.txt");
  ASSERT_EQ(c.lines.size(), 25u);
  EXPECT_EQ(c.lines.front(), 3u);   // after the comment and the header
  EXPECT_EQ(c.lines.back(), 29u);   // 25 rows + 2 inserted lines + 2 leading
}

TEST(Correspondences, UnweightedRowsLeaveTheWeightsEmpty) {
  const Correspondences c = correspondences_from_text("1 2 3 4 5 6\n-1 -2 -3 -4 -5 -6\n");
  ASSERT_EQ(c.source.cols(), 2);
  EXPECT_EQ(c.source.col(1), Eigen::Vector3d(-1, -2, -3));
  EXPECT_EQ(c.target.col(0), Eigen::Vector3d(4, 5, 6));
  EXPECT_TRUE(c.weights.empty());
}

TEST(Correspondences, EmptyInputIsRefused) {
  for (const char* text : {"", "\n\n", "# only a comment\n", "a,b,c,d,e,f\n"}) {
    try {
      correspondences_from_text(text);
      ADD_FAILURE() << "no error for '" << text << "'";
    } catch (const InvalidInput& e) {
      EXPECT_EQ(std::string(e.what()), "pairs.txt: no correspondences") << e.what();
    }
  }
}

TEST(Correspondences, BadRowsNameFileAndLine) {
  struct Case {
    std::string text;
    CorrespondenceOptions options;
    std::string expect;
  } cases[] = {
      {"1 0 0 1 0 0\n0 1 0 0 1\n", plain(), "pairs.txt:2: expected 6 numbers (x y z x' y' z'), found 5"},
      {"1 0 0\n", plain(), "pairs.txt:1: expected 6 numbers"},
      {"1 0 0 1 0 0 1 1\n", plain(), "pairs.txt:1: expected 6 numbers (x y z x' y' z'), found 8"},
      {"1 0 0 1 0 0 1\n", plain(), "pairs.txt:1: expected 6 numbers (x y z x' y' z'), found 7 (use weighted for a 7th column)"},
      {"1 0 0 1 0 0\n", weighted(), "pairs.txt:1: expected 7 numbers (x y z x' y' z' weight), found 6"},
      {"1 0 0 1 0 0\nnan 0 0 1 0 0\n", plain(), "pairs.txt:2:"},
      {"1 0 0 1 0 inf\n", plain(), "pairs.txt:1:"},
      {"# c\n1 0 0 1 0 x\n", plain(), "pairs.txt:2:"},
      {"1 0 0 1 0 0 1\n0 1 0 0 1 0 0\n", weighted(), "pairs.txt:2: weight 0 must be finite and > 0"},
      {"1 0 0 1 0 0 -2\n", weighted(), "pairs.txt:1: weight -2 must be finite and > 0"},
      {"1 0 0 1 0 0 1e999\n", weighted(), "pairs.txt:1:"},
      {"1 0 0 1 0 0\n0 0 0 0 1 0\n", directions(), "pairs.txt:2: source direction is the zero vector"},
      {"1 0 0 0 0 0\n", directions(), "pairs.txt:1: target direction is the zero vector"},
  };
  for (const auto& c : cases) {
    const std::string what = parse_error(c.text, c.options);
    EXPECT_EQ(what.rfind(c.expect, 0), 0u) << "input '" << c.text << "': " << what;
  }
  // A zero vector is a valid point.
  EXPECT_EQ(correspondences_from_text("0 0 0 0 0 0\n").source.cols(), 1);
  // The caller names its switch in the hint.
  CorrespondenceOptions cli;
  cli.weights_switch = "--weights";
  EXPECT_NE(parse_error("1 0 0 1 0 0 1\n", cli).find("(use --weights for a 7th column)"), std::string::npos);
}

TEST(Correspondences, FilesAreReadAndMissingFilesRefused) {
  const std::string path = rotkit_data_test::write_text("pairs.csv", "1,2,3,4,5,6\n7,8,9,10,11,12\n");
  const Correspondences c = rotkit::data::read_correspondences(path);
  EXPECT_EQ(c.source.cols(), 2);
  EXPECT_EQ(c.source_name, path);
  const std::string bad = rotkit_data_test::write_text("bad_pairs.csv", "1,2,3,4,5,6\n7,8,9\n");
  try {
    rotkit::data::read_correspondences(bad);
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(bad + ":2: expected 6 numbers", 0), 0u) << e.what();
  }
  EXPECT_THROW(rotkit::data::read_correspondences(rotkit_data_test::scratch("does_not_exist.csv")), InvalidInput);
}
