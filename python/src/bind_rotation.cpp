// Batched kernels behind rotkit.Rotation (python/rotkit/_rotation.py):
// `_rotkit._rot_*` functions on (n, 4) scalar-last quaternion buffers (the
// Python side flattens every N-D batch to (n, k) views first), read in place
// when float64 C-contiguous (other dtypes and layouts are converted once by
// pybind11's forcecast), with the GIL released for large n. Every formula is
// core's (convert.h, so3.h, euler.h, distance.h, and scipy_convention.h for
// the signs in which scipy differs from rotkit's canonical outputs and for
// from_matrix's checks); what is here is the loop, the memory layout
// (Eigen::Map of the numpy rows: Eigen's quaternion coefficients are stored
// x, y, z, w, scipy's order) and the GIL release.
//
// _time_core(op, n) times the same core calls in a plain C++ loop over n
// elements (seconds per element): the reference that
// bench/python_vs_scipy.py compares the bindings with.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/detail/matrix_kernels.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/random.h"
#include "rotkit/core/scipy_convention.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace python {

namespace {

using Vec = Eigen::Vector3d;
using Mat = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using In = py::array_t<double, py::array::c_style | py::array::forcecast>;

// numpy's deg2rad and rad2deg factors (np.pi / 180, 180 / np.pi), so that
// degrees round exactly as scipy's do.
constexpr double kDegree = 3.14159265358979323846 / 180.0;
constexpr double kRadianInDegrees = 180.0 / 3.14159265358979323846;

// Below this many elements the GIL is kept: releasing and re-taking it costs
// more than the loop.
constexpr py::ssize_t kReleaseGilAbove = 2048;

// `flatten` inlines every call of the body into the loop: without it GCC
// kept Eigen's Quaternion * Vector3 out of line in some kernels (5x slower
// than the same call in _time_core's loop).
#if defined(__GNUC__)
#define ROTKIT_FLATTEN __attribute__((flatten))
#else
#define ROTKIT_FLATTEN
#endif

template <typename F>
ROTKIT_FLATTEN void plain_loop(py::ssize_t n, F& body) {
  for (py::ssize_t i = 0; i < n; ++i) body(i);
}

template <typename F>
void run_loop(py::ssize_t n, F&& body) {
  if (n > kReleaseGilAbove) {
    py::gil_scoped_release released;
    plain_loop(n, body);
  } else {
    plain_loop(n, body);
  }
}

/// Rows of a (n, k) array (any leading shape is flattened: the Python side
/// passes reshape(-1, k) views).
py::ssize_t rows(const In& a, py::ssize_t k, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != k) {
    throw py::value_error(std::string("internal: ") + name + " must be (n, " + std::to_string(k) + ")");
  }
  return a.shape(0);
}

Array out_array(py::ssize_t n, std::vector<py::ssize_t> item) {
  std::vector<py::ssize_t> shape{n};
  shape.insert(shape.end(), item.begin(), item.end());
  return Array(shape);
}

inline Quat quat_at(const double* p) { return Quat(Eigen::Map<const Eigen::Vector4d>(p)); }
inline void put_xyzw(double* out, const Quat& q) {
  Eigen::Map<Eigen::Vector4d> row(out);
  row = q.coeffs();
}

/// q / |q| with scipy's rule for what is refused: only the zero quaternion
/// (scipy: "Found zero norm quaternions"); NaN or Inf propagate as NaN as in
/// scipy (Inf / Inf). The norm is scale free (core's normalized_scale_free),
/// so 1e-200 or 1e200 components normalize instead of under/overflowing.
inline bool normalize_into(const double* in, double* out) {
  const Eigen::Map<const Eigen::Vector4d> v(in);
  const double m = v.cwiseAbs().maxCoeff();
  if (m == 0) return false;
  Eigen::Map<Eigen::Vector4d> o(out);
  if (std::isfinite(m)) {
    o = normalized_scale_free(v);
  } else {
    o = v / v.norm();  // NaN (or Inf / Inf): as scipy
  }
  return true;
}

// ---- quaternions ------------------------------------------------------------

Array rot_from_quat(const In& q, bool scalar_first) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {4});
  const double* src = q.data();
  double* dst = out.mutable_data();
  py::ssize_t bad = -1;
  run_loop(n, [&](py::ssize_t i) {
    double tmp[4];
    const double* row = src + 4 * i;
    if (scalar_first) {
      tmp[0] = row[1];
      tmp[1] = row[2];
      tmp[2] = row[3];
      tmp[3] = row[0];
      row = tmp;
    }
    if (!normalize_into(row, dst + 4 * i) && bad < 0) bad = i;
  });
  if (bad >= 0) throw py::value_error("Found zero norm quaternions in `quat`.");
  return out;
}

