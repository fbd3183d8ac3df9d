// rotkit average-graph: multiple rotation averaging. A view graph file in
// (relative rotations R_ij = R_i^T R_j, rotkit/core/view_graph.h), the
// absolute rotation of every view out, one JSON summary on standard output.
// The methods are the registry of rotkit::graph (graph_methods()), the
// formats the registry of rotkit::data (file_formats()): this file only wires
// them, and keeps no list of either.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/registry.h"
#include "rotkit/core/robust_loss.h"
#include "rotkit/core/types.h"
#include "rotkit/core/view_graph.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/rotation_writer.h"
#include "rotkit/data/synthetic.h"
#include "rotkit/graph/evaluate.h"
#include "rotkit/graph/graph.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace cli {

namespace {

using data::FileFormat;
using data::FormatTraits;
using data::FormatUse;

// ---- which formats serve which role: by their traits, never by a list of names ----

bool is_graph_format(const FormatTraits& t) { return t.relative_rotations; }
// A view's id goes in the format's id field (g2o, toro, colmap) or, where it
// has none, in its time column (csv: a first column; tum: the timestamp;
// euroc: the nanoseconds). A format with neither (kitti) cannot say which
// view a row is.
bool carries_view_ids(const FormatTraits& t) {
  return t.orientations && !t.imu && (t.ids || t.times || t.caller_columns);
}
// Truth: the same formats, and the graph formats (their vertices, or their
// noise-free edges chained).
bool is_truth_format(const FormatTraits& t) { return is_graph_format(t) || carries_view_ids(t); }

// The name of `rotkit generate graph`'s FILE.truth (`vertex id w x y z` lines):
// not a rotation format of the data registry, so the truth options name it apart.
constexpr const char* kGeneratedTruth = "truth";

// The scale of `--loss NAME` without one: Chatterjee and Govindu's 5 degrees.
constexpr double kDefaultLossScaleDeg = 5.0;

// Ids in a time column are doubles (tum, csv): exact up to 2^53.
constexpr double kExactIntegerLimit = 9007199254740992.0;

std::string method_names(const char* last_separator) {
  std::string names = registry_names(graph::graph_methods());
  const std::size_t last = names.rfind(", ");
  if (last != std::string::npos) names.replace(last, 2, last_separator);
  return names;
}

std::string robust_method_names() {
  std::string out;
  for (const graph::GraphMethod& m : graph::graph_methods()) {
    if (!m.robust) continue;
    out += (out.empty() ? "" : ", ") + std::string(m.name);
  }
  return out;
}

const std::vector<OptionSpec>& options() {
  static const std::vector<OptionSpec> specs = {
      {"--method", "NAME", registry_names(graph::graph_methods(), "|"), "certified"},
      {"--loss", "NAME[:SCALE]",
       "robust methods (" + robust_method_names() + "): the robust loss, SCALE in degrees of residual angle (" +
           robust_loss_syntax() + "; NAME alone: " + format_number(kDefaultLossScaleDeg) +
           " deg); default: the method's own loss",
       ""},
      {"--anchor", "ID", "the view fixed to the identity in its component (default: each component's lowest id)", ""},
      {"--format", "FMT", "input graph format: " + data::file_format_list(FormatUse::read_rotations, is_graph_format, " or "),
       "g2o"},
      {"--truth", "FILE", "ground truth: the errors after aligning the gauge go into the JSON", ""},
      {"--truth-format", "FMT",
       std::string(kGeneratedTruth) + " (rotkit generate graph's FILE.truth) or " +
           data::file_format_list(FormatUse::read_rotations, is_truth_format, " or ") +
           " (default: truth for a FILE ending in .truth, else --format)",
       ""},
      {"--covariance", "", "add each view's 3x3 covariance (rad^2, right tangent, anchor fixed) to the JSON", ""},
      {"-o", "FILE", "write the absolute rotations to FILE (atomically); - for standard output, the JSON summary then "
                     "goes to standard error", ""},
      {"--to-format", "FMT",
       "format of -o: " + data::file_format_list(FormatUse::write_rotations, carries_view_ids, " or "), "csv"},
      {"--order", "ORDER", "csv (-o and --truth): quaternion order of the `id,q` rows, wxyz or xyzw", "wxyz"},
      tolerance_option(),
  };
  return specs;
}

std::string description() {
  std::string methods;
  for (const graph::GraphMethod& m : graph::graph_methods()) {
    std::string name = m.name;
    name.resize(std::max<std::size_t>(name.size() + 1, 15), ' ');
    methods += "  " + name + m.summary + "\n";
  }
  return "Multiple rotation averaging: the absolute rotation R_i (body -> world) of every view of a\n"
         "graph of relative rotations R_ij = R_i^T R_j (g2o EDGE_SE3:QUAT, TORO EDGE3; formats with\n"
         "another convention are converted on reading). Each connected component is solved on its\n"
         "own, its anchor view fixed to the identity (--anchor, else its lowest id); views in no\n"
         "edge are listed as unsolved, never given a rotation.\n"
         "Methods (--method):\n" +
         methods +
         "\n"
         "Standard output: one JSON object: method, format, views (solved), edges, components, cost\n"
         "(the method's objective), chordal_cost (sum kappa_ij ||R_j - R_i R_ij||_F^2, every method on\n"
         "one scale), certified, lambda_min, certificate_tolerance (certified iff lambda_min >=\n"
         "-certificate_tolerance) and suboptimality_bound (certifying methods; else false\n"
         "and null), iterations, converged, seconds (the solve), read_seconds, outlier_edges,\n"
         "edge_residual_deg {median, rms, max}, unsolved_views (ids), warnings, per_component\n"
         "(anchor, views, edges, cost, iterations, converged, certified, lambda_min, certificate_tolerance,\n"
         "suboptimality_bound, staircase_rank); with --truth, truth {views, missing_in_truth,\n"
         "unsolved, mean_deg, median_deg, rms_deg, max_deg} after aligning the global rotation;\n"
         "with --covariance, covariance: [{id, matrix: 9 numbers, row-major}] per solved view.\n"
         "Warnings (a disconnected graph, no convergence, no certificate) also go to standard error;\n"
         "graphs over 1e5 edges report progress there.\n"
         "\n"
         "-o FILE: one row per solved view, ascending id, in --to-format. The view id is in the\n"
         "format's id field (g2o and toro vertices, colmap IMAGE_ID; ids >= 0) or in its time column\n"
         "(csv rows `id,w,x,y,z`; tum: the timestamp; euroc: the nanoseconds; |id| <= 2^53).\n"
         "--truth reads the same formats the same way, rotkit generate graph's FILE.truth, and graph\n"
         "files: their vertices, or, when they have none, their edges (noise-free) chained along a\n"
         "spanning tree.\n"
         "\n"
         "Bad input exits 2 with FILE:LINE: what is wrong: an edge to a view the file does not\n"
         "declare, a NaN, a rotation that is not one, a self-loop, a graph without edges; so does an\n"
         "anchor in no edge. No output file is left behind.";
}

const graph::GraphMethod& parse_method(const std::string& name) {
  if (const graph::GraphMethod* m = graph::find_graph_method(name)) return *m;
  throw UsageError("--method must be " + method_names(" or ") + ", not " + cli_quote(name));
}

const FileFormat& chosen_format(const std::string& option, const std::string& name, FormatUse use,
                                bool (*fits)(const FormatTraits&), const char* what) {
  const FileFormat* format = nullptr;
  try {
    format = &data::file_format(name, use);
  } catch (const InvalidInput& e) {
    throw UsageError(option + ": " + e.what());
  }
  if (!fits(format->traits)) {
    throw UsageError(option + " " + cli_quote(name) + ": " + what + " (expected " +
                     data::file_format_list(use, fits, " or ") + ")");
  }
  return *format;
}

bool ends_with(const std::string& s, std::string_view tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// A whole number in int64, all of the text.
std::optional<ViewId> parse_id(std::string_view text) {
  ViewId v = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return v;
}

// ---- truth ----

struct Truth {
  std::vector<ViewRotation> rotations;
  std::string kind;  // "vertices", "chained edges", "rows", "generated"
  std::vector<std::string> warnings;
};

// The id of a row of a format that has no id field: its time column.
ViewId id_from_time(const data::RotationSample& s, const std::string& source) {
  if (s.time_ns != data::RotationSample::kNoTimeNs) return s.time_ns;
  const double t = s.time;
  if (!(std::abs(t) <= kExactIntegerLimit) || t != std::floor(t)) {
    throw ParseError(source, s.line,
                     "the time column holds the view id, but " + format_number(t) +
                         " is not a whole number of magnitude <= 2^53");
  }
  return static_cast<ViewId>(t);
}

Truth read_generated_truth(const std::string& path, double tolerance) {
  const data::GroundTruth file = data::read_ground_truth(readable_input(path));
  Truth truth;
  truth.kind = "generated";
  std::size_t k = 0;
  for (const data::GroundTruth::Entry& e : file.entries) {
    if (e.key != "vertex") continue;
    ++k;
    const std::string where = path + ": vertex entry " + std::to_string(k);
    if (e.words.size() != 5) {
      throw InvalidInput(where + ": expected `vertex id w x y z`, found " + std::to_string(e.words.size()) +
                         " values");
    }
    const std::optional<ViewId> id = parse_id(e.words[0]);
    if (!id) throw InvalidInput(where + ": view id " + cli_quote(e.words[0]) + " is not a 64-bit integer");
    const Eigen::Quaterniond q(e.values[1], e.values[2], e.values[3], e.values[4]);
    truth.rotations.push_back(
        ViewRotation{*id, checked_unit_quaternion(q, tolerance, where + " (view " + e.words[0] + ")")});
  }
  if (truth.rotations.empty()) {
    throw InvalidInput(path + ": no `vertex id w x y z` lines (the FILE.truth of rotkit generate graph has them)");
  }
  return truth;
}

Truth read_truth(const std::string& path, const FileFormat& format, QuatOrder order, double tolerance) {
  Truth truth;
  if (format.traits.relative_rotations) {
    data::GraphReadOptions graph_read;
    graph_read.tolerance = tolerance;
    const data::PoseGraph file = data::read_pose_graph(readable_input(path), format, graph_read);
    if (!file.vertices.empty()) {
      truth.kind = "vertices";
      for (const data::RotationSample& v : file.vertices) truth.rotations.push_back(ViewRotation{v.id, v.rotation});
      return truth;
    }
    // No vertices (TORO's sphere2500 ground truth is its graph with noise-free
    // edges): chaining the edges along a spanning tree gives the rotations.
    // Any other method would give the same for consistent edges; the residual
    // of every edge says whether they are.
    const ViewGraph edges = data::read_view_graph(path, format, graph_read);
    const graph::GraphResult chained = graph::average_graph(edges, "spanning-tree");
    truth.kind = "chained edges";
    truth.rotations = chained.rotations;
    const double worst = chained.edge_residual_rad.empty()
                             ? 0.0
                             : *std::max_element(chained.edge_residual_rad.begin(), chained.edge_residual_rad.end());
    // 1e-5 rad: what 6 printed digits (TORO's roll pitch yaw) allow.
    if (worst > 1e-5) {
      truth.warnings.push_back("the truth " + path + " has no vertices and its edges are not noise-free (an edge " +
                               format_number(worst * kDegreesPerRadian) +
                               " deg off the chained rotations): the truth is their spanning tree");
    }
    if (chained.components.size() > 1) {
      truth.warnings.push_back("the truth " + path + " has no vertices and its edges form " +
                               std::to_string(chained.components.size()) +
                               " components: each is in its own gauge, and one alignment cannot fit them all");
    }
    return truth;
  }
  data::RotationReaderOptions o;
  o.values.tolerance = tolerance;
  if (format.traits.caller_columns) {
    o.representation = Representation{};
    o.values.order = order;
    o.times = true;  // the id column
  }
  truth.kind = "rows";
  for (const data::RotationSample& s : data::read_rotations(readable_input(path), format, o)) {
    const ViewId id = format.traits.ids ? s.id : id_from_time(s, path);
    truth.rotations.push_back(ViewRotation{id, s.rotation});
  }
  if (truth.rotations.empty()) throw InvalidInput(path + ": no rotations");
  return truth;
}

// ---- output ----

void write_rotations(std::ostream& out, const FileFormat& format, const graph::GraphResult& result, QuatOrder order) {
  data::RotationWriterOptions o;
  if (format.traits.caller_columns) {
    o.representation = Representation{};
    o.values.order = order;
    o.times = true;  // the id column
  }
  const std::unique_ptr<data::RotationWriter> writer = data::make_rotation_writer(out, format, o);
  for (const ViewRotation& v : result.rotations) {
    data::RotationSample s;
    s.rotation = v.rotation;
    if (format.traits.ids) {
      // rotkit::data marks "no id" by a negative one: a negative view id would be replaced by the row index.
      if (v.id < 0) {
        throw InvalidInput(std::string("-o: ") + format.name + " cannot hold the negative view id " +
                           std::to_string(v.id) + " (" + format.name +
                           " ids are >= 0 in rotkit's writers); write csv, whose id column takes any id");
      }
      s.id = v.id;
    } else {
      if (!(std::abs(static_cast<double>(v.id)) < kExactIntegerLimit)) {
        throw InvalidInput(std::string("-o: view id ") + std::to_string(v.id) + " does not fit " + format.name +
                           "'s time column exactly (|id| <= 2^53); write g2o, toro or colmap");
      }
      s.time = static_cast<double>(v.id);
      s.time_ns = v.id;  // euroc: exact nanoseconds (kNoTimeNs, INT64_MIN, is excluded above)
    }
    writer->write(s);
  }
}

// ---- JSON ----

std::string json_string_list(const std::vector<std::string>& items) {
  std::string s = "[";
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + json_escape(items[i]);
  return s + "]";
}

double degrees(double rad) { return rad * kDegreesPerRadian; }

// Median, RMS and largest residual angle of the edges, in degrees: O(M).
std::string residual_json(std::vector<double> r) {
  JsonObject j;
  if (r.empty()) return j.add_null("median").add_null("rms").add_null("max").str();
  double sum2 = 0;
  for (double x : r) sum2 += x * x;
  const std::size_t mid = r.size() / 2;
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(mid), r.end());
  double median = r[mid];
  if (r.size() % 2 == 0) median = 0.5 * (median + *std::max_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(mid)));
  const double max = *std::max_element(r.begin(), r.end());
  j.add("median", degrees(median)).add("rms", degrees(std::sqrt(sum2 / static_cast<double>(r.size())))).add("max", degrees(max));
  return j.str();
}

