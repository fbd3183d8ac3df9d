// Writers and readers of every rotation format: round trips, and each
// format's quaternion order and frame direction pinned by an independent
// computation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "data_test_util.h"
#include "rotkit/core/core.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;
using rotkit_data_test::write_text;

namespace {

std::vector<RotationSample> random_poses(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-5, 5);
  std::vector<RotationSample> out;
  for (int k = 0; k < n; ++k) {
    RotationSample s;
    s.rotation = uniform_rotation(rng);
    s.has_translation = true;
    s.translation = Eigen::Vector3d(u(rng), u(rng), u(rng));
    s.time = 1.4e9 + 0.05 * k + 1e-4 * u(rng);
    s.id = 10 + k;
    out.push_back(s);
  }
  // Hard cases: the identity, a half turn (w = 0), near-identity.
  out[0].rotation = Eigen::Quaterniond::Identity();
  out[1].rotation = Eigen::Quaterniond(0, 0, 0, 1);
  out[2].rotation = quat_from_rotvec(Eigen::Vector3d(1e-9, -2e-9, 0));
  return out;
}

std::vector<RotationSample> random_edges(int n, std::uint64_t seed) {
  std::vector<RotationSample> out = random_poses(n, seed);
  std::mt19937_64 rng(seed + 1);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  for (int k = 0; k < n; ++k) {
    RotationSample& s = out[k];
    s.id = -1;
    s.time = std::numeric_limits<double>::quiet_NaN();
    s.from_id = k;
    s.to_id = k + 1 + k % 3;
    s.has_information = true;
    Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Random();
    s.information = a * a.transpose() + u(rng) * Eigen::Matrix<double, 6, 6>::Identity();
    EXPECT_TRUE(rotation_weight_from_information(s.information, &s.weight));
  }
  return out;
}

std::vector<RotationSample> round_trip(const std::vector<RotationSample>& in, const std::string& format,
                                       const RotationWriterOptions& wo = {}, RotationReaderOptions ro = {},
                                       const std::string& name = "rt") {
  std::ostringstream text;
  auto writer = make_rotation_writer(text, format, wo);
  for (const auto& s : in) writer->write(s);
  const std::string path = write_text(name + "." + format, text.str());
  return read_rotations(path, format, ro);
}

constexpr double kExact = 1e-15;  // 17 significant digits and one conversion

}  // namespace

TEST(DataFormats, NamesParseAndList) {
  for (const FileFormat& f : file_formats(FormatUse::read_rotations)) {
    EXPECT_EQ(file_format(f.name, FormatUse::read_rotations), f);
  }
  EXPECT_EQ(file_formats(FormatUse::read_rotations).size(), 9u);
  EXPECT_THROW(file_format("bag", FormatUse::read_rotations), InvalidInput);
  EXPECT_THROW(make_rotation_writer(std::cout, "broad"), InvalidInput);
}

TEST(DataFormats, CsvRoundTripEveryRepresentationWithTimeAndWeight) {
  const auto poses = random_poses(40, 3);
  for (const std::string rep : {"quat", "matrix", "rotvec", "axis-angle", "mrp", "euler:ZYX", "euler:xzx"}) {
    for (QuatOrder order : {QuatOrder::wxyz, QuatOrder::xyzw}) {
      RotationWriterOptions wo;
      wo.representation = Representation::parse(rep);
      wo.values.order = order;
      wo.values.unit = AngleUnit::degrees;
      wo.times = wo.weights = wo.csv_header = true;
      RotationReaderOptions ro;
      ro.representation = wo.representation;
      ro.values = wo.values;
      ro.times = ro.weights = true;
      auto with_weights = poses;
      for (std::size_t k = 0; k < with_weights.size(); ++k) with_weights[k].weight = 0.25 * static_cast<double>(k);
      const auto back = round_trip(with_weights, "csv", wo, ro, "csv_" + rep);
      ASSERT_EQ(back.size(), poses.size()) << rep;
      for (std::size_t k = 0; k < poses.size(); ++k) {
        EXPECT_LT(angle_between(back[k].rotation, poses[k].rotation), 1e-12) << rep << " row " << k;
        EXPECT_EQ(back[k].time, poses[k].time);
        EXPECT_EQ(back[k].weight, with_weights[k].weight);
        EXPECT_GE(back[k].rotation.w(), 0.0);
      }
    }
  }
}

