// Normals by PCA over the k nearest neighbours (registration.h,
// icp_detail.h): the eigenvector of the smallest eigenvalue of the
// neighbourhood's covariance (Hoppe et al. 1992; Rusu 2009, as PCL and Open3D).
#include <cmath>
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
Eigen::Vector3d neighbourhood_normal(const Eigen::Matrix3Xd& points, const std::vector<std::uint32_t>& neighbours,
                                     Eigen::Vector3d& mean) {
  const std::size_t k = neighbours.size();
  mean = k ? Eigen::Vector3d(points.col(neighbours[0])) : Eigen::Vector3d::Zero();
  if (k < 3) return Eigen::Vector3d::Zero();
  mean.setZero();
  for (std::uint32_t j : neighbours) mean += points.col(j);
  mean /= static_cast<double>(k);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::uint32_t j : neighbours) {
    const Eigen::Vector3d d = points.col(j) - mean;
    covariance.noalias() += d * d.transpose();
  }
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

}  // namespace

void pca_normals(const Eigen::Matrix3Xd& points, const KdTree& tree, int neighbors, int workers,
                 Eigen::Matrix3Xd* normals, const std::vector<std::uint32_t>* indices, Eigen::Matrix3Xd* centroids) {
  if (normals->cols() != points.cols()) normals->setZero(3, points.cols());
  if (centroids && centroids->cols() != points.cols()) *centroids = points;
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
      Eigen::Vector3d mean;
      normals->col(i) = neighbourhood_normal(points, found, mean);
      if (centroids) centroids->col(i) = mean;
    }
  });
}

}  // namespace registration

Eigen::Matrix3Xd estimate_normals(const Eigen::Matrix3Xd& points, int neighbors, const Eigen::Vector3d& viewpoint,
                                  int threads) {
  if (neighbors < 3) throw InvalidInput("estimate_normals: neighbors must be >= 3, got " + std::to_string(neighbors));
  if (threads < 0) throw InvalidInput("estimate_normals: threads must be >= 0 (0 = every hardware thread)");
  if (!viewpoint.allFinite()) throw InvalidInput("estimate_normals: the viewpoint is not finite");
  if (points.cols() < 3)
    throw InvalidInput("estimate_normals: needs at least 3 points, got " + std::to_string(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (!points.col(i).allFinite()) throw InvalidInput("estimate_normals: point " + std::to_string(i) + " is not finite");
  const registration::KdTree tree(points);
  Eigen::Matrix3Xd normals;
  const std::size_t n = static_cast<std::size_t>(points.cols());
  registration::pca_normals(points, tree, neighbors, registration::worker_count(threads, n), &normals);
  // Orientation: towards the viewpoint (the sensor sees the outer side).
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (normals.col(i).dot(viewpoint - points.col(i)) < 0.0) normals.col(i) = -normals.col(i);
  return normals;
}

}  // namespace estimate
}  // namespace rotkit
