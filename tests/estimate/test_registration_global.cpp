// Global registration (registration.h, method "global"): FPFH features and
// the coarse alignment from their matches (RANSAC and GNC-TLS), without an
// initial guess.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "registration/detail.h"  // the coarse stage on its own (estimate/src)
#include "rotkit/core/core.h"
#include "rotkit/core/error.h"
#include "rotkit/core/robust_loss.h"
#include "monte_carlo.h"
#include "test_util.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/estimate/registration.h"

namespace {

using rotkit_test::draw_xy0;
using rotkit_test::draw_xyz;


namespace est = rotkit::estimate;
using Features = Eigen::Matrix<double, 33, Eigen::Dynamic>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return rotkit::geodesic_distance(a, b); }

Eigen::Matrix3d rotation_about(Eigen::Vector3d axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

/// A height field z = f(x, y) with no symmetry, its points on a jittered
/// grid and its exact unit normals (-f_x, -f_y, 1) / norm.
est::PointCloud height_field(int side, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  est::PointCloud c;
  c.points.resize(3, side * side);
  c.normals.resize(3, side * side);
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const double x = (i + jitter(rng)) / side * 2.0 - 1.0, y = (j + jitter(rng)) / side * 2.0 - 1.0;
      const double z = 0.3 * std::sin(2.0 * x + 0.4) * std::cos(3.0 * y) + 0.2 * x * x - 0.15 * x * y + 0.1 * y * y * y;
      const double fx = 0.6 * std::cos(2.0 * x + 0.4) * std::cos(3.0 * y) + 0.4 * x - 0.15 * y;
      const double fy = -0.9 * std::sin(2.0 * x + 0.4) * std::sin(3.0 * y) - 0.15 * x + 0.3 * y * y;
      const int k = i * side + j;
      c.points.col(k) = Eigen::Vector3d(x, y, z);
      c.normals.col(k) = Eigen::Vector3d(-fx, -fy, 1.0).normalized();
    }
  return c;
}

est::PointCloud moved(const est::PointCloud& c, const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  est::PointCloud out;
  out.points = (r * c.points).colwise() + t;
  if (c.has_normals()) out.normals = r * c.normals;
  return out;
}

// ---- FPFH ----

TEST(Fpfh, InvariantUnderARigidMotion) {
  std::mt19937_64 rng(7);
  const est::PointCloud cloud = height_field(40, rng);
  const Features original = est::fpfh_features(cloud, 0.15, 1);
  // The descriptors are not all alike (else invariance would say nothing).
  const Eigen::VectorXd mean = original.rowwise().mean();
  EXPECT_GT((original.colwise() - mean).norm() / std::sqrt(static_cast<double>(original.cols())), 10.0);
  for (const auto& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0.3, -1, 2), Eigen::Vector3d(0, 0, 1)}) {
    const est::PointCloud other = moved(cloud, rotation_about(axis, 2.5), Eigen::Vector3d(10.0, -3.0, 0.5));
    const Features f = est::fpfh_features(other, 0.15, 2);
    ASSERT_EQ(f.cols(), original.cols());
    EXPECT_LT((f - original).cwiseAbs().maxCoeff(), 1e-9) << "axis " << axis.transpose();
  }
}

TEST(Fpfh, SubHistogramsSumTo200AndThreadsDoNotMatter) {
  std::mt19937_64 rng(8);
  const est::PointCloud cloud = height_field(30, rng);
  const Features one = est::fpfh_features(cloud, 0.2, 1);
  const Features four = est::fpfh_features(cloud, 0.2, 4);
  EXPECT_EQ((one - four).cwiseAbs().maxCoeff(), 0.0);
  // Own SPFH (100 per angle) + the weighted neighbours' (scaled to 100).
  for (Eigen::Index i = 0; i < one.cols(); ++i)
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(one.col(i).segment<11>(11 * a).sum(), 200.0, 1e-9) << i << " " << a;
  EXPECT_GE(one.minCoeff(), 0.0);
}

