// Writers of the benchmark report: raw records as JSON and CSV, Markdown
// tables, the machine description, and the staging directory that keeps an
// interrupted run from leaving a half-written report.
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "rotkit/bench/sweep.h"

namespace rotkit {
namespace bench {

/// printf of one number (`format` has one double conversion), for the report's tables.
std::string fmt(const char* format, double v);

/// JSON number (%.10g), `null` for NaN/Inf.
std::string json_number(double v);
std::string json_number(const std::optional<double>& v);
std::string json_string(const std::string& s);

/// One JSON object per record: task, sweep, method, peer, peer_of, noise,
/// sigma_deg, noise_sigma, n, outlier_fraction, trials, failures,
/// rms_error_deg, mean_error_deg, median_error_deg, p95_error_deg,
/// max_error_deg, limit_deg (null where none), ratio (null where none),
/// seconds_per_solve.
std::string record_json(const Record& r);
/// A JSON array of record_json, one per line.
std::string records_json(const std::vector<Record>& records);
/// The same fields as CSV with a header line (empty cells for null).
std::string records_csv(const std::vector<Record>& records);

/// Where and when a report was made: UTC date, CPU model (/proc/cpuinfo),
/// logical CPUs (nproc), kernel (uname), compiler.
struct MachineInfo {
  std::string date_utc;
  std::string cpu_model;
  int cpus = 0;
  std::string kernel;
  std::string compiler;
};
MachineInfo machine_info();
std::string machine_markdown(const MachineInfo& m);
std::string machine_json(const MachineInfo& m);

/// A Markdown table of one sweep: one row per method (and one for the limit
/// where the sweep has one), one column per swept value; `value` is "rms",
/// "ratio", "median", "p95", "seconds" (the whole call) or
/// "seconds_rotation_only" (methods without that time left out; "" when none
/// has it). The RMS table's first row gives the trials of each column (those
/// of rotkit's methods); a cell of a method measured on another number of
/// trials says "(T trials)".
std::string sweep_table(const std::vector<Record>& records, Task task, const std::string& sweep, NoiseKind noise,
                        const std::string& value);

std::string breakdown_table(const std::vector<Breakdown>& breakdowns);

/// Creates `path` and its missing parents (as mkdir -p) and returns the
/// folders it created, outermost first. Throws std::system_error
/// "PATH: cannot write: <reason>" when a folder cannot be made (and removes
/// the ones it made).
std::vector<std::string> make_dirs(const std::string& path);
/// Removes folders that make_dirs created, innermost first, where empty.
void remove_created_dirs(const std::vector<std::string>& created);

/// Files are written into a fresh staging directory beside `out_dir`
/// (OUT/.staging-PID) and moved into `out_dir` only by commit(); a staging
/// directory that is destroyed without commit() is removed with everything
/// in it, `out_dir` is untouched, and the folders the constructor created for
/// it are removed again. Errors are std::system_error "PATH: cannot write:
/// <reason>".
class StagingDir {
 public:
  explicit StagingDir(const std::string& out_dir);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  /// Writes a whole file into the staging directory; throws on failure.
  void write(const std::string& name, const std::string& text) const;
  /// Moves every file of the staging directory into out_dir (rename, each
  /// atomic), report.md last, and removes the staging directory.
  void commit();

 private:
  std::string out_dir_;
  std::string path_;
  std::vector<std::string> created_dirs_;
  bool committed_ = false;
};

/// Rebuilds OUT/report.md from the section files present in OUT (summary.md
/// first, then accuracy.md, real_data.md, speed.md), atomically (temp file +
/// rename), linking the scorecard at `scorecard_path` (relative to OUT) where
/// that exists, else OUT/scorecard.md where that exists, else none. Returns
/// the path written.
std::string assemble_report(const std::string& out_dir, const std::string& scorecard_path);

/// Runs `/bin/sh -c command` and returns its std::system-style status. Unlike
/// std::system it does not ignore SIGINT in the caller: while it waits it
/// polls `stop` (set by the caller's SIGINT handler) and, when it is set,
/// terminates the child and returns -1.
int run_shell(const std::string& command, const std::atomic<bool>* stop);

std::string read_text_file(const std::string& path);
bool file_exists(const std::string& path);
/// Recursively removes a directory (used for staging directories only).
void remove_tree(const std::string& path);

}  // namespace bench
}  // namespace rotkit
