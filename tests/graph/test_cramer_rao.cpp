// The Cramer-Rao bound: closed forms (a path and a tree grow linearly with
// the distance to the anchor; a cycle; the complete graph's Laplacian and its
// pseudo-inverse), a dense reference whose Fisher information is built from
// numerically differentiated residuals (independent of the transport
// formula), gauge invariance, and a Monte Carlo of the spanning tree on trees
// (there the maximum-likelihood estimator) within 10% of the bound.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <map>
#include <queue>

#include "graph_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/core/so3.h"
#include "rotkit/graph/cramer_rao.h"
#include "rotkit/graph/evaluate.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {
namespace {

using namespace rotkit_test;

const ViewBound& bound_of(const CramerRaoBound& b, ViewId id) {
  for (const ViewBound& v : b.views)
    if (v.id == id) return v;
  throw std::runtime_error("no view " + std::to_string(id));
}

TEST(GraphCramerRao, PathGrowsLinearlyWithTheDistanceToTheAnchor) {
  std::mt19937_64 rng(61);
  const int n = 12;
  const double sigma = 0.01;
  const PlantedGraph g = planted_graph(path_pairs(n), contiguous_ids(n), 0.0, rng);
  const CramerRaoBound b = cramer_rao_bound(g.graph, sigma);
  ASSERT_TRUE(b.computed);
  ASSERT_EQ(b.views.size(), static_cast<std::size_t>(n));
  ASSERT_EQ(b.anchors, std::vector<ViewId>{0});
  double mean = 0;
  for (int k = 0; k < n; ++k) {
    // Chaining k independent edges: 3 sigma^2 per edge.
    EXPECT_NEAR(bound_of(b, k).anchored_rad2, 3 * sigma * sigma * k, 1e-12 * sigma * sigma * n) << k;
    mean += 3 * sigma * sigma * k / n;
  }
  EXPECT_NEAR(b.mean_squared_error_rad2, mean, 1e-12 * mean);
  EXPECT_NEAR(b.rms_error_rad, std::sqrt(mean), 1e-12);
  // Anchored in the middle: the distance either way.
  const CramerRaoBound m = cramer_rao_bound(g.graph, sigma, {}, ViewId{4});
  for (int k = 0; k < n; ++k) EXPECT_NEAR(bound_of(m, k).anchored_rad2, 3 * sigma * sigma * std::abs(k - 4), 1e-15) << k;
  // Intrinsic on a path: L^+ of the path, from its closed form as the
  // pseudo-inverse of a tree Laplacian: tr(L^+) = sum_{i<j} R_ij / n (the
  // Kirchhoff index over n; effective resistances R_ij = |i - j| on a path).
  double resistance_sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) resistance_sum += (j - i);
  EXPECT_NEAR(b.intrinsic_mean_squared_error_rad2, 3 * sigma * sigma * resistance_sum / n / n, 1e-15);
}

TEST(GraphCramerRao, TreeWithAnisotropicNoiseSumsTheCovarianceTraces) {
  std::mt19937_64 rng(62);
  const int n = 40;
  PlantedGraph g = planted_graph(tree_pairs(n, rng), contiguous_ids(n), 0.0, rng);
  std::uniform_real_distribution<double> u(-1, 1);
  std::map<std::pair<ViewId, ViewId>, double> trace_sigma;
  for (RelativeRotation& e : g.graph.edges) {
    Eigen::Matrix3d a;
    for (int k = 0; k < 9; ++k) a(k / 3, k % 3) = u(rng);
    e.information = 1e4 * (a * a.transpose() + 0.1 * Eigen::Matrix3d::Identity());
    trace_sigma[{std::min(e.from, e.to), std::max(e.from, e.to)}] = e.information.inverse().trace();
  }
  const CramerRaoBound b = cramer_rao_bound(g.graph, 0.0, g.truth);
  // Along the tree from the anchor (view 0): the summed tr(Sigma) of the path.
  std::map<ViewId, double> expected{{0, 0.0}};
  std::queue<ViewId> queue;
  queue.push(0);
  while (!queue.empty()) {
    const ViewId v = queue.front();
    queue.pop();
    for (const auto& [pair, t] : trace_sigma) {
      const ViewId w = pair.first == v ? pair.second : pair.second == v ? pair.first : -1;
      if (w >= 0 && !expected.count(w)) {
        expected[w] = expected[v] + t;
        queue.push(w);
      }
    }
  }
  for (const auto& [id, value] : expected) EXPECT_NEAR(bound_of(b, id).anchored_rad2, value, 1e-9 * (1e-4 + value)) << id;
}