TEST(Fpfh, PlaneGivesTheCentreBinOfEveryAngle) {
  // On a plane with one normal n every pair has d . n = 0, so
  //   phi = u . d/|d| = 0,  alpha = v . n = (n x d) . n / |.| = 0,
  //   theta = atan2(w . n, n . n) = atan2(0, 1) = 0:
  // each angle falls in the middle of its 11 bins (bin 5: 11 (0 + 1) / 2 and
  // 11 (0 + pi) / (2 pi) are 5.5), in the SPFH and in every neighbour's, so
  // FPFH = 200 at bins 5, 16, 27 and 0 elsewhere. The plane is tilted and
  // moved, so the zeros are zeros to rounding only.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Matrix3d tilt = rotation_about(Eigen::Vector3d(1, 2, 3), 0.7);
  est::PointCloud plane;
  plane.points.resize(3, 600);
  plane.normals.resize(3, 600);
  for (int i = 0; i < 600; ++i) {
    plane.points.col(i) = tilt * draw_xy0(u, rng) + Eigen::Vector3d(1, 2, 3);
    plane.normals.col(i) = tilt.col(2);
  }
  const Features f = est::fpfh_features(plane, 0.25, 0);
  Eigen::Matrix<double, 33, 1> expected = Eigen::Matrix<double, 33, 1>::Zero();
  expected(5) = expected(16) = expected(27) = 200.0;
  for (Eigen::Index i = 0; i < f.cols(); ++i) ASSERT_LT((f.col(i) - expected).norm(), 1e-9) << "point " << i;
  // Flipping every normal gives the same (u = -n: the signs cancel).
  plane.normals = -plane.normals;
  EXPECT_LT((est::fpfh_features(plane, 0.25, 0) - f).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Fpfh, IsolatedPointsGetZeroAndBadInputIsRefused) {
  est::PointCloud c;
  c.points = Eigen::Matrix3Xd(3, 3);
  c.points << 0, 10, 20, 0, 0, 0, 0, 0, 0;
  c.normals = Eigen::Matrix3Xd::Zero(3, 3);
  c.normals.row(2).setOnes();
  EXPECT_EQ(est::fpfh_features(c, 1.0).cwiseAbs().maxCoeff(), 0.0);  // no neighbour within 1
  EXPECT_THROW(est::fpfh_features(c, 0.0), rotkit::InvalidInput);
  EXPECT_THROW(est::fpfh_features(c, std::nan("")), rotkit::InvalidInput);
  est::PointCloud no_normals;
  no_normals.points = c.points;
  EXPECT_THROW(est::fpfh_features(no_normals, 1.0), rotkit::InvalidInput);
  c.points(1, 1) = INFINITY;
  EXPECT_THROW(est::fpfh_features(c, 1.0), rotkit::InvalidInput);
  EXPECT_EQ(est::fpfh_features(est::PointCloud{}, 1.0).cols(), 0);
}

// ---- coarse alignment ----

/// A closed, lumpy, non-symmetric surface about the origin ("potato"):
/// directions uniform on the sphere, radius 1 + a few low harmonics.
Eigen::Matrix3Xd potato(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d d = draw_xyz(g, rng);
    d.normalize();
    // Every half-turn about an axis changes some term (0.3 x, 0.1 sin(2.5 y + 0.7), ...).
    const double r = 1.0 + 0.25 * std::sin(3.0 * d.x() + 1.0) * std::cos(2.0 * d.y() - 0.3) +
                     0.2 * d.z() * d.z() * d.x() + 0.15 * std::cos(4.0 * d.z() + 0.5 * d.y()) + 0.3 * d.x() +
                     0.15 * d.y() * d.z() + 0.1 * std::sin(2.5 * d.y() + 0.7);
    p.col(i) = r * d;
  }
  return p;
}

