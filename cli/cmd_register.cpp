// rotkit register: the rigid transform (R, t) that maps a SOURCE scan onto a
// TARGET scan without known correspondences, target ~ R * source + t. The
// methods, their help and which of them take an initial guess come from
// estimate's registration registry (registration.h); the clouds from data's
// point-cloud readers (point_cloud.h); the losses from core (robust_loss.h).
// This file only wires them: options in, one RegistrationResult out.
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/registry.h"
#include "rotkit/core/robust_loss.h"
#include "rotkit/core/types.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/rigid_transform.h"
#include "rotkit/estimate/registration.h"

namespace rotkit {
namespace cli {

namespace {

using estimate::RegistrationMethodInfo;
using Matrix4d = Eigen::Matrix4d;

// "a, b, c or d" of the registry's methods with a trait.
template <typename Keep>
std::string method_names(Keep keep, const char* last_separator = " or ") {
  std::vector<std::string> names;
  for (const RegistrationMethodInfo& m : estimate::registration_methods()) {
    if (keep(m)) names.push_back(m.name);
  }
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) out += i + 1 == names.size() ? last_separator : ", ";
    out += names[i];
  }
  return out;
}

std::string all_methods(const char* last_separator = " or ") {
  return method_names([](const RegistrationMethodInfo&) { return true; }, last_separator);
}
std::string local_methods() {
  return method_names([](const RegistrationMethodInfo& m) { return m.needs_initial_guess; }, ", ");
}

// "plane (...), raw (...)": generalized ICP's covariance models from estimate's registry.
std::string gicp_covariance_help() {
  std::string out = "generalized ICP's per-point covariances: ";
  const auto& table = estimate::gicp_covariance_models();
  for (std::size_t i = 0; i < table.size(); ++i) out += std::string(i ? "; " : "") + table[i].name + ": " + table[i].summary;
  return out;
}

std::vector<OptionSpec> options() {
  const estimate::RegistrationOptions defaults;
  return {
      {"--method", "NAME", all_methods(", ") + " (below)", estimate::registration_methods().front().name},
      {"--init", "FILE",
       "initial guess of the local methods: a 4x4 transform (16 numbers, row-major, last row 0 0 0 1) or a 3x4 "
       "[R|t] (12 numbers); what -o writes reads back",
       ""},
      {"--init-rotvec", "X,Y,Z", "initial rotation as a rotation vector in degrees (instead of --init)", ""},
      {"--init-translation", "X,Y,Z", "initial translation in data units (instead of --init)", ""},
      {"--voxel", "SIZE[,SIZE...]",
       "coarse to fine: one ICP run per voxel size (descending, > 0, data units) on voxel-downsampled clouds", ""},
      {"--max-distance", "D",
       "pairs farther apart are no correspondences, data units, > 0 (default: 3 x the voxel size, or 5% of the "
       "target's bounding-box diagonal)",
       ""},
      {"--loss", "LOSS",
       std::string("IRLS reweighting of the correspondences: ") + robust_loss_syntax() +
           "; SCALE in data units (a residual distance), required for a robust loss",
       "none"},
      {"--overlap", "F", "trimmed ICP: the fraction in (0, 1] of the correspondences kept, the closest",
       format_number(defaults.overlap)},
      {"--gicp-covariance", "NAME", gicp_covariance_help(), to_string(defaults.gicp_covariance)},
      {"--max-iterations", "N", "ICP iterations per voxel level, >= 1", std::to_string(defaults.max_iterations)},
      {"--no-translation", "", "local methods: rotation only about the origin (t stays at the initial translation)",
       ""},
      {"--threads", "N", "worker threads, 0 = every hardware thread (the result does not depend on it)",
       std::to_string(defaults.threads)},
      {"--source-format", "FMT", format_names(data::FormatUse::read_point_clouds) + " (default: from the extension)",
       ""},
      {"--target-format", "FMT", format_names(data::FormatUse::read_point_clouds) + " (default: from the extension)",
       ""},
      {"--json", "", "one JSON object instead of the report", ""},
      {"-o", "FILE",
       "write the 4x4 transform (with --json: the JSON object) to FILE, atomically; the report stays on standard "
       "output",
       ""},
  };
}

std::string description() {
  std::string text =
      "Registers the SOURCE point cloud onto the TARGET point cloud: the rigid transform with\n"
      "target ~ R * source + t, found without known correspondences (nearest neighbours within\n"
      "--max-distance, re-found every iteration). The local methods need an initial guess near\n"
      "the answer (identity unless --init or --init-rotvec/--init-translation); global needs none.\n"
      "\n"
      "The report: rotation (angle and axis, quaternion w x y z, rotation vector in degrees,\n"
      "matrix), translation, the 4x4 transform, fitness (share of source points with a\n"
      "correspondence), inlier RMSE, correspondences, iterations, converged, the max distance\n"
      "used, the 6x6 covariance over the right perturbation xi = (e, d), R_true = R exp(e),\n"
      "t_true = t + R d (rad^2, rad*unit, unit^2) with its 1-sigma values, the degeneracy report\n"
      "(directions the geometry does not constrain, in words), for global the coarse stage, and\n"
      "warnings. --json gives the same as one JSON object (matrix, quaternion, rotation_vector_deg,\n"
      "angle_deg, translation, transformation, fitness, inlier_rmse, correspondences, iterations,\n"
      "converged, max_distance, covariance, sigma_rotation_deg, sigma_translation, degeneracy,\n"
      "coarse, warnings, ...).\n"
      "\n"
      "Files are read by format: " +
      format_list(data::FormatUse::read_point_clouds, [](const data::FormatTraits&) { return true; }, " and ") +
      " (from the extension, else xyz; --source-format,\n"
      "--target-format). Bad files exit 2 with FILE:LINE: what; so do bad option values, an\n"
      "empty cloud and registrations that find too few correspondences.\n"
      "\n"
      "Methods:\n";
  for (const RegistrationMethodInfo& m : estimate::registration_methods()) {
    const std::string name = m.name;
    text += "  " + name + std::string(name.size() < 16 ? 16 - name.size() : 1, ' ') + m.summary + "\n";
  }
  text.pop_back();
  return text;
}

const RegistrationMethodInfo& parse_method(const std::string& s) {
  if (const RegistrationMethodInfo* m = find_in_registry(estimate::registration_methods(), s)) return *m;
  throw UsageError("--method must be " + all_methods() + ", not " + cli_quote(s));
}

// "X,Y,Z[,...]": finite numbers separated by commas; `count` of them (0: any number >= 1).
std::vector<double> number_list(const Args& args, const std::string& option, std::size_t count) {
  const std::string text = args.get(option);
  std::vector<double> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v)) {
      throw UsageError(option + ": " + cli_quote(item) + " is not a finite number (in " + cli_quote(text) + ")");
    }
    out.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (count != 0 && out.size() != count) {
    throw UsageError(option + " needs " + std::to_string(count) + " numbers separated by commas, got " +
                     std::to_string(out.size()) + " in " + cli_quote(text));
  }
  return out;
}

