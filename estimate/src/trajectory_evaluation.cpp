// Trajectory evaluation (trajectory_evaluation.h): association, alignment,
// body-to-sensor offset, APE / RPE / KITTI drift, statistics.
#include "rotkit/estimate/trajectory_evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numeric>
#include <string>

#include <Eigen/SVD>

#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/registry.h"
#include "rotkit/estimate/point_set.h"

namespace rotkit {
namespace estimate {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Each estimate pose considers at most this many nearest reference poses inside
// the tolerance window; TUM's associate.py considers every pose inside it,
// which differs only when all of them are already taken by closer pairs.
constexpr std::size_t kCandidatesPerPose = 16;

// The rotation angle of a unit quaternion q: 2 atan2(|v|, |w|), exact near 0
// and near pi (never acos).
inline double quaternion_angle(const Eigen::Quaterniond& q) {
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

// ||E - I_4||_F for E = [R t; 0 1]: ||R - I||_F^2 = 8 sin^2(theta/2) (docs/conventions.md's chordal
// distance), so the full error is sqrt(8 sin^2(theta/2) + |t|^2).
inline double full_error(double angle_rad, double translation_m) {
  const double s = std::sin(0.5 * angle_rad);
  return std::sqrt(8.0 * s * s + translation_m * translation_m);
}
// The same from the unit quaternion of R: sin(theta/2) = |q.vec|, no trigonometry.
inline double full_error(const Eigen::Quaterniond& q, double translation_m) {
  return std::sqrt(8.0 * q.vec().squaredNorm() + translation_m * translation_m);
}

// (s2 + d s3) / (s1 + s2) of a 3x3 matrix (fit_result.h's conditioning), 0 for a zero matrix.
double chordal_conditioning(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  const double d = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const double denominator = s(0) + s(1);
  return denominator > 0 ? std::max(0.0, (s(1) + d * s(2)) / denominator) : 0.0;
}

// The chordal mean rotation: argmin_R sum ||R - M_i||_F^2 = proj(sum M_i).
Eigen::Matrix3d chordal_projection(const Eigen::Matrix3d& sum, const char* what) {
  try {
    return closest_rotation(sum);
  } catch (const DegenerateInput& e) {
    throw DegenerateInput(std::string(what) + " is not unique: " + e.what());
  }
}

// Times to 15 significant digits: Unix times (1.3e9 s) keep their milliseconds.
std::string time_text(double t) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.15g", t);
  return buf;
}
std::string range_text(const std::vector<double>& t, double offset) {
  const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
  return "[" + time_text(*lo + offset) + ", " + time_text(*hi + offset) + "] s";
}

struct AlignmentName {
  const char* name;
  AlignmentKind kind;
};
const std::vector<AlignmentName>& alignment_names() {
  static const std::vector<AlignmentName> table = {{"none", AlignmentKind::none},
                                                   {"origin", AlignmentKind::origin},
                                                   {"se3", AlignmentKind::se3},
                                                   {"sim3", AlignmentKind::sim3},
                                                   {"rotation", AlignmentKind::rotation}};
  return table;
}
struct MetricName {
  const char* name;
  Metric metric;
};
const std::vector<MetricName>& metric_names() {
  static const std::vector<MetricName> table = {{"ape", Metric::ape}, {"rpe", Metric::rpe}, {"kitti", Metric::kitti}};
  return table;
}
struct DeltaUnitName {
  const char* name;
  DeltaUnit unit;
};
const std::vector<DeltaUnitName>& delta_unit_names() {
  static const std::vector<DeltaUnitName> table = {
      {"frames", DeltaUnit::frames}, {"f", DeltaUnit::frames},      {"m", DeltaUnit::metres},
      {"metres", DeltaUnit::metres}, {"meters", DeltaUnit::metres}, {"s", DeltaUnit::seconds},
      {"seconds", DeltaUnit::seconds}};
  return table;
}

// Cumulative path length along the positions (the devkit's trajectoryDistances).
std::vector<double> path_distances(const std::vector<Eigen::Vector3d>& p) {
  std::vector<double> d(p.size(), 0.0);
  for (std::size_t i = 1; i < p.size(); ++i) d[i] = d[i - 1] + (p[i] - p[i - 1]).norm();
  return d;
}

// Relative error E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j): angle, |trans| (NaN without positions).
void relative_error(const Trajectory& ref, const Trajectory& est, std::size_t i, std::size_t j, double* angle,
                    double* translation) {
  const Eigen::Quaterniond dq_ref = ref.rotations[i].conjugate() * ref.rotations[j];
  const Eigen::Quaterniond dq_est = est.rotations[i].conjugate() * est.rotations[j];
  *angle = quaternion_angle(dq_ref.conjugate() * dq_est);
  if (ref.has_positions() && est.has_positions()) {
    // trans(E) = dR_ref^T (dt_est - dt_ref), with dt = R_i^T (p_j - p_i); the norm drops dR_ref^T.
    const Eigen::Vector3d dt_ref = ref.rotations[i].conjugate() * (ref.positions[j] - ref.positions[i]);
    const Eigen::Vector3d dt_est = est.rotations[i].conjugate() * (est.positions[j] - est.positions[i]);
    *translation = (dt_est - dt_ref).norm();
  } else {
    *translation = kNaN;
  }
}

void check_matched(const Trajectory& ref, const Trajectory& est) {
  if (ref.size() != est.size()) {
    throw InvalidInput("matched trajectories differ in length (" + std::to_string(ref.size()) + " and " +
                       std::to_string(est.size()) + " poses)");
  }
  if (ref.has_positions() != est.has_positions()) {
    throw InvalidInput("matched trajectories: one has positions and the other does not");
  }
}

}  // namespace

// ---- names ----

AlignmentKind parse_alignment_kind(std::string_view name) {
  return lookup_in_registry(alignment_names(), name, "alignment").kind;
}
const char* to_string(AlignmentKind kind) {
  for (const auto& e : alignment_names()) if (e.kind == kind) return e.name;
  return "?";
}
Metric parse_metric(std::string_view name) { return lookup_in_registry(metric_names(), name, "metric").metric; }
const char* to_string(Metric metric) {
  for (const auto& e : metric_names()) if (e.metric == metric) return e.name;
  return "?";
}
DeltaUnit parse_delta_unit(std::string_view name) {
  return lookup_in_registry(delta_unit_names(), name, "delta unit").unit;
}
const char* to_string(DeltaUnit unit) {
  switch (unit) {
    case DeltaUnit::frames: return "frames";
    case DeltaUnit::metres: return "m";
    case DeltaUnit::seconds: return "s";
  }
  return "?";
}

// ---- checks ----

void check_trajectory(const Trajectory& t, const std::string& name) {
  if (t.rotations.empty()) throw InvalidInput(name + ": the trajectory has no poses");
  if (t.has_times() && t.times_s.size() != t.size()) {
    throw InvalidInput(name + ": " + std::to_string(t.times_s.size()) + " times for " + std::to_string(t.size()) +
                       " poses");
  }
  if (t.has_positions() && t.positions.size() != t.size()) {
    throw InvalidInput(name + ": " + std::to_string(t.positions.size()) + " positions for " +
                       std::to_string(t.size()) + " poses");
  }
  for (std::size_t i = 0; i < t.size(); ++i) {
    const Eigen::Quaterniond& q = t.rotations[i];
    if (!q.coeffs().allFinite()) throw InvalidInput(name + ": pose " + std::to_string(i) + ": rotation is not finite");
    const double n = q.norm();
    if (!(std::abs(n - 1.0) <= 1e-6)) {
      throw InvalidInput(name + ": pose " + std::to_string(i) + ": quaternion norm " + format_number(n) +
                         " is not 1 (normalize it first)");
    }
    if (t.has_times() && !std::isfinite(t.times_s[i])) {
      throw InvalidInput(name + ": pose " + std::to_string(i) + ": time is not finite");
    }
    if (t.has_positions() && !t.positions[i].allFinite()) {
      throw InvalidInput(name + ": pose " + std::to_string(i) + ": position is not finite");
    }
  }
}

// ---- statistics ----

ErrorStatistics error_statistics(const std::vector<double>& values) {
  ErrorStatistics s;
  s.count = values.size();
  if (values.empty()) {
    s.rmse = s.mean = s.median = s.std = s.min = s.max = s.sse = s.p95 = kNaN;
    return s;
  }
  const double n = static_cast<double>(values.size());
  double sum = 0, sse = 0;
  s.min = s.max = values[0];
  for (double v : values) {
    sum += v;
    sse += v * v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  s.sse = sse;
  s.mean = sum / n;
  s.rmse = std::sqrt(sse / n);
  double var = 0;  // two-pass: exact for errors of any size
  for (double v : values) var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / n);
  // numpy's percentile (linear): position h = (n - 1) q between the sorted values floor(h) and floor(h) + 1.
  // Selection, not a sort: each nth_element only searches the part above the previous one.
  std::vector<double> sorted = values;
  std::size_t searched_from = 0;
  auto percentile = [&](double q) {
    const double h = (n - 1.0) * q;
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    const auto begin = sorted.begin() + static_cast<std::ptrdiff_t>(searched_from);
    std::nth_element(begin, sorted.begin() + static_cast<std::ptrdiff_t>(lo), sorted.end());
    searched_from = lo;
    const double a = sorted[lo];
    if (lo + 1 >= sorted.size()) return a;
    const double b = *std::min_element(sorted.begin() + static_cast<std::ptrdiff_t>(lo) + 1, sorted.end());
    return a + (h - static_cast<double>(lo)) * (b - a);
  };
  s.median = percentile(0.5);
  s.p95 = percentile(0.95);  // after the median: only the upper half is searched
  return s;
}

// ---- association ----

Association associate(const Trajectory& reference, const Trajectory& estimate, const AssociationOptions& options) {
  if (!(options.max_difference_s >= 0) || !std::isfinite(options.max_difference_s)) {
    throw InvalidInput("association: max_difference_s must be finite and >= 0, not " +
                       format_number(options.max_difference_s));
  }
  if (!std::isfinite(options.offset_s)) throw InvalidInput("association: offset_s must be finite");
  Association a;
  if (!reference.has_times() || !estimate.has_times()) {
    if (reference.has_times() != estimate.has_times()) {
      throw InvalidInput(std::string("association: the ") + (reference.has_times() ? "estimate" : "reference") +
                         " has no times and the other has (give the times of both, e.g. a KITTI times file)");
    }
    if (reference.size() != estimate.size()) {
      throw InvalidInput("association by index (no times) needs equally long trajectories: the reference has " +
                         std::to_string(reference.size()) + " poses, the estimate " + std::to_string(estimate.size()) +
                         " (give a times file)");
    }
    a.by_index = true;
    a.reference_index.resize(reference.size());
    std::iota(a.reference_index.begin(), a.reference_index.end(), std::size_t{0});
    a.estimate_index = a.reference_index;
    return a;
  }
  const std::vector<double>& tr = reference.times_s;
  const std::vector<double>& te = estimate.times_s;
  const double offset = options.offset_s;
  const double tolerance = options.max_difference_s;
  // Sorted orders (most files are sorted already: then the sort is skipped).
  auto order_of = [](const std::vector<double>& t) {
    std::vector<std::uint32_t> order(t.size());
    std::iota(order.begin(), order.end(), 0u);
    if (!std::is_sorted(t.begin(), t.end())) {
      std::stable_sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) { return t[x] < t[y]; });
    }
    return order;
  };
  if (tr.size() > std::numeric_limits<std::uint32_t>::max() || te.size() > std::numeric_limits<std::uint32_t>::max()) {
    throw InvalidInput("association: more than 2^32 poses");
  }
  const std::vector<std::uint32_t> ro = order_of(tr), eo = order_of(te);
  std::vector<double> tr_sorted(tr.size());
  for (std::size_t k = 0; k < ro.size(); ++k) tr_sorted[k] = tr[ro[k]];

  struct Candidate {
    double dt;
    std::uint32_t r, e;  // positions in the sorted orders
  };
  std::vector<Candidate> candidates;
  candidates.reserve(2 * te.size() + 16);  // typically the neighbours on either side
  std::size_t lower = 0;
  for (std::uint32_t ke = 0; ke < eo.size(); ++ke) {
    const double t = te[eo[ke]] + offset;
    while (lower < tr_sorted.size() && tr_sorted[lower] < t) ++lower;  // first reference time >= t
    // Expand outwards from the insertion point, nearest first.
    std::size_t left = lower, right = lower, taken = 0;
    while (taken < kCandidatesPerPose) {
      const double dl = left > 0 ? t - tr_sorted[left - 1] : HUGE_VAL;
      const double dr = right < tr_sorted.size() ? tr_sorted[right] - t : HUGE_VAL;
      if (!(std::min(dl, dr) <= tolerance)) break;
      if (dl <= dr) {
        --left;
        candidates.push_back({dl, static_cast<std::uint32_t>(left), ke});
      } else {
        candidates.push_back({dr, static_cast<std::uint32_t>(right), ke});
        ++right;
      }
      ++taken;
    }
  }
  // Greedy by |dt| (ties: earlier reference, then earlier estimate, for a deterministic answer), in two
  // passes that give the same pairs as one sort of every candidate: a pair whose two ends are each
  // other's nearest (in that order) comes before every candidate that shares an end, so greedy takes it;
  // only the candidates between poses left over need the sort.
  auto before = [](const Candidate& x, const Candidate& y) {
    if (x.dt != y.dt) return x.dt < y.dt;
    if (x.r != y.r) return x.r < y.r;
    return x.e < y.e;
  };
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> best_for_ref(tr.size(), kNone);  // index into candidates
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    std::uint32_t& b = best_for_ref[candidates[c].r];
    if (b == kNone || before(candidates[c], candidates[b])) b = static_cast<std::uint32_t>(c);
  }
  std::vector<std::uint32_t> match_of_ref(tr.size(), kNone);
  std::vector<char> est_used(te.size(), 0);
  std::size_t matched = 0;
  auto take = [&](const Candidate& c) {
    match_of_ref[c.r] = c.e;
    est_used[c.e] = 1;
    a.max_time_difference_s = std::max(a.max_time_difference_s, c.dt);
    ++matched;
  };
  // Each estimate's candidates are contiguous, nearest first (the expansion above breaks ties
  // towards the earlier reference, as `before` does).
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const bool first_of_estimate = c == 0 || candidates[c - 1].e != candidates[c].e;
    if (first_of_estimate && best_for_ref[candidates[c].r] == c) take(candidates[c]);
  }
  std::vector<Candidate> rest;
  for (const Candidate& c : candidates) {
    if (match_of_ref[c.r] == kNone && !est_used[c.e]) rest.push_back(c);
  }
  std::sort(rest.begin(), rest.end(), before);
  for (const Candidate& c : rest) {
    if (match_of_ref[c.r] == kNone && !est_used[c.e]) take(c);
  }
  if (matched == 0) {
    throw InvalidInput("no pose matched by timestamp: the reference spans " + range_text(tr, 0.0) +
                       ", the estimate (with offset " + format_number(offset) + " s) " + range_text(te, offset) +
                       ", and no pair is within " + format_number(tolerance) +
                       " s (check the time units, --offset and --max-diff)");
  }
  a.reference_index.reserve(matched);
  a.estimate_index.reserve(matched);
  for (std::size_t kr = 0; kr < match_of_ref.size(); ++kr) {
    if (match_of_ref[kr] == kNone) continue;
    a.reference_index.push_back(ro[kr]);
    a.estimate_index.push_back(eo[match_of_ref[kr]]);
  }
  a.unmatched_reference = tr.size() - matched;
  a.unmatched_estimate = te.size() - matched;
  return a;
}

