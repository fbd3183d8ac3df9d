// The local ICP engine of registration.h: recovery of known transforms by
// point-to-point, point-to-plane and generalized ICP (noise, outliers with a
// robust loss, partial overlap with trimming, rotation only, coarse to fine),
// the degeneracy report on a plane, a cylinder and a sphere, the covariance
// against Monte Carlo, independence of the thread count, bad options, the
// building blocks (voxel grid against brute force, normals against the
// analytic ones) and the real bunny scans.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "rotkit/core/core.h"
#include "test_util.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/estimate/registration.h"
#include "monte_carlo.h"

namespace est = rotkit::estimate;

namespace {

using rotkit_test::draw_xy0;
using rotkit_test::draw_xyz;


constexpr double kDegree = 3.14159265358979323846 / 180.0;

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return rotkit::geodesic_distance(a, b); }

Eigen::Vector3d uniform_direction(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v = draw_xyz(normal, rng);
  return v.normalized();
}

// ---- synthetic surfaces: n random samples each (independent draws give
// different samplings of one surface, as two scans do) ----

/// A closed, irregular "bunny-like" blob of radius ~1: r(u) = 1 + bumps(u).
Eigen::Matrix3Xd blob(int n, std::mt19937_64& rng) {
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d u = uniform_direction(rng);
    const double r = 1.0 + 0.25 * std::sin(3.0 * u.x() + 0.4) * std::cos(2.0 * u.y()) + 0.15 * std::sin(4.0 * u.z() + 1.0) +
                     0.1 * u.x() * u.y();
    p.col(i) = Eigen::Vector3d(1.3 * r * u.x(), r * u.y(), 0.8 * r * u.z());
  }
  return p;
}

/// An open bumpy height field over [-1, 1]^2.
Eigen::Matrix3Xd bumpy_surface(int n, std::mt19937_64& rng, double x_min = -1.0, double x_max = 1.0) {
  std::uniform_real_distribution<double> ux(x_min, x_max), uy(-1.0, 1.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    const double x = ux(rng), y = uy(rng);
    p.col(i) = Eigen::Vector3d(x, y, 0.25 * std::sin(3.0 * x + 0.5) * std::cos(2.5 * y) + 0.1 * x * y);
  }
  return p;
}

/// The surface of the box [-a, a] x [-b, b] x [-c, c], area-uniform.
Eigen::Matrix3Xd box(int n, std::mt19937_64& rng, double a = 1.0, double b = 0.7, double c = 0.4) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), pick(0.0, 1.0);
  const double areas[3] = {b * c, a * c, a * b};  // faces normal to x, y, z
  const double total = areas[0] + areas[1] + areas[2];
  const Eigen::Vector3d half(a, b, c);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    const double r = pick(rng) * total;
    const int axis = r < areas[0] ? 0 : (r < areas[0] + areas[1] ? 1 : 2);
    Eigen::Vector3d q(u(rng) * a, u(rng) * b, u(rng) * c);
    q(axis) = (pick(rng) < 0.5 ? -1.0 : 1.0) * half(axis);
    p.col(i) = q;
  }
  return p;
}

Eigen::Matrix3Xd plane(int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = draw_xy0(u, rng);
  return p;
}

/// Cylinder of radius 0.5 about the z axis through (0.3, -0.2, 0), z in [-1, 1].
Eigen::Matrix3Xd cylinder(int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * 3.14159265358979323846), z(-1.0, 1.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    const double a = angle(rng);
    p.col(i) = Eigen::Vector3d(0.3 + 0.5 * std::cos(a), -0.2 + 0.5 * std::sin(a), z(rng));
  }
  return p;
}

const Eigen::Vector3d kSphereCenter(0.2, 0.1, -0.3);
Eigen::Matrix3Xd sphere(int n, std::mt19937_64& rng) {
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = kSphereCenter + 0.8 * uniform_direction(rng);
  return p;
}

Eigen::Matrix3Xd add_noise(Eigen::Matrix3Xd p, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, sigma);
  if (sigma > 0.0)
    for (Eigen::Index i = 0; i < p.cols(); ++i) p.col(i) += draw_xyz(normal, rng);
  return p;
}

rotkit::PointCloud cloud(const Eigen::Matrix3Xd& points) {
  rotkit::PointCloud c;
  c.points = points;
  return c;
}

/// A registration problem with a known answer: target ~ R source + t.
struct Pair {
  rotkit::PointCloud source, target;
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
};

/// target = samples a + noise; source = T^-1 (samples b) + noise.
Pair make_pair(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, const Eigen::Matrix3d& r, const Eigen::Vector3d& t,
               double noise, std::mt19937_64& rng) {
  Pair p;
  p.rotation = r;
  p.translation = t;
  p.target = cloud(add_noise(a, noise, rng));
  p.source = cloud(add_noise(r.transpose() * (b.colwise() - t), noise, rng));
  return p;
}

Eigen::Matrix3d rotation_of(double degrees, const Eigen::Vector3d& axis) {
  return rotkit::so3::exp(Eigen::Vector3d(axis.normalized() * degrees * kDegree));
}

/// Point-to-point ICP has no notion of the surface between the samples: on
/// two independent samplings it converges slowly and to within ~ the spacing
/// (a known limit of Besl & McKay's method). It is tested on one sampling
/// seen twice with independent noise (the benchmark's "shared cloud moved by
/// a known transform"), the surface methods on two independent samplings.
template <class Generator>
std::pair<Eigen::Matrix3Xd, Eigen::Matrix3Xd> samplings(est::RegistrationMethod method, Generator&& generate) {
  Eigen::Matrix3Xd a = generate();
  if (method == est::RegistrationMethod::point_to_point) return {a, a};
  return {a, generate()};
}

const std::vector<est::RegistrationMethod> kLocalMethods = {est::RegistrationMethod::point_to_point,
                                                            est::RegistrationMethod::point_to_plane,
                                                            est::RegistrationMethod::generalized};

/// By brute force: the points of `moved` whose nearest point of `target` is
/// closer than `gate`, their count and the sum of their squared distances
/// (the inlier set and RMSE Open3D reports).
struct BruteInliers {
  double squares = 0.0;
  std::size_t count = 0;
};
BruteInliers brute_force_inliers(const Eigen::Matrix3Xd& target, const Eigen::Matrix3Xd& moved, double gate) {
  BruteInliers b;
  for (Eigen::Index i = 0; i < moved.cols(); ++i) {
    const double d2 = rotkit_test::nearest_squared_distance(target, moved.col(i));
    if (d2 < gate * gate) {
      b.squares += d2;
      ++b.count;
    }
  }
  return b;
}

