// The robust methods l1-irls and gnc-tls (graph/src/robust.cpp): noise-free
// recovery, accuracy under 40% outlier edges against the outlier-free
// answer, stationarity of the answer checked by finite differences of the
// cost each method states it minimizes, the outlier rules, edge reversal,
// the loss options, and the Madrid Metropolis graph.
#include <gtest/gtest.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <random>
#include <utility>
#include <vector>
#include <string>

#include "graph/robust_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/graph/methods.h"
#include "monte_carlo.h"

namespace rotkit {
namespace graph {
namespace {

using testing_util::erdos_renyi;
using testing_util::errors_against_truth;
using testing_util::GraphSpec;
using testing_util::max_of;
using testing_util::median;

constexpr double kDeg = 3.141592653589793238462643383279502884 / 180.0;

const char* const kRobustMethods[] = {"l1-irls", "gnc-tls"};

TEST(GraphRobust, NoiseFreeGraphsAreRecoveredTo1e9Rad) {
  for (const char* method : kRobustMethods) {
    for (std::uint64_t seed : {1u, 2u}) {
      GraphSpec spec;
      spec.views = 60;
      spec.edge_probability = 0.15;
      spec.seed = seed;
      const auto s = erdos_renyi(spec);
      const GraphResult r = average_graph(s.graph, method);
      ASSERT_EQ(r.rotations.size(), 60u);
      EXPECT_LT(max_of(errors_against_truth(r, s.truth, 0)), 1e-9) << method;
      EXPECT_TRUE(r.converged) << method;
      EXPECT_EQ(r.outlier_edges, 0u) << method;
      for (double w : r.edge_weight) EXPECT_NEAR(w, 1.0, 1e-12) << method;
    }
  }
}

// The issue's target: with 40% of the edges outliers (uniform random
// rotations), the median error against truth at most 1.2 times the
// outlier-free one. "Outlier-free" is the same graph with the outlier edges
// removed (the same inlier measurements), so that the ratio measures what the
// outliers cost and not the information lost with 40% fewer edges (an oracle
// that knew the outliers would reach 1.0; against a graph with as many edges,
// all inliers, even the oracle would be near sqrt(1 / 0.6) = 1.29).
void check_forty_percent_outliers(int views, double p, std::uint64_t seed) {
  GraphSpec spec;
  spec.views = views;
  spec.edge_probability = p;
  spec.noise_rad = 2 * kDeg;
  spec.outlier_fraction = 0.4;
  spec.seed = seed;
  const auto dirty = erdos_renyi(spec);
  ViewGraph clean = dirty.graph;
  clean.edges.clear();
  for (std::size_t k = 0; k < dirty.outlier.size(); ++k) {
    if (!dirty.outlier[k]) clean.edges.push_back(dirty.graph.edges[k]);
  }
  for (const char* method : kRobustMethods) {
    const auto start = std::chrono::steady_clock::now();
    const GraphResult rb = average_graph(dirty.graph, method);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const GraphResult ra = average_graph(clean, method);
    const double clean_median = median(errors_against_truth(ra, dirty.truth, 0));
    const double dirty_median = median(errors_against_truth(rb, dirty.truth, 0));
    std::size_t found = 0, planted = 0, false_alarms = 0, inliers = 0;
    for (std::size_t k = 0; k < dirty.outlier.size(); ++k) {
      if (dirty.outlier[k]) {
        ++planted;
        found += rb.edge_outlier[k];
      } else {
        ++inliers;
        false_alarms += rb.edge_outlier[k];
      }
    }
    std::printf("%s n=%d p=%.2f: median error %.4f deg outlier-free, %.4f deg with 40%% (ratio %.3f); "
                "%zu of %zu outliers flagged, %zu of %zu inliers flagged; %d iterations, converged %d, %.2f s\n",
                method, views, p, clean_median / kDeg, dirty_median / kDeg, dirty_median / clean_median, found, planted,
                false_alarms, inliers, rb.iterations, rb.converged ? 1 : 0, seconds);
    EXPECT_LE(dirty_median, 1.2 * clean_median) << method;
    EXPECT_LT(clean_median, 2 * kDeg) << method;  // sanity: about 2 sqrt(2 / degree) sqrt(3) deg
    // Flags against the planted outliers: nearly all found, few inliers lost
    // (2 deg per axis puts about 10% of the inliers' residuals beyond 5 deg).
    EXPECT_GT(found, 0.99 * planted) << method;
    EXPECT_LT(false_alarms, 0.15 * inliers) << method;
  }
}

TEST(GraphRobust, FortyPercentOutliersBarelyMoveTheMedianError) {
  // The target graph (n = 1000, p = 0.05) scaled down for the CI budget;
  // DISABLED_FortyPercentOutliersOnTheIssuesGraph runs the full size.
  // Under the sanitizers (tests/monte_carlo.h) half the views at the same degree.
  if (rotkit_test::kSanitized) {
    check_forty_percent_outliers(150, 0.24, 11);
  } else {
    check_forty_percent_outliers(300, 0.12, 11);
  }
}

TEST(GraphRobust, DISABLED_FortyPercentOutliersOnTheIssuesGraph) { check_forty_percent_outliers(1000, 0.05, 12); }

// The robust cost sum_e omega_e rho(|r_e|^2) / 2 of l1-irls at rotations by
// id (omega = 3 / tr(information^-1)), computed from the input graph.
double robust_cost(const ViewGraph& g, const std::vector<Eigen::Quaterniond>& R, const RobustLoss& loss,
                   const std::vector<double>& weight = {}) {
  double c = 0;
  for (std::size_t k = 0; k < g.edges.size(); ++k) {
    const RelativeRotation& e = g.edges[k];
    const double omega = 3.0 / e.information.inverse().trace();
    const double a = geodesic_distance(Eigen::Quaterniond(R[e.from] * e.rotation), R[e.to]);
    c += (weight.empty() ? 1.0 : weight[k]) * omega * loss.rho(a * a);
  }
  return 0.5 * c;
}

// Largest central-difference derivative of `cost` along each view's right
// tangent (the anchor, view 0, stays fixed).
template <typename Cost>
double largest_derivative(const GraphResult& r, const Cost& cost) {
  std::vector<Eigen::Quaterniond> R(r.rotations.size());
  for (const ViewRotation& v : r.rotations) R[v.id] = v.rotation;
  const double h = 1e-6;
  double largest = 0;
  for (std::size_t v = 1; v < R.size(); ++v) {
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<Eigen::Quaterniond> plus = R, minus = R;
      plus[v] = R[v] * so3::exp_quat(Eigen::Vector3d(h * Eigen::Vector3d::Unit(axis)));
      minus[v] = R[v] * so3::exp_quat(Eigen::Vector3d(-h * Eigen::Vector3d::Unit(axis)));
      largest = std::max(largest, std::abs(cost(plus) - cost(minus)) / (2 * h));
    }
  }
  return largest;
}

TEST(GraphRobust, L1IrlsAnswerIsAStationaryPointOfItsRobustCost) {
  GraphSpec spec;
  spec.views = 25;
  spec.edge_probability = 0.3;
  spec.noise_rad = 3 * kDeg;
  spec.outlier_fraction = 0.2;
  spec.anisotropic = true;
  spec.seed = 5;
  const auto s = erdos_renyi(spec);
  for (const RobustLoss& loss : {RobustLoss{LossKind::geman_mcclure, 5 * kDeg}, RobustLoss{LossKind::cauchy, 3 * kDeg},
                                 RobustLoss{LossKind::huber, 2 * kDeg}}) {
    GraphOptions o;
    o.loss = loss;
    o.max_iterations = 1000;
    // The default update tolerance (1e-6 rad) stops l1-irls's linear
    // convergence at about the accuracy the noise allows; a gradient test
    // at 1e-6 omega needs the iteration run to its rounding floor.
    o.tolerance = 1e-10;
    const GraphResult r = average_graph(s.graph, "l1-irls", o);
    ASSERT_TRUE(r.converged) << to_string(loss);
    auto cost = [&](const std::vector<Eigen::Quaterniond>& R) { return robust_cost(s.graph, R, loss); };
    // Scale of a derivative: a single edge with a 1 deg residual contributes ~ omega * 0.017.
    const double omega = 1.0 / (3 * kDeg * 3 * kDeg);
    EXPECT_LT(largest_derivative(r, cost), 1e-6 * omega) << to_string(loss);
    // The outlier rule documented in robust.cpp: final weight below 0.1.
    for (std::size_t k = 0; k < r.edge_weight.size(); ++k) {
      const double a = r.edge_residual_rad[k];
      EXPECT_NEAR(r.edge_weight[k], loss.weight(a * a), 1e-9);
      EXPECT_EQ(r.edge_outlier[k], r.edge_weight[k] < 0.1 ? 1 : 0);
    }
  }
}

TEST(GraphRobust, GncTlsKeepsBinaryWeightsAndSolvesTheInliersLeastSquares) {
  GraphSpec spec;
  spec.views = 25;
  spec.edge_probability = 0.3;
  spec.noise_rad = 1.5 * kDeg;
  spec.outlier_fraction = 0.3;
  spec.anisotropic = true;
  spec.seed = 6;
  const auto s = erdos_renyi(spec);
  GraphOptions o;
  o.loss = RobustLoss{LossKind::truncated_least_squares, 6 * kDeg};
  const GraphResult r = average_graph(s.graph, "gnc-tls", o);
  ASSERT_TRUE(r.converged);
  for (std::size_t k = 0; k < r.edge_weight.size(); ++k) {
    ASSERT_TRUE(r.edge_weight[k] == 0.0 || r.edge_weight[k] == 1.0);
    EXPECT_EQ(r.edge_outlier[k], r.edge_weight[k] == 0.0 ? 1 : 0);
    // Weight 1 exactly for residuals within the threshold (the final TLS rule,
    // to the rounding of the last refit).
    if (std::abs(r.edge_residual_rad[k] - 6 * kDeg) > 1e-3) {
      EXPECT_EQ(r.edge_weight[k], r.edge_residual_rad[k] <= 6 * kDeg ? 1.0 : 0.0) << k;
    }
  }
  // The answer minimizes the information-weighted L2 cost of its inliers.
  const RobustLoss l2{};
  auto cost = [&](const std::vector<Eigen::Quaterniond>& R) { return robust_cost(s.graph, R, l2, r.edge_weight); };
  const double omega = 1.0 / (1.5 * kDeg * 1.5 * kDeg);
  EXPECT_LT(largest_derivative(r, cost), 1e-6 * omega);
  // The planted outliers are rejected, but for those the graph cannot
  // reveal (an outlier on a view's only edges has residual 0).
  std::size_t planted = 0, rejected = 0;
  for (std::size_t k = 0; k < s.outlier.size(); ++k) {
    planted += s.outlier[k];
    rejected += s.outlier[k] && r.edge_outlier[k];
  }
  EXPECT_GE(rejected, 0.95 * planted);
}

TEST(GraphRobust, ReversingEdgesChangesNothing) {
  GraphSpec spec;
  spec.views = 40;
  spec.edge_probability = 0.2;
  spec.noise_rad = 2 * kDeg;
  spec.outlier_fraction = 0.25;
  spec.anisotropic = true;
  spec.seed = 8;
  const auto s = erdos_renyi(spec);
  ViewGraph reversed = s.graph;
  for (std::size_t k = 0; k < reversed.edges.size(); k += 2) {
    RelativeRotation& e = reversed.edges[k];
    std::swap(e.from, e.to);
    // R_ji = R_ij^T; the noise R_ij exp(n) = exp(-R_ij n) R_ij^T... reversed is
    // R_ji exp(-R_ij n): information R_ij Omega R_ij^T.
    const Eigen::Matrix3d R = e.rotation.toRotationMatrix();
    e.rotation = e.rotation.conjugate();
    e.information = R * e.information * R.transpose();
    e.information = 0.5 * (e.information + e.information.transpose());
  }
  for (const char* method : kRobustMethods) {
    const GraphResult a = average_graph(s.graph, method);
    const GraphResult b = average_graph(reversed, method);
    ASSERT_EQ(a.rotations.size(), b.rotations.size());
    for (std::size_t v = 0; v < a.rotations.size(); ++v) {
      EXPECT_LT(geodesic_distance(a.rotations[v].rotation, b.rotations[v].rotation), 1e-8) << method << " " << v;
    }
    EXPECT_EQ(a.edge_outlier, b.edge_outlier) << method;
  }
}

TEST(GraphRobust, AnotherAnchorGivesTheSameAnswerInItsGauge) {
  // With anchor b, R_i^(b) = (R_b^(a))^T R_i^(a): the same stationary point
  // of the same cost, only the gauge moves.
  GraphSpec spec;
  spec.views = 40;
  spec.edge_probability = 0.2;
  spec.noise_rad = 2 * kDeg;
  spec.outlier_fraction = 0.25;
  spec.anisotropic = true;
  spec.seed = 14;
  const auto s = erdos_renyi(spec);
  for (const char* method : {"l1-irls", "gnc-tls", "ceres"}) {
    GraphOptions oa, ob;
    if (std::string(method) == "ceres") oa.loss = ob.loss = RobustLoss{LossKind::cauchy, 5 * kDeg};
    // l1-irls's default tolerance (1e-6 rad) would leave the two runs apart
    // by about that (the stopping test sees the update in each run's gauge);
    // run to 1e-10 so that 1e-8 checks the stationary point, not the stop.
    if (std::string(method) == "l1-irls") oa.tolerance = ob.tolerance = 1e-10;
    ob.anchor = 17;
    const GraphResult a = average_graph(s.graph, method, oa);
    const GraphResult b = average_graph(s.graph, method, ob);
    ASSERT_EQ(b.components[0].anchor, 17);
    const Eigen::Quaterniond gauge = a.rotations[17].rotation.conjugate();
    // Ceres holds the anchor constant, so the two runs take different paths
    // to the same minimum from the same (gauge-equivariant, chordal) start:
    // they agree to its stopping tolerance, not to rounding.
    const double tolerance = std::string(method) == "ceres" ? 1e-6 : 1e-8;
    for (std::size_t v = 0; v < a.rotations.size(); ++v) {
      EXPECT_LT(geodesic_distance(Eigen::Quaterniond(gauge * a.rotations[v].rotation), b.rotations[v].rotation),
                tolerance)
          << method << " " << v;
    }
    EXPECT_EQ(a.edge_outlier, b.edge_outlier) << method;
  }
}

TEST(GraphRobust, LossOptionsAreReadOrRefused) {
  GraphSpec spec;
  spec.views = 20;
  spec.edge_probability = 0.3;
  spec.noise_rad = 1 * kDeg;
  spec.seed = 9;
  const auto s = erdos_renyi(spec);
  GraphOptions o;
  o.loss = RobustLoss{LossKind::cauchy, 2 * kDeg};
  EXPECT_THROW(average_graph(s.graph, "gnc-tls", o), InvalidInput);
  o.loss = RobustLoss{LossKind::truncated_least_squares, -1};
  EXPECT_THROW(average_graph(s.graph, "gnc-tls", o), InvalidInput);
  // l1-irls with loss none: plain geodesic L2 after L1, flags by the threshold.
  o.loss = RobustLoss{};
  o.outlier_threshold_rad = 2 * kDeg;
  const GraphResult r = average_graph(s.graph, "l1-irls", o);
  for (std::size_t k = 0; k < r.edge_outlier.size(); ++k) {
    EXPECT_EQ(r.edge_outlier[k], r.edge_residual_rad[k] > 2 * kDeg ? 1 : 0);
    EXPECT_EQ(r.edge_weight[k], 1.0);
  }
}

TEST(GraphRobust, GncTlsCovarianceIsThatOfItsInliersAlone) {
  // Isotropic information: gnc-tls's final inlier least squares is then the
  // whitened L2 cost that ceres minimizes on the inlier edges alone, so the
  // answers and the covariances (the driver's, from the robust weights) agree.
  GraphSpec spec;
  spec.views = 30;
  spec.edge_probability = 0.3;
  spec.noise_rad = 1 * kDeg;
  spec.outlier_fraction = 0.2;
  spec.seed = 13;
  const auto s = erdos_renyi(spec);
  GraphOptions o;
  o.covariance = true;
  const GraphResult robust = average_graph(s.graph, "gnc-tls", o);
  ViewGraph inliers = s.graph;
  inliers.edges.clear();
  for (std::size_t k = 0; k < s.graph.edges.size(); ++k) {
    if (!robust.edge_outlier[k]) inliers.edges.push_back(s.graph.edges[k]);
  }
  ASSERT_LT(inliers.edges.size(), s.graph.edges.size());
  const GraphResult plain = average_graph(inliers, "ceres", o);
  ASSERT_EQ(plain.rotations.size(), robust.rotations.size());
  ASSERT_EQ(robust.covariance.size(), robust.rotations.size());
  for (std::size_t v = 0; v < plain.rotations.size(); ++v) {
    EXPECT_LT(geodesic_distance(plain.rotations[v].rotation, robust.rotations[v].rotation), 1e-8) << v;
    EXPECT_LT((plain.covariance[v] - robust.covariance[v]).norm(), 1e-6 * plain.covariance[v].norm() + 1e-300) << v;
  }
  EXPECT_EQ(robust.covariance[0], Eigen::Matrix3d::Zero());
}

TEST(GraphRobust, HardCasesTwoViewsParallelEdgesAndAnglesNearPi) {
  // Two views pi - 1e-6 apart, measured three times (one reversed, one a
  // 90 deg outlier); and a triangle whose relative rotations are all near pi.
  const Eigen::Quaterniond a = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond b(Eigen::AngleAxisd(3.141592653589793 - 1e-6, Eigen::Vector3d(1, 2, 3).normalized()));
  ViewGraph g;
  RelativeRotation e;
  e.from = 7;
  e.to = 9;
  e.rotation = a.conjugate() * b;
  g.edges.push_back(e);
  e.from = 9;
  e.to = 7;
  e.rotation = b.conjugate() * a;
  g.edges.push_back(e);
  e.from = 7;
  e.to = 9;
  e.rotation = a.conjugate() * b * Eigen::Quaterniond(Eigen::AngleAxisd(1.5, Eigen::Vector3d::UnitZ()));
  g.edges.push_back(e);
  const Eigen::Quaterniond c(Eigen::AngleAxisd(3.141592653589793 - 1e-3, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond d = c * Eigen::Quaterniond(Eigen::AngleAxisd(3.141592653589793 - 2e-3, Eigen::Vector3d::UnitX()));
  const std::vector<Eigen::Quaterniond> tri = {b, c, d};
  for (int i = 0; i < 3; ++i) {
    e.from = 10 + i;
    e.to = 10 + (i + 1) % 3;
    e.rotation = tri[i].conjugate() * tri[(i + 1) % 3];
    g.edges.push_back(e);
  }
  for (const char* method : {"l1-irls", "gnc-tls", "ceres"}) {
    GraphOptions o;
    if (std::string(method) == "ceres") o.loss = RobustLoss{LossKind::cauchy, 5 * kDeg};
    const GraphResult r = average_graph(g, method, o);
    ASSERT_EQ(r.rotations.size(), 5u) << method;
    ASSERT_EQ(r.components.size(), 2u) << method;
    // View 9 (anchor 7 = identity): TLS rejects the outlier exactly; a smooth
    // loss keeps its influence, weight rho'(1.5^2) times 1.5 rad shared by
    // the two inlier edges (first order), which bounds the error.
    const RobustLoss used = o.loss ? *o.loss : RobustLoss{LossKind::geman_mcclure, 5 * kDeg};
    const double influence = std::string(method) == "gnc-tls" ? 1e-9 : 1.1 * used.weight(1.5 * 1.5) * 1.5 / 2;
    EXPECT_LT(geodesic_distance(r.rotations[1].rotation, b), influence) << method;
    if (std::string(method) != "gnc-tls") {
      EXPECT_GT(geodesic_distance(r.rotations[1].rotation, b), 0.5 * influence) << method;
    }
    EXPECT_EQ(r.edge_outlier[2], 1) << method;
    EXPECT_EQ(r.edge_outlier[0] + r.edge_outlier[1], 0) << method;
    for (int i = 0; i < 3; ++i) {
      // Triangle anchored at view 10: R_i = tri[0]^T tri[i].
      const Eigen::Quaterniond expected = tri[0].conjugate() * tri[i];
      EXPECT_LT(geodesic_distance(r.rotations[2 + i].rotation, expected), 1e-9) << method << " " << i;
    }
  }
}

// The graph of python/tests/test_graph.py's planted-outlier test, generated
// here with a C++ generator (numpy's streams are not reproducible in C++):
// a random spanning tree (view k joined to a uniformly chosen earlier view),
// `extra` further distinct pairs, 1 deg isotropic noise, information
// 1 / (1 deg)^2 on every edge (as a file from the generator says), and exactly
// floor(fraction * edges) edges, chosen uniformly, replaced by uniform (Haar)
// random rotations.
testing_util::SyntheticGraph planted_outlier_graph(int views, int extra, double fraction, double noise_rad,
                                                   std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  testing_util::SyntheticGraph s;
  for (int v = 0; v < views; ++v) s.truth.push_back(uniform_rotation<double>(rng));
  std::vector<std::pair<int, int>> pairs;
  std::vector<std::vector<char>> used(views, std::vector<char>(views, 0));
  for (int k = 1; k < views; ++k) {
    const int parent = std::uniform_int_distribution<int>(0, k - 1)(rng);
    pairs.emplace_back(parent, k);
    used[parent][k] = used[k][parent] = 1;
  }
  std::uniform_int_distribution<int> any_view(0, views - 1);
  while (static_cast<int>(pairs.size()) < views - 1 + extra) {
    const int a = any_view(rng), b = any_view(rng);
    if (a == b || used[a][b]) continue;
    used[a][b] = used[b][a] = 1;
    pairs.emplace_back(a, b);
  }
  std::normal_distribution<double> normal(0.0, noise_rad);
  for (const auto& [a, b] : pairs) {
    RelativeRotation e;
    e.from = a;
    e.to = b;
    const Eigen::Vector3d noise(normal(rng), normal(rng), normal(rng));
    e.rotation = (s.truth[a].conjugate() * s.truth[b] * so3::exp_quat(noise)).normalized();
    e.information = Eigen::Matrix3d::Identity() / (noise_rad * noise_rad);
    s.graph.edges.push_back(e);
  }
  const std::size_t m = s.graph.edges.size();
  std::vector<std::size_t> order(m);
  for (std::size_t k = 0; k < m; ++k) order[k] = k;
  std::shuffle(order.begin(), order.end(), rng);
  s.outlier.assign(m, 0);
  for (std::size_t k = 0; k < static_cast<std::size_t>(fraction * m); ++k) {
    s.outlier[order[k]] = 1;
    s.graph.edges[order[k]].rotation = uniform_rotation<double>(rng);
  }
  s.graph.source = "planted-outliers";
  return s;
}

// What a gnc-tls answer on a planted-outlier graph must satisfy, checked
// against the planted truth (not against any solver's output):
//  - converged, and its TLS cost sum omega min(|r|^2, c^2) / 2 (c = 5 deg)
//    at most the cost at the true rotations: the answer is at least as good a
//    TLS solution as the planted one, so every flag that differs from the
//    planted set is one the TLS problem itself prefers;
//  - exact flags on every edge between two "determined" views, those whose
//    inlier edges outnumber their outlier edges by two or more, and an error
//    below 4 noise levels (4 deg) at each determined view. The planted set is
//    not recoverable elsewhere: a view whose outliers are as many as its
//    inliers (a tree leaf whose only edge is an outlier, or 2 against 2) has a
//    TLS optimum with the outliers kept at no higher cost, and random outliers
//    there leave it anywhere. Also exempt: inliers whose residual at the
//    truth is above c - 2 deg (two noise levels) and outliers below 10 deg
//    (c + 2 deg for gnc-tls, l1-irls's rule |r| > 7.4 deg + 2 deg). The answer's residual differs
//    from the truth's by the two views' errors (about 1 deg), so such an
//    inlier may end above c (an inlier's residual at the truth, 1 deg per
//    axis, exceeds 3 deg with probability ~3e-3: a few edges in 2000), and a
//    Haar outlier below 10 deg (probability (t - sin t) / pi ~ 3e-4) may be
//    as good as an inlier.
// l1-irls is held to the same flags and errors but not to the TLS cost.
void expect_planted_outliers_found(const testing_util::SyntheticGraph& s, const std::string& what,
                                   const char* method = "gnc-tls") {
  const GraphResult r = average_graph(s.graph, method);
  EXPECT_TRUE(r.converged) << what;
  if (std::string(method) == "gnc-tls") {
    const double truth_cost = robust_cost(s.graph, s.truth, RobustLoss{LossKind::truncated_least_squares, 5 * kDeg});
    EXPECT_LE(r.cost, truth_cost * (1 + 1e-9)) << what;
  }
  const std::size_t views = s.truth.size();
  std::vector<int> inliers(views, 0), outliers(views, 0);
  for (std::size_t k = 0; k < s.outlier.size(); ++k) {
    std::vector<int>& degree = s.outlier[k] ? outliers : inliers;
    ++degree[s.graph.edges[k].from];
    ++degree[s.graph.edges[k].to];
  }
  auto determined = [&](ViewId v) { return inliers[v] >= outliers[v] + 2; };
  const std::vector<double> error = errors_against_truth(r, s.truth, 0);
  std::size_t determined_views = 0;
  for (std::size_t v = 0; v < views; ++v) {
    if (!determined(static_cast<ViewId>(v))) continue;
    ++determined_views;
    EXPECT_LT(error[v], 4 * kDeg) << what << " view " << v;
  }
  // Most views are determined (else the test would check little): 55 to 70%
  // at 40% outliers and 10 edges per view, over 95% at 20%.
  EXPECT_GE(determined_views, 0.5 * views) << what;
  for (std::size_t k = 0; k < s.outlier.size(); ++k) {
    const RelativeRotation& e = s.graph.edges[k];
    const double at_truth = geodesic_distance(Eigen::Quaterniond(s.truth[e.from] * e.rotation), s.truth[e.to]);
    const bool near_threshold = s.outlier[k] ? at_truth < 10 * kDeg : at_truth > 3 * kDeg;
    if (determined(e.from) && determined(e.to) && !near_threshold) {
      EXPECT_EQ(r.edge_outlier[k], s.outlier[k]) << what << " edge " << k << " residual at truth " << at_truth / kDeg
                                                  << " deg, at the answer " << r.edge_residual_rad[k] / kDeg << " deg";
    }
  }
}

// python/tests/test_graph.py's case (60 views, 299 edges, 20% Haar outliers,
// 1 deg noise), where gnc-tls flagged 133 edges instead of 59 (the Python
// test, numpy's generator, now gets the exact planted set); here the same
// construction from C++'s generator, three seeds.
TEST(GraphRobust, GncTlsFlagsThePlantedOutliersOfThePythonCase) {
  for (std::uint64_t seed : {10u, 11u, 12u}) {
    expect_planted_outliers_found(planted_outlier_graph(60, 240, 0.2, 1 * kDeg, seed),
                                  "n 60, 20%, seed " + std::to_string(seed));
  }
}

// The regression: 20, 30 and 40% outliers, 60 to 195 views, about 10 edges
// per view. Before each mu stage minimized its surrogate, gnc-tls failed
// this on most graphs (up to 333 wrong flags of 2000, errors near 180 deg,
// while reporting converged).
TEST(GraphRobust, GncTlsFlagsPlantedOutliersUpToFortyPercent) {
  // Under the sanitizers (tests/monte_carlo.h) graphs 0, 4 and 8: 60, 120 and
  // 180 views at 20, 30 and 40% outliers.
  for (int k = 0; k < 10; k += rotkit_test::kSanitized ? 4 : 1) {
    const int views = 60 + 15 * k;
    const double fraction = 0.2 + 0.1 * (k % 3);
    const std::uint64_t seed = 100 + k;
    expect_planted_outliers_found(planted_outlier_graph(views, 4 * views, fraction, 1 * kDeg, seed),
                                  "n " + std::to_string(views) + ", " + std::to_string(fraction) + " outliers, seed " +
                                      std::to_string(seed));
  }
}

// The 90 graphs the comments in robust.cpp refer to (60, 120 and 200
// views; 20, 30 and 40% outliers; seeds 1 to 10): about 2 s per method,
// so disabled in CI. gnc-tls passes all 90; l1-irls (METHOD=l1-irls) fails
// 3, all at 40% (n 60 seed 7, n 200 seeds 3 and 10).
TEST(GraphRobust, DISABLED_PlantedOutliersOnNinetyGraphs) {
  const char* method = std::getenv("METHOD") ? std::getenv("METHOD") : "gnc-tls";
  for (int views : {60, 120, 200}) {
    for (double fraction : {0.2, 0.3, 0.4}) {
      for (std::uint64_t seed = 1; seed <= 10; ++seed) {
        expect_planted_outliers_found(planted_outlier_graph(views, 4 * views, fraction, 1 * kDeg, seed),
                                      "n " + std::to_string(views) + ", " + std::to_string(fraction) +
                                          " outliers, seed " + std::to_string(seed),
                                      method);
      }
    }
  }
}

// l1-irls on the same 10 graphs. It failed most of them before its L1 stage
// started from the least squares instead of the spanning tree (wrong flags
// on hundreds of edges, errors near 180 deg, reported converged). It is
// not as strong as gnc-tls: over 90 such graphs (60 to 200 views), 3 at 40%
// outliers still leave a determined view tens of degrees off or hit the
// iteration limit; these 10 are not among them.
TEST(GraphRobust, L1IrlsFlagsPlantedOutliersUpToFortyPercent) {
  // Under the sanitizers (tests/monte_carlo.h) graphs 0, 4 and 8: 60, 120 and
  // 180 views at 20, 30 and 40% outliers.
  for (int k = 0; k < 10; k += rotkit_test::kSanitized ? 4 : 1) {
    const int views = 60 + 15 * k;
    const double fraction = 0.2 + 0.1 * (k % 3);
    const std::uint64_t seed = 100 + k;
    expect_planted_outliers_found(planted_outlier_graph(views, 4 * views, fraction, 1 * kDeg, seed),
                                  "n " + std::to_string(views) + ", " + std::to_string(fraction) + " outliers, seed " +
                                      std::to_string(seed),
                                  "l1-irls");
  }
}

// converged means no limit stopped the answer: two mu stages cannot reach
// binary weights from mu_0 ~ c^2 / (2 pi^2) (it takes about 25 at the factor
// 1.4), so the answer is not converged and says why.
TEST(GraphRobust, GncTlsStoppedByTheStageLimitIsNotConverged) {
  const auto s = planted_outlier_graph(60, 240, 0.3, 1 * kDeg, 3);
  GraphOptions o;
  o.max_iterations = 2;
  const GraphResult r = average_graph(s.graph, "gnc-tls", o);
  EXPECT_FALSE(r.converged);
  bool said = false;
  for (const std::string& w : r.warnings) said = said || w.find("limit of 2 mu stages") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(GraphRobust, MadridMetropolis) {
  const std::string path = std::string(ROTKIT_SHARED_DATA_DIR) + "/rotation-graphs/1dsfm-madrid-metropolis/EGs.txt";
  if (!std::ifstream(path)) GTEST_SKIP() << "no " << path << " (the shared data is absent in this checkout)";
  if (rotkit_test::kSanitized) {
    // 23,784 edges, two robust methods of ~200 iterations: 3 minutes under the
    // sanitizers, for the code the synthetic GraphRobust tests run there too.
    GTEST_SKIP() << "the real graph's scale test runs in the plain build (tests/monte_carlo.h)";
  }
  const ViewGraph g = data::read_view_graph(path, "egs");
  const GraphResult tree = average_graph(g, "spanning-tree");
  auto share_under = [](const GraphResult& r, double limit) {
    std::size_t k = 0;
    for (double a : r.edge_residual_rad) k += a < limit;
    return static_cast<double>(k) / static_cast<double>(r.edge_residual_rad.size());
  };
  for (const char* method : kRobustMethods) {
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();
    const GraphResult r = average_graph(g, method);
    const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("madrid %s: %.3f s wall, %.3f s cpu, %d iterations, cost %.6g, converged %d, %zu of %zu edges flagged, "
                "%.2f%% under 5 deg "
                "(spanning tree %.1f%%)\n",
                method, seconds, cpu, r.iterations, r.cost, r.converged ? 1 : 0, r.outlier_edges, r.edge_outlier.size(),
                100 * share_under(r, 5 * kDeg), 100 * share_under(tree, 5 * kDeg));
    EXPECT_TRUE(r.converged) << method;
    EXPECT_GT(share_under(r, 5 * kDeg), share_under(tree, 5 * kDeg)) << method;
  }
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
