// rotkit still-segments, the README's main job, on the bundled BROAD excerpt
// and (when present) on the whole trial in ../shared/data.
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>
#include <string>

#include "cli_runner.h"

using rotkit_test::run_cli;
using rotkit_test::json_numbers_of_every;

namespace {

const std::string kSample = std::string(ROTKIT_SOURCE_DIR) + "/data/samples/broad_trial05_excerpt.csv";
const std::string kFullTrial =
    std::string(ROTKIT_SHARED_DATA_DIR) + "/broad/05_undisturbed_slow_rotation_with_breaks_B.csv.gz";


TEST(CliStillSegments, BundledExcerptFindsTheFiveSegments) {
  const auto r = run_cli("still-segments --json '" + kSample + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // data/samples/README.md: five 900-sample still pieces (the leading 100
  // rows are too short to count), each followed by 200 rows of motion.
  const auto begins = json_numbers_of_every(r.out, "begin");
  const auto ends = json_numbers_of_every(r.out, "end");
  ASSERT_EQ(begins.size(), 5u) << r.out;
  const double expected_begin[5] = {100, 1200, 2300, 3400, 4500};
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(begins[k], expected_begin[k], 2) << "segment " << k;
    EXPECT_GT(ends[k] - begins[k], 850) << "segment " << k;
  }
  // Every mean of the registry but the Ceres cross-checks per segment (at
  // least the nine of before: chordal ... tls). The L2 means, the median and
  // the robust means differ on skewed real data, but by much less than the
  // spread of the readings.
  const auto rms = json_numbers_of_every(r.out, "rms_deg");
  const auto spread = json_numbers_of_every(r.out, "method_spread_deg");
  ASSERT_EQ(rms.size() % 5, 0u);
  const std::size_t means = rms.size() / 5;
  ASSERT_GE(means, 9u);
  ASSERT_EQ(spread.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_GT(rms[means * k], 0.005) << "real readings are never identical";
    EXPECT_LT(rms[means * k], 0.5);
    EXPECT_LT(spread[k], 0.5 * rms[means * k]) << "segment " << k;
  }
  // The accelerometer + magnetometer attitude: within a degree of the optical
  // mean (the IMU and the marker frame are aligned to a fraction of a degree).
  const auto imu = json_numbers_of_every(r.out, "imu_error_deg");
  ASSERT_EQ(imu.size(), 5u);
  for (double e : imu) EXPECT_LT(e, 1.0);
  for (double p : json_numbers_of_every(r.out, "imu_predicted_deg")) EXPECT_GT(p, 0.0);
}

TEST(CliStillSegments, TableSaysHowTheFieldWasCalibrated) {
  const auto r = run_cli("still-segments '" + kSample + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("calibrated on segment 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("geman-mcclure"), std::string::npos);
  const auto r2 = run_cli("still-segments --calibration-segment 2 '" + kSample + "'");
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_NE(r2.out.find("calibrated on segment 2"), std::string::npos);
}

TEST(CliStillSegments, WholeTrialMatchesTheDatasetSegments) {
  if (!std::ifstream(kFullTrial).good()) GTEST_SKIP() << "BROAD trial 05 not found at " << kFullTrial;
  const auto r = run_cli("still-segments --json '" + kFullTrial + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // ../shared/data/SOURCES.md lists the still segments of trial 05.
  const double expected[5][2] = {{0, 10068}, {19461, 21655}, {28884, 35613}, {42016, 44908}, {51053, 59212}};
  const auto begins = json_numbers_of_every(r.out, "begin");
  const auto ends = json_numbers_of_every(r.out, "end");
  ASSERT_EQ(begins.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(begins[k], expected[k][0]);
    EXPECT_EQ(ends[k], expected[k][1]);
  }
  for (double e : json_numbers_of_every(r.out, "imu_error_deg")) EXPECT_LT(e, 1.0);
}

TEST(CliStillSegments, BadInput) {
  auto r = run_cli("still-segments /nonexistent/file.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent/file.csv"), std::string::npos) << r.err;
  EXPECT_EQ(run_cli("still-segments --format tum '" + kSample + "'").exit_code, 2);
  EXPECT_EQ(run_cli("still-segments --calibration-segment 9 '" + kSample + "'").exit_code, 2);
  EXPECT_EQ(run_cli("still-segments").exit_code, 2);
  // A file with the header but rows that are not numbers.
  r = run_cli("still-segments -", "t_s,gyr_x\n1,2\n");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("<stdin>:"), std::string::npos) << r.err;
  EXPECT_EQ(run_cli("still-segments --help").exit_code, 0);
}

}  // namespace