// ---- alignment ----

Alignment align(const Trajectory& reference, const Trajectory& estimate, const AlignmentOptions& options,
                std::vector<std::string>* warnings) {
  check_matched(reference, estimate);
  Alignment a;
  a.kind = options.kind;
  const std::size_t n = reference.size();
  const std::size_t used = options.first_poses == 0 ? n : std::min(options.first_poses, n);
  auto warn = [&](const std::string& w) {
    if (warnings) warnings->push_back(w);
  };
  if (options.first_poses > n) {
    warn("--align-first " + std::to_string(options.first_poses) + " is more than the " + std::to_string(n) +
         " matched poses: all of them were used");
  }
  const std::string kind_name = to_string(options.kind);
  switch (options.kind) {
    case AlignmentKind::none:
      return a;
    case AlignmentKind::origin: {
      if (n == 0) throw InvalidInput("origin alignment needs a matched pose");
      a.poses_used = 1;
      a.rotation = (reference.rotations[0] * estimate.rotations[0].conjugate()).toRotationMatrix();
      if (reference.has_positions()) a.translation = reference.positions[0] - a.rotation * estimate.positions[0];
      return a;
    }
    case AlignmentKind::se3:
    case AlignmentKind::sim3: {
      if (!reference.has_positions()) {
        throw InvalidInput(kind_name + " alignment needs positions; these trajectories have rotations only (use "
                           "--align rotation)");
      }
      if (used < 3) {
        throw InvalidInput(kind_name + " alignment needs at least 3 matched poses, " + std::to_string(used) +
                           (options.first_poses ? " (--align-first)" : "") + " given");
      }
      Eigen::Matrix3Xd source(3, static_cast<Eigen::Index>(used)), target(3, static_cast<Eigen::Index>(used));
      for (std::size_t i = 0; i < used; ++i) {
        source.col(static_cast<Eigen::Index>(i)) = estimate.positions[i];
        target.col(static_cast<Eigen::Index>(i)) = reference.positions[i];
      }
      FitResult fit;
      try {
        fit = options.kind == AlignmentKind::se3 ? estimate::kabsch(source, target) : estimate::umeyama(source, target);
      } catch (const DegenerateInput& e) {
        throw DegenerateInput(kind_name + " alignment refused: the positions of the " + std::to_string(used) +
                              " poses used do not fix it (" + e.what() + ")");
      }
      a.poses_used = used;
      a.rotation = fit.rotation;
      a.translation = fit.translation;
      a.scale = fit.has_scale ? fit.scale : 1.0;
      a.rmse_m = fit.rmse;
      a.conditioning = fit.conditioning;
      a.coplanar = fit.coplanar;
      if (fit.reflection_fits_better) {
        warn(kind_name + " alignment: a reflection would fit the positions better than any rotation (a handedness "
                         "error in one of the trajectories?)");
      }
      break;
    }
    case AlignmentKind::rotation: {
      if (used < 1) throw InvalidInput("rotation alignment needs a matched pose");
      Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
      for (std::size_t i = 0; i < used; ++i) {
        sum += (reference.rotations[i] * estimate.rotations[i].conjugate()).toRotationMatrix();
      }
      a.rotation = chordal_projection(sum, "the rotation alignment (chordal mean of R_ref R_est^T)");
      a.poses_used = used;
      a.conditioning = chordal_conditioning(sum);
      break;
    }
  }
  if (a.conditioning < options.warn_conditioning) {
    warn(kind_name + " alignment is poorly conditioned (" + format_number(a.conditioning) +
         "): the poses used barely fix its rotation");
  }
  return a;
}

