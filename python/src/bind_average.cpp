// rotkit.average in Python: the single-rotation means with their spread,
// uncertainty and uniqueness diagnosis, and the streaming accumulators.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/average/accumulator.h"
#include "rotkit/average/average.h"
#include "rotkit/average/effective_sample_size.h"
#include "rotkit/average/rows.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/registry.h"
#include "rotkit/core/robust_loss.h"

namespace rotkit {
namespace python {

namespace {

namespace avg = rotkit::average;

// The readings of a mean: unit quaternions as the command line takes them
// (rotkit average: a norm off 1 by more than the tolerance is refused, not
// silently normalized: a reading of norm 2 or 1e-300 is a broken reading).
//
// Read in place (issue 13: no copy of the caller's array): a float64
// C-contiguous array is the buffer the means read (average/rows.h, in either
// order); other dtypes and layouts are converted once (numeric_array). Every
// row is checked here, without being stored, so that errors name
// quaternions[i]. Rows whose norm is within the tolerance but not 1 to
// rounding are normalized: in the converted array when it is rotkit's own,
// otherwise into one normalized copy (the caller's array is never written).
struct Readings {
  Array array;  ///< keeps the buffer alive (the caller's, or the converted one)
  avg::QuaternionRows rows;
  /// The rows are the caller's own buffer (float64, C order, unit to
  /// rounding): the result then gives residuals_rad on demand from it.
  bool in_place = false;
};

// |q|^2 within rotkit::kUnitNormToRounding of 1: unit to rounding, read as
// it is (average's prepare uses the same bound, so it makes no normalized copy
// of its own either).

Readings readings_of(const py::handle& q_in, QuatOrder order, double tolerance) {
  Batch q = as_batch(q_in, {4}, "quaternions");
  if (q.single) throw InvalidInput("quaternions must have shape (N, 4): one row per reading");
  bool all_unit = true;
  for (py::ssize_t i = 0; i < q.count; ++i) {
    const double* r = q.item(i);
    const double n2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3];
    if (std::abs(n2 - 1.0) <= kUnitNormToRounding) continue;  // NaN fails: checked below
    unit_quaternion_at(q, i, order, tolerance, "quaternions");  // throws naming the row, or accepts it
    all_unit = false;
  }
  Readings out;
  if (!all_unit) {
    // A fresh conversion (not the caller's object, owning its data, referenced
    // by nobody else) is ours to normalize; otherwise one normalized copy.
    const bool ours = q.array.ptr() != q_in.ptr() && q.array.owndata() && q.array.ref_count() == 1;
    Array normalized = ours ? q.array : Array(std::vector<py::ssize_t>{q.count, 4});
    double* dst = normalized.mutable_data();
    for (py::ssize_t i = 0; i < q.count; ++i) {
      const double* r = q.item(i);
      const double norm = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
      if (std::abs(norm * norm - 1.0) <= kUnitNormToRounding) {
        if (!ours) std::copy(r, r + 4, dst + 4 * i);
      } else {
        // checked_unit_quaternion's q / |q| (stable for tiny and huge norms).
        const Eigen::Quaterniond u = unit_quaternion_at(q, i, order, tolerance, "quaternions");
        quat_to_buffer(u, dst + 4 * i, order);
      }
    }
    q.array = normalized;
  }
  out.array = q.array;
  out.rows = avg::QuaternionRows{out.array.data(), static_cast<std::size_t>(q.count), order};
  out.in_place = py::isinstance<py::array>(q_in) &&
                 py::reinterpret_borrow<py::array>(q_in).data() == static_cast<const void*>(out.array.data());
  return out;
}

// The mean result with its rotation in the caller's quaternion order.
//
// Peak memory (issue 13: at most 1.2 times the input): a mean of readings
// read in place stores no per-sample doubles during the call
// (MeanOptions::keep_residuals, RobustMeanOptions::keep_robust_weights and
// keep_outlier_indices false: 2 bytes per reading for the exact median and
// 1 bit for the outlier flags); the result keeps a reference to the caller's
// array and computes residuals_rad from it and the rotation when first asked
// for (then kept), robust_weights from those, outlier_indices from the flags.
struct PyMean {
  avg::MeanResult r;
  QuatOrder order;
  /// The robust means' loss: robust_weights are computed from residuals_rad
  /// when asked for.
  RobustLoss weights_loss{LossKind::none, 1.0};
  /// The readings (the caller's array) when residuals_rad is given on demand;
  /// None when the result holds them (or has none: rotation_only, accumulators).
  py::object readings = py::none();
  avg::QuaternionRows rows;
  Eigen::Quaterniond span_rotation = Eigen::Quaterniond::Identity();  ///< mean_of_rows' (bitwise residuals)
};

// residuals_rad, computed from the readings on first use when the call kept none.
const std::vector<double>& residuals_of(PyMean& p) {
  if (!p.readings.is_none()) {
    p.r.residuals_rad = without_gil([&] { return avg::residual_angles_of_rows(p.rows, p.r.rotation, &p.span_rotation); });
    p.readings = py::none();
  }
  return p.r.residuals_rad;
}

// robust_weights: the library's own when it kept them, otherwise from the
// residuals and the loss (average::robust_weights_of).
std::vector<double> robust_weights_of(PyMean& p) {
  if (!p.r.robust_weights.empty() || !p.weights_loss.robust()) return p.r.robust_weights;
  return avg::robust_weights_of(residuals_of(p), p.weights_loss);
}

// outlier_indices: the library's own when it kept them, otherwise the set flags.
std::vector<std::size_t> outlier_indices_of(const PyMean& p) {
  if (!p.r.outlier_indices.empty()) return p.r.outlier_indices;
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < p.r.outlier_flags.size(); ++i) {
    if (p.r.outlier_flags[i]) out.push_back(i);
  }
  return out;
}

// The options' per-sample outputs for readings `r`: stored by the call only
// when the readings are not the caller's own (a converted array, freed after
// the call); otherwise given on demand (above).
void set_keep(const Readings& r, avg::MeanOptions* options) { options->keep_residuals = !r.in_place; }
void set_keep(const Readings& r, avg::RobustMeanOptions* options) {
  options->keep_residuals = !r.in_place;
  options->keep_robust_weights = false;
  options->keep_outlier_indices = false;
}

// The result of a mean of readings `r`: residuals on demand when the call kept none.
PyMean with_readings(PyMean p, const Readings& r, const Eigen::Quaterniond& span_rotation) {
  if (p.r.residuals_rad.empty() && !std::isnan(p.r.rms_residual_rad) && r.rows.count > 0) {
    p.readings = r.array;
    p.rows = r.rows;
    p.span_rotation = span_rotation;
  }
  return p;
}

// A diagnosis a method does not compute is NaN in MeanResult (mean.h): None in
// Python, as within_uniqueness_ball is, so that no NaN reaches the caller.
py::object known(double value) { return std::isnan(value) ? py::object(py::none()) : py::object(py::float_(value)); }

// README: "a well-formed input whose answer is not unique raises
// rotkit.DegenerateInput". A non-unique mean (uniqueness.unique false: a zero
// eigengap for the chordal and eigen means, samples outside every ball of
// radius pi/2 for the geodesic ones, no inliers for the robust ones; mean.h)
// is one of several equally good answers, so it is refused with the reason,
// unless the caller asks for it anyway (allow_degenerate=True) to read the
// diagnosis.
PyMean checked_mean(avg::MeanResult r, QuatOrder order, const py::object& allow_degenerate, const char* method,
                    bool rotation_only = false) {
  const bool allow = flag(allow_degenerate, "allow_degenerate");  // checked whatever the outcome
  // rotation_only asks for no diagnosis: the result says what was not
  // diagnosed (.unique, .reason) rather than raising.
  if (!r.uniqueness.unique && !allow && !rotation_only) {
    throw DegenerateInput(std::string(method) + ": the mean is not unique: " + r.uniqueness.reason +
                          " (allow_degenerate=True returns it with this diagnosis)");
  }
  PyMean out;
  out.r = std::move(r);
  out.order = order;
  return out;
}

constexpr const char* kMeanArgs =
    "\n\nquaternions: (N, 4) unit quaternions in `order` (any sign); a row whose norm is off 1 by more than "
    "`tolerance` (default 1e-6, as `rotkit average`; in [0, 1) as everywhere in rotkit) raises InvalidInput "
    "naming the row (normalize rows of other norms yourself). weights: None or (N,) finite >= 0. A mean that is not unique raises DegenerateInput with "
    "the reason unless allow_degenerate=True (then .unique and .reason say so). rotation_only=True computes the "
    "rotation alone (MeanOptions::rotation_only: no residual statistics, uniqueness not diagnosed beyond the "
    "eigengap of the closed forms, never DegenerateInput: .unique and .reason say what was not diagnosed), "
    "the fastest call.";

using Mean = avg::MeanResult (*)(avg::SampleSpan, const avg::Weights&, const avg::MeanOptions&);

void def_closed_form(py::module_& m, const char* name, Mean f, const char* doc) {
  m.def(name, [f, name](const py::handle& q, const py::object& weights, const py::object& order,
                        const py::object& tolerance, const py::object& allow_degenerate,
                        const py::object& rotation_only) {
    const QuatOrder o = parse_order(order);
    avg::MeanOptions options;
    options.rotation_only = flag(rotation_only, "rotation_only");
    const Readings r = readings_of(q, o, norm_tolerance(tolerance, "tolerance"));
    set_keep(r, &options);
    const avg::Weights w = weights_of(weights, static_cast<py::ssize_t>(r.rows.count), "weights");
    Eigen::Quaterniond span_rotation;
    return with_readings(checked_mean(without_gil([&] {
      return avg::mean_of_rows(r.rows, [&](avg::SampleSpan s) { return f(s, w, options); }, &span_rotation);
    }), o, allow_degenerate, name, options.rotation_only), r, span_rotation);
  }, py::arg("quaternions"), py::arg("weights") = py::none(), py::arg("order") = "wxyz",
     py::arg("tolerance") = kUnitNormTolerance, py::arg("allow_degenerate") = false,
     py::arg("rotation_only") = false, (std::string(doc) + kMeanArgs).c_str());
}

constexpr long long kMaxIterations = std::numeric_limits<int>::max();

// The arguments as the library's options; the library validates them
// (rotkit::average::validate: InvalidInput naming the method and the field),
// so only their Python types are checked here.
avg::MeanOptions mean_options(const py::object& max_iterations, const py::object& tolerance_rad,
                              const py::object& rotation_only) {
  avg::MeanOptions o;
  o.rotation_only = flag(rotation_only, "rotation_only");
  o.max_iterations = static_cast<int>(integer_in(max_iterations, "max_iterations", 1, kMaxIterations));
  o.tolerance_rad = real_number(tolerance_rad, "tolerance_rad");
  return o;
}

// loss: a name of core's robust losses (huber, cauchy, geman-mcclure, tls, ...;
// rotkit::parse_loss_kind), its scale scale_rad.
avg::RobustMeanOptions robust_options(const py::object& loss, const py::object& scale_rad,
                                      const py::object& outlier_threshold_rad, const py::object& max_iterations,
                                      const py::object& tolerance_rad, const py::object& rotation_only) {
  avg::RobustMeanOptions o;
  static_cast<avg::MeanOptions&>(o) = mean_options(max_iterations, tolerance_rad, rotation_only);
  o.loss.kind = parse_loss_kind(text(loss, "loss"));
  o.loss.scale = real_number(scale_rad, "scale_rad");
  o.outlier_threshold_rad = real_number(outlier_threshold_rad, "outlier_threshold_rad");
  return o;
}

// ---- pickling: the accumulators' sufficient statistics, exactly ----
// A dict of Python floats and ints (doubles and 64-bit counts: exact), with a
// format tag so that a later layout can still read or refuse this one. Restoring goes
// through from_state, which checks every field (InvalidInput for a corrupted state).
constexpr int kStateFormat = 1;

py::list float_list(const double* values, std::size_t n) {
  py::list out;
  for (std::size_t i = 0; i < n; ++i) out.append(py::float_(values[i]));
  return out;
}

py::dict moments_dict(const avg::QuaternionMomentsState& s) {
  py::dict d;
  d["k"] = float_list(s.k.data(), s.k.size());
  d["weight_sum"] = s.weight_sum;
  d["weight_sq_sum"] = s.weight_sq_sum;
  d["count"] = s.count;
  d["weight_unit"] = s.weight_unit;
  d["unit_norm_tolerance"] = s.unit_norm_tolerance;
  return d;
}

// Entry `key` of a state dict, or InvalidInput naming what is missing.
py::object state_entry(const py::dict& d, const char* key, const char* who) {
  if (!d.contains(key)) throw InvalidInput(std::string(who) + " state: missing '" + key + "'");
  return d[key];
}

template <std::size_t N>
void fill_floats(const py::object& values, std::array<double, N>* out, const char* key, const char* who) {
  const Array a = numeric_array(values, std::string(who) + " state '" + key + "'");
  if (a.ndim() != 1 || a.shape(0) != static_cast<py::ssize_t>(N)) {
    throw InvalidInput(std::string(who) + " state: '" + key + "' must hold " + std::to_string(N) + " numbers");
  }
  for (std::size_t i = 0; i < N; ++i) (*out)[i] = a.data()[i];
}

avg::QuaternionMomentsState moments_state(const py::dict& d, const char* who) {
  avg::QuaternionMomentsState s;
  fill_floats(state_entry(d, "k", who), &s.k, "k", who);
  s.weight_sum = real_number(state_entry(d, "weight_sum", who), "weight_sum");
  s.weight_sq_sum = real_number(state_entry(d, "weight_sq_sum", who), "weight_sq_sum");
  s.count = unsigned_integer(state_entry(d, "count", who), "count", std::numeric_limits<std::uint64_t>::max());
  s.weight_unit = real_number(state_entry(d, "weight_unit", who), "weight_unit");
  s.unit_norm_tolerance = real_number(state_entry(d, "unit_norm_tolerance", who), "unit_norm_tolerance");
  return s;
}

py::dict checked_state_dict(const py::object& state, const char* who) {
  if (!py::isinstance<py::dict>(state)) {
    throw InvalidInput(std::string(who) + " state must be a dict, got " + type_name(state));
  }
  const py::dict d = py::reinterpret_borrow<py::dict>(state);
  const long long format = integer_in(state_entry(d, "format", who), "format", 0, 1000);
  if (format != kStateFormat) {
    throw InvalidInput(std::string(who) + " state: format " + std::to_string(format) + " is not known (this rotkit "
                       "reads format " + std::to_string(kStateFormat) + ")");
  }
  return d;
}

py::dict state_of(const avg::QuaternionEigenAccumulator& a) {
  py::dict d = moments_dict(a.state());
  d["format"] = kStateFormat;
  return d;
}
py::dict state_of(const avg::ChordalAccumulator& a) {
  const avg::ChordalAccumulatorState s = a.state();
  py::dict d;
  d["format"] = kStateFormat;
  d["quaternions"] = moments_dict(s.quaternions);
  d["matrix_sum"] = float_list(s.matrix_sum.data(), s.matrix_sum.size());
  d["matrix_weight_sum"] = s.matrix_weight_sum;
  d["matrix_weight_sq_sum"] = s.matrix_weight_sq_sum;
  d["matrix_count"] = s.matrix_count;
  d["matrix_unit"] = s.matrix_unit;
  return d;
}

template <typename Accumulator>
Accumulator from_state_dict(const py::object& state, const char* who);
template <>
avg::QuaternionEigenAccumulator from_state_dict(const py::object& state, const char* who) {
  return avg::QuaternionEigenAccumulator::from_state(moments_state(checked_state_dict(state, who), who));
}
template <>
avg::ChordalAccumulator from_state_dict(const py::object& state, const char* who) {
  const py::dict d = checked_state_dict(state, who);
  avg::ChordalAccumulatorState s;
  const py::object q = state_entry(d, "quaternions", who);
  if (!py::isinstance<py::dict>(q)) throw InvalidInput(std::string(who) + " state: 'quaternions' must be a dict");
  s.quaternions = moments_state(py::reinterpret_borrow<py::dict>(q), who);
  fill_floats(state_entry(d, "matrix_sum", who), &s.matrix_sum, "matrix_sum", who);
  s.matrix_weight_sum = real_number(state_entry(d, "matrix_weight_sum", who), "matrix_weight_sum");
  s.matrix_weight_sq_sum = real_number(state_entry(d, "matrix_weight_sq_sum", who), "matrix_weight_sq_sum");
  s.matrix_count =
      unsigned_integer(state_entry(d, "matrix_count", who), "matrix_count", std::numeric_limits<std::uint64_t>::max());
  s.matrix_unit = real_number(state_entry(d, "matrix_unit", who), "matrix_unit");
  return avg::ChordalAccumulator::from_state(s);
}

template <typename Accumulator>
void def_accumulator(py::module_& m, const char* name, const char* doc) {
  py::class_<Accumulator>(m, name, doc)
      .def(py::init<>())
      // Pickled as (class, (state,)): unpickling calls the constructor from a
      // state, under every pickle protocol (pybind11's py::pickle aborts the
      // process under protocols 0 and 1, whose copyreg path allocates the
      // instance without pybind11's constructor).
      .def(py::init([name](const py::object& state) { return from_state_dict<Accumulator>(state, name); }),
           py::arg("state"), "The accumulator of a `state` dict (what pickle stores); a corrupted or foreign state "
                             "raises InvalidInput.")
      .def("__reduce__", [](const py::object& self) {
        return py::make_tuple(self.get_type(), py::make_tuple(state_of(self.cast<const Accumulator&>())));
      })
      .def("__copy__", [](const Accumulator& a) { return Accumulator(a); })
      .def("__deepcopy__", [](const Accumulator& a, const py::object&) { return Accumulator(a); }, py::arg("memo"))
      .def_property_readonly("state", [](const Accumulator& a) { return state_of(a); },
                             "The sufficient statistics as a dict of floats and ints, exactly (what pickle stores; "
                             "type(acc)(acc.state) restores it).")
      .def("add", [](Accumulator& a, const py::handle& q_in, const py::object& weights, const py::object& order,
                     const py::object& tolerance_in) {
        const QuatOrder o = parse_order(order);
        const double tolerance = norm_tolerance(tolerance_in, "tolerance");
        const py::array raw = checked_numeric_array(q_in, "quaternions");
        const bool single = raw.ndim() == 1 && raw.shape(0) == 4;
        if (!single && !(raw.ndim() == 2 && raw.shape(1) == 4)) {
          as_batch(raw, {4}, "quaternions");  // raises the shape error
        }
        const py::ssize_t count = single ? 1 : raw.shape(0);
        const std::vector<double> w = weights_of(weights, count, "weights");
        // Added to a copy, kept only when every row was accepted (the
        // accumulator checks the weights): a bad row leaves it as it was.
        Accumulator updated = a;
        const auto add_rows = [&](const Batch& q, py::ssize_t first) {
          for (py::ssize_t i = 0; i < q.count; ++i) {
            const double* r = q.item(i);
            const double n2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3];
            const std::size_t k = static_cast<std::size_t>(first + i);
            const double weight = w.empty() ? 1.0 : w[k];
            if (std::abs(n2 - 1.0) <= kUnitNormToRounding) {  // the usual row: no message built
              updated.add(quat_from_buffer(r, o), weight);
            } else {
              const std::string row = single ? std::string("quaternions")
                                             : "quaternions[" + std::to_string(static_cast<long long>(k)) + "]";
              updated.add(checked_unit_quaternion(quat_from_buffer(r, o), tolerance, row), weight);
            }
          }
        };
        const bool in_place = raw.dtype().is(py::dtype::of<double>()) &&
                              (raw.flags() & py::array::c_style) == py::array::c_style;
        if (in_place || single) {
          add_rows(as_batch(raw, {4}, "quaternions"), 0);
        } else {
          // Another dtype or layout: converted a block of rows at a time, so
          // that the memory added stays a fixed 512 KB whatever N is.
          constexpr py::ssize_t kBlockRows = 16384;
          for (py::ssize_t first = 0; first < count; first += kBlockRows) {
            const py::ssize_t last = std::min(count, first + kBlockRows);
            const py::object block = raw[py::slice(first, last, 1)];
            add_rows(as_batch(block, {4}, "quaternions"), first);
          }
        }
        a = updated;
      }, py::arg("quaternions"), py::arg("weights") = py::none(), py::arg("order") = "wxyz",
         py::arg("tolerance") = kUnitNormTolerance,
         "Adds one (4,) or many (N, 4) readings: unit quaternions, a norm off 1 by more than `tolerance` (default "
         "1e-6, as `rotkit average`) raises InvalidInput naming the row; a bad row adds nothing.")
      .def("merge", [name](Accumulator& a, const py::object& other) { a.merge(instance_of<Accumulator>(other, "other", name)); },
           py::arg("other"), "Adds another accumulator's readings (for parallel or chunked streams).")
      .def("result", [name](const Accumulator& a, const py::object& order, const py::object& allow_degenerate) {
        const QuatOrder o = parse_order(order);
        return checked_mean(a.result(), o, allow_degenerate, name);
      }, py::arg("order") = "wxyz", py::arg("allow_degenerate") = false,
         "The mean so far; a mean that is not unique (zero eigengap) raises DegenerateInput unless allow_degenerate=True.")
      .def_property_readonly("count", &Accumulator::count)
      .def_property_readonly("total_weight", &Accumulator::total_weight);
}

}  // namespace

