// Every entry of graph_methods(), over every topology and invariance:
// noise-free recovery to 1e-9 rad (path, tree, cycle, cycle with chords,
// complete, Erdos-Renyi, antipodal quaternions and 180-degree relative
// rotations, two components, non-contiguous ids), gauge invariance, edge
// reversal invariance and id relabeling invariance on noisy graphs.
//
// A method whose solver is still a stub (it throws "not implemented yet") is
// skipped with a message naming it; every implemented method runs.
#include <gtest/gtest.h>

#include <string>

#include "graph_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/graph/evaluate.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {
namespace {

using namespace rotkit_test;

// Runs `method` on `graph`; false (and a note) when the method is a stub.
bool run(const GraphMethod& method, const ViewGraph& graph, GraphResult& out, const GraphOptions& options = {}) {
  try {
    out = method.run(graph, options);
    return true;
  } catch (const Error& e) {
    if (std::string(e.what()).find("not implemented yet") == std::string::npos) throw;
    return false;
  }
}

#define ROTKIT_RUN_OR_NOTE(method, graph, out, options)                                         \
  if (!run(method, graph, out, options)) {                                                      \
    std::printf("[ note     ] %s: not implemented yet on this branch, skipped\n", method.name); \
    continue;                                                                                   \
  }

struct Topology {
  std::string name;
  PlantedGraph graph;
};

std::vector<Topology> noise_free_topologies() {
  std::mt19937_64 rng(21);
  std::vector<Topology> t;
  t.push_back({"path", planted_graph(path_pairs(12), contiguous_ids(12), 0.0, rng)});
  t.push_back({"tree", planted_graph(tree_pairs(25, rng), contiguous_ids(25), 0.0, rng)});
  t.push_back({"cycle", planted_graph(cycle_pairs(20), contiguous_ids(20), 0.0, rng)});
  t.push_back({"cycle with chords", planted_graph(cycle_with_chords_pairs(40, 30, rng), contiguous_ids(40), 0.0, rng)});
  t.push_back({"complete", planted_graph(complete_pairs(10), contiguous_ids(10), 0.0, rng)});
  t.push_back({"erdos-renyi", planted_graph(erdos_renyi_pairs(60, 0.15, rng), contiguous_ids(60), 0.0, rng)});
  t.push_back({"erdos-renyi 150 views", planted_graph(erdos_renyi_pairs(150, 0.05, rng), contiguous_ids(150), 0.0, rng)});
  t.push_back({"non-contiguous ids",
               planted_graph(cycle_with_chords_pairs(8, 6, rng),
                             {-9000000000000LL, -3, 0, 17, 18, 4096, 123456789012345LL, 77}, 0.0, rng)});
  {
    // 180-degree relative rotations and antipodal quaternions: views in pairs
    // R_{2k+1} = R_{2k} Rx(pi) (the edge between them is a half turn), every
    // other edge's quaternion stored with w < 0.
    PlantedGraph g;
    std::vector<Eigen::Quaterniond> q;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Quaterniond base = uniform_rotation<double>(rng);
      q.push_back(base);
      q.push_back(base * Eigen::Quaterniond(Eigen::AngleAxisd(3.141592653589793, Eigen::Vector3d::UnitX())));
    }
    const Pairs pairs = cycle_with_chords_pairs(16, 10, rng);
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      RelativeRotation e = planted_edge(pairs[k].first, pairs[k].second, q[pairs[k].first], q[pairs[k].second]);
      if (e.rotation.w() > 0 || k % 2 == 0) e.rotation.coeffs() = -e.rotation.coeffs();
      g.graph.edges.push_back(e);
    }
    for (int k = 0; k < 16; k += 2) {  // the half turns themselves
      RelativeRotation e = planted_edge(k, k + 1, q[k], q[k + 1]);
      e.rotation.coeffs() = -e.rotation.coeffs();
      g.graph.edges.push_back(e);
    }
    for (int k = 0; k < 16; ++k) g.truth.push_back({k, q[k]});
    t.push_back({"antipodal and half turns", g});
  }
  {
    PlantedGraph a = planted_graph(cycle_with_chords_pairs(10, 5, rng), contiguous_ids(10), 0.0, rng);
    const PlantedGraph b = planted_graph(complete_pairs(5), {50, 51, 52, 53, 54}, 0.0, rng);
    for (const RelativeRotation& e : b.graph.edges) a.graph.edges.push_back(e);
    for (const ViewRotation& v : b.truth) a.truth.push_back(v);
    t.push_back({"two components", a});
  }
  return t;
}

