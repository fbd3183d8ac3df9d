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

using ClosedForm = FitResult (*)(PointsView, PointsView, const FitOptions&);

template <ClosedForm Solve, const char* Name>
FitResult closed_form(PointsView s, PointsView t, const SolverOptions& o) {
  refuse_loss(o, Name);
  return Solve(s, t, o);
}

constexpr char kKabsch[] = "kabsch", kHorn[] = "horn", kUmeyama[] = "umeyama", kQMethod[] = "q-method",
               kSvd[] = "svd", kFlae[] = "flae";

FitResult quest_entry(PointsView s, PointsView t, const SolverOptions& o) {
  refuse_loss(o, "quest");
  QuestOptions q;
  static_cast<FitOptions&>(q) = o;
  return quest(s, t, q);
}

FitResult ceres_entry(PointsView s, PointsView t, const SolverOptions& o) {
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

FitResult ransac_entry(PointsView s, PointsView t, const SolverOptions& o) {
  return ransac_point_cloud(s, t, ransac_options(o, "ransac"));
}

FitResult ransac_rotation_only_entry(PointsView s, PointsView t, const SolverOptions& o) {
  RansacOptions r = ransac_options(o, "ransac-rotation-only");
  r.estimate_translation = false;
  return ransac_rotation_only(s, t, r);
}

FitResult rotation_only_entry(PointsView s, PointsView t, const SolverOptions& o) {
  refuse_loss(o, "rotation-only");
  return bearing_rotation_only(s, t, o);
}

FitResult eigensolver_entry(PointsView s, PointsView t, const SolverOptions& o) {
  refuse_loss(o, "eigensolver");
  EigensolverOptions e;
  static_cast<FitOptions&>(e) = o;
  return bearing_eigensolver(s, t, e);
}

// The traits of a table entry, or-ed together (readable beside the names).
enum Trait : unsigned {
  kRobust = 1u << 0,
  kWeighted = 1u << 1,
  kTranslation = 1u << 2,
  kScale = 1u << 3,
  kIterative = 1u << 4,
  kOwnOptions = 1u << 5,
  kAcceptsLoss = 1u << 6,
  kNeedsThreshold = 1u << 7,
  kUsesCeres = 1u << 8,
  kUsesOpenGV = 1u << 9,
};

FitSolver solver(const char* name, const char* identifier, const char* summary, SolverEntry fit, SolverKind kind,
                 unsigned traits) {
  FitSolver s{};
  s.name = name;
  s.identifier = identifier;
  s.summary = summary;
  s.fit = fit;
  s.kind = kind;
  s.robust = traits & kRobust;
  s.weighted = traits & kWeighted;
  s.translation = traits & kTranslation;
  s.scale = traits & kScale;
  s.iterative = traits & kIterative;
  s.own_options = traits & kOwnOptions;
  s.accepts_loss = traits & kAcceptsLoss;
  s.needs_threshold = traits & kNeedsThreshold;
  s.uses_ceres = traits & kUsesCeres;
  s.uses_opengv = traits & kUsesOpenGV;
  return s;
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
  static const std::vector<FitSolver> table = {
      solver("kabsch", "kabsch", "Kabsch: R (and t) by the SVD of the cross-covariance, reflection-safe",
             &closed_form<kabsch, kKabsch>, K::points, kWeighted | kTranslation),
      solver("horn", "horn", "Horn 1987: the quaternion eigenvector of the 4x4 matrix N", &closed_form<horn, kHorn>,
             K::points, kWeighted | kTranslation),
      solver("umeyama", "umeyama", "Umeyama 1991: rotation, translation and scale", &closed_form<umeyama, kUmeyama>,
             K::points, kWeighted | kTranslation | kScale),
      solver("ceres", "ceres_fit", "Kabsch, then Ceres refinement (Levenberg-Marquardt) with an optional robust loss",
             &ceres_entry, K::points,
             kRobust | kWeighted | kTranslation | kIterative | kOwnOptions | kAcceptsLoss | kUsesCeres),
      solver("ransac", "ransac_point_cloud", "OpenGV RANSAC (3-point samples), Kabsch on the inliers", &ransac_entry,
             K::points, kRobust | kTranslation | kIterative | kOwnOptions | kNeedsThreshold | kUsesOpenGV),
      solver("q-method", "q_method", "Davenport's q-method: the eigenvector of K's largest eigenvalue",
             &closed_form<davenport_q_method, kQMethod>, K::directions, kWeighted),
      solver("quest", "quest", "QUEST (Shuster and Oh 1981): Halley on K's characteristic equation", &quest_entry,
             K::directions, kWeighted | kIterative | kOwnOptions),
      solver("svd", "wahba_svd", "Markley 1988: Wahba's problem by SVD", &closed_form<wahba_svd, kSvd>, K::directions,
             kWeighted),
      solver("flae", "flae", "FLAE (Wu et al. 2018): analytic root of the characteristic quartic, Newton polish",
             &closed_form<flae, kFlae>, K::directions, kWeighted | kIterative),
      solver("rotation-only", "bearing_rotation_only", "OpenGV relative_pose::rotationOnly (Arun on centered bearings)",
             &rotation_only_entry, K::bearings, kUsesOpenGV),
      solver("eigensolver", "bearing_eigensolver",
             "OpenGV relative_pose::eigensolver (Kneip and Lynen 2013): R and the translation direction; local",
             &eigensolver_entry, K::bearings, kWeighted | kTranslation | kIterative | kOwnOptions | kUsesOpenGV),
      solver("ransac-rotation-only", "ransac_rotation_only",
             "OpenGV RANSAC on bearings (threshold in radians), q-method on the inliers", &ransac_rotation_only_entry,
             K::bearings, kRobust | kIterative | kOwnOptions | kNeedsThreshold | kUsesOpenGV),
  };
  return table;
}

const FitSolver& find_solver(const std::string& name) { return lookup_in_registry(fit_solvers(), name, "solver"); }

FitResult fit_with(const std::string& name, PointsView source, PointsView target,
                   const SolverOptions& options) {
  return find_solver(name).fit(source, target, options);
}

}  // namespace estimate
}  // namespace rotkit
