// Batched kernels behind rotkit.Rotation's mean / reduce / align_vectors and
// rotkit.Slerp / rotkit.RotationSpline (python/rotkit/_rotation_ops.py,
// python/rotkit/_interpolate.py): `_rotkit._rotops_*` functions on (..., 4)
// scalar-LAST quaternion buffers (scipy's storage, Rotation's `_quat`), read in
// place as C-contiguous float64 with the GIL released.
//
// The math is the libraries': average's accumulator (mean), core's
// rotation_group.h (reduce) and rotvec_spline.h (Slerp, RotationSpline),
// estimate's vector_alignment.h (align_vectors), all with scipy's signs. What
// is here: shape checks, the output arrays and the GIL release. The Python
// side checks arguments (with scipy's messages).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "rotkit/average/accumulator.h"
#include "rotkit/core/error.h"
#include "rotkit/core/rotation_group.h"
#include "rotkit/core/rotvec_spline.h"
#include "rotkit/core/scipy_convention.h"
#include "rotkit/estimate/vector_alignment.h"

namespace rotkit {
namespace python {

namespace {

namespace py = pybind11;
using In = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Vec = Eigen::Vector3d;
using Mat = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;


In vector_of(py::ssize_t n) { return In(std::vector<py::ssize_t>{n}); }

// The kernels are private (the Python side shapes their arguments), but a
// wrong call must raise, never read out of bounds: each argument's shape is
// checked, -1 standing for any extent, `at_least` for the first one.
void require_shape(const In& a, std::vector<py::ssize_t> shape, const char* name, py::ssize_t at_least = 0) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size()) && (a.ndim() == 0 || a.shape(0) >= at_least);
  for (std::size_t d = 0; ok && d < shape.size(); ++d) {
    ok = shape[d] < 0 || a.shape(static_cast<py::ssize_t>(d)) == shape[d];
  }
  if (!ok) throw InvalidInput(std::string("rotation kernel: `") + name + "` has the wrong shape");
}

// ---- Rotation.mean: Markley's quaternion-eigen mean per group ----
// quat (G, M, 4), weights (G, M) or None -> (G, 4) canonical. The dominant
// eigenvector of sum w q q^T minimizes sum w ||R_i - M||_F^2 (the chordal L2
// mean scipy documents: ||R_i - M||_F^2 = 8 sin^2(theta_i / 2) = 8 (1 - (q_i . m)^2)),
// through average's streaming accumulator (scale-free weights; InvalidInput
// for a group without positive weight or a NaN/Inf/negative weight).
In quat_mean_groups(const In& quat, const py::object& weights_in) {
  require_shape(quat, {-1, -1, 4}, "quat");
  const py::ssize_t groups = quat.shape(0), members = quat.shape(1);
  In weights;
  const bool weighted = !weights_in.is_none();
  if (weighted) {
    weights = weights_in.cast<In>();
    require_shape(weights, {groups, members}, "weights");
  }
  In out(std::vector<py::ssize_t>{groups, 4});
  const double* q = quat.data();
  const double* w = weighted ? weights.data() : nullptr;
  double* o = out.mutable_data();
  {
    py::gil_scoped_release released;
    for (py::ssize_t g = 0; g < groups; ++g) {
      // Rotation's quaternions are unit (from_quat normalizes): the norm check cannot fire.
      average::QuaternionEigenAccumulator accumulator(0.5);
      for (py::ssize_t i = 0; i < members; ++i) {
        const py::ssize_t k = g * members + i;
        accumulator.add(scipy_convention::quat_from_xyzw(q + 4 * k), w ? w[k] : 1.0);
      }
      scipy_convention::write_xyzw(o + 4 * g, accumulator.result().rotation);
    }
  }
  return out;
}

// ---- Rotation.reduce (core's reduce_by_groups) ----
py::tuple reduce_kernel(const In& p_in, const In& l_in, const In& r_in) {
  require_shape(p_in, {-1, 4}, "p");
  require_shape(l_in, {-1, 4}, "left", 1);
  require_shape(r_in, {-1, 4}, "right", 1);
  const py::ssize_t n = p_in.shape(0);
  In out(std::vector<py::ssize_t>{n, 4});
  py::array_t<std::int64_t> li(n), ri(n);
  {
    py::gil_scoped_release released;
    reduce_by_groups(p_in.data(), static_cast<std::size_t>(n), l_in.data(), static_cast<std::size_t>(l_in.shape(0)),
                     r_in.data(), static_cast<std::size_t>(r_in.shape(0)), out.mutable_data(), li.mutable_data(),
                     ri.mutable_data());
  }
  return py::make_tuple(out, li, ri);
}

// ---- Rotation.create_group (core's rotation_group_quats) ----
In create_group(const std::string& symbol, int order, int axis) {
  if (symbol.size() != 1) throw InvalidInput("rotation kernel: the group symbol must be one character");
  const std::vector<double> rows = rotation_group_quats(symbol[0], order, axis);
  In out(std::vector<py::ssize_t>{static_cast<py::ssize_t>(rows.size() / 4), 4});
  std::copy(rows.begin(), rows.end(), out.mutable_data());
  return out;
}

// ---- Rotation.align_vectors (estimate's vector_alignment.h) ----
py::tuple align_result(const estimate::VectorAlignment& r, bool with_sensitivity) {
  In quat = vector_of(4);
  scipy_convention::write_xyzw(quat.mutable_data(), r.rotation);
  if (!with_sensitivity) return py::make_tuple(quat, r.rssd);
  In sens(std::vector<py::ssize_t>{3, 3});
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(sens.mutable_data()) = r.sensitivity;
  return py::make_tuple(quat, r.rssd, sens, r.poorly_defined);
}

// Returns (quat xyzw, rssd, sensitivity (3, 3), poorly_defined).
py::tuple align_svd(const In& a_in, const In& b_in, const In& w_in) {
  require_shape(a_in, {-1, 3}, "a", 1);
  const py::ssize_t n = a_in.shape(0);
  require_shape(b_in, {n, 3}, "b");
  require_shape(w_in, {n}, "weights");
  estimate::VectorAlignment r;
  {
    py::gil_scoped_release released;
    r = estimate::align_vectors_svd(a_in.data(), b_in.data(), w_in.data(), static_cast<std::size_t>(n));
  }
  return align_result(r, true);
}

// Returns (quat xyzw, rssd).
py::tuple align_primary(const In& a_in, const In& b_in, const In& w_in, py::ssize_t primary, bool zero_primary_in_rssd) {
  require_shape(a_in, {-1, 3}, "a", 1);
  const py::ssize_t n = a_in.shape(0);
  require_shape(b_in, {n, 3}, "b");
  require_shape(w_in, {n}, "weights");
  if (primary < 0 || primary >= n) throw InvalidInput("rotation kernel: `primary` is out of range");
  estimate::VectorAlignment r;
  {
    py::gil_scoped_release released;
    r = estimate::align_vectors_primary(a_in.data(), b_in.data(), w_in.data(), static_cast<std::size_t>(n),
                                        static_cast<std::size_t>(primary), zero_primary_in_rssd);
  }
  return align_result(r, false);
}

// ---- Slerp and RotationSpline (core's rotvec_spline.h) ----
In relative_rotvecs(const In& quat) {
  require_shape(quat, {-1, 4}, "quat");
  const py::ssize_t n = quat.shape(0);
  In out(std::vector<py::ssize_t>{n > 0 ? n - 1 : 0, 3});
  {
    py::gil_scoped_release released;
    keyframe_rotvecs(quat.data(), static_cast<std::size_t>(n), out.mutable_data());
  }
  return out;
}

// The Python side has checked every t to lie in [t_0, t_n].
In slerp_eval(const In& times_in, const In& keys_in, const In& rotvecs_in, const In& t_in) {
  require_shape(times_in, {-1}, "times", 2);
  const py::ssize_t n = times_in.shape(0);
  require_shape(keys_in, {n, 4}, "keys");
  require_shape(rotvecs_in, {n - 1, 3}, "rotvecs");
  require_shape(t_in, {-1}, "t");
  const py::ssize_t m = t_in.shape(0);
  In out(std::vector<py::ssize_t>{m, 4});
  {
    py::gil_scoped_release released;
    slerp_evaluate(times_in.data(), keys_in.data(), rotvecs_in.data(), static_cast<std::size_t>(n), t_in.data(),
                   static_cast<std::size_t>(m), out.mutable_data());
  }
  return out;
}

In spline_fit(const In& times_in, const In& keys_in) {
  require_shape(times_in, {-1}, "times", 2);
  const py::ssize_t n = times_in.shape(0);
  require_shape(keys_in, {n, 4}, "keys");
  In out(std::vector<py::ssize_t>{n - 1, 3, 3});
  {
    py::gil_scoped_release released;
    rotvec_spline_fit(times_in.data(), keys_in.data(), static_cast<std::size_t>(n), out.mutable_data());
  }
  return out;
}

In spline_eval(const In& times_in, const In& keys_in, const In& coeff_in, const In& t_in, int order) {
  require_shape(times_in, {-1}, "times", 2);
  const py::ssize_t n = times_in.shape(0);
  require_shape(keys_in, {n, 4}, "keys");
  require_shape(coeff_in, {n - 1, 3, 3}, "coefficients");
  require_shape(t_in, {-1}, "t");
  if (order < 0 || order > 2) throw InvalidInput("rotation kernel: `order` must be 0, 1 or 2");
  const py::ssize_t m = t_in.shape(0);
  In out(std::vector<py::ssize_t>{m, order == 0 ? 4 : 3});
  {
    py::gil_scoped_release released;
    rotvec_spline_evaluate(times_in.data(), keys_in.data(), coeff_in.data(), static_cast<std::size_t>(n), t_in.data(),
                           static_cast<std::size_t>(m), order, out.mutable_data());
  }
  return out;
}

}  // namespace

