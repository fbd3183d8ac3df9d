// Ceres refinement and the per-view covariance (graph/src/ceres_refine.cpp):
// the analytic Jacobian of the edge residual against automatic
// differentiation, noise-free recovery, stationarity of the whitened L2
// cost, the covariance against a dense inverse of a numerically
// differentiated Hessian and against Monte Carlo.
#include <gtest/gtest.h>

#include <ceres/autodiff_cost_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "ceres_edge.h"
#include "graph/robust_test_util.h"
#include "problem.h"
#include "rotkit/core/ceres_manifold.h"
#include "rotkit/core/error.h"
#include "rotkit/graph/methods.h"
#include "monte_carlo.h"

namespace rotkit {
namespace graph {
namespace {

using testing_util::erdos_renyi;
using testing_util::errors_against_truth;
using testing_util::GraphSpec;
using testing_util::max_of;

constexpr double kRadPerDeg = 3.141592653589793238462643383279502884 / 180.0;

// The same residual by automatic differentiation (Jets through so3::log_quat).
struct AutodiffEdge {
  Eigen::Quaterniond q_ij;
  Eigen::Matrix3d sqrt_information;
  template <typename T>
  bool operator()(const T* qi, const T* qj, T* out) const {
    const Eigen::Map<const Eigen::Quaternion<T>> a(qi), b(qj);
    const Eigen::Quaternion<T> e = (a * q_ij.cast<T>()).conjugate() * b;
    const Eigen::Matrix<T, 3, 1> r = so3::log_quat(e);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> res(out);
    res = sqrt_information.cast<T>() * r;
    return true;
  }
};

TEST(GraphCeres, AnalyticJacobianMatchesAutodiffInTheTangent) {
  std::mt19937_64 rng(3);
  SO3Manifold manifold;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Quaterniond qi = uniform_rotation<double>(rng), qj = uniform_rotation<double>(rng);
    // Residual angles from 0 to near pi (the last trials).
    Eigen::Quaterniond q_ij = qi.conjugate() * qj;
    const double angle = trial < 45 ? 0.07 * trial : 3.14159 - 1e-4 * (trial - 45);
    q_ij = q_ij * so3::exp_quat(Eigen::Vector3d(angle * Eigen::Vector3d::Random().normalized()));
    const Eigen::Matrix3d A = Eigen::Matrix3d::Random();
    const Eigen::Matrix3d info = A * A.transpose() + Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d U = detail::information_sqrt(info);
    ASSERT_LT((U.transpose() * U - info).norm(), 1e-12);
    detail::GeodesicEdgeCost analytic(q_ij.toRotationMatrix(), U);
    ceres::AutoDiffCostFunction<AutodiffEdge, 3, 4, 4> autodiff(new AutodiffEdge{q_ij, U});
    const double* params[2] = {qi.coeffs().data(), qj.coeffs().data()};
    double r1[3], r2[3], Ja[2][12], Jb[2][12];
    double* ja[2] = {Ja[0], Ja[1]};
    double* jb[2] = {Jb[0], Jb[1]};
    ASSERT_TRUE(analytic.Evaluate(params, r1, ja));
    ASSERT_TRUE(autodiff.Evaluate(params, r2, jb));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(r1[k], r2[k], 1e-9 * (1 + std::abs(r2[k])));
    for (int b = 0; b < 2; ++b) {
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> P;
      manifold.PlusJacobian(params[b], P.data());
      const Eigen::Matrix3d ta = Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(Ja[b]) * P;
      const Eigen::Matrix3d tb = Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(Jb[b]) * P;
      EXPECT_LT((ta - tb).norm(), 1e-7 * (1 + tb.norm())) << "trial " << trial << " block " << b;
    }
  }
}

TEST(GraphCeres, NoiseFreeGraphsAreRecoveredTo1e9Rad) {
  for (bool anisotropic : {false, true}) {
    GraphSpec spec;
    spec.views = 60;
    spec.edge_probability = 0.15;
    spec.anisotropic = anisotropic;
    spec.seed = 21;
    const auto s = erdos_renyi(spec);
    const GraphResult r = average_graph(s.graph, "ceres");
    ASSERT_EQ(r.rotations.size(), 60u);
    EXPECT_LT(max_of(errors_against_truth(r, s.truth, 0)), 1e-9);
    EXPECT_TRUE(r.converged);
  }
}

// Stationarity of sum_e r_e^T information_e r_e / 2 at the Ceres answer, by
// central differences along each view's right tangent.
TEST(GraphCeres, AnswerIsAStationaryPointOfTheWhitenedCost) {
  GraphSpec spec;
  spec.views = 25;
  spec.edge_probability = 0.3;
  spec.noise_rad = 3 * kRadPerDeg;
  spec.anisotropic = true;
  spec.seed = 22;
  const auto s = erdos_renyi(spec);
  const GraphResult r = average_graph(s.graph, "ceres");
  ASSERT_TRUE(r.converged);
  std::vector<Eigen::Quaterniond> R(r.rotations.size());
  for (const ViewRotation& v : r.rotations) R[v.id] = v.rotation;
  auto cost = [&](const std::vector<Eigen::Quaterniond>& Q) {
    double c = 0;
    for (const RelativeRotation& e : s.graph.edges) {
      const Eigen::Vector3d x = so3::log_quat(Eigen::Quaterniond((Q[e.from] * e.rotation).conjugate() * Q[e.to]));
      c += x.dot(e.information * x);
    }
    return 0.5 * c;
  };
  double largest = 0;
  const double h = 1e-6;
  for (std::size_t v = 1; v < R.size(); ++v)
    for (int axis = 0; axis < 3; ++axis) {
      auto plus = R, minus = R;
      plus[v] = R[v] * so3::exp_quat(Eigen::Vector3d(h * Eigen::Vector3d::Unit(axis)));
      minus[v] = R[v] * so3::exp_quat(Eigen::Vector3d(-h * Eigen::Vector3d::Unit(axis)));
      largest = std::max(largest, std::abs(cost(plus) - cost(minus)) / (2 * h));
    }
  const double omega = 1.0 / (3 * kRadPerDeg * 3 * kRadPerDeg);
  EXPECT_LT(largest, 1e-6 * omega);
  EXPECT_NEAR(r.cost, cost(R), 1e-9 * r.cost);  // Ceres' cost is (1/2) sum |e|^2
}

// The independent reference: H = J^T Omega J with J from central differences
// of the residuals (right tangents, anchor 0 removed), inverted densely.
std::vector<Eigen::Matrix3d> dense_reference_covariance(const detail::ComponentProblem& p,
                                                        const std::vector<Eigen::Matrix3d>& R) {
  const int n = static_cast<int>(p.size());
  const int N = 3 * (n - 1);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(N, N);
  const double h = 1e-6;
  for (const detail::ComponentEdge& e : p.edges) {
    Eigen::Matrix<double, 3, 6> J;
    for (int side = 0; side < 2; ++side)
      for (int axis = 0; axis < 3; ++axis) {
        auto residual = [&](double t) {
          Eigen::Matrix3d Ri = R[e.i], Rj = R[e.j];
          const Eigen::Matrix3d step = so3::exp(Eigen::Vector3d(t * Eigen::Vector3d::Unit(axis)));
          if (side == 0) Ri = Ri * step;
          else Rj = Rj * step;
          return so3::log(Eigen::Matrix3d(e.R_ij.transpose() * Ri.transpose() * Rj));
        };
        J.col(3 * side + axis) = (residual(h) - residual(-h)) / (2 * h);
      }
    const int idx[2] = {e.i, e.j};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        if (idx[a] == p.anchor || idx[b] == p.anchor) continue;
        const int ra = 3 * (idx[a] - (idx[a] > p.anchor)), rb = 3 * (idx[b] - (idx[b] > p.anchor));
        H.block<3, 3>(ra, rb) += J.block<3, 3>(0, 3 * a).transpose() * e.information * J.block<3, 3>(0, 3 * b);
      }
  }
  const Eigen::MatrixXd Z = H.ldlt().solve(Eigen::MatrixXd::Identity(N, N));
  std::vector<Eigen::Matrix3d> out(n, Eigen::Matrix3d::Zero());
  for (int v = 0; v < n; ++v) {
    if (v == p.anchor) continue;
    const int r = 3 * (v - (v > p.anchor));
    out[v] = Z.block<3, 3>(r, r);
  }
  return out;
}

detail::ComponentProblem component_of(const ViewGraph& g, int views, int anchor) {
  detail::ComponentProblem p;
  for (int v = 0; v < views; ++v) p.ids.push_back(v);
  for (std::size_t k = 0; k < g.edges.size(); ++k) {
    const RelativeRotation& e = g.edges[k];
    detail::ComponentEdge c;
    c.i = static_cast<int>(e.from);
    c.j = static_cast<int>(e.to);
    c.R_ij = e.rotation.toRotationMatrix();
    c.information = e.information;
    c.kappa = chordal_weight(e);
    c.input = k;
    p.edges.push_back(c);
  }
  p.anchor = anchor;
  return p;
}

TEST(GraphCeres, CovarianceMatchesADenseInverseOfTheHessian) {
  GraphSpec spec;
  spec.views = 80;
  spec.edge_probability = 0.06;
  spec.noise_rad = 4 * kRadPerDeg;
  spec.anisotropic = true;
  spec.seed = 23;
  const auto s = erdos_renyi(spec);
  for (int anchor : {0, 37}) {
    const detail::ComponentProblem p = component_of(s.graph, spec.views, anchor);
    // At the (noisy) truth, where residuals are not zero, so J_r^-1 matters.
    std::vector<Eigen::Matrix3d> R;
    for (const auto& q : s.truth) R.push_back(q.toRotationMatrix());
    const auto fast = detail::per_view_covariance(p, R);
    const auto reference = dense_reference_covariance(p, R);
    ASSERT_EQ(fast.size(), reference.size());
    EXPECT_EQ(fast[anchor], Eigen::Matrix3d::Zero());
    for (int v = 0; v < spec.views; ++v) {
      EXPECT_LT((fast[v] - reference[v]).norm(), 1e-6 * reference[v].norm() + 1e-300) << v;
    }
    // Edge weights scale the information: all weights 4 quarter the covariance.
    const auto scaled = detail::per_view_covariance(p, R, std::vector<double>(p.edges.size(), 4.0));
    for (int v = 0; v < spec.views; ++v) EXPECT_LT((4 * scaled[v] - fast[v]).norm(), 1e-10 * fast[v].norm() + 1e-300);
  }
}

TEST(GraphCeres, CovarianceMatchesMonteCarlo) {
  // 20 views, noise drawn from each edge's own (anisotropic) information;
  // the sample covariance of the anchored errors of the Ceres answer over
  // 1000 seeded draws against per_view_covariance at the truth. The relative
  // standard error of a sample trace from 1000 draws is about 2.6%, so 10%
  // is about 4 standard errors per view (100 draws and 32% under the
  // sanitizers, tests/monte_carlo.h).
  GraphSpec spec;
  spec.views = 20;
  spec.edge_probability = 0.3;
  spec.noise_rad = 2 * kRadPerDeg;
  spec.anisotropic = true;
  spec.seed = 24;
  const auto base = erdos_renyi(spec);
  const int n = spec.views;
  const detail::ComponentProblem p = component_of(base.graph, n, 0);
  std::vector<Eigen::Matrix3d> truth;
  for (const auto& q : base.truth) truth.push_back((base.truth[0].conjugate() * q).toRotationMatrix());
  const auto predicted = detail::per_view_covariance(p, truth);
  std::vector<Eigen::Matrix3d> sum(n, Eigen::Matrix3d::Zero());
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int full_draws = 1000;
  const int draws = rotkit_test::monte_carlo_draws(full_draws);
  const double tolerance = rotkit_test::monte_carlo_tolerance(0.1, full_draws, draws);
  const double reported_tolerance = rotkit_test::monte_carlo_tolerance(0.02, full_draws, draws);
  GraphOptions options;
  options.covariance = true;
  std::vector<Eigen::Matrix3d> reported_sum(n, Eigen::Matrix3d::Zero());
  for (int d = 0; d < draws; ++d) {
    ViewGraph g = base.graph;
    for (RelativeRotation& e : g.edges) {
      const Eigen::Quaterniond exact = base.truth[e.from].conjugate() * base.truth[e.to];
      const Eigen::Matrix3d L = Eigen::LLT<Eigen::Matrix3d>(e.information.inverse()).matrixL();
      const double z0 = normal(rng), z1 = normal(rng), z2 = normal(rng);
      e.rotation = (exact * so3::exp_quat(Eigen::Vector3d(L * Eigen::Vector3d(z0, z1, z2)))).normalized();
    }
    const GraphResult r = average_graph(g, "ceres", options);
    ASSERT_TRUE(r.converged);
    for (const ViewRotation& v : r.rotations) {
      // Right-tangent error of the estimate: R_hat = R_true exp(d).
      const Eigen::Vector3d dv = so3::log(Eigen::Matrix3d(truth[v.id].transpose() * v.rotation.toRotationMatrix()));
      sum[v.id] += dv * dv.transpose();
    }
    for (std::size_t k = 0; k < r.rotations.size(); ++k) reported_sum[r.rotations[k].id] += r.covariance[k];
  }
  double worst = 0;
  for (int v = 1; v < n; ++v) {
    const double ratio = (sum[v] / draws).trace() / predicted[v].trace();
    worst = std::max(worst, std::abs(ratio - 1));
    EXPECT_NEAR(ratio, 1.0, tolerance) << "view " << v;
    // The driver's covariance (at each noisy answer) agrees with the one at the truth.
    EXPECT_NEAR((reported_sum[v] / draws).trace() / predicted[v].trace(), 1.0, reported_tolerance) << "view " << v;
  }
  EXPECT_EQ(reported_sum[0], Eigen::Matrix3d::Zero());
  std::printf("Monte Carlo (%d draws): largest |trace ratio - 1| over views %.4f\n", draws, worst);
}

TEST(GraphCeres, RobustLossFlagsOutliersByTheWeightRule) {
  GraphSpec spec;
  spec.views = 40;
  spec.edge_probability = 0.3;
  spec.noise_rad = 1 * kRadPerDeg;
  spec.outlier_fraction = 0.1;
  spec.seed = 25;
  const auto s = erdos_renyi(spec);
  GraphOptions o;
  o.loss = RobustLoss{LossKind::cauchy, 3 * kRadPerDeg};
  const GraphResult r = average_graph(s.graph, "ceres", o);
  for (std::size_t k = 0; k < r.edge_weight.size(); ++k) {
    const double a = r.edge_residual_rad[k];
    // Isotropic information: the weight is that of the residual angle.
    EXPECT_NEAR(r.edge_weight[k], o.loss->weight(a * a), 1e-9);
    EXPECT_EQ(r.edge_outlier[k], r.edge_weight[k] < 0.1 ? 1 : 0);
  }
  GraphOptions bad;
  bad.loss = RobustLoss{LossKind::huber, 0};
  EXPECT_THROW(average_graph(s.graph, "ceres", bad), InvalidInput);
}

TEST(GraphCeres, CovarianceIsUnboundedOrAbsentNotWrong) {
  GraphSpec spec;
  spec.views = 10;
  spec.edge_probability = 0.5;
  spec.noise_rad = 1 * kRadPerDeg;
  spec.seed = 26;
  const auto s = erdos_renyi(spec);
  const detail::ComponentProblem p = component_of(s.graph, spec.views, 0);
  std::vector<Eigen::Matrix3d> R;
  for (const auto& q : s.truth) R.push_back(q.toRotationMatrix());
  // Every weight 0: no view is pinned down.
  const auto c = detail::per_view_covariance(p, R, std::vector<double>(p.edges.size(), 0.0));
  EXPECT_EQ(c[0], Eigen::Matrix3d::Zero());
  for (int v = 1; v < spec.views; ++v) EXPECT_TRUE(std::isinf(c[v](0, 0))) << v;
  // Only view 4's edges rejected: it alone is unbounded, the others are the
  // covariance of the graph without it.
  std::vector<double> w(p.edges.size(), 1.0);
  ViewGraph without = s.graph;
  without.edges.clear();
  for (std::size_t k = 0; k < p.edges.size(); ++k) {
    if (p.edges[k].i == 4 || p.edges[k].j == 4) {
      w[k] = 0;
    } else {
      without.edges.push_back(s.graph.edges[k]);
    }
  }
  const auto one = detail::per_view_covariance(p, R, w);
  auto q = component_of(without, spec.views, 0);
  const auto reference = dense_reference_covariance(q, R);  // view 4 has no edges: its block stays 0 there
  for (int v = 1; v < spec.views; ++v) {
    if (v == 4) {
      EXPECT_TRUE(std::isinf(one[v](0, 0)));
    } else {
      EXPECT_LT((one[v] - reference[v]).norm(), 1e-6 * reference[v].norm()) << v;
    }
  }
}

TEST(GraphCeres, CovarianceDeclinesAFactorBeyondItsLimitQuickly) {
  // 10,000 views, a random graph of mean degree 10: an expander, whose
  // Cholesky factor fills in to a dense 30,000 x 30,000 (3.6 GB); the
  // symbolic count stops it before anything is allocated.
  const int n = 10000;
  detail::ComponentProblem big;
  for (int v = 0; v < n; ++v) big.ids.push_back(v);
  std::mt19937_64 rng(5);
  auto add = [&](int a, int b) {
    detail::ComponentEdge e;
    e.i = a;
    e.j = b;
    big.edges.push_back(e);
  };
  for (int v = 0; v + 1 < n; ++v) add(v, v + 1);
  for (int k = 0; k < 4 * n; ++k) {
    const int a = static_cast<int>(rng() % n), b = static_cast<int>(rng() % n);
    if (a != b) add(a, b);
  }
  const auto c = detail::per_view_covariance(big, std::vector<Eigen::Matrix3d>(n, Eigen::Matrix3d::Identity()));
  ASSERT_EQ(c.size(), static_cast<std::size_t>(n));
  for (const auto& m : c) EXPECT_TRUE(std::isnan(m(0, 0)));
}

// Measurements for the report (run with --gtest_also_run_disabled_tests):
// analytic against automatic Jacobians on one solve, and the covariance's
// cost on 10,000 views.
TEST(GraphCeres, DISABLED_MeasureAnalyticAgainstAutodiffAndCovarianceCost) {
  GraphSpec spec;
  spec.views = 1000;
  spec.edge_probability = 0.02;
  spec.noise_rad = 2 * kRadPerDeg;
  spec.seed = 31;
  const auto s = erdos_renyi(spec);
  const detail::ComponentProblem p = component_of(s.graph, spec.views, 0);
  for (int autodiff = 0; autodiff < 2; ++autodiff) {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    SO3Manifold manifold;
    std::vector<Eigen::Quaterniond> q = s.truth;
    for (const detail::ComponentEdge& e : p.edges) {
      const Eigen::Matrix3d U = detail::information_sqrt(e.information);
      ceres::CostFunction* f = autodiff ? static_cast<ceres::CostFunction*>(
                                              new ceres::AutoDiffCostFunction<AutodiffEdge, 3, 4, 4>(
                                                  new AutodiffEdge{Eigen::Quaterniond(e.R_ij), U}))
                                        : new detail::GeodesicEdgeCost(e.R_ij, U);
      problem.AddResidualBlock(f, nullptr, q[e.i].coeffs().data(), q[e.j].coeffs().data());
    }
    for (auto& x : q) problem.SetManifold(x.coeffs().data(), &manifold);
    problem.SetParameterBlockConstant(q[0].coeffs().data());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.num_threads = 1;
    so.max_num_iterations = 10;
    so.function_tolerance = so.parameter_tolerance = 1e-14;
    so.gradient_tolerance = 0;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    std::printf("%s: %d iterations, residual+jacobian evaluation %.3f s of %.3f s total\n",
                autodiff ? "autodiff" : "analytic", summary.num_successful_steps + summary.num_unsuccessful_steps,
                summary.residual_evaluation_time_in_seconds + summary.jacobian_evaluation_time_in_seconds,
                summary.total_time_in_seconds);
  }
  // Covariance on 10,000 views: a sparse graph (a ring with a chord per view
  // at distance <= 20, low fill) and an Erdos-Renyi graph of mean degree 10
  // (an expander: the factor fills in, the guard declines).
  for (int kind = 0; kind < 2; ++kind) {
    const int n = 10000;
    detail::ComponentProblem big;
    for (int v = 0; v < n; ++v) big.ids.push_back(v);
    std::mt19937_64 rng(5);
    auto add = [&](int a, int b) {
      detail::ComponentEdge e;
      e.i = a;
      e.j = b;
      e.information = Eigen::Matrix3d::Identity() * 100;
      e.kappa = 200;
      big.edges.push_back(e);
    };
    for (int v = 0; v + 1 < n; ++v) add(v, v + 1);
    if (kind == 0) {
      for (int v = 0; v < n; ++v) add(v, (v + 2 + static_cast<int>(rng() % 19)) % n);
    } else {
      for (int k = 0; k < 4 * n; ++k) {
        const int a = static_cast<int>(rng() % n), b = static_cast<int>(rng() % n);
        if (a != b) add(a, b);
      }
    }
    const std::vector<Eigen::Matrix3d> R(n, Eigen::Matrix3d::Identity());
    const auto start = std::chrono::steady_clock::now();
    const auto c = detail::per_view_covariance(big, R);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("covariance, 10000 views, %s (%zu edges): %.3f s, view 5000 trace %g\n",
                kind == 0 ? "ring with short chords" : "Erdos-Renyi mean degree 10", big.edges.size(), seconds,
                c[5000].trace());
  }
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
