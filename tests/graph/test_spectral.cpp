// The spectral relaxation: exact on noise-free graphs (dense and block
// Davidson paths alike), the same eigenvectors as an independent dense
// generalized eigensolver on noisy graphs, and better than chaining the
// spanning tree when there are cycles to average over.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "monte_carlo.h"
#include "graph_test_util.h"
#include "rotkit/core/projection.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {
namespace {

using namespace rotkit_test;

TEST(GraphSpectral, ThreeViewsNoiseFree) {
  std::mt19937_64 rng(1);
  const PlantedGraph g = planted_graph(cycle_pairs(3), {5, -2, 9}, 0.0, rng);
  const GraphResult r = average_graph(g.graph, "spectral");
  ASSERT_EQ(r.rotations.size(), 3u);
  EXPECT_LT(max_error_in_anchor_gauge(r, g.truth), 1e-12);
  EXPECT_TRUE(r.converged);
  EXPECT_GE(r.iterations, 1);
}

TEST(GraphSpectral, TwoViewsOneEdge) {
  std::mt19937_64 rng(2);
  const PlantedGraph g = planted_graph(path_pairs(2), {0, 1}, 0.0, rng);
  EXPECT_LT(max_error_in_anchor_gauge(average_graph(g.graph, "spectral"), g.truth), 1e-12);
}

// Above 100 views the block Davidson solver runs (the dense one below).
TEST(GraphSpectral, NoiseFreeLargeGraphsAreRecoveredExactly) {
  std::mt19937_64 rng(3);
  for (int topology = 0; topology < 3; ++topology) {
    const int n = topology == 0 ? 400 : topology == 1 ? 600 : 300;
    const Pairs pairs = topology == 0   ? erdos_renyi_pairs(n, 0.03, rng)
                        : topology == 1 ? cycle_with_chords_pairs(n, 60, rng)
                                        : path_pairs(n);
    const PlantedGraph g = planted_graph(pairs, contiguous_ids(n), 0.0, rng);
    const GraphResult r = average_graph(g.graph, "spectral");
    EXPECT_LT(max_error_in_anchor_gauge(r, g.truth), 1e-9) << "topology " << topology;
    EXPECT_TRUE(r.converged) << "topology " << topology;
  }
}

// The reference: the generalized problem W x = lambda D x (the same
// eigenvectors as Singer's normalized M v = lambda v, v = D^1/2 x), solved
// densely, its top three x projected block by block after the determinant
// majority fix.
std::vector<Eigen::Matrix3d> dense_spectral_reference(const ViewGraph& graph, const std::vector<ViewId>& ids) {
  const int n = static_cast<int>(ids.size());
  auto index = [&](ViewId id) { return static_cast<int>(std::find(ids.begin(), ids.end(), id) - ids.begin()); };
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(3 * n, 3 * n), D = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  for (const RelativeRotation& e : graph.edges) {
    const int i = index(e.from), j = index(e.to);
    const double kappa = chordal_weight(e);
    const Eigen::Matrix3d R = e.rotation.toRotationMatrix();
    W.block<3, 3>(3 * i, 3 * j) += kappa * R;
    W.block<3, 3>(3 * j, 3 * i) += kappa * R.transpose();
    D.block<3, 3>(3 * i, 3 * i) += kappa * Eigen::Matrix3d::Identity();
    D.block<3, 3>(3 * j, 3 * j) += kappa * Eigen::Matrix3d::Identity();
  }
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(W, D);
  Eigen::MatrixXd X = eig.eigenvectors().rightCols(3);
  int positive = 0;
  for (int i = 0; i < n; ++i) positive += X.block<3, 3>(3 * i, 0).determinant() > 0;
  if (2 * positive < n) X = -X;
  std::vector<Eigen::Matrix3d> out;
  for (int i = 0; i < n; ++i) out.push_back(closest_rotation(Eigen::Matrix3d(X.block<3, 3>(3 * i, 0).transpose())));
  return out;
}

TEST(GraphSpectral, NoisyAnswerMatchesADenseGeneralizedEigensolver) {
  std::mt19937_64 rng(4);
  for (int n : {60, 160}) {  // the dense path and the Davidson path
    const PlantedGraph g = planted_graph(erdos_renyi_pairs(n, 0.1, rng), contiguous_ids(n), 0.1, rng);
    const GraphResult r = average_graph(g.graph, "spectral");
    ASSERT_TRUE(r.converged);
    const std::vector<Eigen::Matrix3d> ref = dense_spectral_reference(g.graph, contiguous_ids(n));
    // The same gauge as the driver's: the anchor (view 0) to the identity.
    const Eigen::Matrix3d anchor_inverse = ref[0].transpose();
    double worst = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Quaterniond expected(Eigen::Matrix3d(anchor_inverse * ref[i]));
      worst = std::max(worst, geodesic_distance(r.rotations[i].rotation, expected));
    }
    EXPECT_LT(worst, 1e-7) << n;
  }
}

// A long noisy cycle: a relative eigengap ~1/n^2, so Davidson stops after
// 50 iterations and the shift-invert stage finishes; the same answer as the
// dense reference.
TEST(GraphSpectral, LongCycleThroughShiftInvertMatchesTheDenseReference) {
  std::mt19937_64 rng(7);
  // 120 views under the sanitizers (tests/monte_carlo.h): the dense reference
  // (a 3n x 3n eigensolver in -O0 test code) was most of this test's cost.
  const int n = rotkit_test::kSanitized ? 120 : 200;
  const PlantedGraph g = planted_graph(cycle_pairs(n), contiguous_ids(n), 0.05, rng);
  const GraphResult r = average_graph(g.graph, "spectral");
  ASSERT_TRUE(r.converged);
  EXPECT_GT(r.iterations, 50);  // the Davidson stage did not suffice: shift-invert ran
  const std::vector<Eigen::Matrix3d> ref = dense_spectral_reference(g.graph, contiguous_ids(n));
  const Eigen::Matrix3d anchor_inverse = ref[0].transpose();
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    worst = std::max(worst, geodesic_distance(r.rotations[i].rotation, Eigen::Quaterniond(Eigen::Matrix3d(anchor_inverse * ref[i]))));
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(GraphSpectral, AveragesBetterThanTheSpanningTree) {
  std::mt19937_64 rng(5);
  const int n = 200;
  const PlantedGraph g = planted_graph(cycle_with_chords_pairs(n, 400, rng), contiguous_ids(n), 0.05, rng);
  const double spectral = max_error_in_anchor_gauge(average_graph(g.graph, "spectral"), g.truth);
  const double tree = max_error_in_anchor_gauge(average_graph(g.graph, "spanning-tree"), g.truth);
  EXPECT_LT(spectral, 0.5 * tree) << spectral << " vs " << tree;
  const GraphResult r = average_graph(g.graph, "spectral");
  EXPECT_LT(r.chordal_cost, average_graph(g.graph, "spanning-tree").chordal_cost);
}

TEST(GraphSpectral, IterationCapIsReportedAsNotConverged) {
  std::mt19937_64 rng(6);
  const int n = 400;
  const PlantedGraph g = planted_graph(cycle_with_chords_pairs(n, 40, rng), contiguous_ids(n), 0.2, rng);
  GraphOptions o;
  o.max_iterations = 1;
  o.tolerance = 1e-14;
  const GraphResult r = average_graph(g.graph, "spectral", o);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.warnings.empty());
  EXPECT_EQ(r.rotations.size(), static_cast<std::size_t>(n));
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
