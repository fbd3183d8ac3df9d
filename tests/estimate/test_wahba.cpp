// Wahba solvers: exact recovery including pi, mutual agreement, scipy's
// align_vectors on committed vectors, scipy issue 10444, degenerate input,
// Shuster's covariance against Monte Carlo.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>

#include "rotkit/core/core.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/wahba.h"
#include "test_util.h"

namespace est = rotkit::estimate;
using rotkit_test::angle_between;
using rotkit_test::expect_proper;

namespace {

const std::vector<rotkit_test::NamedWahbaFit> kSolvers = rotkit_test::wahba_solvers();

TEST(Wahba, NoiseFreeExactRecoveryAtEveryAngle) {
  std::mt19937_64 rng(21);
  std::vector<Eigen::Matrix3d> truths = {
      Eigen::Matrix3d::Identity(), rotkit::so3::exp(Eigen::Vector3d(1e-9, 0, 2e-9)),
      rotkit::so3::exp(Eigen::Vector3d(rotkit::pi<double>(), 0, 0)),
      rotkit::so3::exp(Eigen::Vector3d(0, 0, rotkit::pi<double>())),
      rotkit::so3::exp(Eigen::Vector3d(Eigen::Vector3d(1, 1, 1).normalized() * rotkit::pi<double>())),
      rotkit::so3::exp(Eigen::Vector3d(Eigen::Vector3d(-1, 2, 0.3).normalized() * (rotkit::pi<double>() - 1e-7)))};
  for (int i = 0; i < 8; ++i) truths.push_back(rotkit::uniform_rotation(rng).toRotationMatrix());
  for (const auto& truth : truths) {
    for (int n : {2, 3, 10}) {
      const Eigen::Matrix3Xd source = rotkit_test::random_directions(n, rng);
      // Unnormalized inputs: the solvers normalize.
      const Eigen::Matrix3Xd target = 2.5 * truth * source;
      est::FitOptions o;
      std::uniform_real_distribution<double> u(0.5, 2.0);
      for (int i = 0; i < n; ++i) o.weights.values.push_back(u(rng));
      for (const auto& s : kSolvers) {
        const auto r = s.fit(source, target, o);
        SCOPED_TRACE(std::string(s.name) + " n=" + std::to_string(n));
        expect_proper(r);
        EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
        EXPECT_LT(r.rmse, 1e-7);
        EXPECT_TRUE(r.converged);
        EXPECT_FALSE(r.has_translation);
      }
    }
  }
}

TEST(Wahba, AntiParallelVectorsGiveAPiRotation) {
  // x -> -x, y -> -y: the rotation by pi about z (and nothing else).
  Eigen::Matrix3Xd source(3, 2), target(3, 2);
  source << 1, 0, 0, 1, 0, 0;
  target = -source;
  const Eigen::Matrix3d rz_pi = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  for (const auto& s : kSolvers) {
    const auto r = s.fit(source, target, {});
    SCOPED_TRACE(s.name);
    EXPECT_LT(angle_between(r.rotation, rz_pi), 1e-12);
    EXPECT_NEAR(rotkit::rotvec_from_matrix(r.rotation).norm(), rotkit::pi<double>(), 1e-12);
    // Canonical quaternion at w == 0: first non-zero component positive.
    EXPECT_NEAR(r.quaternion.w(), 0.0, 1e-15);
    EXPECT_NEAR(r.quaternion.z(), 1.0, 1e-15);
  }
}

TEST(Wahba, ConditioningIsOneForAnOrthonormalTriadAndFallsWithTheBaseline) {
  const Eigen::Matrix3Xd triad = Eigen::Matrix3d::Identity();
  for (const auto& s : kSolvers) {
    const auto r = s.fit(triad, triad, {});
    EXPECT_NEAR(r.conditioning, 1.0, 1e-12) << s.name;
    EXPECT_LT((r.singular_values - Eigen::Vector3d::Ones()).norm(), 1e-12) << s.name;
  }
  // Two directions an angle a apart: B has s = (cos^2(a/2), sin^2(a/2), 0)
  // times 2, so conditioning = sin^2(a/2).
  for (double a : {1.0, 0.1, 1e-3}) {
    Eigen::Matrix3Xd two(3, 2);
    two << 1, std::cos(a), 0, std::sin(a), 0, 0;
    for (const auto& s : kSolvers) {
      const auto r = s.fit(two, two, {});
      EXPECT_NEAR(r.conditioning, std::pow(std::sin(a / 2), 2), 1e-9) << s.name << " a=" << a;
      EXPECT_GE(r.conditioning, 0.0);
      EXPECT_LE(r.conditioning, 1.0);
    }
  }
}

TEST(Wahba, SolversAgreeOnNoisyDataAndWithKabsch) {
  std::mt19937_64 rng(22);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 2 + trial % 10 * 3;
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const Eigen::Matrix3Xd source = rotkit_test::random_directions(n, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.05, rng);
    target.colwise().normalize();
    est::FitOptions o;
    std::uniform_real_distribution<double> u(0.5, 2.0);
    for (int i = 0; i < n; ++i) o.weights.values.push_back(u(rng));
    const auto reference = est::davenport_q_method(source, target, o);
    for (const auto& s : kSolvers) {
      const auto r = s.fit(source, target, o);
      EXPECT_LT(angle_between(r.rotation, reference.rotation), 1e-10) << s.name << " n=" << n;
      EXPECT_NEAR(r.rmse, reference.rmse, 1e-9) << s.name;
    }
    // Unit vectors without translation: the same objective as Kabsch about the origin.
    est::FitOptions about_origin = o;
    about_origin.estimate_translation = false;
    EXPECT_LT(angle_between(est::kabsch(source, target, about_origin).rotation, reference.rotation), 1e-10);
  }
}

