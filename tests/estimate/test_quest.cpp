// QUEST against references computed here, independently of rotkit's code:
// Markley's SVD solution of Wahba's problem (Eigen's JacobiSVD of B) and
// Davenport's q-method by a full symmetric eigen-decomposition of K
// (SelfAdjointEigenSolver), on random problems and on the hard cases of a
// Newton/Halley solver of the characteristic equation: rotation by pi (the
// scalar part of q is 0), two observations, nearly parallel pairs, very
// unequal weights, noise that brings K's two largest eigenvalues together,
// targets unrelated to the sources, NaN/Inf/empty input. The covariance
// against the inverse of the numerically differentiated Fisher information.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "rotkit/core/core.h"
#include "rotkit/estimate/solvers.h"
#include "rotkit/estimate/wahba.h"
#include "test_util.h"

namespace est = rotkit::estimate;
using rotkit_test::angle_between;
using rotkit_test::expect_proper;

namespace {

struct Problem {
  Eigen::Matrix3Xd source, target;
  std::vector<double> weights;  // empty: all 1
};

double weight(const Problem& p, int i) { return p.weights.empty() ? 1.0 : p.weights[static_cast<std::size_t>(i)]; }

// B = sum w t s^T of the normalized directions, in plain loops.
Eigen::Matrix3d profile_matrix(const Problem& p) {
  Eigen::Matrix3d b = Eigen::Matrix3d::Zero();
  for (int i = 0; i < p.source.cols(); ++i) {
    b += weight(p, i) * p.target.col(i).normalized() * p.source.col(i).normalized().transpose();
  }
  return b;
}

// Markley 1988: R = U diag(1, 1, det U det V) V^T.
Eigen::Matrix3d svd_reference(const Problem& p) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(profile_matrix(p), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double d = svd.matrixU().determinant() * svd.matrixV().determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * Eigen::Vector3d(1, 1, d).asDiagonal() * svd.matrixV().transpose();
}

// Davenport: the eigenvector of K's largest eigenvalue (Hamilton, w first).
Eigen::Matrix3d q_method_reference(const Problem& p) {
  const Eigen::Matrix3d b = profile_matrix(p);
  const Eigen::Vector3d z(b(2, 1) - b(1, 2), b(0, 2) - b(2, 0), b(1, 0) - b(0, 1));
  Eigen::Matrix4d k;
  k(0, 0) = b.trace();
  k.block<1, 3>(0, 1) = z.transpose();
  k.block<3, 1>(1, 0) = z;
  k.block<3, 3>(1, 1) = b + b.transpose() - b.trace() * Eigen::Matrix3d::Identity();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(k);
  const Eigen::Vector4d q = eig.eigenvectors().col(3);
  return Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
}

est::QuestOptions options_of(const Problem& p) {
  est::QuestOptions o;
  o.weights.values = p.weights;
  return o;
}

Problem noisy_problem(int n, double sigma, const Eigen::Matrix3d& truth, std::mt19937_64& rng) {
  Problem p;
  p.source = rotkit_test::random_directions(n, rng);
  p.target = rotkit_test::add_noise(truth * p.source, sigma, rng);
  p.target.colwise().normalize();
  return p;
}

// QUEST against both references, to `tolerance` rad; the result's own
// properties (proper rotation, canonical quaternion, rmse from the data).
void expect_agrees(const Problem& p, double tolerance, const std::string& what) {
  SCOPED_TRACE(what);
  const est::FitResult r = est::quest(p.source, p.target, options_of(p));
  expect_proper(r);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(angle_between(r.rotation, svd_reference(p)), tolerance);
  EXPECT_LT(angle_between(r.rotation, q_method_reference(p)), tolerance);
  double ss = 0, w_sum = 0;
  for (int i = 0; i < p.source.cols(); ++i) {
    ss += weight(p, i) * (p.target.col(i).normalized() - r.rotation * p.source.col(i).normalized()).squaredNorm();
    w_sum += weight(p, i);
  }
  // The mean square from 2 (W - tr(R^T B)) carries W's rounding (~eps W):
  // an absolute error of a few eps in rmse^2 (rmse ~ 1e-8 on exact data).
  EXPECT_NEAR(r.rmse * r.rmse, ss / w_sum, 16 * 2.2e-16 + 1e-9 * ss / w_sum);
}

TEST(Quest, AgreesWithSvdAndEigenDecompositionOnRandomProblems) {
  std::mt19937_64 rng(131);
  std::uniform_real_distribution<double> u(0.2, 5.0);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 3 + trial % 12;
    const double sigma = std::pow(10.0, -1 - trial % 5);  // 0.1 .. 1e-5 rad
    Problem p = noisy_problem(n, sigma, rotkit::uniform_rotation(rng).toRotationMatrix(), rng);
    if (trial % 2) {
      for (int i = 0; i < n; ++i) p.weights.push_back(u(rng));
    }
    const est::FitResult r = est::quest(p.source, p.target, options_of(p));
    if (r.conditioning >= 1e-2) {
      EXPECT_GE(r.iterations, 1) << "the Halley path, not the fallback";
    }
    expect_agrees(p, 1e-12, "trial " + std::to_string(trial));
  }
}

