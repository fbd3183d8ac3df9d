#include "rotkit/bench/scipy_peer.h"

#include <sys/wait.h>

#include <csignal>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <stdexcept>

#include "rotkit/average/mean.h"
#include "rotkit/bench/report.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace bench {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Repetitions of a timed solve: about 2e4 samples in all, 1 to 5 times
// (the script uses the same rule).
int repetitions(const Problem& p) {
  const std::size_t n = p.task == Task::average ? p.samples.size() : static_cast<std::size_t>(p.source.cols());
  return static_cast<int>(std::clamp<std::size_t>(20000 / std::max<std::size_t>(n, 1), 1, 5));
}

bool same_cell(const Cell& a, const Cell& b) {
  return a.task == b.task && a.sweep == b.sweep && a.noise == b.noise && a.sigma_deg == b.sigma_deg && a.n == b.n &&
         a.outlier_fraction == b.outlier_fraction && a.seed == b.seed;
}
}  // namespace

bool child_interrupted(int status) {
  if (status == -1) return false;
  return (WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) || (WIFEXITED(status) && WEXITSTATUS(status) == 130);
}

std::string default_python() { return "/usr/bin/python3"; }

ScipyPeer::ScipyPeer(std::string work_dir, int max_trials, std::size_t max_n)
    : work_dir_(std::move(work_dir)), max_trials_(max_trials), max_n_(max_n) {
  data_ = std::fopen((work_dir_ + "/scipy_problems.f64").c_str(), "wb");
  manifest_ = std::fopen((work_dir_ + "/scipy_manifest.txt").c_str(), "w");
  if (!data_ || !manifest_) throw std::runtime_error("cannot write the scipy peer's input in " + work_dir_);
}

ScipyPeer::~ScipyPeer() {
  if (data_) std::fclose(data_);
  if (manifest_) std::fclose(manifest_);
}

