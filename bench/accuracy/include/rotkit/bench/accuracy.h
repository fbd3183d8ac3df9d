// `rotkit bench accuracy` as two layers: measure_accuracy() runs the sweep
// over the grid, the scipy peer and the real-data checks and returns plain
// data (records, breakdown points, peer comparisons); the render functions
// turn that data into accuracy.md, real_data.md, results.json and the plots.
#pragma once

#include <atomic>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "rotkit/bench/real_data.h"
#include "rotkit/bench/report.h"
#include "rotkit/bench/scipy_peer.h"
#include "rotkit/bench/summary.h"
#include "rotkit/bench/sweep.h"

namespace rotkit {
namespace bench {

struct AccuracyOptions {
  bool quick = false;
  /// Subset of "average", "fit", "wahba".
  std::set<std::string> tasks = {"average", "fit", "wahba"};
  /// Leave out cells with more samples than this (0: none left out).
  std::size_t max_n = 0;
  /// Override the trial count of every cell (0: the grid's).
  int trials = 0;
  bool scipy = true;
  std::string python = "/usr/bin/python3";
  std::string scripts_dir;       ///< bench_scipy_peer.py is here
  bool real_data = true;
  std::string broad_file;        ///< BROAD CSV (skipped with a message when absent)
  /// Said in the summary and atop the BROAD section when set (e.g. that the
  /// bundled excerpt stands in for the absent full trial).
  std::string broad_note;
  std::string trajectory_dir;    ///< TUM / EuRoC trajectories
  std::string work_dir;          ///< scratch folder for the scipy peer's files (exists)
  /// SIGINT flag and progress bar of the sweep (RunOptions::on_problem is set here).
  RunOptions run;
  /// Called with every message for the user (scipy missing, data skipped, ...).
  std::function<void(const std::string&)> message;
};

/// The cells of the grid the options select, in run order.
std::vector<Cell> accuracy_grid(const AccuracyOptions& options);

struct AccuracyResults {
  bool quick = false;
  MachineInfo machine;
  double seconds = 0;            ///< wall time of the measuring
  std::vector<Cell> grid;
  std::vector<Record> records;
  std::vector<Breakdown> breakdowns;
  std::vector<PeerComparison> scipy;
  std::string scipy_message;     ///< why the scipy peer did not run ("" when it did)
  std::vector<RealDataSection> real_data;  ///< BROAD, trajectories; empty when not run
  /// What was skipped or replaced (scipy, real data), one line each, for the summary.
  std::vector<std::string> skipped;
  /// recommend(records, breakdowns).
  std::vector<Recommendation> recommendations;
};

/// Runs everything the options select; every cell's peers see the same
/// trials as rotkit's methods (the scipy peer included, up to N = 1e4). Throws Interrupted when
/// options.run.stop is set.
AccuracyResults measure_accuracy(const AccuracyOptions& options);

/// accuracy.md: the method, per task and sweep the RMS, error/limit and time
/// tables (with the plots named in `plots` that exist), breakdown points and
/// the scipy comparison.
std::string accuracy_markdown(const AccuracyResults& results, const std::set<std::string>& plots);
/// real_data.md.
std::string real_data_markdown(const AccuracyResults& results);
/// results.json: generator, machine, seconds, records, breakdown, scipy, real data.
std::string accuracy_results_json(const AccuracyResults& results);
/// The scipy comparison table ("" when there is none).
std::string scipy_table(const std::vector<PeerComparison>& rows);

/// Runs `python scripts_dir/bench_plots.py results_json out_dir` (log in
/// `log_file`) and returns the names of the PNG files it wrote into out_dir.
/// A failure of the script is reported through `message` and gives no plots;
/// throws Interrupted when `stop` is set or the script dies of SIGINT.
std::set<std::string> render_accuracy_plots(const std::string& python, const std::string& scripts_dir,
                                            const std::string& results_json, const std::string& out_dir,
                                            const std::string& log_file, const std::atomic<bool>* stop,
                                            const std::function<void(const std::string&)>& message);

/// What render_accuracy_plots and the graph bench's plots share: runs
/// `python script results_json out_dir > log_file 2>&1` and returns the .png
/// names the script printed that exist in out_dir; a failing script is
/// reported through `message` ("plots skipped: " + its output) and gives the
/// plots it did write; throws Interrupted when `stop` is set or the script
/// dies of SIGINT.
std::set<std::string> run_plot_script(const std::string& python, const std::string& script,
                                      const std::string& results_json, const std::string& out_dir,
                                      const std::string& log_file, const std::atomic<bool>* stop,
                                      const std::function<void(const std::string&)>& message);

}  // namespace bench
}  // namespace rotkit