Trajectory apply_alignment(const Alignment& alignment, const Trajectory& trajectory) {
  Trajectory out;
  out.times_s = trajectory.times_s;
  const Eigen::Quaterniond q(alignment.rotation);
  out.rotations.resize(trajectory.size());
  for (std::size_t i = 0; i < trajectory.size(); ++i) out.rotations[i] = (q * trajectory.rotations[i]).normalized();
  out.positions.resize(trajectory.positions.size());
  const Eigen::Matrix3d sr = alignment.scale * alignment.rotation;
  for (std::size_t i = 0; i < trajectory.positions.size(); ++i) {
    out.positions[i] = sr * trajectory.positions[i] + alignment.translation;
  }
  return out;
}

RotationOffset fit_rotation_offset(const Trajectory& reference, const Trajectory& estimate) {
  if (reference.size() != estimate.size() || reference.size() == 0) {
    throw InvalidInput("rotation offset: needs matched, non-empty trajectories");
  }
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < reference.size(); ++i) {
    sum += (estimate.rotations[i].conjugate() * reference.rotations[i]).toRotationMatrix();
  }
  RotationOffset o;
  o.removed = true;
  o.rotation = chordal_projection(sum, "the body-to-sensor rotation (chordal mean of R_est^T R_ref)");
  o.angle_rad = quaternion_angle(Eigen::Quaterniond(o.rotation));
  o.conditioning = chordal_conditioning(sum);
  return o;
}