// The quaternion's scalar part vanishes at angle pi, where QUEST's classic
// (gamma, x) form loses q: QUEST and FLAE must pick the well-conditioned
// column of adj(lambda I - K) for every axis, not only the coordinate axes.
TEST(Wahba, SolversAgreeNearPiAboutArbitraryAxesOnNoisyData) {
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Vector3d axis = rotkit_test::random_directions(1, rng).col(0);
    const double angle = rotkit::pi<double>() - (trial % 4 == 0 ? 0.0 : std::pow(10.0, -(trial % 10)));
    const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(angle * axis));
    const int n = 3 + trial % 8;
    const Eigen::Matrix3Xd source = rotkit_test::random_directions(n, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.01, rng);
    target.colwise().normalize();
    const auto reference = est::davenport_q_method(source, target, {});
    for (const auto& s : kSolvers) {
      const auto r = s.fit(source, target, {});
      expect_proper(r);
      EXPECT_LT(angle_between(r.rotation, reference.rotation), 1e-10) << s.name << " trial=" << trial;
      EXPECT_LT(angle_between(r.rotation, truth), 0.1) << s.name;
    }
  }
}

// The closed-form singular values (trigonometric eigenvalue of B^T B, then
// the invariants) against Eigen's Jacobi SVD, for well-spread, planar and
// nearly parallel direction sets.
TEST(Wahba, ReportedSingularValuesAgreeWithJacobiSvd) {
  std::mt19937_64 rng(24);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 2 + trial % 12;
    Eigen::Matrix3Xd source = rotkit_test::random_directions(n, rng);
    if (trial % 3 == 1) source.row(2) *= 1e-3;          // nearly planar
    if (trial % 3 == 2) source.row(1) *= 1e-2, source.row(2) *= 1e-2;  // nearly parallel
    source.colwise().normalize();
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.02, rng);
    target.colwise().normalize();
    const Eigen::Matrix3d b = target * source.transpose();
    const Eigen::Vector3d expected = Eigen::JacobiSVD<Eigen::Matrix3d>(b).singularValues();
    for (const auto& s : kSolvers) {
      est::FitResult r;
      try {
        r = s.fit(source, target, {});
      } catch (const rotkit::DegenerateInput&) {
        continue;  // nearly parallel pairs may be refused; the refusal is tested elsewhere
      }
      EXPECT_LT((r.singular_values - expected).cwiseAbs().maxCoeff(), 1e-9 * expected(0))
          << s.name << " trial=" << trial << " expected " << expected.transpose() << " got "
          << r.singular_values.transpose();
      // The sign of det B is only defined where det B is above its rounding.
      if (std::abs(b.determinant()) > 1e-10 * std::pow(expected(0), 3)) {
        EXPECT_EQ(r.determinant_sign, b.determinant() < 0 ? -1.0 : 1.0) << s.name;
      }
    }
  }
}

