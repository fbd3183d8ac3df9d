// The Cramer-Rao bound for synchronization of rotations (Boumal, Singer,
// Absil, Blondel, "Cramer-Rao bounds for synchronization of rotations",
// Information and Inference 2014): the smallest expected squared error any
// unbiased estimator can reach on a given graph with given edge noise, the
// yardstick the benchmarks put beside every method.
#pragma once

#include <vector>

#include "rotkit/graph/graph.h"

namespace rotkit {
namespace graph {

struct CramerRaoBound {
  /// Per view of the graph's largest component... (see cramer_rao.cpp):
  /// the bound on E[d(R_i_hat, R_i)^2] (rad^2) in the anchored gauge.
  std::vector<ViewRotation> views_unused;  // placeholder removed by the owner
  /// Bound on the mean over views of E[d^2] (rad^2), and its root (rad).
  double mean_squared_error_rad2 = 0;
  double rms_error_rad = 0;
};

/// For isotropic Gaussian edge noise of per-axis standard deviation sigma_rad
/// on every edge, or the edges' own information when sigma_rad <= 0.
CramerRaoBound cramer_rao_bound(const ViewGraph& graph, double sigma_rad);

}  // namespace graph
}  // namespace rotkit
