// Bearing vectors (OpenGV), RANSAC, Ceres refinement with robust losses and
// its covariance, and the Stanford bunny as real data.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "rotkit/core/core.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/estimate/estimate.h"
#include "test_util.h"

namespace est = rotkit::estimate;
using rotkit_test::angle_between;
using rotkit_test::expect_proper;

namespace {

// Replaces a fraction of the targets by points uniform in a box of half-size
// `extent`: gross outliers. Returns the indices left untouched.
std::vector<int> corrupt(Eigen::Matrix3Xd* target, double fraction, double extent, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-extent, extent);
  std::vector<int> clean;
  const int n = static_cast<int>(target->cols());
  const int bad = static_cast<int>(fraction * n);
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  for (int k = 0; k < n; ++k) {
    if (k < bad) {
      target->col(order[k]) = rotkit_test::draw_xyz(u, rng);
    } else {
      clean.push_back(order[k]);
    }
  }
  std::sort(clean.begin(), clean.end());
  return clean;
}

TEST(Bearing, RotationOnlyRecoversAPureRotation) {
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const Eigen::Matrix3Xd source = rotkit_test::random_directions(20, rng);
    const auto r = est::bearing_rotation_only(source, truth * source);
    expect_proper(r);
    EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
    // With noise it stays close to Wahba's optimum (OpenGV centers the bearings).
    Eigen::Matrix3Xd noisy = rotkit_test::add_noise(truth * source, 1e-3, rng);
    noisy.colwise().normalize();
    const auto o = est::bearing_rotation_only(source, noisy);
    EXPECT_LT(angle_between(o.rotation, est::davenport_q_method(source, noisy).rotation), 2e-3);
  }
  const Eigen::Matrix3Xd two = Eigen::Matrix3d::Identity().leftCols(2);
  EXPECT_THROW(est::bearing_rotation_only(two, two), rotkit::DegenerateInput);
  est::FitOptions weighted;
  weighted.weights.values.assign(3, 1.0);
  EXPECT_THROW(est::bearing_rotation_only(Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity(), weighted),
               rotkit::InvalidInput);
}

TEST(Bearing, EigensolverRecoversRotationWithTranslation) {
  std::mt19937_64 rng(32);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3d truth =
        rotkit::so3::exp(Eigen::Vector3d(rotkit_test::random_points(1, 0.2, rng).col(0)));
    const Eigen::Vector3d t(0.5, -0.2, 0.1);
    // Scene points all around the source camera at depths 4 to 8 (an
    // omnidirectional view, as in OpenGV's own tests: a narrow field of view
    // gives the eigensolver its rotation-translation ambiguity).
    Eigen::Matrix3Xd points = rotkit_test::random_directions(50, rng);
    std::uniform_real_distribution<double> depth(4.0, 8.0);
    for (int i = 0; i < 50; ++i) points.col(i) *= depth(rng);
    const Eigen::Matrix3Xd in_target = (truth * points).colwise() + t;
    est::EigensolverOptions o;
    o.initial_rotation = truth * rotkit::so3::exp(Eigen::Vector3d(0.05, -0.03, 0.02));
    const auto r = est::bearing_eigensolver(points, in_target, o);
    expect_proper(r);
    EXPECT_LT(angle_between(r.rotation, truth), 1e-6);
    EXPECT_GT(std::abs(r.translation.normalized().dot(t.normalized())), 1.0 - 1e-6);
  }
}

// Starts a few degrees off can stop OpenGV's iteration in a local minimum of
// the smallest eigenvalue; the restarts find the global one (0, noise-free).
TEST(Bearing, EigensolverRestartsEscapeLocalMinimaNearTheStart) {
  std::mt19937_64 rng(34);
  int single_start_misses = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(rotkit_test::random_points(1, 0.2, rng).col(0)));
    Eigen::Matrix3Xd points = rotkit_test::random_directions(50, rng);
    std::uniform_real_distribution<double> depth(4.0, 8.0);
    for (int i = 0; i < 50; ++i) points.col(i) *= depth(rng);
    const Eigen::Matrix3Xd in_target = (truth * points).colwise() + Eigen::Vector3d(0.5, -0.2, 0.1);
    est::EigensolverOptions o;
    o.initial_rotation = truth * rotkit::so3::exp(Eigen::Vector3d(0.06 * rotkit_test::random_directions(1, rng).col(0)));
    const auto r = est::bearing_eigensolver(points, in_target, o);
    EXPECT_LT(angle_between(r.rotation, truth), 1e-6) << "trial " << trial;
    EXPECT_EQ(r.starts, 7);
    EXPECT_EQ(r.iterations, 0);  // OpenGV reports no iteration count
    o.restarts = 0;
    if (angle_between(est::bearing_eigensolver(points, in_target, o).rotation, truth) > 1e-6) ++single_start_misses;
  }
  // The restarts matter: one start alone misses some of these.
  EXPECT_GT(single_start_misses, 0);
}

