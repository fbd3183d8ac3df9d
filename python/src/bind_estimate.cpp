// rotkit.estimate in Python: point-set fits, Wahba solvers, OpenGV bearing
// fits, RANSAC and Ceres refinement. Points and directions are (N, 3) arrays,
// one row per correspondence; the fit maps source to target,
// target_i = R source_i (+ t).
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

struct Pair {
  Eigen::Matrix3Xd source, target;
};

Pair pair_of(const py::handle& source, const py::handle& target) {
  Pair p{points_3xn(source, "source"), points_3xn(target, "target")};
  if (p.source.cols() != p.target.cols()) {
    throw InvalidInput("source has " + std::to_string(p.source.cols()) + " rows and target " +
                       std::to_string(p.target.cols()) + ": one row per correspondence in both");
  }
  return p;
}

est::FitOptions fit_options(const py::object& weights, py::ssize_t n, bool translation, bool inverse_variances,
                            double degeneracy_tolerance) {
  est::FitOptions o;
  o.weights.values = weights_of(weights, n, "weights");
  o.weights.inverse_variances = inverse_variances;
  o.estimate_translation = translation;
  o.degeneracy_tolerance = degeneracy_tolerance;
  return o;
}

using ClosedForm = est::FitResult (*)(const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&, const est::FitOptions&);

void def_point_fit(py::module_& m, const char* name, ClosedForm f, const char* doc) {
  m.def(name, [f](const py::handle& source, const py::handle& target, const py::object& weights, bool translation,
                  bool inverse_variances, double degeneracy_tolerance) {
    const Pair p = pair_of(source, target);
    const est::FitOptions o = fit_options(weights, p.source.cols(), translation, inverse_variances, degeneracy_tolerance);
    return without_gil([&] { return f(p.source, p.target, o); });
  }, py::arg("source"), py::arg("target"), py::arg("weights") = py::none(), py::arg("translation") = true,
     py::arg("inverse_variances") = false, py::arg("degeneracy_tolerance") = 1e-7, doc);
}

void def_wahba(py::module_& m, const char* name, ClosedForm f, const char* doc) {
  m.def(name, [f](const py::handle& source, const py::handle& target, const py::object& weights,
                  bool inverse_variances, double degeneracy_tolerance) {
    const Pair p = pair_of(source, target);
    const est::FitOptions o = fit_options(weights, p.source.cols(), false, inverse_variances, degeneracy_tolerance);
    return without_gil([&] { return f(p.source, p.target, o); });
  }, py::arg("source"), py::arg("target"), py::arg("weights") = py::none(), py::arg("inverse_variances") = false,
     py::arg("degeneracy_tolerance") = 1e-7, doc);
}

est::RansacOptions ransac_options(double threshold, int max_iterations, double probability, unsigned seed,
                                  bool translation, bool refine) {
  if (!(std::isfinite(threshold) && threshold > 0)) throw InvalidInput("threshold must be finite and > 0");
  if (max_iterations < 1) throw InvalidInput("max_iterations must be >= 1");
  if (!(probability > 0 && probability < 1)) throw InvalidInput("probability must be in (0, 1)");
  est::RansacOptions o;
  o.threshold = threshold;
  o.max_iterations = max_iterations;
  o.probability = probability;
  o.seed = seed;
  o.estimate_translation = translation;
  o.refine = refine;
  return o;
}

est::RefineOptions refine_options(const py::object& weights, py::ssize_t n, bool translation, bool directions,
                                  const std::string& loss, const std::string& manifold, int max_iterations,
                                  double inlier_threshold, bool compute_covariance, bool inverse_variances) {
  est::RefineOptions o;
  o.weights.values = weights_of(weights, n, "weights");
  o.weights.inverse_variances = inverse_variances;
  o.estimate_translation = translation && !directions;
  o.directions = directions;
  o.loss = est::parse_robust_loss(loss);
  if (manifold == "so3") {
    o.manifold = est::RotationManifold::so3_right;
  } else if (manifold == "eigen-quaternion") {
    o.manifold = est::RotationManifold::ceres_eigen_quaternion;
  } else {
    throw InvalidInput("manifold must be 'so3' or 'eigen-quaternion', got '" + manifold + "'");
  }
  if (max_iterations < 1) throw InvalidInput("max_iterations must be >= 1");
  if (!(std::isfinite(inlier_threshold) && inlier_threshold >= 0)) {
    throw InvalidInput("inlier_threshold must be finite and >= 0");
  }
  o.max_iterations = max_iterations;
  o.inlier_threshold = inlier_threshold;
  o.compute_covariance = compute_covariance;
  return o;
}

