// Synthetic view graphs for `rotkit bench graph` while the data module's
// generator has neither Erdos-Renyi graphs, cycles with chords nor
// adversarial outliers (bench/graph/CMakeLists.txt compiles this file instead
// of graph_synthetic.cpp only while data/include/rotkit/data/synthetic.h
// lacks them; remove it once it has them). Erdos-Renyi graphs with uniform
// outliers use the old data::generate_rotation_graph with as many edges as
// G(n, p) has on average (a random spanning tree plus uniformly random
// edges); the rest is drawn here with the same conventions (core's
// uniform_rotation and perturb_gaussian, R_ij = R_i^T R_j exp(e)).
#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "rotkit/bench/graph_bench.h"
#include "rotkit/core/error.h"
#include "rotkit/core/random.h"
#include "rotkit/core/types.h"
#include "rotkit/data/synthetic.h"

namespace rotkit {
namespace bench {

namespace {

// Information of an edge of per-axis noise sigma: Sigma^-1 = I / sigma^2
// (rad^-2); noise-free graphs get I (only relative weights matter there).
Eigen::Matrix3d edge_information(double noise_deg) {
  const double sigma = noise_deg * kRadiansPerDegree;
  return Eigen::Matrix3d(Eigen::Matrix3d::Identity() / (sigma > 0 ? sigma * sigma : 1.0));
}

// As many edges as G(n, p) has on average, at least a spanning tree.
std::size_t expected_edges(const SyntheticGraphSpec& spec) {
  const double p = spec.edge_probability > 0 ? spec.edge_probability : default_edge_probability(spec.views);
  const double pairs = 0.5 * static_cast<double>(spec.views) * static_cast<double>(spec.views - 1);
  return std::max(spec.views - 1, static_cast<std::size_t>(std::llround(p * pairs)));
}

// The one conversion from the data module's generator to core's ViewGraph.
SyntheticGraph view_graph_of_generated(const data::RotationGraph& generated, double noise_deg,
                                       const std::string& source) {
  SyntheticGraph out;
  out.generator = "data::generate_rotation_graph";
  out.graph.source = source;
  const Eigen::Matrix3d information = edge_information(noise_deg);
  for (std::size_t k = 0; k < generated.truth.size(); ++k) {
    out.graph.views.push_back(static_cast<ViewId>(k));
    out.truth.push_back({static_cast<ViewId>(k), generated.truth[k]});
  }
  for (const data::RotationGraph::Edge& e : generated.edges) {
    RelativeRotation edge;
    edge.from = e.i;
    edge.to = e.j;
    edge.rotation = e.rotation.normalized();
    edge.information = information;
    out.graph.edges.push_back(edge);
    out.outlier.push_back(e.outlier);
  }
  return out;
}

// The bench's stand-in generator for the cases the data module lacks.
SyntheticGraph generate_locally(const SyntheticGraphSpec& spec, const std::string& source) {
  std::mt19937_64 rng(spec.seed);
  const std::size_t n = spec.views;
  SyntheticGraph out;
  out.generator = "bench (not in the data module yet)";
  out.graph.source = source;
  for (std::size_t k = 0; k < n; ++k) {
    out.graph.views.push_back(static_cast<ViewId>(k));
    out.truth.push_back({static_cast<ViewId>(k), k == 0 ? Eigen::Quaterniond::Identity() : uniform_rotation(rng)});
  }
  std::set<std::pair<std::size_t, std::size_t>> used;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  auto add = [&](std::size_t a, std::size_t b) {
    if (a == b) return false;
    if (!used.emplace(std::min(a, b), std::max(a, b)).second) return false;
    pairs.emplace_back(a, b);
    return true;
  };
  std::size_t target = 0;
  if (spec.topology == GraphTopology::cycle_chords) {
    for (std::size_t k = 0; k < n; ++k) add(k, (k + 1) % n);
    const std::size_t chords = spec.chords == 0 ? default_chord_count(n) : spec.chords;
    target = std::min(pairs.size() + chords, n * (n - 1) / 2);
  } else {
    for (std::size_t k = 1; k < n; ++k) add(static_cast<std::size_t>(rng() % k), k);
    target = std::min(expected_edges(spec), n * (n - 1) / 2);
  }
  while (pairs.size() < target) add(static_cast<std::size_t>(rng() % n), static_cast<std::size_t>(rng() % n));

  // Outliers: round(fraction * m) edges at random positions (Fisher-Yates
  // written out: std::shuffle's algorithm differs between standard libraries).
  const std::size_t m = pairs.size();
  std::vector<std::size_t> order(m);
  for (std::size_t e = 0; e < m; ++e) order[e] = e;
  for (std::size_t e = m; e > 1; --e) std::swap(order[e - 1], order[static_cast<std::size_t>(rng() % e)]);
  out.outlier.assign(m, false);
  const auto outliers = static_cast<std::size_t>(std::llround(spec.outlier_fraction * static_cast<double>(m)));
  for (std::size_t k = 0; k < outliers; ++k) out.outlier[order[k]] = true;
  std::vector<Eigen::Quaterniond> decoy;
  if (spec.outliers == OutlierKind::adversarial) {
    for (std::size_t k = 0; k < n; ++k) decoy.push_back(uniform_rotation(rng));
  }

  const Eigen::Matrix3d information = edge_information(spec.noise_deg);
  const double sigma = spec.noise_deg * kRadiansPerDegree;
  for (std::size_t e = 0; e < m; ++e) {
    const auto [i, j] = pairs[e];
    RelativeRotation edge;
    edge.from = static_cast<ViewId>(i);
    edge.to = static_cast<ViewId>(j);
    edge.information = information;
    if (!out.outlier[e]) {
      const Eigen::Quaterniond exact = out.truth[i].rotation.conjugate() * out.truth[j].rotation;
      edge.rotation = sigma > 0 ? perturb_gaussian(exact, sigma, rng) : exact;
    } else if (spec.outliers == OutlierKind::adversarial) {
      edge.rotation = decoy[i].conjugate() * decoy[j];
    } else {
      edge.rotation = uniform_rotation(rng);
    }
    edge.rotation.normalize();
    out.graph.edges.push_back(edge);
  }
  return out;
}

}  // namespace

SyntheticGraph make_synthetic_graph(const SyntheticGraphSpec& spec) {
  if (spec.views < 3) throw InvalidInput("a synthetic view graph needs at least 3 views");
  if (!(spec.outlier_fraction >= 0 && spec.outlier_fraction < 1)) {
    throw InvalidInput("outlier fraction must lie in [0, 1)");
  }
  if (!(std::isfinite(spec.noise_deg) && spec.noise_deg >= 0)) throw InvalidInput("noise must be finite and >= 0");
  const std::string source = std::string("synthetic ") + to_string(spec.topology) + " n=" +
                             std::to_string(spec.views) + " seed=" + std::to_string(spec.seed);
  if (spec.topology == GraphTopology::erdos_renyi && spec.outliers == OutlierKind::uniform) {
    data::RotationGraphOptions o;
    o.nodes = spec.views;
    o.edges = expected_edges(spec);
    o.noise = data::NoiseModel::gaussian;
    o.noise_deg = spec.noise_deg;
    o.outlier_fraction = spec.outlier_fraction;
    o.seed = spec.seed;
    return view_graph_of_generated(data::generate_rotation_graph(o), spec.noise_deg, source);
  }
  return generate_locally(spec, source);
}

ViewGraph inlier_subgraph(const SyntheticGraph& graph) {
  ViewGraph out;
  out.views = graph.graph.views;
  out.source = graph.graph.source + " (inlier edges)";
  for (std::size_t e = 0; e < graph.graph.edges.size(); ++e) {
    if (!graph.outlier[e]) out.edges.push_back(graph.graph.edges[e]);
  }
  return out;
}

}  // namespace bench
}  // namespace rotkit