void ScipyPeer::collect(const Cell& cell, int trial, const Problem& p) {
  if (trial >= max_trials_ || cell.n > max_n_ || cell.noise != NoiseKind::gaussian) return;
  if (cells_.empty() || !same_cell(cells_.back(), cell)) cells_.push_back(cell);
  Entry e;
  e.cell_index = cells_.size() - 1;
  e.truth = p.truth;
  e.limit_rad = p.limit_rad;
  // Manifest line: kind offset n center (offsets in doubles).
  std::vector<double> buffer;
  // The best of a few repetitions (as the script does for scipy): a single
  // call of a few microseconds is at the mercy of the scheduler.
  e.rotkit_seconds = 1e300;
  for (int rep = 0; rep < repetitions(p); ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    if (p.task == Task::average) {
      // The rotation alone, as scipy's mean computes it (no diagnostics).
      average::MeanOptions rotation_only;
      rotation_only.rotation_only = true;
      e.rotkit_estimate = average::quaternion_eigen_mean(p.samples, {}, rotation_only).rotation;
    } else if (p.task == Task::fit) {
      e.rotkit_estimate = estimate::kabsch(p.source, p.target).quaternion;
    } else {
      e.rotkit_estimate = estimate::wahba_svd(p.source, p.target).quaternion;
    }
    e.rotkit_seconds =
        std::min(e.rotkit_seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (p.task == Task::average) {
    buffer.reserve(p.samples.size() * 4);
    for (const auto& q : p.samples) {
      buffer.insert(buffer.end(), {q.w(), q.x(), q.y(), q.z()});
    }
    std::fprintf(manifest_, "mean %zu %zu 0\n", offset_, p.samples.size());
  } else {
    const Eigen::Index n = p.source.cols();
    buffer.reserve(static_cast<std::size_t>(n) * 6);
    for (Eigen::Index i = 0; i < n; ++i) buffer.insert(buffer.end(), {p.target(0, i), p.target(1, i), p.target(2, i)});
    for (Eigen::Index i = 0; i < n; ++i) buffer.insert(buffer.end(), {p.source(0, i), p.source(1, i), p.source(2, i)});
    std::fprintf(manifest_, "align %zu %zu %d\n", offset_, static_cast<std::size_t>(n), p.task == Task::fit ? 1 : 0);
  }
  if (std::fwrite(buffer.data(), sizeof(double), buffer.size(), data_) != buffer.size()) {
    throw std::runtime_error("cannot write the scipy peer's input in " + work_dir_);
  }
  offset_ += buffer.size();
  problems_.push_back(e);
}

bool ScipyPeer::available(const std::string& python, std::string* message) {
  const std::string cmd = shell_quote(python) + " -c 'import scipy.spatial.transform' > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  if (status != 0) {
    if (message) {
      *message = "scipy peer skipped: `" + python +
                 " -c 'import scipy.spatial.transform'` failed (install Debian's python3-scipy)";
    }
    return false;
  }
  return true;
}

bool ScipyPeer::run(const std::string& python, const std::string& script, std::vector<Record>* records,
                    std::vector<PeerComparison>* comparisons, std::string* message, const std::atomic<bool>* stop) {
  std::fflush(data_);
  std::fflush(manifest_);
  if (problems_.empty()) {
    *message = "scipy peer: no problem collected";
    return false;
  }
  if (!available(python, message)) return false;
  if (!file_exists(script)) {
    *message = "scipy peer skipped: " + script + " not found (use --scripts-dir)";
    return false;
  }
  const std::string out_path = work_dir_ + "/scipy_answers.f64";
  const std::string cmd = shell_quote(python) + " " + shell_quote(script) + " " + shell_quote(work_dir_) + " 2> " +
                          shell_quote(work_dir_ + "/scipy_stderr.txt");
  const int status = run_shell(cmd, stop);
  if ((stop && stop->load()) || child_interrupted(status)) throw Interrupted{};
  if (status != 0) {
    *message = "scipy peer failed (exit status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
               "): " + read_text_file(work_dir_ + "/scipy_stderr.txt");
    return false;
  }
  std::ifstream in(out_path, std::ios::binary);
  std::vector<double> answers(problems_.size() * 5);
  in.read(reinterpret_cast<char*>(answers.data()), static_cast<std::streamsize>(answers.size() * sizeof(double)));
  if (!in) {
    *message = "scipy peer: " + out_path + " is shorter than expected";
    return false;
  }
  // Per cell: errors of scipy and rotkit on the same trials.
  struct Acc {
    std::vector<double> peer_errors, rotkit_errors, limits, peer_times, rotkit_times;
    double disagreement = 0;
  };
  std::map<std::size_t, Acc> acc;
  for (std::size_t i = 0; i < problems_.size(); ++i) {
    const Entry& e = problems_[i];
    const double* a = &answers[i * 5];
    Eigen::Quaterniond q(a[0], a[1], a[2], a[3]);
    Acc& c = acc[e.cell_index];
    c.limits.push_back(e.limit_rad);
    if (!(q.norm() > 0.5)) continue;  // the script writes zeros for a failed call
    q.normalize();
    c.peer_times.push_back(a[4]);
    c.rotkit_times.push_back(e.rotkit_seconds);
    c.peer_errors.push_back(angle_between(e.truth, q));
    c.rotkit_errors.push_back(angle_between(e.truth, e.rotkit_estimate));
    c.disagreement = std::max(c.disagreement, angle_between(q, e.rotkit_estimate));
  }
  for (auto& [index, c] : acc) {
    const Cell& cell = cells_[index];
    Method m;
    m.task = cell.task;
    m.peer = true;
    m.name = cell.task == Task::average ? "scipy-mean" : "scipy-align_vectors";
    m.peer_of = cell.task == Task::average ? "quat-eigen" : cell.task == Task::fit ? "kabsch" : "svd";
    m.timed = cell.task == Task::average
                  ? "Rotation.from_quat(q).mean() in Python, the rotation only (best of 1 to 5 repetitions)"
                  : "Rotation.align_vectors in Python (R and rssd; points centred in numpy first; best of 1 to 5 "
                    "repetitions)";
    const int trials = static_cast<int>(c.limits.size());
    const int failures = trials - static_cast<int>(c.peer_errors.size());
    Cell shown = cell;
    shown.trials = trials;
    Record r = make_record(shown, m, c.peer_errors, c.limits, c.peer_times, failures);
    // scipy's mean computes the rotation alone: its time belongs in the rotation-only table too.
    if (cell.task == Task::average) r.seconds_rotation_only = r.seconds_per_solve;
    records->push_back(r);
    PeerComparison pc;
    pc.cell = shown;
    pc.rotkit_method = m.peer_of;
    pc.peer_method = m.name;
    pc.trials = trials;
    pc.rotkit_rms_deg = c.rotkit_errors.empty() ? std::nan("") : summarize_errors(c.rotkit_errors).rms / kDeg;
    pc.peer_rms_deg = r.rms_error_deg;
    pc.max_disagreement_deg = c.disagreement / kDeg;
    pc.rotkit_seconds = c.rotkit_times.empty() ? std::nan("") : quantile(c.rotkit_times, 0.5);
    pc.peer_seconds = r.seconds_per_solve;
    comparisons->push_back(pc);
  }
  return true;
}

}  // namespace bench
}  // namespace rotkit
