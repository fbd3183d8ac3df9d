// rotkit convert and rotkit interpolate on good and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "rotkit/core/core.h"

using rotkit_test::parse_csv;
using rotkit_test::run_cli;

namespace {

std::string quat_rows(const std::vector<Eigen::Quaterniond>& qs) {
  std::string s;
  char buf[128];
  for (const auto& q : qs) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g\n", q.w(), q.x(), q.y(), q.z());
    s += buf;
  }
  return s;
}

TEST(CliConvert, RoundTripThroughEveryRepresentation) {
  std::mt19937_64 rng(7);
  std::vector<Eigen::Quaterniond> qs;
  for (int i = 0; i < 50; ++i) qs.push_back(rotkit::uniform_rotation(rng));
  const std::string input = quat_rows(qs);
  for (const std::string rep : {"matrix", "rotvec", "axis-angle", "mrp", "euler:ZYX", "euler:xyz", "euler:ZXZ"}) {
    const auto there = run_cli("convert --from quat --to " + rep, input);
    ASSERT_EQ(there.exit_code, 0) << rep << ": " << there.err;
    const auto back = run_cli("convert --from " + rep + " --to quat", there.out);
    ASSERT_EQ(back.exit_code, 0) << rep << ": " << back.err;
    const auto rows = parse_csv(back.out);
    ASSERT_EQ(rows.size(), qs.size()) << rep;
    for (std::size_t i = 0; i < qs.size(); ++i) {
      const Eigen::Quaterniond q(rows[i][0], rows[i][1], rows[i][2], rows[i][3]);
      EXPECT_LT(rotkit::geodesic_distance(q, qs[i]), 1e-13) << rep << " row " << i;
      EXPECT_GE(q.w(), 0.0) << "output must be canonical";
    }
  }
}

TEST(CliConvert, OrderAndDegreesAreExplicit) {
  // 90 degrees about z: wxyz (c, 0, 0, s), xyzw (0, 0, s, c).
  const double c = std::sqrt(0.5);
  char in[128];
  std::snprintf(in, sizeof in, "0 0 %.17g %.17g\n", c, c);
  const auto r = run_cli("convert --from quat --order xyzw --to euler:ZYX --degrees", in);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = parse_csv(r.out);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NEAR(rows[0][0], 90.0, 1e-12);
  EXPECT_NEAR(rows[0][1], 0.0, 1e-12);
  EXPECT_NEAR(rows[0][2], 0.0, 1e-12);
}

