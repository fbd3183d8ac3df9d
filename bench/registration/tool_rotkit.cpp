// rotkit::estimate's register_point_clouds as a tool of the registration
// benchmark (tools.h). The shared settings map one to one onto
// RegistrationOptions (registration.h): max_correspondence_distance,
// max_iterations, relative_rmse, rotation_tolerance, translation_tolerance,
// normal_neighbors, threads; rotkit's own: overlap, gicp_covariance.
#include <exception>

#include "rotkit/estimate/registration.h"
#include "tools.h"

namespace rotkit {
namespace bench_registration {

namespace {

namespace est = rotkit::estimate;

est::RegistrationOptions options_of(const Settings& s, const Eigen::Matrix4d& initial) {
  est::RegistrationOptions o;
  o.initial_rotation = initial.topLeftCorner<3, 3>();
  o.initial_translation = initial.topRightCorner<3, 1>();
  o.max_correspondence_distance = s.max_distance;
  o.max_iterations = s.max_iterations;
  o.relative_rmse = s.relative_rmse;
  o.rotation_tolerance = s.rotation_tolerance;
  o.translation_tolerance = s.translation_tolerance;
  o.normal_neighbors = s.normal_neighbors;
  o.threads = s.threads;
  o.overlap = s.overlap;
  o.seed = s.seed;
  if (!s.gicp_covariance.empty()) o.gicp_covariance = est::gicp_covariance_model(s.gicp_covariance).model;
  return o;
}

Eigen::Matrix4d transform_of(const est::RegistrationResult& r) {
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t.topLeftCorner<3, 3>() = r.rotation;
  t.topRightCorner<3, 1>() = r.translation;
  return t;
}

class RotkitTool final : public Tool {
 public:
  const char* name() const override { return "rotkit"; }
  void set_clouds(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target) override {
    source_.points = source;
    target_.points = target;
  }
  Outcome align(Method method, const Eigen::Matrix4d& initial, const Settings& s) override {
    Outcome out;
    try {
      est::RegistrationOptions o = options_of(s, initial);
      switch (method) {
        case Method::point_to_point: o.method = est::RegistrationMethod::point_to_point; break;
        case Method::point_to_plane: o.method = est::RegistrationMethod::point_to_plane; break;
        case Method::generalized: o.method = est::RegistrationMethod::generalized; break;
        case Method::global:
          // The peers' pipeline: features and the robust fit on the voxel
          // grid (rotkit's global method then refines on that grid), then
          // point-to-plane ICP on the full clouds, as the peers finish.
          o.method = est::RegistrationMethod::global;
          o.voxel_sizes = {s.voxel};
          o.feature_normal_radius = s.normal_radius;
          o.feature_radius = s.feature_radius;
          o.global_inlier_threshold = s.inlier_threshold;
          o.global_max_iterations = s.ransac_iterations;
          break;
      }
      est::RegistrationResult r = est::register_point_clouds(source_, target_, o);
      if (method == Method::global) {
        const int coarse_iterations = r.iterations;
        est::RegistrationOptions fine = options_of(s, transform_of(r));
        fine.method = est::RegistrationMethod::point_to_plane;
        r = est::register_point_clouds(source_, target_, fine);
        r.iterations += coarse_iterations;
      }
      out.transform = transform_of(r);
      out.iterations = r.iterations;
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    return out;
  }

 private:
  est::PointCloud source_, target_;
};

}  // namespace

std::unique_ptr<Tool> make_rotkit_tool() { return std::make_unique<RotkitTool>(); }

}  // namespace bench_registration
}  // namespace rotkit
