// generate_rotation_graph (synthetic.h): topologies (random tree plus random
// edges, Erdos-Renyi G(n, p) and G(n, M), cycles with chords), edge counts
// and connectivity, noise statistics against closed forms and an independent
// numerical integral, uniform and adversarial outliers, ids, seeds, and the
// truth file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <unordered_map>

#include "data_test_util.h"
#include "rotkit/core/core.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/synthetic.h"

using namespace rotkit;
using namespace rotkit::data;
using rotkit_data_test::angle_between;

namespace {

using rotkit_data_test::kPi;

// Components by union-find over view ids, written here independently of the generator's.
std::size_t components_of(const ViewGraph& g, std::size_t edge_count) {
  std::unordered_map<ViewId, ViewId> parent;
  for (ViewId v : g.views) parent[v] = v;
  std::function<ViewId(ViewId)> find = [&](ViewId x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  std::size_t components = g.views.size();
  for (std::size_t k = 0; k < edge_count; ++k) {
    const ViewId a = find(g.edges[k].from), b = find(g.edges[k].to);
    if (a != b) parent[a] = b, --components;
  }
  return components;
}

std::map<ViewId, Eigen::Quaterniond> truth_by_id(const RotationGraph& g) {
  std::map<ViewId, Eigen::Quaterniond> t;
  for (const ViewRotation& v : g.truth) t[v.id] = v.rotation;
  return t;
}

// Residual angles of the inlier (outliers: true) edges against the truth.
std::vector<double> residuals(const RotationGraph& g, bool outliers) {
  const auto t = truth_by_id(g);
  std::vector<double> out;
  for (std::size_t k = 0; k < g.graph.edges.size(); ++k) {
    if (g.outlier[k] != outliers) continue;
    const auto& e = g.graph.edges[k];
    out.push_back(angle_between(e.rotation, between(t.at(e.from), t.at(e.to))));
  }
  return out;
}

double mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size()); }

void expect_simple(const ViewGraph& g, const std::string& what) {
  std::set<std::pair<ViewId, ViewId>> pairs;
  for (const auto& e : g.edges) {
    EXPECT_NE(e.from, e.to) << what;
    EXPECT_TRUE(pairs.emplace(std::min(e.from, e.to), std::max(e.from, e.to)).second) << what << ": parallel edge";
  }
  EXPECT_NO_THROW(check_view_graph(g)) << what;
}

}  // namespace

TEST(DataGraphGenerator, RandomTopologyIsATreePlusDistinctEdges) {
  RotationGraphOptions o;
  o.nodes = 500;
  o.edges = 3000;
  o.seed = 7;
  const RotationGraph g = generate_rotation_graph(o);
  ASSERT_EQ(g.graph.edges.size(), 3000u);
  ASSERT_EQ(g.graph.views.size(), 500u);
  expect_simple(g.graph, "random");
  // The first n - 1 edges alone (the tree) connect every view.
  EXPECT_EQ(components_of(g.graph, o.nodes - 1), 1u);
  EXPECT_EQ(g.components, 1u);
  // Almost every pair: rejection gives way to selection sampling, same properties.
  o.nodes = 60;
  o.edges = 60 * 59 / 2 - 3;
  const RotationGraph dense = generate_rotation_graph(o);
  EXPECT_EQ(dense.graph.edges.size(), o.edges);
  expect_simple(dense.graph, "dense");
  o.edges = 60 * 59 / 2 + 1;
  EXPECT_THROW(generate_rotation_graph(o), InvalidInput);
}

