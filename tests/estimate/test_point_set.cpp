// Kabsch, Horn, Umeyama: exact recovery, mutual agreement, Eigen's umeyama and
// OpenGV's threept_arun as independent references, reflections, degenerate
// input, covariance against Monte Carlo.
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>

#include <Eigen/Geometry>
#include <opengv/point_cloud/PointCloudAdapter.hpp>
#include <opengv/point_cloud/methods.hpp>

#include "rotkit/core/core.h"
#include "rotkit/estimate/point_set.h"
#include "test_util.h"

namespace est = rotkit::estimate;
using rotkit_test::angle_between;
using rotkit_test::expect_proper;

namespace {

// The closed-form point fits of the registry.
const std::vector<rotkit_test::NamedFit> kFits = rotkit_test::point_solvers();

// Rotations over the regimes: identity, tiny, generic, near pi, exactly pi.
std::vector<Eigen::Matrix3d> test_rotations(std::mt19937_64& rng) {
  std::vector<Eigen::Matrix3d> rs = {Eigen::Matrix3d::Identity(),
                                     rotkit::so3::exp(Eigen::Vector3d(1e-8, -2e-8, 3e-9)),
                                     rotkit::so3::exp(Eigen::Vector3d(0.0, 0.0, rotkit::pi<double>())),
                                     rotkit::so3::exp(Eigen::Vector3d(Eigen::Vector3d(1.0, 2.0, -0.5).normalized() *
                                                                      (rotkit::pi<double>() - 1e-9)))};
  for (int i = 0; i < 6; ++i) rs.push_back(rotkit::uniform_rotation(rng).toRotationMatrix());
  return rs;
}

TEST(PointSetFit, NoiseFreeExactRecoveryEverySolver) {
  std::mt19937_64 rng(11);
  for (const Eigen::Matrix3d& truth : test_rotations(rng)) {
    const Eigen::Matrix3Xd source = rotkit_test::random_points(20, 2.0, rng);
    const Eigen::Vector3d t(0.3, -1.2, 4.0);
    for (bool translation : {true, false}) {
      for (bool weighted : {false, true}) {
        est::FitOptions options;
        options.estimate_translation = translation;
        if (weighted) {
          std::uniform_real_distribution<double> u(0.1, 3.0);
          for (int i = 0; i < 20; ++i) options.weights.values.push_back(u(rng));
        }
        for (const auto& f : kFits) {
          const double scale = std::string(f.name) == "umeyama" ? 1.7 : 1.0;
          Eigen::Matrix3Xd target = scale * truth * source;
          if (translation) target.colwise() += t;
          const est::FitResult r = f.fit(source, target, options);
          SCOPED_TRACE(std::string(f.name) + (translation ? " +t" : " no t") + (weighted ? " weighted" : ""));
          expect_proper(r);
          EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
          EXPECT_NEAR(r.scale, scale, 1e-12 * scale);
          EXPECT_EQ(r.has_translation, translation);
          if (translation) {
            EXPECT_LT((r.translation - t).norm(), 1e-11);
          }
          EXPECT_LT(r.rmse, 1e-12);
          EXPECT_FALSE(r.reflection_fits_better);
          EXPECT_GT(r.conditioning, 0.01);
        }
      }
    }
  }
}

TEST(PointSetFit, ClosedFormsAgreeOnNoisyData) {
  std::mt19937_64 rng(12);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const int n = 3 + trial * 7;
    const Eigen::Matrix3Xd source = rotkit_test::random_points(n, 1.0, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.1, rng);
    target.colwise() += Eigen::Vector3d(5, 6, 7);
    est::FitOptions options;
    std::uniform_real_distribution<double> u(0.2, 2.0);
    for (int i = 0; i < n; ++i) options.weights.values.push_back(u(rng));
    const auto k = est::kabsch(source, target, options);
    const auto h = est::horn(source, target, options);
    // Umeyama's rotation does not depend on the scale (Eq. 40).
    const auto m = est::umeyama(source, target, options);
    EXPECT_LT(angle_between(k.rotation, h.rotation), 1e-10) << "n=" << n;
    EXPECT_LT(angle_between(k.rotation, m.rotation), 1e-10) << "n=" << n;
    EXPECT_LT((k.translation - h.translation).norm(), 1e-10);
    EXPECT_NEAR(k.rmse, h.rmse, 1e-12);
  }
}

