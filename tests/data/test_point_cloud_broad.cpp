// Point clouds (PCD, PLY, XYZ) and the BROAD reader and still-segment detector.
#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "data_test_util.h"
#include "rotkit/core/core.h"
#include "rotkit/data/broad.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/rotation_reader.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;
using rotkit_data_test::shared_data;

TEST(DataPointClouds, RoundTripEveryFormat) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-3, 3);
  Eigen::Matrix3Xd points(3, 57);
  for (Eigen::Index k = 0; k < points.cols(); ++k) points.col(k) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  // Every format of the registry that writes point clouds, read back by the
  // format its file name's extension names.
  const auto writers = file_formats(FormatUse::write_point_clouds);
  EXPECT_EQ(writers.size(), 3u);
  for (const FileFormat& f : writers) {
    std::ostringstream text;
    write_point_cloud(text, points, f);
    const std::string ext = split_whitespace(f.extensions).at(0);
    const std::string path = rotkit_data_test::write_text("cloud" + ext, text.str());
    EXPECT_EQ(point_cloud_format_of(path), f);
    const Eigen::Matrix3Xd back = read_point_cloud(path);
    ASSERT_EQ(back.cols(), points.cols()) << ext;
    EXPECT_EQ(back, points) << ext;
  }
}

TEST(DataPointClouds, PlyFacesAndExtraPropertiesArePassedOver) {
  const std::string ply =
      "ply\nformat ascii 1.0\ncomment test\nelement vertex 3\nproperty float nx\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "9 1 2 3\n9 4 5 6\n9 7 8 9\n3 0 1 2\n";
  const Eigen::Matrix3Xd p = read_point_cloud(rotkit_data_test::write_text("faces.ply", ply));
  ASSERT_EQ(p.cols(), 3);
  EXPECT_EQ(p.col(2), Eigen::Vector3d(7, 8, 9));
}

TEST(DataPointClouds, PcdNanPointsAreSkippedAndCounted) {
  const std::string pcd =
      "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1 2 3 0\nnan nan nan 0\n4 5 6 0\n";
  auto reader = PointCloudReader::open(rotkit_data_test::write_text("nan.pcd", pcd), "pcd");
  Eigen::Vector3d p;
  int n = 0;
  while (reader->next(p)) ++n;
  EXPECT_EQ(n, 2);
  EXPECT_EQ(reader->skipped(), 1u);
}

TEST(DataPointClouds, StanfordBunnyScansReadWithTheirCounts) {
  const std::string dir = shared_data("point-clouds/");
  ROTKIT_REQUIRE_FILE(dir + "bun0.pcd");
  EXPECT_EQ(read_point_cloud(dir + "bun0.pcd").cols(), 397);
  EXPECT_EQ(read_point_cloud(dir + "bun4.pcd").cols(), 361);
  const Eigen::Matrix3Xd bunny = read_point_cloud(dir + "bunny.pcd");
  ASSERT_EQ(bunny.cols(), 397);
  EXPECT_EQ(bunny.col(0), Eigen::Vector3d(0.0054216, 0.11349, 0.040749));
}

namespace {
const std::string kTrial05 = shared_data("broad/05_undisturbed_slow_rotation_with_breaks_B.csv.gz");
}  // namespace

TEST(DataBroad, FullTrial05RowsNanOpticalAndStillSegments) {
  ROTKIT_REQUIRE_FILE(kTrial05);
  if (!gzip_supported()) GTEST_SKIP() << "built without zlib: the .gz file cannot be read";
  auto reader = BroadReader::open(kTrial05);
  StillSegmentDetector detector;
  BroadSample s;
  std::size_t rows = 0, optical = 0;
  while (reader->next(s)) {
    ++rows;
    optical += s.has_optical ? 1 : 0;
    detector.add(s.index, s.time_s, s.gyr);
  }
  EXPECT_EQ(rows, 59212u);
  EXPECT_EQ(optical, 59212u - 2009u);  // NaN: [0,1159), [1183,1190), [58369,59212)
  const auto segments = detector.finish();
  const std::vector<std::pair<std::size_t, std::size_t>> expected = {
      {0, 10068}, {19461, 21655}, {28884, 35613}, {42016, 44908}, {51053, 59212}};  // SOURCES.md
  ASSERT_EQ(segments.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(segments[k].begin, expected[k].first);
    EXPECT_EQ(segments[k].end, expected[k].second);
  }
  // The rotation reader delivers exactly the rows with optical data.
  auto rotations = open_rotation_reader(kTrial05, "broad", {});
  RotationSample r;
  std::size_t n = 0;
  while (rotations->next(r)) ++n;
  EXPECT_EQ(n, optical);
  EXPECT_EQ(rotations->skipped_rows(), 2009u);
}

// The optical quaternion is wxyz, sensor -> world with z up: at rest the
// accelerometer's specific force (+g up, in the sensor frame) maps to +z,
// and the magnetic field maps to one world vector in every still segment.
TEST(DataBroad, BundledExcerptConventionsAndSegments) {
  ROTKIT_REQUIRE_FILE(rotkit_data_test::kBroadSample);
  const auto samples = read_broad(rotkit_data_test::kBroadSample);
  ASSERT_EQ(samples.size(), 5500u);
  const auto segments = detect_still_segments(samples);
  ASSERT_EQ(segments.size(), 5u);
  std::vector<Eigen::Vector3d> fields;
  for (const auto& seg : segments) {
    EXPECT_GE(seg.size(), 900u);
    Eigen::Vector3d field = Eigen::Vector3d::Zero(), up_mean = Eigen::Vector3d::Zero();
    int n = 0;
    for (std::size_t k = seg.begin; k < seg.end; ++k) {
      const BroadSample& s = samples[k];
      if (!s.has_optical) continue;
      const Eigen::Vector3d up = s.optical * s.acc;
      EXPECT_LT(std::acos(up.normalized().z()), 5.0 * 3.14159265358979 / 180) << "sample " << k;
      up_mean += up;
      field += s.optical * s.mag;
      ++n;
    }
    ASSERT_GT(n, 0);
    // The accelerometer noise averages out: gravity within 1 degree of +z.
    EXPECT_LT(std::acos(up_mean.normalized().z()), 1.0 * 3.14159265358979 / 180);
    fields.push_back(field / n);
  }
  for (const auto& f : fields) {
    const double angle = std::acos(std::min(1.0, f.normalized().dot(fields[0].normalized())));
    EXPECT_LT(angle, 5.0 * 3.14159265358979 / 180) << "the world magnetic field must be one vector";
  }
  // The first 100 rows and the last 100 have no optical data.
  EXPECT_FALSE(samples.front().has_optical);
  EXPECT_FALSE(samples.back().has_optical);
  EXPECT_TRUE(samples[100].has_optical);
  EXPECT_NEAR(samples[100].time_s, 9168 * 0.0035, 1e-9);
}