TEST(Ransac, PointCloudWithThirtyPercentOutliers) {
  std::mt19937_64 rng(33);
  for (bool translation : {true, false}) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const Eigen::Vector3d t = translation ? Eigen::Vector3d(1, -2, 3) : Eigen::Vector3d::Zero();
    const Eigen::Matrix3Xd source = rotkit_test::random_points(200, 1.0, rng);
    Eigen::Matrix3Xd target = (truth * source).colwise() + t;
    const std::vector<int> clean = corrupt(&target, 0.3, 5.0, rng);
    est::RansacOptions o;
    o.threshold = 1e-6;
    o.estimate_translation = translation;
    const auto r = est::ransac_point_cloud(source, target, o);
    SCOPED_TRACE(translation ? "with translation" : "about the origin");
    expect_proper(r);
    EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
    EXPECT_LT((r.translation - t).norm(), 1e-11);
    EXPECT_EQ(r.inliers, clean);
    EXPECT_LT(r.rmse, 1e-12);
    // Same seed, same answer.
    const auto again = est::ransac_point_cloud(source, target, o);
    EXPECT_EQ(again.inliers, r.inliers);
    EXPECT_EQ(again.iterations, r.iterations);
  }
}

TEST(Ransac, RotationOnlyBearingsWithOutliers) {
  std::mt19937_64 rng(34);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  const Eigen::Matrix3Xd source = rotkit_test::random_directions(100, rng);
  Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 1e-4, rng);
  std::vector<int> clean = corrupt(&target, 0.3, 1.0, rng);
  est::RansacOptions o;
  o.threshold = 2e-3;  // radians
  const auto r = est::ransac_rotation_only(source, target, o);
  expect_proper(r);
  EXPECT_LT(angle_between(r.rotation, truth), 1e-4);
  EXPECT_GE(r.inliers.size(), clean.size() - 1);
  EXPECT_LE(r.inliers.size(), clean.size() + 3);  // a random outlier may fall within 2 mrad
}

TEST(CeresRefine, ExactFromAPerturbedStartOnBothManifolds) {
  std::mt19937_64 rng(35);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  const Eigen::Matrix3Xd source = rotkit_test::random_points(30, 1.0, rng);
  const Eigen::Matrix3Xd target = (truth * source).colwise() + Eigen::Vector3d(0.1, 0.2, 0.3);
  est::FitResult start;
  start.rotation = truth * rotkit::so3::exp(Eigen::Vector3d(0.3, -0.2, 0.1));
  start.quaternion = rotkit::quat_from_matrix(start.rotation);
  for (auto manifold : {est::RotationManifold::so3_right, est::RotationManifold::ceres_eigen_quaternion}) {
    est::RefineOptions o;
    o.manifold = manifold;
    const auto r = est::refine_rotation(source, target, start, o);
    expect_proper(r);
    EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
    EXPECT_LT((r.translation - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 1e-11);
    EXPECT_GT(r.iterations, 0);
  }
}

TEST(CeresRefine, LeastSquaresEqualsTheClosedFormsAndItsCovariance) {
  std::mt19937_64 rng(36);
  for (bool directions : {false, true}) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    Eigen::Matrix3Xd source = directions ? rotkit_test::random_directions(25, rng)
                                         : rotkit_test::random_points(25, 1.0, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.01, rng);
    if (directions) target.colwise().normalize();
    est::RefineOptions o;
    o.directions = directions;
    std::uniform_real_distribution<double> u(0.5, 2.0);
    for (int i = 0; i < 25; ++i) o.weights.values.push_back(u(rng));
    est::FitOptions closed;
    closed.weights = o.weights;
    const auto reference =
        directions ? est::davenport_q_method(source, target, closed) : est::kabsch(source, target, closed);
    for (auto manifold : {est::RotationManifold::so3_right, est::RotationManifold::ceres_eigen_quaternion}) {
      o.manifold = manifold;
      const auto r = est::ceres_fit(source, target, o);
      SCOPED_TRACE(std::string(directions ? "directions " : "points ") +
                   (manifold == est::RotationManifold::so3_right ? "so3" : "eigen quaternion"));
      EXPECT_LT(angle_between(r.rotation, reference.rotation), 1e-10);
      EXPECT_NEAR(r.rmse, reference.rmse, 1e-10);
      ASSERT_TRUE(r.has_covariance);
      // Same Gauss-Newton information, so the same covariance in the same
      // (right) tangent: the Ceres-manifold conversion is checked here.
      EXPECT_LT((r.covariance - reference.covariance).norm(), 1e-6 * reference.covariance.norm());
    }
  }
}

