// Evaluation against truth: the gauge alignment removes a global rotation
// exactly, one per component; the statistics on a hand-computed case; a
// minority of wrong truth views does not drag the (L1) alignment.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "graph_test_util.h"
#include "rotkit/average/mean.h"
#include "rotkit/core/error.h"
#include "rotkit/graph/evaluate.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {
namespace {

using namespace rotkit_test;

Eigen::Quaterniond about_z(double angle) { return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ())); }

// A result with one component holding the given views.
GraphResult one_component(const std::vector<ViewRotation>& rotations) {
  GraphResult r;
  r.rotations = rotations;
  r.component_of.assign(rotations.size(), 0);
  r.components.resize(1);
  r.components[0].anchor = rotations.front().id;
  return r;
}

TEST(GraphEvaluate, AGlobalRotationIsRemovedExactly) {
  std::mt19937_64 rng(11);
  const PlantedGraph g = planted_graph(erdos_renyi_pairs(30, 0.2, rng), contiguous_ids(30), 0.0, rng);
  const GraphResult r = average_graph(g.graph, "spanning-tree");
  // The answer is anchored at view 0, so truth = R_0_true * answer.
  const GraphErrors e = compare_to_truth(r, g.truth);
  EXPECT_EQ(e.views, 30u);
  EXPECT_LT(e.max_rad, 1e-12);
  ASSERT_EQ(e.alignment.size(), 1u);
  EXPECT_LT(geodesic_distance(e.alignment[0], g.truth[0].rotation), 1e-12);
  // Any other global rotation applied to every answer is removed as well.
  GraphResult moved = r;
  const Eigen::Quaterniond G = uniform_rotation<double>(rng);
  for (ViewRotation& v : moved.rotations) v.rotation = G * v.rotation;
  const GraphErrors f = compare_to_truth(moved, g.truth);
  EXPECT_LT(f.max_rad, 1e-12);
  EXPECT_LT(geodesic_distance(f.alignment[0], Eigen::Quaterniond(g.truth[0].rotation * G.conjugate())), 1e-12);
}

TEST(GraphEvaluate, HandComputedStatistics) {
  // Truth: identities. Answer: I, I, Rz(0.3). The samples R_true R^T are
  // I, I, Rz(-0.3): I holds 2/3 of the weight, so the L1 median is I
  // (cost(R) >= cost(I) + (2 w_I - sum w) theta(R, I)) and the errors are
  // 0, 0, 0.3.
  const GraphResult r = one_component({{1, Eigen::Quaterniond::Identity()}, {2, Eigen::Quaterniond::Identity()},
                                       {3, about_z(0.3)}});
  const std::vector<ViewRotation> truth = {{1, Eigen::Quaterniond::Identity()},
                                           {2, Eigen::Quaterniond::Identity()},
                                           {3, Eigen::Quaterniond::Identity()}};
  const GraphErrors e = compare_to_truth(r, truth);
  EXPECT_EQ(e.views, 3u);
  EXPECT_NEAR(e.mean_rad, 0.1, 1e-12);
  EXPECT_NEAR(e.median_rad, 0.0, 1e-12);
  EXPECT_NEAR(e.rms_rad, std::sqrt(0.09 / 3.0), 1e-12);
  EXPECT_NEAR(e.max_rad, 0.3, 1e-12);
  EXPECT_NEAR(e.error_rad[2], 0.3, 1e-12);

  // An even count: errors 0, 0.2, 0.4, 0.6 about one axis with the gauge
  // known (answers Rz(-a), truth I: samples Rz(a); the L1 median of points on
  // one geodesic is any point between the middle two: the errors are then
  // |a - g| and their median is the mean of the middle two).
  const GraphResult s = one_component({{1, about_z(0.0)}, {2, about_z(-0.2)}, {3, about_z(-0.4)}, {4, about_z(-0.6)}});
  const std::vector<ViewRotation> identity4 = {{1, Eigen::Quaterniond::Identity()}, {2, Eigen::Quaterniond::Identity()},
                                               {3, Eigen::Quaterniond::Identity()}, {4, Eigen::Quaterniond::Identity()}};
  const GraphErrors f = compare_to_truth(s, identity4);
  // Whatever point g of [0.2, 0.4] the median picks, the summed error is 0.8.
  EXPECT_NEAR(4 * f.mean_rad, 0.8, 1e-9);
  EXPECT_NEAR(f.median_rad, 0.2, 1e-9);
}

