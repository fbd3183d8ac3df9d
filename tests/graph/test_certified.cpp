// Certified chordal L2 (SE-Sync's rotation-only problem by a Riemannian
// staircase) and its certificate: noise-free recovery, the published optimal
// costs of SE-Sync on the shared pose graphs, certificates on real and noise-
// free graphs, a planted non-global local minimum reported as not certified
// (and escaped by the staircase), invariance under the anchor and under edge
// reversal.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <ctime>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>

#include "../../graph/src/certified.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/random.h"
#include "rotkit/core/so3.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {
namespace {

constexpr double kPi = 3.141592653589793238462643383279502884;

RelativeRotation measured(ViewId a, ViewId b, const Eigen::Quaterniond& qa, const Eigen::Quaterniond& qb,
                          double kappa_scale = 1.0) {
  RelativeRotation e;
  e.from = a;
  e.to = b;
  e.rotation = (qa.conjugate() * qb).normalized();
  e.information = kappa_scale * Eigen::Matrix3d::Identity();
  return e;
}

// Erdos-Renyi plus a Hamiltonian path (connected), noise sigma on every edge.
ViewGraph random_graph(int n, double p, double sigma_rad, std::uint64_t seed, std::vector<Eigen::Quaterniond>& truth) {
  std::mt19937_64 rng(seed);
  truth.clear();
  for (int i = 0; i < n; ++i) truth.push_back(uniform_rotation<double>(rng));
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_real_distribution<double> info(0.5, 4.0);
  ViewGraph g;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (j != i + 1 && u(rng) > p) continue;
      RelativeRotation e = measured(i, j, truth[i], truth[j], info(rng));
      if (sigma_rad > 0) e.rotation = perturb_gaussian(e.rotation, sigma_rad, rng);
      g.edges.push_back(e);
    }
  }
  return g;
}

Eigen::Quaterniond rotation_of(const GraphResult& r, ViewId id) {
  for (const ViewRotation& v : r.rotations)
    if (v.id == id) return v.rotation;
  ADD_FAILURE() << "no view " << id;
  return Eigen::Quaterniond::Identity();
}

std::string shared(const std::string& relative) { return std::string(ROTKIT_SHARED_DATA_DIR) + "/" + relative; }
bool exists(const std::string& path) { return std::ifstream(path).good(); }

TEST(GraphCertified, NoiseFreeGraphsAreRecoveredAndCertifiedWithPsdCertificate) {
  // Small (dense eigensolver), sparse (Cholesky; Lanczos, shift and
  // invert) and dense graphs (n = 401, p = 0.5: Jacobi preconditioner,
  // Lanczos on lambda_max I - S).
  for (int n : {30, 400, 401}) {
    std::vector<Eigen::Quaterniond> truth;
    const ViewGraph g = random_graph(n, n < 100 ? 0.2 : n == 400 ? 0.01 : 0.5, 0.0, 11 + n, truth);
    const GraphResult r = average_graph(g, "certified");
    ASSERT_TRUE(r.certificate_computed);
    EXPECT_TRUE(r.certified) << n;
    EXPECT_TRUE(r.converged) << n;
    // S = Q at the truth (Q R^T = 0): positive semidefinite with a zero
    // eigenvalue, so lambda_min is zero up to rounding.
    EXPECT_LT(std::abs(r.lambda_min), 1e-9) << n;
    EXPECT_LT(r.suboptimality_bound, 1e-8) << n;  // 3n max(0, -lambda_min), the optimum being 0
    EXPECT_EQ(r.components.at(0).staircase_rank, 3);
    for (int i = 0; i < n; ++i) {
      // Anchor 0: R_i = R_0^T R_i_true.
      EXPECT_LT(geodesic_distance(rotation_of(r, i), Eigen::Quaterniond(truth[0].conjugate() * truth[i])), 1e-9) << i;
    }
    EXPECT_LT(r.chordal_cost, 1e-18);
  }
}

