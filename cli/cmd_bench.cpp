// rotkit bench accuracy|scorecard|speed: the generated benchmark report.
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "rotkit/bench/real_data.h"
#include "rotkit/bench/report.h"
#include "rotkit/bench/scipy_peer.h"
#include "rotkit/bench/scorecard.h"
#include "rotkit/bench/speed.h"
#include "rotkit/bench/sweep.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace cli {

namespace {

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

void readable_directory(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw InvalidInput(cli_printable(path) + ": cannot read: " + std::strerror(errno));
  }
  if (!S_ISDIR(st.st_mode)) throw InvalidInput(cli_printable(path) + ": cannot read: " + std::strerror(ENOTDIR));
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

const std::vector<OptionSpec> kAccuracyOptions = {
    {"--quick", "", "a small grid: finishes in under a minute", ""},
    {"--json", "", "print the records as a JSON array on stdout (files only with an explicit --out)", ""},
    {"--out", "DIR", "write report.md, accuracy.md, real_data.md, results.json/csv and the plots here",
     "docs/benchmarks"},
    {"--tasks", "LIST", "comma-separated subset of average,fit,wahba", "average,fit,wahba"},
    {"--max-n", "N", "leave out cells with more samples than N", ""},
    {"--trials", "T", "override the number of trials of every cell", ""},
    {"--no-scipy", "", "do not run the scipy peer", ""},
    {"--no-real-data", "", "leave out BROAD and the trajectories", ""},
    {"--no-plots", "", "do not run scripts/bench_plots.py", ""},
    {"--no-progress", "", "no progress bar on stderr", ""},
    {"--python", "PATH", "the Python with scipy and matplotlib", "/usr/bin/python3"},
    {"--scripts-dir", "DIR", "where bench_scipy_peer.py and bench_plots.py are", "the source tree's scripts/"},
    {"--broad", "FILE", "BROAD CSV (default ../shared/data/broad trial 05, else data/samples/ excerpt)", ""},
    {"--trajectories", "DIR", "TUM/EuRoC trajectories (default ../shared/data/trajectories)", ""},
};

const std::vector<OptionSpec> kScorecardOptions = {
    {"--quick", "", "fewer repetitions and 10^5 compositions (seconds instead of a minute)", ""},
    {"--json", "", "print the measured numbers as JSON on stdout", ""},
    {"--out", "FILE", "the generated scorecard (written atomically; '-' for stdout)", "docs/scorecard.md"},
    {"--report-dir", "DIR", "rebuild DIR/report.md (it links the scorecard) and write DIR/scorecard.json",
     "docs/benchmarks"},
};

const std::vector<OptionSpec> kSpeedOptions = {
    {"--bench-dir", "DIR", "where the rotkit_bench_* programs are", "<build>/bench next to this rotkit binary"},
    {"--out", "DIR", "write speed.md and speed_<program>.json here and rebuild report.md", "docs/benchmarks"},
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
    "SIGINT stops the run without writing anything (exit 130).";

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::string peers_table(const std::vector<bench::PeerComparison>& rows) {
  if (rows.empty()) return "";
  std::ostringstream o;
  o << "| task | sweep | sigma (deg) | N | trials | rotkit method | rotkit RMS (deg) | scipy RMS (deg) | max "
       "disagreement (deg) | rotkit s/solve | scipy s/solve | scipy / rotkit time |\n"
       "|---|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    o << "| " << bench::to_string(r.cell.task) << " | " << r.cell.sweep << " | " << fmt("%g", r.cell.sigma_deg) << " | "
      << r.cell.n << " | " << r.trials << " | " << r.rotkit_method << " | " << fmt("%.4g", r.rotkit_rms_deg) << " | "
      << fmt("%.4g", r.peer_rms_deg) << " | " << fmt("%.1e", r.max_disagreement_deg) << " | "
      << fmt("%.2e", r.rotkit_seconds) << " | " << fmt("%.2e", r.peer_seconds) << " | "
      << fmt("%.1f", r.peer_seconds / r.rotkit_seconds) << " |\n";
  }
  return o.str();
}

std::string task_title(bench::Task t) {
  switch (t) {
    case bench::Task::average: return "Single rotation averaging";
    case bench::Task::fit: return "Point-set rotation fitting (target = R source + t)";
    case bench::Task::wahba: return "Wahba's problem (vector observations)";
  }
  return "";
}

std::string sweep_title(const std::string& sweep) {
  if (sweep == "noise") return "error vs noise";
  if (sweep == "n") return "error vs N";
  return "error vs outlier fraction";
}

std::string accuracy_markdown(const std::vector<bench::Record>& records, const std::vector<bench::Breakdown>& breakdowns,
                              const std::vector<bench::PeerComparison>& peers, const std::string& scipy_message,
                              const std::set<std::string>& plots, bool quick, double seconds,
                              const bench::MachineInfo& machine, const std::vector<bench::Cell>& grid) {
  std::ostringstream md;
  md << "## Accuracy\n\nGenerated by `rotkit bench accuracy" << (quick ? " --quick" : "") << "` in "
     << fmt("%.0f", seconds) << " s (" << grid.size() << " cells, " << records.size() << " records). "
     << bench::machine_markdown(machine) << "\n"
     << "Each cell draws seeded trials (the same problems for every method); the error of a trial is the geodesic "
        "angle |log(R_true^T R_est)|. RMS, median and 95th percentile are over the trials. The limit is computed "
        "per trial and combined as the root mean square over the trials:\n\n"
        "- averaging, isotropic Gaussian tangent noise (sigma per axis): sqrt(3) sigma / sqrt(N) (first-order "
        "Cramer-Rao bound);\n"
        "- averaging, heavy-tailed noise (multivariate Student t, 3 degrees of freedom, scale sigma): "
        "sqrt(3 (nu + 5) / (nu + 3)) sigma / sqrt(N) = 2 sigma / sqrt(N); bounded-angle noise has no regular CRB "
        "(no limit);\n"
        "- point sets (source uniform in [-1, 1]^3, RMS radius 1, coordinate noise s = sigma in radians, "
        "translation estimated): the Cramer-Rao bound s sqrt(trace(H^-1)), H = sum (|c_i|^2 I - c_i c_i^T) over the "
        "centered source points;\n"
        "- Wahba (one sensor, tangential noise sigma, QUEST model): sqrt(trace P), P = (sum sigma^-2 (I - b_i b_i^T))^-1 "
        "(Shuster and Oh 1981);\n"
        "- with outliers, the limit of the inliers alone (an oracle that knows them).\n\n"
        "Robust means use the loss scale 2 sqrt(3) sigma (twice an inlier's RMS residual; sigma known to the "
        "benchmark). The outlier-robust fits use the same knowledge: RANSAC (OpenGV sample consensus, then Kabsch / "
        "q-method on the inliers) with the inlier threshold 3x an inlier's RMS residual (sqrt(3) s for points, "
        "sqrt(2) sigma for directions), Ceres with a Cauchy loss of scale 2x that, started from the least-squares fit. "
        "Times are the median over the trials of one solve, on a shared machine. The breakdown point is the smallest outlier fraction swept at which the median error exceeds "
        "10x the limit. Peers marked `peer` implement the same estimator: eigen-umeyama and opengv-threept_arun "
        "(Kabsch), opengv-rotationOnly (Arun's SVD on centered bearing vectors: not exactly Wahba's estimator), "
        "scipy-mean (quaternion-eigen), scipy-align_vectors (Kabsch / SVD). Ceres' rotation.h conversions are "
        "timed and checked near pi in the [scorecard](../scorecard.md). Raw results: [results.json](results.json), "
        "[results.csv](results.csv).\n\n";
  if (plots.count("headline.png")) md << "![headline](headline.png)\n\n";
  for (bench::Task task : {bench::Task::average, bench::Task::fit, bench::Task::wahba}) {
    bool any = false;
    for (const auto& r : records) any = any || r.task == task;
    if (!any) continue;
    md << "### " << task_title(task) << "\n\n";
    for (bench::NoiseKind noise : {bench::NoiseKind::gaussian, bench::NoiseKind::bounded, bench::NoiseKind::heavy}) {
      for (const std::string sweep : {"noise", "n", "outliers"}) {
        const std::string rms = bench::sweep_table(records, task, sweep, noise, "rms");
        if (rms.empty()) continue;
        md << "#### " << sweep_title(sweep) << ", " << bench::to_string(noise) << " noise";
        for (const auto& c : grid) {
          if (c.task == task && c.sweep == sweep && c.noise == noise) {
            md << (sweep == "noise" ? " (N = " + std::to_string(c.n) + ")"
                                    : " (sigma = " + fmt("%g", c.sigma_deg) + " deg" +
                                          (sweep == "n" ? ")" : ", N = " + std::to_string(c.n) + ")"));
            break;
          }
        }
        md << "\n\n";
        const std::string plot = std::string(bench::to_string(task)) + "_" + sweep + "_" + bench::to_string(noise) + ".png";
        if (plots.count(plot)) md << "![" << plot << "](" << plot << ")\n\n";
        md << "RMS error (deg):\n\n" << rms << "\n";
        const std::string ratio = bench::sweep_table(records, task, sweep, noise, "ratio");
        bool has_ratio = ratio.find("| - |") != std::string::npos || true;
        (void)has_ratio;
        bool any_limit = false;
        for (const auto& r : records) {
          any_limit = any_limit || (r.task == task && r.sweep == sweep && r.noise == noise && r.limit_deg);
        }
        if (any_limit) md << "Error / limit:\n\n" << ratio << "\n";
        md << "Seconds per solve:\n\n" << bench::sweep_table(records, task, sweep, noise, "seconds") << "\n";
      }
    }
    std::vector<bench::Breakdown> own;
    for (const auto& b : breakdowns) {
      if (b.task == task) own.push_back(b);
    }
    if (!own.empty()) md << "Breakdown points (median error > 10x limit):\n\n" << bench::breakdown_table(own) << "\n";
  }
  md << "### scipy in the same run\n\n";
  if (!scipy_message.empty()) md << scipy_message << "\n\n";
  md << peers_table(peers) << "\n";
  return md.str();
}

int run_accuracy(int argc, char** argv) {
  const Args args(argc, argv, kAccuracyOptions, 0);
  if (args.help()) {
    print_help(std::cout, "rotkit bench accuracy [--quick] [--json] [--out DIR] [options]", kAccuracyDescription,
               kAccuracyOptions);
    return 0;
  }
  const bool quick = args.has("--quick");
  const bool json = args.has("--json");
  const bool write_files = !json || args.has("--out");
  const std::string out_dir = args.get("--out");
  const std::string python = args.get("--python");
  const std::string scripts = args.has("--scripts-dir") ? args.get("--scripts-dir") : bench::default_scripts_dir();
  std::set<std::string> tasks;
  for (const std::string& t : split(args.get("--tasks"))) {
    if (t != "average" && t != "fit" && t != "wahba") throw UsageError("--tasks: unknown task " + cli_quote(t));
    tasks.insert(t);
  }
  if (tasks.empty()) throw UsageError("--tasks needs at least one of average,fit,wahba");
  long long max_n = -1;
  if (args.has("--max-n")) max_n = args.get_int_in("--max-n", 1, std::numeric_limits<long long>::max());
  long long trials = -1;
  // Cell.trials is an int: no wrap-around.
  if (args.has("--trials")) trials = args.get_int_in("--trials", 1, 1000000);
  // Files the user named must be there; the defaults are skipped with a
  // message when absent.
  if (args.has("--broad")) readable_input(args.get("--broad"));
  if (args.has("--trajectories")) readable_directory(args.get("--trajectories"));
  if (args.has("--scripts-dir")) readable_directory(args.get("--scripts-dir"));

  std::vector<bench::Cell> grid;
  for (bench::Cell c : bench::default_grid(quick)) {
    if (!tasks.count(bench::to_string(c.task))) continue;
    if (max_n > 0 && c.n > static_cast<std::size_t>(max_n)) continue;
    if (trials > 0) c.trials = static_cast<int>(trials);
    grid.push_back(c);
  }
  const std::vector<bench::Method> methods = bench::default_methods();
  std::size_t total = 0;
  for (const auto& c : grid) total += bench::work_units(c, methods);

  InterruptGuard guard;
  const auto t0 = std::chrono::steady_clock::now();
  const bench::MachineInfo machine = bench::machine_info();
  // Everything is written into the staging directory first; only a complete
  // run moves it into place.
  std::unique_ptr<bench::StagingDir> staging;
  std::string work_dir;
  std::string temp_work;
  if (write_files) {
    staging = std::make_unique<bench::StagingDir>(out_dir);
    work_dir = staging->path() + "/.work";
  } else {
    char tmpl[] = "/tmp/rotkit-bench-XXXXXX";
    if (!::mkdtemp(tmpl)) throw std::runtime_error("cannot create a temporary directory");
    temp_work = tmpl;
    work_dir = temp_work + "/.work";
  }
  struct TempCleanup {
    std::string dir;
    ~TempCleanup() {
      if (!dir.empty()) bench::remove_tree(dir);
    }
  } temp_cleanup{temp_work};
  bench::make_dirs(work_dir);  // inside the staging (or temporary) directory: removed with it

  const bool use_scipy = !args.has("--no-scipy");
  bench::ScipyPeer scipy(work_dir, quick ? 5 : 20, 10000);
  ProgressBar progress(!args.has("--no-progress"));
  bench::RunOptions run_options;
  run_options.stop = &g_stop;
  run_options.progress = [&](std::size_t done, std::size_t all, const std::string& what) {
    progress.update(done, all, what);
  };
  if (use_scipy) {
    run_options.on_problem = [&](const bench::Cell& c, int trial, const bench::Problem& p) { scipy.collect(c, trial, p); };
  }

  std::vector<bench::Record> records;
  std::vector<bench::PeerComparison> peers;
  std::string scipy_message;
  std::vector<bench::RealDataSection> real;
  try {
    std::size_t done = 0;
    for (const auto& cell : grid) {
      for (auto& r : bench::run_cell(cell, methods, run_options, &done, total)) records.push_back(std::move(r));
    }
    if (use_scipy) {
      std::fprintf(stderr, "rotkit bench accuracy: running the scipy peer on %zu problems\n", scipy.problems());
      if (!scipy.run(python, scripts + "/bench_scipy_peer.py", &records, &peers, &scipy_message, &g_stop)) {
        std::fprintf(stderr, "rotkit bench accuracy: %s\n", scipy_message.c_str());
      }
    } else {
      scipy_message = "scipy peer not run (--no-scipy).";
    }
    if (g_stop.load()) throw bench::Interrupted{};
    if (!args.has("--no-real-data")) {
      real.push_back(bench::broad_section(args.has("--broad") ? args.get("--broad") : bench::default_broad_path()));
      if (g_stop.load()) throw bench::Interrupted{};
      real.push_back(bench::trajectory_section(args.has("--trajectories") ? args.get("--trajectories")
                                                                           : bench::default_trajectory_dir()));
      for (const auto& s : real) {
        for (const auto& m : s.messages) std::fprintf(stderr, "rotkit bench accuracy: %s\n", m.c_str());
      }
    }
    if (g_stop.load()) throw bench::Interrupted{};
  } catch (const bench::Interrupted&) {
    progress.clear();
    std::cerr << "rotkit bench accuracy: interrupted; no report written\n";
    return kInterruptedExit;
  }
  const std::vector<bench::Breakdown> breakdowns = bench::breakdown_points(records);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (write_files) {
    std::ostringstream js;
    js << "{\"generator\": \"rotkit bench accuracy" << (quick ? " --quick" : "") << "\", \"machine\": "
       << bench::machine_json(machine) << ", \"seconds\": " << bench::json_number(seconds) << ",\n\"records\": "
       << bench::records_json(records) << ", \"breakdown\": [";
    for (std::size_t i = 0; i < breakdowns.size(); ++i) {
      js << (i ? ", " : "") << "{\"task\": " << bench::json_string(bench::to_string(breakdowns[i].task))
         << ", \"method\": " << bench::json_string(breakdowns[i].method)
         << ", \"fraction\": " << bench::json_number(breakdowns[i].fraction)
         << ", \"largest_swept\": " << bench::json_number(breakdowns[i].largest_swept) << "}";
    }
    js << "],\n\"scipy\": [";
    for (std::size_t i = 0; i < peers.size(); ++i) {
      const auto& p = peers[i];
      js << (i ? ", " : "") << "{\"task\": " << bench::json_string(bench::to_string(p.cell.task))
         << ", \"sweep\": " << bench::json_string(p.cell.sweep) << ", \"sigma_deg\": " << bench::json_number(p.cell.sigma_deg)
         << ", \"n\": " << p.cell.n << ", \"trials\": " << p.trials << ", \"rotkit_method\": " << bench::json_string(p.rotkit_method)
         << ", \"rotkit_rms_deg\": " << bench::json_number(p.rotkit_rms_deg)
         << ", \"scipy_rms_deg\": " << bench::json_number(p.peer_rms_deg)
         << ", \"max_disagreement_deg\": " << bench::json_number(p.max_disagreement_deg)
         << ", \"rotkit_seconds\": " << bench::json_number(p.rotkit_seconds)
         << ", \"scipy_seconds\": " << bench::json_number(p.peer_seconds) << "}";
    }
    js << "],\n\"real_data\": {\"broad\": " << (real.size() > 0 ? real[0].json : "null")
       << ", \"trajectories\": " << (real.size() > 1 ? real[1].json : "null") << "}}\n";
    staging->write("results.json", js.str());
    staging->write("results.csv", bench::records_csv(records));

    std::set<std::string> plots;
    if (!args.has("--no-plots")) {
      const std::string cmd = shell_quote(python) + " " + shell_quote(scripts + "/bench_plots.py") + " " +
                              shell_quote(staging->file("results.json")) + " " + shell_quote(staging->path()) +
                              " > " + shell_quote(work_dir + "/plots.txt") + " 2>&1";
      const int status = bench::run_shell(cmd, &g_stop);
      if (g_stop.load() || bench::child_interrupted(status)) {
        std::cerr << "rotkit bench accuracy: interrupted; no report written\n";
        return kInterruptedExit;
      }
      if (status != 0) {
        std::cerr << "rotkit bench accuracy: plots skipped: " << bench::read_text_file(work_dir + "/plots.txt");
      }
      std::istringstream names(bench::read_text_file(work_dir + "/plots.txt"));
      std::string name;
      while (std::getline(names, name)) {
        if (name.size() > 4 && name.substr(name.size() - 4) == ".png" && bench::file_exists(staging->file(name))) {
          plots.insert(name);
        }
      }
    }
    staging->write("accuracy.md",
                   accuracy_markdown(records, breakdowns, peers, scipy_message, plots, quick, seconds, machine, grid));
    std::ostringstream real_md;
    real_md << "## Real data\n\nGenerated by `rotkit bench accuracy`. " << bench::machine_markdown(machine) << "\n";
    if (real.empty()) real_md << "Not run (--no-real-data).\n";
    for (const auto& s : real) real_md << s.markdown << "\n";
    staging->write("real_data.md", real_md.str());
    bench::remove_tree(work_dir);
    staging->commit();
    const std::string report = bench::assemble_report(out_dir, "../scorecard.md");
    std::fprintf(stderr, "rotkit bench accuracy: wrote %s (%zu records, %.0f s)\n", report.c_str(), records.size(),
                 seconds);
  }
  if (json) std::cout << bench::records_json(records);
  return 0;
}

int run_scorecard(int argc, char** argv) {
  const Args args(argc, argv, kScorecardOptions, 0);
  if (args.help()) {
    print_help(std::cout, "rotkit bench scorecard [--quick] [--json] [--out FILE]",
               "Measures the representation scorecard of the seed lecture notes (storage, ns per operation, drift\n"
               "after 10^6 compositions, interpolation uniformity, averaging error, singularities) and writes it as\n"
               "Markdown.",
               kScorecardOptions);
    return 0;
  }
  const std::string out = args.get("--out");
  const bool write_files = !args.has("--json") || args.has("--out");
  const std::string report_dir = write_files && out != "-" ? args.get("--report-dir") : std::string();
  const bool write_report = !report_dir.empty() && report_dir != "-";
  // The scorecard file is opened before the minute of measuring and the
  // report folder checked, so that an output that cannot be written fails at
  // once; the folder itself is made only after measuring, so that an
  // interrupted run leaves none. The scorecard and its JSON appear together
  // (OutputSet); the report is rebuilt after them.
  if (write_report) check_can_make_dir(report_dir);
  OutputSet outputs;
  AtomicOutput* markdown = write_files ? &outputs.add(out) : nullptr;
  const bench::Scorecard card = bench::measure_scorecard(args.has("--quick"));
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
  if (markdown) markdown->stream() << card.markdown;
  if (json) json->stream() << card.json;
  outputs.commit();
  created_guard.committed = true;
  if (write_report) bench::assemble_report(report_dir, "../scorecard.md");
  if (write_files && out != "-") std::fprintf(stderr, "rotkit bench scorecard: wrote %s\n", out.c_str());
  if (args.has("--json")) std::cout << card.json;
  return 0;
}

int run_speed(int argc, char** argv) {
  const Args args(argc, argv, kSpeedOptions, 0);
  if (args.help()) {
    print_help(std::cout, "rotkit bench speed [--bench-dir DIR] [--out DIR]",
               "Runs the Google Benchmark programs (rotkit_bench_*: core, averaging, fitting; each with its peer in\n"
               "the same run and the ratio) and writes their tables into the report.",
               kSpeedOptions);
    return 0;
  }
  const std::string dir = args.has("--bench-dir") ? args.get("--bench-dir") : bench::default_speed_dir();
  const std::string out_dir = args.get("--out");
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
    std::cerr << "rotkit bench speed: interrupted; no report written\n";
    return kInterruptedExit;
  }
  staging.write("speed.md", bench::speed_markdown(runs, bench::machine_markdown(bench::machine_info()), dir));
  staging.commit();
  bench::assemble_report(out_dir, "../scorecard.md");
  std::fprintf(stderr, "rotkit bench speed: wrote %s/speed.md (%zu programs)\n", out_dir.c_str(), runs.size());
  for (const auto& r : runs) {
    if (r.exit_code != 0) return 1;
  }
  return 0;
}

