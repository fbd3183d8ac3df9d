// The Cramer-Rao bound for synchronization of rotations (Boumal, Singer,
// Absil, Blondel, "Cramer-Rao bounds for synchronization of rotations",
// Information and Inference 2014): the smallest expected squared error any
// unbiased estimator can reach on a given graph with given edge noise, the
// yardstick the benchmarks put beside every method.
//
// The model: R_ij_measured = R_i^T R_j exp(e_ij), e_ij ~ N(0, Sigma_ij) in the
// right tangent of R_ij (rotkit/core/view_graph.h), small noise. With each
// view perturbed in the world frame, R_i = exp(eps_i) R_i_true, the residual
// of an edge is R_j^T (eps_j - eps_i) to first order, so the Fisher
// information is the information-weighted connection Laplacian
//   F = sum over edges of A_ij^T Sigma_ij^-1 A_ij,  A_ij = R_j^T [-I at i, I at j],
// 3n x 3n, whose blocks are each edge's information transported to the world
// frame, B_ij = R_j Sigma_ij^-1 R_j^T (F_ii += B, F_jj += B, F_ij -= B). For
// isotropic noise (Sigma_ij = sigma_ij^2 I) B = I / sigma_ij^2 and
// F = (graph Laplacian weighted by 1/sigma^2) kron I3, whatever the rotations.
// |log(R_i_hat^T R_i)| = |eps_i| to first order, so per view:
//
//   anchored   the anchor known exactly (the gauge of rotkit's answers):
//              E|log(R_i_hat^T R_i)|^2 >= tr [ (F without the anchor's rows
//              and columns)^-1 ]_ii, 0 at the anchor. On a tree this is the
//              sum of tr(Sigma) along the path to the anchor (3 sigma^2 per
//              edge), the error of chaining, which is then the ML estimate.
//   intrinsic  gauge-free (Boumal et al. 2014, sec. 5: the bound for the
//              error after the best global alignment, here at first order,
//              without their curvature terms): tr [ F^+ ]_ii, F^+ the
//              pseudo-inverse (F's null space is the global rotation,
//              eps_i = c for all i).
//
// THE BENCHMARKS SHOULD USE THE INTRINSIC FORM: compare_to_truth()
// (evaluate.h) removes the gauge by a global alignment, and those errors are
// what intrinsic_rad2 bounds (its mean is intrinsic_mean_squared_error_rad2).
// The anchored form bounds errors measured in the anchored gauge, with no
// alignment.
//
// Each connected component has its own gauge and its own bound. The
// rotations the transport needs are the truth when given (their R_i), else
// the maximum-weight spanning tree's rotations chained from the measurements
// (exact on noise-free data, O(sigma) off otherwise; isotropic noise needs
// none).
//
// Cost: per component, a sparse LDL^T of F without the anchor (AMD ordering)
// and the selected inversion of Takahashi, Fagan and Chen (1973) for the
// diagonal blocks of its inverse, plus three solves for the intrinsic form;
// isotropic noise works on the n x n scalar Laplacian. Exact, no sampling.
// The dense Cholesky instead when it is cheaper. A component for which both
// would exceed about 1e10 flops (dense random graphs of many thousand views,
// whose Laplacian factor fills in) gets no per-view bounds (NaN); its share
// of the means is then estimated, with its standard error reported
// (mean_standard_error_rad2, `exact` false, `reason` says which component):
// Hutchinson's trace estimator with Rademacher probes, each solve by
// conjugate gradients on F (well conditioned on exactly those graphs), added
// until the standard error is below 0.2% of the estimate (at most 256
// probes); the anchored trace follows from the intrinsic one exactly
// (cramer_rao.cpp). Measured: 10,000 views and 260,000 edges (Erdos-Renyi),
// isotropic, 0.7 s of CPU; a cycle with 1000 chords, exact, 0.05 s.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "rotkit/graph/graph.h"

namespace rotkit {
namespace graph {

struct ViewBound {
  ViewId id = 0;
  /// Index into CramerRaoBound::anchors (the view's component).
  std::size_t component = 0;
  /// Bounds on E|log(R_i_hat^T R_i)|^2 (rad^2): anchored gauge and intrinsic.
  double anchored_rad2 = 0;
  double intrinsic_rad2 = 0;
};

struct CramerRaoBound {
  /// Every view in an edge, sorted by id.
  std::vector<ViewBound> views;
  /// Per component (in the order of GraphResult::components: by lowest id):
  /// its anchor view.
  std::vector<ViewId> anchors;
  /// Means over every view of the per-view bounds (rad^2), and their roots
  /// (rad): the bound on the mean squared error and on the RMS error.
  double mean_squared_error_rad2 = 0;  ///< anchored (the anchors count as 0)
  double rms_error_rad = 0;
  double intrinsic_mean_squared_error_rad2 = 0;
  double intrinsic_rms_error_rad = 0;
  /// False when some component's means were estimated (see above): its
  /// views' bounds are NaN, the means hold its estimated share, and
  /// mean_standard_error_rad2 is their standard error (the same for the
  /// anchored and the intrinsic mean: they differ by an exact term). 0 when exact.
  bool exact = true;
  double mean_standard_error_rad2 = 0;
  /// False when some component could not be bounded at all (conjugate
  /// gradients failed): the means are NaN. `reason` says which and why.
  bool computed = true;
  std::string reason;
};

/// The bound for isotropic Gaussian edge noise of per-axis standard
/// deviation sigma_rad on every edge, or, when sigma_rad <= 0, the edges' own
/// information (RelativeRotation::information = Sigma_ij^-1). `truth`
/// (optional; then it must hold every view in an edge) gives the rotations
/// the anisotropic transport uses. `anchor` as GraphOptions::anchor (default:
/// each component's lowest id). Throws InvalidInput for a bad graph
/// (check_view_graph), a non-finite sigma_rad, a truth that misses a view or
/// is not made of finite unit quaternions, or an anchor in no edge.
CramerRaoBound cramer_rao_bound(const ViewGraph& graph, double sigma_rad,
                                const std::vector<ViewRotation>& truth = {},
                                std::optional<ViewId> anchor = std::nullopt);

}  // namespace graph
}  // namespace rotkit