struct ScipyCase {
  std::string name;
  Eigen::Matrix3Xd source, target;
  std::vector<double> weights;
  Eigen::Quaterniond q;
  double rssd = 0;
};

std::vector<ScipyCase> read_scipy_cases() {
  std::ifstream in(std::string(ROTKIT_SOURCE_DIR) + "/tests/estimate/data/align_vectors.txt");
  std::vector<ScipyCase> cases;
  std::string word;
  while (in >> word) {
    if (word == "#") {
      std::getline(in, word);
      continue;
    }
    if (word != "case") break;
    ScipyCase c;
    int n;
    in >> c.name >> n;
    c.source.resize(3, n);
    c.target.resize(3, n);
    c.weights.resize(n);
    for (int i = 0; i < n; ++i) {
      in >> c.source(0, i) >> c.source(1, i) >> c.source(2, i) >> c.target(0, i) >> c.target(1, i) >> c.target(2, i) >>
          c.weights[i];
    }
    double w, x, y, z;
    in >> word >> w >> x >> y >> z >> c.rssd;
    c.q = Eigen::Quaterniond(w, x, y, z);
    cases.push_back(c);
  }
  return cases;
}

TEST(Wahba, AgreesWithScipyAlignVectors) {
  const auto cases = read_scipy_cases();
  ASSERT_EQ(cases.size(), 10u) << "tests/estimate/data/align_vectors.txt (scripts/gen_fit_vectors.py)";
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    est::FitOptions o;
    o.weights.values = c.weights;
    o.estimate_translation = false;
    const bool directions = c.name.rfind("points", 0) != 0;
    // scipy's align_vectors is Kabsch about the origin on the vectors as given.
    const auto k = est::kabsch(c.source, c.target, o);
    EXPECT_LT(rotkit::geodesic_distance(k.quaternion, c.q), 1e-10);
    double w_sum = 0;
    for (double w : c.weights) w_sum += w;
    EXPECT_NEAR(k.rmse * std::sqrt(w_sum), c.rssd, 1e-7);
    if (!directions) continue;
    for (const auto& s : kSolvers) {
      const auto r = s.fit(c.source, c.target, o);
      EXPECT_LT(rotkit::geodesic_distance(r.quaternion, c.q), 1e-10) << s.name;
    }
  }
}

TEST(Wahba, ScipyIssue10444IsAProperRotation) {
  // The two vectors of scipy issue 10444: B has rank 2 (s3 = 0), so the sign
  // of det(U V^T) is decided by rounding; an SVD fit without the Kabsch
  // correction returned a reflection there.
  for (const auto& c : read_scipy_cases()) {
    if (c.name != "scipy_issue_10444") continue;
    for (const auto& s : kSolvers) {
      const auto r = s.fit(c.source, c.target, {});
      SCOPED_TRACE(s.name);
      expect_proper(r);
      EXPECT_TRUE(r.coplanar);
      EXPECT_FALSE(r.reflection_fits_better);
      EXPECT_LT((r.rotation * c.source - c.target).cwiseAbs().maxCoeff(), 1e-6);
      EXPECT_LT(rotkit::geodesic_distance(r.quaternion, c.q), 1e-9);
    }
    return;
  }
  FAIL() << "case scipy_issue_10444 missing";
}

