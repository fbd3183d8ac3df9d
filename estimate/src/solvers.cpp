// The solver table: one entry per solver, each an adapter from the uniform
// SolverOptions to the solver's own Options.
#include "rotkit/estimate/solvers.h"

#include <string>

#include "rotkit/core/error.h"
#include "rotkit/core/registry.h"
#include "rotkit/estimate/bearing.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/ransac.h"
#include "rotkit/estimate/refine.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace estimate {

namespace {

// A solver that does not take a field refuses it (rather than ignore it).
void refuse_loss(const SolverOptions& o, const char* method) {
  if (o.loss.robust()) throw InvalidInput(std::string(method) + ": takes no loss (only solvers with a loss do)");
}
void refuse_weights(const SolverOptions& o, const char* method) {
  if (!o.weights.values.empty()) throw InvalidInput(std::string(method) + ": is unweighted: weights are not accepted");
}

using ClosedForm = FitResult (*)(const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&, const FitOptions&);

template <ClosedForm Solve, const char* Name>
FitResult closed_form(const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const SolverOptions& o) {
  refuse_loss(o, Name);
  return Solve(s, t, o);
}

constexpr char kKabsch[] = "kabsch", kHorn[] = "horn", kUmeyama[] = "umeyama", kQMethod[] = "q-method",
               kSvd[] = "svd", kFlae[] = "flae";

FitResult quest_entry(const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const SolverOptions& o) {
  refuse_loss(o, "quest");
  QuestOptions q;
  static_cast<FitOptions&>(q) = o;
  return quest(s, t, q);
}

FitResult ceres_entry(const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const SolverOptions& o) {
  RefineOptions r;
  static_cast<FitOptions&>(r) = o;
  r.loss = o.loss;
  r.inlier_threshold = o.threshold;
  return ceres_fit(s, t, r);
}

RansacOptions ransac_options(const SolverOptions& o, const char* method) {
  refuse_loss(o, method);
  refuse_weights(o, method);
  RansacOptions r;
  static_cast<FitOptions&>(r) = o;
  r.threshold = o.threshold;
  return r;
}

FitResult ransac_entry(const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const SolverOptions& o) {
  return ransac_point_cloud(s, t, ransac_options(o, "ransac"));
}

FitResult ransac_rotation_only_entry(const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const SolverOptions& o) {
  RansacOptions r = ransac_options(o, "ransac-rotation-only");
  r.estimate_translation = false;
  return ransac_rotation_only(s, t, r);
}

FitResult rotation_only_entry(const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const SolverOptions& o) {
  refuse_loss(o, "rotation-only");
  return bearing_rotation_only(s, t, o);
}

FitResult eigensolver_entry(const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const SolverOptions& o) {
  refuse_loss(o, "eigensolver");
  EigensolverOptions e;
  static_cast<FitOptions&>(e) = o;
  return bearing_eigensolver(s, t, e);
}

}  // namespace

const char* to_string(SolverKind kind) {
  switch (kind) {
    case SolverKind::points: return "points";
    case SolverKind::directions: return "directions";
    case SolverKind::bearings: return "bearings";
  }
  return "?";
}

const std::vector<FitSolver>& fit_solvers() {
  using K = SolverKind;
  // name, identifier, summary, entry, kind,
  //   robust, weighted, translation, scale, iterative, accepts_loss, needs_threshold, uses_ceres, uses_opengv
  static const std::vector<FitSolver> table = {
      {"kabsch", "kabsch", "Kabsch: R (and t) by the SVD of the cross-covariance, reflection-safe",
       &closed_form<kabsch, kKabsch>, K::points, false, true, true, false, false, false, false, false, false},
      {"horn", "horn", "Horn 1987: the quaternion eigenvector of the 4x4 matrix N", &closed_form<horn, kHorn>, K::points,
       false, true, true, false, false, false, false, false, false},
      {"umeyama", "umeyama", "Umeyama 1991: rotation, translation and scale", &closed_form<umeyama, kUmeyama>, K::points,
       false, true, true, true, false, false, false, false, false},
      {"ceres", "ceres_fit", "Kabsch (q-method for directions), then Ceres refinement with an optional robust loss",
       &ceres_entry, K::points, true, true, true, false, true, true, false, true, false},
      {"ransac", "ransac_point_cloud", "OpenGV RANSAC (3-point samples), Kabsch on the inliers", &ransac_entry,
       K::points, true, false, true, false, true, false, true, false, true},
      {"q-method", "q_method", "Davenport's q-method: the eigenvector of K's largest eigenvalue",
       &closed_form<davenport_q_method, kQMethod>, K::directions, false, true, false, false, false, false, false, false, false},
      {"quest", "quest", "QUEST (Shuster and Oh 1981): Newton on K's characteristic equation", &quest_entry,
       K::directions, false, true, false, false, true, false, false, false, false},
      {"svd", "wahba_svd", "Markley 1988: Wahba's problem by SVD", &closed_form<wahba_svd, kSvd>, K::directions, false,
       true, false, false, false, false, false, false, false},
      {"flae", "flae", "FLAE (Wu et al. 2018): analytic root of the characteristic quartic", &closed_form<flae, kFlae>,
       K::directions, false, true, false, false, false, false, false, false, false},
      {"rotation-only", "bearing_rotation_only", "OpenGV relative_pose::rotationOnly (Arun on centered bearings)",
       &rotation_only_entry, K::bearings, false, false, false, false, false, false, false, false, true},
      {"eigensolver", "bearing_eigensolver",
       "OpenGV relative_pose::eigensolver (Kneip and Lynen 2013): R and the translation direction; local",
       &eigensolver_entry, K::bearings, false, true, true, false, true, false, false, false, true},
      {"ransac-rotation-only", "ransac_rotation_only", "OpenGV RANSAC on bearings (threshold in radians), q-method on the inliers",
       &ransac_rotation_only_entry, K::bearings, true, false, false, false, true, false, true, false, true},
  };
  return table;
}

const FitSolver& find_solver(const std::string& name) { return lookup_in_registry(fit_solvers(), name, "solver"); }

FitResult fit_with(const std::string& name, const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                   const SolverOptions& options) {
  return find_solver(name).fit(source, target, options);
}

}  // namespace estimate
}  // namespace rotkit
