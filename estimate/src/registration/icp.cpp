// The local ICP engine of registration.h: point-to-point (Besl & McKay 1992,
// the Kabsch step), point-to-plane (Chen & Medioni 1992, Gauss-Newton as Low
// 2004) and generalized ICP (Segal, Haehnel & Thrun 2009), with a
// correspondence gate, trimming (Chetverikov et al. 2002), IRLS robust
// weights and coarse-to-fine voxel levels.
//
// Cost per iteration: one nearest-neighbour query per source point in a
// KD-tree built once per level on the target (bounded by the gate, so far
// points are cheap), then one linear pass. Both passes run over fixed blocks
// of kBlock points whose partial sums are reduced in block order: the answer
// does not depend on the thread count. Every buffer is sized once per level.
//
// Tangent: every Gauss-Newton step is in the header's right perturbation
// xi = (e, d): R <- R exp(e), t <- t + R d. With s a source point, the moved
// point R exp(e) s + t + R d has derivative R [-[s]x, I], so in the SOURCE
// frame (rotating residuals by R^T, which leaves every cost unchanged):
//   point-to-plane  r = n.(R s + t - q),  a = R^T n:  J = [(s x a)^T, a^T]
//   generalized     r' = R^T (q - R s - t):          J' = [[s]x, -I]
// and the step solves H xi = -g, H = sum w J^T M J, g = sum w J^T M r.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "icp_detail.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace estimate {
namespace registration {

namespace {

/// Points per block of the parallel passes (fixed, so that the partial sums
/// and their reduction order depend only on the cloud).
constexpr std::size_t kBlock = 256;
/// Segal et al.'s regularisation: C = U diag(eps, 1, 1) U^T, U's first column the normal.
constexpr double kGicpEpsilon = 1e-3;
constexpr std::uint32_t kNoMatch = std::numeric_limits<std::uint32_t>::max();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// Partial sums of one block of source points.
struct BlockSums {
  // the search
  std::size_t gated = 0;  ///< correspondences within the gate
  double gated_d2 = 0.0;  ///< their summed squared distances
  // the kept (trimmed) correspondences
  std::size_t kept = 0;
  double kept_d2 = 0.0;
  double weight = 0.0;         ///< sum w
  double weighted_cost = 0.0;  ///< sum w r^T M r
  double robust_cost = 0.0;    ///< sum rho(r^T M r)
  // Gauss-Newton
  Matrix6d hessian;
  Vector6d gradient;
  // Kabsch: moments about the level's reference points s0, q0
  Eigen::Matrix3d cross;  ///< sum w (q - q0)(s - s0)^T
  Eigen::Vector3d sum_source, sum_target;
  // the final pass: the point-to-plane Hessian, the source spread
  Matrix6d plane_hessian;
  double plane_cost = 0.0;
  double plane_weight = 0.0;     ///< sum w over the report's pairs (x stride)
  std::size_t plane_count = 0;  ///< the report's pairs (x stride)
  Eigen::Vector3d spread_sum;   ///< sum (s - s0)
  double source_squares = 0.0;  ///< sum |s - s0|^2

