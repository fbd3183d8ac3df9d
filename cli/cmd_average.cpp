// rotkit average: many readings of one orientation in, one JSON object out.
#include <algorithm>
#include <cmath>
#include <memory>
#include <iostream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "correlated_json.h"
#include "rotkit/average/average.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/registry.h"
#include "rotkit/core/types.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/text_source.h"

namespace rotkit {
namespace cli {

namespace {

// "chordal, quat-eigen, ... or tls-ceres": every name of the registry.
std::string method_names() {
  std::string names = registry_names(average::mean_methods());
  const std::size_t last = names.rfind(", ");
  if (last != std::string::npos) names.replace(last, 2, " or ");
  return names;
}

// "huber, cauchy, ...": the robust entries' names.
std::string robust_method_names() {
  std::string out;
  for (const average::MeanMethod& m : average::mean_methods()) {
    if (!m.robust()) continue;
    if (!out.empty()) out += ", ";
    out += m.name;
  }
  return out;
}

const std::vector<OptionSpec>& options() {
  static const std::vector<OptionSpec> specs = {
      {"--method", "NAME", method_names(), "karcher"},
      {"--scale", "DEG", "robust methods: the loss scale c in degrees, in (0, 180]", "5"},
      {"--weights", "", "use each sample's weight (csv: a fifth column after the quaternion)", ""},
      {"--order", "ORDER", "csv quaternion component order, wxyz or xyzw", "wxyz"},
      {"--format", "FMT", "input format: " + format_names(data::FormatUse::read_rotations), "csv"},
      {"--max-iterations", "N", "iterative methods: cap on the number of updates, in [0, 1e9]", "200"},
      {"--rows", "A:B", "average data rows A..B-1 only (0-based, half-open; A: or :B leave a side open)", ""},
      {"--time", "T0:T1", "average the records with T0 <= t < T1 only (half-open; either side may be empty)", ""},
      tolerance_option(),
      lenient_option(),
      {"-o", "FILE", "write the JSON to FILE (atomically) instead of standard output", ""},
  };
  return specs;
}

// The method list of the help text: one line per registry entry.
std::string description() {
  std::string methods;
  for (const average::MeanMethod& m : average::mean_methods()) {
    std::string name = m.name;
    name.resize(std::max<std::size_t>(name.size() + 1, 21), ' ');
    methods += "  " + name + m.summary + "\n";
  }
  return "Averages rotations read one per row (csv: a quaternion, 4 numbers, in --order; other\n"
         "formats: their own rotation column) and prints one JSON object:\n"
         "  method, count, total_weight, effective_count, quaternion [w,x,y,z] (canonical, w >= 0),\n"
         "  matrix (3x3, nested rows), rotvec (rad), rms_deg, median_deg, max_deg, iterations,\n"
         "  converged, final_step_rad, final_gradient_norm, covariance (standard error of the mean,\n"
         "  3x3, rad^2, in the right tangent space of the mean: R_true = R_mean exp(e)),\n"
         "  scatter_covariance (rad^2, same space), standard_error_deg (per axis), unique,\n"
         "  eigengap, within_uniqueness_ball, enclosing_radius_deg, uniqueness_reason when not\n"
         "  unique; robust methods add scale_deg, outliers (0-based data-row indices),\n"
         "  outlier_lines (line numbers) and, beside the all-sample rms_deg, max_deg and\n"
         "  scatter_covariance, the same over the inliers alone: inlier_count, inlier_rms_deg,\n"
         "  inlier_max_deg, inlier_scatter_covariance (rad^2). skipped_rows: rows skipped.\n"
         "Methods:\n" +
         methods +
         "The streamed methods hold no samples: their residual statistics use the chordal residual\n"
         "2 sin(theta/2) (equal to theta to a relative theta^2/24), and median_deg, max_deg,\n"
         "within_uniqueness_ball and enclosing_radius_deg are null (the stream cannot know them).\n"
         "Correlated readings: correlated_error has the standard error that accounts for the\n"
         "autocorrelation of the residuals e_i = log(R_mean^T R_i) in input order (Geyer's initial\n"
         "monotone sequence estimator, per tangent axis: effective_sample_size, autocorrelation_time,\n"
         "standard_error_deg, and batch means beside it); standard_error_deg above assumes\n"
         "independent readings. A warning goes to standard error when the two differ by more than\n"
         "2x. The streamed methods keep the samples for it up to 1e6 rows (beyond: null and why).\n"
         "Selection: --rows A:B counts the records the reader delivers (0-based, half-open [A, B)),\n"
         "--time T0:T1 keeps T0 <= t < T1 (records without a time are an error); both together\n"
         "keep what both select. selection reports what was averaged: first_row, end_row,\n"
         "t_first, t_last (null without times).\n"
         "Bad rows (NaN, zero quaternion, norm off 1 by more than --tolerance, negative weight) stop\n"
         "the run with FILE:LINE: what is wrong and exit 2 (with --lenient they are skipped); rows\n"
         "skipped are counted on standard error and in skipped_rows.";
}

const average::MeanMethod& parse_method(const std::string& s) {
  if (const average::MeanMethod* m = average::find_mean_method(s)) return *m;
  throw UsageError("--method must be " + method_names() + ", not " + cli_quote(s));
}

Eigen::MatrixXd as_matrix(const Eigen::Matrix3d& m) { return Eigen::MatrixXd(m); }

std::vector<double> as_vector(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

double degrees_or_nan(double rad) { return rad * kDegreesPerRadian; }

// The streamed methods keep the samples for the correlated standard error up
// to this many (32 bytes each, and the FFT's 2 x 16 bytes per sample per axis).
constexpr std::size_t kMaxHeldForCorrelation = 1000000;

// "A:B" with either side empty (open). Parsed as numbers by `parse`.
template <typename T, typename Parse>
std::pair<T, T> parse_range(const std::string& option, const std::string& text, T open_lo, T open_hi, Parse parse) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos) {
    throw UsageError(option + " must be FROM:TO (either side may be empty), not " + cli_quote(text));
  }
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  std::pair<T, T> r{open_lo, open_hi};
  if (!a.empty() && !parse(a, &r.first)) throw UsageError(option + ": " + cli_quote(a) + " is not a valid bound");
  if (!b.empty() && !parse(b, &r.second)) throw UsageError(option + ": " + cli_quote(b) + " is not a valid bound");
  if (!(r.first < r.second)) throw UsageError(option + " " + cli_quote(text) + " selects nothing (FROM must be < TO)");
  return r;
}

bool parse_row(const std::string& s, long long* out) {
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 18) return false;
  *out = std::stoll(s);
  return true;
}

bool parse_time(const std::string& s, double* out) { return data::parse_number(s, out) && std::isfinite(*out); }

}  // namespace

