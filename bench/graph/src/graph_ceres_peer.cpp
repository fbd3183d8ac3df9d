// The peer of `rotkit bench graph`: the Ceres problem a user would write for
// rotation averaging without rotkit -- the textbook set-up of Ceres'
// pose_graph_3d example reduced to rotations:
//   one parameter block per view, an Eigen quaternion (x, y, z, w in memory)
//   on ceres::EigenQuaternionManifold;
//   per edge the autodiff residual r = L^T log(R_ij^T R_i^T R_j), with
//   information = L L^T, so that r^T r = e^T information e (the
//   information-weighted geodesic L2 cost);
//   the anchor of each component (the lowest id, as rotkit's gauge) held
//   constant; SPARSE_NORMAL_CHOLESKY, one thread, Ceres' default tolerances
//   and iteration limit;
//   started from the caller's initialization (the spanning tree).
// A peer, so it lives here and not in rotkit::graph.
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include <Eigen/Cholesky>

#include "graph_internal.h"
#include "rotkit/bench/graph_bench.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace bench {

namespace {

struct RelativeRotationError {
  RelativeRotationError(const Eigen::Quaterniond& measured, const Eigen::Matrix3d& sqrt_information_t)
      : measured_inverse(measured.conjugate()), sqrt_information_t(sqrt_information_t) {}

  template <typename T>
  bool operator()(const T* q_i_data, const T* q_j_data, T* residual_data) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_i(q_i_data), q_j(q_j_data);
    const Eigen::Quaternion<T> error = measured_inverse.cast<T>() * q_i.conjugate() * q_j;
    const T error_wxyz[4] = {error.w(), error.x(), error.y(), error.z()};
    T angle_axis[3];
    ceres::QuaternionToAngleAxis(error_wxyz, angle_axis);  // the shorter of q, -q: angle in [0, pi]
    Eigen::Map<Eigen::Matrix<T, 3, 1>> residual(residual_data);
    residual = sqrt_information_t.cast<T>() * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(angle_axis);
    return true;
  }

  static ceres::CostFunction* create(const RelativeRotation& edge) {
    const Eigen::Matrix3d lower = edge.information.llt().matrixL();
    return new ceres::AutoDiffCostFunction<RelativeRotationError, 3, 4, 4>(
        new RelativeRotationError(edge.rotation, lower.transpose()));
  }

  Eigen::Quaterniond measured_inverse;
  Eigen::Matrix3d sqrt_information_t;
};

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// One solve; the rotations in `initial`'s order.
std::vector<Eigen::Quaterniond> solve_once(const ViewGraph& graph, const GraphResult& initial,
                                           ceres::Solver::Summary* summary) {
  std::vector<Eigen::Quaterniond> q;
  q.reserve(initial.rotations.size());
  std::map<ViewId, std::size_t> index;
  for (std::size_t k = 0; k < initial.rotations.size(); ++k) {
    index[initial.rotations[k].id] = k;
    q.push_back(initial.rotations[k].rotation.normalized());
  }
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::EigenQuaternionManifold manifold;
  ceres::Problem problem(problem_options);
  for (const RelativeRotation& edge : graph.edges) {
    const auto from = index.find(edge.from), to = index.find(edge.to);
    if (from == index.end() || to == index.end()) {
      throw InvalidInput("ceres peer: the initialization has no rotation for an edge's view");
    }
    problem.AddResidualBlock(RelativeRotationError::create(edge), nullptr, q[from->second].coeffs().data(),
                             q[to->second].coeffs().data());
  }
  for (Eigen::Quaterniond& rotation : q) {
    if (problem.HasParameterBlock(rotation.coeffs().data())) {
      problem.SetManifold(rotation.coeffs().data(), &manifold);
    }
  }
  for (const GraphComponent& component : initial.components) {
    const auto anchor = index.find(component.anchor);
    if (anchor != index.end() && problem.HasParameterBlock(q[anchor->second].coeffs().data())) {
      problem.SetParameterBlockConstant(q[anchor->second].coeffs().data());
    }
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solve(options, &problem, summary);
  for (Eigen::Quaterniond& rotation : q) rotation.normalize();
  return q;
}

}  // namespace

MethodRun run_ceres_peer(const ViewGraph& graph, const GraphResult& initial, const std::vector<ViewRotation>* truth,
                         int repeats) {
  MethodRun run;
  run.method = kCeresPeerName;
  try {
    std::vector<Eigen::Quaterniond> q;
    ceres::Solver::Summary summary;
    run.seconds = std::numeric_limits<double>::infinity();
    for (int r = 0; r < std::max(1, repeats); ++r) {
      const double start = now_seconds();
      q = solve_once(graph, initial, &summary);
      run.seconds = std::min(run.seconds, now_seconds() - start);
    }
    GraphResult result;
    result.method = kCeresPeerName;
    result.component_of = initial.component_of;
    result.components = initial.components;
    for (std::size_t k = 0; k < q.size(); ++k) result.rotations.push_back({initial.rotations[k].id, q[k]});
    run.ok = true;
    run.views = result.rotations.size();
    run.components = result.components.size();
    run.cost = 2 * summary.final_cost;  // Ceres' cost is half the sum of squares
    run.chordal_cost = chordal_cost(graph, result.rotations);
    run.iterations = static_cast<int>(summary.iterations.size());
    run.converged = summary.termination_type == ceres::CONVERGENCE;
    std::map<ViewId, std::size_t> index;
    for (std::size_t k = 0; k < result.rotations.size(); ++k) index[result.rotations[k].id] = k;
    std::vector<double> residuals;
    for (const RelativeRotation& edge : graph.edges) {
      residuals.push_back(graph::edge_residual_rad(edge, q[index.at(edge.from)], q[index.at(edge.to)]));
    }
    detail_fill_residual_statistics(residuals, &run);
    if (truth) detail_fill_truth_errors(result, *truth, &run);
  } catch (const std::exception& e) {
    run.ok = false;
    run.failure = e.what();
  }
  return run;
}

}  // namespace bench
}  // namespace rotkit