// ---- errors ----

PoseErrors absolute_pose_errors(const Trajectory& reference, const Trajectory& estimate) {
  check_matched(reference, estimate);
  const std::size_t n = reference.size();
  const bool positions = reference.has_positions();
  PoseErrors e;
  e.times_s.resize(n);
  e.reference_first.resize(n);
  std::iota(e.reference_first.begin(), e.reference_first.end(), std::size_t{0});
  e.rotation_rad.resize(n);
  e.full.resize(n);
  if (positions) e.translation_m.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    e.times_s[i] = reference.has_times() ? reference.times_s[i] : static_cast<double>(i);
    // E = P_ref^-1 P_est: rot(E) = R_ref^T R_est, trans(E) = R_ref^T (p_est - p_ref), |trans| = |p_est - p_ref|.
    const Eigen::Quaterniond q = reference.rotations[i].conjugate() * estimate.rotations[i];
    e.rotation_rad[i] = quaternion_angle(q);
    const double t = positions ? (estimate.positions[i] - reference.positions[i]).norm() : 0.0;
    if (positions) e.translation_m[i] = t;
    e.full[i] = full_error(q, t);
  }
  e.reference_second = e.reference_first;
  e.estimate_first = e.reference_first;
  e.estimate_second = e.reference_first;
  return e;
}

