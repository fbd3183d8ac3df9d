// Registration of two point clouds WITHOUT known correspondences: the rigid
// transform (R, t) that maps the source scan onto the target scan,
//     target ~ R * source + t,
// as every rotkit fit (fit_result.h). Local methods (ICP) need an initial
// guess near the answer; the global method needs none.
//
// Methods (the registry below; `rotkit register --method`):
//   point-to-point  Besl & McKay 1992: nearest neighbours, then the Kabsch step.
//   point-to-plane  Chen & Medioni 1992: minimise ((R s + t - q) . n_q)^2 with
//                   target normals n_q (PCA over k neighbours), linearised
//                   Gauss-Newton step per iteration (Low 2004).
//   generalized     Segal, Haehnel & Thrun, "Generalized-ICP", RSS 2009: the
//                   plane-to-plane Mahalanobis cost with per-point covariances
//                   from k neighbours, by a model of gicp_covariance_models():
//                   Segal's plane C = U diag(eps, 1, 1) U^T where the
//                   neighbourhood is planar and volumetric ones kept
//                   volumetric (the default), Segal's plane everywhere (as
//                   PCL), or the raw neighbourhood covariance (as Open3D's
//                   EstimateCovariances).
//   global          FPFH features (Rusu, Blodow & Beetz, ICRA 2009) matched
//                   between the clouds (mutual nearest neighbours in feature
//                   space), a robust fit of the putative matches (RANSAC or
//                   GNC-TLS, Yang et al. 2020), then ICP from that guess.
//
// Every iteration: correspondences from a KD-tree (nanoflann) within
// max_correspondence_distance; with overlap < 1 only the best `overlap`
// fraction of them is kept (trimmed ICP, Chetverikov et al. 2002); a robust
// loss from core reweights them (IRLS). Coarse to fine: one ICP run per entry
// of voxel_sizes, each starting from the previous answer.
//
// A second start (point-to-plane and generalized, on the first level): when
// fewer than 70% of the first answer's correspondences lie within two target
// point spacings, ICP starts again from the initial guess with point-to-point
// steps, refines with the method, and keeps whichever answer has more source
// points within those two spacings (icp.cpp, kSecondStartStride: the rule and
// its measurements). It widens the basin of large rotations (90 degrees).
//
// A robust refinement (point-to-plane and global, when `loss` is none, on the
// last level): once the least-squares iterations settle at an answer that
// passes the same tight-pair test, and more than 0.5% of the pairs lie beyond
// 4.685 robust sigmas of the plane residuals (1.4826 x their median: outliers
// or a partial overlap, not Gaussian noise), the iterations go on with
// Tukey's biweight at 4.685 sigma (icp.cpp, kRefineScale: the rule and its
// measurements). Least squares still decides the basin; the far pairs no
// longer bias the answer. A caller's own loss turns it off. Generalized ICP
// with the planarity model, at an answer that passes the tight-pair test,
// runs at most 3 last iterations with the neighbourhoods' measured
// covariances (the raw model: the surface as thick as its noise; icp.cpp,
// kGicpRawIterations); where its plane residuals have that tail, over the
// inlier pairs only: within two target point spacings, weighted by Tukey's
// biweight of the plane residual at 4.685 robust sigmas.
//
// Frames and tangents: the result's covariance is 6x6 over the RIGHT
// perturbation of the transform, xi = (e, d):
//     R_true = R * exp(e),   t_true = t + R * d
// (e, d in the source frame; the same right tangent as every rotkit
// covariance, docs/conventions.md), in rad^2, rad*unit, unit^2.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/point_cloud.h"
#include "rotkit/core/robust_loss.h"

