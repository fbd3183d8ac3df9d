// Internal to rotkit::graph: one connected component with contiguous view
// indices, the form every solver works on, and the solvers' signatures. The
// driver (driver.cpp) splits a checked ViewGraph into ComponentProblems,
// calls a ComponentSolver on each, and assembles the GraphResult (gauge,
// residuals, outliers, canonical quaternions, totals).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rotkit/graph/graph.h"

namespace rotkit {
namespace graph {
namespace detail {

struct ComponentEdge {
  int i = 0;  ///< index of `from` in ComponentProblem::ids
  int j = 0;  ///< index of `to`
  Eigen::Matrix3d R_ij = Eigen::Matrix3d::Identity();
  /// Right-tangent information of R_ij (rad^-2), as in RelativeRotation.
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  /// chordal_weight(): 6 / tr(information^-1).
  double kappa = 1;
  /// Index of the edge in ViewGraph::edges.
  std::size_t input = 0;
};

struct ComponentProblem {
  /// Index -> view id, ascending.
  std::vector<ViewId> ids;
  std::vector<ComponentEdge> edges;
  /// Index of the anchor view (its rotation is the identity in the answer).
  int anchor = 0;
  std::size_t size() const { return ids.size(); }
};

struct ComponentSolution {
  /// Absolute rotations by index (any gauge: the driver moves the anchor to
  /// the identity by a left multiplication, R_i <- R_anchor^T R_i).
  std::vector<Eigen::Matrix3d> rotations;
  double cost = std::numeric_limits<double>::quiet_NaN();
  int iterations = 0;
  bool converged = true;
  /// Robust methods: final weight and outlier flag per component edge (in
  /// ComponentProblem::edges order). Empty: weights 1, flags by threshold.
  std::vector<double> edge_weight;
  std::vector<std::uint8_t> edge_outlier;
  /// Certificate (certified only).
  bool certificate_computed = false;
  bool certified = false;
  double lambda_min = std::numeric_limits<double>::quiet_NaN();
  double suboptimality_bound = std::numeric_limits<double>::quiet_NaN();
  int staircase_rank = 0;
  /// Per-view covariance in the answer's gauge, if the solver computed it
  /// (ceres); else the driver calls per_view_covariance() when asked.
  std::vector<Eigen::Matrix3d> covariance;
  std::vector<std::string> warnings;
};

using ComponentSolver = ComponentSolution (*)(const ComponentProblem& problem, const GraphOptions& options);

/// The driver: check, split, solve each component, assemble.
GraphResult solve_components(const ViewGraph& graph, const char* method, ComponentSolver solver,
                             const GraphOptions& options);

// ---- the solvers, one file each ----------------------------------------------

/// spanning_tree.cpp: maximum-weight spanning tree by `weights` (one per
/// edge; empty: kappa), rotations chained from the anchor along the tree.
std::vector<Eigen::Matrix3d> spanning_tree_rotations(const ComponentProblem& problem,
                                                     const std::vector<double>& weights = {});
ComponentSolution solve_spanning_tree(const ComponentProblem& problem, const GraphOptions& options);

/// chordal.cpp: Martinec-Pajdla with the given per-edge weights (empty: kappa).
std::vector<Eigen::Matrix3d> chordal_rotations(const ComponentProblem& problem,
                                               const std::vector<double>& weights = {});
ComponentSolution solve_chordal(const ComponentProblem& problem, const GraphOptions& options);

/// spectral.cpp
ComponentSolution solve_spectral(const ComponentProblem& problem, const GraphOptions& options);

/// certified.cpp
ComponentSolution solve_certified(const ComponentProblem& problem, const GraphOptions& options);

/// robust.cpp
ComponentSolution solve_l1_irls(const ComponentProblem& problem, const GraphOptions& options);
ComponentSolution solve_gnc_tls(const ComponentProblem& problem, const GraphOptions& options);

/// ceres_refine.cpp: Ceres from `initial` (rotations by index).
ComponentSolution solve_ceres(const ComponentProblem& problem, const GraphOptions& options);
/// The per-view covariance at `rotations` (GraphResult::covariance's
/// definition), anchor fixed; `edge_weight` (empty: 1) scales each edge's
/// information (robust weights). Sparse LDL^T and selected inversion (cost
/// of the factorization); a factor over 2e7 entries or 1e10 flops gives NaN
/// blocks (not computed); a view whose edges all have weight 0 gets Inf, and
/// so does every view when the weighted graph cuts a group off the anchor.
std::vector<Eigen::Matrix3d> per_view_covariance(const ComponentProblem& problem,
                                                 const std::vector<Eigen::Matrix3d>& rotations,
                                                 const std::vector<double>& edge_weight = {});

/// sum kappa_ij ||R_j - R_i R_ij||_F^2 over the component.
double component_chordal_cost(const ComponentProblem& problem, const std::vector<Eigen::Matrix3d>& rotations);

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