TEST(DataGraphGenerator, ErdosRenyiHasBinomialEdgesSpreadUniformly) {
  RotationGraphOptions o;
  o.topology = GraphTopology::erdos_renyi;
  o.nodes = 2000;
  o.edge_probability = 0.01;
  o.seed = 3;
  const RotationGraph g = generate_rotation_graph(o);
  const double pairs = 2000.0 * 1999.0 / 2;
  const double m = static_cast<double>(g.graph.edges.size());
  const double sd = std::sqrt(pairs * 0.01 * 0.99);
  EXPECT_LT(std::abs(m - 0.01 * pairs), 5 * sd) << m;
  expect_simple(g.graph, "G(n, p)");
  EXPECT_EQ(g.components, components_of(g.graph, g.graph.edges.size()));
  // Uniform over the pairs: the share with both ends in the first half, and
  // the share of index gaps up to n/10, against their exact pair counts
  // (a skipping error would bias both).
  std::size_t first_half = 0, near = 0;
  for (const auto& e : g.graph.edges) {
    first_half += e.from < 1000 && e.to < 1000;
    near += std::abs(e.from - e.to) <= 200;
  }
  const double p_half = (1000.0 * 999.0 / 2) / pairs;
  double near_pairs = 0;
  for (int d = 1; d <= 200; ++d) near_pairs += 2000 - d;
  const double p_near = near_pairs / pairs;
  EXPECT_NEAR(first_half / m, p_half, 5 * std::sqrt(p_half * (1 - p_half) / m));
  EXPECT_NEAR(near / m, p_near, 5 * std::sqrt(p_near * (1 - p_near) / m));

  // G(n, M): exactly M.
  o.edge_probability = std::numeric_limits<double>::quiet_NaN();
  o.edges = 5000;
  const RotationGraph gm = generate_rotation_graph(o);
  EXPECT_EQ(gm.graph.edges.size(), 5000u);
  expect_simple(gm.graph, "G(n, M)");

  // Sparse: disconnected, isolated views declared; the components as counted here.
  o.nodes = 1000;
  o.edges = 0;
  o.edge_probability = 0.001;  // mean degree 1
  const RotationGraph sparse = generate_rotation_graph(o);
  EXPECT_GT(sparse.components, 10u);
  EXPECT_EQ(sparse.components, components_of(sparse.graph, sparse.graph.edges.size()));
  EXPECT_EQ(sparse.graph.views.size(), 1000u);

  // The benchmark's large case (n = 10,000, about 250,000 edges): O(n + m).
  o.nodes = 10000;
  o.edge_probability = 0.005;
  const RotationGraph big = generate_rotation_graph(o);
  const double big_pairs = 10000.0 * 9999.0 / 2;
  EXPECT_LT(std::abs(static_cast<double>(big.graph.edges.size()) - 0.005 * big_pairs),
            5 * std::sqrt(big_pairs * 0.005));
  EXPECT_EQ(big.components, 1u);

  o.edge_probability = 1;  // the complete graph
  o.nodes = 30;
  EXPECT_EQ(generate_rotation_graph(o).graph.edges.size(), 435u);
  for (double bad : {-0.1, 1.5}) {
    o.edge_probability = bad;
    EXPECT_THROW(generate_rotation_graph(o), InvalidInput);
  }
  o.edge_probability = 0.5;
  o.edges = 10;
  EXPECT_THROW(generate_rotation_graph(o), InvalidInput);  // p or M, not both
}

TEST(DataGraphGenerator, CycleWithChords) {
  RotationGraphOptions o;
  o.topology = GraphTopology::cycle;
  o.nodes = 50;
  o.chords = 25;
  o.seed = 9;
  const RotationGraph g = generate_rotation_graph(o);
  ASSERT_EQ(g.graph.edges.size(), 75u);
  expect_simple(g.graph, "cycle");
  for (std::size_t k = 0; k < 50; ++k) {
    EXPECT_EQ(g.graph.edges[k].from, static_cast<ViewId>(k));
    EXPECT_EQ(g.graph.edges[k].to, static_cast<ViewId>((k + 1) % 50));
  }
  for (std::size_t k = 50; k < 75; ++k) {
    const ViewId gap = std::abs(g.graph.edges[k].from - g.graph.edges[k].to);
    EXPECT_TRUE(gap != 1 && gap != 49) << "a chord on the cycle";
  }
  EXPECT_EQ(components_of(g.graph, 49), 1u);  // the cycle's path alone connects
  o.chords = 50 * 49 / 2 - 50;                // every other pair
  EXPECT_EQ(generate_rotation_graph(o).graph.edges.size(), 50u * 49u / 2u);
  o.chords += 1;
  EXPECT_THROW(generate_rotation_graph(o), InvalidInput);
  o.nodes = 2;
  o.chords = 0;
  EXPECT_THROW(generate_rotation_graph(o), InvalidInput);
}

