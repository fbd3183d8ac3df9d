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
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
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
  Eigen::Vector3d spread_sum;   ///< sum (s - s0)
  double source_squares = 0.0;  ///< sum |s - s0|^2

  void clear_accumulation() {
    kept = 0;
    kept_d2 = weight = weighted_cost = robust_cost = plane_cost = source_squares = 0.0;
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

Eigen::Matrix3d orthonormalized(const Eigen::Matrix3d& r) {
  return so3::quat_from_matrix(r).normalized().toRotationMatrix();
}

/// One ICP run on one voxel level.
class LevelSolver {
 public:
  LevelSolver(const PointCloud& source, const PointCloud& target, const RegistrationOptions& options,
              double max_distance, WorkerPool& pool)
      : source_(source.points),
        target_(target.points),
        options_(options),
        method_(options.method == RegistrationMethod::global ? RegistrationMethod::point_to_plane : options.method),
        max_squared_distance_(max_distance * max_distance),
        pool_(pool),
        tree_(target.points) {
    const std::size_t n = static_cast<std::size_t>(source_.cols());
    blocks_ = (n + kBlock - 1) / kBlock;
    sums_.resize(blocks_);
    match_.assign(n, kNoMatch);
    squared_distance_.assign(n, kInfinity);
    scratch_.reserve(n);
    source_reference_ = source_.rowwise().mean();
    target_reference_ = target_.rowwise().mean();
    source_radius_ = std::sqrt((source_.colwise() - source_reference_).colwise().squaredNorm().mean());
    if (!(source_radius_ > 0.0)) source_radius_ = 1.0;

    const int workers = pool.workers();
    target_centroids_ = target_;
    if (target.has_normals()) {
      target_normals_ = unit_normals(target.normals);
      target_normals_ready_ = true;
    } else if (method_ != RegistrationMethod::point_to_point) {
      pca_normals(target_, tree_, options.normal_neighbors, workers, &target_normals_, nullptr, &target_centroids_);
      target_normals_ready_ = true;
    }
    if (method_ == RegistrationMethod::generalized) {
      if (source.has_normals()) {
        source_normals_ = unit_normals(source.normals);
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
    constexpr int kStall = 6;
    int stalled = 0;
    double best_objective = objective;
    Eigen::Matrix3d best_rotation = rotation;
    Eigen::Vector3d best_translation = translation;
    for (int iteration = 0; iteration < options_.max_iterations; ++iteration) {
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
      rmse = new_rmse;
      if (small_step || flat) {
        converged = true;
        break;
      }
      // A cycle between correspondence sets (the pose alternating between
      // two or more nearby answers, the RMSE with it) meets neither test:
      // stop when the best objective has not improved for kStall
      // iterations, and answer the best pose seen.
      if (objective < best_objective * (1.0 - options_.relative_rmse)) {
        best_objective = objective;
        best_rotation = rotation;
        best_translation = translation;
        stalled = 0;
      } else if (++stalled >= kStall) {
        converged = true;
        break;
      }
    }
    if (objective > best_objective) {
      rotation = best_rotation;
      translation = best_translation;
      if (!evaluate(rotation, translation, false)) throw_too_few();
    }
    return iterations;
  }

  /// The statistics and Hessians at (R, t), after run().
  void finish(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, RegistrationResult* result,
              FinalHessian* plane, FinalHessian* own) {
    if (!target_normals_ready_) {
      // Point-to-point: normals only where the answer's correspondences are.
      std::vector<std::uint32_t> used;
      std::vector<char> seen(static_cast<std::size_t>(target_.cols()), 0);
      for (std::uint32_t j : match_)
        if (j != kNoMatch && !seen[j]) {
          seen[j] = 1;
          used.push_back(j);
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

    plane->count = own->count = totals_.kept;
    plane->weight_sum = own->weight_sum = totals_.weight;
    const double count = static_cast<double>(std::max<std::size_t>(totals_.kept, 1));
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
      own->hessian = plane->hessian;
      own->weighted_squared_residuals = plane->weighted_squared_residuals;
    }
  }

 private:
  /// The search, the trimming threshold and the sums over the kept pairs;
  /// false when fewer than 3 pairs are kept or every weight is 0.
  bool evaluate(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, bool final_pass) {
    search(rotation, translation);
    trim();
    accumulate(rotation, translation, final_pass);
    return totals_.kept >= 3 && totals_.weight > 0.0;
  }

  [[noreturn]] void throw_too_few() const {
    if (totals_.kept >= 3)
      throw DegenerateInput("register: every correspondence has zero weight under the loss " +
                            to_string(options_.loss) + ": its scale is too small for the residuals");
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
    const double at_gate = options_.loss.robust() ? options_.loss.rho(max_squared_distance_) : max_squared_distance_;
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
          const Eigen::Vector3d moved = rotation * source_.col(static_cast<Eigen::Index>(i)) + translation;
          std::uint32_t j;
          double d2;
          if (tree_.nearest_within(moved, max_squared_distance_, j, d2)) {
            match_[i] = j;
            squared_distance_[i] = d2;
            ++sums.gated;
            sums.gated_d2 += d2;
          } else {
            match_[i] = kNoMatch;
            squared_distance_[i] = kInfinity;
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
    const std::size_t n = static_cast<std::size_t>(source_.cols());
    expected_kept_ = n;
    if (!(options_.overlap < 1.0)) return;
    const std::size_t keep = static_cast<std::size_t>(std::ceil(options_.overlap * static_cast<double>(n)));
    expected_kept_ = keep;
    if (keep == 0 || totals_.gated <= keep) return;
    scratch_.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (match_[i] != kNoMatch) scratch_.push_back(squared_distance_[i]);
    std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(keep - 1), scratch_.end());
    // Kept: d2 <= threshold; stored as the strict bound nextafter(threshold).
    keep_below_ = std::nextafter(scratch_[keep - 1], kInfinity);
  }

  void accumulate(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation, bool final_pass) {
    const std::size_t n = static_cast<std::size_t>(source_.cols());
    const Eigen::Matrix3d rotation_t = rotation.transpose();
    const bool robust = options_.loss.robust();
    const RobustLoss& loss = options_.loss;
    auto body = [&](std::size_t block_begin, std::size_t block_end, int) {
      for (std::size_t b = block_begin; b < block_end; ++b) {
        BlockSums& sums = sums_[b];
        sums.clear_accumulation();
        const std::size_t end = std::min(n, (b + 1) * kBlock);
        for (std::size_t i = b * kBlock; i < end; ++i) {
          const std::uint32_t j = match_[i];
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
              // Segal's C = I - (1 - eps) n n^T on both sides, the target's
              // rotated into the source frame; M scaled by 2 eps so that
              // r^T M r is the squared distance along a shared normal (data
              // units: the robust loss scale means what it does for
              // point-to-plane, and the fixed scale does not move the minimum).
              const Eigen::Vector3d a = rotation_t * target_normals_.col(j);
              const Eigen::Vector3d c = source_normals_.col(static_cast<Eigen::Index>(i));
              const Eigen::Matrix3d combined = 2.0 * Eigen::Matrix3d::Identity() -
                                               (1.0 - kGicpEpsilon) * (a * a.transpose() + c * c.transpose());
              const Eigen::Matrix3d information = (2.0 * kGicpEpsilon) * combined.inverse();
              const Eigen::Vector3d r = rotation_t * (q - moved);
              const double r2 = r.dot(information * r);
              if (robust) w = loss.weight(r2);
              Eigen::Matrix<double, 3, 6> jacobian;
              jacobian << so3::hat(s), -Eigen::Matrix3d::Identity();
              const Eigen::Matrix<double, 3, 6> weighted = (w * information) * jacobian;
              sums.hessian.noalias() += jacobian.transpose() * weighted;
              sums.gradient.noalias() += weighted.transpose() * r;
              sums.weighted_cost += w * r2;
              sums.robust_cost += robust ? loss.rho(r2) : r2;
              break;
            }
          }
          sums.weight += w;
          if (final_pass) {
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
            sums.plane_hessian.noalias() += (w * jacobian) * jacobian.transpose();
            sums.plane_cost += w * r * r;
            sums.spread_sum += lever - source_reference_;
            sums.source_squares += (lever - source_reference_).squaredNorm();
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

  const Eigen::Matrix3Xd& source_;
  const Eigen::Matrix3Xd& target_;
  const RegistrationOptions& options_;
  RegistrationMethod method_;
  double max_squared_distance_;
  WorkerPool& pool_;
  KdTree tree_;
  std::size_t blocks_ = 0;
  std::vector<BlockSums> sums_;
  BlockSums totals_;
  std::vector<std::uint32_t> match_;
  std::vector<double> squared_distance_;
  std::vector<double> scratch_;
  double keep_below_ = 0.0;
  std::size_t expected_kept_ = 0;
  Eigen::Vector3d source_reference_, target_reference_;
  double source_radius_ = 1.0;
  Eigen::Matrix3Xd target_normals_, source_normals_;
  /// Where each estimated target normal was fitted (the target points
  /// themselves when the normals were given).
  Eigen::Matrix3Xd target_centroids_;
  bool target_normals_ready_ = false;
};

double bounding_box_diagonal(const Eigen::Matrix3Xd& points) {
  return (points.rowwise().maxCoeff() - points.rowwise().minCoeff()).norm();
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
    result.iterations += solver.run(rotation, translation, converged);
    if (level + 1 == levels) {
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
  if (result.degeneracy.degenerate) {
    std::string text = "degenerate geometry, not constrained: ";
    for (std::size_t k = 0; k < result.degeneracy.free_directions.size(); ++k)
      text += (k ? "; " : "") + result.degeneracy.free_directions[k];
    result.warnings.push_back(text);
  }
  if (!result.has_covariance)
    result.warnings.push_back("no covariance: the Gauss-Newton Hessian is singular at the answer");
  return result;
}

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