void bind_average(py::module_& m) {
  py::class_<PyMean>(m, "MeanResult", "A mean with its spread, uncertainty and uniqueness (rotkit::average::MeanResult).")
      .def_property_readonly("rotation", [](const PyMean& p) { return result_rotation(p.r.rotation); },
                             "The mean as a rotkit.Rotation (as FitResult.rotation; .quaternion and .matrix are the "
                             "arrays).")
      .def_property_readonly("quaternion", [](const PyMean& p) { return result_quaternion(p.r.rotation, p.order); },
                             "The mean as a canonical quaternion (w >= 0) in the order the function was called with; "
                             "call it for another: m.quaternion(order='xyzw').")
      .def_property_readonly("order", [](const PyMean& p) { return p.order == QuatOrder::xyzw ? "xyzw" : "wxyz"; },
                             "The quaternion order of .quaternion and of the printed summary.")
      .def_property_readonly("matrix", [](const PyMean& p) { return Eigen::Matrix3d(matrix_from_quat(p.r.rotation)); },
                             "The mean as a 3x3 rotation matrix.")
      .def_property_readonly("count", [](const PyMean& p) { return p.r.count; })
      .def_property_readonly("total_weight", [](const PyMean& p) { return p.r.total_weight; })
      .def_property_readonly("effective_count", [](const PyMean& p) { return p.r.effective_count; },
                             "Kish's (sum w)^2 / sum w^2.")
      .def_property_readonly("residuals_rad", [](const py::object& self) {
        // A view of the result's own vector (no copy of N doubles), which
        // keeps the result alive; read-only, as the result is.
        PyMean& p = self.cast<PyMean&>();
        const std::vector<double>& residuals = residuals_of(p);
        Array view(std::vector<py::ssize_t>{static_cast<py::ssize_t>(residuals.size())}, residuals.data(), self);
        py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
        return view;
      }, "Geodesic angle from the mean to each reading, input order (a read-only view of the result). For "
         "readings read in place (float64, C order) it is computed from them and the rotation when first asked "
         "for (the result keeps a reference to the input array until then: do not modify it before), so that the "
         "call itself stores no N doubles; the statistics (median included) are the call's own, exact.")
      .def_property_readonly("rms_residual_rad", [](const PyMean& p) { return p.r.rms_residual_rad; })
      .def_property_readonly("median_residual_rad", [](const PyMean& p) { return known(p.r.median_residual_rad); },
                             "Weighted median residual angle; None for accumulators (no samples kept).")
      .def_property_readonly("max_residual_rad", [](const PyMean& p) { return known(p.r.max_residual_rad); },
                             "Largest residual angle; None for accumulators (no samples kept).")
      .def_property_readonly("scatter_covariance", [](const PyMean& p) { return p.r.scatter_covariance; },
                             "Weighted scatter of the residuals, 3x3 rad^2, right tangent space of the mean.")
      .def_property_readonly("mean_covariance", [](const PyMean& p) -> py::object {
        // Undefined for n_eff <= 1 (mean.h: NaN entries): None, as FitResult.covariance.
        if (!p.r.mean_covariance.allFinite()) return py::none();
        return py::cast(Eigen::Matrix3d(p.r.mean_covariance));
      }, "Standard error (covariance) of the mean, 3x3 rad^2, right tangent space; None when the effective "
         "count is <= 1.")
      .def_property_readonly("iterations", [](const PyMean& p) { return p.r.iterations; })
      .def_property_readonly("final_step_rad", [](const PyMean& p) { return p.r.final_step_rad; })
      .def_property_readonly("final_gradient_norm", [](const PyMean& p) { return p.r.final_gradient_norm; })
      .def_property_readonly("converged", [](const PyMean& p) { return p.r.converged; })
      .def_property_readonly("unique", [](const PyMean& p) { return p.r.uniqueness.unique; })
      .def_property_readonly("eigengap", [](const PyMean& p) { return known(p.r.uniqueness.eigengap); },
                             "(lambda_1 - lambda_2) / sum w of sum w q q^T, in [0, 1]: chordal and eigen means; "
                             "None for the others.")
      .def_property_readonly("enclosing_radius_rad", [](const PyMean& p) {
        return known(p.r.uniqueness.enclosing_radius_rad);
      }, "Radius of a geodesic ball holding the samples (inliers), radians; None for accumulators (no samples kept).")
      .def_property_readonly("within_uniqueness_ball", [](const PyMean& p) -> py::object {
        // Accumulators keep no samples: the ball is unknown (NaN radius), None rather than False.
        if (std::isnan(p.r.uniqueness.enclosing_radius_rad)) return py::none();
        return py::bool_(p.r.uniqueness.within_uniqueness_ball);
      })
      .def_property_readonly("reason", [](const PyMean& p) { return p.r.uniqueness.reason; },
                             "Why the mean is not (or may not be) unique; empty when it is.")
      .def_property_readonly("robust_weights", [](PyMean& p) { return robust_weights_of(p); },
                             "The final IRLS weight rho'(theta_i^2) of each reading (robust means; empty otherwise).")
      .def_property_readonly("outlier_indices", [](const PyMean& p) { return outlier_indices_of(p); },
                             "Indices of the readings flagged as outliers (robust means; empty otherwise).")
      .def_property_readonly("outlier_flags", [](const PyMean& p) { return p.r.outlier_flags; },
                             "One flag per reading: is it an outlier (robust means; empty otherwise).")
      .def_property_readonly("outliers", [](const PyMean& p) { return outlier_indices_of(p); },
                             "The same as outlier_indices (the name of rotkit average's JSON).")
      .def_property_readonly("inlier_count", [](const PyMean& p) -> py::object {
        if (p.r.outlier_flags.empty()) return py::none();
        return py::int_(p.r.inlier_count);
      }, "Robust means: readings of positive weight not flagged as outliers (None for the other means).")
      .def_property_readonly("inlier_rms_residual_rad", [](const PyMean& p) { return known(p.r.inlier_rms_residual_rad); },
                             "Robust means: weighted RMS residual angle over the inliers alone (rms_residual_rad is over "
                             "every reading); None otherwise.")
      .def_property_readonly("inlier_max_residual_rad", [](const PyMean& p) { return known(p.r.inlier_max_residual_rad); },
                             "Robust means: the largest residual angle of an inlier; None otherwise.")
      .def_property_readonly("inlier_scatter_covariance", [](const PyMean& p) -> py::object {
        if (!p.r.inlier_scatter_covariance.allFinite()) return py::none();
        return py::cast(Eigen::Matrix3d(p.r.inlier_scatter_covariance));
      }, "Robust means: the weighted scatter of the inliers' residuals, 3x3 rad^2, right tangent space; None otherwise.")
      .def("__repr__", [](const PyMean& p) {
        // In the order the mean was asked in, with every digit that reads back.
        std::string text = "MeanResult(quaternion=" + result_quaternion_text(p.r.rotation, p.order) +
                           ", count=" + std::to_string(p.r.count) +
                           ", rms_residual_rad=" + py::str(py::float_(p.r.rms_residual_rad)).cast<std::string>();
        if (!p.r.outlier_flags.empty()) {
          text += ", outliers=" + std::to_string(std::count(p.r.outlier_flags.begin(), p.r.outlier_flags.end(), true)) +
                  ", inlier_rms_residual_rad=" + py::str(known(p.r.inlier_rms_residual_rad)).cast<std::string>();
        }
        return text + ", unique=" + (p.r.uniqueness.unique ? "True" : "False") + ")";
      });

  def_closed_form(m, "chordal_mean", &avg::chordal_mean,
                  "Chordal L2 mean (SVD of sum w R_i with the determinant fix; Hartley et al. 2013).");
  def_closed_form(m, "quaternion_eigen_mean", &avg::quaternion_eigen_mean,
                  "Markley et al. 2007: eigenvector of sum w q q^T (scipy's Rotation.mean).");
  def_closed_form(m, "nlerp_mean", &avg::nlerp_mean, "Normalized sum of hemisphere-aligned quaternions.");
  const auto iterative = [&m](const char* name, avg::MeanResult (*f)(avg::SampleSpan, const avg::Weights&,
                                                                     const avg::MeanOptions&),
                              const char* doc) {
    m.def(name, [f, name](const py::handle& q, const py::object& weights, const py::object& max_iterations,
                          const py::object& tolerance_rad, const py::object& order, const py::object& tolerance,
                          const py::object& allow_degenerate, const py::object& rotation_only) {
      avg::MeanOptions options = mean_options(max_iterations, tolerance_rad, rotation_only);
      const QuatOrder o = parse_order(order);
      const Readings r = readings_of(q, o, norm_tolerance(tolerance, "tolerance"));
      set_keep(r, &options);
      const avg::Weights w = weights_of(weights, static_cast<py::ssize_t>(r.rows.count), "weights");
      Eigen::Quaterniond span_rotation;
      return with_readings(checked_mean(without_gil([&] {
        return avg::mean_of_rows(r.rows, [&](avg::SampleSpan s) { return f(s, w, options); }, &span_rotation);
      }), o, allow_degenerate, name, options.rotation_only), r, span_rotation);
    }, py::arg("quaternions"), py::arg("weights") = py::none(), py::arg("max_iterations") = 200,
       py::arg("tolerance_rad") = 1e-12, py::arg("order") = "wxyz", py::arg("tolerance") = kUnitNormTolerance,
       py::arg("allow_degenerate") = false, py::arg("rotation_only") = false, (std::string(doc) + kMeanArgs).c_str());
  };
  iterative("karcher_mean", &avg::karcher_mean, "Geodesic L2 (Karcher) mean by Riemannian Gauss-Newton.");
  iterative("l1_median", &avg::l1_median, "Geodesic L1 median by Weiszfeld's algorithm (Hartley et al. 2011).");
  const auto robust = [&m](const char* name, avg::MeanResult (*f)(avg::SampleSpan, const avg::Weights&,
                                                                  const avg::RobustMeanOptions&),
                           const char* doc) {
    m.def(name, [f, name](const py::handle& q, const py::object& weights, const py::object& loss,
                          const py::object& scale_rad, const py::object& outlier_threshold_rad,
                          const py::object& max_iterations, const py::object& tolerance_rad, const py::object& order,
                          const py::object& tolerance, const py::object& allow_degenerate,
                          const py::object& rotation_only) {
      const QuatOrder o = parse_order(order);
      avg::RobustMeanOptions options =
          robust_options(loss, scale_rad, outlier_threshold_rad, max_iterations, tolerance_rad, rotation_only);
      const Readings r = readings_of(q, o, norm_tolerance(tolerance, "tolerance"));
      set_keep(r, &options);
      const avg::Weights w = weights_of(weights, static_cast<py::ssize_t>(r.rows.count), "weights");
      Eigen::Quaterniond span_rotation;
      PyMean out = with_readings(checked_mean(without_gil([&] {
        return avg::mean_of_rows(r.rows, [&](avg::SampleSpan s) { return f(s, w, options); }, &span_rotation);
      }), o, allow_degenerate, name, options.rotation_only), r, span_rotation);
      out.weights_loss = options.loss;
      return out;
    }, py::arg("quaternions"), py::arg("weights") = py::none(), py::arg("loss") = "huber",
       py::arg("scale_rad") = avg::RobustMeanOptions().loss.scale, py::arg("outlier_threshold_rad") = 0.0,
       py::arg("max_iterations") = 200, py::arg("tolerance_rad") = 1e-12, py::arg("order") = "wxyz",
       py::arg("tolerance") = kUnitNormTolerance, py::arg("allow_degenerate") = false,
       py::arg("rotation_only") = false, (std::string(doc) + kMeanArgs).c_str());
  };
  robust("robust_mean", &avg::robust_mean,
         "Robust M-estimate (loss: huber, soft_l1, cauchy, arctan, geman-mcclure, tukey or tls; scale_rad its scale in "
         "radians) by IRLS from the L1 median.");
  robust("robust_mean_ceres", &avg::robust_mean_ceres, "The robust mean solved by Ceres on rotkit's SO(3) manifold.");

  // The registry (rotkit::average::mean_methods): every mean by the name the
  // command line takes, with one signature.
  m.def("mean_methods", [] {
    py::list out;
    for (const avg::MeanMethod& method : avg::mean_methods()) {
      py::dict entry;
      entry["name"] = method.name;
      entry["summary"] = method.summary;
      entry["streamable"] = method.streamable();
      entry["robust"] = method.robust();
      entry["loss"] = method.robust() ? py::object(py::str(to_string(method.loss))) : py::object(py::none());
      entry["iterative"] = method.iterative;
      entry["uses_ceres"] = method.uses_ceres;
      entry["geodesic"] = method.geodesic;
      out.append(entry);
    }
    return out;
  }, "Every mean of mean(): a list of dicts with name, summary and the traits streamable, robust (with its "
     "loss), iterative, uses_ceres, geodesic.");
  m.def("mean", [](const py::handle& q, const py::object& method_name, const py::object& weights,
                   const py::object& scale_rad, const py::object& outlier_threshold_rad,
                   const py::object& max_iterations, const py::object& tolerance_rad, const py::object& order,
                   const py::object& tolerance, const py::object& allow_degenerate, const py::object& rotation_only) {
    const avg::MeanMethod& method = avg::lookup_mean_method(text(method_name, "method"));
    const QuatOrder o = parse_order(order);
    // The robust entries fix the loss kind; the options' kind is not read.
    avg::MeanMethodOptions options = robust_options(py::str("huber"), scale_rad, outlier_threshold_rad,
                                                    max_iterations, tolerance_rad, rotation_only);
    const Readings r = readings_of(q, o, norm_tolerance(tolerance, "tolerance"));
    set_keep(r, &options);
    const avg::Weights w = weights_of(weights, static_cast<py::ssize_t>(r.rows.count), "weights");
    Eigen::Quaterniond span_rotation;
    PyMean out = with_readings(
        checked_mean(without_gil([&] { return avg::run_on_rows(method, r.rows, w, options, &span_rotation); }), o,
                     allow_degenerate, method.name, options.rotation_only),
        r, span_rotation);
    if (method.robust()) out.weights_loss = RobustLoss{method.loss, options.loss.scale};
    return out;
  }, py::arg("quaternions"), py::arg("method") = "karcher", py::arg("weights") = py::none(),
     py::arg("scale_rad") = avg::RobustMeanOptions().loss.scale, py::arg("outlier_threshold_rad") = 0.0,
     py::arg("max_iterations") = 200, py::arg("tolerance_rad") = 1e-12, py::arg("order") = "wxyz",
     py::arg("tolerance") = kUnitNormTolerance, py::arg("allow_degenerate") = false,
     py::arg("rotation_only") = false,
     (std::string("The mean by `method`, a name of mean_methods() (as rotkit average --method): ") +
      registry_names(avg::mean_methods()) +
      ". scale_rad and outlier_threshold_rad apply to the robust methods, max_iterations and tolerance_rad to the "
      "iterative ones." + kMeanArgs).c_str());

  // Correlated readings (average/effective_sample_size.h): the standard error
  // of a mean with the residuals' autocorrelation, beside the independent one.
  m.def("correlated_standard_error", [](const py::handle& q, const py::object& mean, const py::object& weights,
                                        const py::object& order, const py::object& tolerance,
                                        const py::object& warn_ratio) {
    const QuatOrder o = parse_order(order);
    const Readings r = readings_of(q, o, norm_tolerance(tolerance, "tolerance"));
    const avg::Weights w = weights_of(weights, static_cast<py::ssize_t>(r.rows.count), "weights");
    avg::CorrelatedErrorOptions options;
    options.warn_ratio = real_number(warn_ratio, "warn_ratio");
    const avg::Samples samples = avg::detail::samples_of_rows(r.rows);
    avg::CorrelatedError e;
    if (mean.is_none()) {
      e = without_gil([&] { return avg::correlated_standard_error(samples, avg::karcher_mean(samples, w), w, options); });
    } else if (py::isinstance<PyMean>(mean)) {
      const avg::MeanResult& result = mean.cast<const PyMean&>().r;
      e = without_gil([&] { return avg::correlated_standard_error(samples, result, w, options); });
    } else {
      const Batch b = as_batch(mean, {4}, "mean");
      if (!b.single) throw InvalidInput("mean must be a MeanResult, one quaternion (4,) or None");
      const Eigen::Quaterniond m_q = quaternion_at(b, 0, o, "mean");
      const Eigen::Matrix3d none = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
      e = without_gil([&] { return avg::correlated_standard_error(samples, m_q, none, w, options); });
    }
    py::dict out;
    out["count"] = e.count;
    out["effective_sample_size"] = Eigen::Vector3d(e.effective_sample_size);
    out["effective_count"] = e.effective_count;
    out["autocorrelation_time"] = Eigen::Vector3d(e.autocorrelation_time);
    out["lags_used"] = Eigen::Vector3i(e.lags_used);
    out["standard_error_rad"] = Eigen::Vector3d(e.correlated_standard_error_rad);
    out["independent_standard_error_rad"] = Eigen::Vector3d(e.independent_standard_error_rad);
    out["batch_means_standard_error_rad"] = Eigen::Vector3d(e.batch_means_standard_error_rad);
    out["batches"] = e.batches;
    out["batch_size"] = e.batch_size;
    out["covariance"] = Eigen::Matrix3d(e.correlated_covariance);
    out["independent_covariance"] = Eigen::Matrix3d(e.independent_covariance);
    out["ratio"] = e.max_ratio;
    out["correlated"] = e.correlated;
    out["warning"] = e.correlated ? py::object(py::str(e.warning)) : py::object(py::none());
    return out;
  }, py::arg("quaternions"), py::arg("mean") = py::none(), py::arg("weights") = py::none(),
     py::arg("order") = "wxyz", py::arg("tolerance") = kUnitNormTolerance, py::arg("warn_ratio") = 2.0,
     "The standard error of a mean that accounts for correlated readings (rotkit::average::"
     "correlated_standard_error): the residuals e_i = log(R_mean^T R_i) in input order, per tangent axis, "
     "Geyer's initial monotone sequence estimate of the integrated autocorrelation time tau (FFT, O(n log n)); "
     "the covariance of the mean with each axis scaled by sqrt(tau) on both sides. mean: a MeanResult of these "
     "quaternions (its covariance is the independent one), one quaternion in `order` (the independent one is "
     "then scatter / n), or None (the Karcher mean). Returns a dict: effective_sample_size (3,), effective_count "
     "(the smallest), autocorrelation_time (3,), lags_used, standard_error_rad (3,, correlated), "
     "independent_standard_error_rad, batch_means_standard_error_rad (sqrt(n) batches), batches, batch_size, "
     "covariance (3x3 rad^2, right tangent space of the mean), independent_covariance, ratio (largest correlated "
     "/ independent), correlated (ratio > warn_ratio) and warning (str, or None).");

  def_accumulator<avg::ChordalAccumulator>(m, "ChordalAccumulator",
                                           "Streaming chordal L2 mean: O(1) memory, merge for chunks.");
  def_accumulator<avg::QuaternionEigenAccumulator>(m, "QuaternionEigenAccumulator",
                                                   "Streaming quaternion-eigen (Markley) mean: O(1) memory.");
}

}  // namespace python
}  // namespace rotkit