struct Cloud {
  std::string path;
  const data::FileFormat* format = nullptr;
  PointCloud cloud;
  data::PointCloudReadReport read;
};

// Points and, where the file has them, normals (the target's are used by
// point-to-plane instead of estimated ones).
Cloud read_cloud(const Args& args, const std::string& path, const char* format_switch) {
  Cloud c;
  c.path = path;
  c.format = args.has(format_switch) ? &format_option(args, format_switch, data::FormatUse::read_point_clouds)
                                     : &data::point_cloud_format_of(path);
  c.cloud = data::read_point_cloud_with_normals(readable_input(path), *c.format, &c.read);
  if (c.cloud.points.cols() == 0) {
    throw InvalidInput(cli_printable(path) + ": no points (an empty " + c.format->name + " cloud" +
                       (c.read.invalid_points > 0 ? ", " + std::to_string(c.read.invalid_points) + " invalid (NaN)"
                                                  : std::string()) +
                       ")");
  }
  // Every method needs 3 points at least (3 correspondences fix a rigid
  // transform); said here with the file, not later as "2 correspondences".
  if (c.cloud.points.cols() < 3) {
    throw InvalidInput(cli_printable(path) + ": " + std::to_string(c.cloud.points.cols()) + " point" +
                       (c.cloud.points.cols() == 1 ? "" : "s") + " read" +
                       (c.read.invalid_points > 0 ? " (" + std::to_string(c.read.invalid_points) + " invalid (NaN) skipped)"
                                                  : std::string()) +
                       ": registration needs at least 3");
  }
  return c;
}