/// scipy's as_quat: core's scipy_convention::quats_to_rows (the canonical
/// cover when asked, scalar first when asked; one loop per flag pair).
Array rot_as_quat(const In& q, bool canonical_sign, bool scalar_first) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {4});
  const double* src = q.data();
  double* dst = out.mutable_data();
  const std::size_t count = static_cast<std::size_t>(n);
  if (n > kReleaseGilAbove) {
    py::gil_scoped_release released;
    scipy_convention::quats_to_rows(src, count, dst, canonical_sign, scalar_first);
  } else {
    scipy_convention::quats_to_rows(src, count, dst, canonical_sign, scalar_first);
  }
  return out;
}

Array rot_inv(const In& q) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {4});
  const double* src = q.data();
  double* dst = out.mutable_data();
  // The conjugate, sign kept (scipy preserves the double cover through inv).
  run_loop(n, [&](py::ssize_t i) { put_xyzw(dst + 4 * i, inverse(quat_at(src + 4 * i))); });
  return out;
}

// ---- matrices ---------------------------------------------------------------

Array rot_as_matrix(const In& q) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {3, 3});
  const double* src = q.data();
  double* dst = out.mutable_data();
  run_loop(n, [&](py::ssize_t i) { Eigen::Map<RowMat>(dst + 9 * i) = matrix_from_quat(quat_at(src + 4 * i)); });
  return out;
}

/// scipy's from_matrix (core's scipy_convention::quats_from_matrices: the
/// determinant and Gram tests, the closest-rotation fallback, scipy's sign),
/// GIL released. Returns (quat, -1), or (None, index of the first matrix with
/// a determinant <= 0) for the Python side to format scipy's message.
py::tuple rot_from_matrix(const In& m, bool assume_valid) {
  if (m.ndim() != 3 || m.shape(1) != 3 || m.shape(2) != 3) throw py::value_error("internal: matrix must be (n, 3, 3)");
  const py::ssize_t n = m.shape(0);
  Array out = out_array(n, {4});
  const double* src = m.data();
  double* dst = out.mutable_data();
  std::ptrdiff_t bad = -1;
  if (n > kReleaseGilAbove) {
    py::gil_scoped_release released;
    bad = scipy_convention::quats_from_matrices(src, static_cast<std::size_t>(n), dst, assume_valid);
  } else {
    bad = scipy_convention::quats_from_matrices(src, static_cast<std::size_t>(n), dst, assume_valid);
  }
  if (bad >= 0) return py::make_tuple(py::none(), static_cast<py::ssize_t>(bad));
  return py::make_tuple(out, -1);
}

// ---- rotation vectors and MRPs ----------------------------------------------

/// exp of the rotation vector, sign as scipy (core's scipy_convention).
Array rot_from_rotvec(const In& v, bool degrees) {
  const py::ssize_t n = rows(v, 3, "rotvec");
  Array out = out_array(n, {4});
  const double* src = v.data();
  double* dst = out.mutable_data();
  const double scale = degrees ? kDegree : 1.0;
  run_loop(n, [&](py::ssize_t i) {
    const Vec w = Eigen::Map<const Vec>(src + 3 * i) * scale;
    put_xyzw(dst + 4 * i, scipy_convention::quat_from_rotvec(w));
  });
  return out;
}

Array rot_as_rotvec(const In& q, bool degrees) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {3});
  const double* src = q.data();
  double* dst = out.mutable_data();
  const double scale = degrees ? kRadianInDegrees : 1.0;
  run_loop(n, [&](py::ssize_t i) { Eigen::Map<Vec>(dst + 3 * i) = rotvec_from_quat(quat_at(src + 4 * i)) * scale; });
  return out;
}

/// from_mrp with scipy's sign (core's scipy_convention: along p).
Array rot_from_mrp(const In& p) {
  const py::ssize_t n = rows(p, 3, "mrp");
  Array out = out_array(n, {4});
  const double* src = p.data();
  double* dst = out.mutable_data();
  run_loop(n, [&](py::ssize_t i) {
    put_xyzw(dst + 4 * i, scipy_convention::quat_from_mrp(Vec(Eigen::Map<const Vec>(src + 3 * i))));
  });
  return out;
}