int run_average(int argc, char** argv) {
  const Args args(argc, argv, options());
  if (args.help()) {
    print_help(std::cout, "rotkit average --method NAME [--scale DEG] [--weights] [--order wxyz|xyzw] [--format FMT] [FILE|-]",
               description(), options());
    return 0;
  }
  const std::string method_name = args.get("--method");
  const average::MeanMethod& method = parse_method(method_name);
  if (args.has("--scale") && !method.robust()) {
    throw UsageError("--scale applies to the robust methods (" + robust_method_names() + ") only");
  }
  // Residuals are geodesic angles in [0, 180] degrees: a larger scale is the
  // same estimate as 180.
  const double scale_deg = args.get_double_in("--scale", 0, 180, /*lo_open=*/true);
  const long long max_iterations = args.get_int_in("--max-iterations", 0, 1000000000);

  data::RotationReaderOptions read_options;
  try {
    read_options.values.order = parse_quat_order(args.get("--order"));
  } catch (const InvalidInput& e) {
    throw UsageError(std::string("--order: ") + e.what());
  }
  const data::FileFormat& format = format_option(args, "--format", data::FormatUse::read_rotations);
  const bool use_weights = args.has("--weights");
  read_options.weights = use_weights && format.traits.caller_columns;  // csv: a weight column
  read_options.values.tolerance = input_tolerance(args);
  read_options.lenient = args.has("--lenient");
  // Opened before the input is read: a missing folder fails at once, not
  // after a long read.
  AtomicOutput output(args.get("-o"));
  auto reader = data::open_rotation_reader(readable_input(args.input()), format, read_options);

  // Data errors found after reading (no rows, all weights zero) point at the
  // end of the input.
  auto fail_at_end = [&](const std::string& what) -> void { throw ParseError(reader->source(), reader->line(), what); };

  // --rows / --time: which records are averaged.
  const bool by_rows = args.has("--rows"), by_time = args.has("--time");
  constexpr long long kNoEnd = std::numeric_limits<long long>::max();
  const auto rows = by_rows ? parse_range<long long>("--rows", args.get("--rows"), 0, kNoEnd, parse_row)
                            : std::pair<long long, long long>{0, kNoEnd};
  const auto span = by_time ? parse_range<double>("--time", args.get("--time"), -HUGE_VAL, HUGE_VAL, parse_time)
                            : std::pair<double, double>{-HUGE_VAL, HUGE_VAL};
  long long row = -1;                             // data row of the current record
  long long first_row = -1, end_row = -1;         // selected rows seen
  double t_first = NAN, t_last = NAN;
  // Reads the next selected record; false at the end (or past --rows' end).
  auto next_selected = [&](data::RotationSample& s) -> bool {
    while (true) {
      if (row + 1 >= rows.second) return false;
      if (!reader->next(s)) return false;
      ++row;
      if (row < rows.first) continue;
      if (by_time) {
        if (std::isnan(s.time)) {
          throw ParseError(reader->source(), s.line, "--time: this record has no time (" + std::string(format.name) +
                                                         " records carry none; --times-file is convert's)");
        }
        if (!(s.time >= span.first && s.time < span.second)) continue;
      }
      if (first_row < 0) first_row = row, t_first = s.time;
      end_row = row + 1;
      t_last = s.time;
      return true;
    }
  };

  average::MeanMethodOptions method_options;
  method_options.max_iterations = static_cast<int>(max_iterations);
  method_options.loss.scale = scale_deg / kDegreesPerRadian;

  average::MeanResult result;
  std::vector<std::size_t> lines;  // line of each held sample
  average::Samples held;           // the samples, in input order (the correlated standard error)
  average::Weights held_weights;
  std::string correlation_unavailable;
  data::RotationSample sample;
  if (method.streamable()) {
    // Constant memory: only the sufficient statistics are kept.
    const std::unique_ptr<average::MeanStream> stream = method.make_stream(method_options);
    std::size_t count = 0;
    double weight_sum = 0;
    while (next_selected(sample)) {
      const double w = use_weights ? sample.weight : 1.0;
      stream->add(sample.rotation, w);
      ++count;
      weight_sum += w;
      if (count <= kMaxHeldForCorrelation) {
        held.push_back(sample.rotation);
        held_weights.push_back(w);
      }
    }
    if (count > kMaxHeldForCorrelation) {
      held.clear();
      held.shrink_to_fit();
      correlation_unavailable = "streamed over " + std::to_string(kMaxHeldForCorrelation) +
                                " samples: not kept for the autocorrelation (use --method karcher)";
    }
    if (count == 0) fail_at_end(by_rows || by_time ? "no rotations in the selection (--rows, --time)" : "no rotations to average");
    if (!(weight_sum > 0)) fail_at_end("all weights are zero");
    result = stream->result();
  } else {
    average::Samples& samples = held;
    average::Weights& weights = held_weights;
    while (next_selected(sample)) {
      samples.push_back(sample.rotation);
      weights.push_back(use_weights ? sample.weight : 1.0);
      lines.push_back(sample.line);
    }
    if (samples.empty()) fail_at_end(by_rows || by_time ? "no rotations in the selection (--rows, --time)" : "no rotations to average");
    try {
      result = method.run(samples, weights, method_options);
    } catch (const ParseError&) {
      throw;
    } catch (const InvalidInput& e) {
      fail_at_end(e.what());
    }
  }

  const Eigen::Quaterniond q = canonical(result.rotation);
  JsonObject json;
  json.add("method", method_name)
      .add("format", format.name)
      .add("count", result.count)
      .add("total_weight", result.total_weight)
      .add("effective_count", result.effective_count)
      .add("quaternion", std::vector<double>{q.w(), q.x(), q.y(), q.z()})
      .add("matrix", as_matrix(q.toRotationMatrix()))
      .add("rotvec", as_vector(rotvec_from_quat(q)))
      .add("rms_deg", degrees_or_nan(result.rms_residual_rad))
      .add("median_deg", degrees_or_nan(result.median_residual_rad))
      .add("max_deg", degrees_or_nan(result.max_residual_rad))
      .add("iterations", result.iterations)
      .add("converged", result.converged)
      .add("final_step_rad", result.final_step_rad)
      .add("final_gradient_norm", result.final_gradient_norm)
      .add("covariance", as_matrix(result.mean_covariance))
      .add("scatter_covariance", as_matrix(result.scatter_covariance))
      .add("covariance_frame", "right tangent space of the mean, rad^2")
      .add("standard_error_deg", as_vector(result.mean_covariance.diagonal().cwiseSqrt() * kDegreesPerRadian))
      .add("unique", result.uniqueness.unique)
      .add("eigengap", result.uniqueness.eigengap)
      .add("enclosing_radius_deg", degrees_or_nan(result.uniqueness.enclosing_radius_rad));
  // A stream keeps no samples, so the ball is unknown (NaN radius): null, not false.
  if (std::isnan(result.uniqueness.enclosing_radius_rad)) {
    json.add_null("within_uniqueness_ball");
  } else {
    json.add("within_uniqueness_ball", result.uniqueness.within_uniqueness_ball);
  }
  if (!result.uniqueness.unique) json.add("uniqueness_reason", result.uniqueness.reason);
  if (method.robust()) {
    std::vector<long long> rows, outlier_lines;
    for (std::size_t i : result.outlier_indices) {
      rows.push_back(static_cast<long long>(i));
      outlier_lines.push_back(static_cast<long long>(lines[i]));
    }
    json.add("scale_deg", scale_deg).add("outliers", rows).add("outlier_lines", outlier_lines);
    // rms_deg, max_deg and scatter_covariance above are over every sample,
    // the rejected ones included; these are over the inliers alone.
    json.add("inlier_count", result.inlier_count)
        .add("inlier_rms_deg", degrees_or_nan(result.inlier_rms_residual_rad))
        .add("inlier_max_deg", degrees_or_nan(result.inlier_max_residual_rad))
        .add("inlier_scatter_covariance", as_matrix(result.inlier_scatter_covariance));
  }
  if (correlation_unavailable.empty() && held.size() < 2) correlation_unavailable = "fewer than 2 samples";
  average::CorrelatedError correlated;
  if (correlation_unavailable.empty()) {
    correlated = average::correlated_standard_error(held, result, use_weights ? held_weights : average::Weights{});
    json.add_raw("correlated_error", correlated_error_json(correlated));
  } else {
    json.add_null("correlated_error").add("correlated_error_reason", correlation_unavailable);
  }
  if (by_rows || by_time) {
    JsonObject selection;
    if (by_rows) selection.add("rows", args.get("--rows"));
    if (by_time) selection.add("time", args.get("--time"));
    selection.add("first_row", first_row).add("end_row", end_row);
    selection.add("t_first", t_first).add("t_last", t_last);
    json.add_raw("selection", selection.str());
  }
  if (correlated.correlated) std::cerr << "rotkit average: warning: " << correlated.warning << "\n";
  json.add("skipped_rows", reader->skipped_rows());
  report_skipped_rows("average", *reader);
  if (!result.converged) {
    std::cerr << "rotkit average: warning: " << method_name << " did not converge in " << result.iterations
              << " iterations (last step " << result.final_step_rad << " rad)\n";
  }
  if (!result.uniqueness.unique) {
    std::cerr << "rotkit average: warning: the mean is not unique: " << result.uniqueness.reason << "\n";
  }

  output.stream() << json.str() << "\n";
  output.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
