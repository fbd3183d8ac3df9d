// A point cloud as rotkit's modules pass it between them: data reads it from
// files (PCD, PLY, XYZ, CSV), estimate registers two of them. Shared here so
// that neither module depends on the other (types several modules share live
// in core).
#pragma once

#include <Eigen/Core>

namespace rotkit {

/// Points as columns, and optionally one unit normal per point: `normals` has
/// 0 columns when the source has none (methods that need normals estimate
/// them), else exactly points.cols().
struct PointCloud {
  Eigen::Matrix3Xd points;
  Eigen::Matrix3Xd normals;
  bool has_normals() const { return normals.cols() != 0; }
  Eigen::Index size() const { return points.cols(); }
};

}  // namespace rotkit