TEST(PointSetFit, MatchesEigenUmeyama) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const Eigen::Matrix3Xd source = rotkit_test::random_points(50, 1.0, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise(0.8 * truth * source, 0.05, rng);
    target.colwise() += Eigen::Vector3d(-1, 2, 0.5);
    for (bool with_scale : {false, true}) {
      const Eigen::Matrix4d eig = Eigen::umeyama(source, target, with_scale);
      const auto r = with_scale ? est::umeyama(source, target) : est::kabsch(source, target);
      const double c = with_scale ? r.scale : 1.0;
      EXPECT_LT(angle_between(r.rotation, eig.topLeftCorner<3, 3>() / c), 1e-10);
      EXPECT_LT((r.translation - eig.topRightCorner<3, 1>()).norm(), 1e-10);
      if (with_scale) {
        EXPECT_NEAR(r.scale, std::cbrt(eig.topLeftCorner<3, 3>().determinant()), 1e-10);
      }
    }
  }
}

TEST(PointSetFit, MatchesOpenGVThreePointArun) {
  std::mt19937_64 rng(14);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const Eigen::Matrix3Xd source = rotkit_test::random_points(30, 1.0, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.05, rng);
    target.colwise() += Eigen::Vector3d(1, 2, 3);
    // OpenGV: threept_arun returns [R t] from frame 2 to frame 1, p1 = R p2 + t.
    opengv::points_t p1, p2;
    for (int i = 0; i < 30; ++i) {
      p1.push_back(target.col(i));
      p2.push_back(source.col(i));
    }
    opengv::point_cloud::PointCloudAdapter adapter(p1, p2);
    const opengv::transformation_t ogv = opengv::point_cloud::threept_arun(adapter);
    const auto r = est::kabsch(source, target);
    EXPECT_LT(angle_between(r.rotation, ogv.leftCols<3>()), 1e-10);
    EXPECT_LT((r.translation - ogv.col(3)).norm(), 1e-10);
  }
}

TEST(PointSetFit, ReflectedDataGivesBestProperRotationAndSaysSo) {
  std::mt19937_64 rng(15);
  const Eigen::Matrix3Xd source = rotkit_test::random_points(12, 1.0, rng);
  const Eigen::Matrix3d mirror = Eigen::Vector3d(1, 1, -1).asDiagonal();
  const Eigen::Matrix3Xd target = mirror * source;  // a left-handed copy
  for (const auto& f : kFits) {
    const auto r = f.fit(source, target, {});
    SCOPED_TRACE(f.name);
    expect_proper(r);
    EXPECT_TRUE(r.reflection_fits_better);
    EXPECT_EQ(r.determinant_sign, -1.0);
    EXPECT_GT(r.rmse, 0.01);
  }
  // The proper fit is the best rotation: every solver gives the same one.
  EXPECT_LT(angle_between(est::kabsch(source, target).rotation, est::horn(source, target).rotation), 1e-10);
}

TEST(PointSetFit, CoplanarPointsAreFitAndReported) {
  std::mt19937_64 rng(16);
  Eigen::Matrix3Xd source = rotkit_test::random_points(10, 1.0, rng);
  source.row(2).setConstant(0.5);  // all in the plane z = 0.5
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  const Eigen::Matrix3Xd target = truth * source;
  for (const auto& f : kFits) {
    const auto r = f.fit(source, target, {});
    SCOPED_TRACE(f.name);
    EXPECT_TRUE(r.coplanar);
    EXPECT_FALSE(r.reflection_fits_better);
    EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
  }
}

