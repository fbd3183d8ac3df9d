// rotkit.register in Python: two point clouds registered without known
// correspondences (estimate/registration.h), the same library call as
// `rotkit register`. Clouds are (N, 3) arrays (rows are points) or file paths
// read by data's point-cloud readers (format from the extension, as the
// command line); the result maps source to target, target ~ R source + t.
#include <cmath>
#include <limits>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/registry.h"
#include "rotkit/core/robust_loss.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/rigid_transform.h"
#include "rotkit/estimate/registration.h"

namespace rotkit {
namespace python {

namespace {

namespace est = rotkit::estimate;

constexpr long long kMaxIterations = std::numeric_limits<int>::max();

// A cloud argument: a str / os.PathLike names a file (read with the
// data module, format from `format` or the extension); anything else is an
// (N, 3) array of points. numeric_array reads a float64 C-contiguous array in
// place; the one copy is into the PointCloud the library takes (its 3 x N
// column-major storage is the (N, 3) row-major layout, so it is a memcpy).
// What the reader passed over, as the command line words it (a warning of the run).
void read_warnings(const std::string& path, const data::PointCloudReadReport& read, std::vector<std::string>* out) {
  if (read.invalid_points > 0) {
    out->push_back(printable_for_message(path, 200) + ": " + std::to_string(read.invalid_points) +
                   " invalid (NaN) points skipped");
  }
  if (!read.note.empty()) out->push_back(printable_for_message(path, 200) + ": " + read.note);
}

PointCloud cloud_of(const py::handle& object, const char* name, const py::object& format,
                    std::vector<std::string>* warnings) {
  PointCloud cloud;
  if (PyUnicode_Check(object.ptr()) || py::hasattr(object, "__fspath__")) {
    const std::string path = path_text(object, name);
    const data::FileFormat& f = format.is_none() ? data::point_cloud_format_of(path)
                                                 : data::parse_point_cloud_format(text(format, "format"));
    data::PointCloudReadReport read;
    cloud = data::read_point_cloud_with_normals(path, f, &read);
    read_warnings(path, read, warnings);
    if (cloud.points.cols() == 0) {
      throw InvalidInput(printable_for_message(path, 200) + ": no points (an empty " + f.name + " cloud)");
    }
    return cloud;
  }
  if (!format.is_none()) {
    throw InvalidInput(std::string(name) + "_format applies to a file path, not to an array");
  }
  // (N, 3) as arrays.h reads points everywhere (float64 C-contiguous in place);
  // the cloud owns its copy, since registration keeps clouds by value.
  cloud.points = points_view(object, name).points;
  return cloud;
}

// init: None (identity), a path (a file as the command line's --init reads
// it: data::read_rigid_transform), a (4, 4) rigid transform (last row
// 0 0 0 1), a (3, 4) [R | t], or a pair (R, t) with R a (3, 3) rotation matrix (or any
// object with as_matrix(), such as rotkit.Rotation) and t a (3,) vector. The
// rotation is checked and projected as the command line's --init
// (checked_rotation within kRotationTolerance), so that both start from the
// same doubles.
void set_initial_guess(const py::object& init, est::RegistrationOptions& o) {
  if (init.is_none()) return;
  if (PyUnicode_Check(init.ptr()) || py::hasattr(init, "__fspath__")) {  // a file, as the command line's --init
    const data::RigidTransform x = data::read_rigid_transform(path_text(init, "init"));
    o.initial_rotation = x.rotation;
    o.initial_translation = x.translation;
    return;
  }
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  const bool pair = (py::isinstance<py::tuple>(init) || py::isinstance<py::list>(init)) && py::len(init) == 2;
  if (pair) {
    const py::sequence parts = init.cast<py::sequence>();
    py::object rotation = parts[0];
    if (py::hasattr(rotation, "as_matrix")) rotation = rotation.attr("as_matrix")();
    const Array ra = numeric_array(rotation, "init rotation");
    if (ra.ndim() != 2 || ra.shape(0) != 3 || ra.shape(1) != 3) {
      throw InvalidInput("init: (R, t) needs R of shape (3, 3)");
    }
    const Array ta = numeric_array(parts[1], "init translation");
    if (ta.ndim() != 1 || ta.shape(0) != 3) throw InvalidInput("init: (R, t) needs t of shape (3,)");
    r = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(ra.data());
    t = Eigen::Map<const Eigen::Vector3d>(ta.data());
  } else {
    const Array a = numeric_array(init, "init");
    if (a.ndim() != 2 || a.shape(1) != 4 || (a.shape(0) != 4 && a.shape(0) != 3)) {
      throw InvalidInput("init must be a (4, 4) transform, a (3, 4) [R | t], a pair (R, t) or a file path");
    }
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>> m(a.data(), a.shape(0), 4);
    if (a.shape(0) == 4) {
      const Eigen::RowVector4d last = m.row(3);
      try {
        data::check_rigid_last_row(last.data());
      } catch (const InvalidInput& e) {
        throw InvalidInput(std::string("init: ") + e.what());
      }
    }
    r = m.topLeftCorner<3, 3>();
    t = m.block<3, 1>(0, 3);
  }
  if (!t.allFinite()) throw InvalidInput("init: the translation is not finite");
  o.initial_rotation = checked_rotation(r, kRotationTolerance, "init: the rotation");
  o.initial_translation = t;
}

Eigen::Matrix4d transform_of(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  return data::to_matrix(data::RigidTransform{r, t});
}

std::string registry_list(const char* last_separator) {
  std::string out;
  const auto& table = est::registration_methods();
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (i) out += i + 1 == table.size() ? last_separator : ", ";
    out += table[i].name;
  }
  return out;
}

std::string local_method_list() {
  std::string out;
  for (const auto& m : est::registration_methods()) {
    if (!m.needs_initial_guess) continue;
    if (!out.empty()) out += ", ";
    out += m.name;
  }
  return out;
}

}  // namespace

void bind_register(py::module_& m) {
  py::class_<est::DegeneracyReport>(m, "DegeneracyReport",
                                    "Directions the geometry does not constrain (rotkit::estimate::DegeneracyReport): "
                                    "the eigen-decomposition of the final 6x6 Gauss-Newton Hessian over (e, d).")
      .def_readonly("eigenvalues", &est::DegeneracyReport::eigenvalues,
                    "Ascending, the translation block scaled by the cloud's RMS radius (unit-free).")
      .def_readonly("eigenvectors", &est::DegeneracyReport::eigenvectors, "Columns, (e, d) order.")
      .def_readonly("relative_threshold", &est::DegeneracyReport::relative_threshold)
      .def_readonly("degenerate", &est::DegeneracyReport::degenerate)
      .def_readonly("free_directions", &est::DegeneracyReport::free_directions,
                    "One line per free direction, e.g. 'translation along (0, 0, 1)'; empty when constrained.")
      .def("__repr__", [](const est::DegeneracyReport& d) {
        std::string out = std::string("DegeneracyReport(degenerate=") + (d.degenerate ? "True" : "False") +
                          ", free_directions=[";
        for (std::size_t k = 0; k < d.free_directions.size(); ++k) {
          out += (k ? ", '" : "'") + d.free_directions[k] + "'";
        }
        return out + "])";
      });

  py::class_<est::RegistrationResult>(
      m, "RegistrationResult",
      "What rotkit.register returns (rotkit::estimate::RegistrationResult): target ~ R source + t.")
      .def_property_readonly("rotation", [](const est::RegistrationResult& r) { return result_rotation(r.quaternion); },
                             "R as a rotkit.Rotation (as FitResult.rotation and MeanResult.rotation): "
                             "target ~ R source + t.")
      .def_property_readonly("matrix", [](const est::RegistrationResult& r) { return r.rotation; },
                             "R, 3x3, det +1: target ~ R @ source + t.")
      .def_property_readonly("quaternion", [](const est::RegistrationResult& r) {
        return result_quaternion(r.quaternion, QuatOrder::wxyz);
      }, "R as a canonical quaternion [w, x, y, z]; call it for another order: r.quaternion(order='xyzw').")
      .def_property_readonly("translation", [](const est::RegistrationResult& r) { return r.translation; })
      .def_property_readonly("transformation",
                             [](const est::RegistrationResult& r) { return transform_of(r.rotation, r.translation); },
                             "The 4x4 [R t; 0 0 0 1].")
      .def_readonly("fitness", &est::RegistrationResult::fitness,
                    "Share of the source points with a target point within max_distance (Open3D's fitness).")
      .def_readonly("inlier_rmse", &est::RegistrationResult::inlier_rmse,
                    "RMS distance over those correspondences (Open3D's inlier_rmse).")
      .def_readonly("correspondences", &est::RegistrationResult::correspondences)
      .def_readonly("max_distance", &est::RegistrationResult::max_correspondence_distance,
                    "The correspondence distance used at the finest level (automatic or given).")
      .def_readonly("iterations", &est::RegistrationResult::iterations, "Summed over the voxel levels.")
      .def_readonly("converged", &est::RegistrationResult::converged)
      .def_property_readonly("covariance", [](const est::RegistrationResult& r) -> py::object {
        return r.has_covariance ? py::cast(r.covariance) : py::none();
      }, "6x6 over the right perturbation xi = (e, d): R_true = R exp(e), t_true = t + R d (rad^2, rad*unit, "
         "unit^2); None when the Hessian is singular.")
      .def_readonly("degeneracy", &est::RegistrationResult::degeneracy)
      .def_property_readonly("coarse", [](const est::RegistrationResult& r) -> py::object {
        if (!r.has_coarse) return py::none();
        py::dict d;
        d["rotation"] = r.coarse_rotation;
        d["quaternion"] = to_wxyz(quat_from_matrix(r.coarse_rotation));
        d["translation"] = r.coarse_translation;
        d["feature_matches"] = r.feature_matches;
        d["inliers"] = r.coarse_inliers;
        d["voxel_size"] = r.coarse_voxel_size;
        return std::move(d);
      }, "The global method's coarse alignment before ICP (rotation, quaternion, translation, feature_matches, "
         "inliers, voxel_size of the features); None for the local methods.")
      .def_property_readonly("method", [](const est::RegistrationResult& r) { return std::string(r.method); })
      .def_readonly("refinement", &est::RegistrationResult::refinement,
                    "The robust refinement after least squares, in words ('' when none).")
      .def_readonly("warnings", &est::RegistrationResult::warnings)
      .def("__repr__", [](const est::RegistrationResult& r) {
        return std::string("RegistrationResult(method=") + r.method + ", angle_deg=" +
               format_number(rotvec_from_matrix(r.rotation).norm() * kDegreesPerRadian) +
               ", fitness=" + format_number(r.fitness) + ", inlier_rmse=" + format_number(r.inlier_rmse) +
               ", converged=" + (r.converged ? "True" : "False") + ")";
      });

  m.def("registration_methods", [] {
    py::list out;
    for (const est::RegistrationMethodInfo& method : est::registration_methods()) {
      py::dict d;
      d["name"] = method.name;
      d["summary"] = method.summary;
      d["needs_initial_guess"] = method.needs_initial_guess;
      out.append(d);
    }
    return out;
  }, "The registry of `rotkit register --method` (name, summary, needs_initial_guess), in the order of help texts.");

  m.def("gicp_covariance_models", [] {
    py::list out;
    for (const est::GicpCovarianceInfo& model : est::gicp_covariance_models()) {
      py::dict d;
      d["name"] = model.name;
      d["summary"] = model.summary;
      out.append(d);
    }
    return out;
  }, "The covariance models of generalized ICP (`rotkit register --gicp-covariance`, register(gicp_covariance=...)): "
     "name and summary, the default first.");

  static const std::string doc =
      "Registers `source` onto `target` without known correspondences: the rigid transform with "
      "target ~ R source + t (the library call of `rotkit register`, same options, same answers). "
      "source, target: (N, 3) arrays of points, or file paths (" +
      data::file_format_names(data::FormatUse::read_point_clouds, ", ") +
      "; format from the extension unless source_format / target_format). method: " + registry_list(" or ") +
      " (registration_methods()). init (local methods only): None (identity), a (4, 4) transform, a (3, 4) "
      "[R | t], a pair (R, t) or the path of a file as `rotkit register --init` reads it. voxel: None, a size or sizes from coarse to fine (one ICP run each). "
      "max_distance: None (automatic) or the correspondence distance. loss: 'none' or 'NAME:SCALE', SCALE in "
      "data units. overlap: trimmed ICP's kept fraction in (0, 1]. translation=False: rotation only about the "
      "origin (local methods). gicp_covariance: None (the default model) or a name of gicp_covariance_models(), "
      "method 'generalized' only. threads: 0 = every hardware thread. Returns a RegistrationResult; bad input "
      "raises InvalidInput (a ValueError) with the library's message, a bad file ParseError (FILE:LINE).";
  m.def("register", [](const py::handle& source_in, const py::handle& target_in, const py::object& method_in,
                       const py::object& init, const py::object& voxel, const py::object& max_distance,
                       const py::object& loss, const py::object& overlap, const py::object& max_iterations,
                       const py::object& translation_in, const py::object& threads, const py::object& source_format,
                       const py::object& target_format, const py::object& gicp_covariance) {
    const std::string method_name = text(method_in, "method");
    const est::RegistrationMethodInfo* method = find_in_registry(est::registration_methods(), method_name);
    if (method == nullptr) {
      throw InvalidInput("method must be " + registry_list(" or ") + ", got " + quote_for_message(method_name));
    }
    est::RegistrationOptions o;  // validated by register_point_clouds (InvalidInput naming the field)
    o.method = method->method;
    const bool translation = flag(translation_in, "translation");
    if (!method->needs_initial_guess && !init.is_none()) {
      throw InvalidInput(std::string("method ") + method->name + " takes no initial guess (init applies to " +
                         local_method_list() + ")");
    }
    if (!method->needs_initial_guess && !translation) {
      throw InvalidInput(std::string("translation=False applies to ") + local_method_list() + ", not to method " +
                         method->name);
    }
    set_initial_guess(init, o);
    if (!gicp_covariance.is_none()) {
      const std::string model = text(gicp_covariance, "gicp_covariance");
      const est::GicpCovarianceInfo* info = find_in_registry(est::gicp_covariance_models(), model);
      if (info == nullptr) {
        throw InvalidInput("gicp_covariance must be " + registry_names(est::gicp_covariance_models(), " or ") +
                           ", got " + quote_for_message(model));
      }
      if (method->method != est::RegistrationMethod::generalized) {
        throw InvalidInput(std::string("gicp_covariance applies to method generalized, not to method ") + method->name);
      }
      o.gicp_covariance = info->model;
    }
    if (!voxel.is_none()) {
      bool scalar = false;
      o.voxel_sizes = finite_values(voxel, "voxel", &scalar);
    }
    if (!max_distance.is_none()) {
      o.max_correspondence_distance = real_number(max_distance, "max_distance");
      if (!(o.max_correspondence_distance > 0.0) || !std::isfinite(o.max_correspondence_distance)) {
        throw InvalidInput("max_distance must be finite and > 0 (None: automatic), got " +
                           format_number(o.max_correspondence_distance));
      }
    }
    o.loss = parse_robust_loss(text(loss, "loss"));
    o.overlap = real_number(overlap, "overlap");
    o.max_iterations = static_cast<int>(integer_in(max_iterations, "max_iterations", std::numeric_limits<int>::min(),
                                                   kMaxIterations));
    o.estimate_translation = translation;
    o.threads = static_cast<int>(integer_in(threads, "threads", std::numeric_limits<int>::min(), kMaxIterations));
    std::vector<std::string> warnings;
    const PointCloud source = cloud_of(source_in, "source", source_format, &warnings);
    const PointCloud target = cloud_of(target_in, "target", target_format, &warnings);
    est::RegistrationResult r = without_gil([&] { return est::register_point_clouds(source, target, o); });
    r.warnings.insert(r.warnings.begin(), warnings.begin(), warnings.end());
    return r;
  }, py::arg("source"), py::arg("target"), py::arg("method") = "point-to-point", py::arg("init") = py::none(),
     py::arg("voxel") = py::none(), py::arg("max_distance") = py::none(), py::arg("loss") = "none",
     py::arg("overlap") = est::RegistrationOptions().overlap,
     py::arg("max_iterations") = est::RegistrationOptions().max_iterations, py::arg("translation") = true,
     py::arg("threads") = 0, py::arg("source_format") = py::none(), py::arg("target_format") = py::none(),
     py::arg("gicp_covariance") = py::none(), doc.c_str());
}

}  // namespace python
}  // namespace rotkit
