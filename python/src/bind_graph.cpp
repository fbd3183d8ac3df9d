// rotkit.graph in Python: multiple rotation averaging (rotkit::graph) on
// arrays: edges as (from_ids, to_ids, quaternions R_ij = R_from^T R_to) in,
// a GraphResult with numpy arrays out; the view-graph reader of rotkit::data;
// the method registry. View ids are int64 end to end (arbitrary, negative,
// non-contiguous), never floats.
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/registry.h"
#include "rotkit/core/robust_loss.h"
#include "rotkit/core/types.h"
#include "rotkit/core/view_graph.h"
#include "rotkit/data/formats.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/graph/graph.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace python {

namespace {

using IdArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

// The scale of loss="NAME" without one: Chatterjee and Govindu's 5 degrees (as the command line).
constexpr double kDefaultLossScaleRad = 5.0 * kRadiansPerDegree;

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s += (k ? ", " : "") + std::to_string(static_cast<long long>(a.shape(k)));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// View ids: a 1-D array of an integer dtype, as int64 (no copy for a
// C-contiguous int64 array). Floats are refused, not rounded: ids are labels,
// and 2^53 + 1 has no float. uint64 beyond int64 is refused, never wrapped.
IdArray id_array(const py::handle& object, const char* name) {
  static const py::handle asarray = py::object(py::module_::import("numpy").attr("asarray")).release();
  static const py::handle is_masked = py::object(py::module_::import("numpy.ma").attr("is_masked")).release();
  py::array array;
  try {
    array = py::isinstance<py::array>(object) ? py::reinterpret_borrow<py::array>(object) : py::array(asarray(object));
  } catch (py::error_already_set& e) {
    throw InvalidInput(std::string(name) + " must be an array of integer view ids, got " + type_name(object) +
                       " (numpy: " + std::string(py::str(e.value())) + ")");
  }
  if (py::isinstance<py::array>(object) && py::hasattr(object, "mask") && is_masked(object).cast<bool>()) {
    throw InvalidInput(std::string(name) + " is a masked array with masked entries: fill or compress it first");
  }
  if (array.ndim() != 1) {
    throw InvalidInput(std::string(name) + " must have shape (M,), one id per row, got " + shape_of(array));
  }
  const char kind = array.dtype().kind();
  if (array.size() == 0 && kind == 'f') return IdArray(0);  // np.asarray([]) is float64
  if (kind != 'i' && kind != 'u') {
    throw InvalidInput(std::string(name) + " must be integer view ids (an integer dtype), got dtype " +
                       std::string(py::str(array.dtype())) +
                       (kind == 'f' ? " (ids are labels: floats are not rounded; pass .astype(np.int64) if meant)" : ""));
  }
  if (kind == 'u' && array.itemsize() == 8) {
    const auto u = py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>::ensure(array);
    for (py::ssize_t k = 0; k < u.size(); ++k) {
      if (u.data()[k] > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
        throw InvalidInput(std::string(name) + "[" + std::to_string(static_cast<long long>(k)) + "] = " +
                           std::to_string(u.data()[k]) + " does not fit a signed 64-bit view id");
      }
    }
  }
  return IdArray::ensure(array);
}

py::object known(double value) { return std::isnan(value) ? py::object(py::none()) : py::object(py::float_(value)); }

IdArray ids_out(const std::vector<ViewId>& ids) {
  IdArray out(static_cast<py::ssize_t>(ids.size()));
  std::copy(ids.begin(), ids.end(), out.mutable_data());
  return out;
}

// The result with its arrays built once (the same objects on every access).
struct PyGraphResult {
  graph::GraphResult r;
  py::object ids, quaternions, component, edge_residuals_rad, edge_outliers, edge_weights, covariance, components,
      unsolved_views;
};

PyGraphResult wrap(graph::GraphResult r, QuatOrder order) {
  PyGraphResult p;
  const auto n = static_cast<py::ssize_t>(r.rotations.size());
  const auto m = static_cast<py::ssize_t>(r.edge_residual_rad.size());
  IdArray ids(n);
  Array q = new_batch(n, false, {4});
  IdArray component(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    ids.mutable_data()[i] = r.rotations[k].id;
    put_quaternion(q, i, r.rotations[k].rotation, order);
    component.mutable_data()[i] = static_cast<std::int64_t>(r.component_of[k]);
  }
  Array residuals(std::vector<py::ssize_t>{m}, r.edge_residual_rad.data());
  Array weights(std::vector<py::ssize_t>{m}, r.edge_weight.data());
  py::array_t<bool> outliers(m);
  for (py::ssize_t k = 0; k < m; ++k) outliers.mutable_data()[k] = r.edge_outlier[static_cast<std::size_t>(k)] != 0;
  py::list components;
  for (const graph::GraphComponent& c : r.components) {
    py::dict d;
    d["anchor"] = c.anchor;
    d["views"] = c.views;
    d["edges"] = c.edges;
    d["cost"] = c.cost;
    d["iterations"] = c.iterations;
    d["converged"] = c.converged;
    d["certified"] = c.certified;
    d["lambda_min"] = known(c.lambda_min);
    d["certificate_tolerance"] = known(c.certificate_tolerance);
    d["suboptimality_bound"] = known(c.suboptimality_bound);
    d["staircase_rank"] = c.staircase_rank;
    components.append(d);
  }
  py::object covariance = py::none();
  if (!r.covariance.empty()) {
    Array c = new_batch(n, false, {3, 3});
    for (py::ssize_t i = 0; i < n; ++i) put_matrix(c, i, r.covariance[static_cast<std::size_t>(i)]);
    covariance = c;
  }
  p.ids = ids;
  p.quaternions = q;
  p.component = component;
  p.edge_residuals_rad = residuals;
  p.edge_outliers = outliers;
  p.edge_weights = weights;
  p.covariance = covariance;
  p.components = components;
  p.unsolved_views = ids_out(r.unsolved_views);
  p.r = std::move(r);
  return p;
}

// Edges as arrays -> a ViewGraph (source "average_graph": its errors say
// "average_graph: edge K: what", K the 0-based row).
ViewGraph graph_of(const py::handle& from_ids, const py::handle& to_ids, const py::handle& quaternions,
                   const py::object& information, const py::object& weights, const py::object& views, QuatOrder order,
                   double tolerance) {
  const IdArray from = id_array(from_ids, "from_ids");
  const IdArray to = id_array(to_ids, "to_ids");
  const py::ssize_t m = from.size();
  if (to.size() != m) {
    throw InvalidInput("from_ids and to_ids must have one entry per edge: " + std::to_string(static_cast<long long>(m)) +
                       " and " + std::to_string(static_cast<long long>(to.size())));
  }
  const Batch q = as_batch(quaternions, {4}, "quaternions");
  if (q.single || q.count != m) {
    throw InvalidInput("quaternions must have shape (M, 4) with M = " + std::to_string(static_cast<long long>(m)) +
                       " (one R_ij per edge), got " + shape_of(q.array));
  }
  // Each argument checked on its own first, so that a wrong one is named.
  std::optional<Batch> info;
  if (!information.is_none()) {
    info = as_batch(information, {3, 3}, "information");
    if (info->single || info->count != m) {
      throw InvalidInput("information must have shape (M, 3, 3) with M = " + std::to_string(static_cast<long long>(m)) +
                         ", got " + shape_of(info->array));
    }
  }
  const std::vector<double> w = weights_of(weights, m, "weights");
  if (info && !weights.is_none()) throw InvalidInput("give information (M, 3, 3) or weights (M,), not both");
  ViewGraph g;
  g.source = "average_graph";
  g.edges.resize(static_cast<std::size_t>(m));
  for (py::ssize_t k = 0; k < m; ++k) {
    RelativeRotation& e = g.edges[static_cast<std::size_t>(k)];
    e.from = from.data()[k];
    e.to = to.data()[k];
    // The means' input rule (rotkit average-graph --tolerance): normalized
    // within the tolerance, refused farther, never silently rescaled.
    e.rotation = unit_quaternion_at(q, k, order, tolerance, "quaternions");
    if (info) {
      e.information = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(info->item(k));
    } else if (!w.empty()) {
      e.information = w[static_cast<std::size_t>(k)] * Eigen::Matrix3d::Identity();
    }
  }
  if (!views.is_none()) {
    const IdArray v = id_array(views, "views");
    g.views.assign(v.data(), v.data() + v.size());
  }
  return g;
}

}  // namespace

