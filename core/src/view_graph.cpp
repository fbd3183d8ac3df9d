#include "rotkit/core/view_graph.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/Cholesky>

#include "rotkit/core/error.h"

namespace rotkit {

namespace {

std::string where(const ViewGraph& graph, const RelativeRotation& edge, std::size_t k) {
  const std::string source = graph.source.empty() ? "graph" : graph.source;
  if (edge.line > 0) return source + ":" + std::to_string(edge.line) + ": ";
  return source + ": edge " + std::to_string(k) + ": ";
}

std::string edge_name(const RelativeRotation& e) {
  return "edge " + std::to_string(e.from) + " -> " + std::to_string(e.to);
}

// Empty when fine, else why not.
std::string information_problem(const Eigen::Matrix3d& info) {
  if (!info.allFinite()) return "its information matrix is not finite";
  const double scale = info.cwiseAbs().maxCoeff();
  if (!(scale > 0)) return "its information matrix is zero";
  if ((info - info.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return "its information matrix is not symmetric";
  Eigen::LLT<Eigen::Matrix3d> llt(info / scale);
  if (llt.info() != Eigen::Success) return "its information matrix is not positive definite";
  return {};
}

}  // namespace

double chordal_weight(const RelativeRotation& edge) {
  const std::string problem = information_problem(edge.information);
  if (!problem.empty()) throw InvalidInput(edge_name(edge) + ": " + problem);
  // tr(Omega^-1) from the Cholesky factor, at the information's own scale.
  const double scale = edge.information.cwiseAbs().maxCoeff();
  const Eigen::Matrix3d covariance =
      Eigen::LLT<Eigen::Matrix3d>(edge.information / scale).solve(Eigen::Matrix3d::Identity()) / scale;
  const double kappa = 6.0 / covariance.trace();
  if (!(kappa > 0) || !std::isfinite(kappa)) {
    throw InvalidInput(edge_name(edge) + ": its information matrix gives no finite positive weight");
  }
  return kappa;
}

double chordal_cost(const ViewGraph& graph, const std::vector<ViewRotation>& rotations) {
  std::unordered_map<ViewId, Eigen::Matrix3d> by_id;
  by_id.reserve(rotations.size());
  for (const ViewRotation& r : rotations) by_id[r.id] = r.rotation.normalized().toRotationMatrix();
  double cost = 0;
  for (std::size_t k = 0; k < graph.edges.size(); ++k) {
    const RelativeRotation& e = graph.edges[k];
    const auto i = by_id.find(e.from);
    const auto j = by_id.find(e.to);
    if (i == by_id.end() || j == by_id.end()) {
      throw InvalidInput(where(graph, e, k) + edge_name(e) + " names a view without a rotation");
    }
    cost += chordal_weight(e) *
            (j->second - i->second * e.rotation.normalized().toRotationMatrix()).squaredNorm();
  }
  return cost;
}

void check_view_graph(const ViewGraph& graph) {
  const std::string source = graph.source.empty() ? "graph" : graph.source;
  if (graph.edges.empty()) throw InvalidInput(source + ": no edges (a view graph needs relative rotations)");
  std::unordered_set<ViewId> declared;
  declared.reserve(graph.views.size());
  for (ViewId v : graph.views) {
    if (!declared.insert(v).second) throw InvalidInput(source + ": view " + std::to_string(v) + " is declared twice");
  }
  for (std::size_t k = 0; k < graph.edges.size(); ++k) {
    const RelativeRotation& e = graph.edges[k];
    if (e.from == e.to) {
      throw InvalidInput(where(graph, e, k) + edge_name(e) + " is a self-loop (a relative rotation needs two views)");
    }
    const Eigen::Vector4d q = e.rotation.coeffs();
    if (!q.allFinite()) throw InvalidInput(where(graph, e, k) + edge_name(e) + ": its rotation is not finite");
    if (std::abs(q.norm() - 1.0) > 1e-6) {
      throw InvalidInput(where(graph, e, k) + edge_name(e) + ": its quaternion has norm " + format_number(q.norm()) +
                         ", not 1");
    }
    const std::string problem = information_problem(e.information);
    if (!problem.empty()) throw InvalidInput(where(graph, e, k) + edge_name(e) + ": " + problem);
    if (!declared.empty()) {
      for (ViewId v : {e.from, e.to}) {
        if (!declared.count(v)) {
          throw InvalidInput(where(graph, e, k) + edge_name(e) + " names view " + std::to_string(v) +
                             ", which the file does not declare");
        }
      }
    }
  }
}

}  // namespace rotkit
