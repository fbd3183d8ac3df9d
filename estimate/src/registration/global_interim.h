// TEMPORARY stand-ins for voxel_downsample / estimate_normals until the ICP
// branch (reg-icp) is merged; removed then.
#pragma once
#include "rotkit/estimate/registration.h"
namespace rotkit {
namespace estimate {
namespace registration {
PointCloud interim_voxel_downsample(const PointCloud& cloud, double voxel);
Eigen::Matrix3Xd interim_normals(const Eigen::Matrix3Xd& points, int k, const Eigen::Vector3d& viewpoint);
}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
