#include "arrays.h"

#include <cmath>

#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"

namespace rotkit {
namespace python {

namespace {

// "3, 3" for {3, 3}.
std::string dims_text(const std::vector<py::ssize_t>& shape) {
  std::string s;
  for (std::size_t k = 0; k < shape.size(); ++k) {
    if (k) s += ", ";
    s += std::to_string(static_cast<long long>(shape[k]));
  }
  return s;
}

// Python's tuple notation: "(4,)", "(3, 3)", "()".
std::string shape_text(const std::vector<py::ssize_t>& shape) {
  return "(" + dims_text(shape) + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

Array numeric_array(const py::handle& object, const std::string& name) {
  Array a = Array::ensure(object);  // null, with the Python error cleared, when numpy cannot convert it
  if (!a) throw InvalidInput(name + " must be an array of numbers");
  return a;
}

Batch as_batch(const py::handle& object, const std::vector<py::ssize_t>& item_shape, const char* name) {
  Batch b;
  b.array = numeric_array(object, name);
  std::vector<py::ssize_t> shape(b.array.shape(), b.array.shape() + b.array.ndim());
  const auto matches = [&](std::size_t offset) {
    if (shape.size() != item_shape.size() + offset) return false;
    for (std::size_t k = 0; k < item_shape.size(); ++k) {
      if (shape[k + offset] != item_shape[k]) return false;
    }
    return true;
  };
  b.item_size = 1;
  for (py::ssize_t d : item_shape) b.item_size *= d;
  if (matches(0)) {
    b.single = true;
    b.count = 1;
  } else if (matches(1)) {
    b.single = false;
    b.count = shape[0];
  } else {
    throw InvalidInput(std::string(name) + " must have shape " + shape_text(item_shape) + " or (N, " +
                       dims_text(item_shape) + "), got " + shape_text(shape));
  }
  return b;
}

std::vector<double> finite_values(const py::handle& object, const char* name, bool* scalar) {
  const Array a = numeric_array(object, name);
  if (a.ndim() > 1) throw InvalidInput(std::string(name) + " must be a number or a 1-D array of numbers");
  *scalar = a.ndim() == 0;
  std::vector<double> v(a.data(), a.data() + a.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!std::isfinite(v[k])) throw InvalidInput(std::string(name) + "[" + std::to_string(k) + "] is not finite");
  }
  return v;
}

Array new_batch(py::ssize_t count, bool single, const std::vector<py::ssize_t>& item_shape) {
  std::vector<py::ssize_t> shape;
  if (!single) shape.push_back(count);
  shape.insert(shape.end(), item_shape.begin(), item_shape.end());
  return Array(shape);
}

QuatOrder parse_order(const std::string& order) {
  if (order == "wxyz") return QuatOrder::wxyz;
  if (order == "xyzw") return QuatOrder::xyzw;
  throw InvalidInput("order must be 'wxyz' or 'xyzw', got '" + order + "'");
}

std::string row_name(const char* name, const Batch& b, py::ssize_t i) {
  return b.single ? std::string(name) : std::string(name) + "[" + std::to_string(static_cast<long long>(i)) + "]";
}

Eigen::Quaterniond quaternion_at(const Batch& b, py::ssize_t i, QuatOrder order, const char* name) {
  const Eigen::Quaterniond raw = quat_from_buffer(b.item(i), order);
  // Cheap path for the usual unit input; normalize_quaternion names the
  // problem (non-finite, zero norm) otherwise.
  const double n2 = raw.coeffs().squaredNorm();
  if (std::isfinite(n2) && std::abs(n2 - 1.0) < 1e-15) return raw;
  return normalize_quaternion(raw, row_name(name, b, i));
}

Eigen::Matrix3d rotation_at(const Batch& b, py::ssize_t i, const char* name) {
  const Eigen::Matrix3d m = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(b.item(i));
  // Orthonormal to rounding (the usual input) is taken as it is: the
  // conversions absorb 1e-12 of drift. Anything else, NaN included, goes
  // through checked_rotation, which names the problem or projects (SVD).
  const double drift = (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (drift <= 1e-12 && m.determinant() > 0.0) return m;
  return checked_rotation(m, kUnitNormTolerance, row_name(name, b, i));
}

Eigen::Vector3d vector_at(const Batch& b, py::ssize_t i, const char* name) {
  const Eigen::Vector3d v(b.item(i)[0], b.item(i)[1], b.item(i)[2]);
  if (!v.allFinite()) throw InvalidInput(row_name(name, b, i) + " has a non-finite component");
  return v;
}

void put_quaternion(Array& out, py::ssize_t i, const Eigen::Quaterniond& q, QuatOrder order) {
  quat_to_buffer(canonical(q), out.mutable_data() + 4 * i, order);
}

void put_matrix(Array& out, py::ssize_t i, const Eigen::Matrix3d& m) {
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(out.mutable_data() + 9 * i) = m;
}

void put_vector(Array& out, py::ssize_t i, const Eigen::Vector3d& v) {
  Eigen::Map<Eigen::Vector3d>(out.mutable_data() + 3 * i) = v;
}

py::ssize_t broadcast_count(const Batch& a, const Batch& b, const char* name_a, const char* name_b) {
  if (a.single) return b.count;
  if (b.single || a.count == b.count) return a.count;
  throw InvalidInput(std::string(name_a) + " has " + std::to_string(static_cast<long long>(a.count)) + " rows and " +
                     name_b + " " + std::to_string(static_cast<long long>(b.count)) +
                     ": give the same number, or one of them alone");
}

Eigen::Matrix3Xd points_3xn(const py::handle& object, const char* name) {
  const Batch b = as_batch(object, {3}, name);
  if (b.single) throw InvalidInput(std::string(name) + " must have shape (N, 3): one row per point");
  // Row-major (N, 3) is column-major (3, N): one copy, no transpose pass.
  Eigen::Matrix3Xd m = Eigen::Map<const Eigen::Matrix3Xd>(b.array.data(), 3, b.count);
  return m;
}

std::vector<double> weights_of(const py::object& weights, py::ssize_t n, const char* name) {
  if (weights.is_none()) return {};
  const Array w = numeric_array(weights, name);
  if (w.ndim() != 1 || w.shape(0) != n) {
    throw InvalidInput(std::string(name) + " must have one entry per row (" + std::to_string(static_cast<long long>(n)) +
                       "), got " + std::to_string(static_cast<long long>(w.size())) +
                       (w.ndim() == 1 ? "" : " in " + std::to_string(static_cast<long long>(w.ndim())) + " dimensions"));
  }
  return std::vector<double>(w.data(), w.data() + n);
}

}  // namespace python
}  // namespace rotkit
