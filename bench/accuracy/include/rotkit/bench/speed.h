// `rotkit bench speed`: runs the Google Benchmark programs of the modules
// (rotkit_bench_core, rotkit_bench_average*, rotkit_bench_estimate*; each
// times the rotkit function and its peer in the same run and prints the
// ratio) and turns their output into a section of the report.
#pragma once

#include <atomic>
#include <string>
#include <vector>

namespace rotkit {
namespace bench {

/// Executables named rotkit_bench_* (not this library) in `dir`, sorted.
std::vector<std::string> find_speed_programs(const std::string& dir);

/// Whether a program links Google Benchmark (and takes its --benchmark_* flags).
bool is_google_benchmark(const std::string& program);

struct SpeedRun {
  std::string program;       ///< file name
  int exit_code = 0;
  bool google_benchmark = false;  ///< is_google_benchmark(program)
  std::string console;       ///< its console table (stdout)
  std::string json;          ///< --benchmark_out JSON (may be empty)
};

/// Runs each program: Google Benchmark ones with `extra_args` (e.g.
/// --benchmark_min_time=0.05) and a JSON copy, plain programs as they are,
/// writing its JSON output into `work_dir`. Throws Interrupted when `stop`
/// is set or a program dies of SIGINT.
std::vector<SpeedRun> run_speed_programs(const std::vector<std::string>& programs, const std::string& extra_args,
                                         const std::string& work_dir, const std::atomic<bool>* stop);

/// The report section. A Google Benchmark program's JSON becomes a markdown
/// table: each "rotkit/<op>" beside every "<peer>/<op>" of the run (median
/// and spread of the repetitions, peer / rotkit), with the program's own
/// statement of its timing state (the "rotkit_timing" context string, set
/// by benchmark::AddCustomContext; a missing one is said); one without JSON
/// is reported as such (its console is kept in speed_<program>.txt, never
/// pasted). A plain program's console is kept as it printed it (its own
/// tables), flagged when it does not say whether its figures are warm or cold.
std::string speed_markdown(const std::vector<SpeedRun>& runs, const std::string& machine_line,
                           const std::string& searched_dir);

}  // namespace bench
}  // namespace rotkit