/// MRPs with scipy's sign at pi (core's scipy_convention::mrps_from_quats).
Array rot_as_mrp(const In& q) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {3});
  const double* src = q.data();
  double* dst = out.mutable_data();
  if (n > kReleaseGilAbove) {
    py::gil_scoped_release released;
    scipy_convention::mrps_from_quats(src, static_cast<std::size_t>(n), dst);
  } else {
    scipy_convention::mrps_from_quats(src, static_cast<std::size_t>(n), dst);
  }
  return out;
}

// ---- Euler and Davenport angles ----------------------------------------------

/// Product of elementary rotations, 1 to 3 axes (core's
/// scipy_convention::quats_from_euler: intrinsic R = R0 R1 R2, extrinsic
/// R = R2 R1 R0). Angles in degrees are converted as scipy does (times
/// pi / 180, no reduction), so the quaternion's sign is scipy's as well.
Array rot_from_euler(const std::vector<int>& axes, bool intrinsic, const In& angles, bool degrees) {
  const py::ssize_t k = static_cast<py::ssize_t>(axes.size());
  const py::ssize_t n = rows(angles, k, "angles");
  Array out = out_array(n, {4});
  const double* src = angles.data();
  double* dst = out.mutable_data();
  const double scale = degrees ? kDegree : 1.0;
  const std::size_t count = static_cast<std::size_t>(n);
  if (n > kReleaseGilAbove) {
    py::gil_scoped_release released;
    scipy_convention::quats_from_euler(src, count, axes.data(), static_cast<int>(k), intrinsic, scale, dst);
  } else {
    scipy_convention::quats_from_euler(src, count, axes.data(), static_cast<int>(k), intrinsic, scale, dst);
  }
  return out;
}

/// Core's euler_from_quat (Bernardes and Viollet 2022, atan2 throughout) with
/// scipy's gimbal band, 1e-7 rad on the second angle: inside it the third
/// angle is 0 and the first carries the rotation about the locked axis.
/// Returns (angles, number of rows at gimbal lock) so that Python can warn.
py::tuple rot_as_euler(const In& q, const std::vector<int>& axes, bool intrinsic, bool degrees) {
  const py::ssize_t n = rows(q, 4, "quat");
  EulerSequence seq;
  seq.axes = {{axes[0], axes[1], axes[2]}};
  seq.intrinsic = intrinsic;
  Array out = out_array(n, {3});
  const double* src = q.data();
  double* dst = out.mutable_data();
  const AngleUnit unit = degrees ? AngleUnit::degrees : AngleUnit::radians;
  py::ssize_t locked = 0;
  run_loop(n, [&](py::ssize_t i) {
    const EulerAngles<double> e = euler_from_quat(quat_at(src + 4 * i), seq, unit, 1e-7);
    locked += e.gimbal_lock ? 1 : 0;
    Eigen::Map<Vec>(dst + 3 * i) = e.angles;
  });
  return py::make_tuple(out, locked);
}

/// Axes rows: axes is (na, k, 3) with na == 1 (shared) or na == n.
inline const double* axes_row(const In& axes, py::ssize_t i) {
  const py::ssize_t na = axes.shape(0);
  const py::ssize_t stride = axes.shape(1) * 3;
  return axes.data() + (na == 1 ? 0 : i) * stride;
}

/// Davenport angles to the quaternion: the product of exp(angle_j n_j) over
/// the (unit) axes, extrinsic q = q_k ... q_1, intrinsic q = q_1 ... q_k.
Array rot_from_davenport(const In& axes, bool extrinsic, const In& angles, bool degrees) {
  const py::ssize_t k = axes.shape(1);
  const py::ssize_t n = rows(angles, k, "angles");
  Array out = out_array(n, {4});
  const double* src = angles.data();
  double* dst = out.mutable_data();
  const double scale = degrees ? kDegree : 1.0;
  auto product = [&](py::ssize_t i, auto&& combine) {
    const double* ax = axes_row(axes, i);
    auto elementary = [&](py::ssize_t j) {
      return so3::exp_quat(Vec(Eigen::Map<const Vec>(ax + 3 * j) * (src[k * i + j] * scale)));
    };
    Quat q = elementary(0);
    for (py::ssize_t j = 1; j < k; ++j) q = combine(q, elementary(j));
    put_xyzw(dst + 4 * i, q);
  };
  if (extrinsic) {
    run_loop(n, [&](py::ssize_t i) { product(i, [](const Quat& q, const Quat& e) { return Quat(compose(e, q)); }); });
  } else {
    run_loop(n, [&](py::ssize_t i) { product(i, [](const Quat& q, const Quat& e) { return Quat(compose(q, e)); }); });
  }
  return out;
}

