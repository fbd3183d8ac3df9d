// The chordal relaxation (Martinec and Pajdla 2007): noise-free recovery on
// every topology and on both linear-algebra paths (sparse Cholesky; conjugate
// gradients on dense graphs), agreement with the least squares solved densely
// from an independent assembly, the weights argument of the robust methods'
// IRLS, and invariance under edge reversal.
#include <gtest/gtest.h>

#include <algorithm>

#include <random>

#include "../../graph/src/laplacian.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/random.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {
namespace {

struct Truth {
  std::vector<Eigen::Quaterniond> q;
};

RelativeRotation measured(int a, int b, const Truth& t, double information = 1.0) {
  RelativeRotation e;
  e.from = a;
  e.to = b;
  e.rotation = (t.q[a].conjugate() * t.q[b]).normalized();
  e.information = information * Eigen::Matrix3d::Identity();
  return e;
}

Truth random_truth(int n, std::mt19937_64& rng) {
  Truth t;
  for (int i = 0; i < n; ++i) t.q.push_back(uniform_rotation<double>(rng));
  return t;
}

// The driver's ComponentProblem for a graph on views 0..n-1 (anchor 0).
detail::ComponentProblem problem_of(const ViewGraph& g, int n) {
  detail::ComponentProblem p;
  for (int i = 0; i < n; ++i) p.ids.push_back(i);
  for (std::size_t k = 0; k < g.edges.size(); ++k) {
    detail::ComponentEdge e;
    e.i = static_cast<int>(g.edges[k].from);
    e.j = static_cast<int>(g.edges[k].to);
    e.R_ij = g.edges[k].rotation.toRotationMatrix();
    e.kappa = chordal_weight(g.edges[k]);
    e.input = k;
    p.edges.push_back(e);
  }
  return p;
}

void expect_recovered(const GraphResult& r, const Truth& t, double tolerance, const char* what) {
  ASSERT_EQ(r.rotations.size(), t.q.size()) << what;
  for (const ViewRotation& v : r.rotations) {
    EXPECT_LT(geodesic_distance(v.rotation, Eigen::Quaterniond(t.q[0].conjugate() * t.q[v.id])), tolerance)
        << what << " view " << v.id;
  }
}

TEST(GraphChordal, NoiseFreeRecoveryOnEveryTopology) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(0, 1);
  // Tree (a path), cycle, grid with diagonals, Erdos-Renyi, and a dense graph
  // (n = 400, p = 0.5: its factor would be nearly full, so conjugate
  // gradients solve it).
  struct Case {
    const char* name;
    int n;
  };
  for (const Case c : {Case{"path", 30}, Case{"cycle", 50}, Case{"grid", 100}, Case{"erdos-renyi", 300},
                       Case{"dense", 400}}) {
    const Truth t = random_truth(c.n, rng);
    ViewGraph g;
    const std::string name = c.name;
    for (int i = 0; i + 1 < c.n; ++i) {
      if (name != "grid") g.edges.push_back(measured(i, i + 1, t, 0.5 + u(rng)));
    }
    if (name == "cycle") g.edges.push_back(measured(c.n - 1, 0, t));
    if (name == "grid") {
      for (int i = 0; i < c.n; ++i) {
        if (i % 10 != 9) g.edges.push_back(measured(i, i + 1, t));
        if (i + 10 < c.n) g.edges.push_back(measured(i, i + 10, t));
        if (i % 10 != 9 && i + 11 < c.n) g.edges.push_back(measured(i + 11, i, t));
      }
    }
    const double p = name == "erdos-renyi" ? 0.02 : name == "dense" ? 0.5 : 0.0;
    for (int i = 0; i < c.n && p > 0; ++i) {
      for (int j = i + 2; j < c.n; ++j) {
        if (u(rng) < p) g.edges.push_back(measured(i, j, t, 0.5 + u(rng)));
      }
    }
    if (name == "dense" || name == "erdos-renyi") {
      // The path taken: CG on the dense graph, the sparse factor elsewhere.
      EXPECT_EQ(detail::view_ordering(problem_of(g, c.n)).affordable, name != "dense");
    }
    const GraphResult r = average_graph(g, "chordal");
    expect_recovered(r, t, 1e-9, c.name);
    EXPECT_LT(r.chordal_cost, 1e-16) << c.name;
    // The factor, or CG to its residual tolerance (here at once: the
    // spanning tree it starts from is exact on noise-free data).
    EXPECT_TRUE(r.converged) << c.name;
  }
}

