// rotkit.estimate in Python: point-set fits, Wahba solvers, OpenGV bearing
// fits, RANSAC and Ceres refinement. Points and directions are (N, 3) arrays,
// one row per correspondence; the fit maps source to target,
// target_i = R source_i (+ t).
#include <cmath>
#include <limits>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/estimate/estimate.h"

namespace rotkit {
namespace python {

namespace {

namespace est = rotkit::estimate;

// The two (N, 3) arguments, named as the function's parameters are, as
// views of the arrays (float64 C order read in place: the fits take
// estimate::PointsView and copy nothing).
struct Pair {
  PointsArray source, target;
};

Pair pair_of(const py::handle& source, const py::handle& target, const char* source_name = "source",
             const char* target_name = "target") {
  // In order, so that a bad source is reported before a bad target.
  PointsArray s = points_view(source, source_name);
  PointsArray t = points_view(target, target_name);
  if (s.points.cols() != t.points.cols()) {
    throw InvalidInput(std::string(source_name) + " has " + std::to_string(s.points.cols()) + " rows and " +
                       target_name + " " + std::to_string(t.points.cols()) + ": one row per correspondence in both");
  }
  return Pair{std::move(s), std::move(t)};
}

constexpr const char* kSourceBearings = "source_bearings";
constexpr const char* kTargetBearings = "target_bearings";

constexpr long long kMaxIterations = std::numeric_limits<int>::max();

// Python's arguments converted to the library's options; the library
// validates every field (InvalidInput naming it), so the bindings only
// convert types here.
constexpr long long kMinInt = std::numeric_limits<int>::min();

est::FitOptions fit_options(const py::object& weights, py::ssize_t n, bool translation,
                            const py::object& inverse_variances, const py::object& degeneracy_tolerance) {
  est::FitOptions o;
  o.weights.values = weights_of(weights, n, "weights");
  o.weights.inverse_variances = flag(inverse_variances, "inverse_variances");
  o.estimate_translation = translation;
  o.degeneracy_tolerance = real_number(degeneracy_tolerance, "degeneracy_tolerance");
  return o;
}

// The boundary's promise (arrays.h, finite_result): finite input never gives a
// NaN or Inf rotation, translation or scale; a fit whose numbers overflowed is
// refused rather than returned.
est::FitResult finite_fit(est::FitResult r) {
  const bool finite = r.rotation.allFinite() && r.quaternion.coeffs().allFinite() &&
                      (!r.has_translation || r.translation.allFinite()) && (!r.has_scale || std::isfinite(r.scale));
  if (!finite) {
    throw InvalidInput(std::string(r.method) +
                       ": the fit is not finite in double precision (coordinates too large or too small)");
  }
  return r;
}

// The registry's entries that take FitOptions alone (no own_options), bound
// under their identifier with the signature of their kind: points with the
// translation switch, directions without, bearings with the two arrays only.
// Adding such a solver to estimate's registry adds its Python function.
est::SolverOptions solver_options(const est::FitOptions& o) {
  est::SolverOptions so;
  static_cast<est::FitOptions&>(so) = o;
  return so;
}

void def_point_fit(py::module_& m, const est::FitSolver& solver) {
  const est::SolverEntry f = solver.fit;
  m.def(solver.identifier, [f](const py::handle& source, const py::handle& target, const py::object& weights,
                               const py::object& translation, const py::object& inverse_variances,
                               const py::object& degeneracy_tolerance) {
    const Pair p = pair_of(source, target);
    const est::SolverOptions o = solver_options(fit_options(weights, p.source.points.cols(), flag(translation, "translation"),
                                                            inverse_variances, degeneracy_tolerance));
    return finite_fit(without_gil([&] { return f(p.source.points, p.target.points, o); }));
  }, py::arg("source"), py::arg("target"), py::arg("weights") = py::none(), py::arg("translation") = true,
     py::arg("inverse_variances") = false, py::arg("degeneracy_tolerance") = 1e-7, solver.summary);
}

void def_wahba(py::module_& m, const est::FitSolver& solver) {
  const est::SolverEntry f = solver.fit;
  m.def(solver.identifier, [f](const py::handle& source, const py::handle& target, const py::object& weights,
                               const py::object& inverse_variances, const py::object& degeneracy_tolerance) {
    const Pair p = pair_of(source, target);
    const est::SolverOptions o =
        solver_options(fit_options(weights, p.source.points.cols(), false, inverse_variances, degeneracy_tolerance));
    return finite_fit(without_gil([&] { return f(p.source.points, p.target.points, o); }));
  }, py::arg("source"), py::arg("target"), py::arg("weights") = py::none(), py::arg("inverse_variances") = false,
     py::arg("degeneracy_tolerance") = 1e-7, solver.summary);
}

void def_bearing_fit(py::module_& m, const est::FitSolver& solver) {
  const est::SolverEntry f = solver.fit;
  m.def(solver.identifier, [f](const py::handle& source, const py::handle& target) {
    const Pair p = pair_of(source, target, kSourceBearings, kTargetBearings);
    return finite_fit(f(p.source.points, p.target.points, est::SolverOptions{}));
  }, py::arg("source_bearings"), py::arg("target_bearings"), solver.summary);
}

void def_registry_solvers(py::module_& m) {
  for (const est::FitSolver& solver : est::fit_solvers()) {
    if (solver.own_options) continue;  // bound below with all their options
    switch (solver.kind) {
      case est::SolverKind::points: def_point_fit(m, solver); break;
      case est::SolverKind::directions: def_wahba(m, solver); break;
      case est::SolverKind::bearings: def_bearing_fit(m, solver); break;
    }
  }
}

est::RansacOptions ransac_options(const py::object& threshold, const py::object& max_iterations,
                                  const py::object& probability, const py::object& seed, bool translation,
                                  const py::object& refine) {
  est::RansacOptions o;  // validated by ransac_point_cloud / ransac_rotation_only
  o.threshold = real_number(threshold, "threshold");
  o.max_iterations = static_cast<int>(integer_in(max_iterations, "max_iterations", kMinInt, kMaxIterations));
  o.probability = real_number(probability, "probability");
  o.seed = static_cast<unsigned>(unsigned_integer(seed, "seed", std::numeric_limits<unsigned>::max()));
  o.estimate_translation = translation;
  o.refine = flag(refine, "refine");
  return o;
}

est::RefineOptions refine_options(const py::object& weights, py::ssize_t n, const py::object& translation_in,
                                  const py::object& directions_in, const py::object& loss,
                                  const py::object& manifold_in, const py::object& max_iterations,
                                  const py::object& inlier_threshold_in, const py::object& compute_covariance,
                                  const py::object& inverse_variances) {
  const bool translation = flag(translation_in, "translation");
  const bool directions = flag(directions_in, "directions");
  const std::string manifold = text(manifold_in, "manifold");
  est::RefineOptions o;  // validated by refine_rotation
  o.weights.values = weights_of(weights, n, "weights");
  o.weights.inverse_variances = flag(inverse_variances, "inverse_variances");
  o.estimate_translation = translation && !directions;
  o.directions = directions;
  o.loss = parse_robust_loss(text(loss, "loss"));
  if (manifold == "so3") {
    o.manifold = est::RotationManifold::so3_right;
  } else if (manifold == "eigen-quaternion") {
    o.manifold = est::RotationManifold::ceres_eigen_quaternion;
  } else {
    throw InvalidInput("manifold must be 'so3' or 'eigen-quaternion', got '" + manifold + "'");
  }
  o.max_iterations = static_cast<int>(integer_in(max_iterations, "max_iterations", kMinInt, kMaxIterations));
  o.inlier_threshold = real_number(inlier_threshold_in, "inlier_threshold");
  o.compute_covariance = flag(compute_covariance, "compute_covariance");
  return o;
}

py::object optional_vector(bool has, const Eigen::Vector3d& v) { return has ? py::cast(v) : py::none(); }

}  // namespace

void bind_estimate(py::module_& m) {
  py::class_<est::FitResult>(m, "FitResult", "What every rotkit fit returns (rotkit::estimate::FitResult).")
      .def_property_readonly("quaternion", [](const est::FitResult& r) {
        return result_quaternion(r.quaternion, QuatOrder::wxyz);
      }, "R as a canonical quaternion [w, x, y, z]; call it for another order: fit.quaternion(order='xyzw').")
      .def_property_readonly("rotation", [](const est::FitResult& r) { return result_rotation(r.quaternion); },
                             "R as a rotkit.Rotation (as MeanResult.rotation): target = R source (+ t).")
      .def_property_readonly("matrix", [](const est::FitResult& r) { return r.rotation; },
                             "R, 3x3, det +1: target = R @ source (+ t).")
      .def_property_readonly("translation", [](const est::FitResult& r) { return optional_vector(r.has_translation, r.translation); })
      .def_property_readonly("scale", [](const est::FitResult& r) { return r.has_scale ? py::cast(r.scale) : py::none(); })
      .def_readonly("rmse", &est::FitResult::rmse)
      .def_readonly("inliers", &est::FitResult::inliers)
      .def_property_readonly("covariance", [](const est::FitResult& r) -> py::object {
        return r.has_covariance ? py::cast(r.covariance) : py::none();
      }, "3x3 rad^2 in the right tangent space, R_true = R exp(e); None when not defined.")
      .def_readonly("singular_values", &est::FitResult::singular_values)
      .def_readonly("determinant_sign", &est::FitResult::determinant_sign)
      .def_readonly("conditioning", &est::FitResult::conditioning)
      .def_readonly("coplanar", &est::FitResult::coplanar)
      .def_readonly("reflection_fits_better", &est::FitResult::reflection_fits_better)
      .def_readonly("iterations", &est::FitResult::iterations)
      .def_readonly("converged", &est::FitResult::converged)
      .def_readonly("epipolar_eigenvalues", &est::FitResult::epipolar_eigenvalues,
                    "bearing_eigensolver: the eigenvalues of M(R), descending (the smallest is the residual).")
      .def_readonly("starts", &est::FitResult::starts, "bearing_eigensolver: local starts run (1 + restarts).")
      .def_property_readonly("method", [](const est::FitResult& r) { return std::string(r.method); })
      .def("__repr__", [](const est::FitResult& r) {
        return std::string("FitResult(method=") + r.method +
               ", quaternion=" + result_quaternion_text(r.quaternion, QuatOrder::wxyz) +
               ", rmse=" + py::str(py::float_(r.rmse)).cast<std::string>() + ")";
      });

  def_registry_solvers(m);
  m.def("quest", [](const py::handle& source, const py::handle& target, const py::object& weights,
                    const py::object& inverse_variances, const py::object& degeneracy_tolerance,
                    const py::object& max_newton_iterations) {
    const Pair p = pair_of(source, target);
    est::QuestOptions o;
    static_cast<est::FitOptions&>(o) = fit_options(weights, p.source.points.cols(), false, inverse_variances, degeneracy_tolerance);
    o.max_newton_iterations =
        static_cast<int>(integer_in(max_newton_iterations, "max_newton_iterations", kMinInt, kMaxIterations));
    return finite_fit(without_gil([&] { return est::quest(p.source.points, p.target.points, o); }));
  }, py::arg("source"), py::arg("target"), py::arg("weights") = py::none(), py::arg("inverse_variances") = false,
     py::arg("degeneracy_tolerance") = 1e-7, py::arg("max_newton_iterations") = 20,
     "QUEST (Shuster and Oh 1981) with sequential rotations near pi.");
  m.def("attitude_covariance", [](const py::handle& source, const py::handle& sigmas_in) {
    const PointsArray directions = points_view(source, "source_directions");
    bool scalar = false;
    const std::vector<double> sigmas_rad = finite_values(sigmas_in, "sigmas_rad", &scalar);
    if (scalar) throw InvalidInput("sigmas_rad must be a 1-D array: one sigma per direction");
    const Eigen::Matrix3d covariance = est::attitude_covariance(directions.points, sigmas_rad);
    if (!covariance.allFinite()) {
      throw InvalidInput("attitude_covariance: the covariance is not finite in double precision (sigmas too large or too small)");
    }
    return covariance;
  }, py::arg("source_directions"), py::arg("sigmas_rad"),
     "Shuster's P = (sum sigma_i^-2 (I - s_i s_i^T))^-1, 3x3 rad^2, right tangent space.");

  m.def("bearing_eigensolver", [](const py::handle& source, const py::handle& target, const py::object& weights,
                                  const py::object& initial_rotation_in, const py::object& restarts,
                                  const py::object& restart_radius_rad) {
    const Pair p = pair_of(source, target, kSourceBearings, kTargetBearings);
    est::EigensolverOptions o;  // validated by bearing_eigensolver
    o.weights.values = weights_of(weights, p.source.points.cols(), "weights");
    const Batch initial = as_batch(initial_rotation_in, {3, 3}, "initial_rotation");
    if (!initial.single) throw InvalidInput("initial_rotation must be one (3, 3) rotation matrix");
    o.initial_rotation = rotation_at(initial, 0, "initial_rotation");
    o.restarts = static_cast<int>(integer_in(restarts, "restarts", std::numeric_limits<int>::min(), kMaxIterations));
    o.restart_radius_rad = real_number(restart_radius_rad, "restart_radius_rad");
    return finite_fit(without_gil([&] { return est::bearing_eigensolver(p.source.points, p.target.points, o); }));
  }, py::arg("source_bearings"), py::arg("target_bearings"), py::arg("weights") = py::none(),
     py::arg("initial_rotation") = Eigen::Matrix3d::Identity(), py::arg("restarts") = est::EigensolverOptions().restarts,
     py::arg("restart_radius_rad") = est::EigensolverOptions().restart_radius_rad,
     "OpenGV relative_pose::eigensolver (Kneip and Lynen 2013); local, start within ~30 degrees.");

  m.def("ransac_point_cloud", [](const py::handle& source, const py::handle& target, const py::object& threshold,
                                 const py::object& max_iterations, const py::object& probability,
                                 const py::object& seed, const py::object& translation, const py::object& refine) {
    const Pair p = pair_of(source, target);
    const est::RansacOptions o = ransac_options(threshold, max_iterations, probability, seed,
                                                flag(translation, "translation"), refine);
    return finite_fit(without_gil([&] { return est::ransac_point_cloud(p.source.points, p.target.points, o); }));
  }, py::arg("source"), py::arg("target"), py::arg("threshold") = 0.01, py::arg("max_iterations") = 1000,
     py::arg("probability") = 0.99, py::arg("seed") = 12345u, py::arg("translation") = true, py::arg("refine") = true,
     "RANSAC through OpenGV's sample consensus, refined by Kabsch on the inliers.");
  m.def("ransac_rotation_only", [](const py::handle& source, const py::handle& target, const py::object& threshold,
                                   const py::object& max_iterations, const py::object& probability,
                                   const py::object& seed, const py::object& refine) {
    const Pair p = pair_of(source, target, kSourceBearings, kTargetBearings);
    const est::RansacOptions o = ransac_options(threshold, max_iterations, probability, seed, false, refine);
    return finite_fit(without_gil([&] { return est::ransac_rotation_only(p.source.points, p.target.points, o); }));
  }, py::arg("source_bearings"), py::arg("target_bearings"), py::arg("threshold") = 0.01,
     py::arg("max_iterations") = 1000, py::arg("probability") = 0.99, py::arg("seed") = 12345u,
     py::arg("refine") = true, "RANSAC on bearing vectors (threshold in radians).");

  m.def("ceres_fit", [](const py::handle& source, const py::handle& target, const py::object& weights,
                        const py::object& translation, const py::object& directions, const py::object& loss,
                        const py::object& manifold, const py::object& max_iterations,
                        const py::object& inlier_threshold, const py::object& compute_covariance,
                        const py::object& inverse_variances) {
    const Pair p = pair_of(source, target);
    const est::RefineOptions o = refine_options(weights, p.source.points.cols(), translation, directions, loss, manifold,
                                                max_iterations, inlier_threshold, compute_covariance, inverse_variances);
    return finite_fit(without_gil([&] { return est::ceres_fit(p.source.points, p.target.points, o); }));
  }, py::arg("source"), py::arg("target"), py::arg("weights") = py::none(), py::arg("translation") = true,
     py::arg("directions") = false, py::arg("loss") = "none", py::arg("manifold") = "so3",
     py::arg("max_iterations") = 100, py::arg("inlier_threshold") = 0.0, py::arg("compute_covariance") = true,
     py::arg("inverse_variances") = false,
     "Closed form, then Levenberg-Marquardt with a robust loss ('huber:S', 'cauchy:S', 'tukey:S', ...).");
  m.def("refine_rotation", [](const py::handle& source, const py::handle& target, const py::object& initial_in,
                              const py::object& weights, const py::object& translation, const py::object& directions,
                              const py::object& loss, const py::object& manifold, const py::object& max_iterations,
                              const py::object& inlier_threshold, const py::object& compute_covariance,
                              const py::object& inverse_variances) {
    const Pair p = pair_of(source, target);
    const est::FitResult& initial = instance_of<est::FitResult>(initial_in, "initial", "FitResult");
    const est::RefineOptions o = refine_options(weights, p.source.points.cols(), translation, directions, loss, manifold,
                                                max_iterations, inlier_threshold, compute_covariance, inverse_variances);
    return finite_fit(without_gil([&] { return est::refine_rotation(p.source.points, p.target.points, initial, o); }));
  }, py::arg("source"), py::arg("target"), py::arg("initial"), py::arg("weights") = py::none(),
     py::arg("translation") = true, py::arg("directions") = false, py::arg("loss") = "none",
     py::arg("manifold") = "so3", py::arg("max_iterations") = 100, py::arg("inlier_threshold") = 0.0,
     py::arg("compute_covariance") = true, py::arg("inverse_variances") = false,
     "Levenberg-Marquardt from `initial` (any FitResult) with a robust loss; covariance from ceres::Covariance.");
}

}  // namespace python
}  // namespace rotkit