TEST(Quest, RotationByPiAboutAnyAxisWhereTheScalarPartIsZero) {
  std::mt19937_64 rng(132);
  std::vector<Eigen::Vector3d> axes = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
                                       Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(0, 1, -1).normalized()};
  for (int i = 0; i < 5; ++i) axes.push_back(rotkit_test::random_directions(1, rng).col(0));
  for (const Eigen::Vector3d& axis : axes) {
    const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(rotkit::pi<double>() * axis));
    for (double sigma : {0.0, 1e-6, 1e-2}) {
      const Problem p = noisy_problem(6, sigma, truth, rng);
      const std::string what = "axis " + std::to_string(axis.x()) + " " + std::to_string(axis.y()) + " " +
                               std::to_string(axis.z()) + " sigma " + std::to_string(sigma);
      expect_agrees(p, 1e-12, what);
      const est::FitResult r = est::quest(p.source, p.target, options_of(p));
      if (sigma == 0.0) {
        EXPECT_LT(angle_between(r.rotation, truth), 1e-12) << what;
        EXPECT_NEAR(r.quaternion.w(), 0.0, 1e-12) << what;
      }
    }
  }
}

TEST(Quest, TwoNonParallelObservations) {
  std::mt19937_64 rng(133);
  for (double angle : {2.0, 1.0, 0.3, 0.05}) {
    for (int trial = 0; trial < 4; ++trial) {
      const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
      const Eigen::Vector3d a = rotkit_test::random_directions(1, rng).col(0);
      const Eigen::Vector3d axis = a.unitOrthogonal();
      Problem p;
      p.source.resize(3, 2);
      p.source.col(0) = a;
      p.source.col(1) = rotkit::so3::exp(Eigen::Vector3d(angle * axis)) * a;
      p.target = rotkit_test::add_noise(truth * p.source, 1e-3, rng);
      p.target.colwise().normalize();
      // Conditioning sin^2(angle/2) (test_wahba): the references themselves
      // are good to ~eps / conditioning.
      const double c = std::pow(std::sin(angle / 2), 2);
      expect_agrees(p, 1e-13 / c, "angle " + std::to_string(angle));
      const est::FitResult exact = est::quest(p.source, truth * p.source, {});
      EXPECT_LT(angle_between(exact.rotation, truth), 1e-13 / c);
    }
  }
}

TEST(Quest, NearlyParallelPairIsAnsweredAccuratelyOrRefused) {
  std::mt19937_64 rng(134);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  for (double angle : {1e-2, 1e-3}) {
    Problem p;
    p.source.resize(3, 2);
    p.source << 1, std::cos(angle), 0, std::sin(angle), 0, 0;
    p.target = truth * p.source;
    const double c = std::pow(std::sin(angle / 2), 2);  // 2.5e-5, 2.5e-7: the q-method fallback
    const est::FitResult r = est::quest(p.source, p.target, {});
    EXPECT_EQ(r.iterations, 0) << "below conditioning 1e-2: the eigen-decomposition";
    EXPECT_NEAR(r.conditioning, c, 1e-3 * c);
    EXPECT_LT(angle_between(r.rotation, truth), 1e-14 / c) << angle;
    expect_agrees(p, 1e-14 / c, "angle " + std::to_string(angle));
  }
  // 1e-4 and 1e-9 rad apart: s2 / s1 = 2.5e-9 and 2.5e-19, below the
  // default degeneracy tolerance 1e-7: refused, not answered.
  for (double angle : {1e-4, 1e-9}) {
    Eigen::Matrix3Xd pair(3, 2);
    pair << 1, std::cos(angle), 0, std::sin(angle), 0, 0;
    EXPECT_THROW(est::quest(pair, truth * pair, {}), rotkit::DegenerateInput) << angle;
  }
}