TEST(Wahba, DegenerateAndBadInputAreRefused) {
  Eigen::Matrix3Xd parallel(3, 3);
  parallel << 1, -2, 3, 1, -2, 3, 0, 0, 0;  // columns all along (1, 1, 0)
  const Eigen::Matrix3d r = rotkit::so3::exp(Eigen::Vector3d(0.4, -0.2, 0.1));
  Eigen::Matrix3Xd spread(3, 2);
  spread << 1, 0, 0, 1, 0, 0;
  for (const auto& s : kSolvers) {
    SCOPED_TRACE(s.name);
    EXPECT_THROW(s.fit(parallel, r * parallel, {}), rotkit::DegenerateInput);
    EXPECT_THROW(s.fit(spread.leftCols(1), spread.leftCols(1), {}), rotkit::DegenerateInput);
    // Non-parallel sources, but both targets the same: not unique either.
    Eigen::Matrix3Xd same(3, 2);
    same << 0, 0, 0, 0, 1, 1;
    EXPECT_THROW(s.fit(spread, same, {}), rotkit::DegenerateInput);
    Eigen::Matrix3Xd zero = spread;
    zero.col(1).setZero();
    try {
      s.fit(spread, zero, {});
      ADD_FAILURE() << "zero vector accepted";
    } catch (const rotkit::InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("target direction 1 is the zero vector"), std::string::npos) << e.what();
    }
    Eigen::Matrix3Xd nan = spread;
    nan(2, 0) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(s.fit(nan, spread, {}), rotkit::InvalidInput);
    est::FitOptions zero_weight;
    zero_weight.weights.values = {1.0, 0.0};
    EXPECT_THROW(s.fit(spread, spread, zero_weight), rotkit::InvalidInput);
  }
  EXPECT_THROW(est::attitude_covariance(parallel, {1, 1, 1}), rotkit::DegenerateInput);
  EXPECT_THROW(est::attitude_covariance(spread, {1, 0}), rotkit::InvalidInput);
}

TEST(Wahba, ShusterCovarianceMatchesMonteCarlo) {
  std::mt19937_64 rng(23);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  const int n = 4;
  Eigen::Matrix3Xd source(3, n);
  source << 1, 0, 0.6, 0.2, 0, 1, 0.8, 0.1, 0, 0, 0, 0.97;  // three near one plane
  source.colwise().normalize();
  const std::vector<double> sigmas = {0.001, 0.002, 0.004, 0.003};
  const Eigen::Matrix3d p = est::attitude_covariance(source, sigmas);
  est::FitOptions o;
  for (double s : sigmas) o.weights.values.push_back(1.0 / (s * s));
  o.weights.inverse_variances = true;
  Eigen::Matrix3d sample = Eigen::Matrix3d::Zero();
  const int trials = 4000;
  for (int k = 0; k < trials; ++k) {
    // Noise perpendicular to each true target direction, sigma_i per axis.
    Eigen::Matrix3Xd target = truth * source;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d t = target.col(i);
      const Eigen::Vector3d e1 = t.unitOrthogonal(), e2 = t.cross(e1);
      std::normal_distribution<double> normal(0.0, sigmas[i]);
      target.col(i) = (t + normal(rng) * e1 + normal(rng) * e2).normalized();
    }
    const auto r = est::quest(source, target, [&] {
      est::QuestOptions q;
      static_cast<est::FitOptions&>(q) = o;
      return q;
    }());
    EXPECT_LT((r.covariance - p).norm(), 1e-9 * p.norm());
    const Eigen::Vector3d e = rotkit::so3::minus(r.rotation, truth);
    sample += e * e.transpose();
  }
  sample /= trials;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sample(i, i) / p(i, i), 1.0, 0.10) << i;
  EXPECT_LT((sample - p).norm() / p.norm(), 0.10);
}

}  // namespace