PoseErrors relative_pose_errors(const Trajectory& reference, const Trajectory& estimate, const RpeOptions& options) {
  check_matched(reference, estimate);
  const std::size_t n = reference.size();
  if (!(options.delta > 0) || !std::isfinite(options.delta)) {
    throw InvalidInput("RPE: delta must be finite and > 0, not " + format_number(options.delta));
  }
  if (options.unit == DeltaUnit::frames && options.delta != std::floor(options.delta)) {
    throw InvalidInput("RPE: a delta in frames must be a whole number, not " + format_number(options.delta));
  }
  if (options.unit == DeltaUnit::metres && !reference.has_positions()) {
    throw InvalidInput("RPE: a delta in metres needs positions; these trajectories have rotations only");
  }
  if (options.unit == DeltaUnit::seconds && !reference.has_times()) {
    throw InvalidInput("RPE: a delta in seconds needs times; these trajectories have none");
  }
  // The axis along which delta is measured: frame index, path length or time.
  std::vector<double> axis;
  if (options.unit == DeltaUnit::metres) axis = path_distances(reference.positions);
  if (options.unit == DeltaUnit::seconds) axis = reference.times_s;
  if (options.unit == DeltaUnit::seconds && !std::is_sorted(axis.begin(), axis.end())) {
    throw InvalidInput("RPE: the matched reference times are not increasing");
  }
  const std::size_t frames = options.unit == DeltaUnit::frames ? static_cast<std::size_t>(
                                                                    std::min(options.delta, 1e18))
                                                               : 0;
  PoseErrors e;
  const bool positions = reference.has_positions();
  // At most one pair per pose: reserve once (1e6 pairs would otherwise regrow seven vectors).
  const std::size_t most = options.all_pairs ? n : n / 2 + 1;
  for (auto* v : {&e.times_s, &e.rotation_rad, &e.full}) v->reserve(most);
  for (auto* v : {&e.reference_first, &e.reference_second}) v->reserve(most);
  if (positions) e.translation_m.reserve(most);
  std::size_t j = 0;
  for (std::size_t i = 0; i < n;) {
    if (options.unit == DeltaUnit::frames) {
      if (frames >= n - i) break;
      j = i + frames;
    } else {
      // First j with axis[j] - axis[i] >= delta (non-decreasing in i: one forward pointer).
      j = std::max(j, i + 1);
      while (j < n && axis[j] - axis[i] < options.delta) ++j;
      if (j >= n) break;
    }
    double angle = 0, t = 0;
    relative_error(reference, estimate, i, j, &angle, &t);
    e.times_s.push_back(reference.has_times() ? reference.times_s[i] : static_cast<double>(i));
    e.reference_first.push_back(i);
    e.reference_second.push_back(j);
    e.rotation_rad.push_back(angle);
    if (positions) e.translation_m.push_back(t);
    e.full.push_back(full_error(angle, positions ? t : 0.0));
    i = options.all_pairs ? i + 1 : j;
  }
  e.estimate_first = e.reference_first;
  e.estimate_second = e.reference_second;
  return e;
}