TEST(GraphRegistry, EveryMethodRecoversNoiseFreeGraphs) {
  const std::vector<Topology> topologies = noise_free_topologies();
  for (const GraphMethod& method : graph_methods()) {
    for (const Topology& t : topologies) {
      GraphResult r;
      ROTKIT_RUN_OR_NOTE(method, t.graph.graph, r, GraphOptions{});
      EXPECT_EQ(r.method, method.name);
      EXPECT_EQ(r.rotations.size(), t.graph.truth.size()) << method.name << " on " << t.name;
      EXPECT_LT(max_error_in_anchor_gauge(r, t.graph.truth), 1e-9) << method.name << " on " << t.name;
      for (double res : r.edge_residual_rad) EXPECT_LT(res, 1e-9) << method.name << " on " << t.name;
      EXPECT_EQ(r.outlier_edges, 0u) << method.name << " on " << t.name;
      EXPECT_TRUE(r.converged) << method.name << " on " << t.name;
      // Errors of 1e-9 rad on every edge would cost about 2e-18 kappa per edge.
      EXPECT_LT(r.chordal_cost, 1e-12) << method.name << " on " << t.name;
      if (t.name == "two components") EXPECT_EQ(r.components.size(), 2u) << method.name;
      else EXPECT_EQ(r.components.size(), 1u) << method.name << " on " << t.name;
    }
  }
}

// A noisy graph (3 degrees), anisotropic information, on n views.
PlantedGraph noisy_graph(int n, std::mt19937_64& rng) {
  PlantedGraph g = planted_graph(erdos_renyi_pairs(n, 0.2, rng), contiguous_ids(n), 3.0 * 3.141592653589793 / 180, rng);
  std::uniform_real_distribution<double> u(0.5, 2.0), entry(-1.0, 1.0);
  for (RelativeRotation& e : g.graph.edges) {
    Eigen::Matrix3d a;
    for (int k = 0; k < 9; ++k) a(k / 3, k % 3) = entry(rng);
    e.information = (a * a.transpose() + u(rng) * Eigen::Matrix3d::Identity()) * 100.0;
  }
  return g;
}

// How close two answers of the same problem must agree: to rounding for the
// closed forms, to a convergence tolerance for the iterative methods (two
// runs that visit the views in another order stop at slightly different
// points near the same optimum); a convention error costs the noise level
// (3 degrees, 0.05 rad), thousands of times more.
double invariance_tolerance(const GraphMethod& method) { return method.iterative ? 1e-5 : 1e-7; }

double max_difference(const GraphResult& a, const GraphResult& b) {
  double worst = 0;
  for (std::size_t k = 0; k < a.rotations.size(); ++k) {
    worst = std::max(worst, geodesic_distance(a.rotations[k].rotation, b.rotations.at(k).rotation));
  }
  return worst;
}