namespace rotkit {
namespace estimate {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The cloud type shared with data's readers (core/point_cloud.h).
using rotkit::PointCloud;

enum class RegistrationMethod { point_to_point, point_to_plane, generalized, global };

/// "point-to-point", "point-to-plane", "generalized", "global".
const char* to_string(RegistrationMethod method);

/// The per-point covariances of generalized ICP (gicp_covariance_models()).
///   planarity  Segal's plane for a planar neighbourhood (l1 < 0.2 l2 of its
///              covariance's eigenvalues) or one no larger than the cloud's
///              median (l3 <= median l3); a larger volumetric one (an
///              outlier's) keeps its own covariance in units of that median,
///              so it pulls weakly in every direction.
///   plane      Segal et al. 2009 everywhere: C = U diag(eps, 1, 1) U^T from
///              the normal (a cloud's own normals when it has them), eps = 1e-3.
///   raw        the neighbourhood's covariance, eigenvalues floored at
///              eps x the largest (and the largest at eps x the median).
/// Measured over the benchmark's basin of convergence (bench/registration,
/// 30 random axes, 3000 points): with 15% outliers at 60 degrees planarity
/// recovered 29 of 30, plane 10, raw 28 (Open3D, raw covariances, 28); with
/// partial overlap at 30 degrees planarity and plane 30, raw 0 (as Open3D);
/// without outliers planarity matched plane at every angle. planarity and raw
/// use the neighbourhoods of the points (not given normals).
enum class GicpCovariance { planarity, plane, raw };

/// The robust fit of the putative feature matches of the global method.
enum class GlobalFit { ransac, gnc_tls };

struct RegistrationOptions {
  RegistrationMethod method = RegistrationMethod::point_to_point;

  /// Initial guess of the local methods (ignored by the global method's
  /// coarse stage; its ICP stage starts from the coarse answer).
  Eigen::Matrix3d initial_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d initial_translation = Eigen::Vector3d::Zero();

  /// Coarse to fine: voxel sizes (descending, > 0) in the units of the data;
  /// one ICP run per size on voxel-downsampled clouds (centroid per voxel).
  /// Empty: one run on the clouds as given.
  std::vector<double> voxel_sizes;
  /// Pairs farther apart than this are not correspondences. 0 = automatic:
  /// 3 x the current voxel size, or, without voxels, 5% of the target's
  /// bounding-box diagonal (reported in RegistrationResult).
  double max_correspondence_distance = 0.0;
  /// IRLS weights of the correspondences (LossKind::none: least squares).
  RobustLoss loss;
  /// Trimmed ICP: the fraction in (0, 1] of the correspondences kept in each
  /// iteration, the closest ones (the expected overlap of the scans):
  /// ceil(overlap x N) of the level's N source points, Chetverikov's xi,
  /// among those within max_correspondence_distance.
  double overlap = 1.0;
  /// Per ICP run (per voxel level).
  int max_iterations = 50;
  /// false: rotation only about the origin (t stays at initial_translation).
  bool estimate_translation = true;

  /// Convergence of an ICP run: the update's rotation angle (rad) and
  /// translation (units of the data) both below these, or the relative
  /// change of the inlier RMSE below relative_rmse.
  double rotation_tolerance = 1e-7;
  double translation_tolerance = 1e-7;
  double relative_rmse = 1e-7;

  /// Neighbours of the PCA normals and of the generalized-ICP covariances
  /// (the target's own normals are used for point-to-plane when it has them,
  /// else they are estimated per level).
  int normal_neighbors = 20;
  /// Generalized ICP's per-point covariance model (GicpCovariance).
  GicpCovariance gicp_covariance = GicpCovariance::planarity;

  /// Global method: FPFH radius (0 = 5 x the coarsest voxel size, or 5% of
  /// the diagonal); the radius of the features' normals (estimate_normals'
  /// max_radius over the normal_neighbors nearest; 0 = those neighbours
  /// alone; unused when both clouds bring normals); the robust fit of the
  /// matches, its inlier threshold (0 = 1.5 x voxel) and RANSAC budget and
  /// seed (runs are repeatable).
  double feature_radius = 0.0;
  double feature_normal_radius = 0.0;
  GlobalFit global_fit = GlobalFit::ransac;
  double global_inlier_threshold = 0.0;
  int global_max_iterations = 100000;
  unsigned seed = 12345;
  /// RANSAC stops early once the chance of having drawn at least one
  /// all-inlier sample reaches this (Fischler & Bolles 1981), in (0, 1).
  double global_confidence = 0.999;

  /// The degeneracy report's relative eigenvalue threshold (DegeneracyReport).
  /// 1e-2: PCA normals on a curved surface are tilted by their neighbourhood's
  /// skew (~ (radius of the neighbourhood / radius of curvature)^2 in the
  /// eigenvalue ratio: measured 3e-4..6e-4 on a sphere and a cylinder of
  /// 3000 points), while constrained shapes (a box, a bumpy surface, a
  /// blob) give >= 4e-2: 1e-2 separates them with margin on both sides.
  double degeneracy_threshold = 1e-2;