TEST(PointSetFit, DegenerateAndBadInputAreRefused) {
  Eigen::Matrix3Xd collinear(3, 5);
  for (int i = 0; i < 5; ++i) collinear.col(i) = Eigen::Vector3d(1, 2, 3) * (i - 2.0) + Eigen::Vector3d(4, 0, 1);
  const Eigen::Matrix3d r = rotkit::so3::exp(Eigen::Vector3d(0.1, 0.2, 0.3));
  for (const auto& f : kFits) {
    SCOPED_TRACE(f.name);
    EXPECT_THROW(f.fit(collinear, r * collinear, {}), rotkit::DegenerateInput);
    EXPECT_THROW(f.fit(collinear.leftCols(2), r * collinear.leftCols(2), {}), rotkit::DegenerateInput);
    EXPECT_THROW(f.fit(collinear.leftCols(1), collinear.leftCols(1), {}), rotkit::DegenerateInput);
    est::FitOptions about_origin;
    about_origin.estimate_translation = false;
    Eigen::Matrix3Xd parallel(3, 3);
    parallel << 1, 2, -3, 1, 2, -3, 0, 0, 0;
    EXPECT_THROW(f.fit(parallel, r * parallel, about_origin), rotkit::DegenerateInput);
    // Two non-parallel vectors about the origin do fix the rotation.
    EXPECT_LT(angle_between(f.fit(collinear.leftCols(2), r * collinear.leftCols(2), about_origin).rotation, r),
              1e-12);

    std::mt19937_64 rng(17);
    const Eigen::Matrix3Xd good = rotkit_test::random_points(6, 1.0, rng);
    Eigen::Matrix3Xd with_nan = good;
    with_nan(1, 4) = std::numeric_limits<double>::quiet_NaN();
    try {
      f.fit(with_nan, good, {});
      ADD_FAILURE() << "NaN accepted";
    } catch (const rotkit::InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("source point 4 is not finite"), std::string::npos) << e.what();
    }
    Eigen::Matrix3Xd with_inf = good;
    with_inf(0, 2) = std::numeric_limits<double>::infinity();
    EXPECT_THROW(f.fit(good, with_inf, {}), rotkit::InvalidInput);
    EXPECT_THROW(f.fit(good, good.leftCols(5), {}), rotkit::InvalidInput);
    EXPECT_THROW(f.fit(Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xd(3, 0), {}), rotkit::InvalidInput);
    for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      est::FitOptions o;
      o.weights.values.assign(6, 1.0);
      o.weights.values[3] = bad;
      try {
        f.fit(good, good, o);
        ADD_FAILURE() << "weight " << bad << " accepted";
      } catch (const rotkit::InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("weight 3"), std::string::npos) << e.what();
      }
    }
    est::FitOptions short_weights;
    short_weights.weights.values.assign(5, 1.0);
    EXPECT_THROW(f.fit(good, good, short_weights), rotkit::InvalidInput);
  }
}

TEST(PointSetFit, FarFromOriginKeepsPrecision) {
  // Raw moments about the origin would lose ~12 digits at 1e6 offset.
  std::mt19937_64 rng(18);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  Eigen::Matrix3Xd source = rotkit_test::random_points(100, 1.0, rng);
  source.colwise() += Eigen::Vector3d(1e6, -2e6, 3e6);
  const Eigen::Matrix3Xd target = (truth * source).colwise() + Eigen::Vector3d(-5e6, 0, 1e6);
  EXPECT_LT(angle_between(est::kabsch(source, target).rotation, truth), 1e-9);
}

TEST(PointSetFit, CovarianceMatchesMonteCarlo) {
  // 4000 noisy fits of a fixed point set; the sample covariance of the right
  // tangent error log(R^T R_hat)... here e with R_hat = R_true exp(e) to first
  // order, compared with the reported covariance (which the fit estimates
  // from its own residuals).
  std::mt19937_64 rng(19);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  Eigen::Matrix3Xd source = rotkit_test::random_points(15, 1.0, rng);
  source.row(0) *= 3.0;  // anisotropic, so the covariance is not a multiple of I
  const double sigma = 0.01;
  const auto check = rotkit_test::monte_carlo_covariance(
      [](const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t) { return est::kabsch(s, t); }, source, truth, sigma,
      4000, rng);
  rotkit_test::expect_covariance_matches(check, 0.10);
  const Eigen::Matrix3d& sample = check.sample;
  // With the true inverse-variance weights the covariance is exact, not estimated.
  est::FitOptions iv;
  iv.weights.values.assign(15, 1.0 / (sigma * sigma));
  iv.weights.inverse_variances = true;
  const auto r = est::kabsch(source, rotkit_test::add_noise(truth * source, sigma, rng), iv);
  EXPECT_LT((r.covariance - sample).norm() / sample.norm(), 0.10);
}

}  // namespace