KittiDrift kitti_drift(const Trajectory& reference, const Trajectory& estimate, const KittiOptions& options,
                       PoseErrors* errors) {
  check_matched(reference, estimate);
  if (!reference.has_positions()) throw InvalidInput("KITTI drift needs positions; these trajectories have rotations only");
  if (options.step_frames == 0) throw InvalidInput("KITTI drift: step_frames must be >= 1");
  for (double length : options.lengths_m) {
    if (!(length > 0) || !std::isfinite(length)) {
      throw InvalidInput("KITTI drift: segment lengths must be finite and > 0, not " + format_number(length));
    }
  }
  const std::vector<double> dist = path_distances(reference.positions);
  KittiDrift drift;
  drift.lengths.resize(options.lengths_m.size());
  double t_sum = 0, r_sum = 0;
  std::vector<std::size_t> last(options.lengths_m.size(), 0);
  for (std::size_t l = 0; l < options.lengths_m.size(); ++l) drift.lengths[l].length_m = options.lengths_m[l];
  for (std::size_t first = 0; first < dist.size(); first += options.step_frames) {
    for (std::size_t l = 0; l < options.lengths_m.size(); ++l) {
      const double length = options.lengths_m[l];
      // The devkit's lastFrameFromSegmentLength: the first frame with dist > dist[first] + length.
      std::size_t& j = last[l];
      j = std::max(j, first);
      while (j < dist.size() && !(dist[j] > dist[first] + length)) ++j;
      if (j >= dist.size()) continue;
      double angle = 0, t = 0;
      relative_error(reference, estimate, first, j, &angle, &t);
      KittiLength& k = drift.lengths[l];
      ++k.segments;
      k.translation_drift += t / length;
      k.rotation_drift_rad_per_m += angle / length;
      t_sum += t / length;
      r_sum += angle / length;
      ++drift.segments;
      if (errors) {
        errors->times_s.push_back(reference.has_times() ? reference.times_s[first] : static_cast<double>(first));
        errors->reference_first.push_back(first);
        errors->reference_second.push_back(j);
        errors->estimate_first.push_back(first);
        errors->estimate_second.push_back(j);
        errors->translation_m.push_back(t);
        errors->rotation_rad.push_back(angle);
        errors->full.push_back(full_error(angle, t));
        errors->length_m.push_back(length);
      }
    }
  }
  for (KittiLength& k : drift.lengths) {
    if (k.segments == 0) {
      k.translation_drift = k.rotation_drift_rad_per_m = kNaN;
    } else {
      k.translation_drift /= static_cast<double>(k.segments);
      k.rotation_drift_rad_per_m /= static_cast<double>(k.segments);
    }
  }
  drift.translation_drift = drift.segments ? t_sum / static_cast<double>(drift.segments) : kNaN;
  drift.rotation_drift_rad_per_m = drift.segments ? r_sum / static_cast<double>(drift.segments) : kNaN;
  return drift;
}

