// A 3-D KD-tree over the columns of a Matrix3Xd (nanoflann, kept out of the
// public headers). The matrix is referenced, not copied: it must outlive the
// tree and not change. Queries are const and thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace rotkit {
namespace estimate {
namespace registration {

class KdTree {
 public:
  explicit KdTree(const Eigen::Matrix3Xd& points, int leaf_size = 10);
  ~KdTree();
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  std::size_t size() const;
  const Eigen::Matrix3Xd& points() const { return points_; }

  /// The nearest point: its index and squared distance; false when empty.
  bool nearest(const Eigen::Vector3d& query, std::uint32_t& index, double& squared_distance) const;
  /// The nearest point at squared distance strictly below
  /// `max_squared_distance`: false when there is none. Faster than nearest() for far
  /// queries (the search prunes every cell beyond the bound; ICP's gate).
  bool nearest_within(const Eigen::Vector3d& query, double max_squared_distance, std::uint32_t& index,
                      double& squared_distance) const;
  /// The two nearest points at squared distance strictly below
  /// `max_squared_distance`, nearest first; returns how many were found (0, 1
  /// or 2: unfound entries are left unchanged). ICP's certified reuse of a
  /// match: with one found, every other point is at least
  /// sqrt(max_squared_distance) away.
  int nearest_two_within(const Eigen::Vector3d& query, double max_squared_distance, std::uint32_t (&indices)[2],
                         double (&squared_distances)[2]) const;
  /// The k nearest (fewer when the tree is smaller), ascending distance.
  /// indices/squared_distances are resized to the count found.
  std::size_t knn(const Eigen::Vector3d& query, std::size_t k, std::vector<std::uint32_t>& indices,
                  std::vector<double>& squared_distances) const;
  /// Every point within `radius` (not squared), ascending distance, as
  /// (index, squared distance) pairs.
  std::size_t radius(const Eigen::Vector3d& query, double radius,
                     std::vector<std::pair<std::uint32_t, double>>& matches) const;

 private:
  struct Impl;
  const Eigen::Matrix3Xd& points_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