TEST(GraphCramerRao, CycleAndCompleteGraphClosedForms) {
  std::mt19937_64 rng(63);
  const double sigma = 0.02, s2 = sigma * sigma;
  {
    // Cycle of n: the effective resistance from the anchor to view k is k (n - k) / n.
    const int n = 15;
    const PlantedGraph g = planted_graph(cycle_pairs(n), contiguous_ids(n), 0.0, rng);
    const CramerRaoBound b = cramer_rao_bound(g.graph, sigma);
    for (int k = 0; k < n; ++k) EXPECT_NEAR(bound_of(b, k).anchored_rad2, 3 * s2 * k * (n - k) / n, 1e-15) << k;
    // Intrinsic: every view alike by symmetry, so L^+_ii = tr(L^+) / n, and
    // n tr(L^+) = sum over pairs of effective resistances (the Kirchhoff
    // index) = (n / 2) sum_k R_0k.
    double sum = 0;
    for (int k = 0; k < n; ++k) sum += static_cast<double>(k) * (n - k) / n;
    for (int k = 0; k < n; ++k) EXPECT_NEAR(bound_of(b, k).intrinsic_rad2, 3 * s2 * sum / (2.0 * n), 1e-15) << k;
  }
  {
    // Complete graph K_n, weights w = 1 / sigma^2: L = w (n I - 1 1^T),
    // L^+ = (I - 1 1^T / n) / (w n), so L^+_ii = (n - 1) / (w n^2); without
    // the anchor (n I - 1 1^T)^-1 = (I + 1 1^T) / n, diagonal 2 / (w n).
    const int n = 9;
    const PlantedGraph g = planted_graph(complete_pairs(n), contiguous_ids(n), 0.0, rng);
    const CramerRaoBound b = cramer_rao_bound(g.graph, sigma);
    for (int k = 0; k < n; ++k) {
      EXPECT_NEAR(bound_of(b, k).anchored_rad2, k == 0 ? 0.0 : 3 * s2 * 2.0 / n, 1e-15) << k;
      EXPECT_NEAR(bound_of(b, k).intrinsic_rad2, 3 * s2 * (n - 1.0) / (n * n), 1e-15) << k;
    }
    EXPECT_NEAR(b.intrinsic_mean_squared_error_rad2, 3 * s2 * (n - 1.0) / (n * n), 1e-15);
  }
}

// The Fisher information J^T Omega J with J the numerical derivative of the
// residuals log(R_ij^T R_i^T R_j) in the world perturbations R_i = exp(eps_i) R_i_true.
Eigen::MatrixXd numeric_fisher(const ViewGraph& graph, const std::vector<ViewRotation>& truth) {
  const int n = static_cast<int>(truth.size());
  std::vector<Eigen::Matrix3d> R;
  for (const ViewRotation& t : truth) R.push_back(t.rotation.toRotationMatrix());
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  const double h = 1e-6;
  for (const RelativeRotation& e : graph.edges) {
    const Eigen::Matrix3d Rij = e.rotation.toRotationMatrix();
    Eigen::Matrix<double, 3, 6> J;
    for (int side = 0; side < 2; ++side) {
      for (int a = 0; a < 3; ++a) {
        Eigen::Vector3d d = Eigen::Vector3d::Zero();
        d[a] = h;
        auto residual = [&](double s) {
          Eigen::Matrix3d Ri = R[e.from], Rj = R[e.to];
          if (side == 0) Ri = so3::exp(Eigen::Vector3d(s * d)) * Ri;
          else Rj = so3::exp(Eigen::Vector3d(s * d)) * Rj;
          return so3::log(Eigen::Matrix3d(Rij.transpose() * Ri.transpose() * Rj));
        };
        J.col(3 * side + a) = (residual(1) - residual(-1)) / (2 * h);
      }
    }
    const Eigen::Matrix<double, 6, 6> block = J.transpose() * e.information * J;
    const int idx[2] = {static_cast<int>(e.from), static_cast<int>(e.to)};
    for (int p = 0; p < 2; ++p)
      for (int q = 0; q < 2; ++q) F.block<3, 3>(3 * idx[p], 3 * idx[q]) += block.block<3, 3>(3 * p, 3 * q);
  }
  return F;
}