// The residual angle of inlier edges: gaussian |e| with e ~ N(0, s^2 I) is
// Maxwell, mean 2 s sqrt(2 / pi); bounded is uniform on [0, S], mean S / 2;
// vmf on S^3 with kappa = 4 / s^2 has the half-angle density
// exp(kappa cos phi) sin^2 phi (Wood 1994), its mean angle integrated here.
TEST(DataGraphGenerator, InlierNoiseHasTheModelsMeanAngle) {
  auto vmf_mean_angle = [](double sigma) {
    const double kappa = 4 / (sigma * sigma);
    const int steps = 200000;  // Simpson on [0, pi]
    double num = 0, den = 0;
    for (int k = 0; k <= steps; ++k) {
      const double phi = kPi * k / steps;
      const double w = (k == 0 || k == steps) ? 1 : (k % 2 ? 4 : 2);
      const double f = std::exp(kappa * (std::cos(phi) - 1)) * std::sin(phi) * std::sin(phi);
      const double angle = 2 * std::min(phi, kPi - phi);
      num += w * f * angle;
      den += w * f;
    }
    return num / den;
  };
  struct Case {
    NoiseModel model;
    double noise_deg, expect_rad;
  } cases[] = {
      {NoiseModel::gaussian, 5, 2 * 5 * kRadiansPerDegree * std::sqrt(2 / kPi)},
      {NoiseModel::bounded, 10, 5 * kRadiansPerDegree},
      {NoiseModel::vmf, 20, vmf_mean_angle(20 * kRadiansPerDegree)},
      {NoiseModel::vmf, 2, vmf_mean_angle(2 * kRadiansPerDegree)},
      {NoiseModel::vmf, 60, vmf_mean_angle(60 * kRadiansPerDegree)},
  };
  for (const Case& c : cases) {
    RotationGraphOptions o;
    o.nodes = 2000;
    o.edges = 20000;
    o.noise = c.model;
    o.noise_deg = c.noise_deg;
    o.outlier_fraction = 0.1;
    o.seed = 5;
    const RotationGraph g = generate_rotation_graph(o);
    const std::vector<double> r = residuals(g, false);
    ASSERT_EQ(r.size(), 18000u);
    // 18,000 draws: the standard error is 0.3% (gaussian, vmf) to 0.4%
    // (bounded) of the mean.
    EXPECT_NEAR(mean(r) / c.expect_rad, 1.0, 0.012) << to_string(c.model) << " " << c.noise_deg;
    // The information is the inverse per-axis variance (bounded: (S/3)^2).
    const double s = (c.model == NoiseModel::bounded ? c.noise_deg / 3 : c.noise_deg) * kRadiansPerDegree;
    EXPECT_NEAR(g.graph.edges[0].information(1, 1) * s * s, 1.0, 1e-12);
    EXPECT_EQ(g.graph.edges[0].information(0, 1), 0.0);
  }
  // At 60 deg vmf is not the gaussian's Maxwell law any more: the reference
  // is the integral, not the small-noise limit.
  EXPECT_GT(std::abs(vmf_mean_angle(60 * kRadiansPerDegree) / (2 * 60 * kRadiansPerDegree * std::sqrt(2 / kPi)) - 1),
            0.02);
}

TEST(DataGraphGenerator, UniformOutliersAreHaarRandom) {
  RotationGraphOptions o;
  o.nodes = 1000;
  o.edges = 10000;
  o.noise_deg = 1;
  o.outlier_fraction = 0.4;
  o.seed = 11;
  const RotationGraph g = generate_rotation_graph(o);
  EXPECT_EQ(std::count(g.outlier.begin(), g.outlier.end(), true), 4000);
  // Haar: angle density (1 - cos theta) / pi, mean pi/2 + 2/pi (sd 0.72: SE 0.011).
  EXPECT_NEAR(mean(residuals(g, true)), kPi / 2 + 2 / kPi, 0.05);
}

