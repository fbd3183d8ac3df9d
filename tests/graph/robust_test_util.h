// Synthetic view graphs for the robust and Ceres tests: Erdos-Renyi graphs
// over random true rotations, Gaussian noise in the right tangent of each
// R_ij (the edge's information is its inverse covariance), a share of edges
// replaced by uniform random rotations (outliers).
#pragma once

#include <algorithm>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/distance.h"
#include "rotkit/core/random.h"
#include "rotkit/core/so3.h"
#include "rotkit/core/view_graph.h"
#include "rotkit/graph/graph.h"

namespace rotkit {
namespace graph {
namespace testing_util {

struct SyntheticGraph {
  ViewGraph graph;
  std::vector<Eigen::Quaterniond> truth;  // by view id 0..n-1
  std::vector<std::uint8_t> outlier;      // per edge
};

struct GraphSpec {
  int views = 100;
  double edge_probability = 0.1;
  double noise_rad = 0;  // per-axis sigma (isotropic)
  double outlier_fraction = 0;
  bool anisotropic = false;  // random information per edge (noise drawn from it)
  std::uint64_t seed = 1;
};

/// A connected Erdos-Renyi graph: a random spanning path through all views
/// (so that it is connected whatever p) plus every other pair with
/// probability p. Views are numbered 0..n-1.
inline SyntheticGraph erdos_renyi(const GraphSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  SyntheticGraph s;
  for (int v = 0; v < spec.views; ++v) s.truth.push_back(uniform_rotation<double>(rng));
  std::vector<int> order(spec.views);
  for (int v = 0; v < spec.views; ++v) order[v] = v;
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<std::pair<int, int>> pairs;
  std::vector<std::vector<char>> used(spec.views, std::vector<char>(spec.views, 0));
  for (int k = 0; k + 1 < spec.views; ++k) {
    pairs.emplace_back(order[k], order[k + 1]);
    used[order[k]][order[k + 1]] = used[order[k + 1]][order[k]] = 1;
  }
  for (int a = 0; a < spec.views; ++a)
    for (int b = a + 1; b < spec.views; ++b)
      if (!used[a][b] && uniform(rng) < spec.edge_probability) pairs.emplace_back(a, b);
  std::shuffle(pairs.begin(), pairs.end(), rng);
  for (const auto& [a, b] : pairs) {
    RelativeRotation e;
    // Both directions occur: R_ij = R_i^T R_j from the lower or higher id.
    const bool flip = uniform(rng) < 0.5;
    e.from = flip ? b : a;
    e.to = flip ? a : b;
    const Eigen::Quaterniond exact = s.truth[e.from].conjugate() * s.truth[e.to];
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity() * spec.noise_rad * spec.noise_rad;
    if (spec.anisotropic) {
      // Per-axis sigmas in [0.5, 2] x noise, in a random frame.
      const Eigen::Matrix3d frame = uniform_rotation<double>(rng).toRotationMatrix();
      const Eigen::Vector3d sig(0.5 + 1.5 * uniform(rng), 0.5 + 1.5 * uniform(rng), 0.5 + 1.5 * uniform(rng));
      covariance = frame * (sig * spec.noise_rad).array().square().matrix().asDiagonal() * frame.transpose();
    }
    const bool is_outlier = uniform(rng) < spec.outlier_fraction;
    if (is_outlier) {
      e.rotation = uniform_rotation<double>(rng);
    } else if (spec.noise_rad > 0) {
      const Eigen::LLT<Eigen::Matrix3d> llt(covariance);
      std::normal_distribution<double> normal(0.0, 1.0);
      const double z0 = normal(rng), z1 = normal(rng), z2 = normal(rng);
      const Eigen::Vector3d noise = llt.matrixL() * Eigen::Vector3d(z0, z1, z2);
      e.rotation = (exact * so3::exp_quat(noise)).normalized();
    } else {
      e.rotation = exact.normalized();
    }
    if (spec.noise_rad > 0) e.information = covariance.inverse();
    e.information = 0.5 * (e.information + e.information.transpose());
    s.graph.edges.push_back(e);
    s.outlier.push_back(is_outlier ? 1 : 0);
  }
  s.graph.source = "erdos-renyi";
  return s;
}

/// Angles between each estimated view and the truth in the anchor's gauge
/// (the driver fixes the anchor to the identity: R_i ~ R_anchor^T R_i_true).
inline std::vector<double> errors_against_truth(const GraphResult& r, const std::vector<Eigen::Quaterniond>& truth,
                                                ViewId anchor) {
  std::vector<double> errors;
  for (const ViewRotation& v : r.rotations) {
    const Eigen::Quaterniond expected = truth[anchor].conjugate() * truth[v.id];
    errors.push_back(geodesic_distance(v.rotation, expected));
  }
  return errors;
}

inline double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  const std::size_t n = x.size();
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

inline double max_of(const std::vector<double>& x) { return *std::max_element(x.begin(), x.end()); }

}  // namespace testing_util
}  // namespace graph
}  // namespace rotkit
