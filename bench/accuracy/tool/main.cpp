// rotkit-bench: the benchmark harness (accuracy sweeps, the measured
// scorecard, the speed-report runner), a program of its own so that the
// `rotkit` tool links none of it. `rotkit bench ARGS` runs this program with
// the same arguments (cli/cmd_bench.cpp); it can also be run directly.
//
// No path is compiled in: the checkout (Python scripts, bundled samples), the
// shared data and the speed programs are found at run time (HarnessPaths,
// rotkit/bench/paths.h) or given as options. Reports go to the folder named
// by --out, else to a new folder ./rotkit-bench-YYYYMMDD-HHMMSS (UTC) made for
// the run and named on stderr: never over existing (e.g. tracked) files unless
// asked; the project's report is regenerated only by naming it (--out
// docs/benchmarks).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <iostream>
#include <limits>
#include <memory>
#include <new>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "cli_common.h"
#include "rotkit/bench/accuracy.h"
#include "rotkit/bench/graph_bench.h"
#include "rotkit/bench/paths.h"
#include "rotkit/bench/report.h"
#include "rotkit/bench/scorecard.h"
#include "rotkit/bench/speed.h"
#include "rotkit/bench/summary.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace cli {

namespace {

// The name in messages and usage lines: "rotkit bench" when started by
// `rotkit bench` (which passes it as argv[0]), else "rotkit-bench".
std::string g_name = "rotkit-bench";
bench::HarnessPaths g_paths;

std::atomic<bool> g_stop{false};
extern "C" void on_sigint(int) { g_stop.store(true); }

// SIGINT sets a flag that the sweep checks between trials; the run then
// unwinds, the staging directory is removed and nothing is written.
struct InterruptGuard {
  struct sigaction old_int {}, old_term {};
  InterruptGuard() {
    g_stop.store(false);
    struct sigaction sa {};
    sa.sa_handler = on_sigint;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
  }
  ~InterruptGuard() {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  }
};

constexpr int kInterruptedExit = 130;

class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), tty_(::isatty(2) != 0), start_(now()) {}
  void update(std::size_t done, std::size_t total, const std::string& what) {
    if (!enabled_ || total == 0) return;
    const double fraction = static_cast<double>(done) / static_cast<double>(total);
    const double elapsed = now() - start_;
    const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    const int width = 30, filled = static_cast<int>(fraction * width + 0.5);
    char line[256];
    std::snprintf(line, sizeof line, "[%s%s] %3.0f%%  %5.0fs left  %-40.40s",
                  std::string(static_cast<std::size_t>(filled), '#').c_str(),
                  std::string(static_cast<std::size_t>(width - filled), '.').c_str(), 100 * fraction, eta,
                  what.c_str());
    if (tty_) {
      std::fprintf(stderr, "\r%s", line);
      if (done == total) std::fprintf(stderr, "\n");
    } else if (static_cast<int>(fraction * 20) != last_step_ || done == total) {
      last_step_ = static_cast<int>(fraction * 20);
      std::fprintf(stderr, "%s\n", line);
    }
    std::fflush(stderr);
  }
  void clear() {
    if (enabled_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  static double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  bool enabled_, tty_;
  double start_;
  int last_step_ = -1;
};

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// --benchmark-args split at white space, each word quoted for /bin/sh: the
// programs get the words, the shell never sees ; | $( ) or redirections.
std::string shell_words(const std::string& text) {
  std::istringstream in(text);
  std::string word, out;
  while (in >> word) out += " " + shell_quote(word);
  return out;
}

// Throws OutputError "PATH: cannot write: <reason>" unless `path` is a
// writable folder or could be made as one (mkdir -p): its nearest existing
// ancestor is a folder we may write into. Nothing is created.
void check_can_make_dir(const std::string& path) {
  std::string p = path;
  while (!p.empty() && p.size() > 1 && p.back() == '/') p.pop_back();
  for (;;) {
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) {
        throw OutputError(cli_printable(path) + ": cannot write: " + std::strerror(ENOTDIR));
      }
      if (::access(p.c_str(), W_OK | X_OK) != 0) {
        throw OutputError(cli_printable(path) + ": cannot write: " + std::strerror(errno));
      }
      return;
    }
    if (errno != ENOENT) throw OutputError(cli_printable(path) + ": cannot write: " + std::strerror(errno));
    const auto slash = p.find_last_of('/');
    if (slash == std::string::npos) {
      p = ".";
    } else {
      p = slash == 0 ? "/" : p.substr(0, slash);
    }
  }
}

