#include "rotkit/bench/real_data.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <sstream>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/average/effective_sample_size.h"
#include "rotkit/average/mean.h"
#include "rotkit/average/methods.h"
#include "rotkit/bench/report.h"
#include "rotkit/bench/statistics.h"
#include "rotkit/bench/sweep.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/data/broad.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/solvers.h"
#include "rotkit/estimate/trajectory_evaluation.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace bench {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string f(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct NamedMean {
  std::string name;
  std::function<average::MeanResult(const std::vector<Eigen::Quaterniond>&, double scale_rad)> run;
};

// Every mean of the registry; of the Ceres cross-checks those of the convex
// losses (one minimum, so IRLS and Ceres must agree).
std::vector<NamedMean> all_means() {
  std::vector<NamedMean> out;
  for (const average::MeanMethod& mean : average::mean_methods()) {
    if (mean.uses_ceres && !RobustLoss{mean.loss, 1.0}.convex()) continue;
    const auto run = mean.run;
    out.push_back({mean.name, [run](const std::vector<Eigen::Quaterniond>& s, double scale) {
                     average::MeanMethodOptions o;
                     o.loss.scale = scale;
                     return run(s, {}, o);
                   }});
  }
  return out;
}

using WahbaSolver = std::function<estimate::FitResult(const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&)>;
// The least-squares Wahba solvers of estimate's registry, with their defaults.
std::vector<std::pair<std::string, WahbaSolver>> wahba_solvers() {
  std::vector<std::pair<std::string, WahbaSolver>> out;
  for (const estimate::FitSolver& solver : estimate::fit_solvers()) {
    if (solver.kind != estimate::SolverKind::directions || solver.robust) continue;
    const estimate::SolverEntry entry = solver.fit;
    out.push_back({solver.name, [entry](const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t) {
                     return entry(s, t, estimate::SolverOptions{});
                   }});
  }
  return out;
}

}  // namespace

