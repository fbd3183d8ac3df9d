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
#include "correlated_json.h"
#include "rotkit/average/effective_sample_size.h"
#include "rotkit/average/mean.h"
#include "rotkit/average/methods.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/types.h"
#include "rotkit/data/broad.h"
#include "rotkit/estimate/vector_attitude.h"

namespace rotkit {
namespace cli {

namespace {

const std::vector<OptionSpec> kOptions = {
    {"--format", "F",
     "broad (BROAD's CSV, optionally .csv.gz), hdf5 (BROAD's HDF5: the default for .hdf5/.h5 files) or csv "
     "(any IMU CSV, with --columns)",
     "broad"},
    {"--columns", "MAP",
     "csv: where the fields are, FIELD=COLUMN,... (0-based index or header name): t, gyr_x, gyr_y, gyr_z required; "
     "acc_x.., mag_x.., qw, qx, qy, qz, px, py, pz, movement optional",
     ""},
    {"--time-unit", "U", "unit of the time column: s, ms, us or ns", "s"},
    {"--gyro-threshold", "RAD_S", "a sample is still when |gyr| is below this (rad/s)", "0.05"},
    {"--min-duration", "S", "shortest still segment (s)", "2"},
    {"--calibration-segment", "K", "segment (0-based) whose optical mean calibrates the magnetic field", "0"},
    {"--robust-scale", "DEG", "loss scale of the robust means (degrees), in (0, 180]", "1"},
    {"--json", "", "print one JSON object instead of the tables", ""},
    tolerance_option(),
};

const char* kDescription =
    "Finds the still segments of an IMU recording with optical ground truth (gyroscope norm\n"
    "below a threshold for longer than a minimum duration), averages the optical orientation\n"
    "readings of each segment with every averaging method (chordal, quat-eigen, karcher, l1,\n"
    "nlerp, huber, cauchy, geman-mcclure, tls), and compares the accelerometer + magnetometer\n"
    "attitude (Wahba, Davenport's q-method with Shuster's covariance) with the optical mean.\n"
    "Gravity points up (+z) in the optical world frame; the world magnetic field is calibrated\n"
    "on one segment (--calibration-segment) and the IMU attitude is evaluated on the others.\n"
    "\n"
    "Standard errors: 'std error' assumes independent readings; 'corr SE' accounts for their\n"
    "autocorrelation (Geyer's initial monotone sequence on the tangent residuals in time order,\n"
    "per axis; n_eff the smallest effective sample size of the three axes). A warning is\n"
    "printed when they differ by more than 2x (at 286 Hz they usually do).\n"
    "\n"
    "Input: BROAD's CSV (header t_s,gyr_x,...,movement), BROAD's HDF5 (datasets imu_gyr,\n"
    "imu_acc, imu_mag, opt_quat, opt_pos, movement; t = i / sampling_rate), or any IMU CSV\n"
    "with --format csv --columns t=0,gyr_x=1,gyr_y=2,gyr_z=3,qw=4,qx=5,qy=6,qz=7 (names of\n"
    "the header line work too: t=timestamp,...). Without a quaternion the segments are found\n"
    "and reported with no means; without acc or mag there is no IMU attitude.\n"
    "\n"
    "--json: {file, samples, count (the number of still segments), segments: [{begin, end,\n"
    "t_begin_s, t_end_s, optical_count, means: [{method, quaternion, rms_deg, std_error_deg,\n"
    "covariance (3x3 rad^2, the mean's right tangent space, independent readings),\n"
    "correlated_error {effective_sample_size, standard_error_deg, covariance, ratio, ...},\n"
    "iterations, converged, unique, outliers}], method_spread_deg, calibration, imu_...}],\n"
    "calibration_segment, magnetic_field_world, imu_rms_error_deg}.";

struct MethodRun {
  std::string name;
  average::MeanResult result;
  average::CorrelatedError correlated;  // count 0: fewer than 2 readings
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
    MethodRun run{method.name, method.run(samples, {}, options), {}};
    if (samples.size() >= 2) run.correlated = average::correlated_standard_error(samples, run.result);
    runs.push_back(std::move(run));
  }
  return runs;
}

// The optical mean the IMU attitude is compared with (and the magnetic field
// calibrated from): the quaternion eigen mean.
constexpr const char* kReferenceMean = "quat-eigen";

const average::MeanResult& reference_mean(const std::vector<MethodRun>& runs) {
  for (const auto& run : runs) {
    if (run.name == kReferenceMean) return run.result;
  }
  throw Error(std::string("still-segments: no ") + kReferenceMean + " mean among the averaging methods");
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
  if (args.positionals().empty()) throw UsageError("needs the input FILE");
  // hdf5 by the file's name unless --format says otherwise; csv with --columns.
  std::string format = args.get("--format");
  if (!args.has("--format") && data::is_hdf5_path(args.input())) format = "hdf5";
  if (!args.has("--format") && args.has("--columns")) format = "csv";
  if (format != "broad" && format != "hdf5" && format != "csv") {
    throw UsageError("--format must be broad, hdf5 or csv, not " + cli_quote(format));
  }
  if ((format == "csv") != args.has("--columns")) {
    throw UsageError(format == "csv" ? "--format csv needs --columns FIELD=COLUMN,..."
                                     : "--columns applies to --format csv (" + format + " has its own layout)");
  }
  data::BroadReader::Options read_options;
  read_options.columns = args.get("--columns");
  const std::string unit = args.get("--time-unit");
  if (unit == "s") read_options.time_scale = 1;
  else if (unit == "ms") read_options.time_scale = 1e-3;
  else if (unit == "us") read_options.time_scale = 1e-6;
  else if (unit == "ns") read_options.time_scale = 1e-9;
  else throw UsageError("--time-unit must be s, ms, us or ns, not " + cli_quote(unit));
  if (format == "hdf5" && args.has("--time-unit")) {
    throw UsageError("--time-unit: hdf5 times come from its sampling_rate");
  }
  data::StillSegmentOptions seg_options;
  seg_options.gyro_threshold_rad_s =
      args.get_double_in("--gyro-threshold", 0, HUGE_VAL, /*lo_open=*/true, /*hi_open=*/true);
  seg_options.min_duration_s = args.get_double_in("--min-duration", 0, HUGE_VAL, false, /*hi_open=*/true);
  const long long calibration = args.get_int_in("--calibration-segment", 0, std::numeric_limits<long long>::max());
  // Residuals are angles in [0, 180] degrees: a larger scale changes nothing.
  const double robust_scale_rad = args.get_double_in("--robust-scale", 0, 180, /*lo_open=*/true) / kDegreesPerRadian;
  const bool json = args.has("--json");

  const std::string path = args.input();
  // The file format's floor (rotation_reader.h): BROAD writes 9 digits.
  read_options.quaternion_tolerance = std::max(input_tolerance(args), read_options.quaternion_tolerance);
  std::vector<data::BroadSample> samples;
  if (format == "hdf5") {
    samples = data::read_broad_hdf5(readable_input(path), read_options);
  } else {
    samples = data::read_broad(readable_input(path), read_options);
  }
  if (samples.empty()) throw InvalidInput(path + ": no data rows");
  const std::vector<data::StillSegment> segments = data::detect_still_segments(samples, seg_options);
  if (segments.empty()) throw InvalidInput(path + ": no still segment (|gyr| < threshold for longer than the minimum duration)");
  const bool any_optical =
      std::any_of(samples.begin(), samples.end(), [](const data::BroadSample& s) { return s.has_optical; });
  if (calibration < 0 || calibration >= static_cast<long long>(segments.size())) {
    throw UsageError("--calibration-segment " + std::to_string(calibration) + " is not one of the " +
                     std::to_string(segments.size()) + " segments");
  }

  struct SegmentReport {
    data::StillSegment segment;
    std::size_t optical_count = 0;
    std::vector<MethodRun> runs;
    double method_spread_rad = 0;  // largest angle between two methods' means
    estimate::DirectionStatistics acc, mag;
    estimate::ImuAttitude imu;
    bool has_error = false;
    estimate::AttitudeError imu_error;  // against the optical reference mean
  };
  std::vector<SegmentReport> reports;
  for (const auto& seg : segments) {
    SegmentReport rep;
    rep.segment = seg;
    average::Samples optical;
    std::vector<Eigen::Vector3d> acc, mag;
    for (std::size_t i = seg.begin; i < seg.end; ++i) {
      const auto& s = samples[i];
      if (s.has_acc) acc.push_back(s.acc);
      if (s.has_mag) mag.push_back(s.mag);
      if (s.has_optical) optical.push_back(s.optical);
    }
    rep.optical_count = optical.size();
    if (!optical.empty()) {
      rep.runs = average_every_way(optical, robust_scale_rad);
      for (const auto& a : rep.runs)
        for (const auto& b : rep.runs)
          rep.method_spread_rad = std::max(rep.method_spread_rad, geodesic_distance(a.result.rotation, b.result.rotation));
    }
    rep.acc = estimate::direction_statistics(acc);
    rep.mag = estimate::direction_statistics(mag);
    reports.push_back(rep);
  }

  // Magnetic field calibration: m_world = R_opt * m_body on the chosen segment.
  const SegmentReport& cal = reports[static_cast<std::size_t>(calibration)];
  if (cal.runs.empty() && any_optical) {
    throw InvalidInput(path + ": calibration segment " + std::to_string(calibration) + " has no optical readings");
  }
  const Eigen::Vector3d up_world(0, 0, 1);
  // Unit, or zero when the segment has no field direction (or the file no
  // orientation readings to calibrate from).
  const Eigen::Vector3d mag_world =
      cal.runs.empty() ? Eigen::Vector3d::Zero() : estimate::world_direction(reference_mean(cal.runs).rotation, cal.mag);
  estimate::AttitudeErrorRms evaluation;  // over the segments other than the calibration one
  for (std::size_t k = 0; k < reports.size(); ++k) {
    auto& rep = reports[k];
    rep.imu = estimate::imu_attitude(rep.acc, rep.mag, up_world, mag_world);
    if (rep.imu.available && !rep.runs.empty()) {
      rep.imu_error = estimate::attitude_error(rep.imu.fit, reference_mean(rep.runs).rotation);
      rep.has_error = true;
      if (static_cast<long long>(k) != calibration) evaluation.add(rep.imu_error);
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
        o.add("rms_deg", r.rms_residual_rad * kDegreesPerRadian);
        o.add("std_error_deg", std::sqrt(r.mean_covariance.trace()) * kDegreesPerRadian);
        o.add("covariance", Eigen::MatrixXd(r.mean_covariance));
        if (rep.runs[m].correlated.count >= 2) {
          o.add_raw("correlated_error", correlated_error_json(rep.runs[m].correlated));
        } else {
          o.add_null("correlated_error");
        }
        o.add("iterations", r.iterations).add("converged", r.converged).add("unique", r.uniqueness.unique);
        o.add("outliers", static_cast<long long>(r.outlier_indices.size()));
        means += (m ? ", " : "") + o.str();
      }
      seg.add_raw("means", means + "]");
      seg.add("method_spread_deg", rep.method_spread_rad * kDegreesPerRadian);
      seg.add("calibration", static_cast<long long>(k) == calibration);
      if (rep.imu.available) {
        const auto& q = rep.imu.fit.quaternion;
        seg.add("imu_quaternion", std::vector<double>{q.w(), q.x(), q.y(), q.z()});
        seg.add("imu_error_deg", (rep.has_error ? rep.imu_error.error_rad : NAN) * kDegreesPerRadian);
        seg.add("imu_predicted_deg", (rep.has_error ? rep.imu_error.predicted_rad : NAN) * kDegreesPerRadian);
      } else {
        seg.add("imu_unavailable", rep.imu.unavailable_reason);
      }
      arr += (k ? ", " : "") + seg.str();
    }
    JsonObject out;
    out.add("file", path).add("format", format).add("samples", samples.size()).add("count", reports.size());
    out.add_raw("segments", arr + "]");
    out.add("calibration_segment", calibration);
    out.add("magnetic_field_world", std::vector<double>{mag_world.x(), mag_world.y(), mag_world.z()});
    if (evaluation.count) out.add("imu_rms_error_deg", evaluation.rms_error_rad() * kDegreesPerRadian);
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
    std::cout << "  method          quaternion (w x y z)                      rms spread  std error     corr SE   n_eff   iters  unique\n";
    for (const auto& run : rep.runs) {
      const auto& r = run.result;
      const bool has_corr = run.correlated.count >= 2;
      char line[320];
      std::snprintf(line, sizeof line, "  %-14s %9.6f %9.6f %9.6f %9.6f   %8.4f deg %8.5f deg %8.5f deg %7.0f %5d   %s%s\n",
                    run.name.c_str(), r.rotation.w(), r.rotation.x(), r.rotation.y(), r.rotation.z(),
                    r.rms_residual_rad * kDegreesPerRadian, std::sqrt(r.mean_covariance.trace()) * kDegreesPerRadian,
                    has_corr ? std::sqrt(run.correlated.correlated_covariance.trace()) * kDegreesPerRadian : NAN,
                    has_corr ? run.correlated.effective_count : NAN, r.iterations,
                    r.uniqueness.unique ? "yes" : "NO", r.converged ? "" : " (not converged)");
      std::cout << line;
    }
    const MethodRun* ref = nullptr;
    for (const auto& run : rep.runs) {
      if (run.name == kReferenceMean) ref = &run;
    }
    if (ref != nullptr && ref->correlated.correlated) {
      std::cout << "  warning: " << ref->correlated.warning << "\n";
    }
    std::cout << "  largest angle between two methods' means: " << fmt(rep.method_spread_rad * kDegreesPerRadian, "%.2e")
              << " deg\n";
    if (rep.imu.available) {
      std::cout << "  IMU (accelerometer + magnetometer, q-method) vs optical quat-eigen mean: "
                << fmt(rep.imu_error.error_rad * kDegreesPerRadian, "%.3f") << " deg (predicted 1-sigma "
                << fmt(rep.imu_error.predicted_rad * kDegreesPerRadian, "%.3f") << " deg from the sensor noise)"
                << (static_cast<long long>(k) == calibration ? "  [calibration segment: the magnetic field was fitted here]"
                                                             : "")
                << "\n";
    } else {
      std::cout << "  IMU attitude: not available: " << rep.imu.unavailable_reason << "\n";
    }
    std::cout << "\n";
  }
  std::cout << "The world magnetic field direction (" << fmt(mag_world.x()) << ", " << fmt(mag_world.y()) << ", "
            << fmt(mag_world.z()) << ") is not given by the dataset: it was calibrated on segment " << calibration
            << " from its optical mean; gravity is +z (up) in the optical world frame.\n";
  if (evaluation.count) {
    std::cout << "IMU attitude error on the " << evaluation.count << " other segments: RMS "
              << fmt(evaluation.rms_error_rad() * kDegreesPerRadian, "%.3f")
              << " deg (predicted from sensor noise alone: "
              << fmt(evaluation.rms_predicted_rad() * kDegreesPerRadian, "%.3f")
              << " deg; the difference is sensor misalignment, calibration and field disturbance).\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace rotkit