void bind_rotation_ops(py::module_& m) {
  m.def("_rotops_quat_mean", &quat_mean_groups, py::arg("quat"), py::arg("weights"),
        "(G, M, 4) xyzw, (G, M) weights or None -> (G, 4): Markley's mean of each group (canonical).");
  m.def("_rotops_reduce", &reduce_kernel, py::arg("p"), py::arg("left"), py::arg("right"),
        "(N, 4), (L, 4), (R, 4) xyzw -> (l p r (N, 4), l index (N,), r index (N,)) of the smallest angle.");
  m.def("_rotops_create_group", &create_group, py::arg("symbol"), py::arg("order"), py::arg("axis"),
        "scipy's create_group: 'T', 'O', 'I', 'C' (order n) or 'D' (2n) about axis 0..2 -> (n, 4) xyzw.");
  m.def("_rotops_align_svd", &align_svd, py::arg("a"), py::arg("b"), py::arg("weights"),
        "scipy's align_vectors by SVD: (quat xyzw, rssd, sensitivity, poorly_defined).");
  m.def("_rotops_align_primary", &align_primary, py::arg("a"), py::arg("b"), py::arg("weights"), py::arg("primary"),
        py::arg("zero_primary_in_rssd"), "scipy's align_vectors with a primary pair: (quat xyzw, rssd).");
  m.def("_rotops_relative_rotvecs", &relative_rotvecs, py::arg("quat"),
        "(N, 4) xyzw -> (N-1, 3): rotation vectors of q_k^-1 q_{k+1} (|r| <= pi).");
  m.def("_rotops_slerp_eval", &slerp_eval, py::arg("times"), py::arg("keys"), py::arg("rotvecs"), py::arg("t"),
        "Slerp at t (checked to lie within times) -> (M, 4) xyzw.");
  m.def("_rotops_spline_fit", &spline_fit, py::arg("times"), py::arg("keys"),
        "RotationSpline coefficients (N-1, 3, 3) for keyframes (N, 4) xyzw at strictly increasing times.");
  m.def("_rotops_spline_eval", &spline_eval, py::arg("times"), py::arg("keys"), py::arg("coefficients"), py::arg("t"),
        py::arg("order"), "RotationSpline at t: order 0 quaternions (M, 4), 1 rates (M, 3), 2 accelerations (M, 3).");
}

}  // namespace python
}  // namespace rotkit
