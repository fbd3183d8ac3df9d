// Synthetic data: reproducible from the seed, noise of the stated size,
// outliers where the truth says, truth files consistent with the data.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "data_test_util.h"
#include "rotkit/core/core.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/synthetic.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;

namespace {

double rms_angle(const std::vector<Eigen::Quaterniond>& qs, const Eigen::Quaterniond& truth) {
  double s = 0;
  for (const auto& q : qs) s += std::pow(angle_between(q, truth), 2);
  return std::sqrt(s / static_cast<double>(qs.size()));
}
}  // namespace

TEST(DataSynthetic, OrientationsAreReproducibleAndSeedDependent) {
  OrientationSetOptions o;
  o.count = 50;
  o.seed = 42;
  const auto a = generate_orientations(o), b = generate_orientations(o);
  o.seed = 43;
  const auto c = generate_orientations(o);
  for (std::size_t k = 0; k < a.samples.size(); ++k) EXPECT_EQ(a.samples[k].coeffs(), b.samples[k].coeffs());
  EXPECT_NE(a.truth.coeffs(), c.truth.coeffs());
}

// E|e|^2 = 3 sigma^2 for gaussian and (for small sigma) vmf; bounded never
// exceeds its bound and has mean angle bound / 2.
TEST(DataSynthetic, NoiseModelsHaveTheirStatedSpread) {
  OrientationSetOptions o;
  o.count = 20000;
  o.noise_deg = 2.0;
  o.seed = 5;
  for (NoiseModel m : {NoiseModel::gaussian, NoiseModel::vmf}) {
    o.noise = m;
    const auto set = generate_orientations(o);
    const double rms = rms_angle(set.samples, set.truth);
    EXPECT_NEAR(rms / (std::sqrt(3.0) * 2.0 * kRadiansPerDegree), 1.0, 0.03) << to_string(m);
  }
  o.noise = NoiseModel::bounded;
  const auto set = generate_orientations(o);
  double mean = 0, worst = 0;
  for (const auto& q : set.samples) {
    const double a = angle_between(q, set.truth);
    mean += a;
    worst = std::max(worst, a);
  }
  mean /= static_cast<double>(set.samples.size());
  EXPECT_LE(worst, 2.0 * kRadiansPerDegree * (1 + 1e-12));
  EXPECT_NEAR(mean / (1.0 * kRadiansPerDegree), 1.0, 0.02);
}

TEST(DataSynthetic, OutliersAndWeightsAreWhereTheTruthSays) {
  OrientationSetOptions o;
  o.count = 1000;
  o.noise_deg = 0.5;
  o.outlier_fraction = 0.2;
  o.weights = true;
  o.seed = 9;
  const auto set = generate_orientations(o);
  EXPECT_EQ(std::count(set.outlier.begin(), set.outlier.end(), true), 200);
  int far_inliers = 0, near_outliers = 0;
  double weighted = 0, n = 0;
  for (std::size_t k = 0; k < set.samples.size(); ++k) {
    const double a = angle_between(set.samples[k], set.truth);
    if (set.outlier[k]) {
      near_outliers += a < 10 * kRadiansPerDegree ? 1 : 0;
    } else {
      far_inliers += a > 10 * kRadiansPerDegree ? 1 : 0;
      // weight = 1/s^2 and noise sigma * s: w * angle^2 has mean 3 sigma^2.
      weighted += set.weights[k] * a * a;
      n += 1;
      EXPECT_GE(set.weights[k], 0.25 - 1e-12);
      EXPECT_LE(set.weights[k], 4.0 + 1e-12);
    }
  }
  EXPECT_EQ(far_inliers, 0);
  EXPECT_LE(near_outliers, 2);  // uniform rotations within 10 degrees: P ~ 1e-4
  EXPECT_NEAR(std::sqrt(weighted / n) / (std::sqrt(3.0) * 0.5 * kRadiansPerDegree), 1.0, 0.1);
}

TEST(DataSynthetic, OrientationFileAndTruthReadBackConsistently) {
  OrientationSetOptions o;
  o.count = 30;
  o.outlier_fraction = 0.1;
  o.weights = true;
  o.seed = 4;
  const auto set = generate_orientations(o);
  const std::string path = rotkit_data_test::scratch("orient.csv");
  {
    std::ofstream data(path), truth(path + ".truth");
    write_orientations(data, truth, o, set);
  }
  RotationReaderOptions ro;
  ro.weights = true;
  const auto rows = read_rotations(path, "csv", ro);
  ASSERT_EQ(rows.size(), 30u);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_LT(angle_between(rows[k].rotation, set.samples[k]), 1e-15);
    EXPECT_EQ(rows[k].weight, set.weights[k]);
  }
  const GroundTruth truth = read_ground_truth(path + ".truth");
  const auto& q = truth.get("rotation_wxyz");
  ASSERT_EQ(q.size(), 4u);
  EXPECT_EQ(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).coeffs(), set.truth.coeffs());
  const auto& out = truth.get("outlier_rows");
  ASSERT_EQ(out.size(), 3u);
  for (double r : out) EXPECT_TRUE(set.outlier[static_cast<std::size_t>(r)]);
  EXPECT_EQ(truth.get("seed")[0], 4.0);
}

