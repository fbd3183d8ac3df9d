// registration.h: the method registry, input validation and the dispatcher.
#include <cmath>
#include <string>

#include "detail.h"
#include "icp_detail.h"
#include "rotkit/core/error.h"
#include "rotkit/core/registry.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace estimate {

const char* to_string(RegistrationMethod method) {
  switch (method) {
    case RegistrationMethod::point_to_point: return "point-to-point";
    case RegistrationMethod::point_to_plane: return "point-to-plane";
    case RegistrationMethod::generalized: return "generalized";
    case RegistrationMethod::global: return "global";
  }
  return "?";
}

const std::vector<RegistrationMethodInfo>& registration_methods() {
  static const std::vector<RegistrationMethodInfo> table = {
      {"point-to-point", "ICP with the Kabsch step (Besl & McKay 1992); needs an initial guess",
       RegistrationMethod::point_to_point, true},
      {"point-to-plane", "ICP on the target's tangent planes (Chen & Medioni 1992); needs an initial guess",
       RegistrationMethod::point_to_plane, true},
      {"generalized", "generalized ICP, plane-to-plane (Segal et al. 2009); needs an initial guess",
       RegistrationMethod::generalized, true},
      {"global", "FPFH feature matches, robust fit, then ICP: no initial guess (Rusu et al. 2009)",
       RegistrationMethod::global, false},
  };
  return table;
}

const RegistrationMethodInfo& registration_method(const std::string& name) {
  return lookup_in_registry(registration_methods(), name, "registration method");
}

const char* to_string(GicpCovariance model) {
  switch (model) {
    case GicpCovariance::plane: return "plane";
    case GicpCovariance::planarity: return "planarity";
    case GicpCovariance::raw: return "raw";
  }
  return "?";
}

const std::vector<GicpCovarianceInfo>& gicp_covariance_models() {
  static const std::vector<GicpCovarianceInfo> table = {
      {"planarity",
       "planar neighbourhoods regularised to a plane (Segal et al. 2009), larger volumetric ones (outliers') "
       "kept volumetric: they pull weakly",
       GicpCovariance::planarity},
      {"plane", "every neighbourhood regularised to a plane, C = U diag(eps, 1, 1) U^T (Segal et al. 2009, as PCL)",
       GicpCovariance::plane},
      {"raw",
       "the neighbourhood's own covariance, eigenvalues floored (as Open3D's EstimateCovariances); loses partial "
       "overlap",
       GicpCovariance::raw},
  };
  return table;
}

const GicpCovarianceInfo& gicp_covariance_model(const std::string& name) {
  return lookup_in_registry(gicp_covariance_models(), name, "generalized-ICP covariance model");
}

namespace {

void check_cloud(const PointCloud& cloud, const char* which) {
  if (cloud.points.cols() == 0) throw InvalidInput(std::string("register: the ") + which + " cloud is empty");
  if (cloud.has_normals() && cloud.normals.cols() != cloud.points.cols())
    throw InvalidInput(std::string("register: the ") + which + " cloud has " + std::to_string(cloud.normals.cols()) +
                       " normals for " + std::to_string(cloud.points.cols()) + " points");
  for (Eigen::Index i = 0; i < cloud.points.cols(); ++i) {
    if (!cloud.points.col(i).allFinite())
      throw InvalidInput(std::string("register: point ") + std::to_string(i) + " of the " + which +
                         " cloud is not finite");
    if (cloud.has_normals() && !cloud.normals.col(i).allFinite())
      throw InvalidInput(std::string("register: normal ") + std::to_string(i) + " of the " + which +
                         " cloud is not finite");
  }
}

void check_options(const RegistrationOptions& o) {
  auto bad = [](const char* field, const std::string& why) {
    throw InvalidInput(std::string("register: ") + field + " " + why);
  };
  if (!o.initial_rotation.allFinite() || !is_rotation(o.initial_rotation))
    bad("initial_rotation", "is not a rotation matrix");
  if (!o.initial_translation.allFinite()) bad("initial_translation", "is not finite");
  double previous = HUGE_VAL;
  for (double v : o.voxel_sizes) {
    if (!(v > 0.0) || !std::isfinite(v)) bad("voxel_sizes", "must be finite and > 0, got " + format_number(v));
    if (!(v < previous)) bad("voxel_sizes", "must be in descending order (coarse to fine)");
    previous = v;
  }
  if (!(o.max_correspondence_distance >= 0.0) || !std::isfinite(o.max_correspondence_distance))
    bad("max_correspondence_distance", "must be finite and >= 0 (0 = automatic)");
  check_robust_loss(o.loss, "register");
  if (!(o.overlap > 0.0 && o.overlap <= 1.0)) bad("overlap", "must be in (0, 1], got " + format_number(o.overlap));
  if (o.max_iterations < 1) bad("max_iterations", "must be >= 1");
  if (!(o.rotation_tolerance >= 0.0) || !(o.translation_tolerance >= 0.0) || !(o.relative_rmse >= 0.0))
    bad("tolerances", "must be >= 0");
  if (o.normal_neighbors < 3) bad("normal_neighbors", "must be >= 3");
  if (o.gicp_covariance != GicpCovariance::plane && o.gicp_covariance != GicpCovariance::raw &&
      o.gicp_covariance != GicpCovariance::planarity)
    bad("gicp_covariance", "is not a model of gicp_covariance_models()");
  if (!(o.degeneracy_threshold > 0.0 && o.degeneracy_threshold < 1.0))
    bad("degeneracy_threshold", "must be in (0, 1), got " + format_number(o.degeneracy_threshold));
  if (!(o.feature_radius >= 0.0) || !std::isfinite(o.feature_radius)) bad("feature_radius", "must be finite and >= 0");
  if (!(o.feature_normal_radius >= 0.0) || !std::isfinite(o.feature_normal_radius))
    bad("feature_normal_radius", "must be finite and >= 0");
  if (!(o.global_inlier_threshold >= 0.0) || !std::isfinite(o.global_inlier_threshold))
    bad("global_inlier_threshold", "must be finite and >= 0");
  if (o.global_max_iterations < 1) bad("global_max_iterations", "must be >= 1");
  if (o.threads < 0) bad("threads", "must be >= 0 (0 = every hardware thread)");
}

}  // namespace

