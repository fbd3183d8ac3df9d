// The accuracy sweep: seeded trials of every estimator over a grid of noise
// levels, sample counts, outlier fractions and noise models, summarized per
// cell against the ground truth and the statistical limit.
//
// A cell is one (task, noise model, sigma, N, outlier fraction); every method
// of the task sees the same `trials` problems in a cell (same seeds), so their
// errors are directly comparable. Frames: every method returns R_est mapping
// the same frames as the truth (body -> world for orientations, source ->
// target for fits); the error is theta = |log(R_true^T R_est)|.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/bench/statistics.h"

namespace rotkit {
namespace bench {

enum class Task { average, fit, wahba };
const char* to_string(Task task);

/// Noise of one reading:
/// - gaussian: e ~ N(0, sigma^2 I) in the tangent space (per-axis sigma); for
///   fits, N(0, s^2 I) on each target coordinate; for Wahba, the QUEST model;
/// - bounded: a uniform axis and an angle uniform in [0, sigma] (no CRB: the
///   density is not regular at its support boundary, so limit = none);
/// - heavy: multivariate Student t with kStudentDof degrees of freedom and
///   scale sigma (see averaging_student_limit_rad).
enum class NoiseKind { gaussian, bounded, heavy };
const char* to_string(NoiseKind noise);
NoiseKind parse_noise_kind(const std::string& name);

/// One problem instance handed to a method. Averaging: `samples`. Fits:
/// target_i = R * source_i (+ t) with `source`, `target`, 3xN.
struct Problem {
  Task task = Task::average;
  Eigen::Quaterniond truth = Eigen::Quaterniond::Identity();
  std::vector<Eigen::Quaterniond> samples;
  Eigen::Matrix3Xd source, target;
  std::vector<double> sigmas_rad;  ///< Wahba: per observation
  double sigma_rad = 0;            ///< averaging / Wahba noise scale (radians)
  double noise_sigma = 0;          ///< fits: noise per coordinate, data units
  double outlier_fraction = 0;
  std::size_t inliers = 0;
  /// Statistical limit of this instance (RMS, radians) or NaN where none.
  double limit_rad = 0;
};

/// A method under test: solve() returns the estimated rotation; it may throw
/// (counted as a failure of that trial).
struct Method {
  std::string name;
  Task task = Task::average;
  /// A peer implementation (Eigen, OpenGV, scipy, ...) and the rotkit method
  /// it implements the same estimator as.
  bool peer = false;
  std::string peer_of;
  /// Skipped in cells with more samples than this (slow methods).
  std::size_t max_n = static_cast<std::size_t>(-1);
  std::function<Eigen::Quaterniond(const Problem&)> solve;
  /// The same estimate with nothing else computed (the means: MeanOptions::
  /// rotation_only, no residuals, covariance, uniqueness ball or outlier
  /// list), timed beside `solve` in every trial; empty where the method has
  /// no such mode (the fits return their whole FitResult).
  std::function<Eigen::Quaterniond(const Problem&)> solve_rotation_only;
  /// What one timed `solve` includes, for the report's time tables.
  std::string timed;
};

/// One cell of the grid. `sweep` names the axis the cell belongs to
/// ("noise", "n" or "outliers"); a cell may be generated once per axis.
struct Cell {
  Task task = Task::average;
  std::string sweep = "noise";
  NoiseKind noise = NoiseKind::gaussian;
  double sigma_deg = 1;
  std::size_t n = 100;
  double outlier_fraction = 0;
  int trials = 100;
  std::uint64_t seed = 1;
};

/// The summary of one method in one cell.
struct Record {
  Task task = Task::average;
  std::string sweep;
  std::string method;
  bool peer = false;
  std::string peer_of;
  NoiseKind noise = NoiseKind::gaussian;
  double sigma_deg = 0;
  /// Fits only: the per-coordinate noise in data units (sigma_deg in radians
  /// times the RMS radius 1 of the source points); NaN otherwise.
  double noise_sigma = 0;
  std::size_t n = 0;
  double outlier_fraction = 0;
  int trials = 0;     ///< trials that produced an estimate
  int failures = 0;   ///< trials whose solve threw
  double rms_error_deg = 0;
  double mean_error_deg = 0;
  double median_error_deg = 0;
  double p95_error_deg = 0;
  double max_error_deg = 0;
  /// The cell's limit (combine_limits_rad over its trials), or nullopt.
  std::optional<double> limit_deg;
  /// rms_error_deg / limit_deg (nullopt without a limit).
  std::optional<double> ratio;
  /// The median over the trials of the time of one solve (the median, not
  /// the mean, so that a trial preempted on a shared machine does not count).
  double seconds_per_solve = 0;
  /// The median time of Method::solve_rotation_only, NaN where the method has none.
  double seconds_rotation_only = std::numeric_limits<double>::quiet_NaN();
  /// Method::timed.
  std::string timed;
};

/// Draws trial `trial` of a cell: deterministic in (cell.seed, trial), the
/// same for every method. Uses rotkit::data's generators (gaussian and
/// bounded orientations, point pairs, vector observations) and a Student-t
/// generator of its own for the heavy-tailed model. Fills limit_rad.
Problem make_problem(const Cell& cell, int trial);

/// Raised inside run_cell when `stop` becomes true (SIGINT).
struct Interrupted {};

struct RunOptions {
  /// Checked between trials; set from a signal handler.
  const std::atomic<bool>* stop = nullptr;
  /// Called after every trial with the work done and the total, in units of
  /// samples x methods (a proxy of the cost), and what is running.
  std::function<void(std::size_t done, std::size_t total, const std::string& what)> progress;
  /// Called with every problem drawn (e.g. to hand it to the scipy peer).
  std::function<void(const Cell&, int trial, const Problem&)> on_problem;
};

/// Runs every applicable method on the cell's trials. Throws Interrupted.
/// `done` (if given) grows by n x methods per trial; `total` is passed to the
/// progress callback (see work_units).
std::vector<Record> run_cell(const Cell& cell, const std::vector<Method>& methods, const RunOptions& options = {},
                             std::size_t* done = nullptr, std::size_t total = 0);

/// The work of a cell in the units of RunOptions::progress.
std::size_t work_units(const Cell& cell, const std::vector<Method>& methods);

/// Summarizes errors and timings into a record (used by run_cell and by the
/// out-of-process peers). `limits_rad` may be empty (no limit); `seconds`
/// holds the time of each successful solve.
Record make_record(const Cell& cell, const Method& method, const std::vector<double>& errors_rad,
                   const std::vector<double>& limits_rad, const std::vector<double>& seconds, int failures,
                   const std::vector<double>& seconds_rotation_only = {});

/// rotkit's methods: every single-averaging method, the point-set fits
/// (kabsch, horn, umeyama, ransac, ceres-cauchy) and the Wahba solvers
/// (q-method, quest, svd, flae), and the in-process peers (Eigen umeyama,
/// OpenGV threept_arun and rotationOnly).
std::vector<Method> default_methods();

/// The grid. quick: a few trials, small N, under a minute in all; full: the
/// report's grid (noise 0.1..30 deg, N 3..1e5, outliers 0..0.5). The trial
/// count of a cell shrinks with N so that cells cost about the same.
std::vector<Cell> default_grid(bool quick);

/// Breakdown point of a method under outliers: the smallest outlier fraction
/// of an "outliers" sweep at which the median error exceeds `factor` times
/// the outlier-free limit of the same cell (the limit of its inliers alone).
/// nullopt when it never does up to the largest fraction swept.
struct Breakdown {
  Task task = Task::average;
  std::string method;
  std::optional<double> fraction;
  double largest_swept = 0;
  double factor = 10;
};
std::vector<Breakdown> breakdown_points(const std::vector<Record>& records, double factor = 10);

/// The geodesic angle between two rotations, radians.
double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace bench
}  // namespace rotkit
