// Any IMU CSV through a column mapping, and BROAD's HDF5 files: the same
// samples as BROAD's own CSV reader gives (an independent path: the CSV's
// header check against a mapping; the HDF5 datasets against the CSV text).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/data/broad.h"

namespace {

using rotkit::InvalidInput;
using rotkit::ParseError;
using rotkit::data::BroadReader;
using rotkit::data::BroadSample;
using rotkit_data_test::write_text;

const std::string kBroad = std::string(ROTKIT_SHARED_DATA_DIR) + "/broad/";

TEST(ImuColumns, ParsesIndicesAndHeaderNames) {
  const std::vector<std::string> header = {"time", "wx", "wy", "wz", "q_w", "q_x", "q_y", "q_z"};
  const auto c = rotkit::data::parse_imu_columns("t=time,gyr_x=1,gyr_y=wy,gyr_z=3,qw=q_w,qx=5,qy=6,qz=q_z", header);
  EXPECT_EQ(c.t, 0);
  EXPECT_EQ(c.gyr[1], 2);
  EXPECT_EQ(c.q[0], 4);
  EXPECT_EQ(c.q[3], 7);
  EXPECT_EQ(c.acc[0], -1);
  EXPECT_EQ(c.width(), 8);
  // BROAD's own names are accepted as field names.
  EXPECT_EQ(rotkit::data::parse_imu_columns("t_s=0,gyr_x=1,gyr_y=2,gyr_z=3,opt_qw=9,opt_qx=10,opt_qy=11,opt_qz=12", {})
                .q[0],
            9);
}

TEST(ImuColumns, BadMappingsNameTheProblem) {
  auto message = [](const std::string& spec) -> std::string {
    try {
      rotkit::data::parse_imu_columns(spec, {"a", "b"});
    } catch (const InvalidInput& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_NE(message("gyr_x=1,gyr_y=2,gyr_z=3").find("needs t"), std::string::npos);
  EXPECT_NE(message("t=0,gyr_x=1,gyr_y=2").find("gyr_x, gyr_y, gyr_z"), std::string::npos);
  EXPECT_NE(message("t=0,gyr_x=1,gyr_y=2,gyr_z=3,qw=4").find("all its columns"), std::string::npos);
  EXPECT_NE(message("t=0,gyr_x=1,gyr_y=2,gyr_z=3,gyro=4").find("unknown field"), std::string::npos);
  EXPECT_NE(message("t=0,t=1,gyr_x=1,gyr_y=2,gyr_z=3").find("twice"), std::string::npos);
  EXPECT_NE(message("t=0,gyr_x=0,gyr_y=2,gyr_z=3").find("both name column 0"), std::string::npos);
  EXPECT_NE(message("t=zz,gyr_x=1,gyr_y=2,gyr_z=3").find("no column of that name"), std::string::npos);
  EXPECT_NE(message("t0,gyr_x=1").find("FIELD=COLUMN"), std::string::npos);
  EXPECT_NE(message("").find("empty"), std::string::npos);
}

// The BROAD excerpt through a mapping of BROAD's names equals BROAD's reader.
TEST(ImuColumns, MappingOfBroadsColumnsReadsTheSameSamples) {
  const auto broad = rotkit::data::read_broad(rotkit_data_test::kBroadSample);
  BroadReader::Options o;
  o.columns =
      "t=t_s,gyr_x=gyr_x,gyr_y=gyr_y,gyr_z=gyr_z,acc_x=acc_x,acc_y=acc_y,acc_z=acc_z,mag_x=7,mag_y=8,mag_z=9,"
      "qw=opt_qw,qx=opt_qx,qy=opt_qy,qz=opt_qz,px=14,py=15,pz=16,movement=17";
  const auto mapped = rotkit::data::read_broad(rotkit_data_test::kBroadSample, o);
  ASSERT_EQ(mapped.size(), broad.size());
  ASSERT_GT(broad.size(), 1000u);
  for (std::size_t i = 0; i < broad.size(); ++i) {
    ASSERT_EQ(mapped[i].time_s, broad[i].time_s) << i;
    ASSERT_EQ(mapped[i].gyr, broad[i].gyr) << i;
    ASSERT_EQ(mapped[i].acc, broad[i].acc) << i;
    ASSERT_EQ(mapped[i].has_optical, broad[i].has_optical) << i;
    if (broad[i].has_optical) {
      ASSERT_EQ(mapped[i].optical.coeffs(), broad[i].optical.coeffs()) << i;
    }
    ASSERT_EQ(mapped[i].movement, broad[i].movement) << i;
  }
  const auto a = rotkit::data::detect_still_segments(broad);
  const auto b = rotkit::data::detect_still_segments(mapped);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].begin, b[k].begin);
}

TEST(ImuColumns, AHeaderlessCsvInNanosecondsWithoutQuaternion) {
  // EuRoC's imu0/data.csv layout: t[ns], w (3), a (3); a '#' header comment.
  std::string text = "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";
  for (int i = 0; i < 50; ++i) {
    const double w = i < 30 ? 0.001 : 0.5;
    text += std::to_string(1403636579758555392LL + 5000000LL * i) + "," + std::to_string(w) + ",0,0,0,0,9.81\n";
  }
  BroadReader::Options o;
  o.columns = "t=0,gyr_x=1,gyr_y=2,gyr_z=3,acc_x=4,acc_y=5,acc_z=6";
  o.time_scale = 1e-9;
  const auto s = rotkit::data::read_broad(write_text("euroc_imu.csv", text), o);
  ASSERT_EQ(s.size(), 50u);
  EXPECT_NEAR(s[1].time_s - s[0].time_s, 0.005, 1e-6);
  EXPECT_FALSE(s[0].has_optical);
  EXPECT_TRUE(s[0].has_acc);
  EXPECT_FALSE(s[0].has_mag);
  rotkit::data::StillSegmentOptions seg;
  seg.min_duration_s = 0.1;
  const auto segments = rotkit::data::detect_still_segments(s, seg);
  ASSERT_EQ(segments.size(), 1u);
  EXPECT_EQ(segments[0].begin, 0u);
  EXPECT_EQ(segments[0].end, 30u);
}

TEST(ImuColumns, BadRowsAreRefusedWithTheirLine) {
  BroadReader::Options o;
  o.columns = "t=0,gyr_x=1,gyr_y=2,gyr_z=3,qw=4,qx=5,qy=6,qz=7";
  const std::string short_row = write_text("imu_short.csv", "0,0,0,0,1,0,0,0\n0.1,0,0\n");
  try {
    rotkit::data::read_broad(short_row, o);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(short_row + ":2:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(rotkit::data::read_broad(write_text("imu_nan_gyr.csv", "0,nan,0,0,1,0,0,0\n"), o), ParseError);
  EXPECT_THROW(rotkit::data::read_broad(write_text("imu_part_q.csv", "0,0,0,0,nan,0,0,0\n"), o), ParseError);
  EXPECT_THROW(rotkit::data::read_broad(write_text("imu_bad_q.csv", "0,0,0,0,2,0,0,0\n"), o), ParseError);
  // All four NaN: a row without a reference orientation.
  const auto s = rotkit::data::read_broad(write_text("imu_no_q.csv", "0,0,0,0,nan,nan,nan,nan\n"), o);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_FALSE(s[0].has_optical);
  o.lenient = true;
  EXPECT_EQ(rotkit::data::read_broad(write_text("imu_lenient.csv", "0,0,0,0,1,0,0,0\n0.1,nan,0,0,1,0,0,0\n"), o).size(),
            1u);
}

bool file_exists(const std::string& path) { return std::ifstream(path).good(); }

// BROAD's HDF5 against its CSV: the same samples, to the CSV's 9 significant digits.
TEST(BroadHdf5, MatchesTheCsvOfTheSameTrial) {
  if (!rotkit::data::have_hdf5()) GTEST_SKIP() << "built without HDF5 (install libhdf5-dev)";
  const std::string h5 = kBroad + "05_undisturbed_slow_rotation_with_breaks_B.hdf5";
  const std::string csv = kBroad + "05_undisturbed_slow_rotation_with_breaks_B.csv.gz";
  if (!file_exists(h5) || !file_exists(csv)) GTEST_SKIP() << "BROAD trial 05 not found under " << kBroad;
  const auto a = rotkit::data::read_broad_hdf5(h5);
  const auto b = rotkit::data::read_broad(csv);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); i += 7) {
    ASSERT_NEAR(a[i].time_s, b[i].time_s, 1e-4) << i;
    ASSERT_LT((a[i].gyr - b[i].gyr).norm(), 1e-7 * (1 + b[i].gyr.norm())) << i;
    ASSERT_LT((a[i].acc - b[i].acc).norm(), 1e-7 * (1 + b[i].acc.norm())) << i;
    ASSERT_LT((a[i].mag - b[i].mag).norm(), 1e-6 * (1 + b[i].mag.norm())) << i;
    ASSERT_EQ(a[i].has_optical, b[i].has_optical) << i;
    if (a[i].has_optical) {
      ASSERT_LT(rotkit_data_test::angle_between(a[i].optical, b[i].optical), 1e-7) << i;
    }
    ASSERT_EQ(a[i].movement, b[i].movement) << i;
  }
  const auto sa = rotkit::data::detect_still_segments(a);
  const auto sb = rotkit::data::detect_still_segments(b);
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t k = 0; k < sa.size(); ++k) {
    EXPECT_EQ(sa[k].begin, sb[k].begin);
    EXPECT_EQ(sa[k].end, sb[k].end);
  }
}

