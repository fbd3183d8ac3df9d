// numpy <-> rotkit for the bindings: shape checks with clear errors, batches
// of quaternions, matrices and vectors, and the checked conversions every
// input goes through (quaternions normalized, matrices checked as rotations,
// vectors finite), so that bad input raises rotkit.InvalidInput (a
// ValueError) naming the row, never a silent wrong answer.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace python {

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A batch of items of `item_shape` (e.g. {4}, {3, 3}): the array's shape is
/// item_shape (one item, `single`) or (N, *item_shape).
struct Batch {
  Array array;
  py::ssize_t count = 0;
  bool single = true;
  py::ssize_t item_size = 0;
  const double* item(py::ssize_t i) const { return array.data() + i * item_size; }
};

/// The object as a C-contiguous float64 array; InvalidInput "NAME must be an
/// array of numbers" when numpy cannot convert it.
Array numeric_array(const py::handle& object, const std::string& name);

/// A number or a 1-D array of numbers (`scalar` says which), each finite:
/// InvalidInput "NAME[k] is not finite" otherwise.
std::vector<double> finite_values(const py::handle& object, const char* name, bool* scalar);

/// Throws InvalidInput "NAME must have shape (4,) or (N, 4), got (3, 2)".
Batch as_batch(const py::handle& object, const std::vector<py::ssize_t>& item_shape, const char* name);

/// An output array of `count` items of item_shape, without the batch axis when single.
Array new_batch(py::ssize_t count, bool single, const std::vector<py::ssize_t>& item_shape);

/// Quaternion order of the Python interface: "wxyz" (rotkit's default) or "xyzw" (scipy's).
QuatOrder parse_order(const std::string& order);

/// Row i of a quaternion batch, normalized (any sign; zero or non-finite raises).
Eigen::Quaterniond quaternion_at(const Batch& b, py::ssize_t i, QuatOrder order, const char* name);
/// Row i of a matrix batch, checked to be a rotation (tolerance 1e-6, then projected).
Eigen::Matrix3d rotation_at(const Batch& b, py::ssize_t i, const char* name);
/// Row i of a 3-vector batch, finite.
Eigen::Vector3d vector_at(const Batch& b, py::ssize_t i, const char* name);

/// Writes a quaternion (canonical) into row i of an output batch.
void put_quaternion(Array& out, py::ssize_t i, const Eigen::Quaterniond& q, QuatOrder order);
void put_matrix(Array& out, py::ssize_t i, const Eigen::Matrix3d& m);
void put_vector(Array& out, py::ssize_t i, const Eigen::Vector3d& v);

/// Two batches combined elementwise: equal counts, or one of them single.
py::ssize_t broadcast_count(const Batch& a, const Batch& b, const char* name_a, const char* name_b);
inline py::ssize_t pick(const Batch& b, py::ssize_t i) { return b.single ? 0 : i; }

/// (N, 3) points as rotkit's 3 x N columns.
Eigen::Matrix3Xd points_3xn(const py::handle& object, const char* name);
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

}  // namespace python
}  // namespace rotkit
