// Trajectory evaluation: an estimated trajectory against a reference (ground
// truth), the workflow of evo's evo_ape / evo_rpe and of the TUM RGB-D and
// KITTI odometry benchmarks, on values (times and poses), never on files.
//
// Poses are body -> world (docs/conventions.md): p_world = R p_body + p, the
// pose P = [R p; 0 1]. The steps, each a function of its own:
//
//   1. associate()         nearest timestamps, one to one, |t_ref - (t_est + offset)| <= max_difference
//                          (TUM's associate.py: candidate pairs taken greedily by |dt|);
//                          trajectories without times (KITTI without a times file) pair by index.
//   2. align()             S = (s, R_a, t_a) applied to the estimate, P_est' = S P_est:
//                          R' = R_a R, p' = s R_a p + t_a, fitted on the first N matched pairs:
//                            none      S = identity
//                            origin    S = P_ref,0 P_est,0^-1 (first matched poses coincide; evo --align_origin)
//                            se3       Kabsch on positions, target = reference (evo --align)
//                            sim3      Umeyama on positions, with scale (evo --align --correct_scale)
//                            rotation  R_a only, from the orientations: the chordal mean
//                                      R_a = proj(sum_i R_ref,i R_est,i^T) (for rotation-only trajectories)
//   3. remove the constant body-to-sensor rotation B on request: R_ref,i ~ R_a R_est,i B, B the chordal
//      mean proj(sum_i (R_a R_est,i)^T R_ref,i), proj = core's closest_rotation (SVD, det fix).
//   4. APE (evo's definition): E_i = P_ref,i^-1 P_est,i', errors |trans(E_i)| (metres),
//      angle(rot(E_i)) (radians), ||E_i - I_4||_F (full SE(3), evo's "full").
//      RPE over pairs (i, j): E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), Q the reference, P the estimate,
//      j the first pose delta frames / metres travelled (along the reference) / seconds after i.
//      KITTI drift (devkit evaluate_odometry.cpp): for every 10th first frame i and every length
//      L in 100..800 m, j the first frame whose reference path distance exceeds dist_i + L;
//      errors |trans(E_ij)| / L and angle(rot(E_ij)) / L.
//   5. statistics as evo reports them: rmse, mean, median, std (population), min, max, sse, and p95
//      (numpy's linear percentile).
//
// Every result says how far to trust it: matched and unmatched counts, the largest |dt| of a pair,
// the alignment's scale, residual and conditioning, warnings (poorly conditioned or planar
// alignment, few pairs); a degenerate alignment (collinear positions) is refused with DegenerateInput.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rotkit {
namespace estimate {

/// A trajectory as values. `rotations` (body -> world) is required; `times_s`
/// is empty (no times: pair by index) or one finite time per pose; `positions`
/// is empty (a rotation-only trajectory: no translation errors) or one per pose.
struct Trajectory {
  std::vector<double> times_s;
  std::vector<Eigen::Quaterniond> rotations;
  std::vector<Eigen::Vector3d> positions;