// ---- the whole evaluation ----

EvaluationResult evaluate_trajectory(const Trajectory& reference, const Trajectory& estimate,
                                     const EvaluationOptions& options) {
  check_trajectory(reference, "reference");
  check_trajectory(estimate, "estimate");
  EvaluationResult r;
  r.metric = options.metric;
  r.association = associate(reference, estimate, options.association);
  const Association& a = r.association;
  const std::size_t n = a.size();
  r.has_positions = reference.has_positions() && estimate.has_positions();
  if (reference.has_positions() != estimate.has_positions()) {
    r.warnings.push_back(std::string("the ") + (reference.has_positions() ? "estimate" : "reference") +
                         " has no positions: orientation errors only");
  }

  // The matched pairs as two trajectories of equal length.
  Trajectory ref, est;
  ref.rotations.resize(n);
  est.rotations.resize(n);
  if (reference.has_times()) {
    ref.times_s.resize(n);
    est.times_s.resize(n);
  }
  if (r.has_positions) {
    ref.positions.resize(n);
    est.positions.resize(n);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = a.reference_index[k], j = a.estimate_index[k];
    ref.rotations[k] = reference.rotations[i];
    est.rotations[k] = estimate.rotations[j];
    if (reference.has_times()) {
      ref.times_s[k] = reference.times_s[i];
      est.times_s[k] = estimate.times_s[j];
    }
    if (r.has_positions) {
      ref.positions[k] = reference.positions[i];
      est.positions[k] = estimate.positions[j];
    }
  }
  if (a.unmatched_estimate * 2 > estimate.size()) {
    r.warnings.push_back("only " + std::to_string(n) + " of the estimate's " + std::to_string(estimate.size()) +
                         " poses matched a reference pose");
  }
  if (n < 10) r.warnings.push_back("only " + std::to_string(n) + " matched poses: the statistics are rough");

  // Alignment, then the body-to-sensor rotation. With a rotation-only alignment the two are
  // fitted jointly (R_ref ~ A R_est B) by alternating the two chordal means until they settle.
  r.alignment = align(ref, est, options.alignment, &r.warnings);
  Trajectory aligned = apply_alignment(r.alignment, est);
  if (options.remove_rotation_offset) {
    r.offset = fit_rotation_offset(ref, aligned);
    if (options.alignment.kind == AlignmentKind::rotation) {
      for (int iteration = 0; iteration < 100; ++iteration) {
        Trajectory with_offset = est;
        const Eigen::Quaterniond b(r.offset.rotation);
        for (auto& q : with_offset.rotations) q = (q * b).normalized();
        const Alignment next = align(ref, with_offset, options.alignment);
        const double change = (next.rotation - r.alignment.rotation).norm();
        r.alignment = next;
        aligned = apply_alignment(r.alignment, est);
        const RotationOffset next_offset = fit_rotation_offset(ref, aligned);
        const double offset_change = (next_offset.rotation - r.offset.rotation).norm();
        r.offset = next_offset;
        if (change < 1e-13 && offset_change < 1e-13) break;
      }
    }
    const Eigen::Quaterniond b(r.offset.rotation);
    for (auto& q : aligned.rotations) q = (q * b).normalized();
    if (r.offset.conditioning < options.alignment.warn_conditioning) {
      r.warnings.push_back("the body-to-sensor rotation is poorly determined (conditioning " +
                           format_number(r.offset.conditioning) + ")");
    }
  }

  switch (options.metric) {
    case Metric::ape:
      r.errors = absolute_pose_errors(ref, aligned);
      break;
    case Metric::rpe:
      r.errors = relative_pose_errors(ref, aligned, options.rpe);
      if (r.errors.size() == 0) {
        throw InvalidInput("RPE: no pair of matched poses is " + format_number(options.rpe.delta) + " " +
                           to_string(options.rpe.unit) + " apart (" + std::to_string(n) + " matched poses)");
      }
      if (options.alignment.kind != AlignmentKind::sim3 && options.alignment.kind != AlignmentKind::none &&
          !options.remove_rotation_offset) {
        r.warnings.push_back("RPE does not depend on a rigid alignment of the estimate (it cancels in P_i^-1 P_j)");
      }
      break;
    case Metric::kitti:
      if (!r.has_positions) throw InvalidInput("the KITTI metric needs positions; these trajectories have rotations only");
      r.kitti = kitti_drift(ref, aligned, options.kitti, &r.errors);
      if (r.kitti.segments == 0) {
        const double path = path_distances(ref.positions).back();
        throw InvalidInput("KITTI metric: the reference path (" + format_number(path) +
                           " m over the matched poses) is shorter than the shortest segment length");
      }
      break;
  }
  // KITTI's statistics are of the drift per metre (|trans(E)| / L, angle / L), as the devkit averages.
  if (options.metric == Metric::kitti) {
    std::vector<double> t(r.errors.size()), rot(r.errors.size()), full(r.errors.size());
    for (std::size_t k = 0; k < r.errors.size(); ++k) {
      t[k] = r.errors.translation_m[k] / r.errors.length_m[k];
      rot[k] = r.errors.rotation_rad[k] / r.errors.length_m[k];
      full[k] = r.errors.full[k] / r.errors.length_m[k];
    }
    r.translation = error_statistics(t);
    r.rotation = error_statistics(rot);
    r.full = error_statistics(full);
  } else {
    r.translation = error_statistics(r.errors.translation_m);
    r.rotation = error_statistics(r.errors.rotation_rad);
    r.full = error_statistics(r.errors.full);
  }
  // Map the per-pose indices back to the input trajectories.
  for (auto* v : {&r.errors.reference_first, &r.errors.reference_second}) {
    for (auto& i : *v) i = a.reference_index[i];
  }
  for (auto* v : {&r.errors.estimate_first, &r.errors.estimate_second}) {
    for (auto& i : *v) i = a.estimate_index[i];
  }
  r.matched_reference = std::move(ref);
  r.matched_estimate = std::move(aligned);
  return r;
}

}  // namespace estimate
}  // namespace rotkit