  void clear_accumulation() {
    kept = 0;
    kept_d2 = weight = weighted_cost = robust_cost = plane_cost = plane_weight = source_squares = 0.0;
    plane_count = 0;
    hessian.setZero();
    gradient.setZero();
    cross.setZero();
    sum_source.setZero();
    sum_target.setZero();
    plane_hessian.setZero();
    spread_sum.setZero();
  }
};

/// Normalises given normals (a zero normal stays zero: no constraint there).
Eigen::Matrix3Xd unit_normals(const Eigen::Matrix3Xd& normals) {
  Eigen::Matrix3Xd out = normals;
  for (Eigen::Index i = 0; i < out.cols(); ++i) {
    const double length = out.col(i).norm();
    out.col(i) = length > 0.0 ? Eigen::Vector3d(out.col(i) / length) : Eigen::Vector3d::Zero();
  }
  return out;
}

Eigen::Matrix3Xd permuted(const Eigen::Matrix3Xd& points, const std::vector<std::uint32_t>& order) {
  Eigen::Matrix3Xd out(3, points.cols());
  for (std::size_t k = 0; k < order.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = points.col(order[k]);
  return out;
}

Eigen::Matrix3d orthonormalized(const Eigen::Matrix3d& r) {
  return so3::quat_from_matrix(r).normalized().toRotationMatrix();
}

/// Each neighbourhood covariance's eigenvalues l1 <= l2 <= l3 (clamped at 0;
/// all 0 where the decomposition is not finite) and eigenvectors, and the
/// positive l3 of the cloud (for its median).
struct NeighbourhoodShapes {
  std::vector<Eigen::Vector3d> values;
  std::vector<Eigen::Matrix3d> vectors;
  std::vector<double> largest;
};

NeighbourhoodShapes neighbourhood_shapes(const std::vector<Eigen::Matrix3d>& raw) {
  const std::size_t n = raw.size();
  NeighbourhoodShapes shapes;
  shapes.values.resize(n);
  shapes.vectors.resize(n);
  shapes.largest.reserve(n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  for (std::size_t i = 0; i < n; ++i) {
    eigen.computeDirect(raw[i]);
    shapes.values[i] = eigen.eigenvalues().cwiseMax(0.0);
    shapes.vectors[i] = eigen.eigenvectors();
    if (!shapes.values[i].allFinite() || !shapes.vectors[i].allFinite()) shapes.values[i].setZero();
    if (shapes.values[i](2) > 0.0) shapes.largest.push_back(shapes.values[i](2));
  }
  return shapes;
}

/// The raw model's covariances (Open3D's EstimateCovariances): each
/// neighbourhood's own C = U diag(l1, l2, l3) U^T, so that a surface point
/// pulls along its normal while a scattered neighbourhood (an outlier's,
/// spread in every direction over a large volume) pulls weakly in all of
/// them: its information C^-1 is small. Floors keep it invertible without
/// changing that: l1, l2 >= kGicpEpsilon x l3 (Segal's ratio: a flat
/// neighbourhood is a plane of thickness eps, not a singular one), and l3 >=
/// kGicpEpsilon x the cloud's median l3 (a cluster of near-coincident points
/// does not get an information thousands of times the typical one); a
/// neighbourhood with no spread at all (fewer than 3 points, or coincident)
/// gets the isotropic median l3 I. With `kappa` given: 2 x the median floored
/// l1, the information's scale that makes r^T M r the squared distance along a
/// shared normal for a typical pair (data units, as the plane model's: the
/// loss scale and the gate's cost keep their meaning; a constant scale does
/// not move the minimum).
std::vector<Eigen::Matrix3d> floored_covariances(const std::vector<Eigen::Matrix3d>& raw, double* kappa) {
  const std::size_t n = raw.size();
  NeighbourhoodShapes shapes = neighbourhood_shapes(raw);
  const std::vector<Eigen::Vector3d>& values = shapes.values;
  const std::vector<Eigen::Matrix3d>& vectors = shapes.vectors;
  std::vector<double>& largest = shapes.largest;
  auto median_of = [](std::vector<double>& v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  double typical = median_of(largest);
  if (!(typical > 0.0)) typical = 1.0;  // no neighbourhood has any spread: isotropic unit covariances
  std::vector<Eigen::Matrix3d> out(n);
  std::vector<double> smallest(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(values[i](2) > 0.0)) {
      out[i] = typical * Eigen::Matrix3d::Identity();
      smallest[i] = typical;
      continue;
    }
    Eigen::Vector3d l = values[i];
    l(2) = std::max(l(2), kGicpEpsilon * typical);
    l(0) = std::max(l(0), kGicpEpsilon * l(2));
    l(1) = std::max(l(1), kGicpEpsilon * l(2));
    out[i] = vectors[i] * l.asDiagonal() * vectors[i].transpose();
    smallest[i] = l(0);
  }
  if (kappa) {
    const double m = median_of(smallest);
    *kappa = m > 0.0 ? 2.0 * m : 1.0;
  }
  return out;
}

/// The planarity model's test of a planar neighbourhood: l1 < kPlanarRatio l2.
/// Measured over the benchmark's basin of convergence (30 random axes, 30 to
/// 120 degrees, 3000 points; bench/registration): 0.1 left creases and crop
/// edges volumetric and lost partial-overlap cases (22 of 30 at 30 degrees
/// against the plane model's 30), 0.5 left outliers planar (21 of 30 at 60
/// degrees against 29); 0.2 with the size test below matched or beat the
/// plane model in every cell.
constexpr double kPlanarRatio = 0.2;

/// The planarity-aware model: Segal's plane C = U diag(eps, 1, 1) U^T for a
/// neighbourhood that is planar (l1 < kPlanarRatio l2) or no larger than the
/// cloud's typical one (l3 <= the median l3: a surface's crease or edge is
/// not an outlier); otherwise, a volumetric neighbourhood larger than a
/// surface patch (an outlier's, reaching across the gaps between scattered
/// points), its own covariance in units of the typical l3 (the plane model's
/// in-plane scale 1), eigenvalues floored at eps. An outlier then pulls with
/// an information ~ median l3 / its spread in every direction, against a
/// surface point's 1 / eps along its normal, instead of as hard as a surface
/// point (the plane model's weakness with outliers); surface points keep
/// Segal's model exactly. Fewer than 3 neighbours or coincident ones: the
/// isotropic I (no direction known), as the plane model's zero normal.
/// eps stays Segal's 1e-3, measured against the alternatives on the
/// benchmark's basin (30 random axes, 3000 points; noise / outliers at 90
/// degrees, partial overlap at 30 / 60 / 90): eps from the data (the planar
/// neighbourhoods' median l1 / l2, ~0.03 with noise 0.005) 10 / 8 and 0 / 0 / 0,
/// fixed 1e-2 9 / 8, 1e-1 9 / 7; eps = that thickness until converged, then
/// 1e-3, 10 / 8 and 28 / 24 / 3; the default 6 / 7 and 30 / 30 / 18 (Open3D's
/// raw covariances 11 / 9 and 0 / 0 / 0); two starts (thin, and thick then
/// thin) keeping the lower objective 10 / 9 and 28 / 24 / 3: under partial
/// overlap the biased answer has the lower cost. A thicker plane widens the full-
/// overlap basin at 90 degrees by as much as it loses partial overlap (the
/// cropped points then drag instead of sliding along their planes).
std::vector<Eigen::Matrix3d> planarity_covariances(const std::vector<Eigen::Matrix3d>& raw) {
  const std::size_t n = raw.size();
  NeighbourhoodShapes shapes = neighbourhood_shapes(raw);
  const std::vector<Eigen::Vector3d>& values = shapes.values;
  const std::vector<Eigen::Matrix3d>& vectors = shapes.vectors;
  std::vector<double>& largest = shapes.largest;
  double typical = 0.0;
  if (!largest.empty()) {
    std::nth_element(largest.begin(), largest.begin() + static_cast<std::ptrdiff_t>(largest.size() / 2), largest.end());
    typical = largest[largest.size() / 2];
  }
  std::vector<Eigen::Matrix3d> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& l = values[i];
    if (!(l(2) > 0.0) || !(l(1) > 1e-12 * l(2))) {  // coincident, or on a line (no normal, as pca_normals)
      out[i].setIdentity();
      continue;
    }
    const bool planar = l(0) < kPlanarRatio * l(1) || !(l(2) > typical);
    const Eigen::Vector3d shape =
        planar ? Eigen::Vector3d(kGicpEpsilon, 1.0, 1.0) : Eigen::Vector3d((l / typical).cwiseMax(kGicpEpsilon));
    out[i] = vectors[i] * shape.asDiagonal() * vectors[i].transpose();
  }
  return out;
}

/// The second start of point-to-plane and generalized ICP (second_start):
/// the basin of a large rotation. Where the first run's answer looks wrong,
/// ICP restarts from the same initial guess with point-to-point steps
/// (Kabsch), whose local minima differ from the plane costs' (a plane lets
/// a wrongly matched face slide and stay; points do not), then refines with
/// the method; the answer kept is the one with more TIGHT pairs: source
/// points within kTightSpacings x the target's point spacing of their nearest
/// target point. Not the method's own cost, which under partial overlap is
/// lower at a biased answer that pulls the cropped points in (measured: two
/// starts keeping the lower objective lost 18 -> 3 of 30 partial-overlap
/// cases at 90 degrees, see planarity_covariances); a tight pair counts the
/// same wherever it is, and a wrong basin leaves most points far from the
/// surface. Measured on the benchmark's basin (bench/registration, 30 random
/// axes, 3000 points, 30 to 120 degrees), the tight share of the gated pairs:
/// recovered answers 0.94-0.97 (noise), 0.86-0.88 (15% outliers), 0.75-0.81
/// (partial overlap, 70% each); wrong basins at most 0.63 (0.40 with outliers).
/// - kAcceptShare: a first answer with at least 0.7 of its gated pairs tight is
///   taken without the second start (every recovered case above: their time
///   is unchanged; the second start runs where the first answer failed).
/// - kTightSpacings: 1, 1.5, 2 and 3 spacings chose the same answers in every
///   cell (the gap between right and wrong basins is wide).
/// - kSecondStartStride: the point-to-point run (slow to converge: most of its
///   50 iterations) and the method's refinement from there visit every 4th
///   source point in Morton order (spatially even); the refinement on
///   every point runs only when that answer already holds more tight pairs
///   than the first, for at most kSecondStartRefinement iterations, and its
///   answer is kept only when it converged (from the right basin it takes 5
///   to 10; the wrong ones that got there ran to the cap: the cap keeps the
///   second start's cost at about one more run where the first failed).
///   The cap keeps the counts below and the fixed-axis case, and cuts the
///   point-to-plane 90-degree fixed-axis time (5000 points, CPU) with 15%
///   outliers from 194 to 128 ms (noise: 112 -> 98 ms); a refinement on every 8th
///   point was faster still but lost a blob of 1500 points (tests). Recovered of 30
///   (noise 90 point-to-plane / generalized, outliers 90 point-to-plane /
///   generalized): stride 1, always refining, 14 / 12 / 8 / 9; stride 2
///   14 / 12 / 9 / 9; 4: 13 / 11 / 9 / 10; 8: 13 / 11 / 9 / 9, and 8 misses
///   the fixed-axis 90-degree point-to-plane case that 4 recovers; without the
///   second start 11 / 6 / 8 / 7 (PCL 12 / 3 / 8 / 0, Open3D 12 / 11 / 8 / 9).
///   Partial overlap at 30 / 60 / 90 / 120 degrees (generalized): 30 / 30 / 19
///   / 1 (18 at 90 without it); 15% outliers at 60 degrees: 30 (29).
/// - kFirstLook: the first run's answer is judged after this many
///   iterations when it has not converged by then (see icp()), and resumed
///   when the second start loses.
constexpr int kFirstLook = 25;
constexpr std::size_t kSecondStartStride = 4;
constexpr int kSecondStartRefinement = 15;
constexpr double kTightSpacings = 2.0;
constexpr double kAcceptShare = 0.7;

/// The robust refinement of point-to-plane without a caller's loss
/// (LevelSolver::switch_to_refinement). Least squares decides the basin (a
/// robust loss from the start narrows it: Huber at 0.01 lost 5 of 9 outlier
/// cases at 90 degrees, Cauchy at 0.01 13 of 28 at 60); at its answer the
/// pairs beyond the surface's noise (outliers within the gate, the cropped
/// part of a partial overlap) still pull it off by their sum, the same for
/// every least-squares ICP (measured: PCL and Open3D agree with rotkit's
/// least-squares answer to ~0.01 deg; exact normals and tighter stopping
/// rules did not move it). Once the least-squares run settles (relative RMSE
/// change below kRefineSettled) at an answer that looks right (the second
/// start's tight-pair test) whose residuals have a tail (more than
/// kRefineTail of the pairs beyond kRefineScale sigma, sigma = kMadToSigma x
/// the median |r|: Gaussian residuals leave ~3e-6 there), the iterations go on
/// with Tukey's biweight at kRefineScale sigma (95% efficiency at Gaussian
/// residuals; Holland & Welsch 1977), which gives the far pairs zero weight.
/// Measured over the benchmark's basin (bench/registration --basin-only,
/// 30 random axes, 3000 points, median rotation error of the recovered
/// cases, 15% outliers at 30 / 60 / 90 degrees): least squares 0.272 / 0.282 /
/// 0.279, refined 0.112 / 0.143 / 0.134 deg, the same cases recovered; partial overlap recovered 29 / 28 / 16 of 30
/// (least squares 0: a translation error above 0.01); noise alone: no case
/// passes the tail test (at most 3e-4 of the pairs beyond), so nothing
/// changes. Switching earlier (relative change 1e-2, 3e-3) cut fewer
/// iterations and measured sigma on a pose still moving: 0.220 / 0.184 deg at
/// 60 degrees. kRefineIterations bounds the refinement (after the switch, or
/// after the runs for a second start's answer; the run then counts as
/// converged: its least-squares answer settled, and the refinement's steps
/// shrink by ~1/2 each, 2e-3 rad to 8e-5 in 5): from the least-squares
/// answer 2, 3, 5 and 10 iterations measured 0.114, 0.104, 0.111 and 0.112 deg
/// at 60 degrees; after the switch, 5 against converging to the tolerances:
/// 0.112 / 0.143 / 0.134 against 0.119 / 0.142 / 0.115 deg at 30 / 60 / 90, with
/// 15.6 iterations at 30 degrees against 20.5 (least squares alone 19.0).
constexpr double kRefineScale = 4.685;
constexpr double kRefineTail = 0.005;
constexpr double kRefineSettled = 1e-3;
constexpr int kRefineIterations = 5;
/// sigma = 1.4826 x the median absolute residual for Gaussian residuals.
constexpr double kMadToSigma = 1.4826;
/// Generalized ICP's refinement (LevelSolver::refine_generalized), with the
/// default planarity model: Segal's plane of thickness eps = 1e-3 decides the
/// basin (partial overlap: the cropped points slide along their planes), but
/// it weights a noisy surface as if it were flat; where the answer looks
/// right and its plane residuals have no tail (Gaussian noise alone: kRefineTail,
/// the point-to-plane test), the last kGicpRawIterations iterations use the
/// neighbourhoods' measured covariances (the raw model, Open3D's), whose
/// thickness is the measured noise. Measured over the benchmark's basin
/// (30 random axes, 3000 points, noise 0.005, median rotation error at 30 /
/// 60 / 90 degrees): planarity alone 0.120 / 0.120 / 0.142 (11 of 30 at 90),
/// refined 3 iterations 0.096 / 0.096 / 0.091, 5 iterations 0.093 (the same
/// cases recovered; Open3D 0.112 / 0.108 / 0.136).
/// Where the plane residuals have a tail (outliers, a partial overlap), the
/// raw iterations run on the inlier pairs only: a pair weighs Tukey's
/// biweight of its plane residual at kRefineScale sigma (the tail test's
/// sigma; an outlier off the surface gets no say) and counts only when it is
/// tight (within kTightSpacings target spacings, the second start's test:
/// for points spread uniformly over a surface, the nearest one lies beyond k
/// median spacings with chance 2^-(k^2), 1/16 at 2). The tight test keeps a
/// partial overlap: a cropped source point slides along the plane to the target's
/// edge point, its plane residual small but its in-plane offset large, and
/// the raw covariance (thickness l1 ~ 0.03 l2 at noise 0.005, against eps =
/// 1e-3) gives that offset the say the planarity model does not. Measured
/// over the benchmark's basin (30 random axes, 3000 points, noise 0.005;
/// median rotation / translation error of the recovered cases, the same
/// cases recovered in every cell): 15% outliers at 30 / 60 degrees, skipping
/// (the former rule) 0.130 / 0.132 deg (at 60 over the 6 axes every tool
/// recovered; Open3D 0.139 / 0.128) and 0.0010 at 60 (Open3D 0.0006); inlier
/// pairs 0.118 / 0.106 deg, 0.0005 (at 60 over the 28 axes rotkit and Open3D
/// recovered: 0.134 -> 0.125, Open3D 0.124); partial overlap at 30 / 60 / 90,
/// skipping 0.378 / 0.378 / 0.350 deg and 0.0033, inlier pairs 0.206 / 0.207
/// / 0.201 deg and 0.0022 / 0.0022 / 0.0018 (PCL at 30: 0.329 deg, 0.0026).
/// The raw iterations over every pair lost 10 of 30 partial-overlap cases at
/// 30 degrees (the raw model drags the cropped points); with the plane
/// weights alone (no tight test) the partial overlap kept 8 / 9 / 6 of
/// 30 / 30 / 19 (translation errors ~0.008); the tight test alone 0.121 /
/// 0.102 deg with outliers; 3 spacings instead of 2 0.111 / 0.113 deg with
/// outliers but 0.219 deg and 0.0028 for the partial overlap; Tukey's
/// biweight of the raw Mahalanobis residual (scale 4.685 x sqrt(its median /
/// 2.366), the chi-square median of 3 degrees of freedom) instead of the
/// plane residual's, with the tight test, 0.126 / 0.082 deg but 0.0007
/// (translation) with outliers; 6 iterations instead of 3 no better
/// (0.123 / 0.105 deg).
constexpr int kGicpRawIterations = 3;

/// One ICP run on one voxel level.
class LevelSolver {
 public:
  LevelSolver(const PointCloud& source, const PointCloud& target, const RegistrationOptions& options,
              double max_distance, WorkerPool& pool)
      : source_order_(morton_order(source.points)),
        target_order_(morton_order(target.points)),
        source_(permuted(source.points, source_order_)),
        target_(permuted(target.points, target_order_)),
        options_(options),
        loss_(options.loss),
        method_(options.method == RegistrationMethod::global ? RegistrationMethod::point_to_plane : options.method),
        max_squared_distance_(max_distance * max_distance),
        pool_(pool),
        tree_(target_) {
    const std::size_t n = static_cast<std::size_t>(source_.cols());
    blocks_ = (n + kBlock - 1) / kBlock;
    sums_.resize(blocks_);
    match_.assign(n, kNoMatch);
    runner_up_.assign(n, kNoMatch);
    runner_up_distance_.assign(n, -1.0);
    search_anchor_.resize(3, static_cast<Eigen::Index>(n));
    pair_cost_.assign(n, -1.0);
    squared_distance_.assign(n, kInfinity);
    scratch_.reserve(n);
    source_reference_ = source_.rowwise().mean();
    target_reference_ = target_.rowwise().mean();
    source_radius_ = std::sqrt((source_.colwise() - source_reference_).colwise().squaredNorm().mean());
    if (!(source_radius_ > 0.0)) source_radius_ = 1.0;

    const int workers = pool.workers();
    target_centroids_ = target_;
    if (target.has_normals()) {
      target_normals_ = unit_normals(permuted(target.normals, target_order_));
      target_normals_ready_ = true;
    } else if (method_ != RegistrationMethod::point_to_point) {
      pca_normals(target_, tree_, options.normal_neighbors, workers, &target_normals_, nullptr, &target_centroids_);
      target_normals_ready_ = true;
    }
    if (method_ == RegistrationMethod::generalized && options.gicp_covariance != GicpCovariance::plane) {
      // The neighbourhoods' own covariances, whatever normals the clouds bring.
      std::vector<Eigen::Matrix3d> raw;
      Eigen::Matrix3Xd unused;
      const bool planarity = options.gicp_covariance == GicpCovariance::planarity;
      pca_normals(target_, tree_, options.normal_neighbors, workers, &unused, nullptr, nullptr, 0.0, &raw);
      target_covariances_ = planarity ? planarity_covariances(raw) : floored_covariances(raw, &kappa_);
      if (planarity) raw_target_ = std::move(raw);  // for the measured-covariance refinement
      const KdTree source_tree(source_);
      pca_normals(source_, source_tree, options.normal_neighbors, workers, &unused, nullptr, nullptr, 0.0, &raw);
      source_covariances_ = planarity ? planarity_covariances(raw) : floored_covariances(raw, nullptr);
      if (planarity) raw_source_ = std::move(raw);
      if (planarity) kappa_ = 2.0 * kGicpEpsilon;  // the plane model's scale (see accumulate)
    } else if (method_ == RegistrationMethod::generalized) {
      if (source.has_normals()) {
        source_normals_ = unit_normals(permuted(source.normals, source_order_));
      } else {
        const KdTree source_tree(source_);
        pca_normals(source_, source_tree, options.normal_neighbors, workers, &source_normals_);
      }
    }
  }

  /// Iterates from (R, t); returns the iterations taken and whether the
  /// tolerances were met. Leaves the correspondences of the answer in place.
  ///
  /// A Gauss-Newton step that raises the method's own objective (with
  /// re-matched correspondences, objective()) by more than 10% is halved, at
  /// most kHalvings times: a guard against the runaway steps of a nearly
  /// singular H (free directions, wrong far matches), not a line search. A
  /// smaller rise is accepted: re-matching to the Euclidean nearest
  /// neighbour can raise a plane or Mahalanobis cost a little even when the
  /// step is right, and rejecting those would stall the convergence. The
  /// evaluation of an accepted step is the next iteration's, so the guard
  /// costs nothing while steps succeed. The Kabsch step needs none (it never
  /// raises the point-to-point objective, Besl & McKay 1992).
  int run(Eigen::Matrix3d& rotation, Eigen::Vector3d& translation, bool& converged) {
    constexpr int kHalvings = 4;
    converged = false;
    int iterations = 0;
    if (!evaluate(rotation, translation, false)) throw_too_few();
    double objective = this->objective();
    double rmse = kept_rmse();
    const bool gauss_newton = method_ != RegistrationMethod::point_to_point;
    constexpr int kCycle = 8;
    std::array<double, kCycle> recent_rmse;
    recent_rmse.fill(-1.0);
    int switched_at = -1;  // the iteration after which the refinement began (-1: not in this run)
    const int max_iterations = iteration_cap_ > 0 ? std::min(iteration_cap_, options_.max_iterations) : options_.max_iterations;
    for (int iteration = 0; iteration < max_iterations; ++iteration) {
      const Eigen::Matrix3d old_rotation = rotation;
      const Eigen::Vector3d old_translation = translation;
      Vector6d xi = Vector6d::Zero();
      if (gauss_newton) {
        xi = gauss_newton_step();
        apply(xi, rotation, translation);
      } else {
        kabsch_step(rotation, translation);
      }
      bool ok = evaluate(rotation, translation, false);
      for (int halving = 0; gauss_newton && halving < kHalvings && (!ok || this->objective() > 1.1 * objective); ++halving) {
        xi *= 0.5;
        rotation = old_rotation;
        translation = old_translation;
        apply(xi, rotation, translation);
        ok = evaluate(rotation, translation, false);
      }
      if (!ok) throw_too_few();
      ++iterations;
      const double angle = so3::minus(rotation, old_rotation).norm();
      const double shift = (translation - old_translation).norm();
      const double new_rmse = kept_rmse();
      const bool small_step = angle <= options_.rotation_tolerance && shift <= options_.translation_tolerance;
      const bool flat = std::abs(rmse - new_rmse) <= options_.relative_rmse * rmse;
      objective = this->objective();
      const bool settled = small_step || flat || std::abs(rmse - new_rmse) <= kRefineSettled * rmse;
      rmse = new_rmse;
      if (refine_armed_ && !refined_ && source_stride_ == 1 && settled && switch_to_refinement()) {
        // The least-squares answer has settled in its basin: from here the
        // iterations weight the pairs by Tukey's loss (objective re-summed).
        if (!evaluate(rotation, translation, false)) throw_too_few();
        objective = this->objective();
        rmse = kept_rmse();
        recent_rmse.fill(-1.0);
        switched_at = iterations;
        continue;
      }
      // The refinement is a bounded polish (kRefineIterations): the basin
      // and its least-squares answer have settled, and its first steps
      // carry the gain (the rest converge linearly by ~1/2 per step).
      if (switched_at >= 0 && iterations - switched_at >= kRefineIterations) {
        converged = true;
        break;
      }
      if (small_step || flat) {
        converged = true;
        break;
      }
      // A cycle between correspondence sets (the pose alternating between
      // two or more nearby answers, the RMSE with it) meets neither test:
      // it is met when the RMSE repeats one of the last kCycle values.
      // (Not "the best objective seen": point-to-plane's re-matched plane
      // cost may rise a little while the pose still converges.)
      bool cycle = false;
      for (int k = 1; k < kCycle && !cycle; ++k) {
        const double earlier = recent_rmse[static_cast<std::size_t>((iterations - 1 - k + 4 * kCycle) % kCycle)];
        cycle = earlier >= 0.0 && std::abs(earlier - new_rmse) <= options_.relative_rmse * new_rmse;
      }
      recent_rmse[static_cast<std::size_t>((iterations - 1) % kCycle)] = new_rmse;
      if (cycle) {
        converged = true;
        break;
      }
    }
    return iterations;
  }

  /// The robust refinement (kRefineScale): armed on the final level of
  /// point-to-plane when the caller gave no loss; run() then switches to it
  /// once the least-squares iterations settle, where its test passes.
  void arm_refinement(bool armed) { refine_armed_ = armed; }
  bool refinement_armed() const { return refine_armed_; }
  const RobustLoss& caller_loss() const { return options_.loss; }
  /// The loss and whether the refinement's test ran (second_start keeps
  /// them for the first answer and runs its own starts with the caller's loss).
  std::pair<RobustLoss, bool> refinement_state() const { return {loss_, refined_}; }
  void set_refinement_state(const std::pair<RobustLoss, bool>& state) {
    loss_ = state.first;
    refined_ = state.second;
  }

  /// The refinement after the runs (a second start's answer, or a run that
  /// stopped before it settled): at most kRefineIterations from (R, t).
  int refine(Eigen::Matrix3d& rotation, Eigen::Vector3d& translation) {
    if (!refine_armed_ || refined_) return 0;
    // A second start's answer was evaluated last by its own run: no search again.
    if (!(evaluated_stride_ == 1 && evaluated_rotation_ == rotation && evaluated_translation_ == translation))
      evaluate_at(rotation, translation);
    if (!switch_to_refinement()) return 0;
    set_iteration_cap(kRefineIterations);
    bool converged = false;
    const int ran = run(rotation, translation, converged);
    set_iteration_cap(0);
    return ran;
  }

  /// Generalized ICP's refinement (kGicpRawIterations): at an answer that
  /// looks right, at most kGicpRawIterations more iterations with the
  /// neighbourhoods' measured covariances (the raw model); where its plane
  /// residuals have a tail, over the inlier pairs only (tight, weighted by
  /// Tukey's biweight of the plane residual). Returns the iterations run.
  /// The refinement that ran, in words (RegistrationResult::refinement).
  std::string refinement_description() const {
    if (!refine_armed_ || loss_.kind != LossKind::tukey) return "";
    return "tukey biweight at " + format_number(loss_.scale) + " (" + format_number(kRefineScale) +
           " robust sigmas of the plane residuals): the residuals have a tail (outliers or partial overlap)";
  }

  int refine_generalized(Eigen::Matrix3d& rotation, Eigen::Vector3d& translation) {
    if (raw_target_.empty() || loss_.robust()) return 0;
    evaluate_at(rotation, translation);
    scratch_.clear();
    const std::size_t n = static_cast<std::size_t>(source_.cols());
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t j = match_[i];
      if (j == kNoMatch || !(squared_distance_[i] < keep_below_)) continue;
      const Eigen::Vector3d moved = rotation * source_.col(static_cast<Eigen::Index>(i)) + translation;
      const double r = target_normals_.col(j).dot(moved - target_.col(j));
      scratch_.push_back(r * r);
    }
    if (scratch_.size() < 6) return 0;
    std::vector<double> plane = scratch_;
    const std::size_t mid = plane.size() / 2;
    std::nth_element(plane.begin(), plane.begin() + static_cast<std::ptrdiff_t>(mid), plane.end());
    const double sigma = kMadToSigma * std::sqrt(plane[mid]);
    const double bound = (kRefineScale * sigma) * (kRefineScale * sigma);
    std::size_t tail = 0;
    for (double c : scratch_) tail += c > bound;
    const double spacing = target_spacing();
    const double tight = static_cast<double>(count_within(kTightSpacings * spacing));
    if (!(sigma > 0.0) || tight < kAcceptShare * static_cast<double>(totals_.gated)) return 0;
    if (static_cast<double>(tail) > kRefineTail * static_cast<double>(scratch_.size())) {
      // A tail (outliers, a partial overlap): the raw iterations run on the
      // inlier pairs only (see kGicpRawIterations).
      raw_plane_loss_.kind = LossKind::tukey;
      raw_plane_loss_.scale = kRefineScale * sigma;
      raw_tight_bound_ = (kTightSpacings * spacing) * (kTightSpacings * spacing);
    }
    target_covariances_ = floored_covariances(raw_target_, &kappa_);
    source_covariances_ = floored_covariances(raw_source_, nullptr);
    set_iteration_cap(kGicpRawIterations);
    bool converged = false;
    const int ran = run(rotation, translation, converged);
    set_iteration_cap(0);
    return ran;
  }

  /// Did refine_generalized() run on the inlier pairs only (a tail)?
  bool raw_inliers_only() const { return raw_plane_loss_.robust(); }

  /// The second start's settings (see second_start in icp()): the step's
  /// method, and the subsample of the source points (every `stride`-th in
  /// Morton order: spatially even) that the searches and sums visit.
  void set_method(RegistrationMethod method) { method_ = method; }
  std::size_t source_size() const { return static_cast<std::size_t>(source_.cols()); }
  std::size_t gated() const { return totals_.gated; }
  void set_source_stride(std::size_t stride) { source_stride_ = std::max<std::size_t>(1, stride); }
  /// At most this many iterations per run (0: options.max_iterations).
  void set_iteration_cap(int cap) { iteration_cap_ = cap; }

  /// The searches' correspondences at (R, t) (and the sums over them).
  void evaluate_at(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
    if (!evaluate(rotation, translation, false)) throw_too_few();
  }

  /// Source points whose nearest target point is closer than `distance`, at
  /// the last evaluated pose.
  std::size_t count_within(double distance) const {
    const double bound = distance * distance;
    std::size_t count = 0;
    for (std::size_t i = 0; i < match_.size(); ++i) count += match_[i] != kNoMatch && squared_distance_[i] < bound;
    return count;
  }

  /// The target's point spacing: the median distance from a point to its
  /// nearest other point, over every 4th point (in Morton order); 0 for
  /// fewer than 2 points.
  double target_spacing() const {
    if (spacing_ >= 0.0) return spacing_;  // measured once per level
    std::vector<double> nearest;
    std::vector<std::uint32_t> indices;
    std::vector<double> squared;
    nearest.reserve(static_cast<std::size_t>(target_.cols() / 4 + 1));
    for (Eigen::Index i = 0; i < target_.cols(); i += 4) {
      tree_.knn(target_.col(i), 2, indices, squared);
      if (squared.size() == 2) nearest.push_back(squared[1]);
    }
    if (nearest.empty()) return spacing_ = 0.0;
    std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2), nearest.end());
    return spacing_ = std::sqrt(nearest[nearest.size() / 2]);
  }