TEST(GraphRegistry, GaugeInvariance) {
  for (const GraphMethod& method : graph_methods()) {
    // The same noise draws on truth R_i and on G R_i.
    std::mt19937_64 rng_a(31);
    const PlantedGraph a = noisy_graph(40, rng_a);
    PlantedGraph b = a;
    std::mt19937_64 rng(32);
    const Eigen::Quaterniond G = uniform_rotation<double>(rng);
    // Rebuild b's edges from G R_i: R_ij = (G R_i)^T (G R_j) exp(e), the same e.
    for (std::size_t k = 0; k < b.graph.edges.size(); ++k) {
      RelativeRotation& e = b.graph.edges[k];
      const Eigen::Quaterniond qi = G * a.truth[static_cast<std::size_t>(e.from)].rotation;
      const Eigen::Quaterniond qj = G * a.truth[static_cast<std::size_t>(e.to)].rotation;
      const Eigen::Quaterniond noise = (a.truth[static_cast<std::size_t>(e.from)].rotation.conjugate() *
                                        a.truth[static_cast<std::size_t>(e.to)].rotation)
                                           .conjugate() *
                                       a.graph.edges[k].rotation;
      e.rotation = (qi.conjugate() * qj * noise).normalized();
    }
    for (ViewRotation& v : b.truth) v.rotation = G * v.rotation;
    GraphResult ra, rb;
    ROTKIT_RUN_OR_NOTE(method, a.graph, ra, GraphOptions{});
    ASSERT_TRUE(run(method, b.graph, rb));
    const double tolerance = invariance_tolerance(method);
    EXPECT_LT(max_difference(ra, rb), tolerance) << method.name;
    const GraphErrors ea = compare_to_truth(ra, a.truth), eb = compare_to_truth(rb, b.truth);
    EXPECT_NEAR(ea.mean_rad, eb.mean_rad, tolerance) << method.name;
    EXPECT_NEAR(ea.max_rad, eb.max_rad, tolerance) << method.name;
    EXPECT_LT(ea.max_rad, 0.5) << method.name;  // 3 degree noise: an answer, not garbage
  }
}

TEST(GraphRegistry, EdgeReversalInvariance) {
  for (const GraphMethod& method : graph_methods()) {
    std::mt19937_64 rng(41);
    const PlantedGraph g = noisy_graph(40, rng);
    ViewGraph reversed = g.graph;
    for (std::size_t k = 0; k < reversed.edges.size(); k += 2) {
      // (i, j, R_ij, Omega) -> (j, i, R_ij^T, R_ij Omega R_ij^T): R_ji exp(e')
      // = (R_ij exp(e))^T = R_ji exp(-R_ij e), so e' = -R_ij e.
      RelativeRotation& e = reversed.edges[k];
      const Eigen::Matrix3d R = e.rotation.toRotationMatrix();
      std::swap(e.from, e.to);
      e.rotation = e.rotation.conjugate();
      e.information = R * e.information * R.transpose();
      e.information = 0.5 * (e.information + e.information.transpose()).eval();
    }
    GraphResult a, b;
    ROTKIT_RUN_OR_NOTE(method, g.graph, a, GraphOptions{});
    ASSERT_TRUE(run(method, reversed, b));
    EXPECT_LT(max_difference(a, b), invariance_tolerance(method)) << method.name;
    for (std::size_t k = 0; k < a.edge_residual_rad.size(); ++k) {
      EXPECT_NEAR(a.edge_residual_rad[k], b.edge_residual_rad[k], 2 * invariance_tolerance(method))
          << method.name << " edge " << k;
    }
  }
}

TEST(GraphRegistry, IdRelabelingInvariance) {
  for (const GraphMethod& method : graph_methods()) {
    std::mt19937_64 rng(51);
    const PlantedGraph g = noisy_graph(40, rng);
    // A non-monotone relabeling to large, negative, scattered ids.
    auto relabel = [](ViewId id) { return (id % 2 == 0 ? -1 : 1) * (1000003LL * (41 - id)) + 7; };
    ViewGraph h = g.graph;
    for (RelativeRotation& e : h.edges) {
      e.from = relabel(e.from);
      e.to = relabel(e.to);
    }
    GraphOptions oa, ob;
    oa.anchor = 5;
    ob.anchor = relabel(5);
    GraphResult a, b;
    ROTKIT_RUN_OR_NOTE(method, g.graph, a, oa);
    ASSERT_TRUE(run(method, h, b, ob));
    ASSERT_EQ(a.rotations.size(), b.rotations.size());
    double worst = 0;
    for (const ViewRotation& v : a.rotations) {
      const auto it = std::find_if(b.rotations.begin(), b.rotations.end(),
                                   [&](const ViewRotation& w) { return w.id == relabel(v.id); });
      ASSERT_NE(it, b.rotations.end());
      worst = std::max(worst, geodesic_distance(v.rotation, it->rotation));
    }
    EXPECT_LT(worst, invariance_tolerance(method)) << method.name;
    EXPECT_NEAR(a.chordal_cost, b.chordal_cost, 1e-6 * (1 + a.chordal_cost)) << method.name;
  }
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
