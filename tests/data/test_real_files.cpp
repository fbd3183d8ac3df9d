// The real files of ../shared/data read with the expected counts, and the
// frame conventions checked against each other where two files describe the
// same thing. Each test skips with a message when the shared data is absent.
#include <gtest/gtest.h>

#include <map>

#include "data_test_util.h"
#include "rotkit/core/core.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;
using rotkit_data_test::shared_data;

namespace {

std::size_t count(const std::string& path, std::string f, GraphElements part = GraphElements::automatic) {
  RotationReaderOptions o;
  o.graph = part;
  auto reader = open_rotation_reader(path, f, o);
  RotationSample s;
  std::size_t n = 0;
  while (reader->next(s)) ++n;
  EXPECT_EQ(reader->skipped_rows(), 0u) << path;
  return n;
}
}  // namespace

TEST(DataRealFiles, TrajectoriesReadWithTheirRowCounts) {
  const std::string tum = shared_data("trajectories/freiburg1_xyz-groundtruth.txt");
  ROTKIT_REQUIRE_FILE(tum);
  EXPECT_EQ(count(tum, "tum"), 3000u);
  EXPECT_EQ(count(shared_data("trajectories/freiburg1_xyz-rgbdslam.txt"), "tum"), 788u);
  EXPECT_EQ(count(shared_data("trajectories/V102.txt"), "tum"), 807u);
  EXPECT_EQ(count(shared_data("trajectories/V102_groundtruth.csv"), "euroc"), 16702u);
  EXPECT_EQ(count(shared_data("trajectories/KITTI_00_gt.txt"), "kitti"), 4541u);
  EXPECT_EQ(count(shared_data("trajectories/KITTI_00_ORB.txt"), "kitti"), 4541u);
}

TEST(DataRealFiles, EurocFirstRowIsAsWritten) {
  const std::string path = shared_data("trajectories/V102_groundtruth.csv");
  ROTKIT_REQUIRE_FILE(path);
  auto reader = open_rotation_reader(path, "euroc", {});
  RotationSample s;
  ASSERT_TRUE(reader->next(s));
  EXPECT_EQ(s.time_ns, 1403715524907143168LL);
  EXPECT_EQ(s.line, 2u);
  // q_RS = 0.161996, 0.789985, -0.205376, 0.554528 (w x y z) in the file.
  EXPECT_LT(angle_between(s.rotation, Eigen::Quaterniond(0.161996, 0.789985, -0.205376, 0.554528)), 2e-6);
  EXPECT_EQ(s.translation, Eigen::Vector3d(0.515356, 1.996773, 0.971104));
}

// TUM ground truth -> COLMAP -> back, and -> KITTI -> back: the same poses.
TEST(DataRealFiles, TumTrajectoryThroughColmapAndKittiIsUnchanged) {
  const std::string path = shared_data("trajectories/freiburg1_xyz-groundtruth.txt");
  ROTKIT_REQUIRE_FILE(path);
  const auto poses = read_rotations(path, "tum");
  for (std::string f : {"colmap", "kitti", "euroc", "g2o"}) {
    std::ostringstream text;
    auto writer = make_rotation_writer(text, f);
    for (const auto& s : poses) writer->write(s);
    const auto back = read_rotations(rotkit_data_test::write_text("fr1." + f, text.str()), f);
    ASSERT_EQ(back.size(), poses.size()) << f;
    double worst = 0, worst_t = 0;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      worst = std::max(worst, angle_between(back[k].rotation, poses[k].rotation));
      worst_t = std::max(worst_t, (back[k].translation - poses[k].translation).norm());
    }
    EXPECT_LT(worst, 1e-14) << f;
    EXPECT_LT(worst_t, 1e-13) << f;
  }
}

