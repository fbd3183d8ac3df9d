// Normals by PCA over the k nearest neighbours, optionally within a radius (registration.h,
// icp_detail.h): the eigenvector of the smallest eigenvalue of the
// neighbourhood's covariance (Hoppe et al. 1992; Rusu 2009, as PCL and Open3D).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <string>

#include <Eigen/Eigenvalues>

#include "icp_detail.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {
namespace registration {

namespace {

// The normal of one neighbourhood: centred covariance (two passes, so that
// clouds far from the origin keep their precision), then Eigen's closed-form
// 3x3 eigen-solver (exact up to rounding for a symmetric 3x3; its smallest
// eigenvector is accurate when the smallest eigenvalue is separated, which
// is when the normal is defined at all).
// `covariance_out` (optional): the neighbourhood's covariance, sum d d^T / k
// (zero for fewer than 3 neighbours).
Eigen::Vector3d neighbourhood_normal(const Eigen::Matrix3Xd& points, const std::vector<std::uint32_t>& neighbours,
                                     Eigen::Vector3d& mean, Eigen::Matrix3d* covariance_out) {
  const std::size_t k = neighbours.size();
  mean = k ? Eigen::Vector3d(points.col(neighbours[0])) : Eigen::Vector3d::Zero();
  if (covariance_out) covariance_out->setZero();
  if (k < 3) return Eigen::Vector3d::Zero();
  mean.setZero();
  for (std::uint32_t j : neighbours) mean += points.col(j);
  mean /= static_cast<double>(k);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::uint32_t j : neighbours) {
    const Eigen::Vector3d d = points.col(j) - mean;
    covariance.noalias() += d * d.transpose();
  }
  if (covariance_out) *covariance_out = covariance / static_cast<double>(k);
  if (!(covariance.trace() > 0.0)) return Eigen::Vector3d::Zero();  // coincident points
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(covariance);
  Eigen::Vector3d normal = eigen.eigenvectors().col(0);
  // A neighbourhood on a line (second eigenvalue ~ 0) has no normal.
  if (!(eigen.eigenvalues()(1) > 1e-12 * eigen.eigenvalues()(2)) || !normal.allFinite()) {
    return Eigen::Vector3d::Zero();
  }
  return normal.normalized();
}

/// The 21 low bits of x spread to every third bit (Morton interleaving).
std::uint64_t spread_bits(std::uint64_t x) {
  x &= 0x1fffffULL;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

}  // namespace

std::vector<std::uint32_t> morton_order(const Eigen::Matrix3Xd& points) {
  const std::size_t n = static_cast<std::size_t>(points.cols());
  std::vector<std::uint32_t> order(n);
  if (n == 0) return order;
  const Eigen::Vector3d lower = points.rowwise().minCoeff();
  const double extent = (points.rowwise().maxCoeff() - lower).maxCoeff();
  const double scale = extent > 0.0 ? (2097151.0 / extent) : 0.0;  // 2^21 - 1 cells
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d cell = (points.col(static_cast<Eigen::Index>(i)) - lower) * scale;
    keyed[i] = {spread_bits(static_cast<std::uint64_t>(cell.x())) | spread_bits(static_cast<std::uint64_t>(cell.y())) << 1 |
                    spread_bits(static_cast<std::uint64_t>(cell.z())) << 2,
                static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  for (std::size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
  return order;
}

void pca_normals(const Eigen::Matrix3Xd& points, const KdTree& tree, int neighbors, int workers,
                 Eigen::Matrix3Xd* normals, const std::vector<std::uint32_t>* indices, Eigen::Matrix3Xd* centroids,
                 double max_radius, std::vector<Eigen::Matrix3d>* covariances) {
  const double max_squared = max_radius > 0.0 ? max_radius * max_radius : std::numeric_limits<double>::infinity();
  if (normals->cols() != points.cols()) normals->setZero(3, points.cols());
  if (centroids && centroids->cols() != points.cols()) *centroids = points;
  if (covariances) covariances->assign(static_cast<std::size_t>(points.cols()), Eigen::Matrix3d::Zero());
  const std::size_t n = indices ? indices->size() : static_cast<std::size_t>(points.cols());
  const std::size_t k = static_cast<std::size_t>(neighbors);
  parallel_for(n, workers, [&](std::size_t begin, std::size_t end, int) {
    std::vector<std::uint32_t> found;
    std::vector<double> distances;
    found.reserve(k);
    distances.reserve(k);
    for (std::size_t m = begin; m < end; ++m) {
      const Eigen::Index i = static_cast<Eigen::Index>(indices ? (*indices)[m] : m);
      tree.knn(points.col(i), k, found, distances);
      // Ascending distances: the hybrid search keeps a prefix.
      std::size_t within = found.size();
      while (within > 0 && distances[within - 1] > max_squared) --within;
      found.resize(within);
      Eigen::Vector3d mean;
      normals->col(i) = neighbourhood_normal(points, found, mean,
                                             covariances ? &(*covariances)[static_cast<std::size_t>(i)] : nullptr);
      if (centroids) centroids->col(i) = mean;
    }
  });
}

}  // namespace registration

Eigen::Matrix3Xd estimate_normals(const Eigen::Matrix3Xd& points, int neighbors, const Eigen::Vector3d& viewpoint,
                                  int threads, double max_radius) {
  if (neighbors < 3) throw InvalidInput("estimate_normals: neighbors must be >= 3, got " + std::to_string(neighbors));
  if (threads < 0) throw InvalidInput("estimate_normals: threads must be >= 0 (0 = every hardware thread)");
  if (!viewpoint.allFinite()) throw InvalidInput("estimate_normals: the viewpoint is not finite");
  if (!(max_radius >= 0.0) || !std::isfinite(max_radius))
    throw InvalidInput("estimate_normals: max_radius must be finite and >= 0 (0: the k nearest alone), got " +
                       format_number(max_radius));
  if (points.cols() < 3)
    throw InvalidInput("estimate_normals: needs at least 3 points, got " + std::to_string(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (!points.col(i).allFinite()) throw InvalidInput("estimate_normals: point " + std::to_string(i) + " is not finite");
  const registration::KdTree tree(points);
  Eigen::Matrix3Xd normals;
  const std::size_t n = static_cast<std::size_t>(points.cols());
  // Queries in Morton order: the same normals, ~30% faster on unordered clouds.
  const std::vector<std::uint32_t> order = registration::morton_order(points);
  registration::pca_normals(points, tree, neighbors, registration::worker_count(threads, n), &normals, &order, nullptr,
                            max_radius);
  // Orientation: towards the viewpoint (the sensor sees the outer side).
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (normals.col(i).dot(viewpoint - points.col(i)) < 0.0) normals.col(i) = -normals.col(i);
  return normals;
}

}  // namespace estimate
}  // namespace rotkit