py::tuple rot_as_davenport(const In& q, const In& axes, bool extrinsic, bool degrees) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {3});
  const double* src = q.data();
  double* dst = out.mutable_data();
  const double scale = degrees ? kRadianInDegrees : 1.0;
  py::ssize_t locked = 0;
  run_loop(n, [&](py::ssize_t i) {
    const double* ax = axes_row(axes, i);
    const EulerAngles<double> e =
        davenport_from_quat(quat_at(src + 4 * i), Vec(Eigen::Map<const Vec>(ax)), Vec(Eigen::Map<const Vec>(ax + 3)),
                            Vec(Eigen::Map<const Vec>(ax + 6)), extrinsic, 1e-7);
    locked += e.gimbal_lock ? 1 : 0;
    Eigen::Map<Vec>(dst + 3 * i) = e.angles * scale;
  });
  return py::make_tuple(out, locked);
}

// ---- group operations ----------------------------------------------------------

/// Elementwise p_i * q_i with a single element of either side broadcast
/// (the Python side materializes every other broadcast first), renormalized
/// as scipy does (Rotation(p * q, normalize=True)) for unit inputs; the sign
/// is kept.
Array rot_compose(const In& p, const In& q) {
  const py::ssize_t np_ = rows(p, 4, "p"), nq = rows(q, 4, "q");
  const py::ssize_t n = np_ == 1 ? nq : np_;
  Array out = out_array(n, {4});
  const double* a = p.data();
  const double* b = q.data();
  double* dst = out.mutable_data();
  // Renormalized products (core's compose_unit), so repeated products do not drift.
  auto put = [](double* o, const Quat& r) {
    Eigen::Map<Eigen::Vector4d> row(o);
    row = r.coeffs();
  };
  // One loop per broadcast case: constant strides in each body.
  if (np_ == nq) {
    run_loop(n, [&](py::ssize_t i) { put(dst + 4 * i, compose_unit(quat_at(a + 4 * i), quat_at(b + 4 * i))); });
  } else if (np_ == 1) {
    const Quat left = quat_at(a);
    run_loop(n, [&](py::ssize_t i) { put(dst + 4 * i, compose_unit(left, quat_at(b + 4 * i))); });
  } else {
    const Quat right = quat_at(b);
    run_loop(n, [&](py::ssize_t i) { put(dst + 4 * i, compose_unit(quat_at(a + 4 * i), right)); });
  }
  return out;
}

/// R v (or R^T v) for every pair; one rotation against many vectors builds
/// its matrix once (core's rotate(matrix, v)), elementwise pairs use the
/// quaternion sandwich (core's rotate(q, v)).
Array rot_apply(const In& q, const In& v, bool inverse_rotation) {
  const py::ssize_t nq = rows(q, 4, "quat"), nv = rows(v, 3, "vectors");
  const py::ssize_t n = nq == 1 ? nv : nq;
  Array out = out_array(n, {3});
  const double* a = q.data();
  const double* b = v.data();
  double* dst = out.mutable_data();
  if (nq == 1) {
    Quat r = quat_at(a);
    if (inverse_rotation) r = inverse(r);
    const Mat m = matrix_from_quat(r);
    run_loop(n, [&](py::ssize_t i) { Eigen::Map<Vec>(dst + 3 * i) = rotate(m, Vec(Eigen::Map<const Vec>(b + 3 * i))); });
    return out;
  }
  // Separate loops for each case so that the body has no per-element branch
  // or runtime stride.
  if (nv == 1) {
    const Vec p = Eigen::Map<const Vec>(b);
    if (inverse_rotation) {
      run_loop(n, [&](py::ssize_t i) { Eigen::Map<Vec>(dst + 3 * i) = rotate(inverse(quat_at(a + 4 * i)), p); });
    } else {
      run_loop(n, [&](py::ssize_t i) { Eigen::Map<Vec>(dst + 3 * i) = rotate(quat_at(a + 4 * i), p); });
    }
  } else if (inverse_rotation) {
    run_loop(n, [&](py::ssize_t i) {
      Eigen::Map<Vec>(dst + 3 * i) = rotate(inverse(quat_at(a + 4 * i)), Vec(Eigen::Map<const Vec>(b + 3 * i)));
    });
  } else {
    run_loop(n, [&](py::ssize_t i) {
      Eigen::Map<Vec>(dst + 3 * i) = rotate(quat_at(a + 4 * i), Vec(Eigen::Map<const Vec>(b + 3 * i)));
    });
  }
  return out;
}

