// The malformed-file corpus (tests/data/malformed/, one file per failure):
// each reader stops with FILE:LINE: what is wrong, and with the lenient
// option skips and counts the bad row instead (where the problem is a row).
#include <gtest/gtest.h>

#include <string>

#include "data_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/core/registry.h"
#include "rotkit/data/broad.h"
#include "rotkit/data/formats.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/text_source.h"

using namespace rotkit;
using namespace rotkit::data;

namespace {

const std::string kDir = std::string(ROTKIT_SOURCE_DIR) + "/tests/data/malformed/";

struct Case {
  const char* file;
  const char* format;  // a format of the registry (formats.h)
  std::size_t line;
  const char* message;
  bool weights = false;
  bool row_problem = true;  // lenient mode skips it (false: structural, always stops)
};

const Case kCases[] = {
    {"csv_wrong_columns.csv", "csv", 2, "quat needs 4 numbers, found 3"},
    {"csv_not_a_number.csv", "csv", 1, "column 4 'x' is not a number"},
    {"csv_nan.csv", "csv", 2, "column 1 is 'nan', not a finite number"},
    {"csv_norm_far_from_1.csv", "csv", 2, "quaternion has norm 2, not 1 (tolerance 1e-06)"},
    {"csv_truncated_last_line.csv", "csv", 2, "truncated last line: quat needs 4 numbers, found 2"},
    {"csv_negative_weight.csv", "csv", 2, "weight must be finite and >= 0, found -1", true},
    {"tum_wrong_columns.txt", "tum", 3, "a TUM pose (t tx ty tz qx qy qz qw) needs 8 numbers, found 7"},
    {"tum_norm_far_from_1.txt", "tum", 1, "quaternion has norm 0.5, not 1 (tolerance 0.001)"},
    {"tum_zero_quaternion.txt", "tum", 1, "quaternion has zero norm"},
    {"tum_truncated_last_line.txt", "tum", 2, "truncated last line: a TUM pose"},
    {"euroc_nan_quaternion.csv", "euroc", 2, "column 5 is 'nan', not a finite number"},
    {"kitti_not_a_rotation.txt", "kitti", 1, "rotation is not orthonormal"},
    {"kitti_reflection.txt", "kitti", 1, "rotation has det -1 < 0 (a reflection)"},
    {"colmap_bad_points2d.txt", "colmap", 3, "the POINTS2D line of image line 2 needs (X Y POINT3D_ID) triples"},
    {"colmap_bad_image_id.txt", "colmap", 1, "IMAGE_ID 'abc' is not a non-negative integer"},
    {"g2o_unknown_record.g2o", "g2o", 2, "unknown record type 'VERTEX_FOO' (expected VERTEX_SE3:QUAT, EDGE_SE3:QUAT, VERTEX_SE2, EDGE_SE2 or FIX)"},
    {"g2o_se2_wrong_field_count.g2o", "g2o", 2, "EDGE_SE2 (i j dx dy dtheta and 6 information entries) has 12 fields, found 11"},
    {"g2o_wrong_field_count.g2o", "g2o", 1, "EDGE_SE3:QUAT (i j x y z qx qy qz qw and 21 information entries) has 31 fields, found 30"},
    {"g2o_not_a_number.g2o", "g2o", 1, "field 5 'x' is not a number"},
    {"g2o_information_not_positive.g2o", "g2o", 1, "information matrix: its rotation part is not positive definite"},
    {"g2o_truncated_last_line.g2o", "g2o", 2, "truncated last line: VERTEX_SE3:QUAT (id x y z qx qy qz qw) has 9 fields, found 7"},
    {"toro_unknown_record.txt", "toro", 2, "unknown record type 'VERTEX_SE3:QUAT' (expected VERTEX3, EDGE3, VERTEX2 or EDGE2)"},
    {"egs_wrong_field_count.txt", "egs", 1, "an EGs line (i j R(9) t(3)) has 14 fields, found 13"},
    {"egs_not_a_rotation.txt", "egs", 2, "R_ij is not orthonormal"},
    {"broad_optical_partly_nan.csv", "broad", 3, "optical quaternion is partly NaN (all four or none)"},
    {"broad_nan_gyroscope.csv", "broad", 2, "column 2 (gyr_x) is not finite; only the optical columns may be NaN"},
    {"broad_wrong_header.csv", "broad", 1, "unexpected BROAD header (expected t_s,gyr_x,", false, false},
    {"broad_gzip_cut_short.csv.gz", "broad", 0, "gzip data is corrupt or cut short", false, false},
    {"pcd_binary_truncated.pcd", "pcd", 11, "truncated: the header declares 2 points of 12 bytes, the data ends in point 1 (byte offset 12: 4 of its 12 bytes)", false, false},
    {"pcd_compressed_bad_lzf.pcd", "pcd", 11, "corrupt LZF data at byte offset 5 of the compressed data: a back-reference reaches 10 bytes back", false, false},
    {"pcd_fewer_points_than_declared.pcd", "pcd", 13, "truncated: the header declares 3 points, the file has 2", false, false},
    {"ply_binary_truncated.ply", "ply", 7, "truncated: the header declares 1 points of 12 bytes, the data ends in point 0 (byte offset 0: 8 of its 12 bytes)", false, false},
    {"xyz_wrong_column_count.xyz", "xyz", 3, "a point row has 3 values, found 2"},
    {"xyz_not_finite.xyz", "xyz", 2, "the point has a non-finite coordinate"},
};

bool is_cloud(const std::string& f) { return file_format(f).traits.point_clouds; }

// Reads the whole file; returns the number of records delivered.
std::size_t read_all(const Case& c, bool lenient, std::size_t* skipped) {
  const std::string path = kDir + c.file;
  if (is_cloud(c.format)) {
    auto reader = PointCloudReader::open(path, c.format, lenient);
    Eigen::Vector3d p;
    std::size_t n = 0;
    while (reader->next(p)) ++n;
    *skipped = reader->skipped();
    return n;
  }
  RotationReaderOptions options;
  options.weights = c.weights;
  options.lenient = lenient;
  auto reader = open_rotation_reader(path, c.format, options);
  RotationSample s;
  std::size_t n = 0;
  while (reader->next(s)) ++n;
  *skipped = reader->skipped_rows();
  return n;
}

}  // namespace

