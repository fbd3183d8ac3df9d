// The registration benchmark's tools behind one interface, so that rotkit,
// PCL and Open3D run in one process on the same clouds, from the same initial
// guess, with the same settings (bench/registration/registration_bench.cpp).
// Each peer lives in a translation unit of its own (tool_pcl.cpp,
// tool_open3d.cpp), compiled only when CMake finds the library.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

namespace rotkit {
namespace bench_registration {

enum class Method { point_to_point, point_to_plane, generalized, global };

/// The settings every tool is given (mapped onto each API in its file; the
/// report's "Settings" section says where an API cannot match them).
struct Settings {
  double max_distance = 0.1;         ///< correspondences farther apart are dropped
  int max_iterations = 50;           ///< per ICP run
  double relative_rmse = 1e-6;       ///< stop when the RMSE changes by less (relative)
  double rotation_tolerance = 1e-6;  ///< stop when the update turns by less (rad) ...
  double translation_tolerance = 1e-6;  ///< ... and moves by less (units of the data)
  int normal_neighbors = 20;         ///< k of the PCA normals / GICP covariances
  int threads = 1;
  /// rotkit only (trimmed ICP, registration.h): the share of correspondences
  /// kept per iteration. The peers have no such option: rows using it run rotkit alone.
  double overlap = 1.0;
  /// rotkit only: generalized ICP's covariance model (a name of
  /// estimate::gicp_covariance_models(); empty: the library's default).
  std::string gicp_covariance;
  // Global registration: downsampling, FPFH, RANSAC over the feature matches,
  // then point-to-plane ICP on the full clouds with max_distance.
  double voxel = 0.05;
  double normal_radius = 0.1;       ///< normals for the features (2 x voxel)
  double feature_radius = 0.25;     ///< FPFH support (5 x voxel)
  double inlier_threshold = 0.075;  ///< RANSAC inlier distance (1.5 x voxel)
  int ransac_iterations = 5000;  ///< PCL runs them all; Open3D and rotkit may stop early
  unsigned seed = 12345;
};

struct Outcome {
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();  ///< target ~ R * source + t
  int iterations = -1;  ///< -1: the API does not report it
  std::string error;    ///< non-empty: the tool threw or refused
};

class Tool {
 public:
  virtual ~Tool() = default;
  virtual const char* name() const = 0;
  /// Untimed: the clouds converted to the tool's own types.
  virtual void set_clouds(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target) = 0;
  /// Timed: everything from the converted clouds to the answer (KD-trees,
  /// normals or covariances, features, the iterations).
  virtual Outcome align(Method method, const Eigen::Matrix4d& initial, const Settings& settings) = 0;
};

std::unique_ptr<Tool> make_rotkit_tool();
#ifdef ROTKIT_BENCH_HAVE_PCL
std::unique_ptr<Tool> make_pcl_tool();
#endif
#ifdef ROTKIT_BENCH_HAVE_OPEN3D
std::unique_ptr<Tool> make_open3d_tool();
#endif

}  // namespace bench_registration
}  // namespace rotkit