py::object optional_vector(bool has, const Eigen::Vector3d& v) { return has ? py::cast(v) : py::none(); }

}  // namespace

void bind_estimate(py::module_& m) {
  py::class_<est::FitResult>(m, "FitResult", "What every rotkit fit returns (rotkit::estimate::FitResult).")
      .def_property_readonly("quaternion", [](const est::FitResult& r) { return to_wxyz(r.quaternion); },
                             "R as a canonical quaternion [w, x, y, z].")
      .def_property_readonly("rotation", [](const est::FitResult& r) { return r.rotation; },
                             "R, 3x3, det +1: target = R source (+ t).")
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
      .def_property_readonly("method", [](const est::FitResult& r) { return std::string(r.method); })
      .def("__repr__", [](const est::FitResult& r) {
        return std::string("FitResult(method=") + r.method + ", quaternion=[" + std::to_string(r.quaternion.w()) +
               ", " + std::to_string(r.quaternion.x()) + ", " + std::to_string(r.quaternion.y()) + ", " +
               std::to_string(r.quaternion.z()) + "], rmse=" + std::to_string(r.rmse) + ")";
      });

  def_point_fit(m, "kabsch", &est::kabsch, "Kabsch: R (and t) by SVD, reflection-safe.");
  def_point_fit(m, "horn", &est::horn, "Horn 1987: the quaternion eigenvector of the 4x4 matrix N.");
  def_point_fit(m, "umeyama", &est::umeyama, "Umeyama 1991: rotation, translation and scale.");
  def_wahba(m, "q_method", &est::davenport_q_method, "Davenport's q-method (Wahba's problem, unit directions).");
  def_wahba(m, "wahba_svd", &est::wahba_svd, "Markley 1988: Wahba's problem by SVD.");
  def_wahba(m, "flae", &est::flae, "FLAE (Wu et al. 2018): analytic quartic root.");
  m.def("quest", [](const py::handle& source, const py::handle& target, const py::object& weights,
                    bool inverse_variances, double degeneracy_tolerance, int max_newton_iterations) {
    const Pair p = pair_of(source, target);
    est::QuestOptions o;
    static_cast<est::FitOptions&>(o) = fit_options(weights, p.source.cols(), false, inverse_variances, degeneracy_tolerance);
    if (max_newton_iterations < 1) throw InvalidInput("max_newton_iterations must be >= 1");
    o.max_newton_iterations = max_newton_iterations;
    return without_gil([&] { return est::quest(p.source, p.target, o); });
  }, py::arg("source"), py::arg("target"), py::arg("weights") = py::none(), py::arg("inverse_variances") = false,
     py::arg("degeneracy_tolerance") = 1e-7, py::arg("max_newton_iterations") = 20,
     "QUEST (Shuster and Oh 1981) with sequential rotations near pi.");
  m.def("attitude_covariance", [](const py::handle& source, const std::vector<double>& sigmas_rad) {
    return est::attitude_covariance(points_3xn(source, "source_directions"), sigmas_rad);
  }, py::arg("source_directions"), py::arg("sigmas_rad"),
     "Shuster's P = (sum sigma_i^-2 (I - s_i s_i^T))^-1, 3x3 rad^2, right tangent space.");

  m.def("bearing_rotation_only", [](const py::handle& source, const py::handle& target) {
    const Pair p = pair_of(source, target);
    return est::bearing_rotation_only(p.source, p.target);
  }, py::arg("source_bearings"), py::arg("target_bearings"), "OpenGV relative_pose::rotationOnly.");
  m.def("bearing_eigensolver", [](const py::handle& source, const py::handle& target, const py::object& weights,
                                  const Eigen::Matrix3d& initial_rotation, int restarts, double restart_radius_rad) {
    const Pair p = pair_of(source, target);
    est::EigensolverOptions o;
    o.weights.values = weights_of(weights, p.source.cols(), "weights");
    o.initial_rotation = initial_rotation;
    o.restarts = restarts;
    o.restart_radius_rad = restart_radius_rad;
    return without_gil([&] { return est::bearing_eigensolver(p.source, p.target, o); });
  }, py::arg("source_bearings"), py::arg("target_bearings"), py::arg("weights") = py::none(),
     py::arg("initial_rotation") = Eigen::Matrix3d::Identity(), py::arg("restarts") = est::EigensolverOptions().restarts,
     py::arg("restart_radius_rad") = est::EigensolverOptions().restart_radius_rad,
     "OpenGV relative_pose::eigensolver (Kneip and Lynen 2013); local, start within ~30 degrees.");

  m.def("ransac_point_cloud", [](const py::handle& source, const py::handle& target, double threshold,
                                 int max_iterations, double probability, unsigned seed, bool translation, bool refine) {
    const Pair p = pair_of(source, target);
    const est::RansacOptions o = ransac_options(threshold, max_iterations, probability, seed, translation, refine);
    return without_gil([&] { return est::ransac_point_cloud(p.source, p.target, o); });
  }, py::arg("source"), py::arg("target"), py::arg("threshold") = 0.01, py::arg("max_iterations") = 1000,
     py::arg("probability") = 0.99, py::arg("seed") = 12345u, py::arg("translation") = true, py::arg("refine") = true,
     "RANSAC through OpenGV's sample consensus, refined by Kabsch on the inliers.");
  m.def("ransac_rotation_only", [](const py::handle& source, const py::handle& target, double threshold,
                                   int max_iterations, double probability, unsigned seed, bool refine) {
    const Pair p = pair_of(source, target);
    const est::RansacOptions o = ransac_options(threshold, max_iterations, probability, seed, false, refine);
    return without_gil([&] { return est::ransac_rotation_only(p.source, p.target, o); });
  }, py::arg("source_bearings"), py::arg("target_bearings"), py::arg("threshold") = 0.01,
     py::arg("max_iterations") = 1000, py::arg("probability") = 0.99, py::arg("seed") = 12345u,
     py::arg("refine") = true, "RANSAC on bearing vectors (threshold in radians).");

  m.def("ceres_fit", [](const py::handle& source, const py::handle& target, const py::object& weights,
                        bool translation, bool directions, const std::string& loss, const std::string& manifold,
                        int max_iterations, double inlier_threshold, bool compute_covariance, bool inverse_variances) {
    const Pair p = pair_of(source, target);
    const est::RefineOptions o = refine_options(weights, p.source.cols(), translation, directions, loss, manifold,
                                                max_iterations, inlier_threshold, compute_covariance, inverse_variances);
    return without_gil([&] { return est::ceres_fit(p.source, p.target, o); });
  }, py::arg("source"), py::arg("target"), py::arg("weights") = py::none(), py::arg("translation") = true,
     py::arg("directions") = false, py::arg("loss") = "none", py::arg("manifold") = "so3",
     py::arg("max_iterations") = 100, py::arg("inlier_threshold") = 0.0, py::arg("compute_covariance") = true,
     py::arg("inverse_variances") = false,
     "Closed form, then Levenberg-Marquardt with a robust loss ('huber:S', 'cauchy:S', 'tukey:S', ...).");
  m.def("refine_rotation", [](const py::handle& source, const py::handle& target, const est::FitResult& initial,
                              const py::object& weights, bool translation, bool directions, const std::string& loss,
                              const std::string& manifold, int max_iterations, double inlier_threshold,
                              bool compute_covariance, bool inverse_variances) {
    const Pair p = pair_of(source, target);
    const est::RefineOptions o = refine_options(weights, p.source.cols(), translation, directions, loss, manifold,
                                                max_iterations, inlier_threshold, compute_covariance, inverse_variances);
    return without_gil([&] { return est::refine_rotation(p.source, p.target, initial, o); });
  }, py::arg("source"), py::arg("target"), py::arg("initial"), py::arg("weights") = py::none(),
     py::arg("translation") = true, py::arg("directions") = false, py::arg("loss") = "none",
     py::arg("manifold") = "so3", py::arg("max_iterations") = 100, py::arg("inlier_threshold") = 0.0,
     py::arg("compute_covariance") = true, py::arg("inverse_variances") = false,
     "Levenberg-Marquardt from `initial` (any FitResult) with a robust loss; covariance from ceres::Covariance.");
}

}  // namespace python
}  // namespace rotkit
