// The format registry (formats.h): names and extensions that find their
// format, lookup errors that name every format, a write -> read round trip
// through every writer the table has, traits that say what the readers do,
// and data/README.md's format table (and the top README's list) equal to
// the table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <sstream>

#include "data_test_util.h"
#include "rotkit/core/core.h"
#include "rotkit/core/registry.h"
#include "rotkit/data/formats.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"
#include "rotkit/data/text_source.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;
using rotkit_data_test::write_text;

using rotkit_data_test::error_of;

namespace {

const FormatUse kUses[] = {FormatUse::read_rotations, FormatUse::write_rotations, FormatUse::read_point_clouds,
                           FormatUse::write_point_clouds};


// Poses (id, time, position) or edges (ends, information) to write.
std::vector<RotationSample> samples(bool edges, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-5, 5);
  std::vector<RotationSample> out;
  for (int k = 0; k < 7; ++k) {
    RotationSample s;
    s.rotation = canonical(uniform_rotation(rng));
    s.has_translation = true;
    s.translation = Eigen::Vector3d(u(rng), u(rng), u(rng));
    if (edges) {
      s.from_id = k;
      s.to_id = k + 2;
    } else {
      s.id = 3 + k;
      s.time = 100.0 + 0.25 * k;
    }
    out.push_back(s);
  }
  out[0].rotation = Eigen::Quaterniond::Identity();
  out[1].rotation = Eigen::Quaterniond(0, 1, 0, 0);  // a half turn, w = 0
  return out;
}

}  // namespace

TEST(DataFormatRegistry, NamesAreUniqueAndFindTheirFormat) {
  std::set<std::string> names;
  for (const FileFormat& f : file_formats()) {
    SCOPED_TRACE(f.name);
    EXPECT_FALSE(std::string(f.name).empty());
    EXPECT_EQ(std::string(f.name).find_first_of(" \t|,"), std::string::npos);
    EXPECT_TRUE(names.insert(f.name).second) << "two formats are called " << f.name;
    EXPECT_FALSE(std::string(f.summary).empty());
    EXPECT_EQ(&file_format(f.name), &f);  // the table's own entry, not a copy
    for (FormatUse use : kUses) {
      if (serves(f, use)) {
        EXPECT_EQ(file_format(f.name, use), f);
      } else {
        EXPECT_THROW(file_format(f.name, use), InvalidInput);
      }
    }
    // Every format reads something; what it holds matches what it reads.
    EXPECT_TRUE(serves(f, FormatUse::read_rotations) || serves(f, FormatUse::read_point_clouds));
    EXPECT_EQ(f.traits.point_clouds, serves(f, FormatUse::read_point_clouds));
    EXPECT_EQ(f.traits.rotation == RotationLayout::none, !serves(f, FormatUse::read_rotations));
    EXPECT_EQ(f.traits.caller_columns, f.traits.rotation == RotationLayout::chosen_by_caller);
  }
  // file_formats(use) is the table filtered, in its order.
  for (FormatUse use : kUses) {
    std::vector<std::string> expected;
    for (const FileFormat& f : file_formats()) {
      if (serves(f, use)) expected.push_back(f.name);
    }
    std::vector<std::string> got;
    for (const FileFormat& f : file_formats(use)) got.push_back(f.name);
    EXPECT_EQ(got, expected);
    EXPECT_FALSE(got.empty());
  }
}

TEST(DataFormatRegistry, ExtensionsFindAFormatThatDeclaresThem) {
  for (FormatUse use : kUses) {
    for (const FileFormat& f : file_formats(use)) {
      for (const std::string& ext : split_whitespace(f.extensions)) {
        SCOPED_TRACE(std::string(f.name) + " " + ext);
        EXPECT_EQ(ext[0], '.');
        std::size_t declaring = 0;
        for (const FileFormat& g : file_formats(use)) {
          const auto endings = split_whitespace(g.extensions);
          declaring += std::count(endings.begin(), endings.end(), ext) > 0 ? 1 : 0;
        }
        for (const std::string& path : {"dir/file" + ext, "file" + ext + ".gz"}) {
          const FileFormat* found = file_format_of_path(path, use);
          ASSERT_NE(found, nullptr) << path;
          const auto endings = split_whitespace(found->extensions);
          EXPECT_NE(std::find(endings.begin(), endings.end(), ext), endings.end()) << path << ": " << found->name;
          // An ending only this format has finds this format.
          if (declaring == 1) {
            EXPECT_EQ(*found, f) << path;
          }
        }
      }
    }
  }
  EXPECT_EQ(file_format_of_path("cloud.bag", FormatUse::read_point_clouds), nullptr);
  EXPECT_EQ(point_cloud_format_of("cloud.bag"), file_format("xyz"));  // documented default
}

