// Synthetic view graphs with ground truth for `rotkit bench graph`, drawn by
// the data module's generator (data::generate_rotation_graph: Erdos-Renyi
// G(n, p) and cycles with chords, Gaussian right-tangent noise
// R_ij = R_i^T R_j exp(e) with information I / sigma^2, uniform or
// adversarial outlier edges, view 0 the identity). The bench only chooses the
// sizes; view_graph_of_generated() is the one place that knows the
// generator's output type.
#include <cmath>
#include <string>
#include <utility>

#include "rotkit/bench/graph_bench.h"
#include "rotkit/core/error.h"
#include "rotkit/data/synthetic.h"

namespace rotkit {
namespace bench {

namespace {

SyntheticGraph view_graph_of_generated(data::RotationGraph generated) {
  SyntheticGraph out;
  out.generator = "data::generate_rotation_graph";
  out.graph = std::move(generated.graph);
  out.truth = std::move(generated.truth);
  out.outlier = std::move(generated.outlier);
  return out;
}

}  // namespace

SyntheticGraph make_synthetic_graph(const SyntheticGraphSpec& spec) {
  if (spec.views < 3) throw InvalidInput("a synthetic view graph needs at least 3 views");
  if (!(spec.outlier_fraction >= 0 && spec.outlier_fraction < 1)) {
    throw InvalidInput("outlier fraction must lie in [0, 1)");
  }
  if (!(std::isfinite(spec.noise_deg) && spec.noise_deg >= 0)) throw InvalidInput("noise must be finite and >= 0");
  data::RotationGraphOptions o;
  o.nodes = spec.views;
  if (spec.topology == GraphTopology::erdos_renyi) {
    o.topology = data::GraphTopology::erdos_renyi;
    o.edge_probability = spec.edge_probability > 0 ? spec.edge_probability : default_edge_probability(spec.views);
  } else {
    o.topology = data::GraphTopology::cycle;
    o.chords = spec.chords == 0 ? default_chord_count(spec.views) : spec.chords;
  }
  o.noise = data::NoiseModel::gaussian;
  o.noise_deg = spec.noise_deg;
  o.outlier_fraction = spec.outlier_fraction;
  o.outliers = spec.outliers == OutlierKind::uniform ? data::OutlierModel::uniform : data::OutlierModel::adversarial;
  o.seed = spec.seed;
  return view_graph_of_generated(data::generate_rotation_graph(o));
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