TEST(DataSynthetic, PointPairsFollowTargetEqualsRSourcePlusT) {
  PointPairOptions o;
  o.count = 200;
  o.noise_sigma = 0;
  o.outlier_fraction = 0.1;
  o.seed = 3;
  const auto set = generate_point_pairs(o);
  const Eigen::Matrix3d r = set.rotation.toRotationMatrix();
  for (Eigen::Index k = 0; k < set.source.cols(); ++k) {
    const double residual = (set.target.col(k) - (r * set.source.col(k) + set.translation)).norm();
    if (set.outlier[static_cast<std::size_t>(k)]) {
      EXPECT_GT(residual, 1e-3);
    } else {
      EXPECT_LT(residual, 1e-14);
    }
  }
}

TEST(DataSynthetic, DegenerateLayoutsAreExactlyDegenerate) {
  PointPairOptions o;
  o.count = 100;
  for (PointLayout layout : {PointLayout::general, PointLayout::coplanar, PointLayout::collinear}) {
    o.layout = layout;
    const auto set = generate_point_pairs(o);
    const Eigen::Vector3d mean = set.source.rowwise().mean();
    const Eigen::Matrix3Xd centred = set.source.colwise() - mean;
    const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
    const int rank = (sv.array() > 1e-9 * sv[0]).count();
    EXPECT_EQ(rank, layout == PointLayout::general ? 3 : layout == PointLayout::coplanar ? 2 : 1) << to_string(layout);
  }
}

TEST(DataSynthetic, VectorObservationsHavePerSensorSigmas) {
  VectorObservationOptions o;
  o.count = 30000;
  o.sensor_sigmas_deg = {0.5, 3.0};
  o.seed = 8;
  const auto set = generate_vector_observations(o);
  const Eigen::Matrix3d r = set.rotation.toRotationMatrix();
  double s2[2] = {0, 0};
  int n[2] = {0, 0};
  for (Eigen::Index k = 0; k < set.body.cols(); ++k) {
    EXPECT_NEAR(set.body.col(k).norm(), 1.0, 1e-12);
    const Eigen::Vector3d predicted = r * set.body.col(k);
    const double a = std::acos(std::min(1.0, predicted.dot(set.reference.col(k))));
    s2[set.sensor[static_cast<std::size_t>(k)]] += a * a;
    ++n[set.sensor[static_cast<std::size_t>(k)]];
  }
  // Noise in the 2D tangent plane: E angle^2 = 2 sigma^2.
  EXPECT_NEAR(std::sqrt(s2[0] / n[0] / 2) / (0.5 * kRadiansPerDegree), 1.0, 0.03);
  EXPECT_NEAR(std::sqrt(s2[1] / n[1] / 2) / (3.0 * kRadiansPerDegree), 1.0, 0.03);
}

TEST(DataSynthetic, GraphIsConnectedAndEdgesMeasureBetween) {
  RotationGraphOptions o;
  o.nodes = 60;
  o.edges = 150;
  o.noise_deg = 0;
  o.outlier_fraction = 0.1;
  o.seed = 12;
  const auto g = generate_rotation_graph(o);
  ASSERT_EQ(g.graph.edges.size(), 150u);
  ASSERT_EQ(g.outlier.size(), 150u);
  // Connected: union-find over the edges (ids 0..59 here).
  std::vector<std::size_t> parent(o.nodes);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto find = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::set<std::pair<long long, long long>> pairs;
  for (std::size_t k = 0; k < g.graph.edges.size(); ++k) {
    const auto& e = g.graph.edges[k];
    parent[find(static_cast<std::size_t>(e.from))] = find(static_cast<std::size_t>(e.to));
    EXPECT_TRUE(pairs.emplace(std::min(e.from, e.to), std::max(e.from, e.to)).second) << "duplicate edge";
    const double err = angle_between(e.rotation, between(g.truth[e.from].rotation, g.truth[e.to].rotation));
    if (g.outlier[k]) {
      EXPECT_GT(err, 1e-6);
    } else {
      EXPECT_LT(err, 1e-14);
    }
  }
  for (std::size_t k = 1; k < o.nodes; ++k) EXPECT_EQ(find(k), find(0));
  EXPECT_EQ(g.components, 1u);
  // Written as g2o and read back: the same edges, information 1/sigma^2.
  const std::string path = rotkit_data_test::scratch("graph.g2o");
  {
    std::ofstream data(path), truth(path + ".truth");
    write_rotation_graph(data, truth, o, g);
  }
  const PoseGraph read = read_pose_graph(path, "g2o");
  ASSERT_EQ(read.graph.edges.size(), g.graph.edges.size());
  for (std::size_t k = 0; k < g.graph.edges.size(); ++k) {
    EXPECT_LT(angle_between(read.graph.edges[k].rotation, g.graph.edges[k].rotation), 1e-15);
  }
  EXPECT_EQ(read.graph.views, g.graph.views);
  const GroundTruth truth = read_ground_truth(path + ".truth");
  const auto vertices = truth.all("vertex");
  ASSERT_EQ(vertices.size(), o.nodes);
  EXPECT_EQ(truth.get("outlier_edges").size(), 2u * 15u);
}

TEST(DataSynthetic, StreamedOrientationFilesEqualTheInMemoryOnes) {
  OrientationSetOptions o;
  o.count = 300;
  o.noise = NoiseModel::vmf;
  o.outlier_fraction = 0.15;
  o.weights = true;
  o.seed = 31;
  std::ostringstream d1, t1, d2, t2;
  write_orientations(d1, t1, o, generate_orientations(o));
  write_orientations(d2, t2, o);
  EXPECT_EQ(d1.str(), d2.str());
  EXPECT_EQ(t1.str(), t2.str());
}
