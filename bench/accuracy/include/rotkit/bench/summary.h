// The short answer of `rotkit bench accuracy`: for each regime the run
// measured (a task, a noise model, with or without outliers), the method to
// use and why, read from the measured records alone (nothing about the
// methods is written here): the report opens with it and the command prints
// it on standard output.
//
// The rule, per regime (the cells of one task and noise model without
// outliers, swept over noise and N; or the outlier sweep):
//  1. candidates: rotkit's own methods (not the peers) with an estimate in
//     every trial of every cell of the regime (a method left out of some
//     cells, as the Ceres cross-checks at N = 1e5, or failing a trial is not
//     recommended for the regime);
//  2. with outliers, only the candidates with the highest breakdown point
//     (breakdown_points(): median error above 10x the inlier-only limit)
//     stay;
//  3. accuracy: a method's excess in a cell is its RMS error over the
//     smallest RMS error of the candidates in that cell; its score is the
//     geometric mean of its excesses over the regime's cells (a typical
//     excess: the worst single cell of a few trials is mostly noise, and is
//     quoted in the reasons instead). The methods within kAccuracyTolerance of
//     the best score are "as accurate";
//  4. of those, the fastest: the geometric mean over the cells of the time of
//     one solve (rotation only where the method has that mode, as
//     MeanOptions::rotation_only, else the whole call).
// The reasons quote the figures that decided: the worst excess and its cell,
// the largest error / limit where the regime has a limit, the breakdown
// point, the time and the runner-up's time.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rotkit/bench/sweep.h"

namespace rotkit {
namespace bench {

/// Methods whose typical excess is within this factor of the best one's count
/// as accurate as the best (step 3): the Monte Carlo spread of an RMS over
/// 300 trials is about 4 % (1 / sqrt(2 * 300)), so smaller differences are noise.
inline constexpr double kAccuracyTolerance = 1.05;

struct Recommendation {
  Task task = Task::average;
  NoiseKind noise = NoiseKind::gaussian;
  bool outliers = false;
  /// "gaussian noise, no outliers (sigma 0.1..30 deg, N 3..1000; 13 cells)".
  std::string regime;
  /// The recommended method ("" when no candidate measured every cell).
  std::string method;
  /// Why, in one or two sentences of figures.
  std::string why;
  /// Typical (geometric-mean) and worst excess of the recommended method (step 3).
  double typical_excess = 0;
  double worst_excess = 0;
  /// Largest RMS / limit of the recommended method over the regime (nullopt without a limit).
  std::optional<double> worst_ratio;
  /// Breakdown point of the recommended method (outlier regimes; nullopt: none up to the largest swept).
  std::optional<double> breakdown;
  /// The methods as accurate as the recommended one (step 3), fastest first, itself included.
  std::vector<std::string> as_accurate;
  /// Geometric-mean seconds per solve of the recommended method (step 4).
  double seconds = 0;
  /// Whether `seconds` is the rotation-only time.
  bool rotation_only_time = false;
};

/// One recommendation per regime present in `records`, in report order
/// (average, fit, wahba; gaussian, heavy, bounded; outliers last).
std::vector<Recommendation> recommend(const std::vector<Record>& records, const std::vector<Breakdown>& breakdowns);

/// What the run did not measure or measured differently from the project's
/// full report (quick grid, missing shared data, scipy or plots skipped), one
/// line each; given by the caller.
struct RunNotes {
  bool quick = false;
  std::vector<std::string> skipped;
};

/// The summary for standard output: a line per recommendation with its
/// reasons, then what was skipped; `report` names the report written ("" when
/// none).
std::string summary_text(const std::vector<Recommendation>& recommendations, const RunNotes& notes,
                         const std::string& report);

/// The same as the opening section of the report (summary.md).
std::string summary_markdown(const std::vector<Recommendation>& recommendations, const RunNotes& notes);

}  // namespace bench
}  // namespace rotkit