RealDataSection broad_section(const std::string& path) {
  RealDataSection out;
  std::ostringstream md;
  md << "### BROAD trial 05: still segments\n\n";
  if (!file_exists(path)) {
    const std::string msg = "BROAD skipped: " + path + " not found (../shared/data/broad or data/samples/)";
    out.messages.push_back(msg);
    md << msg << "\n";
    out.markdown = md.str();
    out.json = "null";
    return out;
  }
  const std::vector<data::BroadSample> samples = data::read_broad(path);
  const std::vector<data::StillSegment> segments = data::detect_still_segments(samples);
  md << "Source: `" << path.substr(path.find_last_of('/') + 1) << "` (" << samples.size() << " samples, "
     << segments.size()
     << " still segments: gyroscope norm < 0.05 rad/s for > 2 s). Laidig, Caruso, Cereatti, Seel, "
        "\"BROAD\", Data 6(7) 2021, CC-BY-4.0.\n\n";

  struct SegmentResult {
    data::StillSegment segment;
    std::size_t optical = 0;
    std::vector<std::pair<std::string, average::MeanResult>> means;
    std::vector<double> seconds;
    double spread_deg = 0;
    double standard_error_deg = 0;
    average::CorrelatedError correlated;  // of the quaternion-eigen mean, readings in time order
    Eigen::Vector3d acc = Eigen::Vector3d::Zero(), mag = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> acc_samples, mag_samples;
  };
  std::vector<SegmentResult> results;
  const auto means = all_means();
  for (const data::StillSegment& seg : segments) {
    SegmentResult r;
    r.segment = seg;
    std::vector<Eigen::Quaterniond> optical;
    const std::size_t stride = std::max<std::size_t>(1, seg.size() / 2000);
    for (std::size_t i = seg.begin; i < seg.end && i < samples.size(); ++i) {
      const data::BroadSample& s = samples[i];
      if (s.has_optical) optical.push_back(s.optical);
      r.acc += s.acc;
      r.mag += s.mag;
      if ((i - seg.begin) % stride == 0) {
        r.acc_samples.push_back(s.acc);
        r.mag_samples.push_back(s.mag);
      }
    }
    r.optical = optical.size();
    if (optical.size() < 10) continue;
    // Robust scale: 3x the RMS residual of the chordal mean (the optical
    // noise level of this segment), at least 0.01 degree.
    const average::MeanResult chordal = average::chordal_mean(optical);
    const double scale = std::max(3.0 * chordal.rms_residual_rad, 0.01 * kDeg);
    for (const NamedMean& m : means) {
      const auto t0 = std::chrono::steady_clock::now();
      average::MeanResult res = m.run(optical, scale);
      r.seconds.push_back(seconds_since(t0));
      r.means.emplace_back(m.name, std::move(res));
    }
    for (std::size_t a = 0; a < r.means.size(); ++a) {
      for (std::size_t b = a + 1; b < r.means.size(); ++b) {
        r.spread_deg =
            std::max(r.spread_deg, angle_between(r.means[a].second.rotation, r.means[b].second.rotation) / kDeg);
      }
    }
    r.standard_error_deg = std::sqrt(r.means[1].second.mean_covariance.trace()) / kDeg;
    r.correlated = average::correlated_standard_error(optical, r.means[1].second);
    results.push_back(std::move(r));
  }
  if (results.empty()) {
    md << "No still segment with optical readings.\n";
    out.markdown = md.str();
    out.json = "null";
    out.ran = true;
    return out;
  }

  md << "**Optical readings averaged by every method.** Spread = the largest angle between any two methods' means; "
        "SE = the standard error sqrt(trace(Cov)) of the quaternion-eigen mean from its scatter, assuming independent "
        "readings; correlated SE = the same with each tangent axis' variance scaled by its integrated "
        "autocorrelation time (Geyer's initial monotone sequence on the residuals in time order), n_eff = the "
        "smallest per-axis effective sample size, batch SE = batch means (sqrt(n) batches) as a cross-check. "
        "Robust scale: 3x the chordal RMS residual.\n\n";
  md << "| segment | samples | optical | RMS residual (deg) | SE (deg) | correlated SE (deg) | n_eff | batch SE (deg) "
        "| spread between methods (deg) |";
  md << "\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::size_t correlated_segments = 0;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const auto& r = results[k];
    const double batch_deg = r.correlated.batch_means_standard_error_rad.norm() / kDeg;
    md << "| " << k << " [" << r.segment.begin << ", " << r.segment.end << ") | " << r.segment.size() << " | "
       << r.optical << " | " << f("%.4f", r.means[0].second.rms_residual_rad / kDeg) << " | "
       << f("%.2e", r.standard_error_deg) << " | "
       << f("%.2e", std::sqrt(r.correlated.correlated_covariance.trace()) / kDeg) << " | "
       << f("%.0f", r.correlated.effective_count) << " | " << f("%.2e", batch_deg) << " | " << f("%.2e", r.spread_deg)
       << " |\n";
    if (r.correlated.correlated) ++correlated_segments;
  }
  if (correlated_segments > 0) {
    md << "\n**Warning:** on " << correlated_segments << " of " << results.size()
       << " segments the correlated standard error exceeds the independent one by more than 2x: the optical readings "
          "are strongly autocorrelated, and an SE that assumes independence is too small.\n";
  }
  md << "\nPer method (segment 0): angle to the quaternion-eigen mean, and time.\n\n| method | angle to quat-eigen (deg) | "
        "iterations | converged | seconds |\n|---|---:|---:|---|---:|\n";
  {
    const auto& r = results[0];
    for (std::size_t m = 0; m < r.means.size(); ++m) {
      const auto& res = r.means[m].second;
      md << "| " << r.means[m].first << " | " << f("%.2e", angle_between(res.rotation, r.means[1].second.rotation) / kDeg)
         << " | " << res.iterations << " | " << (res.converged ? "yes" : "no") << " | " << f("%.3g", r.seconds[m])
         << " |\n";
    }
  }

  // IMU attitude (Wahba) against the optical mean.
  const Eigen::Vector3d up(0, 0, 1);
  const Eigen::Quaterniond optical0 = results[0].means[1].second.rotation;
  const Eigen::Vector3d field_world = (optical0 * results[0].mag.normalized()).normalized();
  const double tilt0 = std::acos(std::clamp((optical0 * results[0].acc.normalized()).dot(up), -1.0, 1.0)) / kDeg;
  md << "\n**IMU attitude (accelerometer + magnetometer, Wahba) against the optical mean.** World references: up = "
        "(0, 0, 1) and the magnetic field direction calibrated on segment 0 as R_optical * mean(mag) = ("
     << f("%.4f", field_world.x()) << ", " << f("%.4f", field_world.y()) << ", " << f("%.4f", field_world.z())
     << "); segment 0 is the calibration, the others are the evaluation. On segment 0 the measured gravity is "
     << f("%.3f", tilt0)
     << " deg from the optical up axis (the optical frame's tilt plus accelerometer bias). Weights 1:1. "
        "'mean' = one solve on the segment's mean directions; 'per-sample RMS' = the RMS error of one solve per "
        "sample (up to 2000 per segment).\n\n";
  md << "| segment | role |";
  const auto solvers = wahba_solvers();
  for (const auto& s : solvers) md << ' ' << s.first << " mean (deg) |";
  md << " q-method per-sample RMS (deg) |\n|---|---|";
  for (std::size_t i = 0; i <= solvers.size(); ++i) md << "---:|";
  md << '\n';
  std::ostringstream js;
  js << "{\"source\": " << json_string(path) << ", \"samples\": " << samples.size() << ", \"segments\": [";
  std::vector<double> eval_errors;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const auto& r = results[k];
    const Eigen::Quaterniond optical = r.means[1].second.rotation;
    Eigen::Matrix3Xd source(3, 2), target(3, 2);
    source.col(0) = r.acc.normalized();
    source.col(1) = r.mag.normalized();
    target.col(0) = up;
    target.col(1) = field_world;
    md << "| " << k << " | " << (k == 0 ? "calibration" : "evaluation") << " |";
    js << (k ? ", " : "") << "{\"begin\": " << r.segment.begin << ", \"end\": " << r.segment.end
       << ", \"optical_samples\": " << r.optical << ", \"spread_between_methods_deg\": " << json_number(r.spread_deg)
       << ", \"standard_error_deg\": " << json_number(r.standard_error_deg)
       << ", \"correlated_standard_error_deg\": " << json_number(std::sqrt(r.correlated.correlated_covariance.trace()) / kDeg)
       << ", \"effective_sample_size\": " << json_number(r.correlated.effective_count)
       << ", \"batch_means_standard_error_deg\": " << json_number(r.correlated.batch_means_standard_error_rad.norm() / kDeg)
       << ", \"correlated\": " << (r.correlated.correlated ? "true" : "false") << ", \"means\": {";
    for (std::size_t m = 0; m < r.means.size(); ++m) {
      const auto& q = r.means[m].second.rotation;
      js << (m ? ", " : "") << json_string(r.means[m].first) << ": [" << json_number(q.w()) << ", " << json_number(q.x())
         << ", " << json_number(q.y()) << ", " << json_number(q.z()) << "]";
    }
    js << "}, \"imu_error_deg\": {";
    for (std::size_t s = 0; s < solvers.size(); ++s) {
      double err = std::nan("");
      try {
        err = angle_between(solvers[s].second(source, target).quaternion, optical) / kDeg;
      } catch (const std::exception& e) {
        out.messages.push_back(std::string("BROAD: ") + solvers[s].first + " failed: " + e.what());
      }
      md << ' ' << f("%.3f", err) << " |";
      js << (s ? ", " : "") << json_string(solvers[s].first) << ": " << json_number(err);
      if (s == 0 && k > 0) eval_errors.push_back(err * kDeg);
    }
    std::vector<double> per_sample;
    for (std::size_t i = 0; i < r.acc_samples.size(); ++i) {
      Eigen::Matrix3Xd s1(3, 2);
      s1.col(0) = r.acc_samples[i].normalized();
      s1.col(1) = r.mag_samples[i].normalized();
      try {
        per_sample.push_back(angle_between(estimate::davenport_q_method(s1, target).quaternion, optical));
      } catch (const std::exception&) {
      }
    }
    const double rms = per_sample.empty() ? std::nan("") : summarize_errors(per_sample).rms / kDeg;
    md << ' ' << f("%.3f", rms) << " |\n";
    js << "}, \"imu_per_sample_rms_deg\": " << json_number(rms) << "}";
  }
  js << "]}";
  if (!eval_errors.empty()) {
    md << "\nIMU vs optical over the " << eval_errors.size() << " evaluation segments (q-method on the mean directions): "
       << "RMS " << f("%.3f", summarize_errors(eval_errors).rms / kDeg) << " deg.\n";
  }
  out.markdown = md.str();
  out.json = js.str();
  out.ran = true;
  return out;
}

