// rotkit fit: the rotation (and translation, scale) mapping source rows onto
// target rows: target = R * source (+ t). The methods, their help and what
// each accepts come from estimate's solver registry (solvers.h); the rows
// from data's correspondence reader (correspondences.h).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"
#include "rotkit/core/registry.h"
#include "rotkit/core/robust_loss.h"
#include "rotkit/data/correspondences.h"
#include "rotkit/estimate/estimate.h"

namespace rotkit {
namespace cli {

namespace {

using estimate::FitSolver;
using estimate::SolverKind;

// "a, b or c" of the solvers with a trait.
template <typename Keep>
std::string solver_names(Keep keep, const char* last_separator = " or ") {
  std::vector<std::string> names;
  for (const FitSolver& s : estimate::fit_solvers()) {
    if (keep(s)) names.push_back(s.name);
  }
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) out += i + 1 == names.size() ? last_separator : ", ";
    out += names[i];
  }
  return out;
}

const char* kind_help(SolverKind kind) {
  switch (kind) {
    case SolverKind::points: return "point sets";
    case SolverKind::directions: return "directions, Wahba";
    case SolverKind::bearings: return "bearing vectors, OpenGV";
  }
  return "";
}

// "kabsch, horn, ... (point sets); q-method, ... (directions, Wahba); ..."
std::string method_help() {
  std::string out;
  for (SolverKind kind : {SolverKind::points, SolverKind::directions, SolverKind::bearings}) {
    const std::string names = solver_names([kind](const FitSolver& s) { return s.kind == kind; }, ", ");
    if (names.empty()) continue;
    if (!out.empty()) out += "; ";
    out += names + " (" + kind_help(kind) + ")";
  }
  out += ". Optional --loss: " + solver_names([](const FitSolver& s) { return s.accepts_loss; }, " and ") +
         "; --threshold required: " + solver_names([](const FitSolver& s) { return s.needs_threshold; }, " and ");
  return out;
}

// "huber, soft_l1, ..." : every robust loss of core.
std::string loss_names() {
  std::string out;
  for (LossKind kind : kAllLossKinds) {
    if (kind == LossKind::none) continue;
    if (!out.empty()) out += ", ";
    out += to_string(kind);
  }
  return out;
}

std::vector<OptionSpec> options() {
  return {
      {"--method", "NAME", method_help(), "kabsch"},
      {"--no-translation", "", "point methods: fit target = R * source about the origin (no t)", ""},
      {"--loss", "LOSS",
       solver_names([](const FitSolver& s) { return s.accepts_loss; }) + " only: none or NAME:SCALE, NAME one of " +
           loss_names() + "; SCALE in the units of the residual norm (arctan:c is Ceres' ArctanLoss(c^2))",
       "none"},
      {"--threshold", "T",
       "ransac: inlier distance |target - (R source + t)| in data units (ransac-rotation-only: the angle, "
       "radians); ceres with a loss: the inlier residual (default 3 x loss scale)",
       ""},
      {"--weights", "", "rows carry a 7th column, the weight (finite, > 0)", ""},
      {"-o", "FILE", "write to FILE (atomically) instead of standard output", ""},
  };
}

std::string description() {
  std::string text =
      "Reads one correspondence per row, 'x y z x' y' z' [weight]' (commas or white space; '#'\n"
      "comment lines; a header line is allowed), meaning target = R * source (+ t), and writes\n"
      "one JSON object: method, quaternion [w, x, y, z] (canonical, w >= 0), matrix (row-major),\n"
      "translation and scale where estimated, rmse, inlier_count and outlier_count (ransac and robust\n"
      "losses; with the lists inliers and outliers, 0-based data-row indices, when some are rejected),\n"
      "covariance (3x3, rad^2, right tangent space: R_true = R exp(e)),\n"
      "singular_values of the cross-covariance, conditioning ((s2 + d s3) / (s1 + s2), 0 to 1), coplanar,\n"
      "reflection_fits_better, iterations, converged.\n"
      "Wahba methods (" +
      solver_names([](const FitSolver& s) { return s.kind == SolverKind::directions; }, ", ") +
      ") treat the columns as directions (normalized)\n"
      "and fit no translation. Bad rows exit 2 with FILE:LINE: what; degenerate input (collinear\n"
      "points, parallel directions) exits 2 with the reason.\n\nMethods:\n";
  for (const FitSolver& s : estimate::fit_solvers()) {
    const std::string name = s.name;
    text += "  " + name + std::string(name.size() < 21 ? 21 - name.size() : 1, ' ') + s.summary + "\n";
  }
  return text;
}

const FitSolver& parse_method(const std::string& s) {
  if (const FitSolver* solver = find_in_registry(estimate::fit_solvers(), s)) return *solver;
  throw UsageError("--method must be " + solver_names([](const FitSolver&) { return true; }) + ", not " +
                   cli_quote(s));
}

std::vector<double> vec(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

}  // namespace

int run_fit(int argc, char** argv) {
  const std::vector<OptionSpec> specs = options();
  const Args args(argc, argv, specs);
  if (args.help()) {
    print_help(std::cout, "rotkit fit [--method NAME] [options] [FILE|-]", description(), specs);
    return 0;
  }
  const FitSolver& method = parse_method(args.get("--method"));
  const bool weighted = args.has("--weights");
  const bool points = method.kind == SolverKind::points;
  const bool translation = !args.has("--no-translation") && points;
  RobustLoss loss;
  if (args.has("--loss")) {
    if (!method.accepts_loss) {
      throw UsageError("--loss applies to --method " + solver_names([](const FitSolver& s) { return s.accepts_loss; }) +
                       " only");
    }
    try {
      loss = parse_robust_loss(args.get("--loss"));
    } catch (const InvalidInput& e) {
      throw UsageError(std::string("--loss: ") + e.what());
    }
  }
  double threshold = 0.0;
  if (args.has("--threshold")) {
    threshold = args.get_double_in("--threshold", 0.0, HUGE_VAL, /*lo_open=*/true, /*hi_open=*/true);
    if (!method.needs_threshold && !(method.accepts_loss && loss.robust())) {
      throw UsageError("--threshold applies to " +
                       solver_names([](const FitSolver& s) { return s.needs_threshold; }, " and ") + " and to " +
                       solver_names([](const FitSolver& s) { return s.accepts_loss; }) + " with a --loss");
    }
  } else if (method.needs_threshold) {
    throw UsageError(std::string("--method ") + method.name + " needs --threshold T (" +
                     (points ? "inlier distance in data units" : "inlier angle in radians") + ")");
  }
  if (weighted && !method.weighted) {
    throw UsageError(std::string("--method ") + method.name + " does not take --weights");
  }

  // ---- read the correspondences ----
  AtomicOutput output(args.get("-o"));  // before the input: a missing folder fails at once
  data::CorrespondenceOptions read_options;
  read_options.weighted = weighted;
  read_options.directions = !points;
  read_options.weights_switch = "--weights";
  const data::Correspondences rows = data::read_correspondences(readable_input(args.input()), read_options);

  // ---- fit ----
  estimate::FitResult r;
  try {
    estimate::SolverOptions so;
    so.weights.values = rows.weights;
    so.estimate_translation = translation;
    so.loss = loss;
    so.threshold = threshold;
    r = method.fit(rows.source, rows.target, so);
  } catch (const DegenerateInput& e) {
    throw DegenerateInput(rows.source_name + ": degenerate input: " + e.what());
  } catch (const InvalidInput& e) {
    throw InvalidInput(rows.source_name + ": " + e.what());
  }

  // ---- report ----
  JsonObject json;
  json.add("method", method.name);
  json.add("count", static_cast<std::size_t>(rows.source.cols()));
  json.add("quaternion", std::vector<double>{r.quaternion.w(), r.quaternion.x(), r.quaternion.y(), r.quaternion.z()});
  json.add("matrix", Eigen::MatrixXd(r.rotation));
  if (r.has_translation) json.add("translation", vec(r.translation));
  if (r.has_scale) json.add("scale", r.scale);
  json.add("rmse", r.rmse);
  if (method.needs_threshold || loss.robust()) {
    // The list only when it says something: which rows were rejected is
    // what matters, and 200 indices 0..199 say "none". outliers is its
    // complement, short when few are rejected.
    json.add("inlier_count", r.inliers.size());
    json.add("outlier_count", static_cast<std::size_t>(rows.source.cols()) - r.inliers.size());
    if (r.inliers.size() < static_cast<std::size_t>(rows.source.cols())) {
      json.add("inliers", std::vector<long long>(r.inliers.begin(), r.inliers.end()));
      std::vector<long long> outliers;
      std::size_t next = 0;
      std::vector<std::size_t> sorted(r.inliers.begin(), r.inliers.end());
      std::sort(sorted.begin(), sorted.end());
      for (long long i = 0; i < static_cast<long long>(rows.source.cols()); ++i) {
        if (next < sorted.size() && sorted[next] == static_cast<std::size_t>(i)) {
          ++next;
        } else {
          outliers.push_back(i);
        }
      }
      json.add("outliers", outliers);
    }
  }
  if (r.has_covariance) {
    json.add("covariance", Eigen::MatrixXd(r.covariance));
  } else {
    json.add_null("covariance");
  }
  json.add("singular_values", vec(r.singular_values));
  json.add("conditioning", r.conditioning);
  json.add("coplanar", r.coplanar);
  json.add("reflection_fits_better", r.reflection_fits_better);
  json.add("iterations", r.iterations);
  json.add("converged", r.converged);
  output.stream() << json.str() << "\n";
  output.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
