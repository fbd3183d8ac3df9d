// FPFH descriptors of registration.h: Rusu, Blodow & Beetz, "Fast Point
// Feature Histograms (FPFH) for 3D registration", ICRA 2009.
//
// For a pair of points (p_s, n_s), (p_t, n_t) with d = p_t - p_s, the
// Darboux frame at the source (Rusu 2009, Sec. III, Eq. 1)
//     u = n_s,   v = u x d / |d| (normalised),   w = u x v
// gives three angles that do not change under a rigid motion of the pair:
//     alpha = v . n_t,   phi = u . d / |d|,   theta = atan2(w . n_t, u . n_t).
// The source of the pair is the point whose normal makes the smaller angle
// with the line joining them (Rusu 2008's rule, as PCL and Open3D), so that
// the triple does not depend on the order of the pair.
//
// SPFH(p): the three angles of p with each neighbour within the radius,
// binned 11 ways each (theta over [-pi, pi], alpha and phi over [-1, 1]) into
// 33 bins, each sub-histogram scaled to sum to 100 (percent, as PCL and
// Open3D). FPFH(p) = SPFH(p) + the neighbours' SPFH weighted by 1/omega_k
// (omega_k = |p - p_k|, the paper's Eq. 4), the weighted neighbour sum again
// scaled to 100 per sub-histogram (so that the descriptor does not depend on
// the units of the data). A point with no usable neighbour gets a zero column.
//
// Cost: the neighbours are the (at most kMaxNeighbors) nearest within the
// radius, found by a k-nearest search (O(log N + k) per point, as Open3D's
// hybrid search), so the whole is O(N (log N + k)) whatever the radius.
// Every column is computed on its own from the same inputs: the result does
// not depend on the thread count. Memory: the neighbourhoods, at most
// kMaxNeighbors pairs per point, are kept between the two passes.
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "detail.h"
#include "kdtree.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {

namespace {

constexpr int kBinsPerAngle = 11;
/// The neighbourhood cap of the hybrid search (Open3D's usual max_nn).
constexpr std::size_t kMaxNeighbors = 100;
constexpr double kPi = 3.14159265358979323846;

int bin_of(double value, double lower, double upper) {
  const int b = static_cast<int>(std::floor(kBinsPerAngle * (value - lower) / (upper - lower)));
  return b < 0 ? 0 : (b >= kBinsPerAngle ? kBinsPerAngle - 1 : b);
}

/// Adds the pair (p, q) to `histogram` (33 bins); false when the Darboux
/// frame is undefined (a zero normal, coincident points, or the source
/// normal along the joining line: u x d = 0), in which case nothing is added.
bool add_pair(const Eigen::Vector3d& p, const Eigen::Vector3d& np, const Eigen::Vector3d& q, const Eigen::Vector3d& nq,
              double* histogram) {
  // A zero normal (PCA on a degenerate neighbourhood gives none) has no frame.
  if (np.squaredNorm() == 0.0 || nq.squaredNorm() == 0.0) return false;
  Eigen::Vector3d d = q - p;
  const double length = d.norm();
  if (!(length > 0.0)) return false;
  d /= length;
  const double cos_p = np.dot(d), cos_q = nq.dot(d);
  // Source: the smaller angle between its normal and the line, i.e. the
  // larger |cos|; seen from q the line is -d.
  Eigen::Vector3d u = np, n_target = nq;
  if (std::abs(cos_p) < std::abs(cos_q)) {
    u = nq;
    n_target = np;
    d = -d;
  }
  const double phi = u.dot(d);
  Eigen::Vector3d v = u.cross(d);
  const double v_norm = v.norm();
  if (!(v_norm > 1e-12)) return false;
  v /= v_norm;
  const Eigen::Vector3d w = u.cross(v);
  const double alpha = v.dot(n_target);
  const double theta = std::atan2(w.dot(n_target), u.dot(n_target));
  histogram[bin_of(theta, -kPi, kPi)] += 1.0;
  histogram[kBinsPerAngle + bin_of(alpha, -1.0, 1.0)] += 1.0;
  histogram[2 * kBinsPerAngle + bin_of(phi, -1.0, 1.0)] += 1.0;
  return true;
}

/// The usable neighbours of point i: the nearest (at most kMaxNeighbors)
/// within `radius`, without i itself, as (index, distance).
void neighbours(const registration::KdTree& tree, const Eigen::Matrix3Xd& points, Eigen::Index i, double radius,
                std::vector<std::uint32_t>& indices, std::vector<double>& squared,
                std::vector<std::pair<std::uint32_t, double>>& out) {
  out.clear();
  tree.knn(points.col(i), kMaxNeighbors + 1, indices, squared);
  const double r2 = radius * radius;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    if (squared[k] > r2) break;  // ascending
    if (indices[k] == static_cast<std::uint32_t>(i)) continue;
    out.emplace_back(indices[k], std::sqrt(squared[k]));
  }
}

