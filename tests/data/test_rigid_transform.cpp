// read_rigid_transform (rotkit register --init): the 4x4, 3x4 and KITTI-line
// layouts against the matrix they were written from, and every refusal with
// its FILE:LINE; write_rigid_transform (rotkit register -o) read back by it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>

#include "data_test_util.h"
#include "rotkit/core/core.h"
#include "rotkit/data/rigid_transform.h"

using rotkit::data::read_rigid_transform;
using rotkit::data::write_rigid_transform;
using rotkit_data_test::error_of;
using rotkit_data_test::write_text;

namespace {

// Row-major text of [R | t] (and the row 0 0 0 1 when `full`), at 17 digits.
std::string transform_text(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, bool full, const char* row_end) {
  std::ostringstream out;
  out.precision(17);
  for (int i = 0; i < 3; ++i) {
    out << r(i, 0) << ' ' << r(i, 1) << ' ' << r(i, 2) << ' ' << t(i) << row_end;
  }
  if (full) out << "0 0 0 1\n";
  return out.str();
}

TEST(RigidTransform, EveryLayoutReadsBackTheMatrixItWasWrittenFrom) {
  std::mt19937_64 rng(41);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Matrix3d r = rotkit::uniform_rotation(rng).toRotationMatrix();
    const Eigen::Vector3d t(std::ldexp(1.0, k - 10), -0.25 * k, 1e6);
    for (const auto& [full, row_end] : {std::pair<bool, const char*>{true, "\n"}, {false, "\n"}, {false, " "}}) {
      const std::string path = write_text("rt.txt", "# a comment\n" + transform_text(r, t, full, row_end) + "\n");
      const rotkit::data::RigidTransform x = read_rigid_transform(path);
      // 17 digits read back exactly; the projection of an exact rotation moves it by rounding only.
      EXPECT_LT((x.rotation - r).cwiseAbs().maxCoeff(), 1e-15) << k;  // a few ulps of 1
      EXPECT_EQ(x.translation, t) << k;
      EXPECT_NEAR(x.rotation.determinant(), 1.0, 1e-15);
    }
  }
}

TEST(RigidTransform, ARotationOffByLessThanTheToleranceIsProjected) {
  // Four decimals, as a user types them: within kRotationTolerance? No (1e-4 off): refused, saying so.
  const std::string four = write_text("four.txt", "0.7071 -0.7071 0 1\n0.7071 0.7071 0 2\n0 0 1 3\n");
  EXPECT_NE(error_of([&] { read_rigid_transform(four); }).find(four + ":1:"), std::string::npos)
      << error_of([&] { read_rigid_transform(four); });
  // 1e-9 off: projected onto SO(3) exactly.
  const double c = std::cos(0.3), s = std::sin(0.3);
  std::ostringstream text;
  text.precision(17);
  text << c + 1e-9 << ' ' << -s << " 0 0\n" << s << ' ' << c << " 0 0\n0 0 1 0\n0 0 0 1\n";
  const rotkit::data::RigidTransform x = read_rigid_transform(write_text("close.txt", text.str()));
  EXPECT_LT((x.rotation.transpose() * x.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_NEAR(std::atan2(x.rotation(1, 0), x.rotation(0, 0)), 0.3, 1e-9);
}

TEST(RigidTransform, WrongCountsRowsAndBlocksSayFileAndLine) {
  struct Case {
    const char* text;
    const char* expected;  // after "FILE:"
  };
  const Case cases[] = {
      {"1 0 0 0\n0 1 0 0\n0 0 1\n", "3: 11 numbers: expected a 4x4 transform"},
      {"1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1 5\n", "4: more than 16 numbers"},
      {"1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 2\n", "4: the last row of a 4x4 transform must be 0 0 0 1, got 0 0 0 2"},
      {"1 0 0 0\n0 1 0 0\n0 0 1 0\n0.5 0 0 1\n", "4: the last row of a 4x4 transform must be 0 0 0 1"},
      {"2 0 0 0\n0 2 0 0\n0 0 2 0\n", "1: the rotation block"},
      {"1 0 0 0\n0 1 0 0\n0 0 -1 0\n", "1: the rotation block"},
      {"1 0 0 0\n0 1 0 nan\n0 0 1 0\n", "2:"},
      {"", "1: 0 numbers"},
  };
  for (const Case& c : cases) {
    const std::string path = write_text("bad_rt.txt", c.text);
    const std::string e = error_of([&] { read_rigid_transform(path); });
    EXPECT_EQ(e.rfind(path + ":" + c.expected, 0), 0u) << c.text << "\n-> " << e;
  }
  EXPECT_THROW(read_rigid_transform(rotkit_data_test::scratch("no_such_transform.txt")), rotkit::InvalidInput);
}

TEST(RigidTransform, WrittenTransformsReadBack) {
  std::mt19937_64 rng(43);
  for (int k = 0; k < 40; ++k) {
    rotkit::data::RigidTransform x;
    // Random rotations, and the hard ones: identity, near identity, near and at pi.
    const double angle = k == 0 ? 0.0 : k == 1 ? 1e-9 : k == 2 ? rotkit_data_test::kPi : k == 3 ? rotkit_data_test::kPi - 1e-9 : 0.0;
    x.rotation = k < 4 ? Eigen::AngleAxisd(angle, Eigen::Vector3d(1, -2, 3).normalized()).toRotationMatrix()
                       : rotkit::uniform_rotation(rng).toRotationMatrix();
    // Translations with digits a fixed precision would lose, and -0.
    x.translation = Eigen::Vector3d(std::ldexp(1.0, k - 20) / 3.0, -0.1 * k, k == 5 ? -0.0 : 1e12 + 0.5);
    std::ostringstream out;
    write_rigid_transform(out, x, k % 2 ? "rotkit register: a comment\nover two lines" : "");
    const std::string text = out.str();
    // Four lines of four numbers after the optional comment, the last 0 0 0 1.
    EXPECT_NE(text.find("\n0 0 0 1\n"), std::string::npos) << text;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), k % 2 ? 5 : 4) << text;
    const rotkit::data::RigidTransform y = read_rigid_transform(write_text("written_rt.txt", text));
    EXPECT_EQ(y.translation, x.translation) << k;  // shortest round-trip digits: exact
    EXPECT_LT((y.rotation - x.rotation).cwiseAbs().maxCoeff(), 1e-15) << k;  // the reader's projection: a few ulps
    EXPECT_EQ(rotkit::data::to_matrix(y).row(3), Eigen::RowVector4d(0, 0, 0, 1));
  }
}

TEST(RigidTransform, WriterRefusesWhatTheReaderWouldAndWritesNothing) {
  rotkit::data::RigidTransform bad;
  bad.translation.x() = std::nan("");
  std::ostringstream out;
  EXPECT_NE(error_of([&] { write_rigid_transform(out, bad); }).find("not finite"), std::string::npos);
  bad = {};
  bad.rotation(2, 2) = -1.0;  // a reflection
  EXPECT_NE(error_of([&] { write_rigid_transform(out, bad); }).find("not a rotation"), std::string::npos);
  bad.rotation = 2.0 * Eigen::Matrix3d::Identity();
  EXPECT_THROW(write_rigid_transform(out, bad), rotkit::InvalidInput);
  EXPECT_TRUE(out.str().empty());
}

}  // namespace
