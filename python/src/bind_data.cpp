// rotkit.data in Python: every rotation file format rotkit reads, into numpy
// arrays (the same readers as the command line's --format).
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/core/error.h"
#include "rotkit/data/rotation_reader.h"

namespace rotkit {
namespace python {

void bind_data(py::module_& m) {
  m.def("read_rotations", [](const py::object& path, const py::object& format, const py::object& representation,
                             const py::object& order, const py::object& degrees, const py::object& weights,
                             const py::object& times, const py::object& graph, const py::object& lenient) {
    data::RotationReaderOptions o;
    o.representation = Representation::parse(text(representation, "representation"));
    o.values.order = parse_order(order);
    o.values.unit = flag(degrees, "degrees") ? AngleUnit::degrees : AngleUnit::radians;
    o.weights = flag(weights, "weights");
    o.times = flag(times, "times");
    o.graph = data::parse_graph_elements(text(graph, "graph"));
    o.lenient = flag(lenient, "lenient");
    const data::RotationFormat file_format = data::parse_rotation_format(text(format, "format"));
    const auto reader = data::open_rotation_reader(path_text(path, "path"), file_format, o);
    std::vector<data::RotationSample> rows;
    data::RotationSample s;
    {
      py::gil_scoped_release unlocked;  // file reading does not touch Python objects
      while (reader->next(s)) rows.push_back(s);
    }
    const auto n = static_cast<py::ssize_t>(rows.size());
    Array q = new_batch(n, false, {4}), t(std::vector<py::ssize_t>{n}), w(std::vector<py::ssize_t>{n});
    Array translation = new_batch(n, false, {3});
    py::array_t<long long> line(n), id(n), from_id(n), to_id(n);
    bool any_translation = false;
    for (py::ssize_t i = 0; i < n; ++i) {
      const auto& r = rows[static_cast<std::size_t>(i)];
      put_quaternion(q, i, r.rotation, o.values.order);
      t.mutable_data()[i] = r.time;
      w.mutable_data()[i] = r.weight;
      put_vector(translation, i,
                 r.has_translation ? r.translation : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
      any_translation = any_translation || r.has_translation;
      line.mutable_data()[i] = static_cast<long long>(r.line);
      id.mutable_data()[i] = r.id;
      from_id.mutable_data()[i] = r.from_id;
      to_id.mutable_data()[i] = r.to_id;
    }
    py::dict out;
    out["quaternions"] = q;
    out["times"] = t;
    out["weights"] = w;
    out["translations"] = any_translation ? py::object(translation) : py::object(py::none());
    out["lines"] = line;
    out["ids"] = id;
    out["from_ids"] = from_id;
    out["to_ids"] = to_id;
    out["skipped"] = reader->skipped_rows();
    out["skipped_messages"] = reader->skipped_messages();
    return out;
  }, py::arg("path"), py::arg("format") = "csv", py::arg("representation") = "quat", py::arg("order") = "wxyz",
     py::arg("degrees") = false, py::arg("weights") = false, py::arg("times") = false, py::arg("graph") = "auto",
     py::arg("lenient") = false,
     "Reads a rotation file (format csv|tum|euroc|kitti|colmap|g2o|toro|egs|broad; '-' is stdin) into a dict of "
     "arrays: quaternions (N, 4) in `order`, times and weights (N,), translations (N, 3) or None, lines, ids, "
     "from_ids, to_ids (edges), skipped and skipped_messages (lenient). A bad row raises rotkit.ParseError "
     "'FILE:LINE: what' unless lenient.");
}

}  // namespace python
}  // namespace rotkit
