// Timestamps across formats: KITTI's times.txt as a side file (read and
// written), COLMAP names that carry times, TUM -> COLMAP -> TUM keeping t.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"

namespace {

using rotkit::InvalidInput;
using rotkit::ParseError;
using rotkit::data::RotationReaderOptions;
using rotkit::data::RotationSample;
using rotkit::data::RotationWriterOptions;
using rotkit_data_test::angle_between;
using rotkit_data_test::write_text;

// TUM RGB-D style times (4 decimals, ~1.3e9 s): the digits that a %.17g
// writer would pad (1305031098.6758001) must come back as the same double.
const std::vector<double> kTimes = {1305031098.6758, 1305031098.7158, 1305031098.7558};

std::vector<RotationSample> tum_samples() {
  std::vector<RotationSample> out;
  for (std::size_t k = 0; k < kTimes.size(); ++k) {
    RotationSample s;
    s.time = kTimes[k];
    s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * (k + 1), Eigen::Vector3d(1, 2, 3).normalized()));
    s.has_translation = true;
    s.translation = Eigen::Vector3d(0.1 * k, -0.2, 1.5);
    out.push_back(s);
  }
  return out;
}

std::string write_all(const std::string& format, const std::vector<RotationSample>& samples,
                      RotationWriterOptions options = {}) {
  std::ostringstream out;
  auto writer = rotkit::data::make_rotation_writer(out, format, options);
  for (const auto& s : samples) writer->write(s);
  return out.str();
}

TEST(Timestamps, KittiReadsItsTimesFile) {
  const std::string poses = write_text("kitti_poses.txt",
                                       "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                       "1 0 0 1 0 1 0 0 0 0 1 0\n"
                                       "1 0 0 2 0 1 0 0 0 0 1 0\n");
  const std::string times = write_text("kitti_times.txt", "0.000000e+00\n1.036224e-01\n2.072447e-01\n");
  RotationReaderOptions o;
  const auto without = rotkit::data::read_rotations(poses, "kitti", o);
  ASSERT_EQ(without.size(), 3u);
  EXPECT_TRUE(std::isnan(without[1].time));
  o.times_path = times;
  const auto with = rotkit::data::read_rotations(poses, "kitti", o);
  ASSERT_EQ(with.size(), 3u);
  EXPECT_EQ(with[0].time, 0.0);
  EXPECT_EQ(with[1].time, 1.036224e-01);
  EXPECT_EQ(with[2].time, 2.072447e-01);
  EXPECT_EQ(with[2].translation, Eigen::Vector3d(2, 0, 0));
}