  /// The statistics and Hessians at (R, t), after run().
  void finish(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, RegistrationResult* result,
              FinalHessian* plane, FinalHessian* own) {
    report_stride_ = 1;
    if (!target_normals_ready_) {
      // Point-to-point: normals only where the answer's correspondences are,
      // and for at most ~kReportPairs of them (every report_stride_-th source
      // point, its terms weighted by the stride): the report's Hessian is a
      // sum over the surface, which a regular subsample estimates well, and
      // k-NN normals of every matched point would cost several iterations.
      constexpr std::size_t kReportPairs = 4096;
      report_stride_ = std::max<std::size_t>(1, (totals_.gated + kReportPairs - 1) / kReportPairs);
      std::vector<std::uint32_t> used;
      std::vector<char> seen(static_cast<std::size_t>(target_.cols()), 0);
      for (std::size_t i = 0; i < match_.size(); i += report_stride_) {
        const std::uint32_t j = match_[i];
        if (j != kNoMatch && !seen[j]) {
          seen[j] = 1;
          used.push_back(j);
        }
      }
      std::sort(used.begin(), used.end());
      pca_normals(target_, tree_, options_.normal_neighbors, pool_.workers(), &target_normals_, &used,
                  &target_centroids_);
      target_normals_ready_ = true;
    }
    if (!evaluate(rotation, translation, /*final_pass=*/true)) throw_too_few();
    const std::size_t n = static_cast<std::size_t>(source_.cols());
    result->correspondences = totals_.gated;
    result->fitness = n ? static_cast<double>(totals_.gated) / static_cast<double>(n) : 0.0;
    result->inlier_rmse = totals_.gated ? std::sqrt(totals_.gated_d2 / static_cast<double>(totals_.gated)) : 0.0;

    own->count = totals_.kept;
    own->weight_sum = totals_.weight;
    plane->count = totals_.plane_count;
    plane->weight_sum = totals_.plane_weight;
    const double count = static_cast<double>(std::max<std::size_t>(totals_.plane_count, 1));
    const Eigen::Vector3d offset = totals_.spread_sum / count;
    plane->centroid = own->centroid = source_reference_ + offset;
    plane->rms_radius = own->rms_radius = std::sqrt(std::max(0.0, totals_.source_squares / count - offset.squaredNorm()));
    plane->hessian = totals_.plane_hessian;
    plane->weighted_squared_residuals = totals_.plane_cost;
    if (method_ == RegistrationMethod::generalized) {
      own->hessian = totals_.hessian;
      own->weighted_squared_residuals = totals_.weighted_cost;
    } else {
      // Point-to-point too: its fixed-correspondence Hessian ignores that the
      // points may slide along the surface (the nearest neighbour moves with
      // them); the point-to-plane Hessian is the curvature of the cost with
      // re-matched correspondences (Censi 2007; Bonnabel et al. 2016).
      *own = *plane;
    }
  }

