// `rotkit bench graph` (bench/graph) at small size: the synthetic graphs hold
// what they claim (exact edges, outlier counts, topologies, seeds), the
// runner catches failures instead of aborting, the Ceres peer converges to
// the truth of a noise-free graph from a perturbed start, every method of
// the registry is run, and the command writes its report and only it.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rotkit/bench/graph_bench.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/random.h"
#include "rotkit/core/types.h"
#include "rotkit/graph/methods.h"
#include "scratch.h"

#ifdef ROTKIT_BENCH_PATH
#include <dirent.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#endif

namespace {

using rotkit::RelativeRotation;
using rotkit::ViewId;
using rotkit::ViewRotation;
using rotkit::bench::GraphTopology;
using rotkit::bench::OutlierKind;
using rotkit::bench::SyntheticGraph;
using rotkit::bench::SyntheticGraphSpec;

// The angle between an edge's measurement and R_i^T R_j of the truth
// (radians), computed here from the definition.
double edge_error(const SyntheticGraph& g, const RelativeRotation& e) {
  const Eigen::Quaterniond exact =
      g.truth[static_cast<std::size_t>(e.from)].rotation.conjugate() * g.truth[static_cast<std::size_t>(e.to)].rotation;
  return rotkit::geodesic_distance(exact, e.rotation);
}

SyntheticGraphSpec spec(GraphTopology t, std::size_t n, double noise, double fraction = 0,
                        OutlierKind kind = OutlierKind::uniform) {
  SyntheticGraphSpec s;
  s.topology = t;
  s.views = n;
  s.noise_deg = noise;
  s.outlier_fraction = fraction;
  s.outliers = kind;
  s.seed = 7;
  return s;
}

TEST(GraphBenchSynthetic, NoiseFreeEdgesAreExactRelativeRotations) {
  for (GraphTopology t : {GraphTopology::erdos_renyi, GraphTopology::cycle_chords}) {
    const SyntheticGraph g = rotkit::bench::make_synthetic_graph(spec(t, 60, 0));
    ASSERT_EQ(g.truth.size(), 60u);
    EXPECT_LT(rotkit::geodesic_distance(g.truth[0].rotation, Eigen::Quaterniond::Identity()), 1e-15);
    for (const RelativeRotation& e : g.graph.edges) {
      EXPECT_NE(e.from, e.to);
      EXPECT_LT(edge_error(g, e), 1e-12) << to_string(t);
    }
  }
}

TEST(GraphBenchSynthetic, TopologiesHaveTheirEdges) {
  const SyntheticGraph cycle = rotkit::bench::make_synthetic_graph(spec(GraphTopology::cycle_chords, 50, 1));
  EXPECT_EQ(cycle.graph.edges.size(), 50u + 12u);  // the cycle plus n / 4 chords
  std::set<std::pair<ViewId, ViewId>> pairs;
  for (const RelativeRotation& e : cycle.graph.edges) pairs.emplace(std::min(e.from, e.to), std::max(e.from, e.to));
  EXPECT_EQ(pairs.size(), cycle.graph.edges.size()) << "distinct pairs";
  for (ViewId k = 0; k < 50; ++k) EXPECT_TRUE(pairs.count({std::min(k, (k + 1) % 50), std::max(k, (k + 1) % 50)}));

  // G(n, p): the edge count is binomial(n(n-1)/2, p); within 5 standard deviations.
  const SyntheticGraph er = rotkit::bench::make_synthetic_graph(spec(GraphTopology::erdos_renyi, 1000, 1));
  const double p = rotkit::bench::default_edge_probability(1000), all_pairs = 1000.0 * 999 / 2;
  EXPECT_EQ(p, 0.05);
  EXPECT_NEAR(static_cast<double>(er.graph.edges.size()), p * all_pairs, 5 * std::sqrt(all_pairs * p * (1 - p)));
  EXPECT_NEAR(rotkit::bench::default_edge_probability(10000), 20.0 / 9999, 1e-15);  // mean degree 20
  EXPECT_NEAR(rotkit::bench::default_edge_probability(50), 2 * std::log(50.0) / 50, 1e-15);  // connected w.h.p.
}

TEST(GraphBenchSynthetic, OutliersAreCountedMarkedAndOfTheirKind) {
  for (GraphTopology t : {GraphTopology::erdos_renyi, GraphTopology::cycle_chords}) {
    for (OutlierKind kind : {OutlierKind::uniform, OutlierKind::adversarial}) {
      const SyntheticGraph g = rotkit::bench::make_synthetic_graph(spec(t, 100, 1, 0.3, kind));
      const std::size_t m = g.graph.edges.size();
      ASSERT_EQ(g.outlier.size(), m);
      const auto outliers = static_cast<std::size_t>(std::count(g.outlier.begin(), g.outlier.end(), true));
      EXPECT_EQ(outliers, static_cast<std::size_t>(std::llround(0.3 * static_cast<double>(m))));
      std::size_t far_outliers = 0;
      for (std::size_t e = 0; e < m; ++e) {
        const double err = edge_error(g, g.graph.edges[e]);
        if (!g.outlier[e]) {
          EXPECT_LT(err, 6 * std::sqrt(3.0) * rotkit::kRadiansPerDegree);  // chi(3) tail: never at 1 deg
        } else {
          far_outliers += err > 0.2 ? 1 : 0;
        }
      }
      EXPECT_GT(far_outliers, outliers * 9 / 10) << "outliers are far from the truth";
      const rotkit::ViewGraph inliers = rotkit::bench::inlier_subgraph(g);
      EXPECT_EQ(inliers.edges.size(), m - outliers);
    }
  }
}

// Adversarial outliers agree with one another: without noise, around a
// triangle of outlier edges the composition is the identity (they come from
// one wrong set of rotations); uniform ones do not.
TEST(GraphBenchSynthetic, AdversarialOutliersAreMutuallyConsistent) {
  auto closed_triangles = [](const SyntheticGraph& g) {
    std::map<std::pair<ViewId, ViewId>, Eigen::Quaterniond> outlier_edge;
    for (std::size_t e = 0; e < g.graph.edges.size(); ++e) {
      if (!g.outlier[e]) continue;
      const RelativeRotation& r = g.graph.edges[e];
      outlier_edge[{r.from, r.to}] = r.rotation;
      outlier_edge[{r.to, r.from}] = r.rotation.conjugate();
    }
    int triangles = 0, closed = 0;
    for (const auto& [ab, q_ab] : outlier_edge) {
      for (const auto& [bc, q_bc] : outlier_edge) {
        if (bc.first != ab.second || bc.second == ab.first) continue;
        const auto ca = outlier_edge.find({bc.second, ab.first});
        if (ca == outlier_edge.end()) continue;
        ++triangles;
        closed += rotkit::geodesic_distance(Eigen::Quaterniond((q_ab * q_bc * ca->second).normalized()),
                                            Eigen::Quaterniond::Identity()) < 1e-9;
      }
    }
    return std::make_pair(triangles, closed);
  };
  SyntheticGraphSpec s = spec(GraphTopology::erdos_renyi, 40, 0, 0.5, OutlierKind::adversarial);
  s.edge_probability = 0.5;  // dense enough for triangles of outlier edges
  const auto [triangles, closed] = closed_triangles(rotkit::bench::make_synthetic_graph(s));
  ASSERT_GT(triangles, 0);
  EXPECT_EQ(closed, triangles);
  s.outliers = OutlierKind::uniform;
  const auto [uniform_triangles, uniform_closed] = closed_triangles(rotkit::bench::make_synthetic_graph(s));
  ASSERT_GT(uniform_triangles, 0);
  EXPECT_EQ(uniform_closed, 0);
}

TEST(GraphBenchSynthetic, SameSeedSameGraphAndBadSpecsRefused) {
  const SyntheticGraphSpec s = spec(GraphTopology::cycle_chords, 30, 2, 0.2, OutlierKind::adversarial);
  const SyntheticGraph a = rotkit::bench::make_synthetic_graph(s), b = rotkit::bench::make_synthetic_graph(s);
  ASSERT_EQ(a.graph.edges.size(), b.graph.edges.size());
  for (std::size_t e = 0; e < a.graph.edges.size(); ++e) {
    EXPECT_EQ(a.graph.edges[e].from, b.graph.edges[e].from);
    EXPECT_EQ(a.graph.edges[e].rotation.coeffs(), b.graph.edges[e].rotation.coeffs());
  }
  SyntheticGraphSpec bad = s;
  bad.views = 2;
  EXPECT_THROW(rotkit::bench::make_synthetic_graph(bad), rotkit::InvalidInput);
  bad = s;
  bad.outlier_fraction = 1;
  EXPECT_THROW(rotkit::bench::make_synthetic_graph(bad), rotkit::InvalidInput);
  bad = s;
  bad.noise_deg = std::nan("");
  EXPECT_THROW(rotkit::bench::make_synthetic_graph(bad), rotkit::InvalidInput);
}

TEST(GraphBenchRun, SpanningTreeRecoversANoiseFreeGraph) {
  const SyntheticGraph g = rotkit::bench::make_synthetic_graph(spec(GraphTopology::erdos_renyi, 80, 0));
  const rotkit::bench::MethodRun run = rotkit::bench::run_graph_method("spanning-tree", g.graph, &g.truth, 2);
  ASSERT_TRUE(run.ok) << run.failure;
  EXPECT_EQ(run.views, 80u);
  EXPECT_EQ(run.components, 1u);
  EXPECT_LT(run.median_residual_deg, 1e-9);
  EXPECT_EQ(run.share_residual_under_5deg, 1.0);
  EXPECT_LT(run.chordal_cost, 1e-12 * run.views);
  EXPECT_GE(run.seconds, 0.0);
}

TEST(GraphBenchRun, AFailingMethodIsReportedNotThrown) {
  SyntheticGraph g = rotkit::bench::make_synthetic_graph(spec(GraphTopology::erdos_renyi, 20, 1));
  g.graph.edges[3].rotation.coeffs() << std::nan(""), 0, 0, 1;  // bad input: the driver refuses it
  for (const rotkit::graph::GraphMethod& m : rotkit::graph::graph_methods()) {
    const rotkit::bench::MethodRun run = rotkit::bench::run_graph_method(m.name, g.graph, &g.truth, 1);
    EXPECT_FALSE(run.ok) << m.name;
    EXPECT_FALSE(run.failure.empty()) << m.name;
  }
  rotkit::graph::GraphResult init;
  const rotkit::bench::MethodRun peer = rotkit::bench::run_ceres_peer(g.graph, init, &g.truth, 1);
  EXPECT_FALSE(peer.ok);
  EXPECT_NE(peer.failure.find("initialization"), std::string::npos) << peer.failure;
}

// From a start 20 degrees off on every view but the anchor, the peer reaches
// the exact answer of a noise-free graph (every edge residual ~0) and keeps
// the anchor where it was.
TEST(GraphBenchPeer, ConvergesOnANoiseFreeGraphFromAPerturbedStart) {
  SyntheticGraph g = rotkit::bench::make_synthetic_graph(spec(GraphTopology::cycle_chords, 40, 0));
  for (RelativeRotation& e : g.graph.edges) e.information = Eigen::Matrix3d::Identity();
  rotkit::graph::GraphResult init;
  std::mt19937_64 rng(3);
  for (const ViewRotation& v : g.truth) {
    init.rotations.push_back(
        {v.id, v.id == 0 ? v.rotation : rotkit::perturb_gaussian(v.rotation, 20 * rotkit::kRadiansPerDegree, rng)});
    init.component_of.push_back(0);
  }
  rotkit::graph::GraphComponent component;
  component.anchor = 0;
  component.views = g.truth.size();
  init.components.push_back(component);
  const rotkit::bench::MethodRun peer = rotkit::bench::run_ceres_peer(g.graph, init, nullptr, 1);
  ASSERT_TRUE(peer.ok) << peer.failure;
  EXPECT_TRUE(peer.converged);
  EXPECT_LT(peer.median_residual_deg, 1e-6);
  EXPECT_EQ(peer.share_residual_under_5deg, 1.0);
  EXPECT_LT(peer.chordal_cost, 1e-12);
  EXPECT_EQ(peer.views, 40u);
}

TEST(GraphBenchReport, SesyncMatchIsRelative1e8) {
  EXPECT_TRUE(rotkit::bench::matches_sesync_cost(885.36270059, 885.36270059));
  EXPECT_TRUE(rotkit::bench::matches_sesync_cost(885.36270059 * (1 + 0.9e-8), 885.36270059));
  EXPECT_FALSE(rotkit::bench::matches_sesync_cost(885.36270059 * (1 + 1.1e-8), 885.36270059));
  EXPECT_FALSE(rotkit::bench::matches_sesync_cost(std::nan(""), 1.0));
}

// Every method of the registry gets a record in every cell (whether it ran
// or failed), with the peer; the report names each and carries the bound row.
TEST(GraphBenchSuite, EveryRegistryMethodInEveryCell) {
  rotkit::bench::GraphBenchOptions o;
  o.quick = true;
  o.real_data = false;
  o.sweeps = {"noise-free"};  // two cells, one per topology: seconds
  const rotkit::bench::GraphBenchResults results = rotkit::bench::measure_graph_bench(o);
  std::vector<std::string> registry;
  for (const auto& m : rotkit::graph::graph_methods()) registry.push_back(m.name);
  EXPECT_EQ(results.methods, registry);
  std::map<std::string, int> per_method;
  for (const auto& r : results.synthetic) {
    ++per_method[r.method];
    EXPECT_EQ(r.trials, 1);
    EXPECT_EQ(r.sweep, "noise-free");
    if (r.failures == r.trials) {
      EXPECT_FALSE(r.failure.empty()) << r.method;
    }
  }
  ASSERT_EQ(per_method.size(), registry.size() + 1);  // and the peer
  const int cells = per_method[rotkit::bench::kCeresPeerName];
  EXPECT_EQ(cells, 2);
  for (const std::string& m : registry) EXPECT_EQ(per_method[m], cells) << m;
  const std::string md = rotkit::bench::graph_markdown(results, {}, "test");
  for (const std::string& m : registry) EXPECT_NE(md.find("| " + m + " |"), std::string::npos) << m;
  EXPECT_NE(md.find("Cramer-Rao bound"), std::string::npos);
  const std::string json = rotkit::bench::graph_results_json(results);
  EXPECT_EQ(json.front(), '{');
  EXPECT_NE(json.find("\"crb_rms_deg\": "), std::string::npos);
}

TEST(GraphBenchSuite, UnknownMethodIsRefusedAndAbsentDataSkipped) {
  rotkit::bench::GraphBenchOptions o;
  o.methods = {"no-such-method"};
  EXPECT_THROW(rotkit::bench::measure_graph_bench(o), rotkit::InvalidInput);
  o.methods = {};
  o.sweeps = {"no-such-sweep"};
  EXPECT_THROW(rotkit::bench::measure_graph_bench(o), rotkit::InvalidInput);
  o.sweeps = {};
  o.methods = {"spanning-tree"};
  o.quick = true;
  o.synthetic = false;
  o.shared_data = "/nonexistent/shared-data";
  std::vector<std::string> messages;
  o.message = [&](const std::string& m) { messages.push_back(m); };
  const rotkit::bench::GraphBenchResults results = rotkit::bench::measure_graph_bench(o);
  ASSERT_FALSE(results.datasets.empty());
  for (const auto& d : results.datasets) {
    EXPECT_FALSE(d.present);
    EXPECT_NE(d.skipped.find("absent"), std::string::npos);
  }
  EXPECT_EQ(messages.size(), results.datasets.size());
  EXPECT_NE(rotkit::bench::graph_markdown(results, {}, "test").find("skipped: "), std::string::npos);
}

// The real small graphs, where present: the spanning tree and the peer run
// on each; smallGrid3D carries SE-Sync's optimal cost, which no iterate can
// beat (the peer's chordal cost is above it).
TEST(GraphBenchSuite, SmallRealGraphsWherePresent) {
  const std::string shared = ROTKIT_SHARED_DATA_DIR;
  struct stat st {};
  if (::stat((shared + "/pose-graphs/smallGrid3D.g2o").c_str(), &st) != 0) {
    GTEST_SKIP() << shared << "/pose-graphs/smallGrid3D.g2o is absent";
  }
  rotkit::bench::GraphBenchOptions o;
  o.quick = true;
  o.synthetic = false;
  o.methods = {"spanning-tree"};
  o.shared_data = shared;
  const rotkit::bench::GraphBenchResults results = rotkit::bench::measure_graph_bench(o);
  bool grid = false;
  for (const auto& d : results.datasets) {
    if (!d.present) continue;
    ASSERT_TRUE(d.skipped.empty()) << d.name << ": " << d.skipped;
    ASSERT_EQ(d.runs.size(), 1u);
    EXPECT_TRUE(d.runs[0].ok) << d.name << ": " << d.runs[0].failure;
    ASSERT_TRUE(d.peer.has_value());
    EXPECT_TRUE(d.peer->ok) << d.name << ": " << d.peer->failure;
    if (d.name == "smallGrid3D") {
      grid = true;
      EXPECT_EQ(d.views, 125u);
      EXPECT_EQ(d.edges, 297u);
      ASSERT_TRUE(d.sesync.has_value());
      EXPECT_GT(d.peer->chordal_cost, d.sesync->optimal_cost * (1 - 1e-8));
      EXPECT_LT(d.peer->chordal_cost, d.runs[0].chordal_cost) << "the peer improves on its start";
    }
  }
  EXPECT_TRUE(grid);
}

#ifdef ROTKIT_BENCH_PATH
std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::set<std::string> directory_entries(const std::string& dir) {
  std::set<std::string> out;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (const dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (name != "." && name != "..") out.insert(name);
    }
    ::closedir(d);
  }
  return out;
}