TEST(Timestamps, TimesFileOfAnotherLengthIsAnErrorWithItsLine) {
  const std::string poses = write_text("kitti_poses2.txt",
                                       "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                       "1 0 0 1 0 1 0 0 0 0 1 0\n");
  RotationReaderOptions o;
  o.times_path = write_text("kitti_short.txt", "0.5\n");
  try {
    rotkit::data::read_rotations(poses, "kitti", o);
    FAIL() << "too few times accepted";
  } catch (const ParseError& e) {
    // The pose without a time: the poses file, line 2.
    EXPECT_NE(std::string(e.what()).find(poses + ":2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("only 1 times"), std::string::npos) << e.what();
  }
  o.times_path = write_text("kitti_long.txt", "0.5\n0.6\n0.7\n");
  try {
    rotkit::data::read_rotations(poses, "kitti", o);
    FAIL() << "too many times accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(o.times_path + ":3:"), std::string::npos) << e.what();
  }
  o.times_path = write_text("kitti_two_cols.txt", "0.5 1\n0.6 2\n");
  EXPECT_THROW(rotkit::data::read_rotations(poses, "kitti", o), ParseError);
  o.times_path = write_text("kitti_nan.txt", "0.5\nnan\n");
  EXPECT_THROW(rotkit::data::read_rotations(poses, "kitti", o), ParseError);
  o.times_path = "/nonexistent/times.txt";
  EXPECT_THROW(rotkit::data::read_rotations(poses, "kitti", o), InvalidInput);
}

TEST(Timestamps, KittiWriterWritesTheTimesBesideAndTheyReadBack) {
  std::ostringstream times;
  RotationWriterOptions w;
  w.times_out = &times;
  const std::string poses_text = write_all("kitti", tum_samples(), w);
  EXPECT_EQ(times.str(), "1305031098.6758\n1305031098.7158\n1305031098.7558\n");
  RotationReaderOptions o;
  o.times_path = write_text("kitti_rt_times.txt", times.str());
  const auto back = rotkit::data::read_rotations(write_text("kitti_rt.txt", poses_text), "kitti", o);
  ASSERT_EQ(back.size(), kTimes.size());
  for (std::size_t k = 0; k < kTimes.size(); ++k) {
    EXPECT_EQ(back[k].time, kTimes[k]);
    EXPECT_LT(angle_between(back[k].rotation, tum_samples()[k].rotation), 1e-14);
  }
}

TEST(Timestamps, SamplesWithoutTimesGetTheirIndexInTheSideFile) {
  auto samples = tum_samples();
  for (auto& s : samples) s.time = NAN;
  std::ostringstream times;
  RotationWriterOptions w;
  w.times_out = &times;
  write_all("kitti", samples, w);
  EXPECT_EQ(times.str(), "0\n1\n2\n");
}

TEST(Timestamps, ColmapNamesCarryTimes) {
  const std::string file = write_text("colmap_names.txt",
                                      "1 1 0 0 0 0 0 0 1 1305031098.6758.png\n\n"
                                      "2 1 0 0 0 0 0 0 1 rgb/1305031098.7158.png\n\n"
                                      "3 1 0 0 0 0 0 0 1 1305031098.7558\n\n"
                                      "4 1 0 0 0 0 0 0 1 image_4.png\n\n"
                                      "5 1 0 0 0 0 0 0 1 .png\n\n");
  const auto s = rotkit::data::read_rotations(file, "colmap");
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[0].time, 1305031098.6758);
  EXPECT_EQ(s[1].time, 1305031098.7158);
  EXPECT_EQ(s[2].time, 1305031098.7558);
  EXPECT_TRUE(std::isnan(s[3].time));
  EXPECT_TRUE(std::isnan(s[4].time));
  EXPECT_EQ(s[1].name, "rgb/1305031098.7158.png");
}

TEST(Timestamps, TumToColmapAndBackKeepsTheTimes) {
  const std::string tum = write_text("tum_src.txt", write_all("tum", tum_samples()));
  const auto from_tum = rotkit::data::read_rotations(tum, "tum");
  const std::string colmap = write_text("tum_to_colmap.txt", write_all("colmap", from_tum));
  const auto from_colmap = rotkit::data::read_rotations(colmap, "colmap");
  const auto back = rotkit::data::read_rotations(write_text("colmap_to_tum.txt", write_all("tum", from_colmap)), "tum");
  ASSERT_EQ(back.size(), kTimes.size());
  for (std::size_t k = 0; k < kTimes.size(); ++k) {
    EXPECT_EQ(from_colmap[k].time, kTimes[k]) << from_colmap[k].name;
    EXPECT_EQ(back[k].time, kTimes[k]);
    EXPECT_LT(angle_between(back[k].rotation, tum_samples()[k].rotation), 1e-14);
    EXPECT_LT((back[k].translation - tum_samples()[k].translation).norm(), 1e-12);
  }
  // A name of its own is kept (and carries no time unless it is a number).
  auto named = from_tum;
  named[0].name = "left.png";
  const auto kept = rotkit::data::read_rotations(write_text("named.txt", write_all("colmap", named)), "colmap");
  EXPECT_EQ(kept[0].name, "left.png");
  EXPECT_TRUE(std::isnan(kept[0].time));
}

TEST(Timestamps, SideFileOverridesTheFormatsOwnTimes) {
  const std::string tum = write_text("tum_override.txt", write_all("tum", tum_samples()));
  RotationReaderOptions o;
  o.times_path = write_text("override_times.txt", "# seconds\n1\n2\n3\n");
  const auto s = rotkit::data::read_rotations(tum, "tum", o);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].time, 1.0);
  EXPECT_EQ(s[2].time, 3.0);
}

}  // namespace
