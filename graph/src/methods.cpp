#include "rotkit/graph/methods.h"

#include "problem.h"
#include "rotkit/core/registry.h"

namespace rotkit {
namespace graph {

namespace {

#define ROTKIT_GRAPH_ENTRY(NAME, SOLVER)                                                        \
  [](const ViewGraph& graph, const GraphOptions& options) {                                     \
    return detail::solve_components(graph, NAME, SOLVER, options);                              \
  }

}  // namespace

const std::vector<GraphMethod>& graph_methods() {
  // name, summary, run, robust, certifies, iterative, uses_ceres
  static const std::vector<GraphMethod> methods = {
      {"spanning-tree", "maximum-weight spanning tree, rotations chained from the anchor (the initializer)",
       ROTKIT_GRAPH_ENTRY("spanning-tree", detail::solve_spanning_tree), false, false, false, false},
      {"chordal", "chordal relaxation (Martinec-Pajdla 2007): relaxed 3x3 blocks by sparse Cholesky, projected",
       ROTKIT_GRAPH_ENTRY("chordal", detail::solve_chordal), false, false, false, false},
      {"spectral", "spectral relaxation: top eigenvectors of the connection Laplacian, projected",
       ROTKIT_GRAPH_ENTRY("spectral", detail::solve_spectral), false, false, true, false},
      {"certified", "chordal L2 by a Riemannian staircase (SE-Sync/Shonan) with a certificate of global optimality",
       ROTKIT_GRAPH_ENTRY("certified", detail::solve_certified), false, true, true, false},
      {"l1-irls", "robust: L1 averaging then IRLS (Chatterjee-Govindu 2018; Geman-McClure 5 deg by default)",
       ROTKIT_GRAPH_ENTRY("l1-irls", detail::solve_l1_irls), true, false, true, false},
      {"gnc-tls", "robust: graduated non-convexity with truncated least squares (Yang et al. 2020)",
       ROTKIT_GRAPH_ENTRY("gnc-tls", detail::solve_gnc_tls), true, false, true, false},
      {"ceres", "Ceres on SO(3): geodesic residuals whitened by the edge information, optional robust loss",
       ROTKIT_GRAPH_ENTRY("ceres", detail::solve_ceres), true, false, true, true},
  };
  return methods;
}

const GraphMethod* find_graph_method(std::string_view name) { return find_in_registry(graph_methods(), name); }

const GraphMethod& lookup_graph_method(std::string_view name) {
  return lookup_in_registry(graph_methods(), name, "graph averaging method");
}

GraphResult average_graph(const ViewGraph& graph, std::string_view method, const GraphOptions& options) {
  return lookup_graph_method(method).run(graph, options);
}

}  // namespace graph
}  // namespace rotkit