TEST(DataFormats, TumRoundTripAndOrderXyzw) {
  const auto poses = random_poses(30, 4);
  const auto back = round_trip(poses, "tum");
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    EXPECT_LT(angle_between(back[k].rotation, poses[k].rotation), kExact);
    EXPECT_EQ(back[k].translation, poses[k].translation);
    EXPECT_EQ(back[k].time, poses[k].time);
  }
  // 90 degrees about z written xyzw: camera x axis -> world y axis.
  const double c = std::sqrt(0.5);
  std::ostringstream line;
  line.precision(17);
  line << "7.5 1 2 3 0 0 " << c << " " << c << "\n";
  const auto s = read_rotations(write_text("tum90.txt", line.str()), "tum");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_LT((s[0].rotation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_EQ(s[0].translation, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(s[0].time, 7.5);
}

TEST(DataFormats, EurocRoundTripKeepsNanosecondsAndOrderWxyz) {
  auto poses = random_poses(20, 5);
  for (std::size_t k = 0; k < poses.size(); ++k) poses[k].time_ns = 1403715524907143168LL + 5000193LL * static_cast<long long>(k);
  const auto back = round_trip(poses, "euroc");
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    EXPECT_LT(angle_between(back[k].rotation, poses[k].rotation), kExact);
    EXPECT_EQ(back[k].time_ns, poses[k].time_ns) << "integer nanoseconds must survive exactly";
    EXPECT_NEAR(back[k].time, 1403715524.907143168 + 0.005000193 * static_cast<double>(k), 1e-6);
  }
  const double c = std::sqrt(0.5);
  std::ostringstream line;
  line.precision(17);
  line << "#timestamp, p, q\n1403715524907143168,1,2,3," << c << ",0,0," << c << ",9,9,9\n";
  const auto s = read_rotations(write_text("euroc90.csv", line.str()), "euroc");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_LT((s[0].rotation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_EQ(s[0].time_ns, 1403715524907143168LL);
}

TEST(DataFormats, KittiRoundTripAndRowMajorLayout) {
  const auto poses = random_poses(25, 6);
  const auto back = round_trip(poses, "kitti");
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    EXPECT_LT(angle_between(back[k].rotation, poses[k].rotation), 1e-15);
    EXPECT_EQ(back[k].translation, poses[k].translation);
    EXPECT_EQ(back[k].id, static_cast<long long>(k));
  }
  // [R | t] row-major with R = Rz(90 deg).
  const auto s = read_rotations(write_text("kitti90.txt", "0 -1 0 4 1 0 0 5 0 0 1 6\n"), "kitti");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_LT((s[0].rotation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_EQ(s[0].translation, Eigen::Vector3d(4, 5, 6));
}

TEST(DataFormats, ColmapRoundTripIdsAndNames) {
  auto poses = random_poses(15, 7);
  poses[3].name = "dir/with space/img 03.jpg";
  poses[3].camera_id = 4;
  poses[5].time = NAN;  // no name and no time: image_<IMAGE_ID>
  const auto back = round_trip(poses, "colmap");
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    EXPECT_LT(angle_between(back[k].rotation, poses[k].rotation), kExact);
    EXPECT_LT((back[k].translation - poses[k].translation).norm(), 1e-13);
    EXPECT_EQ(back[k].id, poses[k].id);
  }
  EXPECT_EQ(back[3].name, "dir/with space/img 03.jpg");
  EXPECT_EQ(back[3].camera_id, 4);
  EXPECT_EQ(back[4].camera_id, 1);
  // No name: named by the time (read back as the time, colmap.cpp), or
  // image_<IMAGE_ID> without one.
  EXPECT_EQ(back[4].time, poses[4].time);
  EXPECT_EQ(back[5].name, "image_" + std::to_string(back[5].id));
  EXPECT_TRUE(std::isnan(back[5].time));
}

// The COLMAP convention pinned independently: a TUM pose (camera -> world,
// centre c) written as COLMAP must satisfy COLMAP's projection equation
// x_cam = R(Q) x_world + T with x_cam = R_wc^T (x_world - c).
TEST(DataFormats, ColmapIsWorldToCameraForTheSameTumPose) {
  const std::string tum = "1.0 0.5 -1.25 2 0.1825741858350554 0.3651483716701107 0.5477225575051661 0.7302967433402214\n";
  const auto pose = read_rotations(write_text("pose.tum", tum), "tum");
  ASSERT_EQ(pose.size(), 1u);
  std::ostringstream text;
  make_rotation_writer(text, "colmap")->write(pose[0]);
  // Parse the image line by hand (independent of the reader).
  std::istringstream lines(text.str());
  std::string line;
  do {
    std::getline(lines, line);
  } while (line[0] == '#');
  std::istringstream f(line);
  long long id;
  double qw, qx, qy, qz, tx, ty, tz;
  f >> id >> qw >> qx >> qy >> qz >> tx >> ty >> tz;
  const Eigen::Matrix3d r_cw = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  // TUM's quaternion by hand: xyzw (0.18.., 0.36.., 0.54.., 0.73..), camera -> world.
  const Eigen::Matrix3d r_wc =
      Eigen::Quaterniond(0.7302967433402214, 0.1825741858350554, 0.3651483716701107, 0.5477225575051661).toRotationMatrix();
  const Eigen::Vector3d c(0.5, -1.25, 2);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(-4, 0.5, 9), Eigen::Vector3d(0, 0, 0)}) {
    const Eigen::Vector3d colmap = r_cw * x + Eigen::Vector3d(tx, ty, tz);
    const Eigen::Vector3d expected = r_wc.transpose() * (x - c);
    EXPECT_LT((colmap - expected).norm(), 1e-14);
  }
  // And back: COLMAP read gives the TUM pose again.
  const auto back = read_rotations(write_text("pose.colmap", text.str()), "colmap");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_LT(angle_between(back[0].rotation, pose[0].rotation), 1e-15);
  EXPECT_LT((back[0].translation - c).norm(), 1e-14);
}

TEST(DataFormats, ColmapEmptyPointsLinesAndCommentsBetweenImages) {
  const std::string text =
      "# Image list\n#\n1 1 0 0 0 1 2 3 1 a.png\n\n2 0 1 0 0 0 0 0 1 b.png\n10 20 -1 30 40 7\n3 1 0 0 0 0 0 0 2 c.png\n";
  RotationReaderOptions ro;
  auto reader = open_rotation_reader(write_text("points.colmap", text), "colmap", ro);
  RotationSample s;
  std::vector<long long> ids;
  while (reader->next(s)) ids.push_back(s.id);
  EXPECT_EQ(ids, (std::vector<long long>{1, 2, 3}));
}

TEST(DataFormats, G2oVerticesAndEdgesRoundTripWithInformation) {
  const auto poses = random_poses(12, 8);
  auto edges = random_edges(12, 9);
  for (auto& e : edges) {  // between the declared vertices 10..21 (read_pose_graph checks the ends)
    e.from_id += 10;
    e.to_id = 10 + e.to_id % 12;
  }
  std::vector<RotationSample> all = poses;
  all.insert(all.end(), edges.begin(), edges.end());
  for (std::string f : {"g2o", "toro"}) {
    std::ostringstream text;
    auto writer = make_rotation_writer(text, f);
    for (const auto& s : all) writer->write(s);
    const std::string path = write_text("graph." + f, text.str());
    const PoseGraph g = read_pose_graph(path, f);
    ASSERT_EQ(g.vertices.size(), poses.size());
    ASSERT_EQ(g.graph.edges.size(), edges.size());
    const double tol = f == "g2o" ? kExact : 1e-14;  // toro: through Euler angles
    for (std::size_t k = 0; k < poses.size(); ++k) {
      EXPECT_LT(angle_between(g.vertices[k].rotation, poses[k].rotation), tol) << f << " " << k;
      EXPECT_EQ(g.vertices[k].id, poses[k].id);
    }
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const RelativeRotation& e = g.graph.edges[k];
      EXPECT_LT(angle_between(e.rotation, edges[k].rotation), tol);
      EXPECT_EQ(e.from, edges[k].from_id);
      EXPECT_EQ(e.to, edges[k].to_id);
      const Eigen::Matrix3d block = edges[k].information.bottomRightCorner<3, 3>();
      EXPECT_LT((e.information - block).norm(), 1e-12 * block.norm());
      EXPECT_EQ(e.line, poses.size() + k + 1);  // vertices first, one record a line
    }
    // automatic: vertices come first in this file.
    EXPECT_EQ(read_rotations(path, f).size(), poses.size());
  }
}