void check_feature_input(const PointCloud& cloud, double radius) {
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw InvalidInput("fpfh_features: radius must be finite and > 0, got " + std::to_string(radius));
  if (!cloud.has_normals() && cloud.size() > 0)
    throw InvalidInput("fpfh_features: the cloud has no normals (estimate them first: estimate_normals)");
  if (cloud.has_normals() && cloud.normals.cols() != cloud.points.cols())
    throw InvalidInput("fpfh_features: " + std::to_string(cloud.normals.cols()) + " normals for " +
                       std::to_string(cloud.points.cols()) + " points");
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    if (!cloud.points.col(i).allFinite())
      throw InvalidInput("fpfh_features: point " + std::to_string(i) + " is not finite");
    if (!cloud.normals.col(i).allFinite())
      throw InvalidInput("fpfh_features: normal " + std::to_string(i) + " is not finite");
  }
}

}  // namespace

Eigen::Matrix<double, 33, Eigen::Dynamic> fpfh_features(const PointCloud& cloud, double radius, int threads) {
  check_feature_input(cloud, radius);
  const Eigen::Index n = cloud.size();
  Eigen::Matrix<double, 33, Eigen::Dynamic> features = Eigen::Matrix<double, 33, Eigen::Dynamic>::Zero(33, n);
  if (n == 0) return features;
  // Unit normals: the angles are cosines (a file's normals may be slightly off).
  Eigen::Matrix3Xd normals = cloud.normals;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double norm = normals.col(i).norm();
    if (norm > 0.0) normals.col(i) /= norm;
  }
  const registration::KdTree tree(cloud.points);
  const int workers = registration::worker_count(threads, static_cast<std::size_t>(n));

  // Pass 1: SPFH of every point, each sub-histogram in percent. Each
  // worker keeps the neighbourhoods of its own contiguous chunk for pass 2
  // (the same split: parallel_for's chunks depend only on n and workers).
  Eigen::Matrix<double, 33, Eigen::Dynamic> spfh = Eigen::Matrix<double, 33, Eigen::Dynamic>::Zero(33, n);
  std::vector<int> usable(static_cast<std::size_t>(n), 0);
  std::vector<std::vector<std::pair<std::uint32_t, double>>> kept(static_cast<std::size_t>(workers));
  std::vector<std::size_t> first(static_cast<std::size_t>(n) + 1, 0), count(static_cast<std::size_t>(n), 0);
  registration::parallel_for(static_cast<std::size_t>(n), workers, [&](std::size_t begin, std::size_t end, int w) {
    std::vector<std::uint32_t> indices;
    std::vector<double> squared;
    std::vector<std::pair<std::uint32_t, double>> near;
    auto& mine = kept[static_cast<std::size_t>(w)];
    for (std::size_t s = begin; s < end; ++s) {
      const Eigen::Index i = static_cast<Eigen::Index>(s);
      neighbours(tree, cloud.points, i, radius, indices, squared, near);
      double* h = spfh.col(i).data();
      int pairs = 0;
      for (const auto& nb : near)
        pairs +=
            add_pair(cloud.points.col(i), normals.col(i), cloud.points.col(nb.first), normals.col(nb.first), h) ? 1 : 0;
      usable[s] = pairs;
      if (pairs > 0) spfh.col(i) *= 100.0 / pairs;
      first[s] = mine.size();
      count[s] = near.size();
      mine.insert(mine.end(), near.begin(), near.end());
    }
  });

  // Pass 2: FPFH = own SPFH + the 1/omega-weighted neighbours' SPFH, the
  // latter scaled to 100 per sub-histogram.
  registration::parallel_for(static_cast<std::size_t>(n), workers, [&](std::size_t begin, std::size_t end, int w) {
    const auto& mine = kept[static_cast<std::size_t>(w)];
    Eigen::Matrix<double, 33, 1> weighted;
    for (std::size_t s = begin; s < end; ++s) {
      if (usable[s] == 0) continue;  // no frame at this point: zero descriptor
      const Eigen::Index i = static_cast<Eigen::Index>(s);
      weighted.setZero();
      for (std::size_t k = first[s]; k < first[s] + count[s]; ++k) {
        const auto& nb = mine[k];
        if (!(nb.second > 0.0) || usable[nb.first] == 0) continue;
        weighted += spfh.col(static_cast<Eigen::Index>(nb.first)) / nb.second;
      }
      for (int a = 0; a < 3; ++a) {
        auto part = weighted.segment<kBinsPerAngle>(a * kBinsPerAngle);
        const double sum = part.sum();
        if (sum > 0.0) part *= 100.0 / sum;
      }
      features.col(i) = spfh.col(i) + weighted;
    }
  });
  return features;
}

}  // namespace estimate
}  // namespace rotkit