struct BenchRun {
  int exit_code = -1;
  std::string out, err;
};

// Runs rotkit-bench ARGS (ARGS as the shell reads them).
BenchRun run_bench(const std::string& args) {
  const std::string cmd = std::string("'") + ROTKIT_BENCH_PATH + "' " + args;
  const std::string base = rotkit_test::scratch_path("graph_bench");
  const int status = std::system((cmd + " > '" + base + ".out' 2> '" + base + ".err'").c_str());
  BenchRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(base + ".out");
  r.err = read_file(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

TEST(GraphBenchCli, WritesTheReportIntoTheNamedFolderOnly) {
  const std::string dir = rotkit_test::scratch_path("graph_bench_out");
  std::system(("rm -rf '" + dir + "'").c_str());
  const auto r = run_bench("graph --quick --max-views 100 --methods spanning-tree --no-real-data --no-plots "
                           "--no-progress --out '" + dir + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("graph bench (quick"), std::string::npos) << r.out;
  EXPECT_EQ(directory_entries(dir), (std::set<std::string>{"graph.md", "graph_results.json"}));
  const std::string md = read_file(dir + "/graph.md");
  EXPECT_NE(md.find("rotkit bench graph --quick"), std::string::npos);
  EXPECT_NE(md.find("| spanning-tree |"), std::string::npos);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST(GraphBenchCli, BadUsageExits2) {
  auto r = run_bench("graph --quick");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  r = run_bench("graph --out /tmp/never-written-rotkit --methods bogus --no-progress");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("spanning-tree"), std::string::npos) << r.err;  // the error names the registry
  r = run_bench("graph --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--quick"), std::string::npos);
}
#endif

}  // namespace