// A truncated copy (a download cut short): a clear error, never a crash.
TEST(BroadHdf5, TruncatedFileIsAClearError) {
  if (!rotkit::data::have_hdf5()) GTEST_SKIP() << "built without HDF5 (install libhdf5-dev)";
  const std::string h5 = kBroad + "02_undisturbed_slow_rotation_B.hdf5";
  if (!file_exists(h5)) GTEST_SKIP() << "BROAD trial 02 not found under " << kBroad;
  std::ifstream in(h5, std::ios::binary);
  for (std::size_t size : {std::size_t(3000), std::size_t(2000000)}) {
    std::string bytes(size, '\0');
    in.seekg(0);
    in.read(&bytes[0], static_cast<std::streamsize>(size));
    const std::string cut = write_text("truncated_" + std::to_string(size) + ".hdf5", bytes);
    EXPECT_THROW(rotkit::data::read_broad_hdf5(cut), InvalidInput) << size;
  }
}

TEST(BroadHdf5, NotHdf5IsAClearError) {
  if (!rotkit::data::have_hdf5()) {
    EXPECT_THROW(rotkit::data::read_broad_hdf5(rotkit_data_test::kBroadSample), InvalidInput);
    return;
  }
  try {
    rotkit::data::read_broad_hdf5(rotkit_data_test::kBroadSample);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("not an HDF5 file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(rotkit::data::read_broad_hdf5("/nonexistent.hdf5"), InvalidInput);
  EXPECT_TRUE(rotkit::data::is_hdf5_path("a/b.HDF5"));
  EXPECT_TRUE(rotkit::data::is_hdf5_path("x.h5"));
  EXPECT_FALSE(rotkit::data::is_hdf5_path("x.csv"));
}

}  // namespace