// g2o's rotation information is for q.vec ~ e/2: an isotropic
// information k on e is 4k in the file, by hand.
TEST(DataFormats, G2oInformationIsForTheHalfAngleQuaternionVector) {
  std::string line = "EDGE_SE3:QUAT 0 1 0 0 0 0 0 0 1";
  const double file_info[21] = {1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 400, 0, 0, 400, 0, 400};
  for (double v : file_info) line += " " + std::to_string(v);
  const auto e = read_rotations(write_text("info.g2o", line + "\n"), "g2o");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_TRUE(e[0].is_edge());
  EXPECT_NEAR(e[0].information(3, 3), 100.0, 1e-12);
  EXPECT_NEAR(e[0].weight, 100.0, 1e-9);  // sigma = 0.1 rad per axis
}

TEST(DataFormats, ToroRollPitchYawIsRzRyRx) {
  const std::string line =
      "VERTEX3 4 1 2 3 0.3 -0.2 1.1\n";
  const auto s = read_rotations(write_text("rpy.toro", line), "toro");
  ASSERT_EQ(s.size(), 1u);
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_LT((s[0].rotation.toRotationMatrix() - expected).norm(), 1e-15);
  EXPECT_EQ(s[0].id, 4);
}

// 1DSfM: R_ij = R_i R_j^T for world -> camera R_i; rotkit's edge is
// between(C_i, C_j) with C = R^T. Built by hand from two camera rotations.
TEST(DataFormats, EgsRelativeRotationIsBetweenCameraToWorldOrientations) {
  const Eigen::Matrix3d r_i = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d r_j = Eigen::AngleAxisd(-1.9, Eigen::Vector3d(-2, 0.5, 1).normalized()).toRotationMatrix();
  const Eigen::Matrix3d r_ij = r_i * r_j.transpose();
  std::ostringstream line;
  line.precision(17);
  line << "3 8";
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) line << ' ' << r_ij(a, b);
  line << " 0.1 0.2 0.3\n";
  const auto e = read_rotations(write_text("pair.egs", line.str()), "egs");
  ASSERT_EQ(e.size(), 1u);
  const Eigen::Quaterniond c_i(Eigen::Matrix3d(r_i.transpose())), c_j(Eigen::Matrix3d(r_j.transpose()));
  EXPECT_LT(angle_between(e[0].rotation, between(c_i, c_j)), 1e-15);
  EXPECT_EQ(e[0].from_id, 3);
  EXPECT_EQ(e[0].to_id, 8);
  // Round trip, and edges only.
  const auto back = round_trip(e, "egs");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_LT(angle_between(back[0].rotation, e[0].rotation), 1e-15);
  RotationReaderOptions vertices;
  vertices.graph = GraphElements::vertices;
  EXPECT_THROW(open_rotation_reader(write_text("pair2.egs", line.str()), "egs", vertices), InvalidInput);
}