int run_bench_kind(int argc, char** argv) {
  const std::string usage =
      "usage: rotkit bench accuracy|scorecard|speed [options]\n\n"
      "  accuracy   estimators against ground truth, statistical limits and peers (report, plots, JSON/CSV)\n"
      "  scorecard  the representation scorecard, measured (docs/scorecard.md)\n"
      "  speed      run the Google Benchmark programs and put their tables in the report\n\n"
      "`rotkit bench KIND --help` describes each.\n";
  if (argc < 1) throw UsageError("say which benchmark: accuracy, scorecard or speed");
  const std::string kind = argv[0];
  if (kind == "-h" || kind == "--help") {
    std::cout << usage;
    return 0;
  }
  if (kind == "accuracy") return run_accuracy(argc - 1, argv + 1);
  if (kind == "scorecard") return run_scorecard(argc - 1, argv + 1);
  if (kind == "speed") return run_speed(argc - 1, argv + 1);
  throw UsageError("unknown benchmark " + cli_quote(kind) + " (expected accuracy, scorecard or speed)");
}

}  // namespace

int run_bench(int argc, char** argv) {
  try {
    return run_bench_kind(argc, argv);
  } catch (const std::system_error& e) {
    // The report writers' "PATH: cannot write: <reason>".
    throw OutputError(e.what());
  }
}

}  // namespace cli
}  // namespace rotkit