// What the readers passed over, as warnings of the run (before the library's).
std::vector<std::string> read_warnings(const Cloud& c) {
  std::vector<std::string> out;
  if (c.read.invalid_points > 0) {
    out.push_back(cli_printable(c.path) + ": " + std::to_string(c.read.invalid_points) +
                  " invalid (NaN) points skipped");
  }
  if (!c.read.note.empty()) out.push_back(cli_printable(c.path) + ": " + c.read.note);
  return out;
}

std::vector<double> vec(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

Matrix4d transform_of(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  return data::to_matrix(data::RigidTransform{r, t});
}

// 1-sigma of the covariance's diagonal: the rotation part (e) in degrees, the
// translation part (d) in data units; both in the covariance's right tangent
// (axes of the source frame).
Eigen::Vector3d sigma_rotation_deg(const estimate::Matrix6d& c) {
  return c.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt() * kDegreesPerRadian;
}
Eigen::Vector3d sigma_translation(const estimate::Matrix6d& c) {
  return c.diagonal().tail<3>().cwiseMax(0.0).cwiseSqrt();
}

std::string json_strings(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t k = 0; k < items.size(); ++k) out += (k ? ", " : "") + json_escape(items[k]);
  return out + "]";
}

std::vector<double> quaternion_wxyz(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q = quat_from_matrix(r);
  return {q.w(), q.x(), q.y(), q.z()};
}

// ---- report ----

std::string numbers_text(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_number(v[i]);
  return out + "]";
}

std::string vector_text(const Eigen::Vector3d& v) { return numbers_text(vec(v)); }

std::string rotation_text(const Eigen::Matrix3d& r) {
  const Eigen::Vector3d w = rotvec_from_matrix(r);
  const double angle = w.norm();
  std::string out = format_number(angle * kDegreesPerRadian) + " deg";
  if (angle > 0.0) out += " about " + vector_text(w / angle);
  return out;
}

struct Report {
  const RegistrationMethodInfo* method = nullptr;
  const Cloud* source = nullptr;
  const Cloud* target = nullptr;
  const estimate::RegistrationOptions* options = nullptr;
  const estimate::RegistrationResult* result = nullptr;
};

