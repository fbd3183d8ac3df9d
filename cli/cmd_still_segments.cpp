// rotkit still-segments: the main job on an IMU recording with optical ground
// truth (the BROAD format). For every still segment:
//   1. average the optical orientation readings with every averaging method,
//      with their spread and standard error, and the spread between methods;
//   2. estimate the attitude from the accelerometer and magnetometer alone
//      (Wahba's problem: gravity and the magnetic field, measured in the
//      sensor frame, against their world-frame directions) and compare it with
//      the optical mean.
// The world-frame magnetic field is not given by the dataset: it is
// calibrated on one still segment from the optical mean (m_world = R_opt m_body)
// and the attitude is evaluated on the other segments. The output says so.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/average/mean.h"
#include "rotkit/average/methods.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/data/broad.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace cli {

namespace {

const std::vector<OptionSpec> kOptions = {
    {"--format", "F", "input format (broad: the BROAD IMU CSV, optionally .csv.gz)", "broad"},
    {"--gyro-threshold", "RAD_S", "a sample is still when |gyr| is below this (rad/s)", "0.05"},
    {"--min-duration", "S", "shortest still segment (s)", "2"},
    {"--calibration-segment", "K", "segment (0-based) whose optical mean calibrates the magnetic field", "0"},
    {"--robust-scale", "DEG", "loss scale of the robust means (degrees), in (0, 180]", "1"},
    {"--json", "", "print one JSON object instead of the tables", ""},
};

const char* kDescription =
    "Finds the still segments of an IMU recording with optical ground truth (gyroscope norm\n"
    "below a threshold for longer than a minimum duration), averages the optical orientation\n"
    "readings of each segment with every averaging method (chordal, quat-eigen, karcher, l1,\n"
    "nlerp, huber, cauchy, geman-mcclure, tls), and compares the accelerometer + magnetometer\n"
    "attitude (Wahba, Davenport's q-method with Shuster's covariance) with the optical mean.\n"
    "Gravity points up (+z) in the optical world frame; the world magnetic field is calibrated\n"
    "on one segment (--calibration-segment) and the IMU attitude is evaluated on the others.";

constexpr double kDeg = 180.0 / 3.14159265358979323846;

struct MethodRun {
  std::string name;
  average::MeanResult result;
};

std::vector<MethodRun> average_every_way(const average::Samples& samples, double robust_scale_rad) {
  // Every mean of the registry but the Ceres cross-checks (the same minima as
  // their IRLS entries, at many times the cost), in the registry's order:
  // chordal first, quat-eigen second (the calibration below reads runs[1]).
  average::MeanMethodOptions options;
  options.loss.scale = robust_scale_rad;
  std::vector<MethodRun> runs;
  for (const average::MeanMethod& method : average::mean_methods()) {
    if (method.uses_ceres) continue;
    runs.push_back({method.name, method.run(samples, {}, options)});
  }
  return runs;
}

// Mean of unit directions and their angular scatter: sigma^2 = E|u - mean|^2 / 2
// per axis of the tangent plane (small-angle), the noise of one reading.
struct DirectionStats {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double sigma_rad = 0;  ///< per-axis angular noise of one reading
  std::size_t count = 0;
};

// Zero readings have no direction and are left out; when none is left (or
// they cancel out) the mean stays the zero vector: no direction.
DirectionStats direction_stats(const std::vector<Eigen::Vector3d>& vectors) {
  DirectionStats s;
  std::vector<Eigen::Vector3d> units;
  for (const auto& v : vectors) {
    const double norm = v.stableNorm();  // scaled: no overflow for |v| ~ 1e300, no underflow for 1e-300
    if (norm > 0 && std::isfinite(norm)) units.push_back(v / norm);
  }
  s.count = units.size();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& u : units) sum += u;
  const double sum_norm = sum.norm();
  if (!(sum_norm > 1e-12 * static_cast<double>(units.size()))) return s;
  s.mean = sum / sum_norm;
  double sq = 0;
  for (const auto& u : units) sq += (u - s.mean).squaredNorm();
  s.sigma_rad = std::sqrt(sq / (2.0 * static_cast<double>(std::max<std::size_t>(2, units.size()) - 1)));
  return s;
}