namespace {

// The files are read by rotkit::data; association, alignment, the body-to-sensor
// offset and the errors are rotkit::estimate::evaluate_trajectory (as `rotkit evaluate`).
estimate::Trajectory read_trajectory(const std::string& path, const char* format) {
  estimate::Trajectory t;
  for (const data::RotationSample& s : data::read_rotations(path, format)) {
    t.times_s.push_back(s.time);
    t.rotations.push_back(s.rotation);
    t.positions.push_back(s.translation);
  }
  return t;
}

struct TrajectoryResult {
  std::string name;
  std::size_t estimate_poses = 0, gt_poses = 0, matched = 0;
  double ate_rmse_m = 0;
  double scale = 1;
  ErrorStats aligned, offset_removed;
  double offset_angle_deg = 0;
  double seconds = 0;
};

TrajectoryResult evaluate(const std::string& name, const estimate::Trajectory& gt, const estimate::Trajectory& est,
                          bool with_scale, double max_dt) {
  TrajectoryResult r;
  r.name = name;
  r.estimate_poses = est.size();
  r.gt_poses = gt.size();
  estimate::EvaluationOptions options;
  options.association.max_difference_s = max_dt;
  options.alignment.kind = with_scale ? estimate::AlignmentKind::sim3 : estimate::AlignmentKind::se3;
  const auto t0 = std::chrono::steady_clock::now();
  const estimate::EvaluationResult aligned = estimate::evaluate_trajectory(gt, est, options);
  // Constant body-to-sensor offset B: R_gt ~ R_align R_est B.
  options.remove_rotation_offset = true;
  const estimate::EvaluationResult offset = estimate::evaluate_trajectory(gt, est, options);
  r.seconds = seconds_since(t0);
  r.matched = aligned.association.size();
  r.ate_rmse_m = aligned.translation.rmse;
  r.scale = aligned.alignment.scale;
  r.aligned = summarize_errors(aligned.errors.rotation_rad);
  r.offset_angle_deg = offset.offset.angle_rad / kDeg;
  r.offset_removed = summarize_errors(offset.errors.rotation_rad);
  return r;
}

}  // namespace