TEST(CeresRefine, CauchyLossRecoversTheRotationWithThirtyPercentGrossOutliers) {
  std::mt19937_64 rng(37);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const Eigen::Matrix3Xd source = rotkit_test::random_points(100, 1.0, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise((truth * source).colwise() + Eigen::Vector3d(1, 1, 1), 1e-3, rng);
    const std::vector<int> clean = corrupt(&target, 0.3, 3.0, rng);
    est::RefineOptions o;
    o.loss = rotkit::parse_robust_loss("cauchy:0.01");
    const auto plain = est::kabsch(source, target);
    const auto r = est::ceres_fit(source, target, o);  // from the outlier-spoiled Kabsch
    EXPECT_GT(angle_between(plain.rotation, truth), 1e-2) << "outliers should spoil least squares";
    EXPECT_LT(angle_between(r.rotation, truth), 1e-3) << "trial " << trial;
    EXPECT_TRUE(r.converged);
    EXPECT_EQ(r.inliers, clean);
  }
}

TEST(CeresRefine, CovarianceMatchesMonteCarlo) {
  std::mt19937_64 rng(38);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  Eigen::Matrix3Xd source = rotkit_test::random_points(12, 1.0, rng);
  source.row(1) *= 0.3;
  const double sigma = 0.02;
  est::RefineOptions o;
  o.loss = rotkit::parse_robust_loss("huber:1.0");  // inactive at this noise: the covariance is the LS one
  rotkit_test::expect_covariance_matches(
      rotkit_test::monte_carlo_covariance(
          [&](const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t) { return est::ceres_fit(s, t, o); }, source,
          truth, sigma, 1500, rng),
      0.10);
}

TEST(CeresRefine, LossParsingAndBadInput) {
  EXPECT_EQ(rotkit::parse_robust_loss("huber:0.5").kind, rotkit::LossKind::huber);
  EXPECT_DOUBLE_EQ(rotkit::parse_robust_loss("tukey:2").scale, 2.0);
  EXPECT_EQ(rotkit::parse_robust_loss("none").kind, rotkit::LossKind::none);
  for (const char* bad : {"huber", "huber:", "huber:-1", "huber:x", "bogus:1", "cauchy:nan"}) {
    EXPECT_THROW(rotkit::parse_robust_loss(bad), rotkit::InvalidInput) << bad;
  }
  Eigen::Matrix3Xd p = Eigen::Matrix3d::Identity();
  p(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(est::ceres_fit(p, Eigen::Matrix3d::Identity()), rotkit::InvalidInput);
}

// ---- real data: the Stanford bunny (ASCII PCD, ../shared/data) ----

TEST(RealData, StanfordBunnyRotatedWithNoiseAndOutliersIsFitBack) {
  const std::string path = std::string(ROTKIT_SHARED_DATA_DIR) + "/point-clouds/bun0.pcd";
  if (!std::ifstream(path)) GTEST_SKIP() << path << " is absent (shared data not checked out)";
  const Eigen::Matrix3Xd bunny = rotkit::data::read_point_cloud(path);
  ASSERT_EQ(bunny.cols(), 397) << "bun0.pcd declares 397 points";
  std::mt19937_64 rng(39);
  const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(0.4, -1.1, 2.0));
  const Eigen::Vector3d t(0.05, -0.02, 0.3);
  const Eigen::Matrix3Xd exact = (truth * bunny).colwise() + t;
  // Noise-free: every closed form is exact.
  for (const auto& r : {est::kabsch(bunny, exact), est::horn(bunny, exact), est::umeyama(bunny, exact)}) {
    EXPECT_LT(angle_between(r.rotation, truth), 1e-12) << r.method;
  }
  // 0.2 mm noise on a ~15 cm bunny, then 25% of the points thrown anywhere.
  Eigen::Matrix3Xd target = rotkit_test::add_noise(exact, 2e-4, rng);
  const std::vector<int> clean = corrupt(&target, 0.25, 0.3, rng);
  est::RansacOptions ro;
  ro.threshold = 1e-3;
  const auto ransac = est::ransac_point_cloud(bunny, target, ro);
  EXPECT_LT(angle_between(ransac.rotation, truth), 5e-3);
  EXPECT_GE(ransac.inliers.size(), clean.size() - 2);
  est::RefineOptions co;
  co.loss = rotkit::parse_robust_loss("cauchy:1e-3");
  const auto robust = est::refine_rotation(bunny, target, ransac, co);
  EXPECT_LT(angle_between(robust.rotation, truth), 5e-3);
  EXPECT_LT((robust.translation - t).norm(), 1e-3);
  EXPECT_NEAR(robust.rmse, 2e-4 * std::sqrt(3.0), 1e-4);
  // The reported 1-sigma angle is the right size for the error seen.
  const double error = rotkit::so3::minus(robust.rotation, truth).norm();
  EXPECT_LT(error, 5.0 * std::sqrt(robust.covariance.trace()));
}

}  // namespace
