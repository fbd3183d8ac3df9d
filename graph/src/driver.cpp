// The driver shared by every method (graph.h, steps 1 to 5).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "problem.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace graph {

void GraphOptions::validate() const {
  if (max_iterations < 0) throw InvalidInput("graph options: max_iterations must be >= 0");
  if (!(tolerance >= 0) || !std::isfinite(tolerance)) {
    throw InvalidInput("graph options: tolerance must be finite and >= 0, got " + format_number(tolerance));
  }
  if (!(outlier_threshold_rad > 0) || !std::isfinite(outlier_threshold_rad)) {
    throw InvalidInput("graph options: outlier_threshold_rad must be finite and > 0, got " +
                       format_number(outlier_threshold_rad));
  }
  if (loss) check_robust_loss(*loss, "graph options: loss");
}

double edge_residual_rad(const RelativeRotation& edge, const Eigen::Quaterniond& from, const Eigen::Quaterniond& to) {
  // R_ij^T R_i^T R_j as quaternions: the angle of (q_i q_ij)^-1 q_j.
  return geodesic_distance(Eigen::Quaterniond(from * edge.rotation), to);
}

namespace detail {

namespace {

struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

double component_chordal_cost(const ComponentProblem& problem, const std::vector<Eigen::Matrix3d>& rotations) {
  double cost = 0;
  for (const ComponentEdge& e : problem.edges) {
    cost += e.kappa * (rotations[e.j] - rotations[e.i] * e.R_ij).squaredNorm();
  }
  return cost;
}

GraphResult solve_components(const ViewGraph& graph, const char* method, ComponentSolver solver,
                             const GraphOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  options.validate();
  check_view_graph(graph);

  // Views in edges, ascending; their index in `solved`.
  std::vector<ViewId> solved;
  solved.reserve(2 * graph.edges.size());
  for (const RelativeRotation& e : graph.edges) {
    solved.push_back(e.from);
    solved.push_back(e.to);
  }
  std::sort(solved.begin(), solved.end());
  solved.erase(std::unique(solved.begin(), solved.end()), solved.end());
  std::unordered_map<ViewId, int> index;
  index.reserve(solved.size());
  for (std::size_t k = 0; k < solved.size(); ++k) index.emplace(solved[k], static_cast<int>(k));

  GraphResult result;
  result.method = method;
  for (ViewId v : graph.views) {
    if (!index.count(v)) result.unsolved_views.push_back(v);
  }
  std::sort(result.unsolved_views.begin(), result.unsolved_views.end());
  if (options.anchor && !index.count(*options.anchor)) {
    throw InvalidInput("anchor view " + std::to_string(*options.anchor) + " is in no edge of " +
                       (graph.source.empty() ? std::string("the graph") : graph.source));
  }

  DisjointSets sets(solved.size());
  std::vector<int> ends(2 * graph.edges.size());
  for (std::size_t k = 0; k < graph.edges.size(); ++k) {
    ends[2 * k] = index.at(graph.edges[k].from);
    ends[2 * k + 1] = index.at(graph.edges[k].to);
    sets.unite(ends[2 * k], ends[2 * k + 1]);
  }
  // Components in order of their lowest id (a root is its lowest index).
  std::vector<int> component_of_view(solved.size(), -1);
  std::vector<ComponentProblem> problems;
  std::vector<int> local(solved.size(), -1);
  for (std::size_t v = 0; v < solved.size(); ++v) {
    const int root = sets.find(static_cast<int>(v));
    if (component_of_view[root] < 0) {
      component_of_view[root] = static_cast<int>(problems.size());
      problems.emplace_back();
    }
    component_of_view[v] = component_of_view[root];
    ComponentProblem& p = problems[component_of_view[v]];
    local[v] = static_cast<int>(p.ids.size());
    p.ids.push_back(solved[v]);
  }
  for (std::size_t k = 0; k < graph.edges.size(); ++k) {
    const RelativeRotation& e = graph.edges[k];
    ComponentEdge c;
    c.i = local[ends[2 * k]];
    c.j = local[ends[2 * k + 1]];
    c.R_ij = e.rotation.normalized().toRotationMatrix();
    c.information = 0.5 * (e.information + e.information.transpose());
    c.kappa = chordal_weight(e);
    c.input = k;
    problems[component_of_view[ends[2 * k]]].edges.push_back(c);
  }
  for (ComponentProblem& p : problems) {
    p.anchor = 0;  // the lowest id
    if (options.anchor) {
      const auto it = std::lower_bound(p.ids.begin(), p.ids.end(), *options.anchor);
      if (it != p.ids.end() && *it == *options.anchor) p.anchor = static_cast<int>(it - p.ids.begin());
    }
  }
  if (problems.size() > 1) {
    result.warnings.push_back("the graph is disconnected: " + std::to_string(problems.size()) +
                              " components, each solved in its own gauge (anchored at its own view)");
  }

  const std::size_t m = graph.edges.size();
  result.edge_residual_rad.assign(m, 0.0);
  result.edge_outlier.assign(m, 0);
  result.edge_weight.assign(m, 1.0);
  result.converged = true;
  std::vector<Eigen::Quaterniond> rotation_of_view(solved.size());
  std::vector<Eigen::Matrix3d> covariance_of_view;
  if (options.covariance) covariance_of_view.assign(solved.size(), Eigen::Matrix3d::Zero());
  bool all_certified = true;
  bool any_certificate = false;
  double lambda_min = std::numeric_limits<double>::infinity();
  double bound = 0;
  double cost = 0;

  for (std::size_t c = 0; c < problems.size(); ++c) {
    const ComponentProblem& p = problems[c];
    ComponentSolution s = solver(p, options);
    if (s.rotations.size() != p.size()) {
      throw Error(std::string("graph method ") + method + " returned " + std::to_string(s.rotations.size()) +
                  " rotations for " + std::to_string(p.size()) + " views");
    }
    // Gauge: the anchor to the identity, every rotation exactly orthonormal.
    const Eigen::Matrix3d anchor_inverse = s.rotations[p.anchor].transpose();
    for (Eigen::Matrix3d& r : s.rotations) r = closest_rotation(Eigen::Matrix3d(anchor_inverse * r));
    s.rotations[p.anchor].setIdentity();
    if (options.covariance && s.covariance.empty()) {
      s.covariance = per_view_covariance(p, s.rotations, s.edge_weight);
      if (!s.covariance.empty() && std::isnan(s.covariance.back()(0, 0)) && std::isnan(s.covariance.front()(0, 0))) {
        s.warnings.push_back("per-view covariance not computed for the component anchored at view " +
                             std::to_string(p.ids[p.anchor]) + ": its sparse factor exceeds the size limit (NaN)");
      }
    }
    GraphComponent component;
    component.anchor = p.ids[p.anchor];
    component.views = p.size();
    component.edges = p.edges.size();
    component.cost = s.cost;
    component.iterations = s.iterations;
    component.converged = s.converged;
    component.certified = s.certified;
    component.lambda_min = s.lambda_min;
    component.suboptimality_bound = s.suboptimality_bound;
    component.staircase_rank = s.staircase_rank;
    result.components.push_back(component);

    std::vector<Eigen::Quaterniond> q(p.size());
    for (std::size_t v = 0; v < p.size(); ++v) q[v] = canonical(quat_from_matrix(s.rotations[v]));
    for (std::size_t k = 0; k < p.edges.size(); ++k) {
      const ComponentEdge& e = p.edges[k];
      const double r = edge_residual_rad(graph.edges[e.input], q[e.i], q[e.j]);
      result.edge_residual_rad[e.input] = r;
      if (!s.edge_weight.empty()) result.edge_weight[e.input] = s.edge_weight[k];
      result.edge_outlier[e.input] =
          s.edge_outlier.empty() ? static_cast<std::uint8_t>(r > options.outlier_threshold_rad) : s.edge_outlier[k];
    }
    for (std::size_t v = 0; v < p.size(); ++v) {
      const int global = index.at(p.ids[v]);
      rotation_of_view[global] = q[v];
      if (options.covariance) covariance_of_view[global] = s.covariance.at(v);
    }
    cost += s.cost;
    result.iterations = std::max(result.iterations, s.iterations);
    result.converged = result.converged && s.converged;
    if (s.certificate_computed) {
      any_certificate = true;
      all_certified = all_certified && s.certified;
      lambda_min = std::min(lambda_min, s.lambda_min);
      bound += s.suboptimality_bound;
    } else {
      all_certified = false;
    }
    for (std::string& w : s.warnings) result.warnings.push_back(std::move(w));
  }

  result.rotations.resize(solved.size());
  result.component_of.resize(solved.size());
  for (std::size_t v = 0; v < solved.size(); ++v) {
    result.rotations[v] = ViewRotation{solved[v], rotation_of_view[v]};
    result.component_of[v] = static_cast<std::size_t>(component_of_view[v]);
  }
  result.covariance = std::move(covariance_of_view);
  result.outlier_edges = static_cast<std::size_t>(
      std::count(result.edge_outlier.begin(), result.edge_outlier.end(), std::uint8_t{1}));
  result.cost = cost;
  result.chordal_cost = 0;
  for (const ComponentProblem& p : problems) {
    for (const ComponentEdge& e : p.edges) {
      const Eigen::Matrix3d Ri = matrix_from_quat(rotation_of_view[index.at(p.ids[e.i])]);
      const Eigen::Matrix3d Rj = matrix_from_quat(rotation_of_view[index.at(p.ids[e.j])]);
      result.chordal_cost += e.kappa * (Rj - Ri * e.R_ij).squaredNorm();
    }
  }
  result.certificate_computed = any_certificate;
  result.certified = any_certificate && all_certified;
  if (any_certificate) {
    result.lambda_min = lambda_min;
    result.suboptimality_bound = bound;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
