// rotkit::graph — multiple rotation averaging: the absolute rotation of every
// view of a view graph (rotkit/core/view_graph.h) from its noisy,
// outlier-ridden relative rotations R_ij = R_i^T R_j (Hartley, Trumpf, Dai,
// Li, "Rotation Averaging", IJCV 2013).
//
// Every method is an entry of the registry (methods.h) and returns one
// GraphResult. The driver common to all of them:
//   1. check_view_graph() (bad input: InvalidInput with SOURCE:LINE);
//   2. the graph is split into connected components (views joined by at least
//      one edge); each is solved on its own, with its own anchor view whose
//      rotation is fixed to the identity (the gauge): GraphOptions::anchor
//      where it lies in the component, else the lowest view id;
//   3. declared views in no edge are listed in unsolved_views, never given a
//      rotation;
//   4. residual angles |log(R_ij^T R_i^T R_j)| of every input edge, in input
//      order; outlier flags (robust methods: their own rule, documented in
//      methods.h; the others: residual above outlier_threshold_rad);
//   5. the chordal cost sum kappa_ij ||R_j - R_i R_ij||_F^2 (chordal_weight())
//      of the answer, whatever the method minimized, so that methods can be
//      compared on one scale.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/robust_loss.h"
#include "rotkit/core/view_graph.h"

namespace rotkit {
namespace graph {

struct GraphOptions {
  /// The view fixed to the identity in its component (default: each
  /// component's lowest id). An id that is in no edge of the graph is
  /// InvalidInput.
  std::optional<ViewId> anchor;
  /// The robust loss of the robust methods (l1-irls, gnc-tls, ceres); nullopt:
  /// the method's default (l1-irls: geman_mcclure:5 deg; gnc-tls:
  /// truncated_least_squares:5 deg; ceres: none, plain L2).
  /// Scales are residual angles in radians.
  std::optional<RobustLoss> loss;
  /// Iteration limit of the iterative methods (0: the method's default).
  int max_iterations = 0;
  /// Relative decrease of the cost, or rotation update in radians, below
  /// which an iterative method has converged (0: the method's default).
  double tolerance = 0;
  /// Non-robust methods flag edges whose residual angle exceeds this as
  /// outliers (radians; default 5 degrees as Chatterjee and Govindu report).
  double outlier_threshold_rad = 5.0 * 3.141592653589793238462643383279502884 / 180.0;
  /// Compute the per-view covariance (GraphResult::covariance).
  bool covariance = false;
  /// Called with one line of progress now and then on large problems
  /// (the command line prints it to stderr for graphs over 1e5 edges).
  std::function<void(const std::string&)> progress;

  /// Throws InvalidInput for a negative max_iterations, a negative or
  /// non-finite tolerance or threshold, or a loss that check_robust_loss refuses.
  void validate() const;
};

/// One connected component of the graph, as solved.
struct GraphComponent {
  ViewId anchor = 0;
  std::size_t views = 0;
  std::size_t edges = 0;
  /// The method's objective on this component (chordal methods: chordal cost).
  double cost = std::numeric_limits<double>::quiet_NaN();
  int iterations = 0;
  bool converged = false;
  /// Certificate of global optimality (method "certified"; false elsewhere).
  bool certified = false;
  /// Minimum eigenvalue of the certificate matrix S = L(G~) - SymBlockDiag(L(G~) R^T R)
  /// (SE-Sync, Rosen et al. 2019, Thm. 7); NaN where not computed.
  double lambda_min = std::numeric_limits<double>::quiet_NaN();
  /// Upper bound on cost - optimal cost from the certificate (0 when certified;
  /// NaN where not computed).
  double suboptimality_bound = std::numeric_limits<double>::quiet_NaN();
  /// The rank of the Riemannian staircase at which it stopped (certified).
  int staircase_rank = 0;
};

struct GraphResult {
  std::string method;
  /// The solved views, sorted by id; canonical unit quaternions (w >= 0).
  std::vector<ViewRotation> rotations;
  /// Index into `components` of each entry of `rotations`.
  std::vector<std::size_t> component_of;
  /// Declared views in no edge (no rotation can be inferred for them).
  std::vector<ViewId> unsolved_views;
  /// Sorted by anchor id. Several components: the gauge of each is its own.
  std::vector<GraphComponent> components;

  /// Per input edge, in input order: |log(R_ij^T R_i^T R_j)| (radians).
  std::vector<double> edge_residual_rad;
  /// Per input edge: flagged as an outlier (1) or not (0).
  std::vector<std::uint8_t> edge_outlier;
  /// Per input edge: the final weight of the robust methods (1 elsewhere).
  std::vector<double> edge_weight;
  std::size_t outlier_edges = 0;

  /// Sum of the components' costs.
  double cost = std::numeric_limits<double>::quiet_NaN();
  /// sum kappa_ij ||R_j - R_i R_ij||_F^2 over every edge (chordal_cost()).
  double chordal_cost = std::numeric_limits<double>::quiet_NaN();
  /// Totals over the components: the most iterations; converged everywhere.
  int iterations = 0;
  bool converged = false;
  /// Certificate over the whole graph: computed (method certified), every
  /// component certified, the smallest lambda_min, the summed bound.
  bool certificate_computed = false;
  bool certified = false;
  double lambda_min = std::numeric_limits<double>::quiet_NaN();
  double suboptimality_bound = std::numeric_limits<double>::quiet_NaN();

  /// When GraphOptions::covariance: parallel to `rotations`, the 3x3
  /// covariance (rad^2) of each view's rotation in its right tangent
  /// (R_i = R_i_hat exp(d), Cov(d)), the gauge fixed at the component's anchor
  /// (whose covariance is zero), from the Gauss-Newton Hessian of the
  /// information-weighted geodesic L2 cost at the answer.
  std::vector<Eigen::Matrix3d> covariance;

  /// Things the caller should know (a disconnected graph, an anchor not in a
  /// component, a method that stopped early), one sentence each.
  std::vector<std::string> warnings;
  double seconds = 0;
};

/// Solves `graph` with the registry entry `method` (methods.h).
GraphResult average_graph(const ViewGraph& graph, std::string_view method, const GraphOptions& options = {});

/// The residual angle |log(R_ij^T R_from^T R_to)| of one edge (radians).
double edge_residual_rad(const RelativeRotation& edge, const Eigen::Quaterniond& from,
                         const Eigen::Quaterniond& to);

}  // namespace graph
}  // namespace rotkit