// Adversarial outliers all come from one wrong assignment W: rebuilt from a
// spanning tree of the outlier edges, W explains every outlier edge exactly
// (noise 0), while the uniform ones agree with no assignment.
TEST(DataGraphGenerator, AdversarialOutliersAgreeWithOneWrongAssignment) {
  for (OutlierModel model : {OutlierModel::adversarial, OutlierModel::uniform}) {
    RotationGraphOptions o;
    o.topology = GraphTopology::erdos_renyi;
    o.nodes = 40;
    o.edge_probability = 1;  // complete: the outlier edges connect every view
    o.noise_deg = 0;
    o.outlier_fraction = 0.5;
    o.outliers = model;
    o.seed = 13;
    const RotationGraph g = generate_rotation_graph(o);
    std::map<ViewId, std::vector<std::size_t>> outlier_edges_at;
    for (std::size_t k = 0; k < g.graph.edges.size(); ++k) {
      if (!g.outlier[k]) continue;
      outlier_edges_at[g.graph.edges[k].from].push_back(k);
      outlier_edges_at[g.graph.edges[k].to].push_back(k);
    }
    std::map<ViewId, Eigen::Quaterniond> w = {{g.graph.views[0], Eigen::Quaterniond::Identity()}};
    std::vector<ViewId> stack = {g.graph.views[0]};
    while (!stack.empty()) {
      const ViewId v = stack.back();
      stack.pop_back();
      for (std::size_t k : outlier_edges_at[v]) {
        const auto& e = g.graph.edges[k];
        const bool forward = e.from == v;
        const ViewId u = forward ? e.to : e.from;
        if (w.count(u)) continue;
        // W_to = W_from R_ij.
        w[u] = forward ? Eigen::Quaterniond(w[v] * e.rotation) : Eigen::Quaterniond(w[v] * e.rotation.conjugate());
        stack.push_back(u);
      }
    }
    ASSERT_EQ(w.size(), 40u);
    std::size_t explained = 0, outliers = 0;
    for (std::size_t k = 0; k < g.graph.edges.size(); ++k) {
      if (!g.outlier[k]) continue;
      const auto& e = g.graph.edges[k];
      ++outliers;
      explained += angle_between(e.rotation, between(w[e.from], w[e.to])) < 1e-12;
    }
    EXPECT_EQ(outliers, 390u);  // round(0.5 * 780)
    if (model == OutlierModel::adversarial) {
      EXPECT_EQ(explained, outliers);
      // ... and they are outliers: far from the truth.
      const auto r = residuals(g, true);
      EXPECT_GT(*std::min_element(r.begin(), r.end()), 1e-6);
    } else {
      EXPECT_EQ(explained, 39u) << "only the spanning tree's own edges";
    }
    // Inliers are the truth exactly.
    const auto r = residuals(g, false);
    EXPECT_LT(*std::max_element(r.begin(), r.end()), 1e-14);
  }
}