// A folder for a run's report that does not exist yet:
// rotkit-bench-YYYYMMDD-HHMMSS (UTC) in the current directory, with -2, -3, ...
// when a run of the same second made one.
std::string fresh_out_dir() {
  const std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::gmtime(&now));
  const std::string base = std::string("rotkit-bench-") + stamp;
  std::string dir = base;
  struct stat st {};
  for (int k = 2; ::lstat(dir.c_str(), &st) == 0; ++k) dir = base + "-" + std::to_string(k);
  return dir;
}

constexpr const char* kOutDefault = "a new folder ./rotkit-bench-YYYYMMDD-HHMMSS";

bool file_exists_here(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

void readable_directory(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw InvalidInput(cli_printable(path) + ": cannot read: " + std::strerror(errno));
  }
  if (!S_ISDIR(st.st_mode)) throw InvalidInput(cli_printable(path) + ": cannot read: " + std::strerror(ENOTDIR));
}

const std::vector<OptionSpec> kAccuracyOptions = {
    {"--quick", "", "a small grid: finishes in under a minute", ""},
    {"--json", "", "print the records as a JSON array on stdout (files only with an explicit --out)", ""},
    {"--out", "DIR",
     "write report.md, summary.md, accuracy.md, real_data.md, results.json/csv and the plots here (docs/benchmarks: "
     "the project's report, replaced only when named)",
     kOutDefault},
    {"--tasks", "LIST", "comma-separated subset of average,fit,wahba", "average,fit,wahba"},
    {"--max-n", "N", "leave out cells with more samples than N", ""},
    {"--trials", "T", "override the number of trials of every cell", ""},
    {"--no-scipy", "", "do not run the scipy peer", ""},
    {"--no-real-data", "", "leave out BROAD and the trajectories", ""},
    {"--no-plots", "", "do not run scripts/bench_plots.py", ""},
    {"--no-progress", "", "no progress bar on stderr", ""},
    {"--python", "PATH", "the Python with scipy and matplotlib", "/usr/bin/python3"},
    {"--scripts-dir", "DIR", "where bench_scipy_peer.py and bench_plots.py are", "CHECKOUT/scripts"},
    {"--broad", "FILE", "BROAD CSV (default SHARED/broad trial 05, else CHECKOUT/data/samples/ excerpt)", ""},
    {"--trajectories", "DIR", "TUM/EuRoC trajectories", "SHARED/trajectories"},
};

const std::vector<OptionSpec> kScorecardOptions = {
    {"--quick", "", "fewer repetitions and 10^5 compositions (seconds instead of a minute)", ""},
    {"--json", "", "print the measured numbers as JSON on stdout", ""},
    {"--out", "FILE", "the generated scorecard (written atomically; '-' for stdout; the project's: docs/scorecard.md)",
     "scorecard.md in a new folder ./rotkit-bench-YYYYMMDD-HHMMSS"},
    {"--report-dir", "DIR",
     "write DIR/scorecard.json and rebuild DIR/report.md, which links the scorecard (the project's: docs/benchmarks)",
     "the new folder when --out is not given, else none"},
};

const std::vector<OptionSpec> kSpeedOptions = {
    {"--bench-dir", "DIR", "where the rotkit_bench_* programs are", "the folder of this rotkit-bench program"},
    {"--out", "DIR", "write speed.md and speed_<program>.json here and rebuild report.md (docs/benchmarks: the "
                     "project's report, replaced only when named)", kOutDefault},
    {"--benchmark-args", "ARGS", "extra arguments for every program (e.g. --benchmark_min_time=0.05)", ""},
};

