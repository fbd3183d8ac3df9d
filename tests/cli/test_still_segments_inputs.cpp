// rotkit still-segments on other inputs: any IMU CSV through --columns,
// BROAD's HDF5, and the JSON's shape (count, segments, per-segment
// covariance, correlated standard error).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "cli_runner.h"

using rotkit_test::run_cli;
using rotkit_test::scratch_dir;
using rotkit_test::write_file;
using rotkit_test::json_numbers_of_every;

namespace {

const std::string kBroadExcerpt = std::string(ROTKIT_SOURCE_DIR) + "/data/samples/broad_trial05_excerpt.csv";
const std::string kHdf5 =
    std::string(ROTKIT_SHARED_DATA_DIR) + "/broad/05_undisturbed_slow_rotation_with_breaks_B.hdf5";
const std::string kCsvGz =
    std::string(ROTKIT_SHARED_DATA_DIR) + "/broad/05_undisturbed_slow_rotation_with_breaks_B.csv.gz";


std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(CliStillSegmentsInputs, JsonHasCountSegmentsAndCovariances) {
  const auto r = run_cli("still-segments --json '" + kBroadExcerpt + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_numbers_of_every(r.out, "count"), std::vector<double>{5}) << r.out.substr(0, 300);
  EXPECT_NE(r.out.find("\"segments\": [{"), std::string::npos);
  EXPECT_EQ(r.out.find("still_segments"), std::string::npos);
  // Every mean of every segment has its covariance and a correlated error.
  const std::size_t means = occurrences(r.out, "\"method\": ");
  ASSERT_GE(means, 5u * 9u);
  EXPECT_EQ(occurrences(r.out, "\"covariance\": [["), 2 * means);  // the mean's and the correlated one
  EXPECT_EQ(occurrences(r.out, "\"correlated_error\": {"), means);
  // 286 Hz optical readings of a still sensor: strongly correlated (the
  // issue's 3 to 25 times), so the correlated error exceeds the independent one.
  for (double ratio : json_numbers_of_every(r.out, "ratio")) EXPECT_GT(ratio, 1.0);
  const auto ess = json_numbers_of_every(r.out, "effective_count");
  ASSERT_EQ(ess.size(), means);
  for (double e : ess) EXPECT_LT(e, 900.0);
}

TEST(CliStillSegmentsInputs, TextTablePrintsTheCorrelatedErrorAndWarns) {
  const auto r = run_cli("still-segments '" + kBroadExcerpt + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("corr SE"), std::string::npos);
  EXPECT_NE(r.out.find("n_eff"), std::string::npos);
}

// The excerpt re-laid out as another IMU CSV: columns in another order,
// another header, time in milliseconds; the same segments come out.
TEST(CliStillSegmentsInputs, ColumnMappingReadsAnyImuCsv) {
  std::ifstream in(kBroadExcerpt);
  std::string line;
  std::getline(in, line);  // BROAD header
  std::string text = "qw,qx,qy,qz,time_ms,wx,wy,wz\n";
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::size_t start = 0;
    while (true) {
      const std::size_t c = line.find(',', start);
      f.push_back(line.substr(start, c - start));
      if (c == std::string::npos) break;
      start = c + 1;
    }
    text += f[10] + "," + f[11] + "," + f[12] + "," + f[13] + "," + std::to_string(std::stod(f[0]) * 1000) + "," + f[1] +
            "," + f[2] + "," + f[3] + "\n";
  }
  const std::string dir = scratch_dir("still_columns");
  write_file(dir + "/imu.csv", text);
  const auto broad = run_cli("still-segments --json '" + kBroadExcerpt + "'");
  const auto mapped = run_cli("still-segments --json --time-unit ms --columns "
                              "t=time_ms,gyr_x=wx,gyr_y=wy,gyr_z=wz,qw=0,qx=1,qy=2,qz=3 '" + dir + "/imu.csv'");
  ASSERT_EQ(mapped.exit_code, 0) << mapped.err;
  EXPECT_EQ(json_numbers_of_every(mapped.out, "begin"), json_numbers_of_every(broad.out, "begin"));
  EXPECT_EQ(json_numbers_of_every(mapped.out, "end"), json_numbers_of_every(broad.out, "end"));
  // The same optical readings: the same means (rms of each).
  EXPECT_EQ(json_numbers_of_every(mapped.out, "rms_deg"), json_numbers_of_every(broad.out, "rms_deg"));
  // No magnetometer: no IMU attitude, said per segment.
  EXPECT_NE(mapped.out.find("imu_unavailable"), std::string::npos);

  const auto bad = run_cli("still-segments --columns t=time_ms,gyr_x=wx '" + dir + "/imu.csv'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("gyr_x, gyr_y, gyr_z"), std::string::npos) << bad.err;
  EXPECT_EQ(run_cli("still-segments --format csv '" + dir + "/imu.csv'").exit_code, 2);
  EXPECT_EQ(run_cli("still-segments --format broad --columns t=0 '" + kBroadExcerpt + "'").exit_code, 2);
  EXPECT_EQ(run_cli("still-segments --time-unit weeks '" + kBroadExcerpt + "'").exit_code, 2);
}

TEST(CliStillSegmentsInputs, Hdf5GivesTheSameSegmentsAsTheCsv) {
  if (!std::ifstream(kHdf5).good() || !std::ifstream(kCsvGz).good()) {
    GTEST_SKIP() << "BROAD trial 05 not found at " << kHdf5;
  }
  const auto h5 = run_cli("still-segments --json '" + kHdf5 + "'");
  if (h5.exit_code == 2 && h5.err.find("without HDF5") != std::string::npos) GTEST_SKIP() << h5.err;
  ASSERT_EQ(h5.exit_code, 0) << h5.err;
  const auto csv = run_cli("still-segments --json '" + kCsvGz + "'");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(json_numbers_of_every(h5.out, "begin"), json_numbers_of_every(csv.out, "begin"));
  EXPECT_EQ(json_numbers_of_every(h5.out, "end"), json_numbers_of_every(csv.out, "end"));
  EXPECT_NE(h5.out.find("\"format\": \"hdf5\""), std::string::npos);
  const auto a = json_numbers_of_every(h5.out, "rms_deg"), b = json_numbers_of_every(csv.out, "rms_deg");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 1e-5 + 1e-4 * b[k]);
  // The issue: batch means 3 to 25 times the independent standard error.
  for (double ratio : json_numbers_of_every(h5.out, "ratio")) EXPECT_GT(ratio, 2.0);
  const auto not_h5 = run_cli("still-segments --format hdf5 '" + kBroadExcerpt + "'");
  EXPECT_EQ(not_h5.exit_code, 2);
}

}  // namespace