TEST(Quest, VeryUnequalWeights) {
  std::mt19937_64 rng(135);
  for (double ratio : {1e3, 1e6, 1e9}) {
    for (int trial = 0; trial < 5; ++trial) {
      Problem p = noisy_problem(5, 1e-3, rotkit::uniform_rotation(rng).toRotationMatrix(), rng);
      p.weights = {ratio, ratio, 1.0, 1.0 / ratio, 1.0};
      const est::FitResult r = est::quest(p.source, p.target, options_of(p));
      // Every solver that forms B in double is good to ~eps / conditioning.
      expect_agrees(p, 1e-13 / r.conditioning, "ratio " + std::to_string(ratio));
      // Scale-free: w and c w give the same answer.
      Problem scaled = p;
      for (double& w : scaled.weights) w *= 1e-200;
      EXPECT_LT(angle_between(est::quest(scaled.source, scaled.target, options_of(scaled)).rotation, r.rotation),
                1e-13 / r.conditioning);
    }
  }
}

// Large noise and reflected targets bring lambda_1 and lambda_2 of K
// together (the gap is 2 (s2 + d s3)); targets unrelated to the sources put
// lambda_1 far below the start sum w. Across the fallback threshold
// (conditioning 1e-2) the answer stays the reference's, never another root.
TEST(Quest, CloseEigenvaluesAndFarStartsGiveTheLargestRoot) {
  std::mt19937_64 rng(136);
  int halley = 0, fallback = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const int n = 3 + trial % 6;
    Problem p;
    p.source = rotkit_test::random_directions(n, rng);
    if (trial % 4 == 3) {
      // Sources in a narrow cone (spread 0.02 .. 0.12 rad): conditioning
      // ~1e-3 .. 3e-2, on both sides of the fallback threshold, and noise.
      const Eigen::Vector3d axis = rotkit_test::random_directions(1, rng).col(0);
      const double spread = 0.02 + 0.1 * (trial % 5) / 4.0;
      p.source = (rotkit_test::add_noise(Eigen::Matrix3Xd(axis.replicate(1, n)), spread, rng)).colwise().normalized();
      p.target = rotkit_test::add_noise(rotkit::uniform_rotation(rng).toRotationMatrix() * p.source, 0.01, rng);
      p.target.colwise().normalize();
    } else if (trial % 4 == 0) {
      p.target = rotkit_test::random_directions(n, rng);  // unrelated
    } else {
      // A reflection (det < 0: s2 - s3 small when the noise is small) or a
      // rotation, with noise from 0.03 to 1 rad.
      const Eigen::Matrix3d r = rotkit::uniform_rotation(rng).toRotationMatrix();
      const Eigen::Matrix3d m = trial % 4 == 1 ? Eigen::Matrix3d(r * Eigen::Vector3d(1, 1, -1).asDiagonal()) : r;
      p.target = rotkit_test::add_noise(m * p.source, std::pow(10.0, -1.5 + 1.5 * (trial % 7) / 6.0), rng);
      p.target.colwise().normalize();
    }
    est::FitResult r;
    try {
      r = est::quest(p.source, p.target, options_of(p));
    } catch (const rotkit::DegenerateInput&) {
      continue;  // refused: not unique; the refusal is tested elsewhere
    }
    (r.iterations > 0 ? halley : fallback)++;
    expect_agrees(p, 1e-13 / r.conditioning, "trial " + std::to_string(trial));
  }
  EXPECT_GT(halley, 20);
  EXPECT_GT(fallback, 5);
}

TEST(Quest, IterationCapIsReportedNotHidden) {
  // Unrelated targets: lambda_1 well below the start; one step is not enough.
  std::mt19937_64 rng(137);
  Problem p;
  p.source = rotkit_test::random_directions(6, rng);
  p.target = rotkit_test::random_directions(6, rng);
  est::QuestOptions one;
  one.max_newton_iterations = 1;
  const est::FitResult capped = est::quest(p.source, p.target, one);
  const est::FitResult full = est::quest(p.source, p.target, {});
  ASSERT_GT(full.conditioning, 1e-2);
  EXPECT_TRUE(full.converged);
  EXPECT_GT(full.iterations, 1);
  EXPECT_FALSE(capped.converged);
  EXPECT_EQ(capped.iterations, 1);
  est::QuestOptions zero;
  zero.max_newton_iterations = 0;
  EXPECT_THROW(est::quest(p.source, p.target, zero), rotkit::InvalidInput);
}