TEST(DataRealFiles, PoseGraphsReadWithTheirCounts) {
  const std::string dir = shared_data("pose-graphs/");
  ROTKIT_REQUIRE_FILE(dir + "sphere2500.g2o");
  const struct {
    const char* file;
    std::size_t vertices, edges;
  } graphs[] = {{"parking-garage.g2o", 1661, 6275}, {"sphere2500.g2o", 2500, 4949}, {"torus3D.g2o", 5000, 9048},
                {"smallGrid3D.g2o", 125, 297},      {"tinyGrid3D.g2o", 9, 11},       {"Klaus3.g2o", 3, 3},
                {"toyExample.g2o", 5, 6},           {"pose3example.txt", 5, 6},      {"pose3example-grid.txt", 27, 44}};
  for (const auto& g : graphs) {
    const PoseGraph graph = read_pose_graph(dir + g.file, "g2o");
    EXPECT_EQ(graph.vertices.size(), g.vertices) << g.file;
    EXPECT_EQ(graph.graph.edges.size(), g.edges) << g.file;
  }
  EXPECT_EQ(count(dir + "sphere2500_toro.txt", "toro"), 4949u);
  EXPECT_EQ(count(dir + "sphere2500_toro_groundtruth.txt", "toro"), 4949u);
}

// Klaus3 (three real COLMAP poses): each edge equals R_i^T R_j of its
// vertices to within the reconstruction's noise (about 1 degree), and not
// R_i R_j^T (tens of degrees off): g2o's T_ij = T_i^-1 T_j.
TEST(DataRealFiles, G2oEdgesAreBetweenTheirVertices) {
  const std::string path = shared_data("pose-graphs/Klaus3.g2o");
  ROTKIT_REQUIRE_FILE(path);
  const PoseGraph g = read_pose_graph(path, "g2o");
  std::map<long long, Eigen::Quaterniond> v;
  for (const auto& s : g.vertices) v[s.id] = s.rotation;
  for (const auto& e : g.graph.edges) {
    const double ours = angle_between(e.rotation, between(v[e.from], v[e.to]));
    EXPECT_LT(ours, 1.5 * kRadiansPerDegree) << e.from << "-" << e.to;
  }
  const auto& e = g.graph.edges[1];  // 0 -> 2: the other convention is 28 degrees off
  EXPECT_GT(angle_between(e.rotation, v[e.from] * v[e.to].conjugate()), 20 * kRadiansPerDegree);
}

// The same graph as TORO (roll, pitch, yaw) and as g2o (quaternions): edge by
// edge the same rotation, which pins TORO's R = Rz(yaw) Ry(pitch) Rx(roll).
TEST(DataRealFiles, ToroAndG2oSphereAgreeEdgeByEdge) {
  const std::string toro = shared_data("pose-graphs/sphere2500_toro.txt");
  const std::string g2o = shared_data("pose-graphs/sphere2500.g2o");
  ROTKIT_REQUIRE_FILE(toro);
  const auto a = read_rotations(toro, "toro");
  RotationReaderOptions edges;
  edges.graph = GraphElements::edges;
  const auto b = read_rotations(g2o, "g2o", edges);
  std::map<std::pair<long long, long long>, Eigen::Quaterniond> by_pair;
  for (const auto& s : b) by_pair[{s.from_id, s.to_id}] = s.rotation;
  ASSERT_EQ(a.size(), by_pair.size());
  double worst = 0;
  for (const auto& s : a) {
    const auto it = by_pair.find({s.from_id, s.to_id});
    ASSERT_NE(it, by_pair.end());
    worst = std::max(worst, angle_between(s.rotation, it->second));
  }
  EXPECT_LT(worst, 1e-4) << "6 significant digits in both files";
  // The information: TORO's rotation block diag(100, 100, 25) on e; g2o's
  // diag(400.021, 399.993, 99.203) on q.vec ~ e/2, i.e. about the same on e.
  // Equal weights (to the files' 1% difference) pin the factor 4.
  const auto& first = by_pair.begin()->second;
  (void)first;
  EXPECT_NEAR(a[0].weight, 50.0, 1e-9);  // 3 / (0.01 + 0.01 + 0.04)
  for (const auto& s : b) {
    if (s.from_id == 0 && s.to_id == 1) {
      EXPECT_NEAR(s.weight, a[0].weight, 0.01 * a[0].weight);
    }
  }
}