/// Replaces a `share` of the columns by points uniform in the bounding box.
void add_outliers(Eigen::Matrix3Xd& p, double share, std::mt19937_64& rng) {
  const Eigen::Vector3d lo = p.rowwise().minCoeff(), hi = p.rowwise().maxCoeff();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int count = static_cast<int>(share * p.cols());
  for (int k = 0; k < count; ++k) {
    const Eigen::Index i = static_cast<Eigen::Index>(u(rng) * p.cols()) % p.cols();
    p.col(i) = lo + (hi - lo).cwiseProduct(draw_xyz(u, rng));
  }
}

struct Pair {
  est::PointCloud source, target;
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
};

/// target = R source + t on independent samples of the surface (no point
/// correspondence), noise sigma 0.005 on a ~2.5-wide object, and outliers.
Pair make_pair(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, double outliers, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Pair p;
  p.rotation = r;
  p.translation = t;
  std::normal_distribution<double> noise(0.0, 0.005);
  p.source.points = potato(2000, rng);
  Eigen::Matrix3Xd target = potato(2000, rng);
  for (Eigen::Index i = 0; i < target.cols(); ++i) target.col(i) += draw_xyz(noise, rng);
  add_outliers(p.source.points, outliers, rng);
  add_outliers(target, outliers, rng);
  p.target.points = (r * target).colwise() + t;
  return p;
}

double translation_error(const est::registration::CoarseAlignment& c, const Pair& p) {
  return (c.translation - p.translation).norm();
}

class CoarseAlignment : public ::testing::TestWithParam<est::GlobalFit> {};

TEST_P(CoarseAlignment, RecoversLargeRotationsWithNoiseAndOutliers) {
  est::RegistrationOptions o;
  o.global_fit = GetParam();
  const struct {
    Eigen::Vector3d axis;
    double degrees;
  } cases[] = {{{1, 0, 0}, 180.0}, {{0, 0, 1}, 180.0}, {{0.2, 1, -0.5}, 135.0}, {{1, 1, 1}, 90.0}};
  int seed = 100;
  for (const auto& c : cases) {
    const Pair p = make_pair(rotation_about(c.axis, c.degrees * kDeg), Eigen::Vector3d(0.4, -0.3, 0.2), 0.25, seed++);
    const auto coarse = est::registration::global_coarse_alignment(p.source, p.target, o);
    ASSERT_TRUE(coarse.found) << c.degrees << " deg about " << c.axis.transpose() << ": "
                              << (coarse.warnings.empty() ? "" : coarse.warnings.front());
    // The coarse answer is as good as the voxel (~0.1) lets it be: a few degrees.
    EXPECT_LT(angle_between(coarse.rotation, p.rotation), 5.0 * kDeg) << c.degrees << " about " << c.axis.transpose();
    EXPECT_LT(translation_error(coarse, p), 0.1);
    EXPECT_GE(coarse.inliers, 10u);
    EXPECT_GE(coarse.matches, coarse.inliers);
    EXPECT_GT(coarse.voxel_size, 0.0);
  }
}

TEST_P(CoarseAlignment, PartialOverlapOfTwoViews) {
  // Two "views" of the surface: the source keeps x > -0.35, the target
  // x < 0.35 (before its motion): about half of each is seen by the other.
  std::mt19937_64 rng(900);
  const Eigen::Matrix3Xd a = potato(3000, rng), b = potato(3000, rng);
  auto keep = [](const Eigen::Matrix3Xd& p, bool positive) {
    std::vector<Eigen::Index> kept;
    for (Eigen::Index i = 0; i < p.cols(); ++i)
      if (positive ? p(0, i) > -0.35 : p(0, i) < 0.35) kept.push_back(i);
    Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(kept.size()));
    for (std::size_t k = 0; k < kept.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = p.col(kept[k]);
    return out;
  };
  const Eigen::Matrix3d r = rotation_about(Eigen::Vector3d(-0.4, 0.6, 1.0), 150.0 * kDeg);
  const Eigen::Vector3d t(0.5, 0.0, -0.25);
  est::PointCloud source, target;
  source.points = keep(a, true);
  target.points = (r * keep(b, false)).colwise() + t;
  est::RegistrationOptions o;
  o.global_fit = GetParam();
  const auto coarse = est::registration::global_coarse_alignment(source, target, o);
  ASSERT_TRUE(coarse.found) << (coarse.warnings.empty() ? "" : coarse.warnings.front());
  EXPECT_LT(angle_between(coarse.rotation, r), 5.0 * kDeg);
  EXPECT_LT((coarse.translation - t).norm(), 0.1);
}