TEST(DataFormatRegistry, LookupErrorsNameEveryFormatOfTheUse) {
  for (FormatUse use : {FormatUse::any, FormatUse::read_rotations, FormatUse::write_rotations,
                        FormatUse::read_point_clouds, FormatUse::write_point_clouds}) {
    const std::string e = error_of([&] { file_format("bag", use); });
    EXPECT_EQ(e.rfind("unknown format 'bag' (expected ", 0), 0u) << e;
    for (const FileFormat& f : file_formats()) {
      const bool listed = e.find(std::string(" ") + f.name + (f.name == file_formats(use).back().name ? ")" : ",")) !=
                          std::string::npos;
      EXPECT_EQ(listed, serves(f, use)) << f.name << " in: " << e;
    }
  }
  // A format that exists but cannot be used so says what it lacks.
  for (const FileFormat& f : file_formats()) {
    for (FormatUse use : kUses) {
      if (serves(f, use)) continue;
      const std::string e = error_of([&] { file_format(f.name, use); });
      EXPECT_EQ(e.rfind(std::string("format '") + f.name + "' has no ", 0), 0u) << e;
      EXPECT_NE(e.find(registry_names(file_formats(use))), std::string::npos) << e;
    }
  }
  // The factories refuse too, naming the formats that have the factory.
  std::ostringstream out;
  EXPECT_NE(error_of([&] { make_rotation_writer(out, file_format("broad")); }).find("has no rotation writer"),
            std::string::npos);
  EXPECT_NE(error_of([&] { open_rotation_reader(write_text("r.pcd", ""), file_format("pcd"), {}); })
                .find("has no rotation reader"),
            std::string::npos);
  EXPECT_NE(error_of([&] { PointCloudReader::open(write_text("r.csv", ""), file_format("csv")); })
                .find("has no point-cloud reader"),
            std::string::npos);
}

TEST(DataFormatRegistry, EveryRotationWriterRoundTripsThroughItsReader) {
  for (const FileFormat& f : file_formats(FormatUse::write_rotations)) {
    ASSERT_TRUE(serves(f, FormatUse::read_rotations)) << f.name << " writes what it cannot read";
    // What the format holds: its absolute orientations, its edges, or both.
    for (bool edges : {false, true}) {
      if (edges ? !(f.traits.relative_rotations || f.traits.caller_columns) : !f.traits.orientations) continue;
      SCOPED_TRACE(std::string(f.name) + (edges ? " edges" : " poses"));
      const auto in = samples(edges, edges ? 5 : 6);
      std::ostringstream text;
      auto writer = make_rotation_writer(text, f);
      for (const auto& s : in) writer->write(s);
      EXPECT_EQ(writer->count(), in.size());
      const std::string path = write_text(std::string("registry_rt.") + f.name, text.str());
      RotationReaderOptions ro;
      if (f.traits.relative_rotations) ro.graph = edges ? GraphElements::edges : GraphElements::vertices;
      const auto back = read_rotations(path, f, ro);
      ASSERT_EQ(back.size(), in.size());
      const double tol = f.traits.rotation == RotationLayout::roll_pitch_yaw ? 1e-13 : 1e-15;
      for (std::size_t k = 0; k < in.size(); ++k) {
        EXPECT_LT(angle_between(back[k].rotation, in[k].rotation), tol) << k;
        EXPECT_GE(back[k].rotation.w(), 0.0);
        if (f.traits.positions) {
          EXPECT_LT((back[k].translation - in[k].translation).norm(), 1e-13) << k;
        }
        if (f.traits.times && !edges) {
          EXPECT_NEAR(back[k].time, in[k].time, 1e-9) << k;
        }
        if (f.traits.ids && !edges) {
          EXPECT_EQ(back[k].id, in[k].id) << k;
        }
        if (f.traits.relative_rotations && edges) {
          EXPECT_EQ(back[k].from_id, in[k].from_id);
          EXPECT_EQ(back[k].to_id, in[k].to_id);
          EXPECT_EQ(back[k].has_information, f.traits.information);
        }
      }
    }
  }
}

TEST(DataFormatRegistry, EveryPointCloudWriterRoundTripsThroughItsReader) {
  Eigen::Matrix3Xd points(3, 4);
  points << 1, -2.5, 1e-300, 3.0e8, 0.1, 2, -3, 1.0 / 3, 7, 8, 9, -1e-7;
  for (const FileFormat& f : file_formats(FormatUse::write_point_clouds)) {
    SCOPED_TRACE(f.name);
    std::ostringstream text;
    write_point_cloud(text, points, f);
    const Eigen::Matrix3Xd back = read_point_cloud(write_text(std::string("registry_rt.") + f.name, text.str()), f);
    EXPECT_EQ(back, points);
  }
}

