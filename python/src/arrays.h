// numpy <-> rotkit for the bindings: shape checks with clear errors, batches
// of quaternions, matrices and vectors, and the checked conversions every
// input goes through (quaternions normalized, matrices checked as rotations,
// vectors finite), so that bad input raises rotkit.InvalidInput (a
// ValueError) naming the row, never a silent wrong answer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace python {

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A batch of items of `item_shape` (e.g. {4}, {3, 3}): the array's shape is
/// item_shape (one item, `single`) or (N, *item_shape).
struct Batch {
  Array array;
  const char* name = "";  ///< the argument's name, for messages
  py::ssize_t count = 0;
  bool single = true;
  py::ssize_t item_size = 0;
  const double* item(py::ssize_t i) const { return array.data() + i * item_size; }
};

/// The object as a C-contiguous float64 array (a copy when it is strided,
/// negative-strided, Fortran-ordered or of another real dtype). Only real
/// numbers are taken: numpy dtypes of kind integer ('i', 'u') or floating
/// ('f'). Everything else raises InvalidInput "NAME must be real numbers
/// (integer or floating dtype), got ..." naming the dtype: strings and bytes
/// (numpy would parse them), datetime and timedelta (their tick counts),
/// complex (the imaginary part would be dropped), object (None, dict, mixed
/// lists), and bool (a mask is not a value: pass mask.astype(float) if meant).
/// A numpy masked array with masked entries is refused too (its data would be
/// read, masked values included).
Array numeric_array(const py::handle& object, const std::string& name);
/// The same checks as numeric_array, without the conversion: the numpy array
/// as numpy reads the object (any real dtype, any layout), for callers that
/// convert it piece by piece (the accumulators' add: bounded memory).
py::array checked_numeric_array(const py::handle& object, const std::string& name);

// ---- scalar arguments ----
// pybind11's own casters raise a bare TypeError ("incompatible function
// arguments") for a wrong type, and its bool caster takes any object with
// __bool__ (degrees="no" would be True). Every public function therefore takes
// py::object arguments and converts them here, so that a wrong type raises
// rotkit.InvalidInput naming the argument and the type it got.

/// A single real number (Python int or float, numpy integer or floating
/// scalar, 0-d array), as numeric_array decides; not checked to be finite.
double real_number(const py::handle& object, const char* name);
/// An integer (Python int or numpy integer, not bool, not float) in [low, high].
long long integer_in(const py::handle& object, const char* name, long long low, long long high);
/// An integer in [0, 2^64 - 1] (random seeds).
std::uint64_t unsigned_integer(const py::handle& object, const char* name, std::uint64_t high);
/// True or False (Python bool or numpy.bool_); no truthiness of other objects.
bool flag(const py::handle& object, const char* name);
/// A Python str.
std::string text(const py::handle& object, const char* name);
/// A str or os.PathLike, as a file name.
std::string path_text(const py::handle& object, const char* name);
/// The Python type's name, for messages: "NoneType", "dict", "numpy.ndarray".
std::string type_name(const py::handle& object);

/// The object as an instance of the bound C++ class T, or InvalidInput "NAME
/// must be a rotkit.CLASS, got TYPE".
template <typename T>
const T& instance_of(const py::handle& object, const char* name, const char* class_name) {
  if (!py::isinstance<T>(object)) {
    throw InvalidInput(std::string(name) + " must be a rotkit." + class_name + ", got " +
                       type_name(object));
  }
  return object.cast<const T&>();
}

/// A number or a 1-D array of numbers (`scalar` says which), each finite:
/// InvalidInput "NAME[k] is not finite" otherwise.
std::vector<double> finite_values(const py::handle& object, const char* name, bool* scalar);

/// Throws InvalidInput "NAME must have shape (4,) or (N, 4), got (3, 2)".
Batch as_batch(const py::handle& object, const std::vector<py::ssize_t>& item_shape, const char* name);

/// An output array of `count` items of item_shape, without the batch axis when single.
Array new_batch(py::ssize_t count, bool single, const std::vector<py::ssize_t>& item_shape);