namespace {

RegistrationResult register_clouds(const PointCloud& source, const PointCloud& target,
                                   const RegistrationOptions& options) {
  if (options.method != RegistrationMethod::global) {
    RegistrationResult result = registration::icp(source, target, options);
    result.method = to_string(options.method);
    return result;
  }
  // Global: coarse alignment from features, then point-to-plane ICP from it,
  // coarse to fine from the features' voxel size down (as Open3D's pipeline).
  const registration::CoarseAlignment coarse = registration::global_coarse_alignment(source, target, options);
  if (!coarse.found)
    throw DegenerateInput("register: global registration found no consistent feature matches (" +
                          std::to_string(coarse.matches) + " putative, " + std::to_string(coarse.inliers) +
                          " consistent); give an initial guess and a local method");
  RegistrationOptions local = options;
  local.method = RegistrationMethod::point_to_plane;
  local.initial_rotation = coarse.rotation;
  local.initial_translation = coarse.translation;
  // No levels given: ICP at the features' voxel size. (Refining on the
  // clouds as given afterwards, gated at one voxel, was tried: on the bunny
  // scans it moved the answer 1.7 degrees from point-to-plane's and did not
  // always converge in 50 iterations, so the caller chooses finer levels.)
  if (local.voxel_sizes.empty() && coarse.voxel_size > 0.0) local.voxel_sizes = {coarse.voxel_size};
  RegistrationResult result = registration::icp(source, target, local);
  result.method = to_string(RegistrationMethod::global);
  result.has_coarse = true;
  result.coarse_rotation = coarse.rotation;
  result.coarse_translation = coarse.translation;
  result.feature_matches = coarse.matches;
  result.coarse_inliers = coarse.inliers;
  result.coarse_voxel_size = coarse.voxel_size;
  result.warnings.insert(result.warnings.begin(), coarse.warnings.begin(), coarse.warnings.end());
  return result;
}

/// The centre of the cloud's bounding box: the origin of its centred copy
/// (halves added, so that coordinates near the largest double do not overflow).
Eigen::Vector3d box_center(const PointCloud& cloud) {
  return 0.5 * cloud.points.rowwise().minCoeff() + 0.5 * cloud.points.rowwise().maxCoeff();
}

/// Moves a result of the centred clouds (source - c_s onto target - c_t)
/// back to the clouds as given. With t' the centred translation,
///   target = R source + t,  t = t' + c_t - R c_s  (R unchanged),
/// and the right perturbation (R exp(e), t + R d) of the given frame is
/// d = d' + c_s x e of the centred one's: covariance J C' J^T with
/// J = [[I, 0], [hat(c_s), I]]. The degeneracy report is about the kept
/// source points' centroid (invariant), so its centre and axis points move
/// by c_s and its words are written again.
void uncenter(const Eigen::Vector3d& c_s, const Eigen::Vector3d& c_t, RegistrationResult* r) {
  r->translation += c_t - r->rotation * c_s;
  if (r->has_coarse) r->coarse_translation += c_t - r->coarse_rotation * c_s;
  Matrix6d j = Matrix6d::Identity();
  j.block<3, 3>(3, 0) = so3::hat(c_s);
  r->covariance = (j * r->covariance * j.transpose()).eval();
  r->covariance = 0.5 * (r->covariance + r->covariance.transpose()).eval();
  DegeneracyReport& d = r->degeneracy;
  const std::string before = registration::degeneracy_warning(d);
  d.center += c_s;
  for (Eigen::Vector3d& p : d.free_rotation_points) p += c_s;
  registration::describe_free_directions(&d);
  for (std::string& w : r->warnings)
    if (w == before) w = registration::degeneracy_warning(d);
}

}  // namespace

RegistrationResult register_point_clouds(const PointCloud& source, const PointCloud& target,
                                         const RegistrationOptions& options) {
  check_cloud(source, "source");
  check_cloud(target, "target");
  check_options(options);
  // Every method runs on copies of the clouds centred on their bounding
  // boxes. Far from the origin (georeferenced scans: x ~ 5e5, y ~ 5e6 m in
  // UTM) the Gauss-Newton Hessian about the origin has rotation entries
  // ~|p|^2 that swamp a local scan's structure (a 0.1 m scan at 5e6 m
  // keeps none of it in double precision), and point-to-plane, generalized
  // and global registration found no correspondences at all. Centred, the
  // answer is the same transform moved back exactly (uncenter); rotation
  // only (a fixed translation, rotation about the origin) keeps the frame.
  if (!options.estimate_translation) return register_clouds(source, target, options);
  const Eigen::Vector3d c_s = box_center(source), c_t = box_center(target);
  if (c_s.isZero(0.0) && c_t.isZero(0.0)) return register_clouds(source, target, options);
  PointCloud s = source, t = target;
  s.points.colwise() -= c_s;
  t.points.colwise() -= c_t;
  RegistrationOptions centred = options;
  // target - c_t = R (source - c_s) + t'  with  t' = t + R c_s - c_t.
  centred.initial_translation = options.initial_translation + options.initial_rotation * c_s - c_t;
  RegistrationResult result = register_clouds(s, t, centred);
  uncenter(c_s, c_t, &result);
  return result;
}

}  // namespace estimate
}  // namespace rotkit
