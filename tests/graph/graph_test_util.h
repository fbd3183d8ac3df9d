// Shared helpers of the graph tests: synthetic view graphs with known
// absolute rotations (generated here, no data files), and the measurement of
// an answer against them.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "rotkit/core/distance.h"
#include "rotkit/core/random.h"
#include "rotkit/graph/graph.h"

namespace rotkit_test {

using rotkit::RelativeRotation;
using rotkit::ViewGraph;
using rotkit::ViewId;
using rotkit::ViewRotation;

/// A graph together with the absolute rotations it was made from.
struct PlantedGraph {
  ViewGraph graph;
  std::vector<ViewRotation> truth;  ///< sorted by id
};

/// The edge a -> b measuring R_ab = R_a^T R_b exactly (times exp(noise)).
inline RelativeRotation planted_edge(ViewId a, ViewId b, const Eigen::Quaterniond& qa, const Eigen::Quaterniond& qb,
                                     const Eigen::Quaterniond& noise = Eigen::Quaterniond::Identity()) {
  RelativeRotation e;
  e.from = a;
  e.to = b;
  e.rotation = (qa.conjugate() * qb * noise).normalized();
  return e;
}

/// Index pairs of a topology on n views.
using Pairs = std::vector<std::pair<int, int>>;

inline Pairs path_pairs(int n) {
  Pairs p;
  for (int k = 0; k + 1 < n; ++k) p.emplace_back(k, k + 1);
  return p;
}
inline Pairs cycle_pairs(int n) {
  Pairs p = path_pairs(n);
  p.emplace_back(n - 1, 0);
  return p;
}
/// A random recursive tree: view k hangs from a uniformly drawn earlier view.
inline Pairs tree_pairs(int n, std::mt19937_64& rng) {
  Pairs p;
  for (int k = 1; k < n; ++k) p.emplace_back(std::uniform_int_distribution<int>(0, k - 1)(rng), k);
  return p;
}
inline Pairs complete_pairs(int n) {
  Pairs p;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) p.emplace_back(a, b);
  return p;
}
/// A cycle with `chords` extra random edges.
inline Pairs cycle_with_chords_pairs(int n, int chords, std::mt19937_64& rng) {
  Pairs p = cycle_pairs(n);
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int k = 0; k < chords; ++k) {
    const int a = pick(rng), b = pick(rng);
    if (a != b) p.emplace_back(a, b);
  }
  return p;
}
/// Erdos-Renyi G(n, prob) plus a path through every view (so it is connected).
inline Pairs erdos_renyi_pairs(int n, double prob, std::mt19937_64& rng) {
  Pairs p = path_pairs(n);
  std::bernoulli_distribution keep(prob);
  for (int a = 0; a < n; ++a)
    for (int b = a + 2; b < n; ++b)
      if (keep(rng)) p.emplace_back(a, b);
  return p;
}

/// A graph on views ids[k] with random rotations, one edge per pair (its
/// direction drawn at random), each measurement perturbed by Gaussian noise
/// of sigma_rad per axis in its right tangent.
inline PlantedGraph planted_graph(const Pairs& pairs, const std::vector<ViewId>& ids, double sigma_rad,
                                  std::mt19937_64& rng) {
  PlantedGraph g;
  std::vector<Eigen::Quaterniond> q;
  for (std::size_t k = 0; k < ids.size(); ++k) q.push_back(rotkit::uniform_rotation<double>(rng));
  std::bernoulli_distribution flip(0.5);
  for (const auto& [a, b] : pairs) {
    const Eigen::Quaterniond noise = sigma_rad > 0
                                         ? rotkit::perturb_gaussian(Eigen::Quaterniond::Identity(), sigma_rad, rng)
                                         : Eigen::Quaterniond::Identity();
    if (flip(rng)) {
      g.graph.edges.push_back(planted_edge(ids[b], ids[a], q[b], q[a], noise));
    } else {
      g.graph.edges.push_back(planted_edge(ids[a], ids[b], q[a], q[b], noise));
    }
  }
  for (std::size_t k = 0; k < ids.size(); ++k) g.truth.push_back(ViewRotation{ids[k], q[k]});
  std::sort(g.truth.begin(), g.truth.end(), [](const ViewRotation& x, const ViewRotation& y) { return x.id < y.id; });
  g.graph.source = "planted";
  return g;
}

inline std::vector<ViewId> contiguous_ids(int n) {
  std::vector<ViewId> ids(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) ids[static_cast<std::size_t>(k)] = k;
  return ids;
}

/// The largest angle between the answer and the truth after removing the
/// anchored gauge of each component: R_i ~ R_anchor_true^T R_i_true.
inline double max_error_in_anchor_gauge(const rotkit::graph::GraphResult& r, const std::vector<ViewRotation>& truth) {
  std::map<ViewId, Eigen::Quaterniond> t;
  for (const ViewRotation& v : truth) t[v.id] = v.rotation;
  double worst = 0;
  for (std::size_t k = 0; k < r.rotations.size(); ++k) {
    const ViewId anchor = r.components.at(r.component_of[k]).anchor;
    const Eigen::Quaterniond expected = t.at(anchor).conjugate() * t.at(r.rotations[k].id);
    worst = std::max(worst, rotkit::geodesic_distance(r.rotations[k].rotation, expected));
  }
  return worst;
}

}  // namespace rotkit_test
