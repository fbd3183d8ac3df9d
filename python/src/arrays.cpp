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

// numpy.ndarray, numpy.asarray, numpy.ma.is_masked and numpy.bool_, looked up
// once. The references are kept for the life of the process, not released at
// exit: freeing Python objects from a static destructor, after the interpreter
// has finalized, would crash.
py::handle numpy_asarray() {
  static const py::handle asarray = py::object(py::module_::import("numpy").attr("asarray")).release();
  return asarray;
}
// numpy.ndarray itself, not a subclass (np.ma.MaskedArray, np.matrix).
bool is_plain_ndarray(const py::handle& object) {
  static const py::handle ndarray = py::object(py::module_::import("numpy").attr("ndarray")).release();
  return py::type::handle_of(object).is(ndarray);
}
py::handle numpy_is_masked() {
  static const py::handle is_masked = py::object(py::module_::import("numpy.ma").attr("is_masked")).release();
  return is_masked;
}
py::handle numpy_bool_type() {
  static const py::handle bool_type = py::object(py::module_::import("numpy").attr("bool_")).release();
  return bool_type;
}

}  // namespace

std::string type_name(const py::handle& object) {
  const py::handle type = py::type::handle_of(object);
  const std::string module = py::str(type.attr("__module__"));
  const std::string name = py::str(type.attr("__qualname__"));
  return module == "builtins" ? name : module + "." + name;
}

py::array checked_numeric_array(const py::handle& object, const std::string& name) {
  // np.asarray without a dtype first, so that the dtype numpy infers can be
  // judged: forcecast to float64 straight away would parse "1" strings, count
  // datetime ticks and drop imaginary parts without a word.
  py::array array;
  try {
    array = py::isinstance<py::array>(object) ? py::reinterpret_borrow<py::array>(object)
                                              : py::array(numpy_asarray()(object));
  } catch (py::error_already_set& e) {  // ragged nested lists, objects whose __array__ fails
    throw InvalidInput(name + " must be an array of numbers, got " + type_name(object) + " (numpy: " +
                       std::string(py::str(e.value())) + ")");
  }
  // A masked array hands over its data, masked entries included: they would
  // be used as values, so a mask that hides anything is refused.
  const bool array_subclass = py::isinstance<py::array>(object) && !is_plain_ndarray(object);
  if (array_subclass && py::hasattr(object, "mask") && numpy_is_masked()(object).cast<bool>()) {
    throw InvalidInput(name + " is a masked array with masked entries: fill or compress it first");
  }
  const char kind = array.dtype().kind();
  if (kind != 'i' && kind != 'u' && kind != 'f') {
    const std::string dtype = py::str(array.dtype());
    std::string got;
    if (py::isinstance<py::array>(object)) {
      got = "an array of dtype " + dtype;
    } else if (kind == 'O') {
      got = type_name(object);  // None, a dict, ...
      if (py::isinstance<py::list>(object) || py::isinstance<py::tuple>(object)) {
        got += " whose entries numpy cannot read as one numeric dtype (it gives dtype object)";  // None, 10**400
      }
    } else {
      got = type_name(object) + " (numpy reads it as dtype " + dtype + ")";
    }
    std::string why;
    if (kind == 'c') why = ": the imaginary part would be dropped";
    if (kind == 'b') why = ": pass .astype(float) if 0 and 1 are meant";
    throw InvalidInput(name + " must be real numbers (integer or floating dtype), got " + got + why);
  }
  return array;
}

Array numeric_array(const py::handle& object, const std::string& name) {
  const py::array array = checked_numeric_array(object, name);
  // Integer, float16/32/128: one checked cast to C-contiguous float64 (a copy
  // for any other layout: strided, negative strides, Fortran order). A
  // float64 C-contiguous array is returned as it is: read in place.
  Array a = Array::ensure(array);
  if (!a) throw InvalidInput(name + " must be an array of numbers");
  return a;
}

double real_number(const py::handle& object, const char* name) {
  const Array a = numeric_array(object, name);
  if (a.ndim() != 0) {
    throw InvalidInput(std::string(name) + " must be a single number, got shape " +
                       shape_text(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim())));
  }
  return a.data()[0];
}

namespace {

// An int-like Python object (int, numpy integer; not bool, not float) as a Python int.
py::int_ python_integer(const py::handle& object, const char* name) {
  const py::handle numpy_bool = numpy_bool_type();
  if (PyBool_Check(object.ptr()) || py::isinstance(object, numpy_bool) || !PyIndex_Check(object.ptr())) {
    throw InvalidInput(std::string(name) + " must be an integer, got " + type_name(object));
  }
  PyObject* index = PyNumber_Index(object.ptr());
  if (index == nullptr) {  // e.g. a 0-d float array: it has __index__, which refuses
    PyErr_Clear();
    throw InvalidInput(std::string(name) + " must be an integer, got " + type_name(object));
  }
  return py::reinterpret_steal<py::int_>(index);
}

}  // namespace