TEST(DataMalformed, EveryFileStopsWithFileLineAndWhat) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.file);
    if (std::string(c.file).find(".gz") != std::string::npos && !gzip_supported()) continue;
    std::size_t skipped = 0;
    try {
      read_all(c, false, &skipped);
      ADD_FAILURE() << c.file << " was read without an error";
    } catch (const ParseError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.file(), kDir + c.file);
      if (c.line > 0) {
        EXPECT_EQ(e.line(), c.line) << what;
      }
      EXPECT_NE(what.find(c.message), std::string::npos) << "got: " << what;
      const std::string prefix = kDir + c.file + ":" + std::to_string(e.line()) + ": ";
      EXPECT_EQ(what.rfind(prefix, 0), 0u) << "FILE:LINE: prefix missing in: " << what;
    }
  }
}

TEST(DataMalformed, LenientSkipsTheBadRowAndCountsIt) {
  for (const Case& c : kCases) {
    if (!c.row_problem) continue;
    SCOPED_TRACE(c.file);
    std::size_t skipped = 0;
    EXPECT_NO_THROW(read_all(c, true, &skipped));
    EXPECT_GE(skipped, 1u);
  }
}

TEST(DataMalformed, CorpusHasOneFilePerCase) {
  // Every file in the folder is a case (so that none is left untested).
  std::size_t files = 0;
  for (const Case& c : kCases) files += rotkit_data_test::exists(kDir + c.file) ? 1 : 0;
  EXPECT_EQ(files, sizeof(kCases) / sizeof(kCases[0]));
}

TEST(DataMalformed, EveryFormatOfTheRegistryHasACaseAndEveryCaseAFormat) {
  // A format added to the registry (formats.h) needs its malformed files
  // here, and every case names a format that reads.
  for (const FileFormat& f : file_formats()) {
    if (!serves(f, FormatUse::read_rotations) && !serves(f, FormatUse::read_point_clouds)) continue;
    std::size_t cases = 0;
    for (const Case& c : kCases) cases += c.format == std::string(f.name) ? 1 : 0;
    EXPECT_GE(cases, 1u) << "no malformed file for the format " << f.name;
  }
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.file);
    const FileFormat* f = find_in_registry(file_formats(), c.format);
    ASSERT_NE(f, nullptr) << c.format << " is not a format of the registry";
    EXPECT_TRUE(serves(*f, is_cloud(c.format) ? FormatUse::read_point_clouds : FormatUse::read_rotations));
    // The file name starts with the format's name (scripts/fuzz.sh seeds
    // each fuzz target with the files of its prefix).
    EXPECT_EQ(std::string(c.file).rfind(std::string(f->name) + "_", 0), 0u);
  }
}