TEST(Quest, BadInputIsRefusedWithWhatAndWhere) {
  Eigen::Matrix3Xd s(3, 3);
  s << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  const auto message = [&](const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                           const est::QuestOptions& o) -> std::string {
    try {
      est::quest(source, target, o);
    } catch (const rotkit::InvalidInput& e) {
      return e.what();
    }
    return "accepted";
  };
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (double bad : {nan, inf, -inf}) {
    Eigen::Matrix3Xd t = s;
    t(1, 2) = bad;
    EXPECT_NE(message(s, t, {}).find("target direction 2 is not finite"), std::string::npos) << message(s, t, {});
    EXPECT_NE(message(t, s, {}).find("source direction 2 is not finite"), std::string::npos) << message(t, s, {});
    est::QuestOptions o;
    o.weights.values = {1.0, bad, 1.0};
    EXPECT_NE(message(s, s, o).find("weight 1"), std::string::npos) << message(s, s, o);
  }
  EXPECT_NE(message(Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xd(3, 0), {}).find("no correspondences"), std::string::npos);
  EXPECT_NE(message(s, s.leftCols(2), {}).find("source has 3 points, target 2"), std::string::npos);
}

// Shuster's covariance is the inverse of the Fisher information, the
// Hessian of J(e) = 1/2 sum sigma_i^-2 |t_i - R exp(e) s_i|^2 at the truth on
// noise-free data: here by central differences of J, not by formula.
TEST(Quest, CovarianceIsTheInverseOfTheNumericalFisherInformation) {
  std::mt19937_64 rng(138);
  for (int trial = 0; trial < 4; ++trial) {
    const int n = 3 + trial;
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    Eigen::Matrix3Xd source = rotkit_test::random_directions(n, rng);
    if (trial == 3) {  // nearly planar: an anisotropic information
      source.row(2) *= 0.05;
      source.colwise().normalize();
    }
    const Eigen::Matrix3Xd target = truth * source;
    std::uniform_real_distribution<double> u(1e-3, 5e-3);
    est::QuestOptions o;
    for (int i = 0; i < n; ++i) o.weights.values.push_back(std::pow(u(rng), -2));
    o.weights.inverse_variances = true;
    const auto cost = [&](const Eigen::Vector3d& e) {
      const Eigen::Matrix3d r = truth * rotkit::so3::exp(e);
      double j = 0;
      for (int i = 0; i < n; ++i) j += 0.5 * o.weights.values[i] * (target.col(i) - r * source.col(i)).squaredNorm();
      return j;
    };
    const double h = 1e-4;
    Eigen::Matrix3d fisher;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        const Eigen::Vector3d ea = h * Eigen::Vector3d::Unit(a), eb = h * Eigen::Vector3d::Unit(b);
        fisher(a, b) = (cost(ea + eb) - cost(ea - eb) - cost(eb - ea) + cost(-ea - eb)) / (4 * h * h);
      }
    }
    const est::FitResult r = est::quest(source, target, o);
    ASSERT_TRUE(r.has_covariance);
    const Eigen::Matrix3d expected = fisher.inverse();
    EXPECT_LT((r.covariance - expected).norm(), 1e-6 * expected.norm()) << "trial " << trial;
    EXPECT_LT((r.covariance - r.covariance.transpose()).norm(), 1e-15 * expected.norm());
  }
}

// On exact data every direction solver's rmse is at rounding (~1e-16), not
// the ~1e-8 that the identity 2 (W - tr(R^T B)) leaves after cancellation:
// the residuals are then summed from the data. Unit and non-unit input
// directions, unit and unequal weights.
TEST(Quest, ExactDataGiveRmseAtRoundingForEveryDirectionSolver) {
  std::mt19937_64 rng(140);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 6; ++trial) {
    const int n = 4 + 3 * trial;
    const Eigen::Quaterniond q = rotkit::uniform_rotation(rng);
    Eigen::Matrix3Xd s(3, n), t(3, n);
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d v(g(rng), g(rng), g(rng));
      if (trial % 2 == 0) v.normalize();
      s.col(i) = v;
      t.col(i) = (q * v.normalized()) * (trial % 2 == 0 ? 1.0 : 2.5);
    }
    for (const est::FitSolver& solver : est::fit_solvers()) {
      if (solver.kind != est::SolverKind::directions || solver.robust) continue;
      est::SolverOptions options;
      if (trial >= 3 && solver.weighted) {
        for (int i = 0; i < n; ++i) options.weights.values.push_back(0.5 + i);
      }
      const est::FitResult r = solver.fit(s, t, options);
      EXPECT_LT(angle_between(r.rotation, q.toRotationMatrix()), 1e-13) << solver.name << " trial " << trial;
      EXPECT_LT(r.rmse, 1e-14) << solver.name << " trial " << trial;
    }
  }
}

}  // namespace