void bind_graph(py::module_& m) {
  py::class_<PyGraphResult>(m, "GraphResult",
                            "Multiple rotation averaging result (rotkit::graph::GraphResult): one rotation per solved "
                            "view, per-edge residuals and outlier flags, the components, the certificate.")
      .def_property_readonly("method", [](const PyGraphResult& p) { return p.r.method; })
      .def_property_readonly("ids", [](const PyGraphResult& p) { return p.ids; },
                             "(N,) int64: the solved views, ascending.")
      .def_property_readonly("quaternions", [](const PyGraphResult& p) { return p.quaternions; },
                             "(N, 4): R_i (body -> world) of each view of `ids`, canonical, in the order asked for.")
      .def_property_readonly("component", [](const PyGraphResult& p) { return p.component; },
                             "(N,) int64: index into `components` of each view.")
      .def_property_readonly("edge_residuals_rad", [](const PyGraphResult& p) { return p.edge_residuals_rad; },
                             "(M,): |log(R_ij^T R_i^T R_j)| of each input edge, input order.")
      .def_property_readonly("edge_outliers", [](const PyGraphResult& p) { return p.edge_outliers; },
                             "(M,) bool: the edge is flagged as an outlier (robust methods: their rule; the others: "
                             "residual above 5 degrees).")
      .def_property_readonly("edge_weights", [](const PyGraphResult& p) { return p.edge_weights; },
                             "(M,): the robust methods' final weight of each edge (1 elsewhere).")
      .def_property_readonly("outlier_edges", [](const PyGraphResult& p) { return p.r.outlier_edges; })
      .def_property_readonly("cost", [](const PyGraphResult& p) { return p.r.cost; },
                             "The method's objective, summed over the components.")
      .def_property_readonly("chordal_cost", [](const PyGraphResult& p) { return p.r.chordal_cost; },
                             "sum kappa_ij ||R_j - R_i R_ij||_F^2 of the answer (kappa_ij = 6 / tr(information^-1)).")
      .def_property_readonly("certificate_computed", [](const PyGraphResult& p) { return p.r.certificate_computed; })
      .def_property_readonly("certified", [](const PyGraphResult& p) { return p.r.certified; },
                             "Every component certified globally optimal (method certified).")
      .def_property_readonly("lambda_min", [](const PyGraphResult& p) { return known(p.r.lambda_min); },
                             "Smallest eigenvalue of the certificate matrix; None where not computed.")
      .def_property_readonly("certificate_tolerance", [](const PyGraphResult& p) { return known(p.r.certificate_tolerance); },
                             "eta: certified iff lambda_min >= -eta, eta = 1e-6 (1 + ||S||_2); None where not computed.")
      .def_property_readonly("suboptimality_bound", [](const PyGraphResult& p) { return known(p.r.suboptimality_bound); },
                             "Bound on cost - optimal cost; None where not computed.")
      .def_property_readonly("iterations", [](const PyGraphResult& p) { return p.r.iterations; })
      .def_property_readonly("converged", [](const PyGraphResult& p) { return p.r.converged; })
      .def_property_readonly("components", [](const PyGraphResult& p) { return p.components; },
                             "One dict per connected component: anchor, views, edges, cost, iterations, converged, "
                             "certified, lambda_min, certificate_tolerance, suboptimality_bound, staircase_rank.")
      .def_property_readonly("covariance", [](const PyGraphResult& p) { return p.covariance; },
                             "(N, 3, 3) rad^2 in each view's right tangent (R = R_hat exp(e)), the anchor fixed (zero), "
                             "when covariance=True; else None.")
      .def_property_readonly("unsolved_views", [](const PyGraphResult& p) { return p.unsolved_views; },
                             "(K,) int64: declared views in no edge (no rotation can be inferred).")
      .def_property_readonly("warnings", [](const PyGraphResult& p) { return p.r.warnings; })
      .def_property_readonly("seconds", [](const PyGraphResult& p) { return p.r.seconds; })
      .def("__repr__", [](const PyGraphResult& p) {
        return "GraphResult(method='" + p.r.method + "', views=" + std::to_string(p.r.rotations.size()) +
               ", edges=" + std::to_string(p.r.edge_residual_rad.size()) +
               ", components=" + std::to_string(p.r.components.size()) + ", cost=" + format_number(p.r.cost) +
               ", certified=" + (p.r.certified ? "True" : "False") + ")";
      });

  static const std::string average_doc =
      "Multiple rotation averaging: the absolute rotation R_i (body -> world) of every view from relative rotations "
      "R_ij = R_i^T R_j, one per edge (from_ids[k] = i, to_ids[k] = j). from_ids, to_ids: (M,) integer ids (any "
      "int64: negative and non-contiguous ids are kept); quaternions: (M, 4) in `order`, normalized; information: "
      "(M, 3, 3) symmetric positive definite, in the right tangent of R_ij (rad^-2), or weights: (M,) > 0 for "
      "weight * I (default I). views: (N,) declared ids (edges must then name only these; views in no edge are "
      "unsolved_views). method: a name of graph_methods() (" +
      registry_names(graph::graph_methods()) +
      "). loss: 'NAME[:SCALE]' for the robust methods, SCALE in radians of residual angle (NAME alone: 5 degrees). "
      "anchor: the view fixed to the identity in its component (default: each component's lowest id). "
      "tolerance: a quaternion off unit norm by at most this is normalized, farther it raises InvalidInput (default "
      "1e-6, as the means and rotkit average-graph --tolerance). "
      "Bad input raises InvalidInput naming the edge ('average_graph: edge K: ...').";
  m.def("average_graph", [](const py::handle& from_ids, const py::handle& to_ids, const py::handle& quaternions,
                            const py::object& information, const py::object& weights, const py::object& method,
                            const py::object& order, const py::object& loss, const py::object& anchor,
                            const py::object& covariance, const py::object& views, const py::object& tolerance) {
    const graph::GraphMethod& entry = graph::lookup_graph_method(text(method, "method"));
    const QuatOrder o = parse_order(order);
    graph::GraphOptions options;
    if (!loss.is_none()) options.loss = parse_robust_loss(text(loss, "loss"), kDefaultLossScaleRad);
    if (!anchor.is_none()) {
      options.anchor = integer_in(anchor, "anchor", std::numeric_limits<long long>::min(),
                                  std::numeric_limits<long long>::max());
    }
    options.covariance = flag(covariance, "covariance");
    const ViewGraph g =
        graph_of(from_ids, to_ids, quaternions, information, weights, views, o, norm_tolerance(tolerance, "tolerance"));
    graph::GraphResult r = without_gil([&] { return entry.run(g, options); });
    return wrap(std::move(r), o);
  }, py::arg("from_ids"), py::arg("to_ids"), py::arg("quaternions"), py::arg("information") = py::none(),
     py::arg("weights") = py::none(), py::arg("method") = "certified", py::arg("order") = "wxyz",
     py::arg("loss") = py::none(), py::arg("anchor") = py::none(), py::arg("covariance") = false,
     py::arg("views") = py::none(), py::arg("tolerance") = kUnitNormTolerance, average_doc.c_str());

  static const std::string read_doc =
      "Reads a view graph file (format " +
      data::file_format_list(data::FormatUse::read_rotations, [](const data::FormatTraits& t) { return t.relative_rotations; },
                             " or ") +
      "; None: g2o) into a dict of arrays for average_graph: from_ids, to_ids (M,) int64, quaternions (M, 4) R_ij in "
      "`order`, information (M, 3, 3) (rad^-2, right tangent of R_ij), lines (M,) int64 (1-based), views (N,) int64 "
      "(declared vertices; none for edge-only formats), source. A bad row raises rotkit.ParseError 'FILE:LINE: what'.";
  m.def("read_view_graph", [](const py::object& path, const py::object& format, const py::object& order) {
    const std::string file = path_text(path, "path");
    const std::string format_name = format.is_none() ? std::string("g2o") : text(format, "format");
    const data::FileFormat& f = data::file_format(format_name, data::FormatUse::read_rotations);
    if (!f.traits.relative_rotations) {
      throw InvalidInput("format " + quote_for_message(format_name) + " holds no relative rotations (expected " +
                         data::file_format_list(data::FormatUse::read_rotations,
                                                [](const data::FormatTraits& t) { return t.relative_rotations; },
                                                " or ") +
                         ")");
    }
    const QuatOrder o = parse_order(order);
    const ViewGraph g = without_gil([&] { return data::read_view_graph(file, f.name); });
    const auto m_edges = static_cast<py::ssize_t>(g.edges.size());
    IdArray from(m_edges), to(m_edges), lines(m_edges);
    Array q = new_batch(m_edges, false, {4});
    Array info = new_batch(m_edges, false, {3, 3});
    for (py::ssize_t k = 0; k < m_edges; ++k) {
      const RelativeRotation& e = g.edges[static_cast<std::size_t>(k)];
      from.mutable_data()[k] = e.from;
      to.mutable_data()[k] = e.to;
      lines.mutable_data()[k] = static_cast<std::int64_t>(e.line);
      put_quaternion(q, k, e.rotation, o);
      put_matrix(info, k, e.information);
    }
    py::dict out;
    out["from_ids"] = from;
    out["to_ids"] = to;
    out["quaternions"] = q;
    out["information"] = info;
    out["lines"] = lines;
    out["views"] = ids_out(g.views);
    out["source"] = g.source;
    return out;
  }, py::arg("path"), py::arg("format") = py::none(), py::arg("order") = "wxyz", read_doc.c_str());

  m.def("graph_methods", [] {
    py::list out;
    for (const graph::GraphMethod& method : graph::graph_methods()) {
      py::dict d;
      d["name"] = method.name;
      d["summary"] = method.summary;
      d["robust"] = method.robust;
      d["certifies"] = method.certifies;
      d["iterative"] = method.iterative;
      d["uses_ceres"] = method.uses_ceres;
      out.append(d);
    }
    return out;
  }, "Every method of average_graph() (as rotkit average-graph --method): a list of dicts with name, summary and "
     "the traits robust (reads loss), certifies, iterative, uses_ceres.");
}

}  // namespace python
}  // namespace rotkit
