// rotkit fit: the rotation (and translation, scale) mapping source rows onto
// target rows: target = R * source (+ t).
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"
#include "rotkit/data/number_table.h"
#include "rotkit/estimate/estimate.h"

namespace rotkit {
namespace cli {

namespace {
const std::vector<OptionSpec> kOptions = {
    {"--method", "NAME",
     "kabsch, horn, umeyama (point sets); q-method, quest, svd, flae (directions, Wahba); ceres "
     "(Kabsch then Ceres refinement, optional --loss); ransac (OpenGV RANSAC, needs --threshold)",
     "kabsch"},
    {"--no-translation", "", "point methods: fit target = R * source about the origin (no t)", ""},
    {"--loss", "LOSS", "ceres only: none, huber:SCALE, cauchy:SCALE, tukey:SCALE, soft_l1:SCALE, arctan:SCALE",
     "none"},
    {"--threshold", "T",
     "ransac: inlier distance |target - (R source + t)| in data units; ceres with a loss: the inlier "
     "residual (default 3 x loss scale)",
     ""},
    {"--weights", "", "rows carry a 7th column, the weight (finite, > 0)", ""},
    {"-o", "FILE", "write to FILE (atomically) instead of standard output", ""},
};
const char* kDescription =
    "Reads one correspondence per row, 'x y z x' y' z' [weight]' (commas or white space; '#'\n"
    "comment lines; a header line is allowed), meaning target = R * source (+ t), and writes\n"
    "one JSON object: method, quaternion [w, x, y, z] (canonical, w >= 0), matrix (row-major),\n"
    "translation and scale where estimated, rmse, inliers (0-based data-row indices; ransac and\n"
    "robust losses), covariance (3x3, rad^2, right tangent space: R_true = R exp(e)),\n"
    "singular_values of the cross-covariance, conditioning ((s2 + d s3) / (s1 + s2), 0 to 1), coplanar,\n"
    "reflection_fits_better, iterations, converged.\n"
    "Wahba methods (q-method, quest, svd, flae) treat the columns as directions (normalized)\n"
    "and fit no translation. Bad rows exit 2 with FILE:LINE: what; degenerate input (collinear\n"
    "points, parallel directions) exits 2 with the reason.";

enum class Kind { points, directions, ceres, ransac };

struct Method {
  std::string name;
  Kind kind;
};

Method parse_method(const std::string& s) {
  for (const char* p : {"kabsch", "horn", "umeyama"}) if (s == p) return {s, Kind::points};
  for (const char* d : {"q-method", "quest", "svd", "flae"}) if (s == d) return {s, Kind::directions};
  if (s == "ceres") return {s, Kind::ceres};
  if (s == "ransac") return {s, Kind::ransac};
  throw UsageError("--method must be kabsch, horn, umeyama, q-method, quest, svd, flae, ceres or ransac, not " +
                   cli_quote(s));
}

std::vector<double> vec(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

}  // namespace

int run_fit(int argc, char** argv) {
  const Args args(argc, argv, kOptions);
  if (args.help()) {
    print_help(std::cout, "rotkit fit [--method NAME] [options] [FILE|-]", kDescription, kOptions);
    return 0;
  }
  const Method method = parse_method(args.get("--method"));
  const bool weighted = args.has("--weights");
  const bool translation = !args.has("--no-translation") && method.kind != Kind::directions;
  rotkit::RobustLoss loss;
  if (args.has("--loss")) {
    if (method.kind != Kind::ceres) throw UsageError("--loss applies to --method ceres only");
    try {
      loss = rotkit::parse_robust_loss(args.get("--loss"));
    } catch (const InvalidInput& e) {
      throw UsageError(std::string("--loss: ") + e.what());
    }
  }
  double threshold = 0.0;
  if (args.has("--threshold")) {
    threshold = args.get_double_in("--threshold", 0.0, HUGE_VAL, /*lo_open=*/true, /*hi_open=*/true);
    if (method.kind != Kind::ransac && !(method.kind == Kind::ceres && loss.kind != rotkit::LossKind::none)) {
      throw UsageError("--threshold applies to ransac and to ceres with a --loss");
    }
  } else if (method.kind == Kind::ransac) {
    throw UsageError("--method ransac needs --threshold T (inlier distance in data units)");
  }

  // ---- read the correspondences ----
  AtomicOutput output(args.get("-o"));  // before the input: a missing folder fails at once
  auto reader = data::NumberTableReader::open(readable_input(args.input()));
  const std::size_t columns = weighted ? 7 : 6;
  std::vector<Eigen::Vector3d> source, target;
  estimate::FitWeights weights;
  data::NumberRow row;
  while (reader->next(row)) {
    if (row.values.size() != columns) {
      reader->fail(row.line, "expected " + std::to_string(columns) + " numbers (x y z x' y' z'" +
                                 (weighted ? " weight" : "") + "), found " + std::to_string(row.values.size()) +
                                 (!weighted && row.values.size() == 7 ? " (use --weights for a 7th column)" : ""));
    }
    const Eigen::Vector3d s(row.values[0], row.values[1], row.values[2]);
    const Eigen::Vector3d t(row.values[3], row.values[4], row.values[5]);
    if (method.kind == Kind::directions) {
      if (!(s.norm() > 0.0)) reader->fail(row.line, "source direction is the zero vector");
      if (!(t.norm() > 0.0)) reader->fail(row.line, "target direction is the zero vector");
    }
    if (weighted) {
      const double w = row.values[6];
      if (!(std::isfinite(w) && w > 0.0)) {
        reader->fail(row.line, "weight " + format_number(w) + " must be finite and > 0");
      }
      weights.values.push_back(w);
    }
    source.push_back(s);
    target.push_back(t);
  }
  if (source.empty()) throw InvalidInput(reader->source() + ": no correspondences");
  Eigen::Matrix3Xd src(3, source.size()), tgt(3, target.size());
  for (std::size_t i = 0; i < source.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = source[i];
    tgt.col(static_cast<Eigen::Index>(i)) = target[i];
  }

  // ---- fit ----
  estimate::FitResult r;
  try {
    estimate::FitOptions fo;
    fo.weights = weights;
    fo.estimate_translation = translation;
    switch (method.kind) {
      case Kind::points:
        r = method.name == "kabsch" ? estimate::kabsch(src, tgt, fo)
            : method.name == "horn" ? estimate::horn(src, tgt, fo)
                                    : estimate::umeyama(src, tgt, fo);
        break;
      case Kind::directions:
        if (method.name == "q-method") {
          r = estimate::davenport_q_method(src, tgt, fo);
        } else if (method.name == "quest") {
          estimate::QuestOptions qo;
          static_cast<estimate::FitOptions&>(qo) = fo;
          r = estimate::quest(src, tgt, qo);
        } else if (method.name == "svd") {
          r = estimate::wahba_svd(src, tgt, fo);
        } else {
          r = estimate::flae(src, tgt, fo);
        }
        break;
      case Kind::ceres: {
        estimate::RefineOptions ro;
        ro.weights = weights;
        ro.estimate_translation = translation;
        ro.loss = loss;
        ro.inlier_threshold = threshold;
        r = estimate::ceres_fit(src, tgt, ro);
        break;
      }
      case Kind::ransac: {
        if (weighted) throw UsageError("--method ransac does not take --weights");
        estimate::RansacOptions ro;
        ro.threshold = threshold;
        ro.estimate_translation = translation;
        r = estimate::ransac_point_cloud(src, tgt, ro);
        break;
      }
    }
  } catch (const DegenerateInput& e) {
    throw DegenerateInput(reader->source() + ": degenerate input: " + e.what());
  } catch (const UsageError&) {
    throw;
  } catch (const InvalidInput& e) {
    throw InvalidInput(reader->source() + ": " + e.what());
  }

  // ---- report ----
  JsonObject json;
  json.add("method", method.name);
  json.add("count", source.size());
  json.add("quaternion", std::vector<double>{r.quaternion.w(), r.quaternion.x(), r.quaternion.y(), r.quaternion.z()});
  json.add("matrix", Eigen::MatrixXd(r.rotation));
  if (r.has_translation) json.add("translation", vec(r.translation));
  if (r.has_scale) json.add("scale", r.scale);
  json.add("rmse", r.rmse);
  if (method.kind == Kind::ransac || loss.kind != rotkit::LossKind::none) {
    json.add("inliers", std::vector<long long>(r.inliers.begin(), r.inliers.end()));
    json.add("inlier_count", r.inliers.size());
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
