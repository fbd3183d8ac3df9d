// scipy as an out-of-process peer: Rotation.mean (the quaternion-eigen mean,
// Markley et al. 2007) and Rotation.align_vectors (Kabsch / Wahba's SVD),
// run by scripts/bench_scipy_peer.py with Debian's /usr/bin/python3.
//
// During the sweep, collect() stores the first `max_trials` problems of every
// Gaussian-noise cell with at most `max_n` samples (raw float64 to a file in
// `work_dir`) and solves the same problem with the rotkit method scipy is
// compared with (quat-eigen, kabsch, svd), timed. run() calls the script once
// for all problems and turns its answers into records and comparison rows.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "rotkit/bench/sweep.h"

namespace rotkit {
namespace bench {

struct PeerComparison {
  Cell cell;
  std::string rotkit_method;
  std::string peer_method;
  int trials = 0;
  double rotkit_rms_deg = 0;
  double peer_rms_deg = 0;
  /// max over trials of the angle between scipy's and rotkit's estimates.
  double max_disagreement_deg = 0;
  double rotkit_seconds = 0;  ///< per solve
  double peer_seconds = 0;    ///< per solve, inside Python (perf_counter around the call)
};

class ScipyPeer {
 public:
  ScipyPeer(std::string work_dir, int max_trials, std::size_t max_n);
  ~ScipyPeer();
  ScipyPeer(const ScipyPeer&) = delete;
  ScipyPeer& operator=(const ScipyPeer&) = delete;

  void collect(const Cell& cell, int trial, const Problem& problem);
  std::size_t problems() const { return problems_.size(); }

  /// Runs `python script work_dir`. On success fills records and
  /// comparisons and returns true; otherwise sets `message` (e.g. "scipy is
  /// not installed") and returns false. Throws Interrupted if `stop` is set.
  bool run(const std::string& python, const std::string& script, std::vector<Record>* records,
           std::vector<PeerComparison>* comparisons, std::string* message, const std::atomic<bool>* stop);

  /// Whether `python` can import scipy.spatial.transform (false: message set).
  static bool available(const std::string& python, std::string* message);

 private:
  struct Entry {
    std::size_t cell_index = 0;
    Eigen::Quaterniond truth;
    Eigen::Quaterniond rotkit_estimate;
    double rotkit_seconds = 0;
    double limit_rad = 0;
  };
  std::string work_dir_;
  int max_trials_;
  std::size_t max_n_;
  std::FILE* data_ = nullptr;
  std::FILE* manifest_ = nullptr;
  std::size_t offset_ = 0;  // in doubles
  std::vector<Cell> cells_;
  std::vector<Entry> problems_;
};

/// Whether a std::system() status means the child died of SIGINT (which
/// std::system keeps from reaching the caller) or exited with status 130.
bool child_interrupted(int status);
std::string default_python();

}  // namespace bench
}  // namespace rotkit
