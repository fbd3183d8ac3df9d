// rotkit interpolate: keyframe quaternions in, evenly spaced samples out.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/spline.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/text_source.h"

namespace rotkit {
namespace cli {

namespace {
const std::vector<OptionSpec>& options() {
  static const std::vector<OptionSpec> specs = {
      {"--method", "NAME", "slerp, nlerp, squad or spline (cumulative cubic B-spline through the keyframes)",
       "slerp"},
      {"--steps", "N", "number of evenly spaced samples from the first to the last keyframe time, in [1, 1e9]", ""},
      {"--at", "TIMES",
       "sample at these times instead: T1,T2,... (numbers), or a FILE of times (one per line, first column)", ""},
      {"--order", "ORDER", "quaternion component order, wxyz or xyzw (input and output)", "wxyz"},
      {"--angular-velocity", "", "spline only: append the body angular velocity wx,wy,wz (rad per time unit)",
       ""},
      tolerance_option(),
      {"--format", "FMT", "keyframe file format: " + format_names(data::FormatUse::read_rotations) +
                          " (not csv: each record's rotation and time, or its index where the format has no time)",
       "csv"},
      {"-o", "FILE", "write to FILE (atomically) instead of standard output", ""},
  };
  return specs;
}
const char* kDescription =
    "Reads keyframes, one per row: 4 numbers (a quaternion; keyframe k is at time k) or 5\n"
    "numbers (time, then the quaternion; times strictly increasing). Writes N rows\n"
    "'t,q...' at evenly spaced times from the first to the last keyframe, shortest exact\n"
    "numbers (they read back exactly), quaternions canonical (w >= 0).\n"
    "  slerp   constant angular rate between keyframes, shortest path\n"
    "  nlerp   normalized linear blend (same path, non-constant rate)\n"
    "  squad   Shoemake's spherical quadrangle, C1 through the keyframes\n"
    "  spline  cumulative cubic B-spline (Kim et al. 1995) fitted to pass through the\n"
    "          keyframes, C2 for uniform times\n"
    "--at samples at given times instead of --steps: a comma-separated list of numbers\n"
    "(--at 0.5,1.25,3), or else a file of times, one per line (its first column: a TUM\n"
    "trajectory or KITTI's times.txt works), in any order. Every time must lie within\n"
    "[first, last] keyframe time (both included); one outside stops the run with exit 2\n"
    "naming it (and its FILE:LINE) and the range. Rows come out in the order given.";

enum class Method { slerp, nlerp, squad, spline };

Method parse_method(const std::string& s) {
  if (s == "slerp") return Method::slerp;
  if (s == "nlerp") return Method::nlerp;
  if (s == "squad") return Method::squad;
  if (s == "spline") return Method::spline;
  throw UsageError("--method must be slerp, nlerp, squad or spline, not " + cli_quote(s));
}
}  // namespace

int run_interpolate(int argc, char** argv) {
  const Args args(argc, argv, options());
  if (args.help()) {
    print_help(std::cout, "rotkit interpolate --method METHOD (--steps N | --at T1,T2,...|FILE) [options] [FILE|-]", kDescription,
               options());
    return 0;
  }
  const Method method = parse_method(args.get("--method"));
  if (args.has("--steps") == args.has("--at")) throw UsageError("needs one of --steps N and --at TIMES");
  const long long steps = args.has("--steps") ? args.get_int_in("--steps", 1, 1000000000) : 0;
  QuatOrder order;
  try {
    order = parse_quat_order(args.get("--order"));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
  const bool with_velocity = args.has("--angular-velocity");
  if (with_velocity && method != Method::spline) throw UsageError("--angular-velocity needs --method spline");
  const double tolerance = input_tolerance(args);

  const data::FileFormat& format = format_option(args, "--format", data::FormatUse::read_rotations);
  AtomicOutput output(args.get("-o"));  // before the input: a missing folder fails at once
  const std::string input = readable_input(args.input());
  std::vector<double> times;
  std::vector<Eigen::Quaterniond> keys;
  if (!format.traits.caller_columns) {
    // The file format fixes the quaternion order and frame: --order applies
    // to the output only.
    data::RotationReaderOptions read_options;
    read_options.values.tolerance = tolerance;
    auto rotations = data::open_rotation_reader(input, format, read_options);
    data::RotationSample sample;
    while (rotations->next(sample)) {
      const double t = std::isnan(sample.time) ? static_cast<double>(keys.size()) : sample.time;
      if (!std::isfinite(t)) throw ParseError(rotations->source(), sample.line, "keyframe time is not finite");
      if (!times.empty() && !(t > times.back())) {
        throw ParseError(rotations->source(), sample.line, "keyframe times must increase strictly");
      }
      Eigen::Quaterniond q = sample.rotation;
      if (!keys.empty() && keys.back().coeffs().dot(q.coeffs()) < 0) q.coeffs() = -q.coeffs();
      times.push_back(t);
      keys.push_back(q);
    }
    if (keys.empty()) throw ParseError(rotations->source(), rotations->line(), "no keyframes");
    report_skipped_rows("interpolate", *rotations);
  } else {
    auto reader = data::NumberTableReader::open(input);
    data::NumberRow row;
    int columns = 0;
    while (reader->next(row)) {
      const int n = static_cast<int>(row.values.size());
      if (n != 4 && n != 5) reader->fail(row.line, "a keyframe needs 4 numbers (quaternion) or 5 (t, quaternion), found " + std::to_string(n));
      if (columns == 0) columns = n;
      if (n != columns) reader->fail(row.line, "found " + std::to_string(n) + " numbers, earlier rows have " + std::to_string(columns));
      const double t = n == 5 ? row.values[0] : static_cast<double>(keys.size());
      if (!std::isfinite(t)) reader->fail(row.line, "keyframe time " + format_number(t) + " is not finite");
      if (!times.empty() && !(t > times.back())) reader->fail(row.line, "keyframe times must increase strictly");
      Eigen::Quaterniond q;
      try {
        q = checked_unit_quaternion(quat_from_buffer(row.values.data() + (n - 4), order), tolerance);
      } catch (const InvalidInput& e) {
        reader->fail(row.line, e.what());
      }
      // Keep consecutive keyframes in one hemisphere: SQUAD and NLERP then take
      // the short way between them.
      if (!keys.empty() && keys.back().coeffs().dot(q.coeffs()) < 0) q.coeffs() = -q.coeffs();
      times.push_back(t);
      keys.push_back(q);
    }
    if (keys.empty()) reader->fail(reader->line(), "no keyframes");
  }

  // --at: the requested times, each with where it came from for messages.
  struct RequestedTime {
    double t;
    std::string where;  // "--at value 2" or "FILE:LINE"
  };
  std::vector<RequestedTime> requested;
  if (args.has("--at")) {
    const std::string at = args.get("--at");
    std::vector<double> listed;
    bool is_list = !at.empty();
    std::size_t start = 0;
    while (is_list && start <= at.size()) {
      const std::size_t comma = std::min(at.find(',', start), at.size());
      double v = 0;
      if (!data::parse_number(std::string_view(at).substr(start, comma - start), &v)) is_list = false;
      listed.push_back(v);
      start = comma + 1;
    }
    if (is_list) {
      for (std::size_t k = 0; k < listed.size(); ++k) {
        if (!std::isfinite(listed[k])) throw UsageError("--at: time " + std::to_string(k + 1) + " is not finite");
        requested.push_back({listed[k], "--at time " + std::to_string(k + 1)});
      }
    } else {
      auto times_file = data::NumberTableReader::open(readable_input(at));
      data::NumberRow row;
      while (times_file->next(row)) {
        if (row.values.empty()) continue;
        requested.push_back({row.values[0], times_file->source() + ":" + std::to_string(row.line)});
      }
      if (requested.empty()) times_file->fail(times_file->line(), "no times to sample at");
    }
    for (const auto& r : requested) {
      if (!(r.t >= times.front() && r.t <= times.back())) {
        throw InvalidInput(r.where + ": t = " + format_double(r.t) + " is outside the keyframe range [" +
                           format_double(times.front()) + ", " + format_double(times.back()) +
                           "] (interpolate does not extrapolate)");
      }
    }
  }

  std::vector<Eigen::Quaterniond> controls;
  CubicBSplineSO3<double> spline;
  if (method == Method::squad) {
    controls.resize(keys.size());
    for (std::size_t k = 0; k < keys.size(); ++k) {
      controls[k] = (k == 0 || k + 1 == keys.size()) ? keys[k]
                                                     : squad_control_point(keys[k - 1], keys[k], keys[k + 1]);
    }
  } else if (method == Method::spline) {
    CubicBSplineSO3<double>::FitReport report;
    spline = CubicBSplineSO3<double>::fit_through(times, keys, {}, &report);
    if (!report.converged) {
      std::cerr << "rotkit interpolate: warning: the spline misses a keyframe by " << report.max_error_rad
                << " rad after " << report.iterations << " iterations\n";
    }
  }

  std::ostream& out = output.stream();
  const double t0 = times.front(), t1 = times.back();
  double buf[4];
  const long long rows = requested.empty() ? steps : static_cast<long long>(requested.size());
  for (long long s = 0; s < rows; ++s) {
    // core's time helpers are overflow-free for any finite keyframe times.
    const double t = requested.empty() ? evenly_spaced_time(t0, t1, s, steps) : requested[s].t;
    Eigen::Quaterniond q;
    if (keys.size() == 1) {
      q = keys[0];
    } else if (method == Method::spline) {
      q = spline.value(t);
    } else {
      const KeyframeSegment<double> at = locate_keyframe_segment(times, t);
      const std::size_t seg = at.index;
      const double u = at.fraction;
      switch (method) {
        case Method::slerp: q = slerp(keys[seg], keys[seg + 1], u); break;
        case Method::nlerp: q = nlerp(keys[seg], keys[seg + 1], u); break;
        default: q = squad(keys[seg], keys[seg + 1], controls[seg], controls[seg + 1], u); break;
      }
    }
    // Never a silent NaN row: finite keyframes must give a finite rotation.
    if (!q.coeffs().allFinite()) {
      throw std::runtime_error("interpolation gave a non-finite rotation at t = " + format_double(t));
    }
    quat_to_buffer(canonical(q), buf, order);
    out << format_double(t);
    for (double v : buf) out << ',' << format_double(v);
    if (with_velocity) {
      const Eigen::Vector3d w = keys.size() == 1 ? Eigen::Vector3d::Zero() : spline.angular_velocity(t);
      if (!w.allFinite()) {
        throw std::runtime_error("the spline's angular velocity is not finite at t = " + format_double(t));
      }
      for (int k = 0; k < 3; ++k) out << ',' << format_double(w[k]);
    }
    out << '\n';
  }
  output.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