 private:
  /// The search, the trimming threshold and the sums over the kept pairs;
  /// false when fewer than 3 pairs are kept or every weight is 0.
  bool evaluate(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, bool final_pass) {
    search(rotation, translation);
    trim();
    accumulate(rotation, translation, final_pass);
    evaluated_rotation_ = rotation;
    evaluated_translation_ = translation;
    evaluated_stride_ = source_stride_;
    return totals_.kept >= 3 && totals_.weight > 0.0;
  }

  /// The refinement's test at the last evaluation (all source points,
  /// least squares): the answer looks right (kAcceptShare of the gated pairs
  /// tight, as second_start judges) and the residuals have a tail (more than
  /// kRefineTail of the kept pairs beyond kRefineScale robust sigmas). Then
  /// the loss becomes Tukey's at kRefineScale sigma; returns whether it did.
  bool switch_to_refinement() {
    refined_ = true;  // one test per solver: the scale is measured once
    scratch_.clear();
    for (double c : pair_cost_)
      if (c >= 0.0) scratch_.push_back(c);
    if (scratch_.size() < 6) return false;
    const std::size_t mid = scratch_.size() / 2;
    std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(mid), scratch_.end());
    const double sigma = kMadToSigma * std::sqrt(scratch_[mid]);
    if (!(sigma > 0.0)) return false;
    const double bound = (kRefineScale * sigma) * (kRefineScale * sigma);
    std::size_t tail = 0;
    for (double c : pair_cost_) tail += c > bound;
    // The tail first: noise alone stops here, before the spacing's searches.
    if (!(static_cast<double>(tail) > kRefineTail * static_cast<double>(scratch_.size()))) return false;
    const double tight = static_cast<double>(count_within(kTightSpacings * target_spacing()));
    if (tight < kAcceptShare * static_cast<double>(totals_.gated)) return false;
    loss_.kind = LossKind::tukey;
    loss_.scale = kRefineScale * sigma;
    return true;
  }

  [[noreturn]] void throw_too_few() const {
    if (totals_.kept >= 3)
      throw DegenerateInput("register: every correspondence has zero weight under the loss " +
                            to_string(loss_) + ": its scale is too small for the residuals");
    throw DegenerateInput("register: " + std::to_string(totals_.kept) +
                          " correspondences within max_correspondence_distance " +
                          format_number(std::sqrt(max_squared_distance_)) +
                          " (at least 3 needed): give a closer initial guess or a larger distance");
  }

  double kept_rmse() const { return std::sqrt(totals_.kept_d2 / static_cast<double>(std::max<std::size_t>(totals_.kept, 1))); }

  /// The objective at the current correspondences: the method's robustified
  /// cost sum rho(r^T M r) over the kept pairs plus rho(gate^2), the cost of
  /// a pair at the gate, for each point that should have been kept (all N,
  /// or ceil(overlap N) when trimming) but has no match within the gate:
  /// comparable between poses whatever the matches.
  double objective() const {
    const std::size_t missing = expected_kept_ > totals_.kept ? expected_kept_ - totals_.kept : 0;
    if (!missing) return totals_.robust_cost;
    const double at_gate = loss_.robust() ? loss_.rho(max_squared_distance_) : max_squared_distance_;
    return totals_.robust_cost + static_cast<double>(missing) * at_gate;
  }

  void search(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
    const std::size_t n = static_cast<std::size_t>(source_.cols());
    auto body = [&](std::size_t block_begin, std::size_t block_end, int) {
      for (std::size_t b = block_begin; b < block_end; ++b) {
        BlockSums& sums = sums_[b];
        sums.gated = 0;
        sums.gated_d2 = 0.0;
        const std::size_t end = std::min(n, (b + 1) * kBlock);
        for (std::size_t i = b * kBlock; i < end; ++i) {
          if (i % source_stride_ != 0) {  // not in the subsample of the second start
            match_[i] = kNoMatch;
            squared_distance_[i] = kInfinity;
            runner_up_[i] = kNoMatch;
            runner_up_distance_[i] = -1.0;
            continue;
          }
          const Eigen::Vector3d moved = rotation * source_.col(static_cast<Eigen::Index>(i)) + translation;
          const std::uint32_t previous = match_[i];
          if (previous != kNoMatch && runner_up_distance_[i] > 0.0) {
            // The previous match is still the nearest, without a search,
            // when the point moved less than its margin allows: at the last
            // search from `anchor` every other target point q was at least
            // m = runner_up_distance_ away, so now |moved - q| >= m - drift
            // (triangle inequality, drift = |moved - anchor|); a match closer
            // than that is the exact nearest neighbour. Near convergence the
            // drift is far below the point spacing and most points pass.
            const double drift = (moved - search_anchor_.col(static_cast<Eigen::Index>(i))).norm();
            const double safe = runner_up_distance_[i] * (1.0 - 1e-12) - drift * (1.0 + 1e-12);
            const Eigen::Vector3d q = target_.col(previous);
            // Summed in the order of the tree's metric (x, y, z), so that a
            // kept match has the same squared distance a search would give.
            const double dx = moved.x() - q.x(), dy = moved.y() - q.y(), dz = moved.z() - q.z();
            const double d2 = dx * dx + dy * dy + dz * dz;
            if (safe > 0.0 && d2 < safe * safe && d2 < max_squared_distance_) {
              squared_distance_[i] = d2;
              ++sums.gated;
              sums.gated_d2 += d2;
              continue;
            }
          }
          // Warm start: the previous two matches' distances bound the two
          // nearest ones (the pose moves little between iterations), so the
          // search prunes almost every cell at once. The answer is the same
          // exact nearest neighbour (the bound is widened by a relative 1e-9).
          double bound = max_squared_distance_;
          if (previous != kNoMatch && runner_up_[i] != kNoMatch) {
            const double first = (target_.col(previous) - moved).squaredNorm();
            const double second = (target_.col(runner_up_[i]) - moved).squaredNorm();
            bound = std::min(bound, std::max(first, second) * (1.0 + 1e-9) + std::numeric_limits<double>::min());
          }
          std::uint32_t indices[2];
          double d2[2];
          const int found = tree_.nearest_two_within(moved, bound, indices, d2);
          if (found > 0) {
            match_[i] = indices[0];
            squared_distance_[i] = d2[0];
            runner_up_[i] = found == 2 ? indices[1] : kNoMatch;
            // With one found, every other point lies at or beyond the bound.
            runner_up_distance_[i] = std::sqrt(found == 2 ? d2[1] : bound);
            search_anchor_.col(static_cast<Eigen::Index>(i)) = moved;
            ++sums.gated;
            sums.gated_d2 += d2[0];
          } else {
            match_[i] = kNoMatch;
            squared_distance_[i] = kInfinity;
            runner_up_[i] = kNoMatch;
            runner_up_distance_[i] = -1.0;
          }
        }
      }
    };
    pool_.run(blocks_, body);
    totals_.gated = 0;
    totals_.gated_d2 = 0.0;
    for (const BlockSums& s : sums_) {
      totals_.gated += s.gated;
      totals_.gated_d2 += s.gated_d2;
    }
  }

  /// Trimmed ICP: keep the ceil(overlap N) closest correspondences (of the
  /// N source points; ties at the threshold are all kept). nth_element: O(N).
  void trim() {
    keep_below_ = max_squared_distance_;  // every gated pair
    const std::size_t n = (static_cast<std::size_t>(source_.cols()) + source_stride_ - 1) / source_stride_;
    expected_kept_ = n;
    if (!(options_.overlap < 1.0)) return;
    const std::size_t keep = static_cast<std::size_t>(std::ceil(options_.overlap * static_cast<double>(n)));
    expected_kept_ = keep;
    if (keep == 0 || totals_.gated <= keep) return;
    scratch_.clear();
    for (std::size_t i = 0; i < match_.size(); ++i)
      if (match_[i] != kNoMatch) scratch_.push_back(squared_distance_[i]);
    std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(keep - 1), scratch_.end());
    // Kept: d2 <= threshold; stored as the strict bound nextafter(threshold).
    keep_below_ = std::nextafter(scratch_[keep - 1], kInfinity);
  }

  void accumulate(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, bool final_pass) {
    const std::size_t n = static_cast<std::size_t>(source_.cols());
    const Eigen::Matrix3d rotation_t = rotation.transpose();
    const bool robust = loss_.robust();
    const RobustLoss& loss = loss_;
    auto body = [&](std::size_t block_begin, std::size_t block_end, int) {
      for (std::size_t b = block_begin; b < block_end; ++b) {
        BlockSums& sums = sums_[b];
        sums.clear_accumulation();
        const std::size_t end = std::min(n, (b + 1) * kBlock);
        for (std::size_t i = b * kBlock; i < end; ++i) {
          const std::uint32_t j = match_[i];
          pair_cost_[i] = -1.0;
          if (j == kNoMatch || !(squared_distance_[i] < keep_below_)) continue;
          const Eigen::Vector3d s = source_.col(static_cast<Eigen::Index>(i));
          const Eigen::Vector3d q = target_.col(static_cast<Eigen::Index>(j));
          const Eigen::Vector3d moved = rotation * s + translation;
          ++sums.kept;
          sums.kept_d2 += squared_distance_[i];
          double w = 1.0;
          switch (method_) {
            case RegistrationMethod::point_to_point: {
              const double r2 = (moved - q).squaredNorm();
              if (robust) w = loss.weight(r2);
              pair_cost_[i] = r2;
              sums.weighted_cost += w * r2;
              sums.robust_cost += robust ? loss.rho(r2) : r2;
              sums.cross.noalias() += (w * (q - target_reference_)) * (s - source_reference_).transpose();
              sums.sum_source += w * (s - source_reference_);
              sums.sum_target += w * (q - target_reference_);
              break;
            }
            case RegistrationMethod::point_to_plane:
            case RegistrationMethod::global: {
              const Eigen::Vector3d normal = target_normals_.col(j);
              const double r = normal.dot(moved - q);
              if (robust) w = loss.weight(r * r);
              pair_cost_[i] = r * r;
              const Eigen::Vector3d a = rotation_t * normal;
              Vector6d jacobian;
              jacobian << s.cross(a), a;
              sums.hessian.noalias() += (w * jacobian) * jacobian.transpose();
              sums.gradient += (w * r) * jacobian;
              sums.weighted_cost += w * r * r;
              sums.robust_cost += robust ? loss.rho(r * r) : r * r;
              break;
            }
            case RegistrationMethod::generalized: {
              Eigen::Matrix3d information;
              if (!target_covariances_.empty()) {
                // The raw model: cov(r') = R^T C_q R + C_s (both floored,
                // so the sum is positive definite), M scaled by kappa_.
                const Eigen::Matrix3d combined = rotation_t * target_covariances_[j] * rotation +
                                                 source_covariances_[i];
                information = kappa_ * combined.inverse();
              } else {
              // Segal's C = I - (1 - eps) n n^T on both sides, the target's
              // rotated into the source frame; M scaled by 2 eps so that
              // r^T M r is the squared distance along a shared normal (data
              // units: the robust loss scale means what it does for
              // point-to-plane, and the fixed scale does not move the minimum).
              const Eigen::Vector3d a = rotation_t * target_normals_.col(j);
              const Eigen::Vector3d c = source_normals_.col(static_cast<Eigen::Index>(i));
              const Eigen::Matrix3d combined = 2.0 * Eigen::Matrix3d::Identity() -
                                               (1.0 - kGicpEpsilon) * (a * a.transpose() + c * c.transpose());
              information = (2.0 * kGicpEpsilon) * combined.inverse();
              }
              const Eigen::Vector3d r = rotation_t * (q - moved);
              const double r2 = r.dot(information * r);
              if (robust) w = loss.weight(r2);
              const bool inliers_only = raw_plane_loss_.robust();
              if (inliers_only) {
                // The raw iterations with a tail (refine_generalized): a tight
                // pair, weighted by Tukey's biweight of its plane residual.
                const double plane = target_normals_.col(j).dot(moved - q);
                w = squared_distance_[i] < raw_tight_bound_ ? w * raw_plane_loss_.weight(plane * plane) : 0.0;
              }
              pair_cost_[i] = r2;
              Eigen::Matrix<double, 3, 6> jacobian;
              jacobian << so3::hat(s), -Eigen::Matrix3d::Identity();
              const Eigen::Matrix<double, 3, 6> weighted = (w * information) * jacobian;
              sums.hessian.noalias() += jacobian.transpose() * weighted;
              sums.gradient.noalias() += weighted.transpose() * r;
              sums.weighted_cost += w * r2;
              // With the inlier weights, the objective of the step guard is
              // the weighted cost: the pairs they drop have no say in it.
              sums.robust_cost += robust ? loss.rho(r2) : inliers_only ? w * r2 : r2;
              break;
            }
          }
          sums.weight += w;
          if (final_pass && i % report_stride_ == 0) {
            // The point-to-plane system at the answer, whatever the method:
            // the geometry's constraints (degeneracy) and, for point-to-point
            // and point-to-plane, the covariance.
            // The lever arm is where the target normal was fitted (the
            // neighbourhood's centroid, in the source frame): with the
            // source point, the sampling offset between the scans (~ the
            // point spacing) would tilt the lever against the normal and
            // invent constraints (a sphere's rotations would look
            // constrained at ~ (spacing / radius)^2).
            const Eigen::Vector3d normal = target_normals_.col(j);
            const double r = normal.dot(moved - q);
            const Eigen::Vector3d a = rotation_t * normal;
            const Eigen::Vector3d lever = rotation_t * (target_centroids_.col(j) - translation);
            Vector6d jacobian;
            jacobian << lever.cross(a), a;
            const double stride = static_cast<double>(report_stride_);
            const double ws = w * stride;
            sums.plane_hessian.noalias() += (ws * jacobian) * jacobian.transpose();
            sums.plane_cost += ws * r * r;
            sums.plane_weight += ws;
            sums.plane_count += report_stride_;
            sums.spread_sum += stride * (lever - source_reference_);
            sums.source_squares += stride * (lever - source_reference_).squaredNorm();
          }
        }
      }
    };
    pool_.run(blocks_, body);
    // Reduction in block order: independent of the thread count.
    totals_.clear_accumulation();
    for (const BlockSums& s : sums_) {
      totals_.kept += s.kept;
      totals_.kept_d2 += s.kept_d2;
      totals_.weight += s.weight;
      totals_.weighted_cost += s.weighted_cost;
      totals_.robust_cost += s.robust_cost;
      totals_.hessian += s.hessian;
      totals_.gradient += s.gradient;
      totals_.cross += s.cross;
      totals_.sum_source += s.sum_source;
      totals_.sum_target += s.sum_target;
      totals_.plane_hessian += s.plane_hessian;
      totals_.plane_cost += s.plane_cost;
      totals_.plane_weight += s.plane_weight;
      totals_.plane_count += s.plane_count;
      totals_.spread_sum += s.spread_sum;
      totals_.source_squares += s.source_squares;
    }
  }

  /// The Kabsch step (Arun et al. 1987; Umeyama 1991): R maximises
  /// tr(R^T B) over the weighted cross-covariance B = sum w (q - mq)(s - ms)^T
  /// (rotation only: about the origin, B = sum w (q - t) s^T).
  void kabsch_step(Eigen::Matrix3d& rotation, Eigen::Vector3d& translation) const {
    const double w = totals_.weight;
    const Eigen::Vector3d mean_source = source_reference_ + totals_.sum_source / w;
    const Eigen::Vector3d mean_target = target_reference_ + totals_.sum_target / w;
    Eigen::Matrix3d b;
    if (options_.estimate_translation) {
      b = totals_.cross - (totals_.sum_target / w) * totals_.sum_source.transpose();
    } else {
      // sum w q s^T from the moments about (q0, s0), then minus t (sum w s)^T.
      const Eigen::Matrix3d qs = totals_.cross + target_reference_ * totals_.sum_source.transpose() +
                                 totals_.sum_target * source_reference_.transpose() +
                                 w * target_reference_ * source_reference_.transpose();
      b = qs - translation * (w * mean_source).transpose();
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d u = svd.matrixU();
    if ((u * svd.matrixV().transpose()).determinant() < 0.0) u.col(2) = -u.col(2);
    rotation = orthonormalized(u * svd.matrixV().transpose());
    if (options_.estimate_translation) translation = mean_target - rotation * mean_source;
  }

  /// Gauss-Newton: H xi = -g, solved about the source centroid c and with
  /// the translation in units of the cloud's radius L (xi = A S x,
  /// d = d' + c x e), where the system is well conditioned whatever the
  /// data's offset and units; a tiny Levenberg term keeps the directions
  /// the geometry leaves free (a plane's slide) at zero step.
  Vector6d gauss_newton_step() const {
    Vector6d xi = Vector6d::Zero();
    if (options_.estimate_translation) {
      Matrix6d a = Matrix6d::Identity();
      a.block<3, 3>(3, 0) = so3::hat(source_reference_);
      Matrix6d scale = Matrix6d::Identity();
      scale.block<3, 3>(3, 3) *= source_radius_;
      const Matrix6d to_header = a * scale;
      Matrix6d h = to_header.transpose() * totals_.hessian * to_header;
      const Vector6d g = to_header.transpose() * totals_.gradient;
      h.diagonal().array() += 1e-12 * h.trace() / 6.0;
      xi = to_header * h.ldlt().solve(-g);
    } else {
      Eigen::Matrix3d h = totals_.hessian.topLeftCorner<3, 3>();
      h.diagonal().array() += 1e-12 * h.trace() / 3.0;
      xi.head<3>() = h.ldlt().solve(-totals_.gradient.head<3>());
    }
    if (!xi.allFinite()) xi.setZero();
    return xi;
  }

  /// The right perturbation of the header: R exp(e), t + R d.
  static void apply(const Vector6d& xi, Eigen::Matrix3d& rotation, Eigen::Vector3d& translation) {
    translation += rotation * xi.tail<3>();
    rotation = orthonormalized(rotation * so3::exp(Eigen::Vector3d(xi.head<3>())));
  }

  /// The level's clouds in Morton order (see morton_order): consecutive
  /// queries then visit neighbouring cells of the tree, built over points
  /// that are themselves neighbours in memory (~35% faster searches on
  /// clouds in scan or random order). The answer does not depend on it
  /// beyond the rounding of the sums' order, which is fixed by the data.
  std::vector<std::uint32_t> source_order_, target_order_;
  Eigen::Matrix3Xd source_;
  Eigen::Matrix3Xd target_;
  const RegistrationOptions& options_;
  RobustLoss loss_;  ///< options.loss, or the refinement's (switch_to_refinement())
  bool refine_armed_ = false, refined_ = false;
  /// The pose and stride of the last evaluation (refine()).
  Eigen::Matrix3d evaluated_rotation_ = Eigen::Matrix3d::Constant(kInfinity);
  Eigen::Vector3d evaluated_translation_ = Eigen::Vector3d::Constant(kInfinity);
  std::size_t evaluated_stride_ = 0;
  mutable double spacing_ = -1.0;  ///< target_spacing(), once measured (-1: not yet)
  RegistrationMethod method_;
  double max_squared_distance_;
  WorkerPool& pool_;
  KdTree tree_;
  std::size_t blocks_ = 0;
  std::vector<BlockSums> sums_;
  BlockSums totals_;
  std::vector<std::uint32_t> match_;
  /// search(): each source point's second-nearest target point at its last
  /// tree search, that distance (not squared; -1: no certificate) and where
  /// the point was then (the certified reuse of match_).
  std::vector<std::uint32_t> runner_up_;
  std::vector<double> runner_up_distance_;
  Eigen::Matrix3Xd search_anchor_;
  std::vector<double> squared_distance_;
  std::vector<double> pair_cost_;  ///< each kept pair's r^T M r at the last evaluation (-1: not kept)
  std::vector<double> scratch_;
  double keep_below_ = 0.0;
  std::size_t expected_kept_ = 0;
  std::size_t report_stride_ = 1;  ///< the final pass's subsample (finish())
  int iteration_cap_ = 0;
  std::size_t source_stride_ = 1;  ///< the source points searched and summed: every source_stride_-th
  Eigen::Vector3d source_reference_, target_reference_;
  double source_radius_ = 1.0;
  Eigen::Matrix3Xd target_normals_, source_normals_;
  /// The raw model's floored covariances (empty for the plane model) and
  /// the scale of its information matrices.
  std::vector<Eigen::Matrix3d> target_covariances_, source_covariances_;
  double kappa_ = 1.0;
  /// The planarity model's raw neighbourhood covariances (refine_generalized()).
  std::vector<Eigen::Matrix3d> raw_target_, raw_source_;
  /// refine_generalized()'s inlier weights where the plane residuals have a
  /// tail: Tukey's biweight of the plane residual (none: every pair weighs 1)
  /// and the squared distance below which a pair is tight (others weigh 0).
  RobustLoss raw_plane_loss_;
  double raw_tight_bound_ = kInfinity;
  /// Where each estimated target normal was fitted (the target points
  /// themselves when the normals were given).
  Eigen::Matrix3Xd target_centroids_;
  bool target_normals_ready_ = false;
};

