// rotkit.core in Python: conversions, exp/log, Euler angles, composition,
// interpolation, distances, projection, random rotations and the SO(3)
// spline, each vectorized over a leading batch axis.
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/core/types.h"
#include "rotkit/core/core.h"

namespace rotkit {
namespace python {

namespace {

using Vec = Eigen::Vector3d;
using Mat = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

AngleUnit unit_of(const py::handle& degrees) {
  return flag(degrees, "degrees") ? AngleUnit::degrees : AngleUnit::radians;
}
constexpr long long kMaxIterations = std::numeric_limits<int>::max();

// One rotation-valued map over a batch: read item i, write item i (finite).
template <typename Read, typename Write>
Array map_batch(const Batch& in, const std::vector<py::ssize_t>& out_shape, Read&& read, Write&& write) {
  Array out = new_batch(in.count, in.single, out_shape);
  for (py::ssize_t i = 0; i < in.count; ++i) write(out, i, finite_result(read(i), in, i));
  return out;
}

// map_batch into quaternions (canonical, in order o), 3-vectors or 3x3 matrices.
template <typename Read>
Array to_quaternions(const Batch& in, QuatOrder o, Read&& read) {
  return map_batch(in, {4}, read, [o](Array& out, py::ssize_t i, const Quat& v) { put_quaternion(out, i, v, o); });
}
template <typename Read>
Array to_vectors(const Batch& in, Read&& read) {
  return map_batch(in, {3}, read, [](Array& out, py::ssize_t i, const Vec& v) { put_vector(out, i, v); });
}
template <typename Read>
Array to_matrices(const Batch& in, Read&& read) {
  return map_batch(in, {3, 3}, read, [](Array& out, py::ssize_t i, const Mat& v) { put_matrix(out, i, v); });
}

// Interpolation q0 -> q1 at parameters t (scalar or 1-D), q0 and q1 single or batches of one count.
template <typename F>
Array interpolate(const py::handle& q0_in, const py::handle& q1_in, const py::handle& t_in, const py::object& order,
                  F&& f) {
  const QuatOrder o = parse_order(order);
  const Batch q0 = as_batch(q0_in, {4}, "q0"), q1 = as_batch(q1_in, {4}, "q1");
  bool t_single = true;
  const std::vector<double> t = finite_values(t_in, "t", &t_single);
  py::ssize_t n = broadcast_count(q0, q1, "q0", "q1");
  const bool pairs_single = q0.single && q1.single;
  if (!pairs_single && !t_single && static_cast<py::ssize_t>(t.size()) != n) {
    throw InvalidInput("t has " + std::to_string(t.size()) + " entries for " + std::to_string(n) +
                       " quaternion pairs: give one t, or one per pair");
  }
  if (pairs_single) n = static_cast<py::ssize_t>(t.size());
  Array out = new_batch(n, pairs_single && t_single, {4});
  for (py::ssize_t i = 0; i < n; ++i) {
    const Quat a = quaternion_at(q0, pick(q0, i), o, "q0"), b = quaternion_at(q1, pick(q1, i), o, "q1");
    put_quaternion(out, i, f(a, b, t[t_single ? 0 : static_cast<std::size_t>(i)]), o);
  }
  return out;
}

// Pairwise scalar function of two rotation batches (quaternions).
template <typename F>
py::object pairwise(const py::handle& a_in, const py::handle& b_in, const py::object& order, F&& f) {
  const QuatOrder o = parse_order(order);
  const Batch a = as_batch(a_in, {4}, "a"), b = as_batch(b_in, {4}, "b");
  const py::ssize_t n = broadcast_count(a, b, "a", "b");
  if (a.single && b.single) return py::float_(f(quaternion_at(a, 0, o, "a"), quaternion_at(b, 0, o, "b")));
  Array out(std::vector<py::ssize_t>{n});
  for (py::ssize_t i = 0; i < n; ++i) {
    out.mutable_data()[i] = f(quaternion_at(a, pick(a, i), o, "a"), quaternion_at(b, pick(b, i), o, "b"));
  }
  return std::move(out);
}

template <typename F>
Array quat_binary(const py::handle& a_in, const py::handle& b_in, const py::object& order, F&& f) {
  const QuatOrder o = parse_order(order);
  const Batch a = as_batch(a_in, {4}, "a"), b = as_batch(b_in, {4}, "b");
  const py::ssize_t n = broadcast_count(a, b, "a", "b");
  Array out = new_batch(n, a.single && b.single, {4});
  for (py::ssize_t i = 0; i < n; ++i) {
    put_quaternion(out, i, f(quaternion_at(a, pick(a, i), o, "a"), quaternion_at(b, pick(b, i), o, "b")), o);
  }
  return out;
}

// Jacobian-like maps of 3-vectors to 3x3 matrices.
template <typename F>
Array vector_to_matrix(const py::handle& w_in, F&& f) {
  const Batch w = as_batch(w_in, {3}, "w");
  return to_matrices(w, [&](py::ssize_t i) { return f(vector_at(w, i, "w")); });
}

class PySpline {
 public:
  PySpline(const py::handle& times_in, const py::handle& keyframes_in, const py::object& order,
           const py::object& max_iterations, const py::object& tolerance_rad_in)
      : order_(parse_order(order)) {
    const double tolerance_rad = real_number(tolerance_rad_in, "tolerance_rad");
    if (!(std::isfinite(tolerance_rad) && tolerance_rad > 0)) {
      throw InvalidInput("tolerance_rad must be finite and > 0");
    }
    bool single = false;
    const std::vector<double> times = finite_values(times_in, "times", &single);
    const Batch k = as_batch(keyframes_in, {4}, "keyframes");
    if (k.single || single) throw InvalidInput("CubicBSpline needs a 1-D array of times and (N, 4) keyframes");
    std::vector<Quat> keys;
    for (py::ssize_t i = 0; i < k.count; ++i) keys.push_back(quaternion_at(k, i, order_, "keyframes"));
    CubicBSplineSO3<double>::FitOptions options;
    options.max_iterations = static_cast<int>(integer_in(max_iterations, "max_iterations", 1, kMaxIterations));
    options.tolerance_rad = tolerance_rad;
    spline_ = CubicBSplineSO3<double>::fit_through(times, keys, options, &report_);
  }
  Array value(const py::handle& t_in) const {
    bool single = true;
    const std::vector<double> t = finite_values(t_in, "t", &single);
    Array out = new_batch(static_cast<py::ssize_t>(t.size()), single, {4});
    for (std::size_t i = 0; i < t.size(); ++i) put_quaternion(out, static_cast<py::ssize_t>(i), spline_.value(t[i]), order_);
    return out;
  }
  Array angular_velocity(const py::handle& t_in, const py::object& world_in) const {
    const bool world = flag(world_in, "world");
    bool single = true;
    const std::vector<double> t = finite_values(t_in, "t", &single);
    Array out = new_batch(static_cast<py::ssize_t>(t.size()), single, {3});
    for (std::size_t i = 0; i < t.size(); ++i) {
      put_vector(out, static_cast<py::ssize_t>(i),
                 world ? spline_.angular_velocity_world(t[i]) : spline_.angular_velocity(t[i]));
    }
    return out;
  }
  Array control_points() const {
    const auto& c = spline_.control_points();
    Array out = new_batch(static_cast<py::ssize_t>(c.size()), false, {4});
    for (std::size_t i = 0; i < c.size(); ++i) put_quaternion(out, static_cast<py::ssize_t>(i), c[i], order_);
    return out;
  }
  const CubicBSplineSO3<double>::FitReport& report() const { return report_; }

