// COLMAP near DBL_MAX: the writer must refuse exactly the poses whose camera
// centre the reader could not rebuild (the 60 s fuzz finding of
// rotation_toro: a position within an ulp of DBL_MAX, written because the
// writer's quaternion and the reader's renormalized one differ by an ulp).
#include <gtest/gtest.h>

#include <cfloat>
#include <random>
#include <sstream>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/core/random.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"

namespace rotkit {
namespace data {
namespace {

TEST(DataColmap, EveryPoseWrittenNearDblMaxReadsBack) {
  std::mt19937_64 rng(20261220);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int written = 0, refused = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    RotationSample pose;
    pose.rotation = uniform_rotation<double>(rng);
    pose.has_translation = true;
    // One coordinate at or just below DBL_MAX, the others anywhere up to it.
    const int big = trial % 3;
    for (int k = 0; k < 3; ++k) {
      const double u = unit(rng);
      pose.translation[k] = k == big ? std::copysign(DBL_MAX * (1.0 - 1e-16 * std::abs(u) * (trial % 7)), u)
                                     : u * DBL_MAX * ((trial / 3) % 2);
    }
    std::ostringstream text;
    try {
      make_rotation_writer(text, "colmap")->write(pose);
    } catch (const InvalidInput&) {
      ++refused;
      continue;
    }
    ++written;
    const std::string path = rotkit_data_test::write_text("extreme.colmap", text.str());
    std::vector<RotationSample> back;
    ASSERT_NO_THROW(back = read_rotations(path, "colmap")) << "trial " << trial << ":\n" << text.str();
    ASSERT_EQ(back.size(), 1u);
    EXPECT_TRUE(back[0].translation.allFinite());
  }
  // Both branches are exercised (the property is not vacuous).
  EXPECT_GT(written, 100);
  EXPECT_GT(refused, 10);
}

}  // namespace
}  // namespace data
}  // namespace rotkit