double bounding_box_diagonal(const Eigen::Matrix3Xd& points) {
  return (points.rowwise().maxCoeff() - points.rowwise().minCoeff()).norm();
}

bool refinement_applies(const RegistrationOptions& options) {
  return (options.method == RegistrationMethod::point_to_plane || options.method == RegistrationMethod::global) &&
         !options.loss.robust();
}

bool second_start_applies(const RegistrationOptions& options) {
  return options.method == RegistrationMethod::point_to_plane || options.method == RegistrationMethod::generalized;
}

/// The second start (see kSecondStartStride), on the first level: from the
/// same initial guess, point-to-point then the method on subsamples of the
/// source, then the method on every point when that answer already holds
/// more tight pairs than the first; kept when it converged with more tight
/// pairs than the first (ties: the first).
/// Returns the iterations it ran (0 when the first answer is accepted).
int second_start(LevelSolver& solver, RegistrationMethod method, const Eigen::Matrix3d& start_rotation,
                 const Eigen::Vector3d& start_translation, Eigen::Matrix3d& rotation, Eigen::Vector3d& translation,
                 bool& converged, bool& replaced) {
  replaced = false;
  const double tight = kTightSpacings * solver.target_spacing();
  const std::size_t first_tight = solver.count_within(tight);
  if (static_cast<double>(first_tight) >= kAcceptShare * static_cast<double>(solver.gated())) return 0;

  // The solver goes back to the method on every point however this ends.
  // Its runs are least squares (the caller's loss) and never switch to the
  // refinement; the first answer's state comes back unless it is replaced
  // (then the refinement is tested afresh at the new answer).
  struct Restore {
    LevelSolver& solver;
    RegistrationMethod method;
    bool armed;
    std::pair<RobustLoss, bool> first;
    const bool& replaced;
    RobustLoss caller;
    ~Restore() {
      solver.set_method(method);
      solver.set_source_stride(1);
      solver.set_iteration_cap(0);
      solver.arm_refinement(armed);
      solver.set_refinement_state(replaced ? std::make_pair(caller, false) : first);
    }
  } restore{solver, method, solver.refinement_armed(), solver.refinement_state(), replaced, solver.caller_loss()};
  solver.arm_refinement(false);
  solver.set_refinement_state({solver.caller_loss(), true});
  Eigen::Matrix3d r = start_rotation;
  Eigen::Vector3d t = start_translation;
  bool c = false;
  int ran = 0;
  try {
    solver.set_method(RegistrationMethod::point_to_point);
    solver.set_source_stride(kSecondStartStride);
    ran += solver.run(r, t, c);
    solver.set_method(method);
    solver.set_source_stride(kSecondStartStride);
    ran += solver.run(r, t, c);
    solver.set_source_stride(1);
    solver.evaluate_at(r, t);
    if (solver.count_within(tight) <= first_tight) return ran;
    solver.set_iteration_cap(kSecondStartRefinement);
    ran += solver.run(r, t, c);
    if (!c || solver.count_within(tight) <= first_tight) return ran;
  } catch (const DegenerateInput&) {
    return ran;  // the second start lost its correspondences (a small cloud's subsample): the first answer stands
  }
  rotation = r;
  translation = t;
  converged = c;
  replaced = true;
  return ran;
}

}  // namespace