const char* kAccuracyDescription =
    "Sweeps noise (0.1..30 deg), N (3..1e5), outlier fraction (0..0.5) and noise model (gaussian tangent,\n"
    "bounded angle, heavy-tailed Student t) for every single-averaging method, and noise, N and outliers for\n"
    "the point-set fits and the Wahba solvers, over seeded trials. Per cell: RMS, median, 95th-percentile\n"
    "angular error against the ground truth, the statistical limit where known (sqrt(3) sigma / sqrt(N) for\n"
    "averaging; the Cramer-Rao bound for point sets; the QUEST covariance for Wahba), error / limit, the\n"
    "breakdown point under outliers and the time per solve. Peers in the same run: Eigen umeyama, OpenGV\n"
    "threept_arun and rotationOnly, scipy Rotation.mean and align_vectors (scripts/bench_scipy_peer.py).\n"
    "Real data: BROAD still segments, TUM/EuRoC trajectories (skipped with a message when absent).\n"
    "Standard output: the recommended method of every regime measured and why (the report's summary; on\n"
    "stderr with --json). Writes into --out only (a new folder by default), through a staging folder:\n"
    "SIGINT stops the run without writing anything (exit 130).";

// Where the defaults come from (nothing is compiled in), with what was found.
std::string paths_description() {
  return "\n\nPaths (found at run time; relative ones are relative to the current directory):\n"
         "  CHECKOUT  the rotkit source checkout: $ROTKIT_SOURCE_DIR, else the current directory if it has\n"
         "            scripts/bench_scipy_peer.py, else the nearest folder above this program that has it\n"
         "            (now: " + (g_paths.checkout.empty() ? std::string("not found") : g_paths.checkout) + ")\n"
         "  SHARED    the shared data: $ROTKIT_SHARED_DATA_DIR, else CHECKOUT/../shared/data\n"
         "            (now: " + g_paths.shared_data + ")";
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

int run_accuracy(int argc, char** argv) {
  const Args args(argc, argv, kAccuracyOptions, 0);
  if (args.help()) {
    print_help(std::cout, g_name + " accuracy [--quick] [--json] [--out DIR] [options]",
               kAccuracyDescription + paths_description(), kAccuracyOptions);
    return 0;
  }
  bench::AccuracyOptions options;
  options.quick = args.has("--quick");
  const bool json = args.has("--json");
  const bool write_files = !json || args.has("--out");
  const std::string out_dir = args.has("--out") ? args.get("--out") : fresh_out_dir();
  options.python = args.get("--python");
  options.scripts_dir = args.has("--scripts-dir") ? args.get("--scripts-dir") : g_paths.scripts_dir();
  options.tasks.clear();
  for (const std::string& t : split(args.get("--tasks"))) {
    if (t != "average" && t != "fit" && t != "wahba") throw UsageError("--tasks: unknown task " + cli_quote(t));
    options.tasks.insert(t);
  }
  if (options.tasks.empty()) throw UsageError("--tasks needs at least one of average,fit,wahba");
  if (args.has("--max-n")) {
    options.max_n = static_cast<std::size_t>(args.get_int_in("--max-n", 1, std::numeric_limits<long long>::max()));
  }
  // Cell.trials is an int: no wrap-around.
  if (args.has("--trials")) options.trials = static_cast<int>(args.get_int_in("--trials", 1, 1000000));
  // Files the user named must be there; the defaults are skipped with a
  // message when absent.
  if (args.has("--broad")) readable_input(args.get("--broad"));
  if (args.has("--trajectories")) readable_directory(args.get("--trajectories"));
  if (args.has("--scripts-dir")) readable_directory(args.get("--scripts-dir"));
  options.broad_file = args.has("--broad") ? args.get("--broad") : g_paths.broad_file();
  options.trajectory_dir = args.has("--trajectories") ? args.get("--trajectories") : g_paths.trajectory_dir();
  options.scipy = !args.has("--no-scipy");
  options.real_data = !args.has("--no-real-data");
  if (options.real_data && !args.has("--broad") && options.broad_file != g_paths.full_broad_file() &&
      bench::file_exists(options.broad_file)) {
    options.broad_note = "BROAD: the full trial 05 (" + g_paths.full_broad_file() +
                         ") is absent, so the bundled excerpt " + options.broad_file +
                         " (5 still pieces of 900 samples) was measured instead: not the full trial's figures (set "
                         "ROTKIT_SHARED_DATA_DIR or --broad)";
  }
  bench::RunNotes notes;
  notes.quick = options.quick;

  InterruptGuard guard;
  // Everything is written into the staging directory first; only a complete
  // run moves it into place.
  std::unique_ptr<bench::StagingDir> staging;
  std::string temp_work;
  if (write_files) {
    staging = std::make_unique<bench::StagingDir>(out_dir);
    options.work_dir = staging->path() + "/.work";
  } else {
    char tmpl[] = "/tmp/rotkit-bench-XXXXXX";
    if (!::mkdtemp(tmpl)) throw std::runtime_error("cannot create a temporary directory");
    temp_work = tmpl;
    options.work_dir = temp_work + "/.work";
  }
  struct TempCleanup {
    std::string dir;
    ~TempCleanup() {
      if (!dir.empty()) bench::remove_tree(dir);
    }
  } temp_cleanup{temp_work};
  bench::make_dirs(options.work_dir);  // inside the staging (or temporary) directory: removed with it

  ProgressBar progress(!args.has("--no-progress"));
  options.run.stop = &g_stop;
  options.run.progress = [&](std::size_t done, std::size_t all, const std::string& what) {
    progress.update(done, all, what);
  };
  const std::string prefix = g_name + " accuracy: ";
  options.message = [&](const std::string& text) { std::cerr << prefix << text << "\n"; };

  bench::AccuracyResults results;
  try {
    results = bench::measure_accuracy(options);
    if (write_files) {
      staging->write("results.json", bench::accuracy_results_json(results));
      staging->write("results.csv", bench::records_csv(results.records));
      std::set<std::string> plots;
      if (!args.has("--no-plots")) {
        const auto plot_message = [&](const std::string& text) {
          options.message(text);
          results.skipped.push_back(text);
        };
        plots = bench::render_accuracy_plots(options.python, options.scripts_dir, staging->file("results.json"),
                                             staging->path(), options.work_dir + "/plots.txt", &g_stop,
                                             plot_message);
      } else {
        results.skipped.push_back("plots not drawn (--no-plots)");
      }
      notes.skipped = results.skipped;
      staging->write("summary.md", bench::summary_markdown(results.recommendations, notes));
      staging->write("accuracy.md", bench::accuracy_markdown(results, plots));
      staging->write("real_data.md", bench::real_data_markdown(results));
    }
  } catch (const bench::Interrupted&) {
    progress.clear();
    std::cerr << prefix << "interrupted; no report written\n";
    return kInterruptedExit;
  }
  notes.skipped = results.skipped;
  std::string report;
  if (write_files) {
    bench::remove_tree(options.work_dir);
    staging->commit();
    report = bench::assemble_report(out_dir, "../scorecard.md");
    std::fprintf(stderr, "%s%s (%zu records, %.0f s)\n", (prefix + "wrote ").c_str(), report.c_str(),
                 results.records.size(), results.seconds);
  }
  // The answer on stdout; with --json stdout carries the records alone.
  (json ? std::cerr : std::cout) << bench::summary_text(results.recommendations, notes, report);
  if (json) std::cout << bench::records_json(results.records);
  return 0;
}

int run_scorecard(int argc, char** argv) {
  const Args args(argc, argv, kScorecardOptions, 0);
  if (args.help()) {
    print_help(std::cout, g_name + " scorecard [--quick] [--json] [--out FILE]",
               "Measures the representation scorecard of the seed lecture notes (storage, ns per operation, drift\n"
               "after 10^6 compositions, interpolation uniformity, averaging error, singularities) and writes it as\n"
               "Markdown.",
               kScorecardOptions);
    return 0;
  }
  // Defaults: both into one new folder; a named --out alone writes that file only.
  const std::string default_dir = args.has("--out") ? std::string() : fresh_out_dir();
  const std::string out = args.has("--out") ? args.get("--out") : default_dir + "/scorecard.md";
  const bool write_files = !args.has("--json") || args.has("--out");
  const std::string report_dir =
      !write_files || out == "-" ? std::string() : args.has("--report-dir") ? args.get("--report-dir") : default_dir;
  const bool write_report = !report_dir.empty() && report_dir != "-";
  // The scorecard file is opened before the minute of measuring and the
  // report folder checked, so that an output that cannot be written fails at
  // once; the folder itself is made only after measuring, so that an
  // interrupted run leaves none. The scorecard and its JSON appear together
  // (OutputSet); the report is rebuilt after them.
  if (write_report) check_can_make_dir(report_dir);
  // The default folder is made now (the scorecard file is opened in it) and
  // removed again by an interrupted or failed run.
  std::vector<std::string> default_created;
  struct RemoveDefaultUnlessCommitted {
    std::vector<std::string>* dirs;
    bool committed = false;
    ~RemoveDefaultUnlessCommitted() {
      if (!committed) bench::remove_created_dirs(*dirs);
    }
  } default_guard{&default_created};
  if (write_files && !default_dir.empty()) default_created = bench::make_dirs(default_dir);
  OutputSet outputs;
  AtomicOutput* markdown = write_files ? &outputs.add(out) : nullptr;
  const bench::ScorecardData card = bench::measure_scorecard(args.has("--quick"));
  std::vector<std::string> created_dirs;
  struct RemoveUnlessCommitted {
    std::vector<std::string>* dirs;
    bool committed = false;
    ~RemoveUnlessCommitted() {
      if (!committed) bench::remove_created_dirs(*dirs);
    }
  } created_guard{&created_dirs};
  if (write_report) created_dirs = bench::make_dirs(report_dir);
  AtomicOutput* json = write_report ? &outputs.add(report_dir + "/scorecard.json") : nullptr;
  if (markdown) markdown->stream() << bench::scorecard_markdown(card);
  if (json) json->stream() << bench::scorecard_json(card);
  outputs.commit();
  created_guard.committed = true;
  default_guard.committed = true;
  if (write_report) bench::assemble_report(report_dir, "../scorecard.md");
  if (write_files && out != "-") std::fprintf(stderr, "%s scorecard: wrote %s\n", g_name.c_str(), out.c_str());
  if (args.has("--json")) std::cout << bench::scorecard_json(card);
  return 0;
}

int run_speed(int argc, char** argv) {
  const Args args(argc, argv, kSpeedOptions, 0);
  if (args.help()) {
    print_help(std::cout, g_name + " speed [--bench-dir DIR] [--out DIR]",
               "Runs the Google Benchmark programs (rotkit_bench_*: core, averaging, fitting; each with its peer in\n"
               "the same run and the ratio) and writes their tables into the report.",
               kSpeedOptions);
    return 0;
  }
  const std::string dir = args.has("--bench-dir") ? args.get("--bench-dir") : g_paths.executable_dir;
  const std::string out_dir = args.has("--out") ? args.get("--out") : fresh_out_dir();
  // Checked before anything is written: a report of no programs is no report.
  readable_directory(dir);
  const std::vector<std::string> programs = bench::find_speed_programs(dir);
  if (programs.empty()) {
    throw InvalidInput(cli_printable(dir) + ": no rotkit_bench_* program here (see --bench-dir)");
  }
  const std::string benchmark_args = shell_words(args.get("--benchmark-args"));
  InterruptGuard guard;
  bench::StagingDir staging(out_dir);
  std::vector<bench::SpeedRun> runs;
  try {
    runs = bench::run_speed_programs(programs, benchmark_args, staging.path(), &g_stop);
  } catch (const bench::Interrupted&) {
    std::cerr << g_name << " speed: interrupted; no report written\n";
    return kInterruptedExit;
  }
  staging.write("speed.md", bench::speed_markdown(runs, bench::machine_markdown(bench::machine_info()), dir));
  staging.commit();
  bench::assemble_report(out_dir, "../scorecard.md");
  std::fprintf(stderr, "%s speed: wrote %s/speed.md (%zu programs)\n", g_name.c_str(), out_dir.c_str(), runs.size());
  for (const auto& r : runs) {
    if (r.exit_code != 0) return 1;
  }
  return 0;
}


// ---- rotkit bench graph (bench/graph) -------------------------------------------

const std::vector<OptionSpec> kGraphOptions = {
    {"--out", "DIR", "write graph.md, graph_results.json and the graph_*.png plots here (required)", ""},
    {"--quick", "", "n = 100, one trial, the small real graphs: seconds (CI)", ""},
    {"--json", "", "print graph_results.json on stdout (the summary then goes to stderr)", ""},
    {"--methods", "LIST", "comma-separated registry methods (default: every method of graph_methods())", ""},
    {"--datasets", "LIST", "comma-separated real graphs by name (default: all; --quick: the small ones)", ""},
    {"--sweeps", "LIST", "comma-separated synthetic sweeps of noise,outliers,noise-free,size", "all"},
    {"--max-views", "N", "leave out synthetic cells with more views than N", ""},
    {"--trials", "T", "override the number of trials of every synthetic cell", ""},
    {"--no-synthetic", "", "leave out the synthetic graphs", ""},
    {"--no-real-data", "", "leave out the real graphs", ""},
    {"--no-peer", "", "do not run the Ceres peer", ""},
    {"--shared-data", "DIR", "the shared data (pose-graphs/, rotation-graphs/)", "SHARED"},
    {"--no-plots", "", "do not run scripts/bench_graph_plots.py", ""},
    {"--no-progress", "", "no progress bar on stderr", ""},
    {"--python", "PATH", "the Python with matplotlib", "/usr/bin/python3"},
    {"--scripts-dir", "DIR", "where bench_graph_plots.py is", "CHECKOUT/scripts"},
};

const char* kGraphDescription =
    "Multiple rotation averaging: every method of rotkit::graph's registry on synthetic graphs (Erdos-Renyi\n"
    "graphs and cycles with chords; noise 1..20 deg, 0..60% uniform or adversarial outlier edges, 100..10,000\n"
    "views) against the truth after gauge alignment, beside the Cramer-Rao bound of the same graph; on the real\n"
    "graphs of the shared data (sphere2500 against its TORO ground truth, parking-garage, torus3D, the grids,\n"
    "the cycles, Madrid Metropolis): cost, certificate, lambda_min, time, residuals, and SE-Sync's optimal\n"
    "costs and times on this machine; beside a plain Ceres solve of the same problem in the same run. A\n"
    "method that fails is reported as \"failed: why\". Absent datasets are skipped with a message. Writes\n"
    "only into --out (through a staging folder: an interrupted run writes nothing) and prints a summary.";

int run_graph(int argc, char** argv) {
  const Args args(argc, argv, kGraphOptions, 0);
  if (args.help()) {
    print_help(std::cout, g_name + " graph --out DIR [--quick] [options]", kGraphDescription + paths_description(),
               kGraphOptions);
    return 0;
  }
  if (!args.has("--out") || args.get("--out").empty()) {
    throw UsageError("graph: say where the report goes (--out DIR; docs/benchmarks for the project's report)");
  }
  const std::string out_dir = args.get("--out");
  bench::GraphBenchOptions options;
  options.quick = args.has("--quick");
  options.synthetic = !args.has("--no-synthetic");
  options.real_data = !args.has("--no-real-data");
  options.peer = !args.has("--no-peer");
  options.methods = split(args.get("--methods"));
  if (args.has("--methods") && options.methods.empty()) throw UsageError("--methods needs at least one method");
  if (args.has("--datasets")) {
    options.datasets = split(args.get("--datasets"));
    if (options.datasets.empty()) throw UsageError("--datasets needs at least one dataset");
  }
  if (args.has("--sweeps")) {
    options.sweeps = split(args.get("--sweeps"));
    if (options.sweeps.empty()) throw UsageError("--sweeps needs at least one sweep");
  }
  if (args.has("--max-views")) {
    options.max_views =
        static_cast<std::size_t>(args.get_int_in("--max-views", 3, std::numeric_limits<long long>::max()));
  }
  if (args.has("--trials")) options.trials = static_cast<int>(args.get_int_in("--trials", 1, 1000000));
  if (args.has("--shared-data")) readable_directory(args.get("--shared-data"));
  if (args.has("--scripts-dir")) readable_directory(args.get("--scripts-dir"));
  options.shared_data = args.has("--shared-data") ? args.get("--shared-data") : g_paths.shared_data;
  const std::string python = args.get("--python");
  const std::string scripts_dir = args.has("--scripts-dir") ? args.get("--scripts-dir") : g_paths.scripts_dir();
  std::string command = "rotkit bench graph";
  for (int i = 0; i < argc; ++i) command += " " + std::string(argv[i]);

  InterruptGuard guard;
  bench::StagingDir staging(out_dir);
  const std::string work_dir = staging.path() + "/.work";
  bench::make_dirs(work_dir);
  ProgressBar progress(!args.has("--no-progress"));
  options.stop = &g_stop;
  options.progress = [&](std::size_t done, std::size_t all, const std::string& what) {
    progress.update(done, all, what);
  };
  const std::string prefix = g_name + " graph: ";
  options.message = [&](const std::string& text) { std::cerr << prefix << text << "\n"; };
  if (options.real_data && !file_exists_here(options.shared_data)) {
    options.message("the shared data folder " + options.shared_data +
                    " is absent: every real graph is skipped (set ROTKIT_SHARED_DATA_DIR or --shared-data)");
  }
  bench::GraphBenchResults results;
  std::string json;
  try {
    results = bench::measure_graph_bench(options);
    json = bench::graph_results_json(results);
    staging.write("graph_results.json", json);
    std::set<std::string> plots;
    if (!args.has("--no-plots")) {
      plots = bench::render_graph_plots(python, scripts_dir, staging.file("graph_results.json"), staging.path(),
                                        work_dir + "/plots.txt", &g_stop, options.message);
    }
    staging.write("graph.md", bench::graph_markdown(results, plots, command));
  } catch (const bench::Interrupted&) {
    progress.clear();
    std::cerr << prefix << "interrupted; no report written\n";
    return kInterruptedExit;
  }
  bench::remove_tree(work_dir);
  staging.commit();
  // The summary on stdout; with --json stdout carries the JSON alone.
  (args.has("--json") ? std::cerr : std::cout) << bench::graph_summary(results);
  if (args.has("--json")) std::cout << json;
  std::fprintf(stderr, "%swrote %s/graph.md (%.0f s)\n", prefix.c_str(), out_dir.c_str(), results.seconds);
  return 0;
}

// The benchmarks of this harness: one entry each (name, one line of help, its
// runner); the usage text and the dispatch read this table.
struct BenchKind {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);
};

