// TEMPORARY (see global_interim.h).
#include "global_interim.h"

#include <cmath>
#include <map>
#include <tuple>

#include <Eigen/Eigenvalues>

#include "kdtree.h"

namespace rotkit {
namespace estimate {
namespace registration {

PointCloud interim_voxel_downsample(const PointCloud& cloud, double voxel) {
  std::map<std::tuple<long, long, long>, std::pair<Eigen::Vector3d, int>> cells;
  std::map<std::tuple<long, long, long>, Eigen::Vector3d> normals;
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points.col(i);
    auto key = std::make_tuple(static_cast<long>(std::floor(p.x() / voxel)), static_cast<long>(std::floor(p.y() / voxel)),
                               static_cast<long>(std::floor(p.z() / voxel)));
    auto& c = cells[key];
    if (c.second == 0) c.first.setZero();
    c.first += p;
    c.second += 1;
    if (cloud.has_normals()) {
      auto it = normals.find(key);
      if (it == normals.end()) normals[key] = cloud.normals.col(i);
      else it->second += cloud.normals.col(i);
    }
  }
  PointCloud out;
  out.points.resize(3, static_cast<Eigen::Index>(cells.size()));
  if (cloud.has_normals()) out.normals.resize(3, static_cast<Eigen::Index>(cells.size()));
  Eigen::Index j = 0;
  for (const auto& c : cells) {
    out.points.col(j) = c.second.first / c.second.second;
    if (cloud.has_normals()) out.normals.col(j) = normals[c.first].normalized();
    ++j;
  }
  return out;
}

Eigen::Matrix3Xd interim_normals(const Eigen::Matrix3Xd& points, int k, const Eigen::Vector3d& viewpoint) {
  KdTree tree(points);
  Eigen::Matrix3Xd n(3, points.cols());
  std::vector<std::uint32_t> idx;
  std::vector<double> d2;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    tree.knn(points.col(i), static_cast<std::size_t>(k), idx, d2);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (auto j : idx) mean += points.col(j);
    mean /= static_cast<double>(idx.size());
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    for (auto j : idx) c += (points.col(j) - mean) * (points.col(j) - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c);
    Eigen::Vector3d v = es.eigenvectors().col(0);
    if (v.dot(viewpoint - points.col(i)) < 0) v = -v;
    n.col(i) = v;
  }
  return n;
}

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