TEST(GraphChordal, ConnectionLaplacianMatchesTheCostWithParallelAndReversedEdges) {
  // tr(Y Q Y^T) = sum_e w_e ||Y_j - Y_i R_ij||_F^2 for any Y (here p = 4, not
  // on the manifold), with two parallel edges, one reversed, summed.
  std::mt19937_64 rng(8);
  const int n = 7;
  const Truth t = random_truth(n, rng);
  ViewGraph g;
  for (int i = 0; i + 1 < n; ++i) g.edges.push_back(measured(i, i + 1, t, 1.0 + i));
  g.edges.push_back(measured(2, 5, t, 2.0));
  g.edges.push_back(measured(5, 2, t, 3.0));
  g.edges.push_back(measured(2, 5, t, 0.5));
  for (RelativeRotation& e : g.edges) e.rotation = perturb_gaussian(e.rotation, 0.3, rng);
  const detail::ComponentProblem p = problem_of(g, n);
  const std::vector<double> weights = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  ASSERT_EQ(weights.size(), p.edges.size());
  const Eigen::MatrixXd y = Eigen::MatrixXd::Random(4, 3 * n);
  double expected = 0;
  for (std::size_t k = 0; k < p.edges.size(); ++k) {
    const detail::ComponentEdge& e = p.edges[k];
    expected += weights[k] * (y.middleCols(3 * e.j, 3) - y.middleCols(3 * e.i, 3) * e.R_ij).squaredNorm();
  }
  const detail::SparseMatrix q = detail::connection_laplacian(p, weights);
  EXPECT_NEAR((y * q * y.transpose()).trace(), expected, 1e-12 * expected);
  EXPECT_LT((Eigen::MatrixXd(q) - Eigen::MatrixXd(q).transpose()).norm(), 1e-15);
  // Every diagonal block is stored in full (the certificate's S shares Q's pattern).
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        bool stored = false;
        for (detail::SparseMatrix::InnerIterator it(q, 3 * i + b); it; ++it) stored = stored || it.index() == 3 * i + a;
        EXPECT_TRUE(stored) << i << " " << a << " " << b;
      }
}

TEST(GraphChordal, AgreesWithDenseLeastSquares) {
  std::mt19937_64 rng(6);
  const int n = 25;
  const Truth t = random_truth(n, rng);
  std::uniform_real_distribution<double> u(0, 1);
  ViewGraph g;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (j != i + 1 && u(rng) >= 0.3) continue;
      RelativeRotation e = measured(i, j, t, 0.5 + 3 * u(rng));
      e.rotation = perturb_gaussian(e.rotation, 0.2, rng);
      g.edges.push_back(e);
    }
  }
  const GraphResult c = average_graph(g, "chordal");
  // The relaxation is grounded (X_g = I) at the view of largest summed
  // weight (laplacian.h's documented rule), then the driver moves the anchor,
  // view 0, to the identity: expected R_i = P_0^T P_i with P the projected
  // blocks of the dense solution grounded at g.
  std::vector<double> degree(n, 0.0);
  for (const RelativeRotation& e : g.edges) {
    degree[e.from] += chordal_weight(e);
    degree[e.to] += chordal_weight(e);
  }
  const int grounded = static_cast<int>(std::max_element(degree.begin(), degree.end()) - degree.begin());
  // Unknowns: x_i^T (the rows of X_i, as columns), i != g; the residual
  // (X_j - X_i R_ij)^T = X_j^T - R_ij^T X_i^T, one 3x3 block per edge,
  // assembled here edge by edge into dense normal equations.
  auto column = [&](int v) { return 3 * (v < grounded ? v : v - 1); };
  const int free = 3 * (n - 1);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(free, free);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(free, 3);
  for (const RelativeRotation& e : g.edges) {
    const double w = chordal_weight(e);
    const Eigen::Matrix3d rij = e.rotation.toRotationMatrix();
    const int i = static_cast<int>(e.from), j = static_cast<int>(e.to);
    Eigen::MatrixXd d = Eigen::MatrixXd::Zero(3, 3 * n);
    d.middleCols(3 * j, 3) += Eigen::Matrix3d::Identity();
    d.middleCols(3 * i, 3) -= rij.transpose();
    Eigen::MatrixXd df = Eigen::MatrixXd::Zero(3, free);
    for (int v = 0; v < n; ++v) {
      if (v != grounded) df.middleCols(column(v), 3) = d.middleCols(3 * v, 3);
    }
    a += w * df.transpose() * df;
    b -= w * df.transpose() * d.middleCols(3 * grounded, 3);  // X_g = I
  }
  const Eigen::MatrixXd x = a.ldlt().solve(b);
  std::vector<Eigen::Matrix3d> projected(n, Eigen::Matrix3d::Identity());
  for (int v = 0; v < n; ++v) {
    if (v == grounded) continue;
    const Eigen::Matrix3d xi = x.middleRows(column(v), 3).transpose();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(xi, Eigen::ComputeFullU | Eigen::ComputeFullV);
    projected[v] = svd.matrixU() * svd.matrixV().transpose();
    ASSERT_GT(projected[v].determinant(), 0);
  }
  for (const ViewRotation& v : c.rotations) {
    const Eigen::Matrix3d ref = projected[0].transpose() * projected[v.id];
    EXPECT_LT((v.rotation.toRotationMatrix() - ref).norm(), 1e-10) << v.id;
  }
}