TEST(GraphEvaluate, WrongTruthViewsDoNotDragTheAlignment) {
  std::mt19937_64 rng(12);
  const Eigen::Quaterniond G = uniform_rotation<double>(rng);
  std::vector<ViewRotation> answer, truth;
  for (ViewId id = 0; id < 10; ++id) {
    const Eigen::Quaterniond q = uniform_rotation<double>(rng);
    answer.push_back({id, q});
    // Views 7, 8, 9 have a wrong truth (a random rotation).
    truth.push_back({id, id >= 7 ? uniform_rotation<double>(rng) : Eigen::Quaterniond(G * q)});
  }
  const GraphErrors e = compare_to_truth(one_component(answer), truth);
  EXPECT_LT(geodesic_distance(e.alignment[0], G), 1e-9);
  for (int k = 0; k < 7; ++k) EXPECT_LT(e.error_rad[k], 1e-9) << k;
  EXPECT_NEAR(e.median_rad, 0.0, 1e-9);
  // The chordal alignment alone would have been dragged by them.
  average::Samples samples;
  for (int k = 0; k < 10; ++k) samples.push_back(Eigen::Quaterniond(truth[k].rotation * answer[k].rotation.conjugate()));
  EXPECT_GT(geodesic_distance(average::chordal_mean(samples).rotation, G), 1e-3);
}

TEST(GraphEvaluate, OneAlignmentPerComponent) {
  std::mt19937_64 rng(13);
  // Two planted components with disjoint ids.
  PlantedGraph a = planted_graph(cycle_pairs(6), {1, 2, 3, 4, 5, 6}, 0.0, rng);
  const PlantedGraph b = planted_graph(path_pairs(4), {100, 101, 102, 103}, 0.0, rng);
  for (const RelativeRotation& e : b.graph.edges) a.graph.edges.push_back(e);
  for (const ViewRotation& t : b.truth) a.truth.push_back(t);
  const GraphResult r = average_graph(a.graph, "spanning-tree");
  ASSERT_EQ(r.components.size(), 2u);
  const GraphErrors e = compare_to_truth(r, a.truth);
  EXPECT_EQ(e.views, 10u);
  EXPECT_LT(e.max_rad, 1e-12);
  ASSERT_EQ(e.alignment.size(), 2u);
  EXPECT_LT(geodesic_distance(e.alignment[0], a.truth[0].rotation), 1e-12);   // view 1
  EXPECT_LT(geodesic_distance(e.alignment[1], b.truth[0].rotation), 1e-12);   // view 100
  EXPECT_GT(geodesic_distance(e.alignment[0], e.alignment[1]), 1e-3);
}

TEST(GraphEvaluate, MissingViewsAndBadTruth) {
  const GraphResult r = one_component({{1, Eigen::Quaterniond::Identity()}, {2, about_z(0.1)}, {3, about_z(0.2)}});
  const GraphErrors e = compare_to_truth(r, {{2, about_z(0.1)}, {3, about_z(0.2)}, {7, about_z(0.5)}});
  EXPECT_EQ(e.views, 2u);
  EXPECT_EQ(e.missing_in_truth, 1u);
  EXPECT_EQ(e.unsolved, 1u);
  EXPECT_TRUE(std::isnan(e.error_rad[0]));
  EXPECT_LT(e.max_rad, 1e-12);
  EXPECT_THROW(compare_to_truth(r, {{9, about_z(0.1)}}), InvalidInput);                       // no overlap
  EXPECT_THROW(compare_to_truth(r, {{2, about_z(0.1)}, {2, about_z(0.2)}}), InvalidInput);    // twice
  Eigen::Quaterniond nan = Eigen::Quaterniond::Identity();
  nan.w() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(compare_to_truth(r, {{2, nan}}), InvalidInput);
  EXPECT_THROW(compare_to_truth(r, {{2, Eigen::Quaterniond(2, 0, 0, 0)}}), InvalidInput);
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
