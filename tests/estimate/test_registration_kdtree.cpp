// The registration's k-d tree (estimate/src/registration/kdtree.h): the two
// nearest points within a bound, against a brute-force scan, including the
// hard cases of ICP's certified match reuse (ties, a bound below the nearest,
// exactly one point inside the bound).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "registration/kdtree.h"
#include "test_util.h"

namespace {

using rotkit::estimate::registration::KdTree;

// The squared distances of every point to q, ascending, with their indices.
std::vector<std::pair<double, std::uint32_t>> sorted_distances(const Eigen::Matrix3Xd& points, const Eigen::Vector3d& q) {
  std::vector<std::pair<double, std::uint32_t>> d;
  for (Eigen::Index i = 0; i < points.cols(); ++i) d.emplace_back((points.col(i) - q).squaredNorm(), static_cast<std::uint32_t>(i));
  std::sort(d.begin(), d.end());
  return d;
}

void expect_two_nearest(const KdTree& tree, const Eigen::Matrix3Xd& points, const Eigen::Vector3d& q, double bound) {
  const auto all = sorted_distances(points, q);
  int expected = 0;
  while (expected < 2 && expected < static_cast<int>(all.size()) && all[static_cast<std::size_t>(expected)].first < bound) ++expected;
  std::uint32_t indices[2] = {0, 0};
  double d2[2] = {-1.0, -1.0};
  const int found = tree.nearest_two_within(q, bound, indices, d2);
  ASSERT_EQ(found, expected) << "bound " << bound;
  for (int k = 0; k < found; ++k) {
    // Distances exactly (ties may swap the indices, never the distances).
    EXPECT_DOUBLE_EQ(d2[k], all[static_cast<std::size_t>(k)].first);
    EXPECT_DOUBLE_EQ((points.col(indices[k]) - q).squaredNorm(), d2[k]);
  }
  if (found == 2) {
    EXPECT_NE(indices[0], indices[1]);
  }
}

TEST(KdTree, NearestTwoWithinMatchesBruteForce) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd points(3, 800);
  for (Eigen::Index i = 0; i < points.cols(); ++i) points.col(i) = rotkit_test::draw_xyz(u, rng);
  const KdTree tree(points);
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d q = 1.2 * rotkit_test::draw_xyz(u, rng);
    const auto all = sorted_distances(points, q);
    // Unbounded; between the nearest and the second (one found); below the
    // nearest (none); exactly at the nearest (strict: none).
    for (double bound : {std::numeric_limits<double>::infinity(), 0.5 * (all[0].first + all[1].first),
                         0.5 * all[0].first, all[0].first, all[1].first, all[2].first})
      expect_two_nearest(tree, points, q, bound);
  }
}

TEST(KdTree, NearestTwoWithinOnTiesAndTinyClouds) {
  // A regular grid queried at cell centres and edge midpoints: 4 or 2 points
  // at exactly the same distance.
  Eigen::Matrix3Xd grid(3, 100);
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) grid.col(10 * i + j) = Eigen::Vector3d(0.25 * i, 0.25 * j, 0.0);
  const KdTree tree(grid);
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(0.125, 0.125, 0.0), Eigen::Vector3d(1.0, 0.125, 0.1),
                                   Eigen::Vector3d(0.5, 0.5, 0.0), Eigen::Vector3d(-3.0, 0.0, 0.0)})
    for (double bound : {std::numeric_limits<double>::infinity(), 0.1, 0.03})
      expect_two_nearest(tree, grid, q, bound);
  // One point; duplicated points (distance 0 twice); an empty cloud.
  const Eigen::Matrix3Xd one = Eigen::Vector3d(1.0, 2.0, 3.0);
  const KdTree single(one);
  expect_two_nearest(single, one, Eigen::Vector3d::Zero(), std::numeric_limits<double>::infinity());
  Eigen::Matrix3Xd twice(3, 3);
  twice << 1, 1, 5, 0, 0, 0, 0, 0, 0;
  const KdTree duplicated(twice);
  expect_two_nearest(duplicated, twice, Eigen::Vector3d(1.0, 0.0, 0.0), 1.0);
  const Eigen::Matrix3Xd none(3, 0);
  const KdTree empty(none);
  std::uint32_t indices[2];
  double d2[2];
  EXPECT_EQ(empty.nearest_two_within(Eigen::Vector3d::Zero(), 1.0, indices, d2), 0);
}

}  // namespace