void expect_proper_result(const est::RegistrationResult& r) {
  EXPECT_NEAR(r.rotation.determinant(), 1.0, 1e-12);
  EXPECT_LT((r.rotation.transpose() * r.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_GE(r.quaternion.w(), 0.0);
  EXPECT_LT((r.quaternion.toRotationMatrix() - r.rotation).norm(), 1e-12);
}

// ---- building blocks ----

TEST(VoxelDownsample, CentroidsMatchBruteForceInKeyOrder) {
  std::mt19937_64 rng(1);
  rotkit::PointCloud c = cloud(add_noise(blob(3000, rng), 0.0, rng));
  c.points.colwise() += Eigen::Vector3d(1e4, -2e4, 5.0);  // far from the origin
  c.normals = c.points;
  c.normals.colwise() -= Eigen::Vector3d(1e4, -2e4, 5.0);
  c.normals.colwise().normalize();
  const double voxel = 0.2;
  const rotkit::PointCloud d = est::voxel_downsample(c, voxel);
  // Brute force: std::map over the same cell keys (counted from the lower corner).
  const Eigen::Vector3d lower = c.points.rowwise().minCoeff();
  std::map<std::tuple<long, long, long>, std::pair<Eigen::Vector3d, int>> cells;
  std::map<std::tuple<long, long, long>, Eigen::Vector3d> normals;
  for (Eigen::Index i = 0; i < c.points.cols(); ++i) {
    const Eigen::Vector3d o = (c.points.col(i) - lower) / voxel;
    const auto key = std::make_tuple(static_cast<long>(std::floor(o.x())), static_cast<long>(std::floor(o.y())),
                                     static_cast<long>(std::floor(o.z())));
    auto& cell = cells[key];
    if (cell.second == 0) cell.first.setZero();
    cell.first += c.points.col(i);
    ++cell.second;
    auto it = normals.find(key);
    if (it == normals.end()) normals[key] = c.normals.col(i);
    else it->second += c.normals.col(i);
  }
  ASSERT_EQ(d.points.cols(), static_cast<Eigen::Index>(cells.size()));
  ASSERT_TRUE(d.has_normals());
  Eigen::Index k = 0;
  for (const auto& [key, cell] : cells) {  // std::map: lexicographic key order
    EXPECT_LT((d.points.col(k) - cell.first / cell.second).norm(), 1e-9) << k;
    EXPECT_LT((d.normals.col(k) - normals[key].normalized()).norm(), 1e-12) << k;
    ++k;
  }
  // The output does not depend on the input's order.
  std::vector<Eigen::Index> order(static_cast<std::size_t>(c.points.cols()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<Eigen::Index>(i);
  std::shuffle(order.begin(), order.end(), rng);
  rotkit::PointCloud shuffled;
  shuffled.points.resize(3, c.points.cols());
  shuffled.normals.resize(3, c.points.cols());
  for (std::size_t i = 0; i < order.size(); ++i) {
    shuffled.points.col(static_cast<Eigen::Index>(i)) = c.points.col(order[i]);
    shuffled.normals.col(static_cast<Eigen::Index>(i)) = c.normals.col(order[i]);
  }
  const rotkit::PointCloud e = est::voxel_downsample(shuffled, voxel);
  ASSERT_EQ(e.points.cols(), d.points.cols());
  EXPECT_LT((e.points - d.points).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(VoxelDownsample, BadInputAndEdgeCases) {
  rotkit::PointCloud c = cloud(Eigen::Matrix3Xd::Zero(3, 4));
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()})
    EXPECT_THROW(est::voxel_downsample(c, bad), rotkit::InvalidInput) << bad;
  EXPECT_EQ(est::voxel_downsample(c, 1.0).points.cols(), 1);  // one voxel
  EXPECT_EQ(est::voxel_downsample(rotkit::PointCloud{}, 1.0).points.cols(), 0);
  c.points(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(est::voxel_downsample(c, 1.0), rotkit::InvalidInput);
  // A voxel far smaller than the extent's precision is refused, not a wrap-around.
  rotkit::PointCloud wide = cloud(Eigen::Matrix3Xd::Zero(3, 2));
  wide.points(0, 1) = 1e300;
  EXPECT_THROW(est::voxel_downsample(wide, 1e-300), rotkit::InvalidInput);
}

TEST(EstimateNormals, SphereNormalsAreRadialAndFaceTheViewpoint) {
  std::mt19937_64 rng(2);
  const Eigen::Matrix3Xd p = sphere(3000, rng);
  // Viewpoint at the centre: every normal points inwards.
  const Eigen::Matrix3Xd n = est::estimate_normals(p, 15, kSphereCenter, 2);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    const Eigen::Vector3d inward = (kSphereCenter - p.col(i)).normalized();
    EXPECT_NEAR(n.col(i).norm(), 1.0, 1e-12);
    worst = std::max(worst, std::acos(std::min(1.0, n.col(i).dot(inward))));
  }
  EXPECT_LT(worst, 5.0 * kDegree);
  // A plane: exact normals, oriented to a viewpoint below it.
  const Eigen::Matrix3Xd q = plane(500, rng);
  const Eigen::Matrix3Xd m = est::estimate_normals(q, 10, Eigen::Vector3d(0, 0, -5), 1);
  for (Eigen::Index i = 0; i < q.cols(); ++i) EXPECT_NEAR(m(2, i), -1.0, 1e-12);
  // Independent of the thread count.
  EXPECT_EQ(est::estimate_normals(p, 15, kSphereCenter, 1), est::estimate_normals(p, 15, kSphereCenter, 3));
  EXPECT_THROW(est::estimate_normals(p, 2), rotkit::InvalidInput);
  EXPECT_THROW(est::estimate_normals(Eigen::Matrix3Xd::Zero(3, 2), 5), rotkit::InvalidInput);
}

TEST(EstimateNormals, AMaxRadiusKeepsNeighbourhoodsOffTheOtherFaceOfAnEdge) {
  // An L of two unit-spaced grids: the floor z = 0 (x < 0) and the wall
  // x = 0 (z > 0). Thirty nearest neighbours of a floor point two cells from
  // the edge reach up the wall and tilt its normal; within 1.5 cells only
  // the floor counts (the hybrid search of Open3D's KDTreeSearchParamHybrid).
  std::vector<Eigen::Vector3d> columns;
  for (int y = -10; y <= 10; ++y) {
    for (int x = -10; x <= -1; ++x) columns.emplace_back(x, y, 0.0);
    for (int z = 1; z <= 10; ++z) columns.emplace_back(0.0, y, z);
  }
  Eigen::Matrix3Xd l(3, static_cast<Eigen::Index>(columns.size()));
  for (std::size_t i = 0; i < columns.size(); ++i) l.col(static_cast<Eigen::Index>(i)) = columns[i];
  const Eigen::Vector3d viewpoint(5, 0, 5);  // inside the L: floor normals +z
  const Eigen::Index probe = 8;              // (-2, -10, 0)... a floor point two cells from the edge
  ASSERT_EQ(l.col(probe), Eigen::Vector3d(-2, -10, 0));
  const Eigen::Matrix3Xd nearest = est::estimate_normals(l, 30, viewpoint, 1);
  const Eigen::Matrix3Xd within = est::estimate_normals(l, 30, viewpoint, 1, 1.5);
  EXPECT_LT(nearest(2, probe), 0.99) << nearest.col(probe).transpose();  // tilted by the wall
  EXPECT_NEAR(within(2, probe), 1.0, 1e-12) << within.col(probe).transpose();
  for (Eigen::Index i = 0; i < l.cols(); ++i) {
    // Within 1.5 cells every neighbourhood lies on one face, but the edge's own (x = -1, or z = 1 beside x = 0).
    if (l(0, i) <= -2.0) {
      EXPECT_NEAR(within(2, i), 1.0, 1e-12) << i;
    }
    if (l(2, i) >= 2.0) {
      EXPECT_NEAR(within(0, i), 1.0, 1e-12) << i;
    }
  }
  // A radius past every distance is the k nearest alone; one below the spacing leaves no neighbourhood.
  EXPECT_EQ(est::estimate_normals(l, 30, viewpoint, 1, 1e9), nearest);
  EXPECT_EQ(est::estimate_normals(l, 30, viewpoint, 1, 0.5), Eigen::Matrix3Xd::Zero(3, l.cols()));
  EXPECT_THROW(est::estimate_normals(l, 30, viewpoint, 1, -1.0), rotkit::InvalidInput);
  EXPECT_THROW(est::estimate_normals(l, 30, viewpoint, 1, std::nan("")), rotkit::InvalidInput);
}

// ---- recovery of known transforms ----

TEST(Icp, EveryMethodRecoversKnownTransformsWithNoise) {
  std::mt19937_64 rng(3);
  // Under the sanitizers (tests/monte_carlo.h) the first angle only: the same code, a third of the time.
  const std::vector<double> angles = rotkit_test::kSanitized ? std::vector<double>{5.0} : std::vector<double>{5.0, 15.0, 30.0};
  for (double degrees : angles) {
    const Eigen::Matrix3d r = rotation_of(degrees, uniform_direction(rng));
    const Eigen::Vector3d t = 0.1 * uniform_direction(rng);
    for (est::RegistrationMethod method : kLocalMethods) {
      const auto [a, b] = samplings(method, [&] { return blob(3000, rng); });
      const Pair pair = make_pair(a, b, r, t, 0.003, rng);
      est::RegistrationOptions o;
      o.method = method;
      o.voxel_sizes = {0.1, 0.03};  // automatic gate: 3 voxels
      o.max_iterations = 60;
      const est::RegistrationResult res = est::register_point_clouds(pair.source, pair.target, o);
      const std::string what = std::string(est::to_string(method)) + " at " + std::to_string(degrees) + " deg";
      expect_proper_result(res);
      EXPECT_LT(angle_between(res.rotation, r), 0.25 * kDegree) << what;
      EXPECT_LT((res.translation - t).norm(), 0.005) << what;
      EXPECT_GT(res.fitness, 0.95) << what;
      EXPECT_TRUE(res.converged) << what;
      EXPECT_FALSE(res.degeneracy.degenerate) << what;
      EXPECT_TRUE(res.has_covariance) << what;
      EXPECT_STREQ(res.method, est::to_string(method));
      EXPECT_DOUBLE_EQ(res.max_correspondence_distance, 0.09);
      // Open3D's inlier RMSE, recomputed by brute force at the answer on the
      // finest level's clouds.
      const rotkit::PointCloud source_level = est::voxel_downsample(pair.source, 0.03);
      const rotkit::PointCloud target_level = est::voxel_downsample(pair.target, 0.03);
      const Eigen::Matrix3Xd moved = (res.rotation * source_level.points).colwise() + res.translation;
      const BruteInliers in = brute_force_inliers(target_level.points, moved, 0.09);
      EXPECT_NEAR(res.inlier_rmse, std::sqrt(in.squares / static_cast<double>(in.count)), 1e-12) << what;
      EXPECT_EQ(res.correspondences, in.count) << what;
      EXPECT_DOUBLE_EQ(res.fitness, static_cast<double>(in.count) / static_cast<double>(moved.cols())) << what;
    }
  }
}

// The search keeps a point's previous match without a tree search when it
// moved less than its margin to the second-nearest target point allows
// (icp.cpp, search()): the answer's pairs must still be the exact nearest
// neighbours. Hard case: a gridded height field whose source copy sits half
// a cell off (every source point nearly equidistant to two target points)
// and rotated 3 degrees, so that the late iterations' small steps test the
// margin on almost every point; every correspondence distance at the answer
// is checked against a brute-force scan (fitness and inlier RMSE are their
// count and RMS), for every method.
TEST(Icp, ReusedMatchesAreTheExactNearestNeighbours) {
  const int side = 45;
  const double h = 0.04;
  Eigen::Matrix3Xd grid(3, side * side), shifted(3, side * side);
  auto height = [](double x, double y) { return 0.15 * std::sin(2.5 * x) * std::cos(1.8 * y) + 0.05 * x * y; };
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const double x = -0.9 + h * i, y = -0.9 + h * j;
      grid.col(side * i + j) = Eigen::Vector3d(x, y, height(x, y));
      const double xs = x + 0.5 * h + 1e-7, ys = y + 1e-9;
      shifted.col(side * i + j) = Eigen::Vector3d(xs, ys, height(xs, ys));
    }
  const Eigen::Matrix3d r = rotation_of(3.0, Eigen::Vector3d(0.3, -0.5, 1.0));
  const Eigen::Vector3d t(0.02, -0.01, 0.015);
  const rotkit::PointCloud target = cloud(grid);
  const rotkit::PointCloud source = cloud(r.transpose() * (shifted.colwise() - t));
  for (est::RegistrationMethod method : kLocalMethods) {
    est::RegistrationOptions o;
    o.method = method;
    o.max_correspondence_distance = 0.1;
    o.max_iterations = 60;
    const est::RegistrationResult res = est::register_point_clouds(source, target, o);
    const std::string what = est::to_string(method);
    expect_proper_result(res);
    EXPECT_GT(res.iterations, 3) << what;  // small late steps: the reuse is exercised
    const Eigen::Matrix3Xd moved = (res.rotation * source.points).colwise() + res.translation;
    const BruteInliers in = brute_force_inliers(target.points, moved, 0.1);
    ASSERT_GT(in.count, 0u) << what;
    EXPECT_EQ(res.correspondences, in.count) << what;
    EXPECT_NEAR(res.inlier_rmse, std::sqrt(in.squares / static_cast<double>(in.count)), 1e-12) << what;
  }
}

// The second start (icp.cpp, kSecondStartStride) at 90 degrees on the blob,
// from the identity. Of 16 seeded axes, point-to-plane's first run alone
// recovers 6; axes 4 and 12 are two it does not (it ends 132 and 84 degrees
// off), and the second start recovers them. Axis 1 (point-to-plane) and
// axis 3 (generalized) are recovered by the first run: the criterion keeps
// those answers.
TEST(Icp, SecondStartRecoversNinetyDegreeRotationsTheFirstMisses) {
  std::mt19937_64 rng(90);
  struct Case {
    int axis;
    est::RegistrationMethod method;
  };
  const std::vector<Case> cases = {{1, est::RegistrationMethod::point_to_plane},
                                   {3, est::RegistrationMethod::generalized},
                                   {4, est::RegistrationMethod::point_to_plane},
                                   {12, est::RegistrationMethod::point_to_plane}};
  std::size_t next = 0;
  for (int k = 0; k <= 12; ++k) {
    const Eigen::Matrix3d r = rotation_of(90.0, uniform_direction(rng));
    const Eigen::Vector3d t(0.1, -0.06, 0.04);
    // Drawn in sequence, not as two arguments of one call (whose order of
    // evaluation differs between compilers: clang's clouds were other ones,
    // not the hard cases named above): GCC's order, the second argument first.
    const Eigen::Matrix3Xd b = blob(1500, rng);
    const Eigen::Matrix3Xd a = blob(1500, rng);
    const Pair pair = make_pair(a, b, r, t, 0.005, rng);
    for (; next < cases.size() && cases[next].axis == k; ++next) {
      est::RegistrationOptions o;
      o.method = cases[next].method;
      o.max_correspondence_distance = 0.2;
      const est::RegistrationResult res = est::register_point_clouds(pair.source, pair.target, o);
      const std::string what = std::string(est::to_string(o.method)) + ", axis " + std::to_string(k);
      expect_proper_result(res);
      EXPECT_LT(angle_between(res.rotation, r), 1.0 * kDegree) << what;
      EXPECT_LT((res.translation - t).norm(), 0.01) << what;
      EXPECT_GT(res.fitness, 0.95) << what;
    }
  }
  EXPECT_EQ(next, cases.size());
}

TEST(Icp, OpenSurfaceAndBoxWithoutVoxelsGivenGate) {
  std::mt19937_64 rng(4);
  const Eigen::Matrix3d r = rotation_of(12.0, Eigen::Vector3d(1, -2, 0.5));
  const Eigen::Vector3d t(0.05, -0.08, 0.03);
  for (int shape = 0; shape < 2; ++shape) {
    for (est::RegistrationMethod method : kLocalMethods) {
      const auto [a, b] =
          samplings(method, [&] { return shape == 0 ? bumpy_surface(3000, rng) : box(3000, rng); });
      const Pair pair = make_pair(a, b, r, t, 0.002, rng);
      est::RegistrationOptions o;
      o.method = method;
      o.max_correspondence_distance = 0.4;
      o.max_iterations = 100;
      const est::RegistrationResult res = est::register_point_clouds(pair.source, pair.target, o);
      const std::string what = std::string(est::to_string(method)) + (shape == 0 ? " bumpy" : " box");
      EXPECT_LT(angle_between(res.rotation, r), 0.25 * kDegree) << what;
      EXPECT_LT((res.translation - t).norm(), 0.005) << what;
      EXPECT_FALSE(res.degeneracy.degenerate) << what;
    }
  }
}

TEST(Icp, NoiseFreeIdenticalSamplesAreExact) {
  std::mt19937_64 rng(5);
  const Eigen::Matrix3Xd a = blob(2000, rng);
  const Eigen::Matrix3d r = rotation_of(8.0, Eigen::Vector3d(0.3, 1, 0.2));
  const Eigen::Vector3d t(0.02, 0.01, -0.03);
  const Pair pair = make_pair(a, a, r, t, 0.0, rng);
  for (est::RegistrationMethod method : kLocalMethods) {
    est::RegistrationOptions o;
    o.method = method;
    o.max_correspondence_distance = 0.3;
    o.max_iterations = 100;
    const est::RegistrationResult res = est::register_point_clouds(pair.source, pair.target, o);
    EXPECT_LT(angle_between(res.rotation, r), 1e-7) << est::to_string(method);
    EXPECT_LT((res.translation - t).norm(), 1e-7) << est::to_string(method);
    EXPECT_NEAR(res.fitness, 1.0, 1e-12);
    EXPECT_LT(res.inlier_rmse, 1e-7);
  }
}

TEST(Icp, OutliersWithARobustLoss) {
  std::mt19937_64 rng(6);
  const Eigen::Matrix3d r = rotation_of(10.0, Eigen::Vector3d(-1, 0.5, 1));
  const Eigen::Vector3d t(0.04, 0.02, -0.05);
  for (est::RegistrationMethod method : kLocalMethods) {
    const auto [a, b] = samplings(method, [&] { return blob(3000, rng); });
    Pair pair = make_pair(a, b, r, t, 0.003, rng);
    // A third of the source moved 0.2 along x (in the target frame): a
    // ghost copy of the surface, structured outliers within the gate that
    // all pull the same way (least squares moves ~ 1/3 of the way to them).
    const Eigen::Vector3d ghost = r.transpose() * Eigen::Vector3d(0.2, 0.0, 0.0);
    for (Eigen::Index i = 0; i < pair.source.points.cols(); i += 3) pair.source.points.col(i) += ghost;
    est::RegistrationOptions o;
    o.method = method;
    o.max_correspondence_distance = 0.25;
    o.max_iterations = 80;
    const est::RegistrationResult plain = est::register_point_clouds(pair.source, pair.target, o);
    o.loss = rotkit::parse_robust_loss("cauchy:0.01");
    const est::RegistrationResult robust = est::register_point_clouds(pair.source, pair.target, o);
    const double robust_error = angle_between(robust.rotation, r);
    EXPECT_LT(robust_error, 0.3 * kDegree) << est::to_string(method);
    EXPECT_LT((robust.translation - t).norm(), 0.005) << est::to_string(method);
    if (method != est::RegistrationMethod::generalized) {
      EXPECT_GT((plain.translation - t).norm(), 0.01) << est::to_string(method);  // what the loss fixes
    } else {
      // Without a loss, generalized ICP's last iterations run on the inlier
      // pairs (the ghost makes a tail; icp.cpp, kGicpRawIterations):
      // measured 0.32 deg and 0.0036 (the translation error was above 0.01
      // when they were skipped with a tail, as the other methods' still is),
      // the loss's answer still the closer in rotation (0.12 deg).
      EXPECT_NE(plain.refinement.find("over the inlier pairs"), std::string::npos) << plain.refinement;
      EXPECT_LT((plain.translation - t).norm(), 0.005);
      EXPECT_GT(angle_between(plain.rotation, r), robust_error);
    }
  }
}

// Point-to-plane without a loss on a surface with 15% uniform outliers in
// its bounding box (both clouds): the robust refinement (icp.cpp,
// kRefineScale) lands where registering the clouds without their outliers
// does (the oracle that knows them): measured 0.02 and 0.09 deg apart on two draws;
// least squares alone (the refinement disabled) 0.72 deg and 0.0056 (the
// outliers within the gate pull by their sum).
/// Two samplings of bumpy_surface(3000) registered 20 degrees about
/// (1, -2, 1.5) and (0.05, -0.03, 0.02) apart, noise 0.01: the clean clouds
/// of the outlier tests. The surfaces are drawn in sequence (call arguments
/// are evaluated in an unspecified order: clang's clouds would be other cases
/// than GCC's).
Pair bumpy_pair_twenty_degrees_apart(std::mt19937_64& rng) {
  const Eigen::Matrix3d r = rotation_of(20.0, Eigen::Vector3d(1, -2, 1.5));
  const Eigen::Vector3d t(0.05, -0.03, 0.02);
  const Eigen::Matrix3Xd first = bumpy_surface(3000, rng);
  const Eigen::Matrix3Xd second = bumpy_surface(3000, rng);
  return make_pair(first, second, r, t, 0.01, rng);
}

TEST(Icp, PointToPlaneWithUniformOutliersLandsWhereTheCleanCloudsDo) {
  std::mt19937_64 rng(17);
  const Pair clean = bumpy_pair_twenty_degrees_apart(rng);
  const Eigen::Matrix3d r = clean.rotation;
  auto with_outliers = [&](const Eigen::Matrix3Xd& points) {
    const Eigen::Vector3d lo = points.rowwise().minCoeff(), hi = points.rowwise().maxCoeff();
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Eigen::Matrix3Xd out(3, points.cols() + 450);
    out.leftCols(points.cols()) = points;
    for (Eigen::Index i = points.cols(); i < out.cols(); ++i)
      out.col(i) = lo + draw_xyz(u, rng).cwiseProduct(hi - lo);
    return out;
  };
  Pair noisy = clean;
  noisy.source.points = with_outliers(clean.source.points);
  noisy.target.points = with_outliers(clean.target.points);
  est::RegistrationOptions o;
  o.method = est::RegistrationMethod::point_to_plane;
  o.max_correspondence_distance = 0.2;
  const est::RegistrationResult oracle = est::register_point_clouds(clean.source, clean.target, o);
  const est::RegistrationResult answer = est::register_point_clouds(noisy.source, noisy.target, o);
  ASSERT_LT(angle_between(oracle.rotation, r), 0.5 * kDegree);
  // The refinement stops after kRefineIterations (5): 0.02 and 0.09 deg from
  // the oracle on the two draws measured (the surfaces drawn in either
  // order), against least squares' 0.72.
  EXPECT_LT(angle_between(answer.rotation, oracle.rotation), 0.15 * kDegree);
  EXPECT_LT((answer.translation - oracle.translation).norm(), 0.002);
  EXPECT_TRUE(answer.converged);
  // The result says which answer it is: the refinement's, on the outliers;
  // least squares' on the clean clouds (no tail).
  EXPECT_NE(answer.refinement.find("tukey biweight"), std::string::npos) << answer.refinement;
  EXPECT_EQ(oracle.refinement, "");
}

TEST(Icp, PartialOverlapWithTrimming) {
  std::mt19937_64 rng(7);
  const Eigen::Matrix3d r = rotation_of(10.0, Eigen::Vector3d(0.2, 1, -0.4));
  const Eigen::Vector3d t(0.06, -0.03, 0.02);
  // Two scans of the bumpy surface: the target sees x > -0.4, the source
  // x < 0.4; 57% of each lies in the common strip.
  auto keep = [](const Eigen::Matrix3Xd& p, bool target) {
    Eigen::Matrix3Xd out(3, p.cols());
    Eigen::Index m = 0;
    for (Eigen::Index i = 0; i < p.cols(); ++i)
      if (target ? p(0, i) > -0.4 : p(0, i) < 0.4) out.col(m++) = p.col(i);
    out.conservativeResize(3, m);
    return out;
  };
  for (est::RegistrationMethod method : kLocalMethods) {
    const auto [a, b] = samplings(method, [&] { return bumpy_surface(4000, rng); });
    const Pair pair = make_pair(keep(a, true), keep(b, false), r, t, 0.002, rng);
    est::RegistrationOptions o;
    o.method = method;
    o.max_correspondence_distance = 0.5;  // a generous gate lets the far parts pull
    o.max_iterations = 100;
    const est::RegistrationResult untrimmed = est::register_point_clouds(pair.source, pair.target, o);
    o.overlap = 0.5;
    const est::RegistrationResult trimmed = est::register_point_clouds(pair.source, pair.target, o);
    const double trimmed_error = angle_between(trimmed.rotation, r);
    EXPECT_LT(trimmed_error, 0.25 * kDegree) << est::to_string(method);
    EXPECT_LT((trimmed.translation - t).norm(), 0.005) << est::to_string(method);
    EXPECT_LT(trimmed_error, angle_between(untrimmed.rotation, r)) << est::to_string(method);
  }
}

TEST(Icp, RotationOnlyKeepsTheTranslation) {
  std::mt19937_64 rng(8);
  const Eigen::Matrix3d r = rotation_of(20.0, Eigen::Vector3d(1, 1, 0));
  const Eigen::Vector3d t(0.3, -0.2, 0.1);  // known, given as the initial translation
  for (est::RegistrationMethod method : kLocalMethods) {
    const auto [a, b] = samplings(method, [&] { return blob(3000, rng); });
    const Pair pair = make_pair(a, b, r, t, 0.003, rng);
    est::RegistrationOptions o;
    o.method = method;
    o.estimate_translation = false;
    o.initial_translation = t;
    o.voxel_sizes = {0.1, 0.03};
    const est::RegistrationResult res = est::register_point_clouds(pair.source, pair.target, o);
    EXPECT_LT(angle_between(res.rotation, r), 0.25 * kDegree) << est::to_string(method);
    EXPECT_EQ(res.translation, t) << est::to_string(method);
    ASSERT_TRUE(res.has_covariance);
    EXPECT_EQ(res.covariance.bottomRows<3>(), (Eigen::Matrix<double, 3, 6>::Zero()));
    EXPECT_GT((res.covariance.topLeftCorner<3, 3>().trace()), 0.0);
  }
}

// ---- trust: degeneracy and covariance ----

/// Registers a noisy copy of a shape onto another sampling of it (identity truth).
est::RegistrationResult register_shape(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b,
                                       est::RegistrationMethod method, std::mt19937_64& rng) {
  est::RegistrationOptions o;
  o.method = method;
  o.max_correspondence_distance = 0.2;
  o.max_iterations = 30;
  return est::register_point_clouds(cloud(add_noise(b, 0.001, rng)), cloud(add_noise(a, 0.001, rng)), o);
}

bool parallel(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tolerance = 0.02) {
  return std::abs(std::abs(a.normalized().dot(b.normalized())) - 1.0) < tolerance;
}

TEST(Degeneracy, PlaneLeavesTwoTranslationsAndTheNormalRotation) {
  std::mt19937_64 rng(9);
  for (est::RegistrationMethod method : kLocalMethods) {
    const est::RegistrationResult res = register_shape(plane(2000, rng), plane(2000, rng), method, rng);
    const est::DegeneracyReport& d = res.degeneracy;
    ASSERT_TRUE(d.degenerate) << est::to_string(method);
    ASSERT_EQ(d.free_translations.size(), 2u) << est::to_string(method);
    ASSERT_EQ(d.free_rotation_axes.size(), 1u) << est::to_string(method);
    EXPECT_TRUE(parallel(d.free_rotation_axes[0], Eigen::Vector3d::UnitZ()));
    for (const Eigen::Vector3d& v : d.free_translations) EXPECT_LT(std::abs(v.z()), 0.02);
    ASSERT_EQ(d.free_directions.size(), 3u);
    EXPECT_EQ(d.free_directions[0], "translation along (1, 0, 0)") << est::to_string(method);
    EXPECT_EQ(d.free_directions[1], "translation along (0, 1, 0)") << est::to_string(method);
    EXPECT_EQ(d.free_directions[2].rfind("rotation about (0, 0, 1)", 0), 0u) << d.free_directions[2];
    // Three eigenvalues far below the others.
    EXPECT_LT(d.eigenvalues(2), 1e-3 * d.eigenvalues(5));
    EXPECT_GT(d.eigenvalues(3), 1e-2 * d.eigenvalues(5));
    bool warned = false;
    for (const std::string& w : res.warnings) warned |= w.find("degenerate") != std::string::npos;
    EXPECT_TRUE(warned);
  }
}

TEST(Degeneracy, CylinderLeavesItsAxisTranslationAndRotation) {
  std::mt19937_64 rng(10);
  for (est::RegistrationMethod method : kLocalMethods) {
    const est::RegistrationResult res = register_shape(cylinder(3000, rng), cylinder(3000, rng), method, rng);
    const est::DegeneracyReport& d = res.degeneracy;
    ASSERT_TRUE(d.degenerate) << est::to_string(method);
    ASSERT_EQ(d.free_translations.size(), 1u) << est::to_string(method);
    ASSERT_EQ(d.free_rotation_axes.size(), 1u) << est::to_string(method);
    EXPECT_TRUE(parallel(d.free_translations[0], Eigen::Vector3d::UnitZ()));
    EXPECT_TRUE(parallel(d.free_rotation_axes[0], Eigen::Vector3d::UnitZ()));
    // The rotation's axis is the cylinder's: through (0.3, -0.2, z).
    EXPECT_NEAR(d.free_rotation_points[0].x(), 0.3, 0.02);
    EXPECT_NEAR(d.free_rotation_points[0].y(), -0.2, 0.02);
    EXPECT_EQ(d.free_directions[0], "translation along (0, 0, 1)");
  }
}

TEST(Degeneracy, SphereLeavesEveryRotationAboutItsCentre) {
  std::mt19937_64 rng(11);
  for (est::RegistrationMethod method : kLocalMethods) {
    const est::RegistrationResult res = register_shape(sphere(3000, rng), sphere(3000, rng), method, rng);
    const est::DegeneracyReport& d = res.degeneracy;
    ASSERT_TRUE(d.degenerate) << est::to_string(method);
    EXPECT_EQ(d.free_translations.size(), 0u) << est::to_string(method);
    ASSERT_EQ(d.free_rotation_axes.size(), 3u) << est::to_string(method);
    for (const Eigen::Vector3d& p : d.free_rotation_points) EXPECT_LT((p - kSphereCenter).norm(), 0.03);
    // Only a half sphere: the axes still pass through the centre, not the centroid.
    Eigen::Matrix3Xd half = sphere(4000, rng);
    Eigen::Matrix3Xd upper(3, half.cols());
    Eigen::Index kept = 0;
    for (Eigen::Index i = 0; i < half.cols(); ++i)
      if (half(2, i) > kSphereCenter.z()) upper.col(kept++) = half.col(i);
    upper.conservativeResize(3, kept);
    const est::RegistrationResult cap = register_shape(upper, upper, method, rng);
    ASSERT_EQ(cap.degeneracy.free_rotation_axes.size(), 3u) << est::to_string(method);
    for (std::size_t k = 0; k < 3; ++k) {
      // Each axis passes through the centre: the point's offset is along the axis.
      const Eigen::Vector3d offset = cap.degeneracy.free_rotation_points[k] - kSphereCenter;
      EXPECT_LT(offset.cross(cap.degeneracy.free_rotation_axes[k]).norm(), 0.03) << est::to_string(method);
    }
  }
}

// Georeferenced scans: UTM coordinates put a scan of a few metres ~5e6 m
// from the origin. Every method (global included) must find the same small
// motion there as at the origin; before the centring in
// register_point_clouds, point-to-plane, generalized and global found no
// correspondences at all (the Hessian about the origin had lost the scan).
TEST(Icp, GeoreferencedCoordinatesFarFromTheOriginRegisterAsAtTheOrigin) {
  std::mt19937_64 rng(21);
  const Eigen::Vector3d offset(512345.0, 5123456.0, 250.0);
  const Eigen::Matrix3d r = rotation_of(4.0, Eigen::Vector3d(1.0, -2.0, 0.5));
  const Eigen::Vector3d t(0.03, -0.02, 0.01);
  // Under the sanitizers (tests/monte_carlo.h) point-to-plane alone: the same centring code, a quarter of the time.
  std::vector<est::RegistrationMethod> methods = kLocalMethods;
  methods.push_back(est::RegistrationMethod::global);
  if (rotkit_test::kSanitized) methods = {est::RegistrationMethod::point_to_plane};
  for (est::RegistrationMethod method : methods) {
    const std::string what = est::to_string(method);
    const auto [a, b] = samplings(method, [&] { return blob(1500, rng); });
    const Pair near = make_pair(a, b, r, t, 0.002, rng);
    Pair far = near;
    far.source.points.colwise() += offset;
    far.target.points.colwise() += offset;
    est::RegistrationOptions o;
    o.method = method;
    o.max_correspondence_distance = 0.15;
    const est::RegistrationResult at_origin = est::register_point_clouds(near.source, near.target, o);
    const est::RegistrationResult res = est::register_point_clouds(far.source, far.target, o);
    expect_proper_result(res);
    EXPECT_TRUE(res.converged) << what;
    EXPECT_GT(res.fitness, 0.95) << what;
    // The true motion in the far frame: target = R (source - offset) + t + offset.
    EXPECT_LT(angle_between(res.rotation, r), 0.25 * kDegree) << what;
    double worst = 0.0;
    for (Eigen::Index i = 0; i < far.source.points.cols(); ++i) {
      const Eigen::Vector3d s = far.source.points.col(i);
      const Eigen::Vector3d truth = r * (s - offset) + t + offset;
      worst = std::max(worst, (res.rotation * s + res.translation - truth).norm());
    }
    EXPECT_LT(worst, 0.01) << what;
    // The same answer as at the origin, moved: R equal, t' = t + (I - R) offset,
    // and the right-tangent covariance J C J^T with d' = d + offset x e.
    EXPECT_LT(angle_between(res.rotation, at_origin.rotation), 1e-6) << what;
    // Compared where the transforms act, on the cloud: t itself carries the
    // rotation's last bits times the 5e6 m offset (2.7e-10 rad of difference
    // moves t by 1.4 mm while no point of the cloud moves by 1e-6 m).
    double apart = 0.0;
    for (Eigen::Index i = 0; i < far.source.points.cols(); ++i) {
      const Eigen::Vector3d s = far.source.points.col(i);
      const Eigen::Vector3d moved = at_origin.rotation * (s - offset) + at_origin.translation + offset;
      apart = std::max(apart, (res.rotation * s + res.translation - moved).norm());
    }
    EXPECT_LT(apart, 1e-4) << what;
    ASSERT_TRUE(res.has_covariance && at_origin.has_covariance) << what;
    Eigen::Matrix<double, 6, 6> j = Eigen::Matrix<double, 6, 6>::Identity();
    j.block<3, 3>(3, 0) = rotkit::so3::hat(offset);
    const Eigen::Matrix<double, 6, 6> expected = j * at_origin.covariance * j.transpose();
    const Eigen::Matrix3d rotation_block = res.covariance.topLeftCorner<3, 3>();
    const Eigen::Matrix3d expected_rotation_block = expected.topLeftCorner<3, 3>();
    EXPECT_LT((rotation_block - expected_rotation_block).norm(), 1e-3 * expected_rotation_block.norm()) << what;
    EXPECT_LT((res.covariance - expected).norm(), 1e-3 * expected.norm()) << what;
    EXPECT_FALSE(res.degeneracy.degenerate) << what;
    EXPECT_LT((res.degeneracy.center - offset - at_origin.degeneracy.center).norm(), 1e-6) << what;
  }
}

TEST(Degeneracy, ACylinderFarFromTheOriginNamesItsAxisThere) {
  std::mt19937_64 rng(22);
  const Eigen::Vector3d offset(512345.0, 5123456.0, 250.0);
  const Eigen::Matrix3Xd a = cylinder(3000, rng).colwise() + offset;
  const Eigen::Matrix3Xd b = cylinder(3000, rng).colwise() + offset;
  const est::RegistrationResult res = register_shape(a, b, est::RegistrationMethod::point_to_plane, rng);
  const est::DegeneracyReport& d = res.degeneracy;
  ASSERT_TRUE(d.degenerate);
  ASSERT_EQ(d.free_rotation_axes.size(), 1u);
  EXPECT_TRUE(parallel(d.free_rotation_axes[0], Eigen::Vector3d::UnitZ()));
  // The cylinder's axis, through (0.3, -0.2, z) before the offset.
  EXPECT_NEAR(d.free_rotation_points[0].x() - offset.x(), 0.3, 0.02);
  EXPECT_NEAR(d.free_rotation_points[0].y() - offset.y(), -0.2, 0.02);
  ASSERT_EQ(d.free_directions.size(), 2u);
  EXPECT_EQ(d.free_directions[0], "translation along (0, 0, 1)");
  // The words name the far point too (3 significant digits), and the warning repeats them.
  EXPECT_NE(d.free_directions[1].find("through (5.12e+05, 5.12e+06, "), std::string::npos) << d.free_directions[1];
  bool warned = false;
  for (const std::string& w : res.warnings) warned = warned || w.find(d.free_directions[1]) != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Covariance, MatchesMonteCarloOverNoiseDraws) {
  std::mt19937_64 rng(12);
  const Eigen::Matrix3d r = rotation_of(6.0, Eigen::Vector3d(1, 2, 3));
  const Eigen::Vector3d t(0.03, -0.02, 0.01);
  const Eigen::Matrix3Xd dense = bumpy_surface(6000, rng);  // fixed, noise-free target
  rotkit::PointCloud target = cloud(dense);
  target.normals = est::estimate_normals(dense, 20);  // once, not per trial
  for (est::RegistrationMethod method : {est::RegistrationMethod::point_to_plane, est::RegistrationMethod::generalized}) {
    est::Matrix6d sample = est::Matrix6d::Zero(), reported = est::Matrix6d::Zero();
    // 30 trials; 10 under the sanitizers, with the bounds widened as a standard error (tests/monte_carlo.h).
    const int trials = rotkit_test::monte_carlo_draws(30, 3, 10);
    const double widen = rotkit_test::monte_carlo_tolerance(1.0, 30, trials);
    const double low = 0.7 / widen, high = 1.4 * widen;
    for (int k = 0; k < trials; ++k) {
      // A new sampling and a new noise draw of the source every trial.
      const Pair pair = make_pair(dense, bumpy_surface(1500, rng), r, t, 0.0, rng);
      rotkit::PointCloud source = cloud(add_noise(pair.source.points, 0.01, rng));
      est::RegistrationOptions o;
      o.method = method;
      o.max_correspondence_distance = 0.1;
      o.initial_rotation = r;
      o.initial_translation = t;
      const est::RegistrationResult res = est::register_point_clouds(source, target, o);
      ASSERT_TRUE(res.has_covariance);
      // The error in the header's right tangent: R = R_hat exp(e), t = t_hat + R_hat d.
      est::Vector6d e;
      e.head<3>() = rotkit::so3::minus(r, res.rotation);
      e.tail<3>() = res.rotation.transpose() * (t - res.translation);
      sample += e * e.transpose();
      reported += res.covariance;
    }
    sample /= trials;
    reported /= trials;
    const double ratio = reported.trace() / sample.trace();
    EXPECT_GT(ratio, low) << est::to_string(method);
    EXPECT_LT(ratio, high) << est::to_string(method);
    // Rotation and translation blocks separately (different units).
    const double rotation_ratio = reported.topLeftCorner<3, 3>().trace() / sample.topLeftCorner<3, 3>().trace();
    const double translation_ratio =
        reported.bottomRightCorner<3, 3>().trace() / sample.bottomRightCorner<3, 3>().trace();
    EXPECT_GT(rotation_ratio, low) << est::to_string(method);
    EXPECT_LT(rotation_ratio, high) << est::to_string(method);
    EXPECT_GT(translation_ratio, low) << est::to_string(method);
    EXPECT_LT(translation_ratio, high) << est::to_string(method);
  }
}

// ---- determinism, errors ----

TEST(Icp, ResultsDoNotDependOnTheThreadCount) {
  std::mt19937_64 rng(13);
  // Above the 2048 points from which the passes are split between threads.
  const Pair pair = make_pair(blob(4000, rng), blob(3000, rng), rotation_of(15.0, Eigen::Vector3d(1, 0, 1)),
                              Eigen::Vector3d(0.05, 0, 0.02), 0.003, rng);
  for (est::RegistrationMethod method : kLocalMethods) {
    est::RegistrationOptions o;
    o.method = method;
    o.max_correspondence_distance = 0.3;
    o.overlap = 0.9;
    o.loss = rotkit::parse_robust_loss("huber:0.01");
    o.threads = 1;
    const est::RegistrationResult one = est::register_point_clouds(pair.source, pair.target, o);
    // Under the sanitizers 7 threads only (tests/monte_carlo.h): more threads than blocks of some passes.
    for (int threads : rotkit_test::kSanitized ? std::vector<int>{7} : std::vector<int>{2, 7}) {
      o.threads = threads;
      const est::RegistrationResult many = est::register_point_clouds(pair.source, pair.target, o);
      EXPECT_EQ(many.rotation, one.rotation) << threads;
      EXPECT_EQ(many.translation, one.translation) << threads;
      EXPECT_EQ(many.iterations, one.iterations) << threads;
      EXPECT_EQ(many.inlier_rmse, one.inlier_rmse) << threads;
      EXPECT_EQ(many.covariance, one.covariance) << threads;
    }
  }
}

TEST(Icp, BadOptionsAndInputRaiseInvalidInput) {
  std::mt19937_64 rng(14);
  const rotkit::PointCloud a = cloud(blob(200, rng));
  auto expect_invalid = [&](const est::RegistrationOptions& o, const char* field) {
    try {
      est::register_point_clouds(a, a, o);
      ADD_FAILURE() << field << " accepted";
    } catch (const rotkit::InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  est::RegistrationOptions o;
  o.overlap = 0.0;
  expect_invalid(o, "overlap");
  o = {};
  o.overlap = 1.5;
  expect_invalid(o, "overlap");
  o = {};
  o.max_iterations = 0;
  expect_invalid(o, "max_iterations");
  o = {};
  o.voxel_sizes = {0.01, 0.1};
  expect_invalid(o, "voxel_sizes");
  o = {};
  o.max_correspondence_distance = -1.0;
  expect_invalid(o, "max_correspondence_distance");
  o = {};
  o.normal_neighbors = 2;
  expect_invalid(o, "normal_neighbors");
  o = {};
  o.initial_rotation(0, 0) = 2.0;
  expect_invalid(o, "initial_rotation");
  o = {};
  o.loss = {rotkit::LossKind::huber, -1.0};
  expect_invalid(o, "loss");
  o = {};
  o.threads = -1;
  expect_invalid(o, "threads");
  rotkit::PointCloud nan = a;
  nan.points(2, 7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(est::register_point_clouds(nan, a), rotkit::InvalidInput);
  EXPECT_THROW(est::register_point_clouds(rotkit::PointCloud{}, a), rotkit::InvalidInput);
  // No correspondence within the gate: DegenerateInput, not a silent answer.
  rotkit::PointCloud far = a;
  far.points.colwise() += Eigen::Vector3d(100, 0, 0);
  EXPECT_THROW(est::register_point_clouds(far, a), rotkit::DegenerateInput);
}

TEST(Icp, NotConvergedAndLowFitnessAreWarned) {
  std::mt19937_64 rng(15);
  const Pair pair = make_pair(blob(1000, rng), blob(1000, rng), rotation_of(20.0, Eigen::Vector3d(0, 1, 0)),
                              Eigen::Vector3d::Zero(), 0.003, rng);
  est::RegistrationOptions o;
  o.max_iterations = 2;
  o.max_correspondence_distance = 0.05;
  const est::RegistrationResult res = est::register_point_clouds(pair.source, pair.target, o);
  EXPECT_FALSE(res.converged);
  EXPECT_EQ(res.iterations, 2);
  bool iterations = false, fitness = false;
  for (const std::string& w : res.warnings) {
    iterations |= w.find("did not converge in 2 iterations") != std::string::npos;
    fitness |= w.find("fitness") != std::string::npos;
  }
  EXPECT_TRUE(iterations);
  EXPECT_EQ(fitness, res.fitness < 0.3);
}

// ---- real data: two scans of the Stanford bunny (../shared/data) ----

TEST(RealData, BunnyScansRegisterFromIdentity) {
  const std::string dir = std::string(ROTKIT_SHARED_DATA_DIR) + "/point-clouds/";
  if (!std::ifstream(dir + "bun0.pcd") || !std::ifstream(dir + "bun4.pcd"))
    GTEST_SKIP() << dir << "bun0.pcd / bun4.pcd are absent (shared data not checked out)";
  const rotkit::PointCloud source = cloud(rotkit::data::read_point_cloud(dir + "bun4.pcd"));
  const rotkit::PointCloud target = cloud(rotkit::data::read_point_cloud(dir + "bun0.pcd"));
  ASSERT_EQ(source.points.cols(), 361);
  ASSERT_EQ(target.points.cols(), 397);
  // Coarse to fine: 8 mm then 3 mm voxels on a 15 cm bunny (automatic gates
  // of 2.4 cm and 9 mm), from the identity; the scans are ~34 degrees apart.
  est::RegistrationOptions o;
  o.voxel_sizes = {0.008, 0.003};
  o.max_iterations = 100;
  std::vector<est::RegistrationResult> results;
  for (est::RegistrationMethod method : kLocalMethods) {
    o.method = method;
    results.push_back(est::register_point_clouds(source, target, o));
  }
  // Fitness and RMSE within 1 cm and the RMS of every nearest-neighbour
  // distance, by brute force, at the identity and at each answer.
  struct Fit {
    double fitness = 0.0, rmse = 0.0, all_rmse = 0.0;
  };
  auto fit_at = [&](const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
    Fit f;
    std::size_t matched = 0;
    double squares = 0.0, all = 0.0;
    for (Eigen::Index i = 0; i < source.points.cols(); ++i) {
      const Eigen::Vector3d p = r * source.points.col(i) + t;
      const double d2 = rotkit_test::nearest_squared_distance(target.points, p);
      all += d2;
      if (d2 < 0.01 * 0.01) {
        ++matched;
        squares += d2;
      }
    }
    f.fitness = static_cast<double>(matched) / static_cast<double>(source.points.cols());
    f.rmse = std::sqrt(squares / static_cast<double>(std::max<std::size_t>(matched, 1)));
    f.all_rmse = std::sqrt(all / static_cast<double>(source.points.cols()));
    return f;
  };
  const Fit identity = fit_at(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const est::RegistrationResult& plane = results[1];
  const est::RegistrationResult& generalized = results[2];
  EXPECT_LT(angle_between(plane.rotation, generalized.rotation), 1.0 * kDegree);
  EXPECT_LT((plane.translation - generalized.translation).norm(), 0.003);
  for (const est::RegistrationResult& r : results) {
    const Fit answer = fit_at(r.rotation, r.translation);
    EXPECT_TRUE(r.converged) << r.method;
    EXPECT_GT(answer.fitness, 0.9) << r.method;
    EXPECT_GT(answer.fitness, identity.fitness + 0.3) << r.method;
    EXPECT_LT(answer.all_rmse, 0.3 * identity.all_rmse) << r.method;
    EXPECT_LT(answer.rmse, 0.005) << r.method;
    EXPECT_FALSE(r.degeneracy.degenerate) << r.method;
    // The scans are ~34 degrees apart about the bunny's vertical (y) axis.
    const Eigen::Vector3d w = rotkit::so3::log(r.rotation);
    EXPECT_NEAR(w.norm(), 34.0 * kDegree, 3.0 * kDegree) << r.method;
    EXPECT_GT(std::abs(w.normalized().y()), 0.99) << r.method;
  }
}


// ---- generalized ICP's covariance models ----

/// The blob with `share` x n uniform outliers in its (10% grown) bounding box,
/// drawn independently for each cloud (as the benchmark's outlier condition).
Eigen::Matrix3Xd with_outliers(const Eigen::Matrix3Xd& p, double share, std::mt19937_64& rng) {
  const Eigen::Vector3d lo = 1.1 * p.rowwise().minCoeff(), hi = 1.1 * p.rowwise().maxCoeff();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Index extra = static_cast<Eigen::Index>(share * static_cast<double>(p.cols()));
  Eigen::Matrix3Xd out(3, p.cols() + extra);
  out.leftCols(p.cols()) = p;
  for (Eigen::Index i = 0; i < extra; ++i) out.col(p.cols() + i) = lo + draw_xyz(u, rng).cwiseProduct(hi - lo);
  return out;
}

TEST(GicpCovariance, RegistryNamesEveryModelAndTheDefaultFirst) {
  const auto& models = est::gicp_covariance_models();
  ASSERT_GE(models.size(), 3u);
  EXPECT_EQ(models.front().model, est::RegistrationOptions().gicp_covariance);
  for (const est::GicpCovarianceInfo& m : models) {
    EXPECT_EQ(&est::gicp_covariance_model(m.name), &m);
    EXPECT_STREQ(est::to_string(m.model), m.name);
  }
  try {
    est::gicp_covariance_model("Plane");
    ADD_FAILURE() << "a wrong name accepted";
  } catch (const rotkit::InvalidInput& e) {
    for (const est::GicpCovarianceInfo& m : models) EXPECT_NE(std::string(e.what()).find(m.name), std::string::npos);
  }
  est::RegistrationOptions o;
  o.method = est::RegistrationMethod::generalized;
  o.gicp_covariance = static_cast<est::GicpCovariance>(99);
  std::mt19937_64 rng(30);
  const rotkit::PointCloud a = cloud(blob(200, rng));
  EXPECT_THROW(est::register_point_clouds(a, a, o), rotkit::InvalidInput);
}

// 15% outliers at 60 degrees: Segal's plane model (every neighbourhood made a
// plane, an outlier's too) pulls as hard towards an outlier as towards the
// surface; the default model recovers the transform about every axis.
TEST(GicpCovariance, DefaultRecoversSixtyDegreesWithFifteenPercentOutliers) {
  std::mt19937_64 rng(31);
  const int axes = rotkit_test::kSanitized ? 1 : 4;
  int plane_recovered = 0;
  for (int k = 0; k < axes; ++k) {
    const Eigen::Matrix3d r = rotation_of(60.0, uniform_direction(rng));
    const Eigen::Vector3d t(0.1, -0.06, 0.04);
    Pair pair = make_pair(blob(1500, rng), blob(1500, rng), r, t, 0.01, rng);
    pair.source.points = with_outliers(pair.source.points, 0.15, rng);
    pair.target.points = with_outliers(pair.target.points, 0.15, rng);
    est::RegistrationOptions o;
    o.method = est::RegistrationMethod::generalized;
    o.max_correspondence_distance = 0.2;
    const est::RegistrationResult res = est::register_point_clouds(pair.source, pair.target, o);
    expect_proper_result(res);
    EXPECT_LT(angle_between(res.rotation, r), 1.0 * kDegree) << "axis " << k;
    EXPECT_LT((res.translation - t).norm(), 0.02) << "axis " << k;
    o.gicp_covariance = est::GicpCovariance::plane;
    const est::RegistrationResult plane = est::register_point_clouds(pair.source, pair.target, o);
    plane_recovered += angle_between(plane.rotation, r) < 1.0 * kDegree;
  }
  std::cout << "plane model: " << plane_recovered << " of " << axes << " recovered\n";
}

// Generalized ICP (the default planarity model) on a surface with 15% uniform
// outliers in its bounding box (both clouds): its last iterations on the
// measured covariances run over the inlier pairs (icp.cpp,
// kGicpRawIterations: tight, weighted by Tukey's biweight of the plane
// residual), and land near where registering the clouds without their
// outliers does (the oracle, whose residuals have no tail: the raw
// iterations over every pair). Measured: 0.048 deg and 0.0003 from the
// oracle; skipping the raw iterations where there is a tail (the rule before)
// 0.071 deg and 0.0019.
TEST(GicpCovariance, DefaultWithUniformOutliersLandsWhereTheCleanCloudsDo) {
  std::mt19937_64 rng(41);
  const Pair clean = bumpy_pair_twenty_degrees_apart(rng);
  const Eigen::Matrix3d r = clean.rotation;
  Pair noisy = clean;
  noisy.source.points = with_outliers(clean.source.points, 0.15, rng);
  noisy.target.points = with_outliers(clean.target.points, 0.15, rng);
  est::RegistrationOptions o;
  o.method = est::RegistrationMethod::generalized;
  o.max_correspondence_distance = 0.2;
  const est::RegistrationResult oracle = est::register_point_clouds(clean.source, clean.target, o);
  const est::RegistrationResult answer = est::register_point_clouds(noisy.source, noisy.target, o);
  expect_proper_result(answer);
  ASSERT_LT(angle_between(oracle.rotation, r), 0.5 * kDegree);
  const double apart = angle_between(answer.rotation, oracle.rotation) / kDegree;
  const double shift = (answer.translation - oracle.translation).norm();
  EXPECT_LT(apart, 0.065);
  EXPECT_LT(shift, 0.001);
  EXPECT_NE(answer.refinement.find("over the inlier pairs"), std::string::npos) << answer.refinement;
  EXPECT_NE(oracle.refinement.find("measured covariances"), std::string::npos) << oracle.refinement;
  EXPECT_EQ(oracle.refinement.find("inlier pairs"), std::string::npos) << oracle.refinement;
}

// The plane model is Segal et al.'s (2009) cost, eq. (2) with C = U diag(eps, 1, 1) U^T
// from each point's normal: with normals given on both clouds, its answer is a
// minimum of sum_i d_i^T (C_q + R C_s R^T)^-1 d_i, d_i = q_j - (R s_i + t), over
// the nearest neighbours at the answer (the matrices at the answer), evaluated
// here by brute force and perturbed along each of the six tangent directions.
TEST(GicpCovariance, PlaneModelMinimisesSegalsCost) {
  std::mt19937_64 rng(33);
  const Eigen::Matrix3d r = rotation_of(8.0, Eigen::Vector3d(1, 0.5, -1));
  const Eigen::Vector3d t(0.03, -0.02, 0.05);
  Pair pair = make_pair(blob(600, rng), blob(600, rng), r, t, 0.002, rng);
  pair.source.normals = est::estimate_normals(pair.source.points, 12);
  pair.target.normals = est::estimate_normals(pair.target.points, 12);
  est::RegistrationOptions o;
  o.method = est::RegistrationMethod::generalized;
  o.gicp_covariance = est::GicpCovariance::plane;
  o.max_correspondence_distance = 0.3;
  o.max_iterations = 200;
  o.relative_rmse = 0.0;  // stop on the step alone: at a stationary point
  o.rotation_tolerance = o.translation_tolerance = 1e-10;
  const est::RegistrationResult res = est::register_point_clouds(pair.source, pair.target, o);
  ASSERT_TRUE(res.converged);
  constexpr double eps = 1e-3;
  auto segal = [](const Eigen::Vector3d& n) { return Eigen::Matrix3d(Eigen::Matrix3d::Identity() - (1.0 - eps) * n * n.transpose()); };
  // The correspondences at the answer, by brute force.
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  for (Eigen::Index i = 0; i < pair.source.points.cols(); ++i) {
    const Eigen::Vector3d moved = res.rotation * pair.source.points.col(i) + res.translation;
    Eigen::Index best = 0;
    (pair.target.points.colwise() - moved).colwise().squaredNorm().minCoeff(&best);
    if ((pair.target.points.col(best) - moved).norm() < o.max_correspondence_distance) pairs.emplace_back(i, best);
  }
  // The information matrices at the answer, held fixed as Segal's iteration
  // holds them over a step (its fixed point is where that cost is stationary).
  std::vector<Eigen::Matrix3d> information;
  for (const auto& [i, j] : pairs) {
    const Eigen::Matrix3d c = segal(pair.target.normals.col(j).normalized()) +
                              res.rotation * segal(pair.source.normals.col(i).normalized()) * res.rotation.transpose();
    information.push_back(c.inverse());
  }
  auto cost = [&](const Eigen::Matrix3d& rr, const Eigen::Vector3d& tt) {
    double e = 0.0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto [i, j] = pairs[k];
      const Eigen::Vector3d d = pair.target.points.col(j) - (rr * pair.source.points.col(i) + tt);
      e += d.dot(information[k] * d);
    }
    return e;
  };
  const double at_answer = cost(res.rotation, res.translation);
  for (int k = 0; k < 6; ++k) {
    for (double h : {-1e-4, 1e-4}) {
      Eigen::Matrix<double, 6, 1> xi = Eigen::Matrix<double, 6, 1>::Zero();
      xi(k) = h;
      const Eigen::Matrix3d rr = res.rotation * rotkit::so3::exp(Eigen::Vector3d(xi.head<3>()));
      const Eigen::Vector3d tt = res.translation + res.rotation * xi.tail<3>();
      EXPECT_GE(cost(rr, tt), at_answer * (1.0 - 1e-9)) << "direction " << k << " step " << h;
    }
  }
  EXPECT_LT(angle_between(res.rotation, r), 0.5 * kDegree);
}

// Neighbourhoods with no spread (coincident points), on a line, or exactly
// flat: every model gives a finite answer or a DegenerateInput, never a NaN.
TEST(GicpCovariance, DegenerateNeighbourhoodsNeverMakeANaN) {
  std::mt19937_64 rng(32);
  std::vector<Eigen::Matrix3Xd> shapes;
  {
    const Eigen::Matrix3Xd few = blob(40, rng);  // each point 25 times: a neighbourhood of k = 20 is one point
    Eigen::Matrix3Xd stacked(3, 40 * 25);
    for (int i = 0; i < 40 * 25; ++i) stacked.col(i) = few.col(i / 25);
    shapes.push_back(stacked);
  }
  {
    Eigen::Matrix3Xd line(3, 300);
    for (int i = 0; i < 300; ++i) line.col(i) = Eigen::Vector3d(0.01 * i, 0.02 * i, -0.005 * i);
    shapes.push_back(line);
  }
  {
    Eigen::Matrix3Xd grid(3, 400);
    for (int i = 0; i < 400; ++i) grid.col(i) = Eigen::Vector3d(0.05 * (i % 20), 0.05 * (i / 20), 0.0);
    shapes.push_back(grid);
  }
  shapes.push_back(Eigen::Matrix3Xd::Constant(3, 50, 0.5));  // one point, 50 times
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    for (const est::GicpCovarianceInfo& m : est::gicp_covariance_models()) {
      est::RegistrationOptions o;
      o.method = est::RegistrationMethod::generalized;
      o.gicp_covariance = m.model;
      o.initial_rotation = rotation_of(2.0, Eigen::Vector3d(1, 2, 3));
      o.max_correspondence_distance = 1.0;
      try {
        const est::RegistrationResult res =
            est::register_point_clouds(cloud(shapes[s]), cloud(shapes[s]), o);
        EXPECT_TRUE(res.rotation.allFinite() && res.translation.allFinite()) << m.name << " shape " << s;
        expect_proper_result(res);
        EXPECT_TRUE(std::isfinite(res.inlier_rmse)) << m.name << " shape " << s;
        if (res.has_covariance) {
          EXPECT_TRUE(res.covariance.allFinite()) << m.name << " shape " << s;
        }
      } catch (const rotkit::DegenerateInput&) {
        // a clear refusal is fine
      }
    }
  }
}

}  // namespace