TEST(DataFormats, WritersRefuseWhatTheFormatCannotHold) {
  const auto edges = random_edges(3, 10);
  const auto poses = random_poses(3, 11);
  for (std::string f : {"tum", "euroc", "kitti", "colmap"}) {
    std::ostringstream out;
    EXPECT_THROW(make_rotation_writer(out, f)->write(edges[0]), InvalidInput) << f;
  }
  std::ostringstream out;
  EXPECT_THROW(make_rotation_writer(out, "egs")->write(poses[0]), InvalidInput);
}

TEST(DataFormats, MissingFieldsAreFilledAsDocumented) {
  RotationSample s;
  s.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  std::ostringstream tum;
  auto w = make_rotation_writer(tum, "tum");
  w->write(s);
  w->write(s);
  const auto back = read_rotations(write_text("filled.tum", tum.str()), "tum");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].time, 0.0);
  EXPECT_EQ(back[1].time, 1.0);
  EXPECT_EQ(back[1].translation, Eigen::Vector3d::Zero());
}

TEST(DataFormats, GzipReadsLikeThePlainFile) {
  if (!gzip_supported()) GTEST_SKIP() << "built without zlib";
  const std::string plain = write_text("gz.csv", "# c\n1,0,0,0\n0,1,0,0\n0.5,0.5,0.5,0.5\n");
  ASSERT_EQ(std::system(("gzip -kf '" + plain + "'").c_str()), 0);
  const auto a = read_rotations(plain, "csv");
  const auto b = read_rotations(plain + ".gz", "csv");
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a[k].rotation.coeffs(), b[k].rotation.coeffs());
    EXPECT_EQ(a[k].line, b[k].line);
  }
}

