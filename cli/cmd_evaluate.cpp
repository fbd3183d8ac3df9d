// rotkit evaluate: an estimated trajectory against a reference (APE, RPE,
// KITTI drift), the evo workflow. The files are read by rotkit::data, the
// evaluation is rotkit::estimate::evaluate_trajectory; this file wires them,
// prints the table or the JSON, writes the per-pose CSV and runs the plot.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/core/error.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/core/types.h"
#include "rotkit/estimate/trajectory_evaluation.h"

namespace rotkit {
namespace cli {

namespace {

// A trajectory: absolute orientations, not relative rotations only (egs) nor a sensor recording (broad).
bool is_trajectory_format(const data::FormatTraits& t) { return t.orientations && !t.imu; }

const std::vector<OptionSpec> kOptions = {
    {"--format", "FMT",
     "reference format: " + format_list(data::FormatUse::read_rotations, is_trajectory_format, " or ") +
         " (csv: time column + quaternion)",
     "tum"},
    {"--estimate-format", "FMT", "estimate format (default: the reference's --format)", ""},
    {"--times-file", "FILE",
     "times (s), one number per line, for every file whose format has none (KITTI poses: its times.txt); the "
     "name convert uses",
     ""},
    {"--times", "FILE", "the old spelling of --times-file", ""},
    {"--max-diff", "S", "largest |t_ref - (t_est + offset)| of a matched pair, seconds", "0.01"},
    {"--offset", "S", "added to every estimate time before matching, seconds", "0"},
    {"--align", "KIND",
     "none, origin (first poses coincide), se3 (Kabsch on positions), sim3 (Umeyama, with scale), rotation "
     "(chordal mean of R_ref R_est^T; rotation-only data)",
     "none"},
    {"--align-first", "N", "fit the alignment on the first N matched poses only (0: all)", "0"},
    {"--remove-offset", "", "remove the constant body-to-sensor rotation (chordal mean of (R_a R_est)^T R_ref)", ""},
    {"--metric", "M", "ape, rpe or kitti (translation / rotation drift per 100..800 m, the KITTI devkit)", "ape"},
    {"--delta", "N", "RPE: the distance of a pair, in --delta-unit", "1"},
    {"--delta-unit", "U", "RPE: frames, m (metres travelled along the reference) or s (seconds)", "frames"},
    {"--pairs", "P", "RPE: all (every pose starts a pair) or disjoint (each pair starts where the last ended)",
     "all"},
    {"--order", "ORDER", "csv: quaternion order, wxyz or xyzw", "wxyz"},
    tolerance_option(),
    {"--per-pose", "FILE",
     "write the per-pose (per-pair) errors with their times to FILE as CSV (atomically); - for standard output, the "
     "report then goes to standard error",
     ""},
    {"--plot", "FILE.png",
     "trajectory overlay (top and side views) coloured by the error, and the error over time (matplotlib, "
     "through the rotkit Python package)",
     ""},
    {"--json", "", "one JSON object instead of the table", ""},
};

const char* kDescription =
    "Compares an ESTIMATE trajectory with a REFERENCE (ground truth), as evo's evo_ape and\n"
    "evo_rpe do. Poses are body -> world (p_world = R p_body + p).\n"
    "\n"
    "1. Association: nearest timestamps, one to one, |t_ref - (t_est + --offset)| <= --max-diff.\n"
    "   Files without times (KITTI, COLMAP) take --times-file, or pair by index when neither has\n"
    "   times (equal lengths). COLMAP images whose name is a number (TUM-style 1305031102.175.png)\n"
    "   take it as their time.\n"
    "2. Alignment of the estimate onto the reference (--align, on the first --align-first poses),\n"
    "   then, with --remove-offset, the constant body-to-sensor rotation B: R_ref ~ R_a R_est B.\n"
    "3. APE: E_i = P_ref,i^-1 P_est,i; translation |trans(E_i)| (m), rotation angle (deg) and\n"
    "   full ||E_i - I||_F. RPE: E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) over pairs --delta apart.\n"
    "   kitti: the KITTI odometry drift (every 10th frame, segments of 100..800 m of the reference\n"
    "   path): translation in %, rotation in deg/100 m.\n"
    "4. Statistics as evo reports them (rmse, mean, median, std, min, max, sse) and p95.\n"
    "\n"
    "The report says how far to trust it: matched and unmatched poses, the largest |dt|, the\n"
    "alignment's scale, residual and conditioning, warnings. A degenerate alignment (positions on\n"
    "a line) is refused. Bad input exits 2 with FILE:LINE: what; no match at all exits 2 with both\n"
    "time ranges. --per-pose columns: time_s (reference), reference_index, estimate_index (0-based\n"
    "poses of the files), then for rpe/kitti reference_index_2, estimate_index_2 (and length_m),\n"
    "translation_m, rotation_deg, full.";

struct LoadedTrajectory {
  estimate::Trajectory trajectory;
  std::string path;
  const data::FileFormat* format = nullptr;
  std::size_t poses = 0;
  std::size_t skipped_rows = 0;
};

// A number in a COLMAP image name such as "1305031102.175304.png" (TUM RGB-D names), else NaN.
double time_from_image_name(const std::string& name) {
  std::string stem = name.substr(name.find_last_of('/') == std::string::npos ? 0 : name.find_last_of('/') + 1);
  const std::size_t dot = stem.find_last_of('.');
  if (dot != std::string::npos && dot > 0) {
    const std::string ext = stem.substr(dot + 1);
    if (!ext.empty() && std::none_of(ext.begin(), ext.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      stem.resize(dot);
    }
  }
  if (stem.empty()) return std::nan("");
  char* end = nullptr;
  const double t = std::strtod(stem.c_str(), &end);
  return end && *end == '\0' && std::isfinite(t) ? t : std::nan("");
}

std::vector<double> read_times_file(const std::string& path) {
  auto reader = data::NumberTableReader::open(readable_input(path));
  std::vector<double> times;
  data::NumberRow row;
  while (reader->next(row)) {
    if (row.values.size() != 1) {
      reader->fail(row.line, "a times file has one number (seconds) per line, found " +
                                 std::to_string(row.values.size()));
    }
    times.push_back(row.values[0]);
  }
  if (times.empty()) throw InvalidInput(reader->source() + ": no times");
  return times;
}

LoadedTrajectory load(const std::string& path, const data::FileFormat& format, const data::RotationReaderOptions& base,
                      const std::vector<double>* times, const std::string& times_path) {
  data::RotationReaderOptions options = base;
  // Formats whose columns the caller chooses (csv) read a time column; the others fix their layout.
  options.times = format.traits.caller_columns;
  if (!format.traits.caller_columns) options.representation = Representation{};
  auto reader = data::open_rotation_reader(readable_input(path), format, options);
  LoadedTrajectory out;
  out.path = path;
  out.format = &format;
  estimate::Trajectory& t = out.trajectory;
  data::RotationSample s;
  std::size_t with_time = 0, with_position = 0, first_line_without_time = 0, first_line_without_position = 0;
  std::vector<double> raw_times;
  while (reader->next(s)) {
    if (s.is_edge()) {
      throw ParseError(reader->source(), s.line, "an edge (relative rotation), not a pose: evaluate needs poses");
    }
    double time = s.time;  // EuRoC: from the exact nanoseconds
    if (format.name == std::string_view("colmap") && !std::isfinite(time)) time = time_from_image_name(s.name);
    if (std::isfinite(time)) {
      ++with_time;
    } else if (!first_line_without_time) {
      first_line_without_time = s.line;
    }
    if (s.has_translation) {
      ++with_position;
    } else if (!first_line_without_position) {
      first_line_without_position = s.line;
    }
    raw_times.push_back(time);
    t.rotations.push_back(s.rotation);
    t.positions.push_back(s.translation);
  }
  out.poses = t.size();
  out.skipped_rows = reader->skipped_rows();
  report_skipped_rows("evaluate", *reader);
  if (t.rotations.empty()) throw InvalidInput(reader->source() + ": no poses");
  if (with_position != t.size()) {
    if (with_position != 0) {
      throw ParseError(reader->source(), first_line_without_position, "a pose without a position among poses with");
    }
    t.positions.clear();
  }
  if (with_time == t.size()) {
    t.times_s = raw_times;
  } else if (with_time != 0) {
    throw ParseError(reader->source(), first_line_without_time, "a pose without a time among poses with times");
  } else if (times) {
    if (times->size() != t.size()) {
      throw InvalidInput(times_path + ": " + std::to_string(times->size()) + " times for the " +
                         std::to_string(t.size()) + " poses of " + reader->source());
    }
    t.times_s = *times;
  }
  return out;
}

std::string stats_row(const char* name, const estimate::ErrorStatistics& s, double factor) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "  %-16s %10.5g %10.5g %10.5g %10.5g %10.5g %10.5g %10.5g %10.5g\n", name,
                s.rmse * factor, s.mean * factor, s.median * factor, s.std * factor, s.min * factor,
                s.max * factor, s.sse * factor * factor, s.p95 * factor);
  return buf;
}

std::string stats_json(const estimate::ErrorStatistics& s, double factor) {
  JsonObject j;
  j.add("count", s.count);
  j.add("rmse", s.rmse * factor);
  j.add("mean", s.mean * factor);
  j.add("median", s.median * factor);
  j.add("std", s.std * factor);
  j.add("min", s.min * factor);
  j.add("max", s.max * factor);
  j.add("sse", s.sse * factor * factor);
  j.add("p95", s.p95 * factor);
  return j.str();
}

std::string quaternion_json(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return "[" + json_number(q.w()) + ", " + json_number(q.x()) + ", " + json_number(q.y()) + ", " +
         json_number(q.z()) + "]";
}

// ---- the plot, through the rotkit Python package ----

bool file_exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

// Where rotkit/plot.py is: $ROTKIT_PYTHONPATH, then beside this executable: the
// build tree (build/cli/rotkit -> build/python) or the install prefix
// (bin/rotkit -> ROTKIT_PYTHON_INSTALL_RELDIR, relative to the prefix); empty:
// Python's own path. Found at run time: the binary carries no build paths.
std::string python_package_dir() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("ROTKIT_PYTHONPATH")) dirs.emplace_back(env);
  if (const std::string exe_dir = executable_directory(); !exe_dir.empty()) {
    dirs.push_back(exe_dir + "/../python");
#ifdef ROTKIT_PYTHON_INSTALL_RELDIR
    dirs.push_back(exe_dir + "/../" ROTKIT_PYTHON_INSTALL_RELDIR);
#endif
  }
  for (const std::string& d : dirs) {
    if (!d.empty() && file_exists(d + "/rotkit/plot.py")) return d;
  }
  return "";
}