TEST(CoarseAlignmentBudget, OneSampleIsAllRansacDraws) {
  const Pair p = make_pair(rotation_about(Eigen::Vector3d(1, 0, 1), 1.0), Eigen::Vector3d::Zero(), 0.25, 55);
  est::RegistrationOptions o;
  o.global_max_iterations = 1;
  const auto coarse = est::registration::global_coarse_alignment(p.source, p.target, o);
  // One draw of 3 matches at ~15% inliers is almost surely wrong or
  // rejected by the edge check: not found, or a budget warning.
  if (coarse.found) {
    bool budget = false;
    for (const auto& w : coarse.warnings) budget = budget || w.find("budget") != std::string::npos;
    EXPECT_TRUE(budget);
  } else {
    EXPECT_FALSE(coarse.warnings.empty());
  }
}

TEST(CoarseAlignmentVoxel, FarOutliersDoNotSetTheAutomaticVoxel) {
  Pair p = make_pair(rotation_about(Eigen::Vector3d(0, 1, 0), 2.0), Eigen::Vector3d(0.1, 0.2, 0.3), 0.1, 77);
  // Three points a kilometre away: the bounding box would be ~1000 times the
  // object, the voxel too coarse for any feature.
  p.target.points.conservativeResize(3, p.target.points.cols() + 3);
  p.target.points.rightCols(3) << 1000, -1000, 0, 1000, 0, -1000, 1000, 1000, 1000;
  const auto coarse = est::registration::global_coarse_alignment(p.source, p.target, est::RegistrationOptions{});
  EXPECT_LT(coarse.voxel_size, 0.15);  // ~2.6 / 40 for the object alone
  ASSERT_TRUE(coarse.found);
  EXPECT_LT(angle_between(coarse.rotation, p.rotation), 8.0 * kDeg);  // well inside ICP's basin
}

TEST_P(CoarseAlignment, RepeatableWithASeedWhateverTheThreads) {
  const Pair p = make_pair(rotation_about(Eigen::Vector3d(1, -2, 0.5), 2.0), Eigen::Vector3d(1, 2, 3), 0.2, 42);
  est::RegistrationOptions o;
  o.global_fit = GetParam();
  o.threads = 1;
  const auto a = est::registration::global_coarse_alignment(p.source, p.target, o);
  o.threads = 3;
  const auto b = est::registration::global_coarse_alignment(p.source, p.target, o);
  ASSERT_TRUE(a.found);
  EXPECT_EQ(a.rotation, b.rotation);
  EXPECT_EQ(a.translation, b.translation);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.matches, b.matches);
}

TEST_P(CoarseAlignment, PureNoiseIsNotFound) {
  // Uniform noise against noise, and a surface against noise: whatever the
  // best chance alignment, it is not significant.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  est::PointCloud a, b, shape;
  a.points.resize(3, 1500);
  b.points.resize(3, 1500);
  for (Eigen::Index i = 0; i < 1500; ++i) {
    a.points.col(i) = draw_xyz(u, rng);
    b.points.col(i) = draw_xyz(u, rng);
  }
  shape.points = potato(1500, rng);
  est::RegistrationOptions o;
  o.global_fit = GetParam();
  for (const auto* source : {&a, &shape}) {
    const auto coarse = est::registration::global_coarse_alignment(*source, b, o);
    EXPECT_FALSE(coarse.found) << coarse.inliers << " inliers of " << coarse.matches;
    EXPECT_FALSE(coarse.warnings.empty());
  }
  // Through the dispatcher: a clear DegenerateInput, not a wrong transform.
  o.method = est::RegistrationMethod::global;
  EXPECT_THROW(est::register_point_clouds(a, b, o), rotkit::DegenerateInput);
}

// ---- the real bunny scans ----