TEST(DataFormats, LenientSkipsAndCountsBadRows) {
  const std::string path = write_text("lenient.csv", "1,0,0,0\n1,0,0\n0,0,0,0\nx,0,0,0\n0,1,0,0\nnan,0,0,1\n");
  RotationReaderOptions ro;
  EXPECT_THROW(read_rotations(path, "csv", ro), ParseError);
  ro.lenient = true;
  auto reader = open_rotation_reader(path, "csv", ro);
  RotationSample s;
  std::vector<std::size_t> lines;
  while (reader->next(s)) lines.push_back(s.line);
  EXPECT_EQ(lines, (std::vector<std::size_t>{1, 5}));
  EXPECT_EQ(reader->skipped_rows(), 4u);
  ASSERT_EQ(reader->skipped_messages().size(), 4u);
  EXPECT_NE(reader->skipped_messages()[0].find("lenient.csv:2: quat needs 4 numbers, found 3"), std::string::npos);
  EXPECT_NE(reader->skipped_messages()[1].find(":3: quaternion has zero norm"), std::string::npos);
}

TEST(DataFormats, NumberTableSeparatorsAndHeader) {
  std::istringstream in("# comment\nw, x ,y,z\n1, 0 0\t0\n\n  2,3,,4\n");
  NumberTableReader reader(in, "mem");
  NumberRow row;
  ASSERT_TRUE(reader.next(row));
  EXPECT_EQ(row.values, (std::vector<double>{1, 0, 0, 0}));
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"w", "x", "y", "z"}));
  EXPECT_EQ(reader.header_line(), 2u);
  try {
    reader.next(row);
    FAIL() << "an empty field must be reported";
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()), "mem:5: column 3 is empty");
  }
}

namespace {
// The field rules, one character at a time (the reference the fast splitter
// in number_table.cpp must agree with): a comma ends a field, blanks end a
// token, an empty field between two commas (or before a leading / after a
// trailing comma) is kept so that it can be reported.
std::vector<std::string> reference_split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool in_token = false, after_comma = false;
  for (char ch : line) {
    if (ch == ',') {
      if (in_token || after_comma || out.empty()) out.push_back(cur);
      cur.clear();
      in_token = false;
      after_comma = true;
    } else if (ch == ' ' || ch == '\t' || ch == '\r') {
      if (in_token) {
        out.push_back(cur);
        cur.clear();
        in_token = false;
        after_comma = false;
      }
    } else {
      cur.push_back(ch);
      in_token = true;
    }
  }
  if (in_token || after_comma) out.push_back(cur);
  return out;
}
}  // namespace

TEST(DataFormats, FieldSplitterAgreesWithTheCharacterRules) {
  std::mt19937_64 rng(77);
  const char alphabet[] = {'1', '2', ',', ' ', '\t', 'x', ','};
  for (int trial = 0; trial < 20000; ++trial) {
    std::string line;
    const int len = static_cast<int>(rng() % 12);
    for (int k = 0; k < len; ++k) line.push_back(alphabet[rng() % sizeof alphabet]);
    ASSERT_EQ(split_fields(line), reference_split(line)) << "line '" << line << "'";
  }
}