RealDataSection trajectory_section(const std::string& dir) {
  RealDataSection out;
  std::ostringstream md;
  md << "### Trajectories: estimate against ground truth\n\n";
  struct Job {
    std::string name, gt, est;
    const char* gt_format;  // a format of data::file_formats()
    bool scale;
  };
  const std::vector<Job> jobs = {
      {"TUM freiburg1_xyz, rgbdslam", dir + "/freiburg1_xyz-groundtruth.txt", dir + "/freiburg1_xyz-rgbdslam.txt",
       "tum", false},
      {"TUM freiburg1_xyz, rgbdslam_drift", dir + "/freiburg1_xyz-groundtruth.txt",
       dir + "/freiburg1_xyz-rgbdslam_drift.txt", "tum", false},
      {"EuRoC V1_02, estimate V102.txt (Sim(3) alignment)", dir + "/V102_groundtruth.csv", dir + "/V102.txt",
       "euroc", true},
  };
  std::vector<TrajectoryResult> results;
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    // One message for the folder rather than one per trajectory.
    const std::string msg = "trajectories (TUM freiburg1_xyz, EuRoC V1_02) skipped: " + dir +
                            " is absent (set ROTKIT_SHARED_DATA_DIR or --trajectories)";
    out.messages.push_back(msg);
    md << msg << "\n\n";
    out.markdown = md.str();
    out.json = "null";
    return out;
  }
  for (const Job& job : jobs) {
    if (!file_exists(job.gt) || !file_exists(job.est)) {
      const std::string msg = job.name + " skipped: " + job.gt + " or " + job.est + " not found";
      out.messages.push_back(msg);
      md << msg << "\n\n";
      continue;
    }
    try {
      results.push_back(evaluate(job.name, read_trajectory(job.gt, job.gt_format),
                                 read_trajectory(job.est, "tum"), job.scale, 0.02));
    } catch (const std::exception& e) {
      out.messages.push_back(job.name + ": " + e.what());
      md << job.name << ": " << e.what() << "\n\n";
    }
  }
  if (results.empty()) {
    out.markdown = md.str();
    out.json = "null";
    return out;
  }
  md << "Poses matched by nearest timestamp, one to one (|dt| <= 0.02 s; rotkit::estimate::evaluate_trajectory, as "
        "`rotkit evaluate`); the estimate's positions aligned to the ground truth by "
        "Kabsch (SE(3); Umeyama with scale where noted), target = ground truth. Orientation error theta_i = "
        "|log((R_align R_est_i)^T R_gt_i)|; 'offset removed' also removes the constant body-to-sensor rotation B = "
        "chordal mean of (R_align R_est_i)^T R_gt_i.\n\n"
        "| trajectory | matched | ATE RMSE (m) | scale | orientation RMS / median / p95 / max (deg) | offset B (deg) | "
        "offset removed: RMS / median / p95 / max (deg) |\n|---|---:|---:|---:|---|---:|---|\n";
  std::ostringstream js;
  js << "[";
  for (std::size_t k = 0; k < results.size(); ++k) {
    const auto& r = results[k];
    auto stats = [](const ErrorStats& s) {
      return f("%.3f", s.rms / kDeg) + " / " + f("%.3f", s.median / kDeg) + " / " + f("%.3f", s.p95 / kDeg) + " / " +
             f("%.3f", s.max / kDeg);
    };
    md << "| " << r.name << " | " << r.matched << " / " << r.estimate_poses << " | " << f("%.4f", r.ate_rmse_m) << " | "
       << f("%.4f", r.scale) << " | " << stats(r.aligned) << " | " << f("%.3f", r.offset_angle_deg) << " | "
       << stats(r.offset_removed) << " |\n";
    if (k > 0 && r.aligned.rms == results[k - 1].aligned.rms && r.ate_rmse_m == results[k - 1].ate_rmse_m) {
      md << "| (the row above again: the same estimate under a rigid motion, which the alignment removes) | | | | | | |\n";
    }
    js << (k ? ", " : "") << "{\"name\": " << json_string(r.name) << ", \"matched\": " << r.matched
       << ", \"ate_rmse_m\": " << json_number(r.ate_rmse_m) << ", \"scale\": " << json_number(r.scale)
       << ", \"orientation_rms_deg\": " << json_number(r.aligned.rms / kDeg)
       << ", \"orientation_median_deg\": " << json_number(r.aligned.median / kDeg)
       << ", \"orientation_p95_deg\": " << json_number(r.aligned.p95 / kDeg)
       << ", \"orientation_max_deg\": " << json_number(r.aligned.max / kDeg)
       << ", \"offset_deg\": " << json_number(r.offset_angle_deg)
       << ", \"offset_removed_rms_deg\": " << json_number(r.offset_removed.rms / kDeg) << "}";
  }
  js << "]";
  out.markdown = md.str();
  out.json = js.str();
  out.ran = true;
  return out;
}

}  // namespace bench
}  // namespace rotkit