TEST(GraphCertified, PlantedLocalMinimumIsNotCertifiedAndTheStaircaseEscapesIt) {
  // A noise-free cycle (R_ij = I, optimum cost 0) started at the "twisted"
  // configuration R_i = Rz(2 pi i / n): every edge is off by 2 pi / n about z,
  // the gradient vanishes, and in SO(2) it is a strict local minimum
  // (cos(2 pi / n) > 0); perturbed, the rank-3 solver returns to it.
  const int n = 12;
  ViewGraph g;
  for (int i = 0; i < n; ++i) g.edges.push_back(measured(i, (i + 1) % n, Eigen::Quaterniond::Identity(),
                                                         Eigen::Quaterniond::Identity()));
  // The ComponentProblem the driver would build (ids 0..n-1, anchor 0).
  detail::ComponentProblem problem;
  for (int i = 0; i < n; ++i) problem.ids.push_back(i);
  for (std::size_t k = 0; k < g.edges.size(); ++k) {
    detail::ComponentEdge e;
    e.i = static_cast<int>(g.edges[k].from);
    e.j = static_cast<int>(g.edges[k].to);
    e.kappa = chordal_weight(g.edges[k]);
    e.input = k;
    problem.edges.push_back(e);
  }
  const detail::RotationSynchronization sync(problem);
  std::mt19937_64 rng(3);
  Eigen::MatrixXd y(3, 3 * n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d twist = so3::exp(Eigen::Vector3d(0, 0, 2 * kPi * i / n));
    y.middleCols(3 * i, 3) = twist * so3::exp(gaussian_tangent<double>(0.05, rng));
  }
  // kappa = 6 / tr(I) = 2 on every edge.
  const double twisted_cost =
      2.0 * n * (Eigen::Matrix3d::Identity() - so3::exp(Eigen::Vector3d(0, 0, 2 * kPi / n))).squaredNorm();
  const detail::LocalSolveResult local = sync.optimize(y, {});
  ASSERT_TRUE(local.converged);
  EXPECT_NEAR(local.cost, twisted_cost, 1e-8 * twisted_cost);  // back at the planted minimum, not at 0
  const detail::Certificate c = sync.certify(local.y);
  EXPECT_FALSE(c.certified);
  EXPECT_LT(c.lambda_min, -c.eta);
  EXPECT_LE(c.lower_bound, 1e-9);  // the true optimum, 0, is above the bound
  // The staircase: escape along the eigenvector, a rank higher, until
  // certified; it reaches the optimum 0.
  detail::LocalSolveResult at = local;
  detail::Certificate certificate = c;
  int rank = 3;
  while (!certificate.certified && rank < 10) {
    Eigen::MatrixXd escaped;
    ASSERT_TRUE(sync.escape(at.y, certificate.eigenvector, escaped)) << rank;
    EXPECT_LT(sync.cost(escaped), at.cost);
    at = sync.optimize(escaped, {});
    ++rank;
    EXPECT_TRUE(at.converged) << rank;
    certificate = sync.certify(at.y);
    std::printf("rank %d cost %.6g lambda_min %.3g\n", rank, at.cost, certificate.lambda_min);
  }
  EXPECT_TRUE(certificate.certified);
  EXPECT_LT(at.cost, 1e-12);
  // The whole method, from chordal, certifies the optimum.
  const GraphResult r = average_graph(g, "certified");
  EXPECT_TRUE(r.certified);
  EXPECT_LT(r.cost, 1e-20);
}