/// Rotation angle in [0, pi] (core's rotation_angle: 2 atan2(|v|, |w|), full
/// precision at 0 and at pi).
Array rot_magnitude(const In& q) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {});
  const double* src = q.data();
  double* dst = out.mutable_data();
  run_loop(n, [&](py::ssize_t i) { dst[i] = rotation_angle(quat_at(src + 4 * i)); });
  return out;
}

/// angle(p_i^-1 q_i) < atol (scipy: magnitude(other * inv(self)) < atol, the
/// same angle), broadcasting a single element of either side.
py::array_t<bool> rot_approx_equal(const In& p, const In& q, double atol) {
  const py::ssize_t np_ = rows(p, 4, "p"), nq = rows(q, 4, "q");
  const py::ssize_t n = np_ == 1 ? nq : np_;
  py::array_t<bool> out(std::vector<py::ssize_t>{n});
  bool* dst = out.mutable_data();
  const double* a = p.data();
  const double* b = q.data();
  const py::ssize_t sa = np_ == 1 ? 0 : 4, sb = nq == 1 ? 0 : 4;
  run_loop(n, [&](py::ssize_t i) { dst[i] = geodesic_distance(quat_at(a + sa * i), quat_at(b + sb * i)) < atol; });
  return out;
}

/// q^t = exp(t log q) (scipy: from_rotvec(t * as_rotvec(q)); the principal
/// root for fractional t; the sign of scipy's from_rotvec).
Array rot_pow(const In& q, double t) {
  const py::ssize_t n = rows(q, 4, "quat");
  Array out = out_array(n, {4});
  const double* src = q.data();
  double* dst = out.mutable_data();
  run_loop(n, [&](py::ssize_t i) {
    const Vec w = rotvec_from_quat(quat_at(src + 4 * i)) * t;
    put_xyzw(dst + 4 * i, scipy_convention::quat_from_rotvec(w));
  });
  return out;
}

// ---- the C++ reference times --------------------------------------------------

/// Keeps the compiler from dropping stores into `p` (the results are never read).
inline void escape(const void* p) { asm volatile("" : : "g"(p) : "memory"); }

