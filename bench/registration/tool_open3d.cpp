// Open3D 0.16 (C++ library) as a peer of the registration benchmark (tools.h).
// Open3D parallelises with OpenMP: the benchmark sets the thread count with
// omp_set_num_threads, which Open3D's loops share (one libgomp per process).
//
// Mapping of the shared stopping rule (ICPConvergenceCriteria): max_iteration
// and relative_rmse as given; Open3D has no test on the update's size: it
// stops when BOTH the relative change of the fitness and of the RMSE are
// below their thresholds (relative_fitness set to relative_rmse here). Open3D
// 0.16 does not report the number of iterations.
#include <exception>
#include <functional>
#include <vector>

#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/CorrespondenceChecker.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/GeneralizedICP.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>
#include <open3d/utility/Random.h>

#include "tools.h"

namespace rotkit {
namespace bench_registration {

namespace {

namespace o3g = open3d::geometry;
namespace o3r = open3d::pipelines::registration;

o3g::PointCloud to_open3d(const Eigen::Matrix3Xd& points) {
  o3g::PointCloud cloud;
  cloud.points_.resize(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i) cloud.points_[static_cast<std::size_t>(i)] = points.col(i);
  return cloud;
}

o3r::ICPConvergenceCriteria criteria(const Settings& s) {
  return o3r::ICPConvergenceCriteria(s.relative_rmse, s.relative_rmse, s.max_iterations);
}

Eigen::Matrix4d point_to_plane(const o3g::PointCloud& source, o3g::PointCloud target, const Eigen::Matrix4d& initial,
                               const Settings& s) {
  target.EstimateNormals(o3g::KDTreeSearchParamKNN(s.normal_neighbors));
  return o3r::RegistrationICP(source, target, s.max_distance, initial, o3r::TransformationEstimationPointToPlane(),
                              criteria(s))
      .transformation_;
}

class Open3dTool final : public Tool {
 public:
  Open3dTool() { open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error); }
  const char* name() const override { return "Open3D"; }
  void set_clouds(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target) override {
    source_ = to_open3d(source);
    target_ = to_open3d(target);
  }
  Outcome align(Method method, const Eigen::Matrix4d& initial, const Settings& s) override {
    Outcome out;
    try {
      switch (method) {
        case Method::point_to_point:
          out.transform = o3r::RegistrationICP(source_, target_, s.max_distance, initial,
                                               o3r::TransformationEstimationPointToPoint(false), criteria(s))
                              .transformation_;
          break;
        case Method::point_to_plane: out.transform = point_to_plane(source_, target_, initial, s); break;
        case Method::generalized: {
          // Covariances from the same k neighbours as the other tools (Open3D
          // would otherwise estimate them with its default search).
          o3g::PointCloud src = source_, tgt = target_;
          src.EstimateCovariances(o3g::KDTreeSearchParamKNN(s.normal_neighbors));
          tgt.EstimateCovariances(o3g::KDTreeSearchParamKNN(s.normal_neighbors));
          out.transform = o3r::RegistrationGeneralizedICP(src, tgt, s.max_distance, initial,
                                                          o3r::TransformationEstimationForGeneralizedICP(),
                                                          criteria(s))
                              .transformation_;
          break;
        }
        case Method::global: out.transform = global(s); break;
      }
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    return out;
  }

 private:
  // Open3D's documented pipeline: voxel downsampling, radius normals and FPFH,
  // RANSAC over mutual nearest-feature matches with the edge-length and
  // distance checkers, then point-to-plane ICP on the full clouds.
  Eigen::Matrix4d global(const Settings& s) {
    auto src = source_.VoxelDownSample(s.voxel);
    auto tgt = target_.VoxelDownSample(s.voxel);
    src->EstimateNormals(o3g::KDTreeSearchParamRadius(s.normal_radius));
    tgt->EstimateNormals(o3g::KDTreeSearchParamRadius(s.normal_radius));
    auto src_features = o3r::ComputeFPFHFeature(*src, o3g::KDTreeSearchParamRadius(s.feature_radius));
    auto tgt_features = o3r::ComputeFPFHFeature(*tgt, o3g::KDTreeSearchParamRadius(s.feature_radius));
    open3d::utility::random::Seed(static_cast<int>(s.seed));
    o3r::CorrespondenceCheckerBasedOnEdgeLength edge_length(0.9);
    o3r::CorrespondenceCheckerBasedOnDistance distance(s.inlier_threshold);
    const std::vector<std::reference_wrapper<const o3r::CorrespondenceChecker>> checkers = {edge_length, distance};
    const o3r::RegistrationResult coarse = o3r::RegistrationRANSACBasedOnFeatureMatching(
        *src, *tgt, *src_features, *tgt_features, /*mutual_filter=*/true, s.inlier_threshold,
        o3r::TransformationEstimationPointToPoint(false), 3, checkers,
        o3r::RANSACConvergenceCriteria(s.ransac_iterations, 0.999));
    return point_to_plane(source_, target_, coarse.transformation_, s);
  }

  o3g::PointCloud source_, target_;
};

}  // namespace

std::unique_ptr<Tool> make_open3d_tool() { return std::make_unique<Open3dTool>(); }

}  // namespace bench_registration
}  // namespace rotkit
