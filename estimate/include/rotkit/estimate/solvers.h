// The registry of rotkit::estimate's solvers: one table, one entry per
// solver, with its name, a one-line summary, one uniform entry point and the
// traits a front end needs to offer it (what data it takes, whether it is
// robust, weighted, estimates translation or scale, which dependency it runs
// on). The command line (rotkit fit --method), the Python bindings, the
// benchmark sweeps and the typed tests iterate over this table; adding a
// solver is one entry in estimate/src/solvers.cpp plus its tests (and, when it
// needs options of its own, its own function beside the others).
//
// Frames as everywhere in rotkit::estimate: target_i = R * source_i (+ t).
// Each entry's name is also the FitResult::method its solver reports.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rotkit/core/robust_loss.h"
#include "rotkit/estimate/fit_result.h"

namespace rotkit {
namespace estimate {

/// What a solver's columns are.
enum class SolverKind {
  /// Corresponding 3-D points (kabsch, horn, umeyama, ceres, ransac).
  points,
  /// Directions of Wahba's problem, normalized by the solver, no translation
  /// (q-method, quest, svd, flae).
  directions,
  /// Bearing vectors of two central camera views, through OpenGV
  /// (rotation-only, eigensolver, ransac-rotation-only).
  bearings,
};

/// "points", "directions", "bearings".
const char* to_string(SolverKind kind);

/// The options every registry entry point takes: FitOptions (weights, the
/// translation switch, the degeneracy tolerance) plus the two settings of
/// the robust solvers. Each solver reads the fields its traits name and
/// takes the defaults of its own Options struct for the rest (QuestOptions,
/// RefineOptions, RansacOptions, EigensolverOptions); a field it cannot honor
/// (weights of an unweighted solver, a loss of a solver without one) throws
/// InvalidInput naming it, rather than being ignored.
struct SolverOptions : FitOptions {
  /// Solvers with accepts_loss (ceres): the robust loss of the refinement.
  RobustLoss loss;
  /// Solvers with needs_threshold (ransac): the inlier threshold, required
  /// (> 0). Solvers with accepts_loss: the inlier residual of a robust loss
  /// (0 = RefineOptions' default, 3 x the loss scale).
  double threshold = 0.0;
};

using SolverEntry = FitResult (*)(PointsView source, PointsView target,
                                  const SolverOptions& options);

struct FitSolver {
  /// The name on the command line and in FitResult::method ("q-method").
  const char* name;
  /// The same name as an identifier ("q_method", "wahba_svd"): the Python
  /// function of rotkit.estimate that calls this solver.
  const char* identifier;
  /// One line for help texts.
  const char* summary;
  SolverEntry fit;

  SolverKind kind;
  /// Tolerates gross outliers by itself (RANSAC) or with a robust loss
  /// (accepts_loss).
  bool robust;
  /// Honors FitOptions::weights (unweighted solvers throw on weights).
  bool weighted;
  /// Estimates t (points: unless FitOptions::estimate_translation is false;
  /// the eigensolver: a unit direction).
  bool translation;
  /// Estimates a scale c: target = c R source + t.
  bool scale;
  /// Iterates (reports iterations and converged: QUEST's Halley, FLAE's
  /// polish, Ceres, RANSAC, OpenGV's eigensolver); else a closed form
  /// (iterations 0).
  bool iterative;
  /// Has an Options struct of its own beyond SolverOptions (QuestOptions,
  /// RefineOptions, RansacOptions, EigensolverOptions): a front end that
  /// offers every option binds its own function for it; the others take
  /// FitOptions alone.
  bool own_options;
  /// Takes SolverOptions::loss.
  bool accepts_loss;
  /// Needs SolverOptions::threshold > 0.
  bool needs_threshold;
  bool uses_ceres;
  bool uses_opengv;
};

/// Every solver, in the order of the help texts: point fits, Wahba solvers,
/// bearing solvers.
const std::vector<FitSolver>& fit_solvers();

/// The entry called `name`; throws InvalidInput "unknown solver 'X'
/// (expected kabsch, horn, ...)" (rotkit::lookup_in_registry).
const FitSolver& find_solver(const std::string& name);

/// Runs solver `name` (find_solver) on the data.
FitResult fit_with(const std::string& name, PointsView source, PointsView target,
                   const SolverOptions& options = {});

}  // namespace estimate
}  // namespace rotkit