const std::vector<BenchKind>& bench_kinds() {
  static const std::vector<BenchKind> kinds = {
      {"accuracy", "estimators against ground truth, statistical limits and peers (report, plots, JSON/CSV)",
       run_accuracy},
      {"scorecard", "the representation scorecard, measured (the project's: docs/scorecard.md)", run_scorecard},
      {"speed", "run the Google Benchmark programs and put their tables in the report", run_speed},
      {"graph", "multiple rotation averaging: every graph method, the Cramer-Rao bound, real graphs, Ceres peer",
       run_graph},
      // A program of its own (bench/registration, linked with PCL and Open3D
      // when found), which `rotkit bench registration` starts (cli/cmd_bench.cpp);
      // listed here so that the usage names every benchmark.
      {"registration", "point-cloud registration (ICP, global) beside PCL and Open3D on the same clouds",
       [](int, char**) -> int {
         throw UsageError("the registration benchmark is the program rotkit_bench_registration: run `rotkit bench "
                          "registration`");
       }},
  };
  return kinds;
}

int run_bench_kind(int argc, char** argv) {
  std::string names, listed, lines;
  const auto& kinds = bench_kinds();
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    names += (i ? "|" : "") + std::string(kinds[i].name);
    listed += (i == 0 ? "" : i + 1 == kinds.size() ? " or " : ", ") + std::string(kinds[i].name);
    std::string name = kinds[i].name;
    name.resize(std::max<std::size_t>(name.size() + 1, 11), ' ');
    lines += "  " + name + kinds[i].summary + "\n";
  }
  const std::string usage = "usage: " + g_name + " " + names + " [options]\n\n" + lines + "\n`" + g_name +
                            " KIND --help` describes each. Reports go to --out DIR, else to a new folder "
                            "./rotkit-bench-YYYYMMDD-HHMMSS; the project's report is replaced only when named "
                            "(--out docs/benchmarks)." +
                            paths_description() + "\n";
  if (argc < 1) throw UsageError("say which benchmark: " + listed);
  const std::string kind = argv[0];
  if (kind == "-h" || kind == "--help") {
    std::cout << usage;
    return 0;
  }
  for (const BenchKind& k : kinds) {
    if (kind == k.name) return k.run(argc - 1, argv + 1);
  }
  throw UsageError("unknown benchmark " + cli_quote(kind) + " (expected " + listed + ")");
}

