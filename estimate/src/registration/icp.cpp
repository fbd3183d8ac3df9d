// The local ICP engine of registration.h. (Skeleton: the helper owning
// issue 16's ICP part replaces these stubs.)
#include "detail.h"

#include <stdexcept>

namespace rotkit {
namespace estimate {
namespace registration {

RegistrationResult icp(const PointCloud&, const PointCloud&, const RegistrationOptions&) {
  throw std::logic_error("registration: icp is not implemented yet");
}

}  // namespace registration

PointCloud voxel_downsample(const PointCloud&, double) {
  throw std::logic_error("registration: voxel_downsample is not implemented yet");
}

Eigen::Matrix3Xd estimate_normals(const Eigen::Matrix3Xd&, int, const Eigen::Vector3d&, int) {
  throw std::logic_error("registration: estimate_normals is not implemented yet");
}

}  // namespace estimate
}  // namespace rotkit