/// x y z of a bunny scan (its normals left out, as before: the test
/// estimates its own).
est::PointCloud read_ascii_pcd(const std::string& path) {
  est::PointCloud c;
  c.points = rotkit::data::read_point_cloud(path);
  return c;
}

std::string bunny_path(const char* name) { return std::string(ROTKIT_SHARED_DATA_DIR) + "/point-clouds/" + name; }

TEST_P(CoarseAlignment, RealBunnyScanTurnedHalfWayRoundIsFoundAgain) {
  // bun0 and bun4 are two real views ~45 degrees apart in the sensor's
  // frame; bun4 is also turned by a known 170 degrees and moved. The coarse
  // answer for the moved copy must equal the known motion composed with the
  // answer for the original (whatever the latter's own error), and both
  // must be found.
  if (!std::ifstream(bunny_path("bun0.pcd")) || !std::ifstream(bunny_path("bun4.pcd")))
    GTEST_SKIP() << bunny_path("bun0.pcd") << " or bun4.pcd is absent (shared data not checked out)";
  const est::PointCloud bun0 = read_ascii_pcd(bunny_path("bun0.pcd"));
  const est::PointCloud bun4 = read_ascii_pcd(bunny_path("bun4.pcd"));
  ASSERT_EQ(bun0.size(), 397);
  ASSERT_EQ(bun4.size(), 361);
  est::RegistrationOptions o;
  o.global_fit = GetParam();
  const auto plain = est::registration::global_coarse_alignment(bun0, bun4, o);
  ASSERT_TRUE(plain.found) << (plain.warnings.empty() ? "" : plain.warnings.front());
  const Eigen::Matrix3d turn = rotation_about(Eigen::Vector3d(0.3, 1.0, -0.2), 170.0 * kDeg);
  const Eigen::Vector3d shift(0.2, -0.1, 0.05);
  const auto turned = est::registration::global_coarse_alignment(bun0, moved(bun4, turn, shift), o);
  ASSERT_TRUE(turned.found) << (turned.warnings.empty() ? "" : turned.warnings.front());
  EXPECT_LT(angle_between(turned.rotation, turn * plain.rotation),
            8.0 * kDeg);  // two coarse answers, a few degrees each
}

INSTANTIATE_TEST_SUITE_P(Fits, CoarseAlignment, ::testing::Values(est::GlobalFit::ransac, est::GlobalFit::gnc_tls),
                         [](const auto& info) {
                           return std::string(info.param == est::GlobalFit::ransac ? "Ransac" : "GncTls");
                         });

TEST(CoarseAlignmentOptions, TinyOrFlatInputIsNotFoundWithAReason) {
  est::PointCloud two, same;
  two.points = Eigen::Matrix3Xd(3, 2);
  two.points << 0, 1, 0, 0, 0, 0;
  same.points = Eigen::Matrix3Xd::Ones(3, 50);  // every point the same
  for (const auto* c : {&two, &same}) {
    const auto coarse = est::registration::global_coarse_alignment(*c, *c, est::RegistrationOptions{});
    EXPECT_FALSE(coarse.found);
    ASSERT_FALSE(coarse.warnings.empty());
    est::RegistrationOptions o;
    o.method = est::RegistrationMethod::global;
    EXPECT_THROW(est::register_point_clouds(*c, *c, o), rotkit::DegenerateInput);
  }
}

TEST(CoarseAlignmentOptions, BadConfidenceIsRefused) {
  std::mt19937_64 rng(1);
  est::PointCloud a;
  a.points = potato(100, rng);
  est::RegistrationOptions o;
  o.global_confidence = 1.0;
  EXPECT_THROW(est::registration::global_coarse_alignment(a, a, o), rotkit::InvalidInput);
}

// ---- the whole method: coarse alignment, then point-to-plane ICP ----