  std::size_t size() const { return rotations.size(); }
  bool has_times() const { return !times_s.empty(); }
  bool has_positions() const { return !positions.empty(); }
};

/// Throws InvalidInput saying what is wrong (sizes, NaN/Inf, zero quaternion), `name` in the message.
void check_trajectory(const Trajectory& trajectory, const std::string& name);

struct AssociationOptions {
  /// Largest |t_ref - (t_est + offset_s)| of a pair, seconds (evo --t_max_diff, default 0.01 s).
  double max_difference_s = 0.01;
  /// Added to every estimate time before matching (evo --t_offset).
  double offset_s = 0.0;
};

/// Pairs (reference_index[k], estimate_index[k]), in increasing reference time.
struct Association {
  std::vector<std::size_t> reference_index;
  std::vector<std::size_t> estimate_index;
  std::size_t unmatched_reference = 0;
  std::size_t unmatched_estimate = 0;
  /// Largest |t_ref - (t_est + offset)| over the pairs (0 when by index).
  double max_time_difference_s = 0.0;
  /// Paired by index (both trajectories without times, equal lengths).
  bool by_index = false;
  std::size_t size() const { return reference_index.size(); }
};

/// One to one nearest-timestamp association. Both trajectories need times
/// (or neither: then by index, and the lengths must be equal). Times need not
/// be sorted. No pair at all throws InvalidInput saying why (both time ranges,
/// the offset and the tolerance).
Association associate(const Trajectory& reference, const Trajectory& estimate, const AssociationOptions& options = {});

enum class AlignmentKind { none, origin, se3, sim3, rotation };
/// "none", "origin", "se3", "sim3", "rotation"; InvalidInput listing them otherwise.
AlignmentKind parse_alignment_kind(std::string_view name);
const char* to_string(AlignmentKind kind);

struct AlignmentOptions {
  AlignmentKind kind = AlignmentKind::none;
  /// Fit on the first N matched pairs only (0: all of them); the transform is applied to every pose.
  std::size_t first_poses = 0;
  /// Below this conditioning ((s2 + d s3) / (s1 + s2) of the fit) a warning says the alignment
  /// is poorly determined (it is still applied; a truly degenerate fit is refused).
  double warn_conditioning = 1e-3;
};

/// The similarity applied to the estimate: P_est' = S P_est, R' = rotation R,
/// p' = scale rotation p + translation.
struct Alignment {
  AlignmentKind kind = AlignmentKind::none;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;
  std::size_t poses_used = 0;
  /// se3 / sim3: the fit's position RMSE (m) and conditioning (FitResult); rotation: the conditioning
  /// of the chordal fit; none / origin: rmse 0 and conditioning 1 (nothing estimated from spread).
  double rmse_m = 0.0;
  double conditioning = 1.0;
  bool coplanar = false;
};

/// The constant body-to-sensor rotation removed from the estimate (R_est' = R_a R_est B).
struct RotationOffset {
  bool removed = false;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double angle_rad = 0.0;
  /// Conditioning of the chordal mean: (s2 + d s3) / (s1 + s2) of sum_i (R_a R_est,i)^T R_ref,i.
  double conditioning = 1.0;
};

enum class Metric { ape, rpe, kitti };
/// "ape", "rpe", "kitti".
Metric parse_metric(std::string_view name);
const char* to_string(Metric metric);

enum class DeltaUnit { frames, metres, seconds };
/// "frames" ("f"), "m" ("metres", "meters"), "s" ("seconds").
DeltaUnit parse_delta_unit(std::string_view name);
const char* to_string(DeltaUnit unit);

struct RpeOptions {
  double delta = 1.0;  ///< frames (a whole number >= 1), metres or seconds (> 0)
  DeltaUnit unit = DeltaUnit::frames;
  /// true: every matched pose starts a pair (TUM's evaluate_rpe.py, evo --all_pairs);
  /// false: disjoint pairs, each starting where the last ended (evo's default).
  bool all_pairs = true;
};

struct KittiOptions {
  std::vector<double> lengths_m = {100, 200, 300, 400, 500, 600, 700, 800};
  std::size_t step_frames = 10;  ///< the devkit's step_size
};

/// rmse, mean, median, std, min, max, sse as evo reports them, and p95; NaN
/// for every field of an empty set.
struct ErrorStatistics {
  std::size_t count = 0;
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0, sse = 0, p95 = 0;
};
/// Statistics of `values` (the order of `values` does not matter).
ErrorStatistics error_statistics(const std::vector<double>& values);

/// Per length of the KITTI metric: the segments found and their mean drifts.
struct KittiLength {
  double length_m = 0;
  std::size_t segments = 0;
  double translation_drift = 0;        ///< mean |trans(E)| / L (a fraction: x 100 for %)
  double rotation_drift_rad_per_m = 0; ///< mean angle(rot(E)) / L
};
struct KittiDrift {
  std::vector<KittiLength> lengths;
  std::size_t segments = 0;  ///< over every length
  double translation_drift = 0;        ///< mean over every segment (the devkit's t_err)
  double rotation_drift_rad_per_m = 0; ///< the devkit's r_err
};

struct EvaluationOptions {
  AssociationOptions association;
  AlignmentOptions alignment;
  bool remove_rotation_offset = false;
  Metric metric = Metric::ape;
  RpeOptions rpe;
  KittiOptions kitti;
};

/// Per pose (APE) or per pair (RPE, KITTI segments): indices into the two input
/// trajectories, the reference time of the first pose, and the three errors.
/// For APE first == second. `translation_m` is empty for rotation-only trajectories.
struct PoseErrors {
  std::vector<double> times_s;  ///< reference time of the first pose (index when there are no times)
  std::vector<std::size_t> reference_first, reference_second;
  std::vector<std::size_t> estimate_first, estimate_second;
  std::vector<double> translation_m;
  std::vector<double> rotation_rad;
  std::vector<double> full;  ///< ||E - I_4||_F (||R_E - I||_F for rotation-only)
  std::vector<double> length_m;  ///< KITTI: the segment length L; empty otherwise
  std::size_t size() const { return rotation_rad.size(); }
};

struct EvaluationResult {
  Metric metric = Metric::ape;
  Association association;
  Alignment alignment;
  RotationOffset offset;
  bool has_positions = false;
  PoseErrors errors;
  ErrorStatistics translation, rotation, full;
  KittiDrift kitti;  ///< metric kitti only
  /// The matched poses: the reference and the estimate after alignment (and offset
  /// removal), in the association's order, for plots and further analysis.
  Trajectory matched_reference, matched_estimate;
  /// Why a number may be less trustworthy than it looks (one sentence each).
  std::vector<std::string> warnings;
};

/// Steps 1 to 5 above. Throws InvalidInput for bad input or options, no match
/// at all (saying why), alignments that need positions on rotation-only
/// trajectories, and too few pairs (se3/sim3/rotation need 3; RPE needs one
/// pair); DegenerateInput for a degenerate alignment (saying which).
EvaluationResult evaluate_trajectory(const Trajectory& reference, const Trajectory& estimate,
                                     const EvaluationOptions& options = {});

// ---- the steps on their own (matched trajectories: pose k of one pairs pose k of the other) ----

/// Fits the alignment of `estimate` onto `reference` (equal lengths).
Alignment align(const Trajectory& reference, const Trajectory& estimate, const AlignmentOptions& options,
                std::vector<std::string>* warnings = nullptr);
/// S applied to every pose.
Trajectory apply_alignment(const Alignment& alignment, const Trajectory& trajectory);
/// B = proj(sum_i R_est,i^T R_ref,i) and the estimate with R_est,i B.
RotationOffset fit_rotation_offset(const Trajectory& reference, const Trajectory& estimate);
/// APE of matched trajectories.
PoseErrors absolute_pose_errors(const Trajectory& reference, const Trajectory& estimate);
/// RPE of matched trajectories; times (for the seconds unit) and path lengths are the reference's.
PoseErrors relative_pose_errors(const Trajectory& reference, const Trajectory& estimate, const RpeOptions& options);
/// KITTI drift of matched trajectories (positions required); `errors` (optional) gets every segment.
KittiDrift kitti_drift(const Trajectory& reference, const Trajectory& estimate, const KittiOptions& options = {},
                       PoseErrors* errors = nullptr);

}  // namespace estimate
}  // namespace rotkit