  /// Worker threads (0 = every hardware thread). Results do not depend on it.
  int threads = 0;
};

/// Directions the geometry does not constrain: eigen-decomposition of the
/// final 6x6 Gauss-Newton Hessian (in the tangent of the header). An
/// eigenvalue below `relative_threshold` x the largest (after scaling the
/// translation block by the cloud's RMS radius, so that the test does not
/// depend on units) marks an unconstrained direction: a plane leaves two
/// translations and one rotation free, a cylinder its axis translation and
/// rotation, a sphere all three rotations.
struct DegeneracyReport {
  Vector6d eigenvalues = Vector6d::Zero();   ///< ascending, scaled as above
  Matrix6d eigenvectors = Matrix6d::Zero();  ///< columns, (e, d) order
  double relative_threshold = 1e-2;  ///< RegistrationOptions::degeneracy_threshold
  bool degenerate = false;
  /// One line per free direction, e.g. "translation along (0, 0, 1)",
  /// "rotation about (0, 0, 1) through (0, 0.5, 0)"; empty when the transform
  /// is constrained.
  std::vector<std::string> free_directions;

  // How the report is computed (additions to the skeleton):
  // - the Hessian is the point-to-plane one at the answer for EVERY method,
  //   sum w J^T J with J = n^T R [-[s]x, I] over the kept correspondences and
  //   the target's normals (the constraints of the geometry itself; a
  //   point-to-point Hessian with frozen correspondences is never singular);
  // - it is expressed about `center` (the kept source points' centroid, so
  //   that a rotation about the object is not mixed with a translation) with
  //   the translation in units of `radius` (their RMS distance to it): the
  //   eigenvectors are in (e, d' / radius) with d' = d - center x e;
  // - estimate_translation = false: only the 3x3 rotation block about the
  //   origin is analysed (the translation block is set to its largest
  //   eigenvalue: a fixed translation is never free);
  // - the free eigenspace is split into rotations and translations (an SVD
  //   of its rotation rows) and each part given the basis nearest the
  //   coordinate axes, so that a plane z = 0 reads "translation along
  //   (1, 0, 0)", "translation along (0, 1, 0)", "rotation about (0, 0, 1)".
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 1.0;
  /// The free directions as vectors, in the source frame: unit translations,
  /// unit rotation axes and one point on each axis (parallel to the axes).
  std::vector<Eigen::Vector3d> free_translations;
  std::vector<Eigen::Vector3d> free_rotation_axes;
  std::vector<Eigen::Vector3d> free_rotation_points;
  /// The slide along each free rotation axis per radian of turn (data units;
  /// 0 for a pure rotation, non-zero for a screw motion such as a thread's).
  std::vector<double> free_rotation_pitches;
};

struct RegistrationResult {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Quaterniond quaternion = Eigen::Quaterniond::Identity();  ///< canonical, w >= 0
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  /// Share of the source points (of the finest level) with a correspondence
  /// within max_correspondence_distance at the answer (Open3D's fitness).
  double fitness = 0.0;
  /// RMS distance over those correspondences (Open3D's inlier_rmse).
  double inlier_rmse = 0.0;
  std::size_t correspondences = 0;
  /// The distance actually used at the finest level (automatic or given).
  double max_correspondence_distance = 0.0;

  int iterations = 0;      ///< summed over the levels (and both starts where the second ran)
  bool converged = false;  ///< the finest level met its tolerance
  /// The Gauss-Newton Hessian's inverse times the residual variance, in the
  /// header's right tangent; has_covariance false when it is singular.
  /// sigma^2 = sum w r^2 / (sum w - 6) over the kept correspondences (w the
  /// IRLS weights; 3 parameters when estimate_translation is false, and then
  /// only the rotation block is non-zero). Point-to-point and point-to-plane
  /// use the point-to-plane Hessian and residuals (see DegeneracyReport),
  /// generalized its own Mahalanobis Hessian J^T M J, r^T M r (M scaled so
  /// that r^T M r is the squared distance along a shared normal). Trimming
  /// makes sigma^2 somewhat optimistic (the largest residuals are dropped).
  bool has_covariance = false;
  Matrix6d covariance = Matrix6d::Zero();
  DegeneracyReport degeneracy;