namespace end_to_end {

TEST(RegisterGlobal, UnderOneDegreeAtLargeAnglesWherePointToPlaneFromIdentityFails) {
  // With outliers the ICP stage needs a robust loss as any ICP does (least
  // squares leaves ~1 degree of bias at 20% uniform outliers): Cauchy at 4 x
  // the noise.
  const struct {
    Eigen::Vector3d axis;
    double degrees;
    est::GlobalFit fit;
    double outliers;
  } cases[] = {{{0, 1, 0}, 180.0, est::GlobalFit::ransac, 0.0},
               {{1, -1, 0.3}, 120.0, est::GlobalFit::gnc_tls, 0.2},
               {{0.5, 0.2, 1}, 90.0, est::GlobalFit::ransac, 0.2},
               {{1, 0, 0}, 180.0, est::GlobalFit::gnc_tls, 0.2}};
  int seed = 300;
  // Under the sanitizers (tests/monte_carlo.h) the first two cases: each fit, with and without outliers.
  const int count = rotkit_test::kSanitized ? 2 : 4;
  for (int k = 0; k < count; ++k) {
    const auto& c = cases[k];
    const Pair p =
        make_pair(rotation_about(c.axis, c.degrees * kDeg), Eigen::Vector3d(0.3, 0.1, -0.2), c.outliers, seed++);
    est::RegistrationOptions o;
    o.method = est::RegistrationMethod::global;
    o.global_fit = c.fit;
    if (c.outliers > 0.0) o.loss = rotkit::parse_robust_loss("cauchy:0.02");
    const est::RegistrationResult r = est::register_point_clouds(p.source, p.target, o);
    const std::string label = std::to_string(c.degrees) + " deg, outliers " + std::to_string(c.outliers);
    EXPECT_STREQ(r.method, "global");
    EXPECT_TRUE(r.has_coarse);
    EXPECT_GT(r.coarse_voxel_size, 0.0);
    EXPECT_GE(r.feature_matches, r.coarse_inliers);
    EXPECT_TRUE(r.converged) << label;
    EXPECT_LT(angle_between(r.rotation, p.rotation), 1.0 * kDeg) << label;
    EXPECT_LT((r.translation - p.translation).norm(), 0.01) << label;
    // The same ICP from the identity instead of the coarse answer.
    o.method = est::RegistrationMethod::point_to_plane;
    const est::RegistrationResult local = est::register_point_clouds(p.source, p.target, o);
    EXPECT_GT(angle_between(local.rotation, p.rotation), 10.0 * kDeg) << label;
  }
}

TEST(RegisterGlobal, RealBunnyScansAgreeWithPointToPlaneFromIdentity) {
  if (!std::ifstream(bunny_path("bun0.pcd")) || !std::ifstream(bunny_path("bun4.pcd")))
    GTEST_SKIP() << bunny_path("bun0.pcd") << " or bun4.pcd is absent (shared data not checked out)";
  const est::PointCloud bun0 = read_ascii_pcd(bunny_path("bun0.pcd"));
  const est::PointCloud bun4 = read_ascii_pcd(bunny_path("bun4.pcd"));
  est::RegistrationOptions o;
  o.method = est::RegistrationMethod::point_to_plane;
  const est::RegistrationResult local = est::register_point_clouds(bun0, bun4, o);
  for (const est::GlobalFit fit : {est::GlobalFit::ransac, est::GlobalFit::gnc_tls}) {
    o.method = est::RegistrationMethod::global;
    o.global_fit = fit;
    const est::RegistrationResult global = est::register_point_clouds(bun0, bun4, o);
    // The scans are ~32 degrees apart, and their ICP cost is flat at the
    // degree level (400 points, partial overlap): point-to-plane on the full
    // clouds started from the global answer stays there, 1.08 degrees from
    // where it converges from the identity. So ~1 degree is all the
    // agreement two right answers can have here.
    EXPECT_LT(angle_between(global.rotation, local.rotation), 1.5 * kDeg);
    EXPECT_GT(angle_between(global.rotation, Eigen::Matrix3d::Identity()), 25.0 * kDeg);
    EXPECT_LT((global.translation - local.translation).norm(), 2e-3);  // 2 mm on a 15 cm bunny
  }
}

}  // namespace end_to_end

}  // namespace