/// Quaternion order of the Python interface: "wxyz" (rotkit's default) or "xyzw" (scipy's).
/// (A str: InvalidInput otherwise, as for every argument.)
QuatOrder parse_order(const py::handle& order);

/// Row i of a quaternion batch, normalized (any sign; zero or non-finite raises).
Eigen::Quaterniond quaternion_at(const Batch& b, py::ssize_t i, QuatOrder order, const char* name);
/// Row i of a batch of readings that claim to be unit quaternions: as the
/// command line, core's checked_unit_quaternion refuses | |q| - 1 | > tolerance
/// (kUnitNormTolerance unless the caller gives one), then normalizes.
Eigen::Quaterniond unit_quaternion_at(const Batch& b, py::ssize_t i, QuatOrder order, double tolerance,
                                      const char* name);
/// A tolerance argument on | |q| - 1 |: a number >= 0 (inf accepts any norm).
double norm_tolerance(const py::handle& object, const char* name);
/// Row i of a matrix batch, checked to be a rotation (tolerance 1e-6, then projected).
Eigen::Matrix3d rotation_at(const Batch& b, py::ssize_t i, const char* name);
/// Row i of a 3-vector batch, finite.
Eigen::Vector3d vector_at(const Batch& b, py::ssize_t i, const char* name);

/// Writes a quaternion (canonical) into row i of an output batch.
void put_quaternion(Array& out, py::ssize_t i, const Eigen::Quaterniond& q, QuatOrder order);

/// The one meaning of a result's rotation (python/rotkit/_results.py):
/// `.rotation` a rotkit.Rotation, `.quaternion` a QuaternionArray in `order`
/// (an ndarray, callable for another order), `.matrix` the 3x3 matrix.
py::object result_rotation(const Eigen::Quaterniond& q);
py::object result_quaternion(const Eigen::Quaterniond& q, QuatOrder order);
/// "[w, x, y, z] wxyz" (or xyzw): shortest round-trip numbers, the order named.
std::string result_quaternion_text(const Eigen::Quaterniond& q, QuatOrder order);
void put_matrix(Array& out, py::ssize_t i, const Eigen::Matrix3d& m);
void put_vector(Array& out, py::ssize_t i, const Eigen::Vector3d& v);

/// Two batches combined elementwise: equal counts, or one of them single.
py::ssize_t broadcast_count(const Batch& a, const Batch& b, const char* name_a, const char* name_b);
inline py::ssize_t pick(const Batch& b, py::ssize_t i) { return b.single ? 0 : i; }

/// (N, 3) points as a 3 x N view of the array: a float64 C-contiguous array is
/// read in place (row-major (N, 3) is column-major (3, N)), anything else is
/// converted once (as_batch); `array` keeps the memory alive.
struct PointsArray {
  Array array;
  Eigen::Map<const Eigen::Matrix3Xd> points;
};
PointsArray points_view(const py::handle& object, const char* name);
/// Optional weights: None or a length-N sequence.
std::vector<double> weights_of(const py::object& weights, py::ssize_t n, const char* name);

/// Runs f() with the GIL released: for the solves, once every Python object
/// has been converted (other Python threads run meanwhile).
template <typename F>
auto without_gil(F&& f) {
  py::gil_scoped_release released;
  return f();
}

/// An "item i" suffix for messages about batches.
std::string row_name(const char* name, const Batch& b, py::ssize_t i);

inline bool all_finite(const Eigen::Quaterniond& q) { return q.coeffs().allFinite(); }
template <typename Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}

/// The boundary's promise: finite input never gives NaN or Inf output. A
/// result computed from row i of `in` that is not finite (a core formula
/// overflowed, e.g. |w|^2 for |w| > 1e154) raises InvalidInput naming the row
/// rather than reaching the caller.
template <typename Value>
Value finite_result(Value value, const Batch& in, py::ssize_t i) {
  if (!all_finite(value)) {
    throw InvalidInput(row_name(in.name, in, i) +
                       ": the result is not finite in double precision (input too large or too small)");
  }
  return value;
}

}  // namespace python
}  // namespace rotkit