std::string json_report(const Report& rep) {
  const estimate::RegistrationResult& r = *rep.result;
  const estimate::RegistrationOptions& o = *rep.options;
  JsonObject j;
  j.add("method", rep.method->name);
  j.add("source", rep.source->path);
  j.add("source_format", rep.source->format->name);
  j.add("source_points", static_cast<std::size_t>(rep.source->cloud.size()));
  j.add("source_normals", rep.source->cloud.has_normals());
  j.add("target", rep.target->path);
  j.add("target_format", rep.target->format->name);
  j.add("target_points", static_cast<std::size_t>(rep.target->cloud.size()));
  j.add("target_normals", rep.target->cloud.has_normals());
  j.add("quaternion", std::vector<double>{r.quaternion.w(), r.quaternion.x(), r.quaternion.y(), r.quaternion.z()});
  j.add("matrix", Eigen::MatrixXd(r.rotation));
  const Eigen::Vector3d w = rotvec_from_matrix(r.rotation);
  j.add("rotation_vector_deg", vec(w * kDegreesPerRadian));
  j.add("angle_deg", w.norm() * kDegreesPerRadian);
  j.add("translation", vec(r.translation));
  j.add("transformation", Eigen::MatrixXd(transform_of(r.rotation, r.translation)));
  j.add("fitness", r.fitness);
  j.add("inlier_rmse", r.inlier_rmse);
  j.add("correspondences", r.correspondences);
  j.add("iterations", r.iterations);
  j.add("converged", r.converged);
  j.add("max_distance", r.max_correspondence_distance);
  if (r.has_covariance) {
    j.add("covariance", Eigen::MatrixXd(r.covariance));
    j.add("sigma_rotation_deg", vec(sigma_rotation_deg(r.covariance)));
    j.add("sigma_translation", vec(sigma_translation(r.covariance)));
  } else {
    j.add_null("covariance");
    j.add_null("sigma_rotation_deg");
    j.add_null("sigma_translation");
  }
  const estimate::DegeneracyReport& d = r.degeneracy;
  JsonObject dj;
  dj.add("degenerate", d.degenerate);
  dj.add_raw("free_directions", json_strings(d.free_directions));
  dj.add("eigenvalues", std::vector<double>(d.eigenvalues.data(), d.eigenvalues.data() + 6));
  dj.add("eigenvectors", Eigen::MatrixXd(d.eigenvectors));
  dj.add("relative_threshold", d.relative_threshold);
  j.add_raw("degeneracy", dj.str());
  if (r.has_coarse) {
    JsonObject cj;
    cj.add("quaternion", quaternion_wxyz(r.coarse_rotation));
    cj.add("matrix", Eigen::MatrixXd(r.coarse_rotation));
    cj.add("angle_deg", rotvec_from_matrix(r.coarse_rotation).norm() * kDegreesPerRadian);
    cj.add("translation", vec(r.coarse_translation));
    cj.add("feature_matches", r.feature_matches);
    cj.add("inliers", r.coarse_inliers);
    cj.add("voxel_size", r.coarse_voxel_size);
    j.add_raw("coarse", cj.str());
  } else {
    j.add_null("coarse");
  }
  JsonObject oj;
  oj.add("initial_transformation", Eigen::MatrixXd(transform_of(o.initial_rotation, o.initial_translation)));
  oj.add("voxel_sizes", o.voxel_sizes);
  oj.add("max_distance", o.max_correspondence_distance);  // 0: automatic
  oj.add("loss", to_string(o.loss));
  oj.add("overlap", o.overlap);
  oj.add("max_iterations", o.max_iterations);
  if (o.method == estimate::RegistrationMethod::generalized) oj.add("gicp_covariance", to_string(o.gicp_covariance));
  oj.add("translation", o.estimate_translation);
  j.add_raw("options", oj.str());
  j.add("refinement", r.refinement);
  j.add_raw("warnings", json_strings(r.warnings));
  return j.str() + "\n";
}

std::string text_report(const Report& rep) {
  const estimate::RegistrationResult& r = *rep.result;
  std::string o;
  const auto line = [&o](const char* label, const std::string& value) {
    std::string l = std::string("  ") + label;
    l.resize(std::max<std::size_t>(l.size() + 1, 16), ' ');
    o += l + value + "\n";
  };
  o += std::string("rotkit register: ") + rep.method->name + ", " + rep.source->path + " (" +
       std::to_string(rep.source->cloud.size()) + " points" + (rep.source->cloud.has_normals() ? " with normals" : "") +
       ", " + rep.source->format->name + ") onto " + rep.target->path + " (" +
       std::to_string(rep.target->cloud.size()) + " points" + (rep.target->cloud.has_normals() ? " with normals" : "") +
       ", " + rep.target->format->name +
       "): target = R * source + t\n";
  line("rotation", rotation_text(r.rotation));
  line("quaternion", numbers_text({r.quaternion.w(), r.quaternion.x(), r.quaternion.y(), r.quaternion.z()}) +
                         " (w, x, y, z)");
  line("rotvec (deg)", vector_text(rotvec_from_matrix(r.rotation) * kDegreesPerRadian));
  line("translation", vector_text(r.translation));
  const Matrix4d t = transform_of(r.rotation, r.translation);
  for (int row = 0; row < 4; ++row) {
    std::vector<double> v{t(row, 0), t(row, 1), t(row, 2), t(row, 3)};
    line(row == 0 ? "transform" : "", numbers_text(v));
  }
  line("fitness", format_number(r.fitness) + " (share of the source points with a target point within " +
                      format_number(r.max_correspondence_distance) + ")");
  line("inlier rmse", format_number(r.inlier_rmse) + " over " + std::to_string(r.correspondences) +
                          " correspondences");
  line("iterations", std::to_string(r.iterations) + (r.converged ? ", converged" : ", NOT converged"));
  if (r.has_covariance) {
    line("1-sigma", "rotation " + vector_text(sigma_rotation_deg(r.covariance)) + " deg, translation " +
                        vector_text(sigma_translation(r.covariance)) + " (source-frame axes)");
    for (int row = 0; row < 6; ++row) {
      std::vector<double> v(6);
      for (int c = 0; c < 6; ++c) v[static_cast<std::size_t>(c)] = r.covariance(row, c);
      line(row == 0 ? "covariance" : "", numbers_text(v) + (row == 0 ? " (e, d): R exp(e), t + R d" : ""));
    }
  } else {
    line("covariance", "not available (singular Hessian)");
  }
  if (r.degeneracy.free_directions.empty()) {
    line("degeneracy", r.degeneracy.degenerate ? "degenerate" : "none: the geometry constrains all six directions");
  } else {
    for (std::size_t k = 0; k < r.degeneracy.free_directions.size(); ++k) {
      line(k == 0 ? "degeneracy" : "", "free: " + r.degeneracy.free_directions[k]);
    }
  }
  if (r.has_coarse) {
    line("coarse", rotation_text(r.coarse_rotation) + ", translation " + vector_text(r.coarse_translation) + "; " +
                       std::to_string(r.coarse_inliers) + " of " + std::to_string(r.feature_matches) +
                       " feature matches consistent (features at voxel " + format_number(r.coarse_voxel_size) + ")");
  }
  if (!r.refinement.empty()) o += "  refinement: " + r.refinement + "\n";
  for (const std::string& w : r.warnings) o += "  warning: " + w + "\n";
  return o;
}