std::string python_interpreter() {
  if (const char* env = std::getenv("ROTKIT_PYTHON")) return env;
  // Debian's python3-matplotlib and numpy belong to /usr/bin/python3 (python/CMakeLists.txt prefers it too).
  if (file_exists("/usr/bin/python3")) return "/usr/bin/python3";
  return "python3";
}

// Runs `python rotkit/plot.py DATA OUT TITLE YLABEL`; throws InvalidInput saying what to install.
void run_plot(const std::string& data_path, const std::string& out_path, const std::string& title,
              const std::string& error_label) {
  const std::string dir = python_package_dir();
  const std::string python = python_interpreter();
  std::cout.flush();
  const pid_t pid = ::fork();
  if (pid < 0) throw InvalidInput(std::string("--plot: cannot start ") + python + ": " + std::strerror(errno));
  if (pid == 0) {
    // The script itself when found (it needs numpy and matplotlib only, not the compiled module, so a
    // sanitizer build's extension is never loaded into an uninstrumented interpreter); else the
    // installed package through Python's own path.
    std::vector<std::string> args = {python};
    if (!dir.empty()) {
      args.push_back(dir + "/rotkit/plot.py");
    } else {
      args.insert(args.end(), {"-m", "rotkit.plot"});
    }
    args.insert(args.end(), {data_path, out_path, title, error_label});
    ::dup2(2, 1);  // the plot's own chatter goes to standard error, never into a JSON on stdout
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(&a[0]);
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    std::fprintf(stderr, "rotkit evaluate --plot: cannot run %s: %s\n", python.c_str(), std::strerror(errno));
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  if (code == 0) return;
  if (code == 3) {
    throw InvalidInput("--plot needs numpy and matplotlib for " + python +
                       " (Debian: apt-get install python3-matplotlib; or set ROTKIT_PYTHON to a python3 that has them)");
  }
  if (code == 127) throw InvalidInput("--plot: cannot run " + python + " (set ROTKIT_PYTHON to a python3)");
  throw InvalidInput("--plot: " + python + " rotkit/plot.py failed (exit " + std::to_string(code) + ")" +
                     (dir.empty() ? "; the rotkit Python package was not found in the build tree or the install "
                                    "prefix (build the rotkit_python target, install it, or set ROTKIT_PYTHONPATH)"
                                  : "; package from " + dir));
}

// A temporary file for the plot's data, removed on every exit and on SIGINT/SIGTERM.
class TempFile {
 public:
  TempFile() {
    const char* tmp = std::getenv("TMPDIR");
    path_ = std::string(tmp && *tmp ? tmp : "/tmp") + "/rotkit-evaluate-XXXXXX";
    {
      const SignalHold hold;
      fd_ = ::mkostemp(&path_[0], O_CLOEXEC);
      if (fd_ < 0) throw OutputError(path_ + ": cannot write: " + std::strerror(errno));
      slot_ = remember_temp_path(path_);
    }
  }
  ~TempFile() {
    if (fd_ >= 0) ::close(fd_);
    ::unlink(path_.c_str());
    forget_temp_path(slot_);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  void write(const std::string& text) {
    std::size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw OutputError(path_ + ": cannot write: " + std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  int slot_ = -1;
};

}  // namespace

int run_evaluate(int argc, char** argv) {
  const Args args(argc, argv, kOptions, 2);
  if (args.help()) {
    print_help(std::cout, "rotkit evaluate REFERENCE ESTIMATE [options]", kDescription, kOptions);
    return 0;
  }
  if (args.positionals().size() != 2) {
    throw UsageError("needs two files, REFERENCE and ESTIMATE (" + std::to_string(args.positionals().size()) +
                     " given)");
  }
  const std::string reference_path = args.positionals()[0], estimate_path = args.positionals()[1];
  if (reference_path == "-" && estimate_path == "-") throw UsageError("only one of the two files can be standard input");
  auto format_of = [](const std::string& option, const std::string& name) {
    try {
      const data::FileFormat& f = data::file_format(name, data::FormatUse::read_rotations);
      // A trajectory is absolute orientations; relative rotations only (egs) or a sensor recording (broad) is not.
      if (!is_trajectory_format(f.traits)) {
        throw UsageError(option + " " + cli_quote(name) + ": not a trajectory format");
      }
      return &f;
    } catch (const InvalidInput& e) {
      throw UsageError(option + ": " + e.what());
    }
  };
  const data::FileFormat* reference_format = format_of("--format", args.get("--format"));
  const data::FileFormat* estimate_format =
      args.has("--estimate-format") ? format_of("--estimate-format", args.get("--estimate-format")) : reference_format;

  estimate::EvaluationOptions options;
  options.association.max_difference_s = args.get_double_in("--max-diff", 0.0, HUGE_VAL, false, true);
  options.association.offset_s = args.get_double("--offset");
  try {
    options.alignment.kind = estimate::parse_alignment_kind(args.get("--align"));
    options.metric = estimate::parse_metric(args.get("--metric"));
    options.rpe.unit = estimate::parse_delta_unit(args.get("--delta-unit"));
  } catch (const InvalidInput& e) {
    throw UsageError(e.what());
  }
  options.alignment.first_poses = static_cast<std::size_t>(args.get_int_in("--align-first", 0, 1LL << 40));
  options.remove_rotation_offset = args.has("--remove-offset");
  options.rpe.delta = args.get_double_in("--delta", 0.0, HUGE_VAL, true, true);
  if (options.rpe.unit == estimate::DeltaUnit::frames && options.rpe.delta != std::floor(options.rpe.delta)) {
    throw UsageError("--delta in frames must be a whole number, not " + args.get("--delta"));
  }
  const std::string pairs = args.get("--pairs");
  if (pairs != "all" && pairs != "disjoint") throw UsageError("--pairs must be all or disjoint, not " + cli_quote(pairs));
  options.rpe.all_pairs = pairs == "all";
  if (options.metric != estimate::Metric::rpe) {
    for (const char* o : {"--delta", "--delta-unit", "--pairs"}) {
      if (args.has(o)) throw UsageError(std::string(o) + " applies to --metric rpe");
    }
  }
  data::RotationReaderOptions reader_options;
  const std::string order = args.get("--order");
  if (order == "xyzw") {
    reader_options.values.order = QuatOrder::xyzw;
  } else if (order != "wxyz") {
    throw UsageError("--order must be wxyz or xyzw, not " + cli_quote(order));
  }
  reader_options.representation = Representation{};
  reader_options.values.tolerance = input_tolerance(args);
  const std::string plot_path = args.get("--plot");
  if (args.has("--plot") && (plot_path.empty() || plot_path == "-")) {
    throw UsageError("--plot needs a file name (FILE.png)");
  }
  const std::string per_pose_path = args.get("--per-pose");
  if (args.has("--per-pose") && per_pose_path.empty()) throw UsageError("--per-pose needs a file name (or -)");
  // --per-pose -: the CSV takes standard output, the report moves to standard error.
  std::ostream& report = args.has("--per-pose") && per_pose_path == "-" ? std::cerr : std::cout;

  // Outputs first: a missing folder fails before the work.
  OutputSet outputs;
  AtomicOutput* per_pose = args.has("--per-pose") ? &outputs.add(per_pose_path) : nullptr;
  AtomicOutput* plot = args.has("--plot") ? &outputs.add(plot_path) : nullptr;

  if (args.has("--times") && args.has("--times-file")) {
    throw UsageError("--times is the old spelling of --times-file: give one of them");
  }
  const char* times_option = args.has("--times") ? "--times" : "--times-file";
  std::vector<double> times;
  const std::string times_path = args.get(times_option);
  if (args.has(times_option)) times = read_times_file(times_path);
  const std::vector<double>* times_ptr = args.has(times_option) ? &times : nullptr;
  const LoadedTrajectory reference = load(reference_path, *reference_format, reader_options, times_ptr, times_path);
  const LoadedTrajectory estimate = load(estimate_path, *estimate_format, reader_options, times_ptr, times_path);

  estimate::EvaluationResult r;
  try {
    r = estimate::evaluate_trajectory(reference.trajectory, estimate.trajectory, options);
  } catch (const DegenerateInput& e) {
    throw DegenerateInput("rotkit evaluate: " + reference.path + " vs " + estimate.path + ": " + e.what());
  } catch (const ParseError&) {
    throw;
  } catch (const InvalidInput& e) {
    throw InvalidInput("rotkit evaluate: " + reference.path + " vs " + estimate.path + ": " + e.what());
  }

  const bool kitti = options.metric == estimate::Metric::kitti;
  const bool relative = options.metric != estimate::Metric::ape;
  // Units of the report: metres and degrees; KITTI: % and deg per 100 m.
  const double t_factor = kitti ? 100.0 : 1.0;
  const double r_factor = kitti ? kDegreesPerRadian * 100.0 : kDegreesPerRadian;
  const char* t_unit = kitti ? "%" : "m";
  const char* r_unit = kitti ? "deg/100m" : "deg";
  std::string metric_name = estimate::to_string(options.metric);
  if (options.metric == estimate::Metric::rpe) {
    metric_name += " (delta " + format_number(options.rpe.delta) + " " + estimate::to_string(options.rpe.unit) +
                   ", " + pairs + " pairs)";
  }

  // ---- per-pose CSV ----
  if (per_pose) {
    std::ostream& o = per_pose->stream();
    o << "time_s,reference_index,estimate_index";
    if (relative) o << ",reference_index_2,estimate_index_2";
    if (kitti) o << ",length_m";
    o << ",translation_m,rotation_deg,full\n";
    const estimate::PoseErrors& e = r.errors;
    for (std::size_t k = 0; k < e.size(); ++k) {
      o << format_double(e.times_s[k]) << ',' << e.reference_first[k] << ',' << e.estimate_first[k];
      if (relative) o << ',' << e.reference_second[k] << ',' << e.estimate_second[k];
      if (kitti) o << ',' << format_double(e.length_m[k]);
      o << ',' << (e.translation_m.empty() ? std::string("nan") : format_double(e.translation_m[k])) << ','
        << format_double(e.rotation_rad[k] * kDegreesPerRadian) << ',' << format_double(e.full[k]) << '\n';
    }
  }

  // ---- plot ----
  if (plot) {
    TempFile data_file;
    std::string text = "time_s,ref_x,ref_y,ref_z,est_x,est_y,est_z,translation_m,rotation_deg\n";
    const estimate::PoseErrors& e = r.errors;
    const estimate::Trajectory& mr = r.matched_reference;
    const estimate::Trajectory& me = r.matched_estimate;
    // Every matched pose, with the error of the pose (APE) or of the pair it starts (RPE, KITTI; the
    // first of its segments), NaN for poses that start none.
    std::vector<double> t_err(mr.size(), std::nan("")), r_err(mr.size(), std::nan(""));
    {
      // errors index the input files; map back to matched positions through the association.
      std::vector<std::size_t> position(reference.poses, static_cast<std::size_t>(-1));
      for (std::size_t k = 0; k < r.association.size(); ++k) position[r.association.reference_index[k]] = k;
      for (std::size_t k = 0; k < e.size(); ++k) {
        const std::size_t m = position[e.reference_first[k]];
        if (!std::isnan(r_err[m])) continue;
        r_err[m] = e.rotation_rad[k] * kDegreesPerRadian;
        if (!e.translation_m.empty()) t_err[m] = e.translation_m[k];
      }
    }
    char buf[512];
    for (std::size_t k = 0; k < mr.size(); ++k) {
      const Eigen::Vector3d p = mr.has_positions() ? mr.positions[k] : Eigen::Vector3d::Constant(std::nan(""));
      const Eigen::Vector3d q = me.has_positions() ? me.positions[k] : Eigen::Vector3d::Constant(std::nan(""));
      std::snprintf(buf, sizeof buf, "%.17g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                    mr.has_times() ? mr.times_s[k] : static_cast<double>(k), p.x(), p.y(), p.z(), q.x(), q.y(),
                    q.z(), t_err[k], r_err[k]);
      text += buf;
    }
    data_file.write(text);
    const std::string target = plot->temp_path().empty() ? plot->target() : plot->temp_path();
    const std::string title = metric_name + ", align " + estimate::to_string(options.alignment.kind) + ": " +
                              estimate_path.substr(estimate_path.find_last_of('/') + 1) + " vs " +
                              reference_path.substr(reference_path.find_last_of('/') + 1);
    run_plot(data_file.path(), target, title, relative ? "relative error" : "absolute error");
  }

  // ---- report ----
  const estimate::Alignment& al = r.alignment;
  if (args.has("--json")) {
    JsonObject j;
    j.add("metric", estimate::to_string(options.metric));
    if (options.metric == estimate::Metric::rpe) {
      j.add("delta", options.rpe.delta);
      j.add("delta_unit", estimate::to_string(options.rpe.unit));
      j.add("pairs", pairs);
    }
    j.add("reference", reference.path);
    j.add("reference_format", reference.format->name);
    j.add("reference_poses", reference.poses);
    j.add("reference_skipped_rows", reference.skipped_rows);
    j.add("estimate", estimate.path);
    j.add("estimate_format", estimate.format->name);
    j.add("estimate_poses", estimate.poses);
    j.add("estimate_skipped_rows", estimate.skipped_rows);
    j.add("matched", r.association.size());
    j.add("unmatched_reference", r.association.unmatched_reference);
    j.add("unmatched_estimate", r.association.unmatched_estimate);
    j.add("associated_by_index", r.association.by_index);
    j.add("max_time_difference_s", r.association.max_time_difference_s);
    j.add("max_diff_s", options.association.max_difference_s);
    j.add("offset_s", options.association.offset_s);
    JsonObject a;
    a.add("kind", estimate::to_string(al.kind));
    a.add("poses_used", al.poses_used);
    a.add_raw("quaternion", quaternion_json(al.rotation));
    a.add("matrix", Eigen::MatrixXd(al.rotation));
    a.add("translation", std::vector<double>{al.translation.x(), al.translation.y(), al.translation.z()});
    a.add("scale", al.scale);
    a.add("rmse_m", al.rmse_m);
    a.add("conditioning", al.conditioning);
    a.add("coplanar", al.coplanar);
    j.add_raw("alignment", a.str());
    if (r.offset.removed) {
      JsonObject b;
      b.add_raw("quaternion", quaternion_json(r.offset.rotation));
      b.add("angle_deg", r.offset.angle_rad * kDegreesPerRadian);
      b.add("conditioning", r.offset.conditioning);
      j.add_raw("rotation_offset", b.str());
    } else {
      j.add_null("rotation_offset");
    }
    j.add("has_positions", r.has_positions);
    j.add("pairs_evaluated", r.errors.size());
    if (r.has_positions) {
      j.add_raw(kitti ? "translation_percent" : "translation_m", stats_json(r.translation, t_factor));
    } else {
      j.add_null("translation_m");
    }
    j.add_raw(kitti ? "rotation_deg_per_100m" : "rotation_deg", stats_json(r.rotation, r_factor));
    j.add_raw(kitti ? "full_per_m" : "full", stats_json(r.full, 1.0));
    if (kitti) {
      std::string lengths = "[";
      for (std::size_t k = 0; k < r.kitti.lengths.size(); ++k) {
        const auto& l = r.kitti.lengths[k];
        JsonObject lj;
        lj.add("length_m", l.length_m);
        lj.add("segments", l.segments);
        lj.add("translation_percent", l.translation_drift * 100.0);
        lj.add("rotation_deg_per_100m", l.rotation_drift_rad_per_m * kDegreesPerRadian * 100.0);
        lengths += (k ? ", " : "") + lj.str();
      }
      j.add_raw("kitti_lengths", lengths + "]");
      j.add("kitti_segments", r.kitti.segments);
      j.add("kitti_translation_percent", r.kitti.translation_drift * 100.0);
      j.add("kitti_rotation_deg_per_100m", r.kitti.rotation_drift_rad_per_m * kDegreesPerRadian * 100.0);
    }
    std::string warnings = "[";
    for (std::size_t k = 0; k < r.warnings.size(); ++k) warnings += (k ? ", \"" : "\"") + json_escape(r.warnings[k]) + "\"";
    j.add_raw("warnings", warnings + "]");
    report << j.str() << "\n";
  } else {
    std::ostream& o = report;
    o << "rotkit evaluate: " << metric_name << ", alignment " << estimate::to_string(al.kind)
      << (r.offset.removed ? " + body-to-sensor rotation removed" : "") << "\n";
    o << "  reference  " << reference.path << " (" << reference.format->name << ", " << reference.poses
      << " poses)\n";
    o << "  estimate   " << estimate.path << " (" << estimate.format->name << ", " << estimate.poses
      << " poses)\n";
    o << "  matched    " << r.association.size() << " pairs";
    if (r.association.by_index) {
      o << " by index (no times)";
    } else {
      o << " (largest |dt| " << format_number(r.association.max_time_difference_s) << " s, max-diff "
        << format_number(options.association.max_difference_s) << " s, offset "
        << format_number(options.association.offset_s) << " s)";
    }
    o << "; unmatched: reference " << r.association.unmatched_reference << ", estimate "
      << r.association.unmatched_estimate << "\n";
    if (al.kind != estimate::AlignmentKind::none) {
      o << "  alignment  " << estimate::to_string(al.kind) << " on " << al.poses_used << " poses: rotation "
        << format_number(Eigen::AngleAxisd(al.rotation).angle() * kDegreesPerRadian) << " deg, translation "
        << format_number(al.translation.norm()) << " m, scale " << format_number(al.scale);
      if (al.kind == estimate::AlignmentKind::se3 || al.kind == estimate::AlignmentKind::sim3) {
        o << ", position rmse " << format_number(al.rmse_m) << " m";
      }
      if (al.kind != estimate::AlignmentKind::origin) o << ", conditioning " << format_number(al.conditioning);
      o << "\n";
    }
    if (r.offset.removed) {
      o << "  offset     body-to-sensor rotation " << format_number(r.offset.angle_rad * kDegreesPerRadian)
        << " deg (conditioning " << format_number(r.offset.conditioning) << ")\n";
    }
    o << "  " << r.errors.size() << (relative ? (kitti ? " segments" : " pairs") : " poses") << "\n";
    char head[256];
    std::snprintf(head, sizeof head, "  %-16s %10s %10s %10s %10s %10s %10s %10s %10s\n", "", "rmse", "mean", "median",
                  "std", "min", "max", "sse", "p95");
    o << head;
    if (r.has_positions) o << stats_row((std::string("translation ") + t_unit).c_str(), r.translation, t_factor);
    o << stats_row((std::string("rotation ") + r_unit).c_str(), r.rotation, r_factor);
    o << stats_row(kitti ? "full per m" : "full", r.full, 1.0);
    if (kitti) {
      o << "  KITTI drift: translation " << format_number(r.kitti.translation_drift * 100.0) << " %, rotation "
        << format_number(r.kitti.rotation_drift_rad_per_m * kDegreesPerRadian * 100.0) << " deg/100m over "
        << r.kitti.segments << " segments\n";
      for (const auto& l : r.kitti.lengths) {
        o << "    " << format_number(l.length_m) << " m: " << l.segments << " segments, translation "
          << format_number(l.translation_drift * 100.0) << " %, rotation "
          << format_number(l.rotation_drift_rad_per_m * kDegreesPerRadian * 100.0) << " deg/100m\n";
      }
    }
    for (const std::string& w : r.warnings) o << "  warning: " << w << "\n";
  }
  outputs.commit();
  return 0;
}

}  // namespace cli
}  // namespace rotkit