long long integer_in(const py::handle& object, const char* name, long long low, long long high) {
  const py::int_ value = python_integer(object, name);
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
  if (overflow != 0 || v < low || v > high) {
    throw InvalidInput(std::string(name) + " must be an integer in [" + std::to_string(low) + ", " +
                       std::to_string(high) + "], got " + std::string(py::str(py::handle(value))));
  }
  return v;
}

std::uint64_t unsigned_integer(const py::handle& object, const char* name, std::uint64_t high) {
  const py::int_ value = python_integer(object, name);
  if (value < py::int_(0) || value > py::int_(high)) {
    throw InvalidInput(std::string(name) + " must be an integer in [0, " + std::to_string(high) + "], got " +
                       std::string(py::str(py::handle(value))));
  }
  return static_cast<std::uint64_t>(PyLong_AsUnsignedLongLong(value.ptr()));  // in range: cannot fail
}

bool flag(const py::handle& object, const char* name) {
  if (PyBool_Check(object.ptr())) return object.ptr() == Py_True;
  if (py::isinstance(object, numpy_bool_type())) return PyObject_IsTrue(object.ptr()) == 1;
  throw InvalidInput(std::string(name) + " must be True or False, got " + type_name(object));
}

std::string text(const py::handle& object, const char* name) {
  if (!PyUnicode_Check(object.ptr())) {
    throw InvalidInput(std::string(name) + " must be a str, got " + type_name(object));
  }
  return object.cast<std::string>();
}

std::string path_text(const py::handle& object, const char* name) {
  if (PyUnicode_Check(object.ptr())) return object.cast<std::string>();
  if (!py::hasattr(object, "__fspath__")) {
    throw InvalidInput(std::string(name) + " must be a str or os.PathLike, got " + type_name(object));
  }
  const py::object path = py::module_::import("os").attr("fspath")(object);
  return text(path, name);
}

Batch as_batch(const py::handle& object, const std::vector<py::ssize_t>& item_shape, const char* name) {
  Batch b;
  b.array = numeric_array(object, name);
  b.name = name;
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

QuatOrder parse_order(const py::handle& order_in) {
  const std::string order = text(order_in, "order");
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

Eigen::Quaterniond unit_quaternion_at(const Batch& b, py::ssize_t i, QuatOrder order, double tolerance,
                                      const char* name) {
  // The row's name ("quaternions[17]") is made only for a message.
  return checked_unit_quaternion(quat_from_buffer(b.item(i), order), tolerance, [&] { return row_name(name, b, i); });
}

double norm_tolerance(const py::handle& object, const char* name) {
  const double tolerance = real_number(object, name);
  if (!(tolerance >= 0)) {
    throw InvalidInput(std::string(name) + " must be >= 0 (inf accepts any norm), got " + format_number(tolerance));
  }
  return tolerance;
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

namespace {
py::module_ results_module() { return py::module_::import("rotkit._results"); }
const char* order_name(QuatOrder order) { return order == QuatOrder::xyzw ? "xyzw" : "wxyz"; }
}  // namespace

py::object result_rotation(const Eigen::Quaterniond& q) {
  Array wxyz = new_batch(1, true, {4});
  put_quaternion(wxyz, 0, q, QuatOrder::wxyz);
  return results_module().attr("rotation_from_quaternion")(wxyz, "wxyz");
}

py::object result_quaternion(const Eigen::Quaterniond& q, QuatOrder order) {
  Array values = new_batch(1, true, {4});
  put_quaternion(values, 0, q, order);
  return results_module().attr("quaternion_array")(values, order_name(order));
}

std::string result_quaternion_text(const Eigen::Quaterniond& q, QuatOrder order) {
  Array values = new_batch(1, true, {4});
  put_quaternion(values, 0, q, order);
  return py::str(results_module().attr("format_quaternion")(values, order_name(order)));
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

PointsArray points_view(const py::handle& object, const char* name) {
  Batch b = as_batch(object, {3}, name);
  if (b.single) throw InvalidInput(std::string(name) + " must have shape (N, 3): one row per point");
  const double* data = b.array.data();
  return PointsArray{std::move(b.array), Eigen::Map<const Eigen::Matrix3Xd>(data, 3, b.count)};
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