/// Best of 5 runs of out[i] = f(i) over i < n, seconds per element: every
/// result is stored whole into a preallocated (already touched) buffer, as
/// the bindings store theirs into the output array.
template <typename F>
double time_loop(py::ssize_t n, F&& f) {
  using Result = std::decay_t<decltype(f(py::ssize_t(0)))>;
  std::vector<Result> out(static_cast<std::size_t>(n));
  double best = 1e300;
  for (int run = 0; run < 5; ++run) {
    const auto start = std::chrono::steady_clock::now();
    for (py::ssize_t i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = f(i);
    escape(out.data());
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best / static_cast<double>(n);
}

/// Best of 5 runs of the batch call f() over n elements, seconds per element
/// (its output buffer preallocated and touched by the caller).
template <typename F>
double time_batch(py::ssize_t n, F&& f, const void* out) {
  double best = 1e300;
  f();  // touch the output
  for (int run = 0; run < 5; ++run) {
    const auto start = std::chrono::steady_clock::now();
    f();
    escape(out);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best / static_cast<double>(n);
}

/// Seconds per element of the core calls behind operation `op` of
/// rotkit.Rotation, in a plain C++ loop over n random inputs (the names are
/// those of bench/python_vs_scipy.py).
double time_core(const std::string& op, py::ssize_t n) {
  if (n < 1) throw py::value_error("_time_core: n must be >= 1");
  std::mt19937_64 rng(12345);
  const std::size_t count = static_cast<std::size_t>(n);
  std::vector<Quat> qs(count), ps(count);
  std::vector<Vec> vs(count);
  std::vector<Mat> ms(count), noisy(count);
  std::normal_distribution<double> normal;
  for (std::size_t i = 0; i < count; ++i) {
    // Stored signs are arbitrary (scipy keeps them): half the inputs are -q.
    qs[i] = uniform_rotation(rng);
    if (rng() & 1) qs[i].coeffs() = -qs[i].coeffs();
    ps[i] = uniform_rotation(rng);
    vs[i] = Vec(normal(rng), normal(rng), normal(rng));
    ms[i] = matrix_from_quat(qs[i]);
    noisy[i] = ms[i] * 1.01;
  }
  EulerSequence zyx;
  zyx.axes = {{2, 1, 0}};
  zyx.intrinsic = true;
  const Vec n1(0, 0, 1), n2(0, 1, 0), n3(1, 0, 0);
  const Mat m0 = ms[0];
  if (op == "from_quat") return time_loop(n, [&](py::ssize_t i) { return Eigen::Vector4d(normalized_scale_free(qs[i].coeffs())); });
  if (op == "as_quat" || op == "as_quat_scalar_first") {
    // The batch call the binding makes (as_quat(canonical=True) or as_quat(scalar_first=True)).
    std::vector<double> in(4 * count), out(4 * count);
    for (std::size_t i = 0; i < count; ++i) scipy_convention::write_xyzw(in.data() + 4 * i, qs[i]);
    const bool canonical_sign = op == "as_quat";
    return time_batch(
        n, [&] { scipy_convention::quats_to_rows(in.data(), count, out.data(), canonical_sign, !canonical_sign); },
        out.data());
  }
  if (op == "canonical") return time_loop(n, [&](py::ssize_t i) { return canonical(qs[i]); });
  if (op == "inv") return time_loop(n, [&](py::ssize_t i) { return inverse(qs[i]); });
  if (op == "as_matrix") return time_loop(n, [&](py::ssize_t i) { return matrix_from_quat(qs[i]); });
  if (op == "from_matrix") {
    // core's batch conversion (no checks, w >= 0), the reference of the fused binding.
    std::vector<Quat> out(count);
    return time_batch(n, [&] { detail::quats_from_matrices(ms.data(), count, out.data()); }, out.data());
  }
  if (op == "from_matrix_checked") {
    // The same kernel with the binding's tests (determinant, Gram matrix) and scipy's sign: the core calls
    // rotkit.Rotation.from_matrix makes for orthogonal input.
    std::vector<Quat> out(count);
    std::vector<std::uint8_t> status(count);
    const detail::GramTolerance tolerance{1e-12 + 1e-5, 1e-12};
    return time_batch(
        n,
        [&] {
          detail::quats_from_matrices(ms[0].data(), count, detail::MatrixLayout::column_major,
                                      detail::QuatSign::pivot_positive, out[0].coeffs().data(), &tolerance,
                                      status.data());
        },
        out.data());
  }
  if (op == "from_matrix_scalar") return time_loop(n, [&](py::ssize_t i) { return so3::quat_from_matrix(ms[i]); });
  if (op == "from_matrix_project") {
    return time_loop(n, [&](py::ssize_t i) { return so3::quat_from_matrix(closest_rotation(noisy[i])); });
  }
  if (op == "from_rotvec") return time_loop(n, [&](py::ssize_t i) { return so3::exp_quat(vs[i]); });
  if (op == "as_rotvec") return time_loop(n, [&](py::ssize_t i) { return rotvec_from_quat(qs[i]); });
  if (op == "from_mrp") return time_loop(n, [&](py::ssize_t i) { return quat_from_mrp(vs[i]); });
  if (op == "as_mrp") {
    // The batch call the binding makes.
    std::vector<double> in(4 * count), out(3 * count);
    for (std::size_t i = 0; i < count; ++i) scipy_convention::write_xyzw(in.data() + 4 * i, qs[i]);
    return time_batch(n, [&] { scipy_convention::mrps_from_quats(in.data(), count, out.data()); }, out.data());
  }
  if (op == "from_euler") {
    // The batch call the binding makes, for "zyx" (extrinsic, radians), as the benchmark times.
    std::vector<double> angles(3 * count), out(4 * count);
    for (std::size_t i = 0; i < count; ++i) Eigen::Map<Vec>(angles.data() + 3 * i) = vs[i];
    const int axes[3] = {2, 1, 0};
    return time_batch(
        n, [&] { scipy_convention::quats_from_euler(angles.data(), count, axes, 3, false, 1.0, out.data()); },
        out.data());
  }
  if (op == "from_euler_fixed_axes") {
    // The same product with the axes known to the compiler (no batch call): what a hand-written loop for one
    // sequence costs.
    return time_loop(n, [&](py::ssize_t i) {
      const Vec& a = vs[i];
      return Quat(compose(compose(axis_quat(2, a[0]), axis_quat(1, a[1])), axis_quat(0, a[2])));
    });
  }
  if (op == "as_euler") {
    return time_loop(n, [&](py::ssize_t i) { return euler_from_quat(qs[i], zyx, AngleUnit::radians, 1e-7); });
  }
  if (op == "from_davenport") {
    return time_loop(n, [&](py::ssize_t i) {
      const Vec& a = vs[i];
      return Quat(compose(compose(so3::exp_quat(Vec(n1 * a[0])), so3::exp_quat(Vec(n2 * a[1]))),
                     so3::exp_quat(Vec(n3 * a[2]))));
    });
  }
  if (op == "as_davenport") {
    return time_loop(n, [&](py::ssize_t i) { return davenport_from_quat(qs[i], n1, n2, n3, false, 1e-7); });
  }
  if (op == "apply") return time_loop(n, [&](py::ssize_t i) { return rotate(qs[i], vs[i]); });
  if (op == "apply_single") return time_loop(n, [&](py::ssize_t i) { return rotate(m0, vs[i]); });
  if (op == "mul") return time_loop(n, [&](py::ssize_t i) { return Quat(compose_unit(qs[i], ps[i])); });
  if (op == "magnitude") return time_loop(n, [&](py::ssize_t i) { return rotation_angle(qs[i]); });
  if (op == "approx_equal") return time_loop(n, [&](py::ssize_t i) { return geodesic_distance(qs[i], ps[i]); });
  if (op == "pow") {
    return time_loop(n, [&](py::ssize_t i) { return so3::exp_quat(Vec(rotvec_from_quat(qs[i]) * 0.5)); });
  }
  if (op == "random") {
    std::mt19937_64 gen(7);
    return time_loop(n, [&](py::ssize_t) { return uniform_rotation(gen); });
  }
  throw py::value_error("_time_core: unknown operation '" + op + "'");
}

}  // namespace

void bind_rotation(py::module_& m) {
  m.def("_rot_from_quat", &rot_from_quat, py::arg("quat"), py::arg("scalar_first"));
  m.def("_rot_as_quat", &rot_as_quat, py::arg("quat"), py::arg("canonical"), py::arg("scalar_first"));
  m.def("_rot_inv", &rot_inv, py::arg("quat"));
  m.def("_rot_as_matrix", &rot_as_matrix, py::arg("quat"));
  m.def("_rot_from_matrix", &rot_from_matrix, py::arg("matrix"), py::arg("assume_valid"));
  m.def("_rot_from_rotvec", &rot_from_rotvec, py::arg("rotvec"), py::arg("degrees"));
  m.def("_rot_as_rotvec", &rot_as_rotvec, py::arg("quat"), py::arg("degrees"));
  m.def("_rot_from_mrp", &rot_from_mrp, py::arg("mrp"));
  m.def("_rot_as_mrp", &rot_as_mrp, py::arg("quat"));
  m.def("_rot_from_euler", &rot_from_euler, py::arg("axes"), py::arg("intrinsic"), py::arg("angles"),
        py::arg("degrees"));
  m.def("_rot_as_euler", &rot_as_euler, py::arg("quat"), py::arg("axes"), py::arg("intrinsic"), py::arg("degrees"));
  m.def("_rot_from_davenport", &rot_from_davenport, py::arg("axes"), py::arg("extrinsic"), py::arg("angles"),
        py::arg("degrees"));
  m.def("_rot_as_davenport", &rot_as_davenport, py::arg("quat"), py::arg("axes"), py::arg("extrinsic"),
        py::arg("degrees"));
  m.def("_rot_compose", &rot_compose, py::arg("p"), py::arg("q"));
  m.def("_rot_apply", &rot_apply, py::arg("quat"), py::arg("vectors"), py::arg("inverse"));
  m.def("_rot_magnitude", &rot_magnitude, py::arg("quat"));
  m.def("_rot_approx_equal", &rot_approx_equal, py::arg("p"), py::arg("q"), py::arg("atol"));
  m.def("_rot_pow", &rot_pow, py::arg("quat"), py::arg("n"));
  m.def("_time_core", &time_core, py::arg("op"), py::arg("n"));
}

}  // namespace python
}  // namespace rotkit