TEST(DataGraphGenerator, IdsOffsetAndStrideAreKeptAndTheLowestIsTheIdentity) {
  RotationGraphOptions o;
  o.nodes = 30;
  o.id_offset = -1000;
  o.id_stride = -7;
  o.outlier_fraction = 0.2;
  o.outliers = OutlierModel::adversarial;
  const RotationGraph g = generate_rotation_graph(o);
  for (std::size_t k = 0; k < 30; ++k) {
    EXPECT_EQ(g.graph.views[k], -1000 - 7 * static_cast<ViewId>(k));
    EXPECT_EQ(g.truth[k].id, g.graph.views[k]);
  }
  const std::set<ViewId> views(g.graph.views.begin(), g.graph.views.end());
  for (const auto& e : g.graph.edges) EXPECT_TRUE(views.count(e.from) && views.count(e.to));
  EXPECT_EQ(g.truth.back().id, *views.begin());
  EXPECT_EQ(g.truth.back().rotation.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_NE(g.truth.front().rotation.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_NO_THROW(check_view_graph(g.graph));
  o.id_offset = std::numeric_limits<std::int64_t>::max() - 5;
  o.id_stride = 1;
  EXPECT_THROW(generate_rotation_graph(o), InvalidInput);  // id 2^63 + 23 does not fit
  o.id_offset = std::numeric_limits<std::int64_t>::min();
  o.id_stride = 3;
  EXPECT_NO_THROW(generate_rotation_graph(o));
  o.id_stride = 0;
  EXPECT_THROW(generate_rotation_graph(o), InvalidInput);
}

TEST(DataGraphGenerator, TheSeedReproducesTheGraph) {
  for (GraphTopology t : {GraphTopology::random, GraphTopology::erdos_renyi, GraphTopology::cycle}) {
    RotationGraphOptions o;
    o.topology = t;
    o.nodes = 200;
    o.chords = 100;
    if (t == GraphTopology::erdos_renyi) o.edge_probability = 0.05;
    o.noise = NoiseModel::vmf;
    o.noise_deg = 3;
    o.outlier_fraction = 0.25;
    o.outliers = OutlierModel::adversarial;
    o.seed = 77;
    const RotationGraph a = generate_rotation_graph(o), b = generate_rotation_graph(o);
    ASSERT_EQ(a.graph.edges.size(), b.graph.edges.size());
    for (std::size_t k = 0; k < a.graph.edges.size(); ++k) {
      EXPECT_EQ(a.graph.edges[k].from, b.graph.edges[k].from);
      EXPECT_EQ(a.graph.edges[k].to, b.graph.edges[k].to);
      EXPECT_EQ(a.graph.edges[k].rotation.coeffs(), b.graph.edges[k].rotation.coeffs());
    }
    EXPECT_EQ(a.outlier, b.outlier);
    o.seed = 78;
    const RotationGraph c = generate_rotation_graph(o);
    EXPECT_NE(c.graph.edges[0].rotation.coeffs(), a.graph.edges[0].rotation.coeffs()) << to_string(t);
  }
}

// The files: g2o read back is the generated graph; the truth file has every
// vertex and the outlier edges by id.
TEST(DataGraphGenerator, FilesHoldTheGraphAndItsTruth) {
  RotationGraphOptions o;
  o.topology = GraphTopology::cycle;
  o.nodes = 40;
  o.chords = 20;
  o.noise_deg = 2;
  o.outlier_fraction = 0.15;
  o.id_offset = 5;
  o.id_stride = 3;
  o.seed = 4;
  const RotationGraph g = generate_rotation_graph(o);
  std::ostringstream data, truth;
  write_rotation_graph(data, truth, o, g);
  const std::string path = rotkit_data_test::write_text("gen.g2o", data.str());
  const ViewGraph back = read_view_graph(path, "g2o");
  EXPECT_EQ(back.views, g.graph.views);
  ASSERT_EQ(back.edges.size(), g.graph.edges.size());
  for (std::size_t k = 0; k < back.edges.size(); ++k) {
    EXPECT_EQ(back.edges[k].from, g.graph.edges[k].from);
    EXPECT_LT(angle_between(back.edges[k].rotation, g.graph.edges[k].rotation), 4e-16);
    EXPECT_LT((back.edges[k].information - g.graph.edges[k].information).norm(), 1e-9);
  }
  const GroundTruth t = read_ground_truth(rotkit_data_test::write_text("gen.g2o.truth", truth.str()));
  const auto vertices = t.all("vertex");
  ASSERT_EQ(vertices.size(), 40u);
  for (std::size_t k = 0; k < 40; ++k) {
    EXPECT_EQ(vertices[k][0], static_cast<double>(g.truth[k].id));
    const Eigen::Quaterniond q(vertices[k][1], vertices[k][2], vertices[k][3], vertices[k][4]);
    EXPECT_LT(angle_between(q, g.truth[k].rotation), 1e-15);
  }
  const auto& outlier_ends = t.get("outlier_edges");
  std::vector<double> expect;
  for (std::size_t k = 0; k < g.outlier.size(); ++k) {
    if (!g.outlier[k]) continue;
    expect.push_back(static_cast<double>(g.graph.edges[k].from));
    expect.push_back(static_cast<double>(g.graph.edges[k].to));
  }
  EXPECT_EQ(outlier_ends, expect);
  EXPECT_EQ(expect.size(), 2u * 9u);  // round(0.15 * 60)
  EXPECT_EQ(t.get("components"), std::vector<double>{1});
  EXPECT_EQ(t.all("topology").size(), 1u);
}
