// Timestamps through the command line: convert --times-file / --to-times-file
// (KITTI's times.txt), TUM -> COLMAP -> TUM, interpolate --at, average --rows
// and --time, and average's correlated standard error.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

using rotkit_test::parse_csv;
using rotkit_test::read_file;
using rotkit_test::run_cli;
using rotkit_test::scratch_dir;
using rotkit_test::write_file;
using rotkit_test::quoted;
using rotkit_test::json_number;

namespace {



const char* kTum =
    "# timestamp tx ty tz qx qy qz qw\n"
    "1305031098.6758 0.1 0.2 0.3 0 0 0 1\n"
    "1305031098.7158 0.2 0.2 0.3 0 0 0.0998334166 0.995004165\n"
    "1305031098.7558 0.3 0.2 0.3 0 0 0.198669331 0.980066578\n";

std::vector<double> tum_times(const std::string& text) {
  std::vector<double> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    out.push_back(std::stod(line.substr(0, line.find(' '))));
  }
  return out;
}

TEST(CliTimestamps, TumToKittiWithTimesFileAndBack) {
  const std::string dir = scratch_dir("ts_kitti");
  write_file(dir + "/in.tum", kTum);
  auto r = run_cli("convert --format tum --to-format kitti --to-times-file " + quoted(dir + "/times.txt") + " -o " +
                   quoted(dir + "/poses.txt") + " " + quoted(dir + "/in.tum"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(read_file(dir + "/times.txt"), "1305031098.6758\n1305031098.7158\n1305031098.7558\n");
  r = run_cli("convert --format kitti --to-format tum --times-file " + quoted(dir + "/times.txt") + " " +
              quoted(dir + "/poses.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto t = tum_times(r.out);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[0], 1305031098.6758);
  EXPECT_EQ(t[2], 1305031098.7558);
  // Without the times file, a warning says the times are lost.
  r = run_cli("convert --format tum --to-format kitti " + quoted(dir + "/in.tum"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("no time column"), std::string::npos) << r.err;
}

TEST(CliTimestamps, TimesFileOfTheWrongLengthExits2WithoutOutput) {
  const std::string dir = scratch_dir("ts_kitti_bad");
  write_file(dir + "/poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1 0 1 0 0 0 0 1 0\n");
  write_file(dir + "/times.txt", "0.0\n");
  const auto r = run_cli("convert --format kitti --to-format tum --times-file " + quoted(dir + "/times.txt") +
                         " -o " + quoted(dir + "/out.tum") + " " + quoted(dir + "/poses.txt"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("poses.txt:2:"), std::string::npos) << r.err;
  EXPECT_FALSE(std::ifstream(dir + "/out.tum").good());
  const auto missing = run_cli("convert --format kitti --to-format tum --times-file " + quoted(dir + "/nope.txt") +
                               " " + quoted(dir + "/poses.txt"));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("nope.txt"), std::string::npos) << missing.err;
}

TEST(CliTimestamps, TumToColmapAndBackKeepsT) {
  const std::string dir = scratch_dir("ts_colmap");
  write_file(dir + "/in.tum", kTum);
  auto r = run_cli("convert --format tum --to-format colmap -o " + quoted(dir + "/images.txt") + " " +
                   quoted(dir + "/in.tum"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  r = run_cli("convert --format colmap --to-format tum " + quoted(dir + "/images.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto t = tum_times(r.out);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[0], 1305031098.6758);
  EXPECT_EQ(t[1], 1305031098.7158);
  EXPECT_EQ(t[2], 1305031098.7558);
}

// Keyframes: a rotation about z at 1 rad/s, so slerp at t is exactly angle t.
const char* kKeys = "0,1,0,0,0\n1,0.87758256189037276,0,0,0.47942553860420301\n2,0.54030230586813977,0,0,0.8414709848078965\n";

TEST(CliTimestamps, InterpolateAtGivenTimes) {
  auto r = run_cli("interpolate --method slerp --at 0.25,1.5,0,2", kKeys);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = parse_csv(r.out);
  ASSERT_EQ(rows.size(), 4u);
  const double at[4] = {0.25, 1.5, 0, 2};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(rows[k][0], at[k]);
    EXPECT_NEAR(rows[k][1], std::cos(at[k] / 2), 1e-12) << k;
    EXPECT_NEAR(rows[k][4], std::sin(at[k] / 2), 1e-12) << k;
  }
  // From a file (a TUM-like first column works).
  const std::string dir = scratch_dir("ts_at");
  write_file(dir + "/times.txt", "# t\n0.5 whatever\n1.75\n");
  write_file(dir + "/times.txt", "# t\n0.5\n1.75\n");
  r = run_cli("interpolate --method slerp --at " + quoted(dir + "/times.txt"), kKeys);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto file_rows = parse_csv(r.out);
  ASSERT_EQ(file_rows.size(), 2u);
  EXPECT_EQ(file_rows[1][0], 1.75);
  EXPECT_NEAR(file_rows[1][4], std::sin(1.75 / 2), 1e-12);
}

TEST(CliTimestamps, InterpolateAtOutsideTheRangeIsAClearError) {
  auto r = run_cli("interpolate --method slerp --at 0.5,2.5", kKeys);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--at time 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("outside the keyframe range [0, 2]"), std::string::npos) << r.err;
  const std::string dir = scratch_dir("ts_at_bad");
  write_file(dir + "/times.txt", "0.5\n-1\n");
  r = run_cli("interpolate --method slerp --at " + quoted(dir + "/times.txt"), kKeys);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("times.txt:2"), std::string::npos) << r.err;
  EXPECT_EQ(run_cli("interpolate --method slerp --at 1 --steps 3", kKeys).exit_code, 2);
  EXPECT_EQ(run_cli("interpolate --method slerp", kKeys).exit_code, 2);
  EXPECT_EQ(run_cli("interpolate --method slerp --at 1,nan", kKeys).exit_code, 2);
}

// Rows 0..9 near identity, rows 10..19 near 90 deg about z: a row or time
// range selects one cluster.
std::string two_clusters_csv(bool with_time) {
  std::string text;
  for (int i = 0; i < 20; ++i) {
    const double angle = (i < 10 ? 0.0 : M_PI / 2) + 0.001 * (i % 3);
    char line[160];
    if (with_time) {
      std::snprintf(line, sizeof line, "%.3f %.17g 0 0 0 0 %.17g %.17g\n", 100.0 + 0.5 * i, 0.0, std::sin(angle / 2),
                    std::cos(angle / 2));
    } else {
      std::snprintf(line, sizeof line, "%.17g,0,0,%.17g\n", std::cos(angle / 2), std::sin(angle / 2));
    }
    text += line;
  }
  return text;
}

double yaw_deg_of(const std::string& json) {
  const std::regex re("\"quaternion\": \\[([^,]+), [^,]+, [^,]+, ([^\\]]+)\\]");
  std::smatch m;
  if (!std::regex_search(json, m, re)) return NAN;
  return 2 * std::atan2(std::stod(m[2]), std::stod(m[1])) * 180 / M_PI;
}

TEST(CliTimestamps, AverageRowsAndTimeSelect) {
  auto r = run_cli("average --method chordal --rows 10:", two_clusters_csv(false));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_number(r.out, "count"), 10);
  EXPECT_NEAR(yaw_deg_of(r.out), 90.0, 0.2) << r.out;
  EXPECT_EQ(json_number(r.out, "first_row"), 10);
  EXPECT_EQ(json_number(r.out, "end_row"), 20);
  r = run_cli("average --method karcher --rows 2:5", two_clusters_csv(false));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_number(r.out, "count"), 3);
  EXPECT_NEAR(yaw_deg_of(r.out), 0.0, 0.2);
  // Time: half-open [T0, T1): t = 100 + 0.5 i, so [105, 107) is rows 10..13.
  r = run_cli("average --format tum --method karcher --time 105:107", two_clusters_csv(true));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_number(r.out, "count"), 4);
  EXPECT_EQ(json_number(r.out, "t_first"), 105);
  EXPECT_EQ(json_number(r.out, "t_last"), 106.5);
  EXPECT_NEAR(yaw_deg_of(r.out), 90.0, 0.2);
  // Errors: nothing selected, a bad range, times the format does not have.
  EXPECT_EQ(run_cli("average --rows 30:40", two_clusters_csv(false)).exit_code, 2);
  EXPECT_EQ(run_cli("average --rows 5:5", two_clusters_csv(false)).exit_code, 2);
  EXPECT_EQ(run_cli("average --rows a:b", two_clusters_csv(false)).exit_code, 2);
  EXPECT_EQ(run_cli("average --time 1", two_clusters_csv(false)).exit_code, 2);
  const auto no_time = run_cli("average --time 0:1", two_clusters_csv(false));
  EXPECT_EQ(no_time.exit_code, 2);
  EXPECT_NE(no_time.err.find("no time"), std::string::npos) << no_time.err;
}

// AR(1) readings about z (phi 0.95): the correlated error is reported, far
// above the independent one, with a warning; white readings get none.
std::string ar1_csv(double phi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 0.002);
  std::string text;
  double x = 0;
  for (int i = 0; i < 3000; ++i) {
    x = phi * x + normal(rng);
    char line[128];
    std::snprintf(line, sizeof line, "%.17g,0,0,%.17g\n", std::cos(x / 2), std::sin(x / 2));
    text += line;
  }
  return text;
}

TEST(CliTimestamps, AverageReportsTheCorrelatedStandardError) {
  for (const char* method : {"karcher", "chordal"}) {  // held and streamed
    auto r = run_cli(std::string("average --method ") + method, ar1_csv(0.95, 4));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("\"correlated_error\": {"), std::string::npos) << r.out;
    EXPECT_GT(json_number(r.out, "ratio"), 3.0) << r.out;
    EXPECT_NE(r.err.find("correlated"), std::string::npos) << r.err;
    r = run_cli(std::string("average --method ") + method, ar1_csv(0.0, 5));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_LT(json_number(r.out, "ratio"), 1.5) << r.out;
    EXPECT_EQ(r.err.find("correlated"), std::string::npos) << r.err;
  }
}

}  // namespace