 private:
  QuatOrder order_;
  CubicBSplineSO3<double> spline_;
  CubicBSplineSO3<double>::FitReport report_;
};

}  // namespace

void bind_core(py::module_& m) {
  const auto order = py::arg("order") = "wxyz";

  // ---- conversions ----
  m.def("canonical", [](const py::handle& q_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch q = as_batch(q_in, {4}, "q");
    return to_quaternions(q, o, [&](py::ssize_t i) { return quaternion_at(q, i, o, "q"); });
  }, py::arg("q"), order, "Unit, canonical (w >= 0) quaternions: q normalized, sign fixed.");
  m.def("quat_from_matrix", [](const py::handle& r_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch r = as_batch(r_in, {3, 3}, "matrix");
    return to_quaternions(r, o, [&](py::ssize_t i) { return quat_from_matrix(rotation_at(r, i, "matrix")); });
  }, py::arg("matrix"), order, "Quaternions of rotation matrices (3, 3) or (N, 3, 3); each checked to be a rotation.");
  m.def("matrix_from_quat", [](const py::handle& q_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch q = as_batch(q_in, {4}, "q");
    return to_matrices(q, [&](py::ssize_t i) { return matrix_from_quat(quaternion_at(q, i, o, "q")); });
  }, py::arg("q"), order, "Rotation matrices (3, 3) or (N, 3, 3) of quaternions (normalized first).");
  m.def("quat_from_rotvec", [](const py::handle& w_in, const py::object& order, const py::object& degrees) {
    const QuatOrder o = parse_order(order);
    const double scale = flag(degrees, "degrees") ? kRadiansPerDegree : 1.0;
    const Batch w = as_batch(w_in, {3}, "rotvec");
    return to_quaternions(w, o, [&](py::ssize_t i) {
      return quat_from_rotvec(Vec(vector_at(w, i, "rotvec") * scale));
    });
  }, py::arg("rotvec"), order, py::arg("degrees") = false, "Quaternions of rotation vectors theta * n (SO(3) exp).");
  m.def("rotvec_from_quat", [](const py::handle& q_in, const py::object& order, const py::object& degrees) {
    const QuatOrder o = parse_order(order);
    const double scale = flag(degrees, "degrees") ? kRadiansPerDegree : 1.0;
    const Batch q = as_batch(q_in, {4}, "q");
    return to_vectors(q, [&](py::ssize_t i) {
      return Vec(rotvec_from_quat(quaternion_at(q, i, o, "q")) / scale);
    });
  }, py::arg("q"), order, py::arg("degrees") = false, "Rotation vectors theta * n, theta in [0, pi].");
  m.def("matrix_from_rotvec", [](const py::handle& w_in) {
    const Batch w = as_batch(w_in, {3}, "rotvec");
    return to_matrices(w, [&](py::ssize_t i) { return matrix_from_rotvec(vector_at(w, i, "rotvec")); });
  }, py::arg("rotvec"), "Rotation matrices of rotation vectors (Rodrigues through the quaternion).");
  m.def("rotvec_from_matrix", [](const py::handle& r_in) {
    const Batch r = as_batch(r_in, {3, 3}, "matrix");
    return to_vectors(r, [&](py::ssize_t i) { return rotvec_from_matrix(rotation_at(r, i, "matrix")); });
  }, py::arg("matrix"), "Rotation vectors of rotation matrices, |w| in [0, pi].");
  m.def("quat_from_mrp", [](const py::handle& p_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch p = as_batch(p_in, {3}, "mrp");
    return to_quaternions(p, o, [&](py::ssize_t i) { return quat_from_mrp(vector_at(p, i, "mrp")); });
  }, py::arg("mrp"), order, "Quaternions of modified Rodrigues parameters p = n tan(theta / 4).");
  m.def("mrp_from_quat", [](const py::handle& q_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch q = as_batch(q_in, {4}, "q");
    return to_vectors(q, [&](py::ssize_t i) { return mrp_from_quat(quaternion_at(q, i, o, "q")); });
  }, py::arg("q"), order, "Modified Rodrigues parameters of the canonical quaternion (|p| <= 1).");

  // ---- Euler angles: all 12 sequences, intrinsic (upper case) or extrinsic (lower case) ----
  m.def("quat_from_euler", [](const py::handle& a_in, const py::object& seq, const py::object& degrees, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const EulerSequence s = EulerSequence::parse(text(seq, "seq"));
    const AngleUnit unit = unit_of(degrees);
    const Batch a = as_batch(a_in, {3}, "angles");
    return to_quaternions(a, o, [&](py::ssize_t i) { return quat_from_euler(vector_at(a, i, "angles"), s, unit); });
  }, py::arg("angles"), py::arg("seq"), py::arg("degrees") = false, order,
     "Quaternions of Euler angles; seq as scipy: 'ZYX' intrinsic, 'xyz' extrinsic, all 12 axis orders.");
  m.def("euler_from_quat", [](const py::handle& q_in, const py::object& seq, const py::object& degrees, const py::object& order,
                              const py::object& return_gimbal_lock) -> py::object {
    const QuatOrder o = parse_order(order);
    const EulerSequence s = EulerSequence::parse(text(seq, "seq"));
    const AngleUnit unit = unit_of(degrees);
    const Batch q = as_batch(q_in, {4}, "q");
    Array angles = new_batch(q.count, q.single, {3});
    std::vector<bool> lock(static_cast<std::size_t>(q.count));
    for (py::ssize_t i = 0; i < q.count; ++i) {
      const EulerAngles<double> e = euler_from_quat(quaternion_at(q, i, o, "q"), s, unit);
      put_vector(angles, i, e.angles);
      lock[static_cast<std::size_t>(i)] = e.gimbal_lock;
    }
    if (!flag(return_gimbal_lock, "return_gimbal_lock")) return std::move(angles);
    if (q.single) return py::make_tuple(angles, static_cast<bool>(lock[0]));
    py::array_t<bool> flags(q.count);
    for (py::ssize_t i = 0; i < q.count; ++i) flags.mutable_data()[i] = lock[static_cast<std::size_t>(i)];
    return py::make_tuple(angles, flags);
  }, py::arg("q"), py::arg("seq"), py::arg("degrees") = false, order, py::arg("return_gimbal_lock") = false,
     "Euler angles (Bernardes and Viollet 2022). At gimbal lock the third angle is 0; "
     "return_gimbal_lock=True also returns the flags.");
  m.def("matrix_from_euler", [](const py::handle& a_in, const py::object& seq, const py::object& degrees) {
    const EulerSequence s = EulerSequence::parse(text(seq, "seq"));
    const AngleUnit unit = unit_of(degrees);
    const Batch a = as_batch(a_in, {3}, "angles");
    return to_matrices(a, [&](py::ssize_t i) { return matrix_from_euler(vector_at(a, i, "angles"), s, unit); });
  }, py::arg("angles"), py::arg("seq"), py::arg("degrees") = false, "Rotation matrices of Euler angles.");
  m.def("euler_from_matrix", [](const py::handle& r_in, const py::object& seq, const py::object& degrees) {
    const EulerSequence s = EulerSequence::parse(text(seq, "seq"));
    const AngleUnit unit = unit_of(degrees);
    const Batch r = as_batch(r_in, {3, 3}, "matrix");
    return to_vectors(r, [&](py::ssize_t i) {
      return Vec(euler_from_matrix(rotation_at(r, i, "matrix"), s, unit).angles);
    });
  }, py::arg("matrix"), py::arg("seq"), py::arg("degrees") = false, "Euler angles of rotation matrices (third angle 0 at gimbal lock).");

  // ---- the Lie group ----
  m.def("exp", [](const py::handle& w) { return vector_to_matrix(w, [](const Vec& v) { return so3::exp(v); }); },
        py::arg("w"), "SO(3) exponential: rotation matrices of tangent vectors (radians).");
  m.def("log", [](const py::handle& r_in) {
    const Batch r = as_batch(r_in, {3, 3}, "matrix");
    return to_vectors(r, [&](py::ssize_t i) { return so3::log(rotation_at(r, i, "matrix")); });
  }, py::arg("matrix"), "SO(3) logarithm: |log R| in [0, pi].");
  m.def("exp_quat", [](const py::handle& w_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch w = as_batch(w_in, {3}, "w");
    return to_quaternions(w, o, [&](py::ssize_t i) { return so3::exp_quat(vector_at(w, i, "w")); });
  }, py::arg("w"), order, "SO(3) exponential as quaternions.");
  m.def("log_quat", [](const py::handle& q_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch q = as_batch(q_in, {4}, "q");
    return to_vectors(q, [&](py::ssize_t i) { return so3::log_quat(quaternion_at(q, i, o, "q")); });
  }, py::arg("q"), order, "SO(3) logarithm of quaternions: rotation vectors, |w| in [0, pi], q and -q alike.");
  m.def("hat", [](const py::handle& w) { return vector_to_matrix(w, [](const Vec& v) { return so3::hat(v); }); },
        py::arg("w"), "The skew-symmetric matrix [w]x, hat(w) @ p = cross(w, p).");
  m.def("vee", [](const py::handle& m_in) {
    const Batch b = as_batch(m_in, {3, 3}, "matrix");
    return to_vectors(b, [&](py::ssize_t i) {
      const Mat x = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(b.item(i));
      if (!x.allFinite()) throw InvalidInput(row_name("matrix", b, i) + " has a non-finite entry");
      return so3::vee(x);
    });
  }, py::arg("matrix"), "The vector of the skew-symmetric part: vee(hat(w)) = w.");
  m.def("right_jacobian", [](const py::handle& w) { return vector_to_matrix(w, [](const Vec& v) { return so3::right_jacobian(v); }); }, py::arg("w"),
        "J_r(w): exp(w + d) ~ exp(w) exp(J_r(w) d).");
  m.def("left_jacobian", [](const py::handle& w) { return vector_to_matrix(w, [](const Vec& v) { return so3::left_jacobian(v); }); }, py::arg("w"),
        "J_l(w): exp(w + d) ~ exp(J_l(w) d) exp(w); J_l(w) = J_r(w)^T.");
  m.def("right_jacobian_inverse", [](const py::handle& w) { return vector_to_matrix(w, [](const Vec& v) { return so3::right_jacobian_inverse(v); }); }, py::arg("w"),
        "J_r(w)^-1 (closed form).");
  m.def("left_jacobian_inverse", [](const py::handle& w) { return vector_to_matrix(w, [](const Vec& v) { return so3::left_jacobian_inverse(v); }); }, py::arg("w"),
        "J_l(w)^-1 (closed form).");

  // ---- composition ----
  m.def("compose", [](const py::handle& a, const py::handle& b, const py::object& order) {
    return quat_binary(a, b, order, [](const Quat& x, const Quat& y) { return compose(x, y); });
  }, py::arg("a"), py::arg("b"), order, "q_ac = q_ab * q_bc, elementwise (one side may be a single quaternion).");
  m.def("between", [](const py::handle& a, const py::handle& b, const py::object& order) {
    return quat_binary(a, b, order, [](const Quat& x, const Quat& y) { return between(x, y); });
  }, py::arg("a"), py::arg("b"), order, "between(A, B) = A^-1 B, the rotation from A to B in A's frame.");
  m.def("inverse", [](const py::handle& q_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch q = as_batch(q_in, {4}, "q");
    return to_quaternions(q, o, [&](py::ssize_t i) { return inverse(quaternion_at(q, i, o, "q")); });
  }, py::arg("q"), order, "Inverse rotations (the conjugate quaternions).");
  m.def("rotate", [](const py::handle& q_in, const py::handle& p_in, const py::object& order) {
    const QuatOrder o = parse_order(order);
    const Batch q = as_batch(q_in, {4}, "q"), p = as_batch(p_in, {3}, "points");
    const py::ssize_t n = broadcast_count(q, p, "q", "points");
    Array out = new_batch(n, q.single && p.single, {3});
    if (q.single) {
      const Mat r = matrix_from_quat(quaternion_at(q, 0, o, "q"));
      for (py::ssize_t i = 0; i < n; ++i) put_vector(out, i, finite_result(Vec(r * vector_at(p, i, "points")), p, i));
    } else {
      for (py::ssize_t i = 0; i < n; ++i) {
        const Vec rotated = rotate(quaternion_at(q, i, o, "q"), vector_at(p, pick(p, i), "points"));
        put_vector(out, i, finite_result(rotated, p, pick(p, i)));
      }
    }
    return out;
  }, py::arg("q"), py::arg("points"), order, "p' = R(q) p for points (3,) or (N, 3).");

  // ---- interpolation ----
  m.def("slerp", [](const py::handle& q0, const py::handle& q1, const py::handle& t, const py::object& order) {
    return interpolate(q0, q1, t, order, [](const Quat& a, const Quat& b, double s) { return slerp(a, b, s); });
  }, py::arg("q0"), py::arg("q1"), py::arg("t"), order, "Shortest-arc SLERP at t (scalar or one per pair).");
  m.def("nlerp", [](const py::handle& q0, const py::handle& q1, const py::handle& t, const py::object& order) {
    return interpolate(q0, q1, t, order, [](const Quat& a, const Quat& b, double s) { return nlerp(a, b, s); });
  }, py::arg("q0"), py::arg("q1"), py::arg("t"), order,
     "Normalized linear interpolation on the short arc (cheaper than slerp, not constant speed).");

  // ---- distances ----
  m.def("geodesic_distance", [](const py::handle& a, const py::handle& b, const py::object& order) {
    return pairwise(a, b, order, [](const Quat& x, const Quat& y) { return geodesic_distance(x, y); });
  }, py::arg("a"), py::arg("b"), order, "theta = |log(A^T B)| in [0, pi], radians.");
  m.def("chordal_distance", [](const py::handle& a, const py::handle& b, const py::object& order) {
    return pairwise(a, b, order, [](const Quat& x, const Quat& y) { return chordal_distance(x, y); });
  }, py::arg("a"), py::arg("b"), order, "||A - B||_F = 2 sqrt(2) sin(theta / 2).");
  m.def("quaternion_distance", [](const py::handle& a, const py::handle& b, const py::object& order) {
    return pairwise(a, b, order, [](const Quat& x, const Quat& y) { return quaternion_distance(x, y); });
  }, py::arg("a"), py::arg("b"), order, "min(|a - b|, |a + b|).");

  // ---- projection ----
  m.def("closest_rotation", [](const py::handle& m_in) {
    const Batch b = as_batch(m_in, {3, 3}, "matrix");
    return to_matrices(b, [&](py::ssize_t i) {
      const Mat x = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(b.item(i));
      if (!x.allFinite()) throw InvalidInput(row_name("matrix", b, i) + " has a non-finite entry");
      return closest_rotation(x);
    });
  }, py::arg("matrix"), "The rotation nearest in Frobenius norm (SVD with the determinant fix).");
  m.def("is_rotation", [](const py::handle& m_in, const py::object& tolerance_in) -> py::object {
    const double tolerance = real_number(tolerance_in, "tolerance");
    if (!(tolerance >= 0)) throw InvalidInput("tolerance must be >= 0");
    const Batch b = as_batch(m_in, {3, 3}, "matrix");
    py::array_t<bool> out(b.count);
    for (py::ssize_t i = 0; i < b.count; ++i) {
      out.mutable_data()[i] = is_rotation(Mat(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(b.item(i))), tolerance);
    }
    if (b.single) return py::bool_(out.data()[0]);
    return std::move(out);
  }, py::arg("matrix"), py::arg("tolerance") = default_rotation_tolerance<double>(),
     "Whether ||M^T M - I|| and |det M - 1| are within tolerance.");

  // ---- random rotations (std::mt19937_64; seeds reproduce with libstdc++) ----
  m.def("random_rotations", [](const py::object& n_in, const py::object& seed_in, const py::object& order) {
    const long long n = integer_in(n_in, "n", std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max());
    if (n < 0) throw InvalidInput("n must be >= 0");
    // 32 bytes a rotation: beyond this the array could not be addressed at all.
    if (n > std::numeric_limits<py::ssize_t>::max() / 32) throw InvalidInput("n is too large");
    const std::uint64_t seed = unsigned_integer(seed_in, "seed", std::numeric_limits<std::uint64_t>::max());
    const QuatOrder o = parse_order(order);
    std::mt19937_64 rng(seed);
    Array out = new_batch(n, false, {4});
    for (py::ssize_t i = 0; i < n; ++i) put_quaternion(out, i, uniform_rotation(rng), o);
    return out;
  }, py::arg("n"), py::arg("seed") = 0, order, "n rotations uniform (Haar) on SO(3).");
  m.def("perturb_gaussian", [](const py::handle& q_in, const py::object& sigma_in, const py::object& seed_in,
                               const py::object& order) {
    const double sigma_rad = real_number(sigma_in, "sigma_rad");
    const std::uint64_t seed = unsigned_integer(seed_in, "seed", std::numeric_limits<std::uint64_t>::max());
    if (!(std::isfinite(sigma_rad) && sigma_rad >= 0)) throw InvalidInput("sigma_rad must be finite and >= 0");
    const QuatOrder o = parse_order(order);
    const Batch q = as_batch(q_in, {4}, "q");
    std::mt19937_64 rng(seed);
    return to_quaternions(q, o, [&](py::ssize_t i) { return perturb_gaussian(quaternion_at(q, i, o, "q"), sigma_rad, rng); });
  }, py::arg("q"), py::arg("sigma_rad"), py::arg("seed") = 0, order,
     "q exp(e) with e ~ N(0, sigma^2 I) in the right tangent space.");

  // ---- SO(3) spline ----
  py::class_<CubicBSplineSO3<double>::FitReport>(m, "SplineFitReport")
      .def_readonly("iterations", &CubicBSplineSO3<double>::FitReport::iterations)
      .def_readonly("max_error_rad", &CubicBSplineSO3<double>::FitReport::max_error_rad)
      .def_readonly("converged", &CubicBSplineSO3<double>::FitReport::converged);
  py::class_<PySpline>(m, "CubicBSpline", "Cumulative cubic B-spline on SO(3) through keyframes at given times.")
      .def(py::init<const py::handle&, const py::handle&, const py::object&, const py::object&, const py::object&>(),
           py::arg("times"),
           py::arg("keyframes"), order, py::arg("max_iterations") = 500,
           py::arg("tolerance_rad") = CubicBSplineSO3<double>::FitOptions().tolerance_rad)
      .def("__call__", &PySpline::value, py::arg("t"))
      .def("value", &PySpline::value, py::arg("t"))
      .def("angular_velocity", &PySpline::angular_velocity, py::arg("t"), py::arg("world") = false,
           "Body (or world) angular velocity, rad per unit of time.")
      .def_property_readonly("control_points", &PySpline::control_points)
      .def_property_readonly("fit_report", &PySpline::report);
}

}  // namespace python
}  // namespace rotkit
