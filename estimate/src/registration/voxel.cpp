// Voxel-grid downsampling (registration.h): the centroid of the points of
// every occupied voxel, found with an open-addressing hash grid (one pass,
// O(N) expected), then ordered by voxel key so that the output does not
// depend on the input's order within a voxel nor on hashing.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "detail.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {

namespace {

struct VoxelKey {
  std::int64_t x, y, z;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator<(const VoxelKey& o) const {
    if (x != o.x) return x < o.x;
    if (y != o.y) return y < o.y;
    return z < o.z;
  }
};

// A 64-bit mix of the three cell indices (the large odd constants of
// Teschner et al. 2003's spatial hash, finished with a murmur3-style avalanche).
std::uint64_t hash_key(const VoxelKey& k) {
  std::uint64_t h = static_cast<std::uint64_t>(k.x) * 73856093ULL ^ static_cast<std::uint64_t>(k.y) * 19349663ULL ^
                    static_cast<std::uint64_t>(k.z) * 83492791ULL;
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  return h;
}

struct Voxel {
  VoxelKey key;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  Eigen::Index first = 0;  ///< the first point (its normal when the average vanishes)
  std::size_t count = 0;
};

}  // namespace

PointCloud voxel_downsample(const PointCloud& cloud, double voxel_size) {
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    throw InvalidInput("voxel_downsample: voxel_size must be finite and > 0, got " + format_number(voxel_size));
  const Eigen::Index n = cloud.points.cols();
  const bool normals = cloud.has_normals();
  if (normals && cloud.normals.cols() != n)
    throw InvalidInput("voxel_downsample: " + std::to_string(cloud.normals.cols()) + " normals for " +
                       std::to_string(n) + " points");
  PointCloud out;
  if (n == 0) return out;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!cloud.points.col(i).allFinite())
      throw InvalidInput("voxel_downsample: point " + std::to_string(i) + " is not finite");
  // Cells are counted from the bounding box's lower corner: keys are small
  // non-negative integers, exact in double below 2^52.
  const Eigen::Vector3d lower = cloud.points.rowwise().minCoeff();
  const Eigen::Vector3d extent = cloud.points.rowwise().maxCoeff() - lower;
  if (!((extent / voxel_size).maxCoeff() < 4.5e15))
    throw InvalidInput("voxel_downsample: voxel_size " + format_number(voxel_size) +
                       " is too small for the cloud's extent " + format_number(extent.maxCoeff()));
  const double inverse = 1.0 / voxel_size;

  std::size_t capacity = 16;
  while (capacity < 2 * static_cast<std::size_t>(n)) capacity *= 2;
  std::vector<std::int32_t> slots(capacity, -1);
  std::vector<Voxel> voxels;
  voxels.reserve(std::min<std::size_t>(static_cast<std::size_t>(n), 1u << 16));
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d offset = cloud.points.col(i) - lower;
    const VoxelKey key{static_cast<std::int64_t>(std::floor(offset.x() * inverse)),
                       static_cast<std::int64_t>(std::floor(offset.y() * inverse)),
                       static_cast<std::int64_t>(std::floor(offset.z() * inverse))};
    std::size_t slot = hash_key(key) & (capacity - 1);
    while (slots[slot] >= 0 && !(voxels[static_cast<std::size_t>(slots[slot])].key == key))
      slot = (slot + 1) & (capacity - 1);  // linear probing; load factor <= 1/2
    if (slots[slot] < 0) {
      slots[slot] = static_cast<std::int32_t>(voxels.size());
      voxels.push_back(Voxel{key, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), i, 0});
    }
    Voxel& v = voxels[static_cast<std::size_t>(slots[slot])];
    v.sum += offset;  // about the lower corner: no cancellation far from the origin
    if (normals) v.normal_sum += cloud.normals.col(i);
    ++v.count;
  }
  std::vector<std::uint32_t> order(voxels.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<std::uint32_t>(k);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return voxels[a].key < voxels[b].key; });

  const Eigen::Index m = static_cast<Eigen::Index>(voxels.size());
  out.points.resize(3, m);
  if (normals) out.normals.resize(3, m);
  for (Eigen::Index k = 0; k < m; ++k) {
    const Voxel& v = voxels[order[static_cast<std::size_t>(k)]];
    out.points.col(k) = lower + v.sum / static_cast<double>(v.count);
    if (normals) {
      // Opposite normals in one voxel (a thin wall) average to ~0: keep the first.
      const double length = v.normal_sum.norm();
      out.normals.col(k) = length > 1e-9 * static_cast<double>(v.count) ? Eigen::Vector3d(v.normal_sum / length)
                                                                        : Eigen::Vector3d(cloud.normals.col(v.first));
    }
  }
  return out;
}

}  // namespace estimate
}  // namespace rotkit