RegistrationResult icp(const PointCloud& source, const PointCloud& target, const RegistrationOptions& options) {
  Eigen::Matrix3d rotation = orthonormalized(options.initial_rotation);
  Eigen::Vector3d translation = options.initial_translation;
  const std::size_t work = static_cast<std::size_t>(std::max(source.size(), target.size()));
  WorkerPool pool(worker_count(options.threads, work));
  const double diagonal = bounding_box_diagonal(target.points);

  RegistrationResult result;
  FinalHessian plane, own;
  const std::size_t levels = std::max<std::size_t>(1, options.voxel_sizes.size());
  bool converged = false;
  for (std::size_t level = 0; level < levels; ++level) {
    const bool voxels = !options.voxel_sizes.empty();
    const double voxel = voxels ? options.voxel_sizes[level] : 0.0;
    PointCloud source_level, target_level;
    if (voxels) {
      source_level = voxel_downsample(source, voxel);
      target_level = voxel_downsample(target, voxel);
    }
    const PointCloud& s = voxels ? source_level : source;
    const PointCloud& t = voxels ? target_level : target;
    // The documented automatic gate; a target of one repeated point has no
    // extent, and then every pair is a correspondence.
    double max_distance = options.max_correspondence_distance;
    if (!(max_distance > 0.0)) max_distance = voxels ? 3.0 * voxel : 0.05 * diagonal;
    if (!(max_distance > 0.0)) max_distance = kInfinity;

    LevelSolver solver(s, t, options, max_distance, pool);
    solver.arm_refinement(level + 1 == levels && refinement_applies(options));
    const Eigen::Matrix3d start_rotation = rotation;
    const Eigen::Vector3d start_translation = translation;
    // The basin is decided at the first (coarsest) level; finer levels refine.
    const bool two_starts = level == 0 && second_start_applies(options);
    // The first run looks at its answer after kFirstLook iterations: one still
    // moving then is where the second start wins, and the rest of a run that
    // would not converge is saved; when the second start loses, the first run
    // goes on to max_iterations from where it stood.
    if (two_starts) solver.set_iteration_cap(kFirstLook);
    const int first = solver.run(rotation, translation, converged);
    solver.set_iteration_cap(0);
    result.iterations += first;
    if (two_starts) {
      bool replaced = false;
      result.iterations += second_start(solver, options.method, start_rotation, start_translation, rotation,
                                        translation, converged, replaced);
      if (!replaced && !converged && first < options.max_iterations) {
        solver.set_iteration_cap(options.max_iterations - first);
        result.iterations += solver.run(rotation, translation, converged);
        solver.set_iteration_cap(0);
      }
    }
    if (level + 1 == levels) {
      result.iterations += solver.refine(rotation, translation);
      result.refinement = solver.refinement_description();
      if (options.method == RegistrationMethod::generalized) {
        const int raw = solver.refine_generalized(rotation, translation);
        result.iterations += raw;
        if (raw > 0)
          result.refinement = std::to_string(raw) + " last iterations on the neighbourhoods' measured covariances" +
                              (solver.raw_inliers_only()
                                   ? std::string(", over the inlier pairs (the plane residuals have a tail: outliers "
                                                 "or partial overlap)")
                                   : std::string());
      }
      result.max_correspondence_distance = max_distance;
      solver.finish(rotation, translation, &result, &plane, &own);
    }
  }
  result.converged = converged;
  result.rotation = rotation;
  result.quaternion = canonical(Eigen::Quaterniond(so3::quat_from_matrix(rotation)).normalized());
  result.translation = translation;

  const bool rotation_only = !options.estimate_translation;
  result.has_covariance = icp_covariance(own, rotation_only, &result.covariance);
  result.degeneracy = degeneracy_report(plane, rotation_only, options.degeneracy_threshold);

  if (!result.converged)
    result.warnings.push_back("did not converge in " + std::to_string(options.max_iterations) +
                              " iterations (the finest level): raise max_iterations or check the initial guess");
  if (result.fitness < 0.3)
    result.warnings.push_back("fitness " + format_number(result.fitness) +
                              ": little overlap at the answer (or a poor initial guess)");
  if (result.degeneracy.degenerate) result.warnings.push_back(degeneracy_warning(result.degeneracy));
  if (!result.has_covariance)
    result.warnings.push_back("no covariance: the Gauss-Newton Hessian is singular at the answer");
  return result;
}

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