TEST(GraphCertified, InvariantUnderAnchorAndEdgeReversal) {
  std::vector<Eigen::Quaterniond> truth;
  const ViewGraph g = random_graph(50, 0.1, 0.3, 9, truth);
  const GraphResult base = average_graph(g, "certified");
  ASSERT_TRUE(base.certified);
  GraphOptions other_anchor;
  other_anchor.anchor = 17;
  const GraphResult moved = average_graph(g, "certified", other_anchor);
  EXPECT_NEAR(moved.cost, base.cost, 1e-9 * base.cost);
  // R_i (anchor 0) = R_17 (anchor 0) R_i (anchor 17).
  const Eigen::Quaterniond g17 = rotation_of(base, 17);
  for (int i = 0; i < 50; ++i) {
    EXPECT_LT(geodesic_distance(rotation_of(base, i), Eigen::Quaterniond(g17 * rotation_of(moved, i))), 1e-7) << i;
  }
  // Reversing every other edge: R_ji = R_ij^T (information conjugated by
  // R_ij, the same kappa).
  ViewGraph reversed = g;
  for (std::size_t k = 0; k < reversed.edges.size(); k += 2) {
    RelativeRotation& e = reversed.edges[k];
    const Eigen::Matrix3d r = e.rotation.toRotationMatrix();
    std::swap(e.from, e.to);
    e.rotation = e.rotation.conjugate();
    e.information = r * e.information * r.transpose();
  }
  const GraphResult back = average_graph(reversed, "certified");
  EXPECT_TRUE(back.certified);
  EXPECT_NEAR(back.cost, base.cost, 1e-9 * base.cost);
  for (int i = 0; i < 50; ++i) EXPECT_LT(geodesic_distance(rotation_of(base, i), rotation_of(back, i)), 1e-7) << i;
}

TEST(GraphCertified, EachComponentIsCertifiedAndTheTotalsCombineThem) {
  std::vector<Eigen::Quaterniond> first, second;
  ViewGraph g = random_graph(40, 0.1, 0.2, 31, first);
  const ViewGraph other = random_graph(25, 0.2, 0.2, 32, second);
  for (RelativeRotation e : other.edges) {
    e.from += 1000;
    e.to += 1000;
    g.edges.push_back(e);
  }
  const GraphResult r = average_graph(g, "certified");
  ASSERT_EQ(r.components.size(), 2u);
  EXPECT_TRUE(r.certified);
  double bound = 0, cost = 0;
  for (const GraphComponent& c : r.components) {
    EXPECT_TRUE(c.certified);
    EXPECT_GE(r.lambda_min, -1e-9);
    EXPECT_LE(r.lambda_min, c.lambda_min);
    bound += c.suboptimality_bound;
    cost += c.cost;
  }
  EXPECT_DOUBLE_EQ(r.suboptimality_bound, bound);
  EXPECT_NEAR(r.cost, cost, 1e-12 * cost);
  // One component solved alone gives the same cost.
  EXPECT_NEAR(average_graph(other, "certified").cost, r.components[1].cost, 1e-9 * r.components[1].cost);
}

TEST(GraphCertified, AnIterationLimitIsReportedAsNotConverged) {
  std::vector<Eigen::Quaterniond> truth;
  const ViewGraph g = random_graph(200, 0.03, 0.3, 41, truth);
  GraphOptions o;
  o.max_iterations = 1;
  o.tolerance = 1e-300;  // unreachable: the limit stops it
  const GraphResult r = average_graph(g, "certified", o);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  // The certificate still speaks: the bound covers the gap to the optimum.
  const GraphResult full = average_graph(g, "certified");
  ASSERT_TRUE(full.certified);
  EXPECT_GE(r.cost, full.cost * (1 - 1e-12));
  EXPECT_GE(r.cost - full.cost, -1e-9);
  if (!r.certified) {
    EXPECT_GE(r.suboptimality_bound, r.cost - full.cost - 1e-9 * full.cost);
  }
}

struct Published {
  const char* file;
  double optimal_cost;  // SE-Sync's, rotation part of the pose graph
};

TEST(GraphCertified, ReachesSeSyncsOptimalCostsAndCertifies) {
  // The ones that run in well under a second (sphere2500 and torus3D: the
  // timing test below and the benchmarks).
  for (const Published& p : {Published{"pose-graphs/smallGrid3D.g2o", 484.97607268},
                             Published{"pose-graphs/parking-garage.g2o", 0.0017325779699}}) {
    const std::string path = shared(p.file);
    if (!exists(path)) GTEST_SKIP() << path << " is absent (../shared/data): published-cost check skipped";
    const ViewGraph g = data::read_view_graph(path, "g2o");
    const GraphResult r = average_graph(g, "certified");
    EXPECT_TRUE(r.certified) << p.file << " lambda_min " << r.lambda_min;
    EXPECT_NEAR(r.cost, p.optimal_cost, 1e-8 * p.optimal_cost) << p.file;
    EXPECT_GE(r.lambda_min, -1e-6 * (1 + 1e9));  // reported alongside; certified checks the exact eta
    EXPECT_LE(r.suboptimality_bound, 1e-6 * r.cost + 1e-12) << p.file;
  }
}

