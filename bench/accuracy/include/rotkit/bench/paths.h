// Where the benchmark harness finds what it needs, decided at run time: no
// source-tree path is compiled into rotkit-bench (nor into rotkit).
//
// The harness needs a rotkit checkout for the Python scripts
// (scripts/bench_scipy_peer.py, scripts/bench_plots.py) and the bundled BROAD
// excerpt (data/samples/), the shared data folder beside it
// (../shared/data: BROAD trial 05, trajectories), and the folder of the
// rotkit_bench_* speed programs. Each has a command-line option too; these
// are the defaults.
#pragma once

#include <string>

namespace rotkit {
namespace bench {

/// Settings from the environment ("" when unset): ROTKIT_SOURCE_DIR (the
/// checkout) and ROTKIT_SHARED_DATA_DIR (the shared data folder).
struct PathEnvironment {
  std::string source_dir;
  std::string shared_data_dir;
  static PathEnvironment from_environment();
};

struct HarnessPaths {
  /// The rotkit checkout: $ROTKIT_SOURCE_DIR if set; else the current
  /// directory if it is a checkout; else the nearest folder above the
  /// executable that is one (a build tree inside the checkout, as
  /// <checkout>/build/bench/rotkit-bench). "" when none is found. A checkout
  /// is a folder with scripts/bench_scipy_peer.py.
  std::string checkout;
  /// $ROTKIT_SHARED_DATA_DIR if set, else <checkout>/../shared/data (without a
  /// checkout ../shared/data from the current directory). May not exist: what
  /// is absent is skipped with a message.
  std::string shared_data;
  /// The folder of the executable (where the rotkit_bench_* programs are
  /// built); "" when unknown.
  std::string executable_dir;

  /// <checkout>/scripts, or "" without a checkout.
  std::string scripts_dir() const;
  /// <shared>/broad/05_..._B.csv.gz if present, else the checkout's
  /// data/samples/broad_trial05_excerpt.csv if present, else the former (the
  /// skip message names it).
  std::string broad_file() const;
  /// <shared>/broad/05_..._B.csv.gz, the full trial of the project's report
  /// (broad_file() differs from it when the bundled excerpt stands in).
  std::string full_broad_file() const;
  /// <shared>/trajectories.
  std::string trajectory_dir() const;
};

/// The paths of a harness run in `cwd` from the executable `executable`
/// (an absolute path), with `env`. Pure apart from looking at the files.
HarnessPaths locate_harness_paths(const std::string& cwd, const std::string& executable, const PathEnvironment& env);

/// locate_harness_paths for this process: getcwd(), /proc/self/exe, getenv.
HarnessPaths harness_paths();

/// Whether `dir` is a rotkit checkout (has scripts/bench_scipy_peer.py).
bool is_checkout(const std::string& dir);

}  // namespace bench
}  // namespace rotkit