std::string components_json(const std::vector<graph::GraphComponent>& components) {
  std::string s = "[";
  for (std::size_t k = 0; k < components.size(); ++k) {
    const graph::GraphComponent& c = components[k];
    JsonObject j;
    j.add("anchor", static_cast<long long>(c.anchor))
        .add("views", c.views)
        .add("edges", c.edges)
        .add("cost", c.cost)
        .add("iterations", c.iterations)
        .add("converged", c.converged)
        .add("certified", c.certified)
        .add("lambda_min", c.lambda_min)
        .add("certificate_tolerance", c.certificate_tolerance)
        .add("suboptimality_bound", c.suboptimality_bound)
        .add("staircase_rank", c.staircase_rank);
    s += (k ? ", " : "") + j.str();
  }
  return s + "]";
}

std::string covariance_json(const graph::GraphResult& result) {
  std::string s = "[";
  for (std::size_t k = 0; k < result.covariance.size(); ++k) {
    const Eigen::Matrix3d& c = result.covariance[k];
    std::vector<double> row_major;
    for (int r = 0; r < 3; ++r) {
      for (int col = 0; col < 3; ++col) row_major.push_back(c(r, col));
    }
    JsonObject j;
    j.add("id", static_cast<long long>(result.rotations[k].id)).add("matrix", row_major);
    s += (k ? ", " : "") + j.str();
  }
  return s + "]";
}