TEST(GraphCertified, CycleGraphsAreCertified) {
  for (const char* name : {"cycle20_0.5_SO3.g2o", "cycle50_0.5_SO3.g2o", "cycle100_0.5_SO3.g2o", "cycle200_0.5_SO3.g2o"}) {
    const std::string path = shared(std::string("rotation-graphs/") + name);
    if (!exists(path)) GTEST_SKIP() << path << " is absent (../shared/data): skipped";
    const ViewGraph g = data::read_view_graph(path, "g2o");
    const GraphResult r = average_graph(g, "certified");
    EXPECT_TRUE(r.certified) << name << " lambda_min " << r.lambda_min;
    // The certified optimum is no worse than the chordal relaxation's answer.
    const GraphResult c = average_graph(g, "chordal");
    EXPECT_LE(r.cost, c.cost * (1 + 1e-12)) << name;
  }
}

// Not a test: the figures of the report. Run with
//   rotkit_graph_tests --gtest_also_run_disabled_tests --gtest_filter='*Timing*'
TEST(GraphCertified, DISABLED_TimingOnSharedGraphs) {
  for (const char* file : {"pose-graphs/smallGrid3D.g2o", "pose-graphs/sphere2500.g2o", "pose-graphs/parking-garage.g2o",
                           "pose-graphs/torus3D.g2o", "rotation-graphs/cycle20_0.5_SO3.g2o",
                           "rotation-graphs/cycle50_0.5_SO3.g2o", "rotation-graphs/cycle100_0.5_SO3.g2o",
                           "rotation-graphs/cycle200_0.5_SO3.g2o"}) {
    const std::string path = shared(file);
    const char* only = std::getenv("ROTKIT_TIMING_ONLY");  // a substring of the file names to time
    if (!exists(path) || (only && !std::strstr(file, only))) continue;
    const ViewGraph g = data::read_view_graph(path, "g2o");
    for (const char* method : {"chordal", "certified"}) {
      // Wall time and this process's CPU time (the machine is shared: CPU
      // time is what an idle machine's wall time would be), best of 3.
      double best = 1e300, best_cpu = 1e300;
      GraphResult r;
      for (int rep = 0; rep < 3; ++rep) {
        const auto t0 = std::chrono::steady_clock::now();
        const std::clock_t c0 = std::clock();
        r = average_graph(g, method);
        best_cpu = std::min(best_cpu, static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      double eta = std::numeric_limits<double>::quiet_NaN(), s_norm = eta;
      if (std::string(method) == "certified" && r.components.size() == 1) {
        // The tolerance of the certificate at the answer (views numbered 0..n-1 in these files).
        detail::ComponentProblem problem;
        for (const ViewRotation& v : r.rotations) problem.ids.push_back(v.id);
        for (std::size_t k = 0; k < g.edges.size(); ++k) {
          detail::ComponentEdge e;
          e.i = static_cast<int>(std::lower_bound(problem.ids.begin(), problem.ids.end(), g.edges[k].from) - problem.ids.begin());
          e.j = static_cast<int>(std::lower_bound(problem.ids.begin(), problem.ids.end(), g.edges[k].to) - problem.ids.begin());
          e.R_ij = g.edges[k].rotation.normalized().toRotationMatrix();
          e.kappa = chordal_weight(g.edges[k]);
          problem.edges.push_back(e);
        }
        const detail::RotationSynchronization sync(problem);
        Eigen::MatrixXd y(3, 3 * r.rotations.size());
        for (std::size_t i = 0; i < r.rotations.size(); ++i) y.middleCols(3 * i, 3) = r.rotations[i].rotation.toRotationMatrix();
        const detail::Certificate c = sync.certify(y);
        eta = c.eta;
        s_norm = c.s_norm;
      }
      std::printf("%-40s %-9s %7.4f s (cpu %7.4f s)  eta %.3g ||S|| %.4g  cost %.12g  certified %d  lambda_min %.3g  bound %.3g  rank %d  iter %d  conv %d\n",
                  file, method, best, best_cpu, eta, s_norm, r.cost, r.certified, r.lambda_min, r.suboptimality_bound,
                  r.components[0].staircase_rank, r.iterations, r.converged);
    }
  }
}

// Not a test: the chordal relaxation on 250k-edge synthetic graphs, the
// cost bound of issue 10 (an SfM-like dense graph, 5000 views; a 2D grid with
// diagonals, 62,500 views). Run as the timing test above, filter '*Chordal250k*'.
TEST(GraphCertified, DISABLED_Chordal250kEdgesTiming) {
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> pick(0, 4999);
  for (int kind = 0; kind < 2; ++kind) {
    if (std::getenv("ROTKIT_TIMING_ONLY") && std::atoi(std::getenv("ROTKIT_TIMING_ONLY")) != kind) continue;
    const int n = kind == 0 ? 5000 : 62500;
    std::vector<Eigen::Quaterniond> truth;
    for (int i = 0; i < n; ++i) truth.push_back(uniform_rotation<double>(rng));
    ViewGraph g;
    auto add = [&](int a, int b) {
      RelativeRotation e = measured(a, b, truth[a], truth[b]);
      e.rotation = perturb_gaussian(e.rotation, 0.02, rng);
      g.edges.push_back(e);
    };
    if (kind == 0) {
      for (int i = 0; i + 1 < n; ++i) add(i, i + 1);
      while (g.edges.size() < 250000) {
        const int a = pick(rng), b = pick(rng);
        if (a != b) add(a, b);
      }
    } else {
      const int side = 250;
      for (int r = 0; r < side; ++r)
        for (int c = 0; c < side; ++c) {
          const int v = r * side + c;
          if (c + 1 < side) add(v, v + 1);
          if (r + 1 < side) add(v, v + side);
          if (c + 1 < side && r + 1 < side) add(v, v + side + 1);
          if (c > 0 && r + 1 < side) add(v, v + side - 1);
        }
    }
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const GraphResult r = average_graph(g, "chordal");
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    double worst = 0;
    for (const ViewRotation& v : r.rotations)
      worst = std::max(worst, geodesic_distance(v.rotation, Eigen::Quaterniond(truth[0].conjugate() * truth[v.id])));
    // The solver alone, on the driver's ComponentProblem (ids 0..n-1).
    detail::ComponentProblem problem;
    for (int i = 0; i < n; ++i) problem.ids.push_back(i);
    for (std::size_t k = 0; k < g.edges.size(); ++k) {
      detail::ComponentEdge e;
      e.i = static_cast<int>(g.edges[k].from);
      e.j = static_cast<int>(g.edges[k].to);
      e.R_ij = g.edges[k].rotation.toRotationMatrix();
      e.kappa = chordal_weight(g.edges[k]);
      problem.edges.push_back(e);
    }
    const auto s0 = std::chrono::steady_clock::now();
    const std::clock_t sc0 = std::clock();
    const std::vector<Eigen::Matrix3d> solved = detail::chordal_rotations(problem);
    const double solver_cpu = static_cast<double>(std::clock() - sc0) / CLOCKS_PER_SEC;
    const double solver_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
    std::printf("%s: %d views, %zu edges: average_graph chordal %.3f s (cpu %.3f s), the solver alone %.3f s (cpu %.3f s), "
                "worst error %.3g rad (%zu rotations)\n",
                kind == 0 ? "random" : "grid", n, g.edges.size(), wall, cpu, solver_wall, solver_cpu, worst, solved.size());
  }
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