  /// Global method: the coarse alignment before ICP and its support.
  bool has_coarse = false;
  Eigen::Matrix3d coarse_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d coarse_translation = Eigen::Vector3d::Zero();
  std::size_t feature_matches = 0;  ///< putative matches
  std::size_t coarse_inliers = 0;   ///< matches the coarse fit kept
  double coarse_voxel_size = 0.0;   ///< the voxel size of the features (automatic or the coarsest given)

  const char* method = "";
  /// The robust refinement that ran after least squares, in words (empty
  /// when none): "tukey biweight at SCALE (4.685 robust sigmas of the plane
  /// residuals): outliers or partial overlap" (point-to-plane, global), or
  /// "N last iterations on the neighbourhoods' measured covariances" (generalized;
  /// followed by ", over the inlier pairs (...)" where the residuals have a tail).
  /// The answer is then that refinement's, not least squares'.
  std::string refinement;
  /// What to be wary of, in words (e.g. "did not converge in 50 iterations",
  /// "fitness 0.12: little overlap"); empty when nothing.
  std::vector<std::string> warnings;
};

/// Registers `source` onto `target` with options.method. Throws InvalidInput
/// for empty clouds, NaN/Inf coordinates, bad options (naming the field);
/// DegenerateInput when fewer than 3 correspondences are found.
RegistrationResult register_point_clouds(const PointCloud& source, const PointCloud& target,
                                         const RegistrationOptions& options = {});

// ---- building blocks (also used by the benchmark and Python) ----

/// Centroid of the points of every occupied voxel of edge `voxel_size`
/// (normals averaged and renormalised when present). Order: by voxel key
/// (cells counted from the bounding box's lower corner, lexicographic x, y,
/// z), so the output does not depend on the input's order. Throws
/// InvalidInput for a voxel_size that is not finite and > 0 (or so small
/// that the cell indices would not be exact), a non-finite point, or a
/// normals count that differs from the points'.
PointCloud voxel_downsample(const PointCloud& cloud, double voxel_size);

/// Unit normals by PCA over the k nearest neighbours (the eigenvector of
/// the smallest eigenvalue of their covariance), oriented towards
/// `viewpoint` (Rusu 2009, as PCL and Open3D do). With max_radius > 0 only
/// the neighbours among those k within max_radius count (Open3D's hybrid
/// search, KDTreeSearchParamHybrid): a neighbourhood cannot reach across a
/// gap or round an edge. A point whose neighbours are fewer than 3,
/// collinear or coincident gets the zero vector. Throws InvalidInput for
/// neighbors < 3, fewer than 3 points, a non-finite point or viewpoint,
/// threads < 0 or a negative or non-finite max_radius. The answer does not
/// depend on `threads`.
Eigen::Matrix3Xd estimate_normals(const Eigen::Matrix3Xd& points, int neighbors,
                                  const Eigen::Vector3d& viewpoint = Eigen::Vector3d::Zero(), int threads = 0,
                                  double max_radius = 0.0);

/// FPFH descriptors (33 bins, Rusu et al. 2009), one column per point,
/// over neighbours within `radius`; needs normals.
Eigen::Matrix<double, 33, Eigen::Dynamic> fpfh_features(const PointCloud& cloud, double radius, int threads = 0);

/// One registration method: its name (the CLI's --method), a summary, and
/// whether it needs normals on the target (estimated when absent).
struct RegistrationMethodInfo {
  const char* name;
  const char* summary;
  RegistrationMethod method;
  bool needs_initial_guess;
};

/// One covariance model of generalized ICP: its name (the CLI's
/// --gicp-covariance) and a summary for help texts.
struct GicpCovarianceInfo {
  const char* name;
  const char* summary;
  GicpCovariance model;
};

/// The covariance models, the default (RegistrationOptions) first.
const std::vector<GicpCovarianceInfo>& gicp_covariance_models();
/// The entry called `name`; InvalidInput naming the accepted ones otherwise.
const GicpCovarianceInfo& gicp_covariance_model(const std::string& name);
/// "planarity", "plane", "raw".
const char* to_string(GicpCovariance model);

/// The registry of methods, in the order of help texts.
const std::vector<RegistrationMethodInfo>& registration_methods();
/// The entry called `name`; InvalidInput naming the accepted ones otherwise.
const RegistrationMethodInfo& registration_method(const std::string& name);

}  // namespace estimate
}  // namespace rotkit
