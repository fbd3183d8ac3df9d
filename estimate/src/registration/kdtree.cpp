#include "kdtree.h"

#include <nanoflann.hpp>

namespace rotkit {
namespace estimate {
namespace registration {

namespace {
// nanoflann's dataset interface over the columns of a 3xN matrix.
struct ColumnCloud {
  const Eigen::Matrix3Xd& points;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(points.cols()); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return points(static_cast<Eigen::Index>(dim), static_cast<Eigen::Index>(i));
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, ColumnCloud>, ColumnCloud, 3,
                                                 std::uint32_t>;
// nanoflann result set keeping the single nearest point within a bound: the
// bound is the initial worst distance, so cells beyond it are never visited.
struct NearestWithinResult {
  double worst;
  std::uint32_t index = 0;
  bool found = false;
  double worstDist() const { return worst; }
  bool addPoint(double squared_distance, std::uint32_t i) {
    if (squared_distance < worst) {
      worst = squared_distance;
      index = i;
      found = true;
    }
    return true;
  }
  bool full() const { return found; }
  std::size_t size() const { return found ? 1 : 0; }
};
// nanoflann result set keeping the two nearest points within a bound: the
// pruning distance is the second's (the bound until two are found).
struct NearestTwoWithinResult {
  double bound;
  double best[2] = {0.0, 0.0};
  std::uint32_t index[2] = {0, 0};
  int found = 0;
  double worstDist() const { return found == 2 ? best[1] : bound; }
  bool addPoint(double squared_distance, std::uint32_t i) {
    if (!(squared_distance < worstDist())) return true;
    if (found == 0 || squared_distance < best[0]) {
      best[1] = best[0];
      index[1] = index[0];
      best[0] = squared_distance;
      index[0] = i;
    } else {
      best[1] = squared_distance;
      index[1] = i;
    }
    if (found < 2) ++found;
    return true;
  }
  bool full() const { return found == 2; }
  std::size_t size() const { return static_cast<std::size_t>(found); }
};
}  // namespace

struct KdTree::Impl {
  ColumnCloud cloud;
  Tree tree;
  Impl(const Eigen::Matrix3Xd& points, int leaf_size)
      : cloud{points}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(static_cast<std::size_t>(leaf_size))) {}
};

KdTree::KdTree(const Eigen::Matrix3Xd& points, int leaf_size)
    : points_(points), impl_(std::make_unique<Impl>(points, leaf_size)) {}
KdTree::~KdTree() = default;

std::size_t KdTree::size() const { return static_cast<std::size_t>(points_.cols()); }

bool KdTree::nearest(const Eigen::Vector3d& query, std::uint32_t& index, double& squared_distance) const {
  if (points_.cols() == 0) return false;
  nanoflann::KNNResultSet<double, std::uint32_t> result(1);
  result.init(&index, &squared_distance);
  impl_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  return result.size() == 1;
}

bool KdTree::nearest_within(const Eigen::Vector3d& query, double max_squared_distance, std::uint32_t& index,
                            double& squared_distance) const {
  if (points_.cols() == 0) return false;
  NearestWithinResult result{max_squared_distance};
  impl_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  if (!result.found) return false;
  index = result.index;
  squared_distance = result.worst;
  return true;
}

int KdTree::nearest_two_within(const Eigen::Vector3d& query, double max_squared_distance,
                               std::uint32_t (&indices)[2], double (&squared_distances)[2]) const {
  if (points_.cols() == 0) return 0;
  NearestTwoWithinResult result{max_squared_distance};
  impl_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  for (int k = 0; k < result.found; ++k) {
    indices[k] = result.index[k];
    squared_distances[k] = result.best[k];
  }
  return result.found;
}

std::size_t KdTree::knn(const Eigen::Vector3d& query, std::size_t k, std::vector<std::uint32_t>& indices,
                        std::vector<double>& squared_distances) const {
  indices.resize(k);
  squared_distances.resize(k);
  if (k == 0 || points_.cols() == 0) {
    indices.clear();
    squared_distances.clear();
    return 0;
  }
  const std::size_t found = impl_->tree.knnSearch(query.data(), k, indices.data(), squared_distances.data());
  indices.resize(found);
  squared_distances.resize(found);
  return found;
}

std::size_t KdTree::radius(const Eigen::Vector3d& query, double radius,
                           std::vector<std::pair<std::uint32_t, double>>& matches) const {
  matches.clear();
  if (points_.cols() == 0) return 0;
  // nanoflann's L2 adaptors compare squared distances: it takes radius^2.
  return impl_->tree.radiusSearch(query.data(), radius * radius, matches, nanoflann::SearchParams(32, 0.0f, true));
}

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