TEST(GraphCramerRao, MatchesADenseFisherInformationFromNumericDerivatives) {
  std::mt19937_64 rng(64);
  const int n = 30;
  PlantedGraph g = planted_graph(erdos_renyi_pairs(n, 0.2, rng), contiguous_ids(n), 0.0, rng);
  std::uniform_real_distribution<double> u(-1, 1);
  for (RelativeRotation& e : g.graph.edges) {
    Eigen::Matrix3d a;
    for (int k = 0; k < 9; ++k) a(k / 3, k % 3) = u(rng);
    e.information = 100 * (a * a.transpose() + 0.2 * Eigen::Matrix3d::Identity());
  }
  const Eigen::MatrixXd F = numeric_fisher(g.graph, g.truth);
  const int anchor = 7;
  // Anchored: remove the anchor's rows and columns.
  std::vector<int> keep;
  for (int k = 0; k < 3 * n; ++k)
    if (k / 3 != anchor) keep.push_back(k);
  Eigen::MatrixXd Fa(keep.size(), keep.size());
  for (std::size_t r = 0; r < keep.size(); ++r)
    for (std::size_t c = 0; c < keep.size(); ++c) Fa(r, c) = F(keep[r], keep[c]);
  const Eigen::MatrixXd Ga = Fa.inverse();
  // Intrinsic: the pseudo-inverse from the eigendecomposition (3 null directions).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (F + F.transpose()));
  Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  for (int k = 3; k < 3 * n; ++k) pinv += eig.eigenvectors().col(k) * eig.eigenvectors().col(k).transpose() / eig.eigenvalues()[k];
  EXPECT_LT(std::abs(eig.eigenvalues()[2]), 1e-6 * eig.eigenvalues()[3]);

  const CramerRaoBound b = cramer_rao_bound(g.graph, 0.0, g.truth, ViewId{anchor});
  ASSERT_TRUE(b.computed);
  for (int v = 0; v < n; ++v) {
    const int r = v < anchor ? v : v - 1;
    const double anchored = v == anchor ? 0.0 : Ga.block<3, 3>(3 * r, 3 * r).trace();
    EXPECT_NEAR(bound_of(b, v).anchored_rad2, anchored, 1e-6 * anchored + 1e-12) << v;
    const double intrinsic = pinv.block<3, 3>(3 * v, 3 * v).trace();
    EXPECT_NEAR(bound_of(b, v).intrinsic_rad2, intrinsic, 1e-6 * intrinsic) << v;
  }

  // The same bound whatever the global frame of the truth.
  std::vector<ViewRotation> moved = g.truth;
  const Eigen::Quaterniond G = uniform_rotation<double>(rng);
  for (ViewRotation& t : moved) t.rotation = G * t.rotation;
  const CramerRaoBound c = cramer_rao_bound(g.graph, 0.0, moved, ViewId{anchor});
  EXPECT_NEAR(c.mean_squared_error_rad2, b.mean_squared_error_rad2, 1e-12 * b.mean_squared_error_rad2);
  EXPECT_NEAR(c.intrinsic_mean_squared_error_rad2, b.intrinsic_mean_squared_error_rad2,
              1e-12 * b.intrinsic_mean_squared_error_rad2);
  // Without the truth: the spanning tree's rotations of this noise-free graph, the same bound.
  const CramerRaoBound d = cramer_rao_bound(g.graph, 0.0, {}, ViewId{anchor});
  EXPECT_NEAR(d.mean_squared_error_rad2, b.mean_squared_error_rad2, 1e-9 * b.mean_squared_error_rad2);
}

TEST(GraphCramerRao, IsotropicInformationPerEdgeUsesTheWeightedLaplacian) {
  // Per-edge isotropic information w_e I: F = L_w kron I3; on a path the
  // anchored bound is 3 sum 1 / w_e along the path.
  std::mt19937_64 rng(65);
  PlantedGraph g = planted_graph(path_pairs(6), contiguous_ids(6), 0.0, rng);
  double expected = 0;
  std::vector<double> along{0.0};
  for (std::size_t k = 0; k < g.graph.edges.size(); ++k) {
    const double w = 100.0 * (k + 1);
    g.graph.edges[k].information = w * Eigen::Matrix3d::Identity();
    expected += 3.0 / w;
    along.push_back(expected);
  }
  const CramerRaoBound b = cramer_rao_bound(g.graph, 0.0);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(bound_of(b, k).anchored_rad2, along[k], 1e-15) << k;
}

TEST(GraphCramerRao, ComponentsAndBadInput) {
  std::mt19937_64 rng(66);
  PlantedGraph a = planted_graph(path_pairs(3), {1, 2, 3}, 0.0, rng);
  const PlantedGraph c = planted_graph(path_pairs(2), {10, 11}, 0.0, rng);
  for (const RelativeRotation& e : c.graph.edges) a.graph.edges.push_back(e);
  const CramerRaoBound b = cramer_rao_bound(a.graph, 0.1);
  EXPECT_EQ(b.anchors, (std::vector<ViewId>{1, 10}));
  EXPECT_NEAR(bound_of(b, 11).anchored_rad2, 0.03, 1e-15);
  EXPECT_EQ(bound_of(b, 11).component, 1u);
  EXPECT_NEAR(bound_of(b, 3).anchored_rad2, 0.06, 1e-15);
  EXPECT_THROW(cramer_rao_bound(a.graph, std::nan("")), InvalidInput);
  EXPECT_THROW(cramer_rao_bound(ViewGraph{}, 0.1), InvalidInput);
  std::vector<ViewRotation> partial = {{1, Eigen::Quaterniond::Identity()}};
  a.graph.edges[0].information(0, 1) = a.graph.edges[0].information(1, 0) = 0.5;  // anisotropic: needs the truth
  EXPECT_THROW(cramer_rao_bound(a.graph, 0.0, partial), InvalidInput);
  EXPECT_THROW(cramer_rao_bound(a.graph, 0.1, {}, ViewId{99}), InvalidInput);
}