TEST(DataFormatRegistry, TraitsSayWhichOptionsAReaderTakes) {
  for (const FileFormat& f : file_formats(FormatUse::read_rotations)) {
    SCOPED_TRACE(f.name);
    const std::string path = write_text(std::string("registry_empty.") + f.name, "");
    RotationReaderOptions edges;
    edges.graph = GraphElements::edges;
    if (f.traits.relative_rotations) {
      EXPECT_NO_THROW(open_rotation_reader(path, f, edges));
    } else {
      EXPECT_THROW(open_rotation_reader(path, f, edges), InvalidInput);
    }
    RotationReaderOptions vertices;
    vertices.graph = GraphElements::vertices;
    if (f.traits.relative_rotations && f.traits.orientations) {
      EXPECT_NO_THROW(open_rotation_reader(path, f, vertices));
    } else {
      EXPECT_THROW(open_rotation_reader(path, f, vertices), InvalidInput);
    }
    RotationReaderOptions weights;
    weights.weights = true;
    if (f.traits.caller_columns) {
      EXPECT_NO_THROW(open_rotation_reader(path, f, weights));
    } else {
      EXPECT_THROW(open_rotation_reader(path, f, weights), InvalidInput);
    }
  }
}

// ---- the READMEs ----------------------------------------------------------------

namespace {

std::string holds(const FormatTraits& t) {
  std::vector<std::string> parts;
  if (t.orientations) parts.push_back("orientations");
  if (t.positions) parts.push_back("positions");
  if (t.times) parts.push_back("times");
  if (t.relative_rotations) parts.push_back("relative rotations");
  if (t.information) parts.push_back("information");
  if (t.ids) parts.push_back("ids");
  if (t.point_clouds) parts.push_back("points");
  if (t.imu) parts.push_back("IMU");
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : ", ") + p;
  return out;
}

std::string uses(const FileFormat& f, bool write) {
  std::string out;
  if (serves(f, write ? FormatUse::write_rotations : FormatUse::read_rotations)) out = "rotations";
  if (serves(f, write ? FormatUse::write_point_clouds : FormatUse::read_point_clouds)) {
    out += (out.empty() ? "" : ", ") + std::string("points");
  }
  return out.empty() ? "-" : out;
}

// A markdown cell: '|' escaped.
std::string cell(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

// The row data/README.md has for `f`.
std::string readme_row(const FileFormat& f) {
  std::string ext;
  for (const auto& e : split_whitespace(f.extensions)) ext += (ext.empty() ? "" : " ") + ("`" + e + "`");
  return "| " + std::string(f.name) + " | " + (ext.empty() ? "-" : ext) + " | " + holds(f.traits) + " | " +
         (f.traits.rotation == RotationLayout::none ? "-" : to_string(f.traits.rotation)) + " | " + uses(f, false) +
         " | " + uses(f, true) + " | " + cell(f.summary) + " |";
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

}  // namespace

TEST(DataFormatRegistry, TheDataReadmeTableIsTheRegistry) {
  const auto lines = lines_of(std::string(ROTKIT_SOURCE_DIR) + "/data/README.md");
  ASSERT_FALSE(lines.empty());
  // The table after the header row "| format | ...".
  std::size_t k = 0;
  while (k < lines.size() && lines[k].rfind("| format |", 0) != 0) ++k;
  ASSERT_LT(k + 1, lines.size()) << "data/README.md has no '| format |' table";
  k += 2;  // past the |---| row
  std::vector<std::string> rows;
  for (; k < lines.size() && lines[k].rfind("|", 0) == 0; ++k) rows.push_back(lines[k]);
  std::vector<std::string> expected;
  for (const FileFormat& f : file_formats()) expected.push_back(readme_row(f));
  EXPECT_EQ(rows.size(), expected.size());
  for (std::size_t r = 0; r < expected.size(); ++r) {
    EXPECT_EQ(r < rows.size() ? rows[r] : std::string("(missing)"), expected[r])
        << "data/README.md's format table, row " << r + 1 << ": the registry's entry reads\n"
        << expected[r];
  }
}

TEST(DataFormatRegistry, TheTopReadmeListsEveryRotationReader) {
  const auto lines = lines_of(std::string(ROTKIT_SOURCE_DIR) + "/README.md");
  const std::string mark = "# every reader: ";
  std::string listed;
  for (const auto& line : lines) {
    const std::size_t at = line.find(mark);
    if (at != std::string::npos) listed = line.substr(at + mark.size());
  }
  ASSERT_FALSE(listed.empty()) << "README.md has no '" << mark << "' comment";
  EXPECT_EQ(listed, file_format_names(FormatUse::read_rotations, " "));
}