TEST(GraphChordal, ConjugateGradientsOnADenseNoisyGraphMatchADenseFactor) {
  std::mt19937_64 rng(17);
  const int n = 400;
  const Truth t = random_truth(n, rng);
  std::uniform_real_distribution<double> u(0, 1);
  ViewGraph g;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (j != i + 1 && u(rng) >= 0.5) continue;
      RelativeRotation e = measured(i, j, t, 0.5 + u(rng));
      e.rotation = perturb_gaussian(e.rotation, 0.1, rng);
      g.edges.push_back(e);
    }
  }
  const detail::ComponentProblem p = problem_of(g, n);
  ASSERT_FALSE(detail::view_ordering(p).affordable);  // the CG path
  detail::ChordalSolveInfo info;
  const std::vector<Eigen::Matrix3d> cg = detail::chordal_rotations(p, info);
  EXPECT_TRUE(info.converged);
  EXPECT_GT(info.iterations, 0);
  // The same grounded system by a dense Cholesky factorization.
  const detail::GroundedLaplacian grounded = detail::ground_laplacian(p, detail::connection_laplacian(p));
  const Eigen::MatrixXd x = Eigen::MatrixXd(grounded.g).llt().solve(grounded.rhs);
  for (int v = 1; v < n; ++v) {
    const Eigen::Matrix3d xi = x.middleRows(3 * v, 3).transpose();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(xi, Eigen::ComputeFullU | Eigen::ComputeFullV);
    EXPECT_LT((cg[v] - svd.matrixU() * svd.matrixV().transpose()).norm(), 1e-9) << v;
  }
}

TEST(GraphChordal, WeightsOfTheRobustMethodsIgnoreAZeroWeightedOutlier) {
  std::mt19937_64 rng(4);
  const int n = 20;
  const Truth t = random_truth(n, rng);
  ViewGraph g;
  for (int i = 0; i < n; ++i) g.edges.push_back(measured(i, (i + 1) % n, t));
  for (int i = 0; i < n; i += 3) g.edges.push_back(measured(i, (i + 7) % n, t));
  g.edges[5].rotation = uniform_rotation<double>(rng);  // an outlier
  detail::ComponentProblem p = problem_of(g, n);
  std::vector<double> w(p.edges.size(), 1.0);
  const std::vector<Eigen::Matrix3d> polluted = detail::chordal_rotations(p, w);
  w[5] = 0.0;
  const std::vector<Eigen::Matrix3d> clean = detail::chordal_rotations(p, w);
  double worst_polluted = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d truth = (t.q[0].conjugate() * t.q[i]).toRotationMatrix();
    EXPECT_LT((clean[i] - truth).norm(), 1e-9) << i;
    worst_polluted = std::max(worst_polluted, (polluted[i] - truth).norm());
  }
  EXPECT_GT(worst_polluted, 1e-3);  // the outlier matters when weighted
  EXPECT_THROW(detail::chordal_rotations(p, std::vector<double>(3, 1.0)), Error);
  w[2] = -1.0;
  EXPECT_THROW(detail::chordal_rotations(p, w), Error);
}

TEST(GraphChordal, InvariantUnderEdgeReversal) {
  std::mt19937_64 rng(12);
  const int n = 60;
  const Truth t = random_truth(n, rng);
  std::uniform_real_distribution<double> u(0, 1);
  ViewGraph g;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (j != i + 1 && u(rng) >= 0.08) continue;
      RelativeRotation e = measured(i, j, t, 0.5 + u(rng));
      e.rotation = perturb_gaussian(e.rotation, 0.1, rng);
      g.edges.push_back(e);
    }
  }
  ViewGraph reversed = g;
  for (std::size_t k = 1; k < reversed.edges.size(); k += 2) {
    RelativeRotation& e = reversed.edges[k];
    std::swap(e.from, e.to);
    e.rotation = e.rotation.conjugate();
  }
  const GraphResult a = average_graph(g, "chordal");
  const GraphResult b = average_graph(reversed, "chordal");
  EXPECT_NEAR(a.cost, b.cost, 1e-10 * a.cost);
  for (std::size_t k = 0; k < a.rotations.size(); ++k) {
    EXPECT_LT(geodesic_distance(a.rotations[k].rotation, b.rotations[k].rotation), 1e-10);
  }
}

}  // namespace
}  // namespace graph
}  // namespace rotkit