void warn(const std::string& what) { std::cerr << "rotkit average-graph: warning: " << what << "\n"; }

// Graphs over this many edges report progress on standard error.
constexpr std::size_t kProgressEdges = 100000;

}  // namespace

int run_average_graph(int argc, char** argv) {
  const Args args(argc, argv, options());
  if (args.help()) {
    print_help(std::cout,
               "rotkit average-graph --method " + registry_names(graph::graph_methods(), "|") +
                   " [--loss NAME[:SCALE]] [--anchor ID] [--format FMT] [--truth FILE [--truth-format FMT]]"
                   " [--covariance] [-o FILE [--to-format FMT]] [FILE|-]",
               description(), options());
    return 0;
  }
  const graph::GraphMethod& method = parse_method(args.get("--method"));
  graph::GraphOptions options;
  if (args.has("--loss")) {
    if (!method.robust) {
      throw UsageError("--loss applies to the robust methods (" + robust_method_names() + ") only, not " +
                       method.name);
    }
    try {
      RobustLoss loss = parse_robust_loss(args.get("--loss"), kDefaultLossScaleDeg);
      loss.scale /= kDegreesPerRadian;  // degrees on the command line, radians in the library
      options.loss = loss;
    } catch (const InvalidInput& e) {
      throw UsageError(std::string("--loss: ") + e.what());
    }
  }
  if (args.has("--anchor")) {
    options.anchor = args.get_int_in("--anchor", std::numeric_limits<long long>::min(),
                                     std::numeric_limits<long long>::max());
  }
  options.covariance = args.has("--covariance");
  const double tolerance = input_tolerance(args);
  QuatOrder order = QuatOrder::wxyz;
  try {
    order = parse_quat_order(args.get("--order"));
  } catch (const InvalidInput& e) {
    throw UsageError(std::string("--order: ") + e.what());
  }

  const FileFormat& format = chosen_format("--format", args.get("--format"), FormatUse::read_rotations,
                                           is_graph_format, "not a graph format (no relative rotations)");
  const std::string truth_path = args.get("--truth");
  if (args.has("--truth") && truth_path.empty()) throw UsageError("--truth needs a file name");
  if (args.has("--truth-format") && !args.has("--truth")) throw UsageError("--truth-format applies to --truth");
  const std::string truth_format_name =
      args.has("--truth-format") ? args.get("--truth-format")
                                 : (ends_with(truth_path, ".truth") ? std::string(kGeneratedTruth) : format.name);
  const FileFormat* truth_format = nullptr;
  if (args.has("--truth") && truth_format_name != kGeneratedTruth) {
    try {
      truth_format = &chosen_format("--truth-format", truth_format_name, FormatUse::read_rotations, is_truth_format,
                                    "holds no view ids");
    } catch (const UsageError& e) {
      throw UsageError(std::string(e.what()) + "; or " + kGeneratedTruth + ", rotkit generate graph's FILE.truth");
    }
  }
  if (args.has("--truth") && truth_path == "-" && args.input() == "-") {
    throw UsageError("the graph and the truth cannot both be standard input");
  }

  const std::string output_path = args.get("-o");
  if (args.has("-o") && output_path.empty()) throw UsageError("-o needs a file name (or - for standard output)");
  // -o -: the rotations take standard output, the JSON summary moves to standard error.
  const bool rotations_to_stdout = args.has("-o") && output_path == "-";
  if (args.has("--to-format") && !args.has("-o")) throw UsageError("--to-format applies to -o");
  const FileFormat& output_format = chosen_format("--to-format", args.get("--to-format"), FormatUse::write_rotations,
                                                  carries_view_ids, "cannot say which view a row is");
  // Opened before the input is read: a missing folder fails at once, not after a long solve.
  std::optional<AtomicOutput> output;
  if (args.has("-o")) output.emplace(output_path);

  const auto read_start = std::chrono::steady_clock::now();
  data::GraphReadOptions graph_read;
  graph_read.tolerance = tolerance;
  const ViewGraph graph = data::read_view_graph(readable_input(args.input()), format, graph_read);
  const double read_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - read_start).count();
  const bool large = graph.edges.size() > kProgressEdges;
  if (large) {
    std::cerr << "rotkit average-graph: read " << graph.edges.size() << " edges, " << graph.views.size()
              << " declared views in " << read_seconds << " s\n";
    options.progress = [](const std::string& line) { std::cerr << "rotkit average-graph: " << line << "\n"; };
  }
  // The truth is read before the solve: a bad file fails before the work.
  std::optional<Truth> truth;
  if (args.has("--truth")) {
    truth = truth_format ? read_truth(truth_path, *truth_format, order, tolerance)
                         : read_generated_truth(truth_path, tolerance);
  }

  const graph::GraphResult result = graph::average_graph(graph, method.name, options);
  // Every failure before the output is committed leaves no file.
  std::optional<graph::GraphErrors> errors;
  if (truth) errors = graph::compare_to_truth(result, truth->rotations);
  if (output) {
    write_rotations(output->stream(), output_format, result, order);
    output->commit();
  }

  std::vector<std::string> warnings = result.warnings;
  if (!result.converged) {
    warnings.push_back(std::string(method.name) + " did not converge in " + std::to_string(result.iterations) +
                       " iterations");
  }
  if (method.certifies && !result.certified) {
    warnings.push_back("the answer is not certified globally optimal (lambda_min " + format_number(result.lambda_min) +
                       ", suboptimality bound " + format_number(result.suboptimality_bound) + ")");
  }
  if (truth) {
    for (const std::string& w : truth->warnings) warnings.push_back(w);
  }

  JsonObject json;
  json.add("method", method.name)
      .add("format", format.name)
      .add("views", result.rotations.size())
      .add("edges", graph.edges.size())
      .add("components", result.components.size())
      .add("cost", result.cost)
      .add("chordal_cost", result.chordal_cost)
      .add("certified", result.certified)
      .add("lambda_min", result.lambda_min)
      .add("certificate_tolerance", result.certificate_tolerance)
      .add("suboptimality_bound", result.suboptimality_bound)
      .add("iterations", result.iterations)
      .add("converged", result.converged)
      .add("seconds", result.seconds)
      .add("read_seconds", read_seconds)
      .add("outlier_edges", result.outlier_edges)
      .add_raw("edge_residual_deg", residual_json(result.edge_residual_rad));
  std::vector<long long> unsolved(result.unsolved_views.begin(), result.unsolved_views.end());
  json.add("unsolved_views", unsolved);
  json.add_raw("warnings", json_string_list(warnings));
  json.add_raw("per_component", components_json(result.components));
  if (errors) {
    JsonObject t;
    t.add("file", truth_path)
        .add("format", truth_format ? truth_format->name : kGeneratedTruth)
        .add("from", truth->kind)
        .add("views", errors->views)
        .add("missing_in_truth", errors->missing_in_truth)
        .add("unsolved", errors->unsolved)
        .add("mean_deg", degrees(errors->mean_rad))
        .add("median_deg", degrees(errors->median_rad))
        .add("rms_deg", degrees(errors->rms_rad))
        .add("max_deg", degrees(errors->max_rad));
    json.add_raw("truth", t.str());
  }
  if (options.covariance) {
    json.add("covariance_frame", "right tangent of each view's rotation (R = R_hat exp(e)), rad^2, anchor fixed");
    json.add_raw("covariance", covariance_json(result));
  }
  for (const std::string& w : warnings) warn(w);
  (rotations_to_stdout ? std::cerr : std::cout) << json.str() << "\n";
  return 0;
}

}  // namespace cli
}  // namespace rotkit