TEST(CliConvert, CommentsHeaderAndSeparators) {
  const auto r = run_cli("convert --from quat --to rotvec", "# a comment\nw,x,y,z\n1, 0, 0, 0\n\n1\t0 0 0\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(parse_csv(r.out).size(), 2u);
}

TEST(CliConvert, BadRowsNameFileAndLine) {
  struct Case {
    std::string input, expect;
  } cases[] = {
      {"1 0 0 0\n0 0 0 0\n", "<stdin>:2: quaternion has zero norm"},
      {"1 0 0 0\nnan 0 0 1\n", "<stdin>:2:"},
      {"# c\n2 0 0 0\n", "<stdin>:2: quaternion has norm 2"},
      {"1 0 0\n", "<stdin>:1: quat needs 4 numbers, found 3"},
      {"1 0 0 x\n", "<stdin>:1: column 4 'x' is not a number"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli("convert --from quat --to matrix", c.input);
    EXPECT_EQ(r.exit_code, 2) << c.input;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << "stderr: " << r.err;
  }
  const auto refl = run_cli("convert --from matrix --to quat", "1 0 0 0 1 0 0 0 -1\n");
  EXPECT_EQ(refl.exit_code, 2);
  EXPECT_NE(refl.err.find("<stdin>:1: matrix has det -1 < 0"), std::string::npos) << refl.err;
  const auto skew = run_cli("convert --from matrix --to quat", "1 0.1 0 0 1 0 0 0 1\n");
  EXPECT_EQ(skew.exit_code, 2);
  EXPECT_NE(skew.err.find("not orthonormal"), std::string::npos) << skew.err;
}

TEST(CliConvert, NearUnitInputIsProjected) {
  const auto r = run_cli("convert --from quat --to quat", "1.0000004 0 0 0\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "1,0,0,0\n");
}

TEST(CliConvert, NoPartialOutputFileOnError) {
  const std::string dir = rotkit_test::scratch_dir("partial");
  const auto r = run_cli("convert --from quat --to rotvec -o '" + dir + "/out.csv'", "1 0 0 0\n0 0 0 0\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(std::ifstream(dir + "/out.csv").good()) << "a failed run must leave no output file";
  const auto ok = run_cli("convert --from quat --to rotvec -o '" + dir + "/out.csv'", "1 0 0 0\n");
  EXPECT_EQ(ok.exit_code, 0);
  EXPECT_EQ(rotkit_test::read_file(dir + "/out.csv"), "0,0,0\n");
}

TEST(CliConvert, UsageErrorsExitTwoAndHelpExitsZero) {
  EXPECT_EQ(run_cli("convert --to quat").exit_code, 2);
  EXPECT_EQ(run_cli("convert --from quat --to euler:XXY").exit_code, 2);
  EXPECT_EQ(run_cli("convert --from quat --to quat --bogus").exit_code, 2);
  EXPECT_EQ(run_cli("nosuchcommand").exit_code, 2);
  const auto h = run_cli("convert --help");
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.out.find("usage: rotkit convert"), std::string::npos);
  EXPECT_EQ(run_cli("interpolate --help").exit_code, 0);
  EXPECT_EQ(run_cli("--help").exit_code, 0);
}

TEST(CliInterpolate, SlerpHasConstantRateAndHitsKeyframes) {
  // Keyframes at t = 0, 1, 2: identity, 90 deg about z, 90 deg about z then 90 about x.
  const auto q1 = rotkit::quat_from_rotvec(Eigen::Vector3d(0, 0, M_PI / 2));
  const auto q2 = q1 * rotkit::quat_from_rotvec(Eigen::Vector3d(M_PI / 2, 0, 0));
  const auto r = run_cli("interpolate --method slerp --steps 9", quat_rows({Eigen::Quaterniond::Identity(), q1, q2}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = parse_csv(r.out);
  ASSERT_EQ(rows.size(), 9u);
  std::vector<Eigen::Quaterniond> out;
  for (const auto& row : rows) out.emplace_back(row[1], row[2], row[3], row[4]);
  EXPECT_DOUBLE_EQ(rows[0][0], 0.0);
  EXPECT_DOUBLE_EQ(rows[8][0], 2.0);
  EXPECT_LT(rotkit::geodesic_distance(out[4], q1), 1e-14);
  EXPECT_LT(rotkit::geodesic_distance(out[8], q2), 1e-14);
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(rotkit::geodesic_distance(out[i], out[i + 1]), M_PI / 8, 1e-13) << i;
  }
}

TEST(CliInterpolate, EveryMethodPassesThroughKeyframes) {
  std::mt19937_64 rng(3);
  std::vector<Eigen::Quaterniond> keys = {Eigen::Quaterniond::Identity()};
  for (int i = 0; i < 5; ++i) keys.push_back(rotkit::perturb_gaussian(keys.back(), 0.4, rng));
  for (const std::string m : {"slerp", "nlerp", "squad", "spline"}) {
    const auto r = run_cli("interpolate --method " + m + " --steps 11", quat_rows(keys));
    ASSERT_EQ(r.exit_code, 0) << m << r.err;
    const auto rows = parse_csv(r.out);
    ASSERT_EQ(rows.size(), 11u);
    for (int k = 0; k < 6; ++k) {
      const auto& row = rows[2 * k];
      EXPECT_NEAR(row[0], k, 1e-12);
      EXPECT_LT(rotkit::geodesic_distance(Eigen::Quaterniond(row[1], row[2], row[3], row[4]), keys[k]), 1e-12)
          << m << " keyframe " << k;
    }
  }
}

TEST(CliInterpolate, BadKeyframes) {
  auto r = run_cli("interpolate --method slerp --steps 3", "0 1 0 0 0\n0 1 0 0 0\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("<stdin>:2: keyframe times must increase"), std::string::npos) << r.err;
  r = run_cli("interpolate --method slerp --steps 3", "");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no keyframes"), std::string::npos) << r.err;
  EXPECT_EQ(run_cli("interpolate --method cubic --steps 3", "1 0 0 0\n").exit_code, 2);
  EXPECT_EQ(run_cli("interpolate --method slerp --steps 0", "1 0 0 0\n").exit_code, 2);
}

}  // namespace

namespace {

// The names after `prefix` up to the next space ("a|b|c" -> {a, b, c}) in `text`.
std::vector<std::string> names_after(const std::string& text, const std::string& prefix) {
  const std::size_t at = text.find(prefix);
  if (at == std::string::npos) return {};
  const std::size_t begin = at + prefix.size();
  const std::string list = text.substr(begin, text.find_first_of(" \n", begin) - begin);
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t bar = std::min(list.find('|', start), list.size());
    out.push_back(list.substr(start, bar - start));
    start = bar + 1;
  }
  return out;
}

}  // namespace

TEST(CliConvert, FormatHelpAndFormatErrorsNameTheSameFormats) {
  // --format and --to-format come from the format registry: the help's lists,
  // the formats the help describes and the names an unknown format's error
  // offers are one set, and every listed name is accepted.
  const auto help = run_cli("convert --help");
  ASSERT_EQ(help.exit_code, 0);
  const auto readers = names_after(help.out, "input format: ");
  const auto writers = names_after(help.out, "output format: ");
  ASSERT_GE(readers.size(), 2u) << help.out;
  ASSERT_FALSE(writers.empty());
  auto joined = [](const std::vector<std::string>& names) {
    std::string out;
    for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
    return out;
  };
  const auto bad_in = run_cli("convert --format bag --to-format csv --to quat -", "");
  EXPECT_EQ(bad_in.exit_code, 2);
  EXPECT_NE(bad_in.err.find("--format: unknown format 'bag' (expected " + joined(readers) + ")"), std::string::npos)
      << bad_in.err;
  const auto bad_out = run_cli("convert --format csv --from quat --to-format bag -", "");
  EXPECT_EQ(bad_out.exit_code, 2);
  EXPECT_NE(bad_out.err.find("(expected " + joined(writers) + ")"), std::string::npos) << bad_out.err;
  for (const auto& name : readers) {
    SCOPED_TRACE(name);
    // Described in the help (csv in its own paragraph), and accepted.
    EXPECT_TRUE(name == "csv" || help.out.find("\n  " + name + " ") != std::string::npos) << help.out;
    const auto r = run_cli("convert --format " + name + (name == "csv" ? " --from quat" : "") +
                               " --to-format csv --to quat -",
                           "");
    EXPECT_EQ(r.err.find("unknown format"), std::string::npos) << r.err;
    const bool writes = std::find(writers.begin(), writers.end(), name) != writers.end();
    const auto w = run_cli("convert --format csv --from quat --to-format " + name + (name == "csv" ? " --to quat" : "") +
                               " -",
                           "");
    EXPECT_EQ(w.exit_code, writes ? 0 : 2) << w.err;
    if (!writes) {
      EXPECT_NE(w.err.find("'" + name + "' has no rotation writer"), std::string::npos) << w.err;
    }
  }
  // interpolate and average offer the same readers.
  EXPECT_EQ(names_after(run_cli("interpolate --help").out, "keyframe file format: "), readers);
  EXPECT_EQ(names_after(run_cli("average --help").out, "input format: "), readers);
}