void write_transform_file(std::ostream& out, const estimate::RegistrationResult& r) {
  data::write_rigid_transform(out, data::RigidTransform{r.rotation, r.translation},
                              std::string("rotkit register ") + r.method +
                                  ": target = T * source, 4x4 row-major (reads back with --init)");
}

}  // namespace

int run_register(int argc, char** argv) {
  const std::vector<OptionSpec> specs = options();
  const Args args(argc, argv, specs, /*max_positionals=*/2);
  if (args.help()) {
    print_help(std::cout, "rotkit register [--method NAME] [options] SOURCE TARGET", description(), specs);
    return 0;
  }
  if (args.positionals().size() != 2) {
    throw UsageError("needs two point clouds, SOURCE and TARGET (got " + std::to_string(args.positionals().size()) +
                     ")");
  }
  const std::string source_path = args.positionals()[0];
  const std::string target_path = args.positionals()[1];
  const RegistrationMethodInfo& method = parse_method(args.get("--method"));

  estimate::RegistrationOptions o;
  o.method = method.method;

  // ---- initial guess ----
  const bool init_file = args.has("--init");
  const bool init_parts = args.has("--init-rotvec") || args.has("--init-translation");
  if (init_file && init_parts) {
    throw UsageError("--init FILE and --init-rotvec/--init-translation are two ways of giving one guess: use one");
  }
  if ((init_file || init_parts) && !method.needs_initial_guess) {
    throw UsageError(std::string("--method ") + method.name +
                     " takes no initial guess (--init, --init-rotvec, --init-translation apply to " + local_methods() +
                     ")");
  }
  if (args.has("--no-translation") && !method.needs_initial_guess) {
    throw UsageError(std::string("--no-translation applies to ") + local_methods() + ", not to --method " +
                     method.name);
  }
  if (args.has("--init-rotvec")) {
    const std::vector<double> w = number_list(args, "--init-rotvec", 3);
    o.initial_rotation = matrix_from_rotvec(Eigen::Vector3d(Eigen::Vector3d(w[0], w[1], w[2]) / kDegreesPerRadian));
  }
  if (args.has("--init-translation")) {
    const std::vector<double> t = number_list(args, "--init-translation", 3);
    o.initial_translation = Eigen::Vector3d(t[0], t[1], t[2]);
  }
  const std::string init_path = init_file ? args.get("--init") : "";
  int standard_inputs = (source_path == "-") + (target_path == "-") + (init_path == "-");
  if (standard_inputs > 1) throw UsageError("only one of SOURCE, TARGET and --init can be standard input ('-')");

  // ---- the other options ----
  if (args.has("--voxel")) {
    o.voxel_sizes = number_list(args, "--voxel", 0);
    for (std::size_t k = 0; k < o.voxel_sizes.size(); ++k) {
      if (!(o.voxel_sizes[k] > 0.0)) {
        throw UsageError("--voxel sizes must be > 0, got " + format_number(o.voxel_sizes[k]));
      }
      if (k > 0 && !(o.voxel_sizes[k] < o.voxel_sizes[k - 1])) {
        throw UsageError("--voxel sizes go from coarse to fine (strictly descending), got " +
                         cli_quote(args.get("--voxel")));
      }
    }
  }
  if (args.has("--max-distance")) {
    o.max_correspondence_distance = args.get_double_in("--max-distance", 0.0, HUGE_VAL, true, true);
  }
  try {
    o.loss = parse_robust_loss(args.get("--loss"));
  } catch (const InvalidInput& e) {
    throw UsageError(std::string("--loss: ") + e.what());
  }
  o.overlap = args.get_double_in("--overlap", 0.0, 1.0, /*lo_open=*/true);
  o.max_iterations = static_cast<int>(args.get_int_in("--max-iterations", 1, 1000000));
  if (args.has("--gicp-covariance")) {
    const std::string model = args.get("--gicp-covariance");
    const estimate::GicpCovarianceInfo* info = find_in_registry(estimate::gicp_covariance_models(), model);
    if (info == nullptr) {
      throw UsageError("--gicp-covariance must be " + registry_names(estimate::gicp_covariance_models(), " or ") +
                       ", not " + cli_quote(model));
    }
    if (method.method != estimate::RegistrationMethod::generalized) {
      throw UsageError("--gicp-covariance applies to --method generalized, not to --method " +
                       std::string(method.name));
    }
    o.gicp_covariance = info->model;
  }
  o.estimate_translation = !args.has("--no-translation");
  o.threads = static_cast<int>(args.get_int_in("--threads", 0, 4096));
  const bool json = args.has("--json");
  const std::string output_path = args.get("-o");
  const bool output_to_stdout = args.has("-o") && (output_path.empty() || output_path == "-");
  if (args.has("--source-format")) format_option(args, "--source-format", data::FormatUse::read_point_clouds);
  if (args.has("--target-format")) format_option(args, "--target-format", data::FormatUse::read_point_clouds);

  // ---- read ----
  // The output first: a missing folder fails before the clouds are read.
  std::unique_ptr<AtomicOutput> output;
  if (args.has("-o")) output = std::make_unique<AtomicOutput>(output_path);
  const Cloud source = read_cloud(args, source_path, "--source-format");
  const Cloud target = read_cloud(args, target_path, "--target-format");
  if (init_file) {
    const data::RigidTransform guess = data::read_rigid_transform(readable_input(init_path));
    o.initial_rotation = guess.rotation;
    o.initial_translation = guess.translation;
  }

  // ---- register ----
  // The library's errors name no file: a failed registration (too few
  // correspondences, no consistent feature matches) says which clouds.
  estimate::RegistrationResult r;
  try {
    r = estimate::register_point_clouds(source.cloud, target.cloud, o);
  } catch (const DegenerateInput& e) {
    std::string what = e.what();
    if (what.rfind("register: ", 0) == 0) what.erase(0, 10);
    throw DegenerateInput("register " + cli_printable(source_path) + " (" + std::to_string(source.cloud.size()) +
                          " points) onto " + cli_printable(target_path) + " (" + std::to_string(target.cloud.size()) +
                          " points): " + what);
  }
  std::vector<std::string> warnings = read_warnings(source);
  for (const std::string& w : read_warnings(target)) warnings.push_back(w);
  r.warnings.insert(r.warnings.begin(), warnings.begin(), warnings.end());

  // ---- report ----
  const Report report{&method, &source, &target, &o, &r};
  const std::string text = json ? json_report(report) : text_report(report);
  if (output) {
    // -o FILE takes the transform (or the JSON); the human report stays on
    // standard output unless -o is standard output itself.
    if (json) {
      output->stream() << text;
    } else {
      write_transform_file(output->stream(), r);
    }
    if (!json && !output_to_stdout) std::cout << text;
    output->commit();
  } else {
    std::cout << text;
  }
  return 0;
}

}  // namespace cli
}  // namespace rotkit
