// Maximum-weight spanning tree initialization (Govindu 2006; Chatterjee and
// Govindu 2018, sec. 4): the most trusted edges that connect every view,
// rotations chained from the anchor, R_j = R_i R_ij along each tree edge.
#include <algorithm>
#include <numeric>
#include <queue>

#include "problem.h"

namespace rotkit {
namespace graph {
namespace detail {

std::vector<Eigen::Matrix3d> spanning_tree_rotations(const ComponentProblem& problem,
                                                     const std::vector<double>& weights) {
  const std::size_t n = problem.size();
  const std::size_t m = problem.edges.size();
  auto weight = [&](std::size_t k) { return weights.empty() ? problem.edges[k].kappa : weights[k]; };
  // Kruskal, heaviest first; ties by input order, so the tree is reproducible.
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return weight(a) > weight(b); });
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  // Tree adjacency: (neighbour, edge index).
  std::vector<std::vector<std::pair<int, std::size_t>>> tree(n);
  for (std::size_t k : order) {
    const ComponentEdge& e = problem.edges[k];
    const int a = find(e.i), b = find(e.j);
    if (a == b) continue;
    parent[a] = b;
    tree[e.i].emplace_back(e.j, k);
    tree[e.j].emplace_back(e.i, k);
  }
  std::vector<Eigen::Matrix3d> rotations(n, Eigen::Matrix3d::Identity());
  std::vector<char> seen(n, 0);
  std::queue<int> queue;
  queue.push(problem.anchor);
  seen[problem.anchor] = 1;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop();
    for (const auto& [w, k] : tree[v]) {
      if (seen[w]) continue;
      seen[w] = 1;
      const ComponentEdge& e = problem.edges[k];
      // R_j = R_i R_ij, or R_i = R_j R_ij^T when walking the edge backwards.
      rotations[w] = (e.i == v) ? Eigen::Matrix3d(rotations[v] * e.R_ij)
                                : Eigen::Matrix3d(rotations[v] * e.R_ij.transpose());
      queue.push(w);
    }
  }
  return rotations;
}

ComponentSolution solve_spanning_tree(const ComponentProblem& problem, const GraphOptions&) {
  ComponentSolution s;
  s.rotations = spanning_tree_rotations(problem);
  s.cost = component_chordal_cost(problem, s.rotations);
  return s;
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