TEST(GraphCramerRao, SpanningTreeOnATreeMatchesTheBoundByMonteCarlo) {
  // On a tree the spanning tree is the maximum-likelihood estimator and,
  // at small noise, efficient: its mean squared error (anchored gauge, no
  // alignment) must match the bound.
  std::mt19937_64 rng(67);
  const int n = 30, trials = 300;
  const double sigma = 0.02;
  const PlantedGraph clean = planted_graph(tree_pairs(n, rng), contiguous_ids(n), 0.0, rng);
  const CramerRaoBound b = cramer_rao_bound(clean.graph, sigma);
  double mse = 0, aligned_mse = 0;
  for (int t = 0; t < trials; ++t) {
    ViewGraph g = clean.graph;
    for (RelativeRotation& e : g.edges) e.rotation = perturb_gaussian(e.rotation, sigma, rng);
    const GraphResult r = average_graph(g, "spanning-tree");
    const double rms = compare_to_truth(r, clean.truth).rms_rad;
    aligned_mse += rms * rms / trials;
    for (const ViewRotation& v : r.rotations) {
      const Eigen::Quaterniond expected = clean.truth[0].rotation.conjugate() * clean.truth[v.id].rotation;
      const double d = geodesic_distance(v.rotation, expected);
      mse += d * d / (n * trials);
    }
  }
  EXPECT_NEAR(mse / b.mean_squared_error_rad2, 1.0, 0.1) << mse << " vs " << b.mean_squared_error_rad2;
  // After the gauge alignment of the evaluation: the intrinsic bound (the
  // L1 alignment is slightly less efficient than the least-squares one the
  // bound assumes, well within the 10%).
  EXPECT_NEAR(aligned_mse / b.intrinsic_mean_squared_error_rad2, 1.0, 0.1)
      << aligned_mse << " vs " << b.intrinsic_mean_squared_error_rad2;
  EXPECT_LT(b.intrinsic_mean_squared_error_rad2, 0.8 * b.mean_squared_error_rad2);
}

}  // namespace
}  // namespace graph
}  // namespace rotkit

namespace rotkit {
namespace graph {
namespace {

TEST(GraphCramerRao, EstimatedMeansOfALargeCirculantMatchItsSpectrum) {
  // A circulant graph (view k joined to k + s mod n for s in {1, 37, 251,
  // 613, 1129, 1409}) is an expander whose Laplacian factor fills in, so
  // the means are estimated (Hutchinson); its spectrum is known in closed form,
  // lambda_k = sum_s 2 (1 - cos(2 pi k s / n)) / sigma^2, and it is vertex
  // transitive: intrinsic mean = 3 tr(L^+) / n, anchored mean = 2 * 3 tr(L^+) / n
  // (the mean effective resistance to the anchor, sum_i R_ia = 2 tr L^+).
  const int n = 8000;
  const double sigma = 0.01;
  const int jumps[] = {1, 37, 251, 613, 1129, 1409};
  std::mt19937_64 rng(68);
  rotkit_test::Pairs pairs;
  for (int k = 0; k < n; ++k)
    for (int s : jumps) pairs.emplace_back(k, (k + s) % n);
  const rotkit_test::PlantedGraph g = rotkit_test::planted_graph(pairs, rotkit_test::contiguous_ids(n), 0.0, rng);
  double trace = 0;
  for (int k = 1; k < n; ++k) {
    double lambda = 0;
    for (int s : jumps) lambda += 2 * (1 - std::cos(2 * 3.141592653589793 * k * s / n));
    trace += sigma * sigma / lambda;
  }
  const CramerRaoBound b = cramer_rao_bound(g.graph, sigma);
  ASSERT_TRUE(b.computed);
  ASSERT_FALSE(b.exact) << "expected the estimated path: " << b.reason;
  EXPECT_TRUE(std::isnan(b.views[5].intrinsic_rad2));
  EXPECT_GT(b.mean_standard_error_rad2, 0.0);
  EXPECT_LT(b.mean_standard_error_rad2, 3e-3 * b.intrinsic_mean_squared_error_rad2);
  // Within four standard errors (and 1%).
  const double tolerance = std::min(4 * b.mean_standard_error_rad2, 0.01 * 3 * trace / n);
  EXPECT_NEAR(b.intrinsic_mean_squared_error_rad2, 3 * trace / n, tolerance);
  EXPECT_NEAR(b.mean_squared_error_rad2, 6 * trace / n, tolerance);
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