std::string fmt(double v, const char* f = "%.4f") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

int run_still_segments(int argc, char** argv) {
  const Args args(argc, argv, kOptions);
  if (args.help()) {
    print_help(std::cout, "rotkit still-segments [options] FILE", kDescription, kOptions);
    return 0;
  }
  if (args.get("--format") != "broad") {
    throw UsageError("--format must be broad (the only format with IMU and optical readings), not " +
                     cli_quote(args.get("--format")));
  }
  if (args.positionals().empty()) throw UsageError("needs the input FILE");
  data::StillSegmentOptions seg_options;
  seg_options.gyro_threshold_rad_s =
      args.get_double_in("--gyro-threshold", 0, HUGE_VAL, /*lo_open=*/true, /*hi_open=*/true);
  seg_options.min_duration_s = args.get_double_in("--min-duration", 0, HUGE_VAL, false, /*hi_open=*/true);
  const long long calibration = args.get_int_in("--calibration-segment", 0, std::numeric_limits<long long>::max());
  // Residuals are angles in [0, 180] degrees: a larger scale changes nothing.
  const double robust_scale_rad = args.get_double_in("--robust-scale", 0, 180, /*lo_open=*/true) / kDeg;
  const bool json = args.has("--json");

  const std::string path = args.input();
  const std::vector<data::BroadSample> samples = data::read_broad(readable_input(path));
  if (samples.empty()) throw InvalidInput(path + ": no data rows");
  const std::vector<data::StillSegment> segments = data::detect_still_segments(samples, seg_options);
  if (segments.empty()) throw InvalidInput(path + ": no still segment (|gyr| < threshold for longer than the minimum duration)");
  if (calibration < 0 || calibration >= static_cast<long long>(segments.size())) {
    throw UsageError("--calibration-segment " + std::to_string(calibration) + " is not one of the " +
                     std::to_string(segments.size()) + " segments");
  }

  struct SegmentReport {
    data::StillSegment segment;
    std::size_t optical_count = 0;
    std::vector<MethodRun> runs;
    double method_spread_rad = 0;  // largest angle between two methods' means
    DirectionStats acc, mag;
    bool has_imu = false;
    std::string imu_unavailable;  // why, when !has_imu
    estimate::FitResult imu;
    double imu_error_rad = NAN;
    double imu_predicted_rad = NAN;  // sqrt(trace P): predicted RMS angle
  };
  std::vector<SegmentReport> reports;
  for (const auto& seg : segments) {
    SegmentReport rep;
    rep.segment = seg;
    average::Samples optical;
    std::vector<Eigen::Vector3d> acc, mag;
    for (std::size_t i = seg.begin; i < seg.end; ++i) {
      const auto& s = samples[i];
      acc.push_back(s.acc);
      mag.push_back(s.mag);
      if (s.has_optical) optical.push_back(s.optical);
    }
    rep.optical_count = optical.size();
    if (!optical.empty()) {
      rep.runs = average_every_way(optical, robust_scale_rad);
      for (const auto& a : rep.runs)
        for (const auto& b : rep.runs)
          rep.method_spread_rad = std::max(rep.method_spread_rad, geodesic_distance(a.result.rotation, b.result.rotation));
    }
    rep.acc = direction_stats(acc);
    rep.mag = direction_stats(mag);
    reports.push_back(rep);
  }

  // Magnetic field calibration: m_world = R_opt * m_body on the chosen segment.
  const SegmentReport& cal = reports[static_cast<std::size_t>(calibration)];
  if (cal.runs.empty()) {
    throw InvalidInput(path + ": calibration segment " + std::to_string(calibration) + " has no optical readings");
  }
  const Eigen::Quaterniond r_cal = cal.runs[1].result.rotation;  // quat-eigen mean
  const Eigen::Vector3d up_world(0, 0, 1);
  const Eigen::Vector3d mag_world = r_cal * cal.mag.mean;  // unit, or zero when the segment has no field direction
  double sum_sq_err = 0, sum_sq_pred = 0;
  int evaluated = 0;
  for (std::size_t k = 0; k < reports.size(); ++k) {
    auto& rep = reports[k];
    // source = body measurements, target = world directions: world = R body.
    Eigen::Matrix3Xd source(3, 2), target(3, 2);
    source.col(0) = rep.acc.mean;
    source.col(1) = rep.mag.mean;
    target.col(0) = up_world;
    target.col(1) = mag_world;
    // Inverse-variance weights from the noise of each averaged direction.
    const double sa = std::max(rep.acc.sigma_rad / std::sqrt(double(rep.acc.count)), 1e-9);
    const double sm = std::max(rep.mag.sigma_rad / std::sqrt(double(rep.mag.count)), 1e-9);
    estimate::FitOptions options;
    options.weights.values = {1 / (sa * sa), 1 / (sm * sm)};
    options.weights.inverse_variances = true;
    if (rep.acc.mean.isZero(0)) {
      rep.imu_unavailable = "the accelerometer readings are zero or cancel out: no gravity direction";
    } else if (rep.mag.mean.isZero(0)) {
      rep.imu_unavailable = "the magnetometer readings are zero or cancel out: no field direction";
    } else if (mag_world.isZero(0)) {
      rep.imu_unavailable = "the calibration segment has no magnetic field direction";
    } else {
      try {
        rep.imu = estimate::davenport_q_method(source, target, options);
        rep.has_imu = true;
      } catch (const DegenerateInput&) {
        rep.imu_unavailable = "gravity and magnetic field are parallel here, the attitude is not unique";
      }
    }
    if (rep.has_imu && !rep.runs.empty()) {
      rep.imu_error_rad = geodesic_distance(rep.imu.quaternion, rep.runs[1].result.rotation);
      rep.imu_predicted_rad = std::sqrt(rep.imu.covariance.trace());
      if (static_cast<long long>(k) != calibration) {
        sum_sq_err += rep.imu_error_rad * rep.imu_error_rad;
        sum_sq_pred += rep.imu_predicted_rad * rep.imu_predicted_rad;
        ++evaluated;
      }
    }
  }

  if (json) {
    std::string arr = "[";
    for (std::size_t k = 0; k < reports.size(); ++k) {
      const auto& rep = reports[k];
      JsonObject seg;
      seg.add("begin", rep.segment.begin).add("end", rep.segment.end);
      seg.add("t_begin_s", rep.segment.t_begin_s).add("t_end_s", rep.segment.t_end_s);
      seg.add("optical_count", rep.optical_count);
      std::string means = "[";
      for (std::size_t m = 0; m < rep.runs.size(); ++m) {
        const auto& r = rep.runs[m].result;
        JsonObject o;
        o.add("method", rep.runs[m].name);
        o.add("quaternion", std::vector<double>{r.rotation.w(), r.rotation.x(), r.rotation.y(), r.rotation.z()});
        o.add("rms_deg", r.rms_residual_rad * kDeg);
        o.add("std_error_deg", std::sqrt(r.mean_covariance.trace()) * kDeg);
        o.add("iterations", r.iterations).add("converged", r.converged).add("unique", r.uniqueness.unique);
        o.add("outliers", static_cast<long long>(r.outlier_indices.size()));
        means += (m ? ", " : "") + o.str();
      }
      seg.add_raw("means", means + "]");
      seg.add("method_spread_deg", rep.method_spread_rad * kDeg);
      seg.add("calibration", static_cast<long long>(k) == calibration);
      if (rep.has_imu) {
        const auto& q = rep.imu.quaternion;
        seg.add("imu_quaternion", std::vector<double>{q.w(), q.x(), q.y(), q.z()});
        seg.add("imu_error_deg", rep.imu_error_rad * kDeg);
        seg.add("imu_predicted_deg", rep.imu_predicted_rad * kDeg);
      } else {
        seg.add("imu_unavailable", rep.imu_unavailable);
      }
      arr += (k ? ", " : "") + seg.str();
    }
    JsonObject out;
    out.add("file", path).add("samples", samples.size()).add("segments", reports.size());
    out.add("calibration_segment", calibration);
    out.add("magnetic_field_world", std::vector<double>{mag_world.x(), mag_world.y(), mag_world.z()});
    out.add_raw("still_segments", arr + "]");
    if (evaluated) out.add("imu_rms_error_deg", std::sqrt(sum_sq_err / evaluated) * kDeg);
    std::cout << out.str() << "\n";
    return 0;
  }

  std::cout << "rotkit still-segments: " << path << ": " << samples.size() << " samples, " << reports.size()
            << " still segments (|gyr| < " << seg_options.gyro_threshold_rad_s << " rad/s for > "
            << seg_options.min_duration_s << " s)\n\n";
  for (std::size_t k = 0; k < reports.size(); ++k) {
    const auto& rep = reports[k];
    std::cout << "segment " << k << ": samples [" << rep.segment.begin << ", " << rep.segment.end << "), t = "
              << fmt(rep.segment.t_begin_s, "%.2f") << " .. " << fmt(rep.segment.t_end_s, "%.2f") << " s, "
              << rep.optical_count << " optical readings\n";
    if (rep.runs.empty()) {
      std::cout << "  no optical readings\n\n";
      continue;
    }
    std::cout << "  method          quaternion (w x y z)                      rms spread  std error   iters  unique\n";
    for (const auto& run : rep.runs) {
      const auto& r = run.result;
      char line[256];
      std::snprintf(line, sizeof line, "  %-14s %9.6f %9.6f %9.6f %9.6f   %8.4f deg %8.5f deg %5d   %s%s\n",
                    run.name.c_str(), r.rotation.w(), r.rotation.x(), r.rotation.y(), r.rotation.z(),
                    r.rms_residual_rad * kDeg, std::sqrt(r.mean_covariance.trace()) * kDeg, r.iterations,
                    r.uniqueness.unique ? "yes" : "NO", r.converged ? "" : " (not converged)");
      std::cout << line;
    }
    std::cout << "  largest angle between two methods' means: " << fmt(rep.method_spread_rad * kDeg, "%.2e")
              << " deg\n";
    if (rep.has_imu) {
      std::cout << "  IMU (accelerometer + magnetometer, q-method) vs optical quat-eigen mean: "
                << fmt(rep.imu_error_rad * kDeg, "%.3f") << " deg (predicted 1-sigma "
                << fmt(rep.imu_predicted_rad * kDeg, "%.3f") << " deg from the sensor noise)"
                << (static_cast<long long>(k) == calibration ? "  [calibration segment: the magnetic field was fitted here]"
                                                             : "")
                << "\n";
    } else {
      std::cout << "  IMU attitude: not available: " << rep.imu_unavailable << "\n";
    }
    std::cout << "\n";
  }
  std::cout << "The world magnetic field direction (" << fmt(mag_world.x()) << ", " << fmt(mag_world.y()) << ", "
            << fmt(mag_world.z()) << ") is not given by the dataset: it was calibrated on segment " << calibration
            << " from its optical mean; gravity is +z (up) in the optical world frame.\n";
  if (evaluated) {
    std::cout << "IMU attitude error on the " << evaluated << " other segments: RMS "
              << fmt(std::sqrt(sum_sq_err / evaluated) * kDeg, "%.3f") << " deg (predicted from sensor noise alone: "
              << fmt(std::sqrt(sum_sq_pred / evaluated) * kDeg, "%.3f")
              << " deg; the difference is sensor misalignment, calibration and field disturbance).\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace rotkit