// As rotkit's main (cli/main.cpp) does for a directly started rotkit-bench:
// a closed standard stream would otherwise become the first file opened.
void hold_closed_standard_streams() {
  for (int fd = 0; fd <= 2; ++fd) {
    if (::fcntl(fd, F_GETFD) != -1 || errno != EBADF) continue;
    const int held = ::open("/dev/null", fd == 0 ? O_WRONLY : O_RDONLY);
    if (held >= 0 && held != fd) {
      ::dup2(held, fd);
      ::close(held);
    }
  }
}

// Exit codes as rotkit's: 0 success, 2 bad input or usage, 1 internal
// failure, 130 interrupted.
int run(int argc, char** argv) {
  try {
    int code = 0;
    try {
      code = run_bench_kind(argc, argv);
    } catch (const std::system_error& e) {
      throw OutputError(e.what());  // the report writers' "PATH: cannot write: <reason>"
    }
    check_stdout();
    return code;
  } catch (const UsageError& e) {
    std::cerr << g_name << ": " << e.what() << " (see " << g_name << " --help)\n";
    return 2;
  } catch (const OutputError& e) {
    std::cerr << g_name << ": " << e.what() << "\n";
    return 2;
  } catch (const InvalidInput& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << g_name << ": out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << g_name << ": internal error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace
}  // namespace cli
}  // namespace rotkit

int main(int argc, char** argv) {
  rotkit::cli::hold_closed_standard_streams();
  if (argc > 0 && std::string(argv[0]) == "rotkit bench") rotkit::cli::g_name = "rotkit bench";
  rotkit::cli::g_paths = rotkit::bench::harness_paths();
  std::streambuf* const original_stdout = std::cout.rdbuf(&rotkit::cli::stdout_buffer());
  const int code = rotkit::cli::run(argc - 1, argv + 1);
  std::cout.flush();
  std::cout.rdbuf(original_stdout);
  return code;
}
