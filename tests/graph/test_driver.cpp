// The driver shared by every method: id remapping, components, the anchor,
// views in no edge, bad input; checked with the spanning tree, whose answer on
// noise-free data is exact.
#include <gtest/gtest.h>

#include <random>

#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/random.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {
namespace {

RelativeRotation edge_between(ViewId a, ViewId b, const Eigen::Quaterniond& qa, const Eigen::Quaterniond& qb) {
  RelativeRotation e;
  e.from = a;
  e.to = b;
  e.rotation = (qa.conjugate() * qb).normalized();
  return e;
}

TEST(GraphDriver, NoiseFreeSpanningTreeKeepsArbitraryIdsAndFixesTheAnchor) {
  std::mt19937_64 rng(7);
  const std::vector<ViewId> ids = {-5, 1000000000000LL, 3, 42, 7, -123456789012LL};
  std::vector<Eigen::Quaterniond> truth;
  for (std::size_t k = 0; k < ids.size(); ++k) truth.push_back(uniform_rotation<double>(rng));
  ViewGraph g;
  for (std::size_t a = 0; a < ids.size(); ++a)
    for (std::size_t b = a + 1; b < ids.size(); ++b)
      if ((a + b) % 2 == 1 || b == a + 1) g.edges.push_back(edge_between(ids[a], ids[b], truth[a], truth[b]));
  GraphOptions o;
  o.anchor = 42;
  const GraphResult r = average_graph(g, "spanning-tree", o);
  ASSERT_EQ(r.rotations.size(), ids.size());
  ASSERT_EQ(r.components.size(), 1u);
  EXPECT_EQ(r.components[0].anchor, 42);
  const Eigen::Quaterniond anchor_truth = truth[3];
  for (const ViewRotation& v : r.rotations) {
    const auto k = std::find(ids.begin(), ids.end(), v.id) - ids.begin();
    ASSERT_LT(static_cast<std::size_t>(k), ids.size());
    // Gauge: R_i = R_anchor_true^T R_i_true.
    EXPECT_LT(geodesic_distance(v.rotation, Eigen::Quaterniond(anchor_truth.conjugate() * truth[k])), 1e-12) << v.id;
    EXPECT_GE(v.rotation.w(), 0.0);
  }
  for (double res : r.edge_residual_rad) EXPECT_LT(res, 1e-12);
  EXPECT_EQ(r.outlier_edges, 0u);
  EXPECT_LT(r.chordal_cost, 1e-20);
}

TEST(GraphDriver, ComponentsAndUnsolvedViewsAreReportedNotInvented) {
  std::mt19937_64 rng(8);
  std::vector<Eigen::Quaterniond> q;
  for (int k = 0; k < 6; ++k) q.push_back(uniform_rotation<double>(rng));
  ViewGraph g;
  g.views = {10, 11, 12, 20, 21, 99};
  g.edges = {edge_between(10, 11, q[0], q[1]), edge_between(12, 11, q[2], q[1]), edge_between(21, 20, q[4], q[3])};
  const GraphResult r = average_graph(g, "spanning-tree");
  ASSERT_EQ(r.components.size(), 2u);
  EXPECT_EQ(r.components[0].anchor, 10);
  EXPECT_EQ(r.components[1].anchor, 20);
  EXPECT_EQ(r.unsolved_views, std::vector<ViewId>{99});
  ASSERT_EQ(r.rotations.size(), 5u);
  EXPECT_FALSE(r.warnings.empty());
  for (std::size_t k = 0; k < r.rotations.size(); ++k) {
    if (r.rotations[k].id == 10 || r.rotations[k].id == 20) {
      EXPECT_LT(geodesic_distance(r.rotations[k].rotation, Eigen::Quaterniond::Identity()), 1e-15);
    }
  }
  EXPECT_EQ(r.component_of[3], 1u);  // id 20
}

TEST(GraphDriver, BadInputIsRefusedWithWhere) {
  ViewGraph g;
  g.source = "g.g2o";
  EXPECT_THROW(average_graph(g, "spanning-tree"), InvalidInput);  // no edges
  RelativeRotation e;
  e.from = e.to = 3;
  e.line = 17;
  g.edges = {e};
  try {
    average_graph(g, "spanning-tree");
    FAIL();
  } catch (const InvalidInput& x) {
    EXPECT_NE(std::string(x.what()).find("g.g2o:17"), std::string::npos) << x.what();
  }
  g.edges[0].to = 4;
  g.edges[0].information(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(average_graph(g, "spanning-tree"), InvalidInput);
  g.edges[0].information.setIdentity();
  g.views = {3, 5};
  EXPECT_THROW(average_graph(g, "spanning-tree"), InvalidInput);  // view 4 undeclared
  g.views.clear();
  GraphOptions o;
  o.anchor = 77;
  EXPECT_THROW(average_graph(g, "spanning-tree", o), InvalidInput);
  EXPECT_THROW(average_graph(g, "no-such-method"), InvalidInput);
}

TEST(GraphDriver, ChordalWeightFollowsSeSync) {
  RelativeRotation e;
  e.information = 4.0 * Eigen::Matrix3d::Identity();
  // kappa = 3 / (2 tr(Omega_g2o^-1)), Omega_g2o = 4 * information.
  EXPECT_DOUBLE_EQ(chordal_weight(e), 3.0 / (2.0 * 3.0 / 16.0));
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
