// The registry of rotkit::graph: every multiple-rotation-averaging method
// behind one signature, with its name (the spelling of `rotkit average-graph
// --method` and of Python), a one-line summary and its traits. The command
// line, Python, the benchmarks and the typed tests iterate over
// graph_methods(): adding a method is one entry in graph/src/methods.cpp
// plus its tests. Lookup follows core's rule (rotkit/core/registry.h).
//
// Methods (Hartley et al. 2013 for the survey):
//   spanning-tree  maximum-weight spanning tree (weights kappa_ij), rotations
//                  chained from the anchor; no averaging, the initializer.
//   chordal        Martinec and Pajdla 2007: least squares over relaxed 3x3
//                  blocks (sparse Cholesky), each block projected onto SO(3).
//   spectral       top-3 eigenvectors of the weighted connection Laplacian
//                  (Singer 2011; Arie-Nachimson et al. 2012), projected.
//   certified      min sum kappa_ij ||R_j - R_i R_ij||_F^2 by a Riemannian
//                  staircase (SE-Sync, Rosen et al. IJRR 2019; Shonan,
//                  Dellaert et al. ECCV 2020), then the certificate.
//   l1-irls        Chatterjee and Govindu, TPAMI 2018: L1 rotation averaging
//                  from the spanning tree, then IRLS with a robust loss
//                  (default Geman-McClure, sigma 5 deg) on the residual
//                  angles, each edge weighted by 3 / tr(information^-1).
//                  Outlier: final IRLS weight rho'(|r|^2) below 0.1 (for the
//                  default, residual above 7.4 deg); with loss none, residual
//                  above outlier_threshold_rad.
//   gnc-tls        graduated non-convexity with truncated least squares
//                  (Yang, Antonante, Tzoumas, Carlone, RA-L 2020); threshold
//                  from a tls loss (default 5 deg; another kind is
//                  InvalidInput). Weights end 0 or 1; outlier: weight 0
//                  (residual above the threshold).
//   ceres          Ceres on rotkit's SO(3) manifold: residual
//                  log(R_ij^T R_i^T R_j) whitened by the edge information,
//                  optional robust loss (scale a residual angle), sparse
//                  solver; from chordal. With a robust loss, outliers as
//                  l1-irls (weight below 0.1); without, by the threshold.
#pragma once

#include <string_view>
#include <vector>

#include "rotkit/graph/graph.h"

namespace rotkit {
namespace graph {

struct GraphMethod {
  const char* name;
  const char* summary;
  GraphResult (*run)(const ViewGraph& graph, const GraphOptions& options);
  /// Reads GraphOptions::loss and flags outliers by its own rule.
  bool robust;
  /// Reports a certificate of global optimality.
  bool certifies;
  /// Iterates (reads max_iterations and tolerance).
  bool iterative;
  /// Solved with Ceres.
  bool uses_ceres;
};

/// Every method, in the order of help texts: spanning-tree, chordal,
/// spectral, certified, l1-irls, gnc-tls, ceres.
const std::vector<GraphMethod>& graph_methods();

/// The entry called `name`; throws InvalidInput "unknown graph averaging
/// method 'NAME' (expected spanning-tree, chordal, ...)" otherwise.
const GraphMethod& lookup_graph_method(std::string_view name);
const GraphMethod* find_graph_method(std::string_view name);

}  // namespace graph
}  // namespace rotkit
