// rotkit.data in Python: every rotation file format rotkit reads, into numpy
// arrays (the same readers as the command line's --format), and the format
// registry they come from (formats.h).
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/core/error.h"
#include "rotkit/data/formats.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/data/rotation_reader.h"
#include "rotkit/data/text_source.h"

namespace rotkit {
namespace python {

void bind_data(py::module_& m) {
  static const std::string read_doc =
      "Reads a rotation file (format " + data::file_format_names(data::FormatUse::read_rotations) +
      "; '-' is stdin) into a dict of arrays: quaternions (N, 4) in `order`, times and weights (N,), translations "
      "(N, 3) or None, lines, ids, from_ids, to_ids (edges), skipped and skipped_messages (lenient). A bad row "
      "raises rotkit.ParseError 'FILE:LINE: what' unless lenient.";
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
    const data::FileFormat& file_format = data::file_format(text(format, "format"), data::FormatUse::read_rotations);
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
     read_doc.c_str());

  static const std::string cloud_doc =
      "Reads a point cloud (format " + data::file_format_names(data::FormatUse::read_point_clouds) +
      "; None: from the extension) into (points (N, 3), normals (N, 3) or None). PCD ascii / binary / "
      "binary_compressed, PLY ascii / binary either endian, XYZ / CSV text; PCD NaN points are skipped. Normals are "
      "unit; when a point has a NaN or zero normal the cloud's normals are dropped (None) with a RuntimeWarning. "
      "A bad file raises rotkit.ParseError 'FILE:LINE: what'.";
  m.def("read_point_cloud", [](const py::object& path, const py::object& format) {
    const std::string file = path_text(path, "path");
    const data::FileFormat& f = format.is_none() ? data::point_cloud_format_of(file)
                                                 : data::parse_point_cloud_format(text(format, "format"));
    PointCloud cloud;
    data::PointCloudReadReport report;
    {
      py::gil_scoped_release unlocked;  // file reading does not touch Python objects
      cloud = data::read_point_cloud_with_normals(file, f, &report);
    }
    const auto n = static_cast<py::ssize_t>(cloud.size());
    Array points = new_batch(n, false, {3});
    for (py::ssize_t i = 0; i < n; ++i) put_vector(points, i, cloud.points.col(i));
    py::object normals = py::none();
    if (cloud.has_normals()) {
      Array nrm = new_batch(n, false, {3});
      for (py::ssize_t i = 0; i < n; ++i) put_vector(nrm, i, cloud.normals.col(i));
      normals = nrm;
    }
    if (!report.note.empty()) {
      py::module_::import("warnings").attr("warn")(report.note, py::handle(PyExc_RuntimeWarning));
    }
    return py::make_tuple(points, normals);
  }, py::arg("path"), py::arg("format") = py::none(), cloud_doc.c_str());

  // The registry itself, so that Python code can list and check formats
  // without a list of its own.
  m.def("file_formats", [] {
    py::list out;
    for (const data::FileFormat& f : data::file_formats()) {
      py::dict d;
      d["name"] = f.name;
      d["extensions"] = data::split_whitespace(f.extensions);
      d["summary"] = f.summary;
      d["rotation_layout"] = data::to_string(f.traits.rotation);
      py::list holds;
      const data::FormatTraits& t = f.traits;
      for (const auto& [has, what] : {std::pair<bool, const char*>{t.orientations, "orientations"},
                                      {t.positions, "positions"},
                                      {t.times, "times"},
                                      {t.relative_rotations, "relative_rotations"},
                                      {t.information, "information"},
                                      {t.ids, "ids"},
                                      {t.point_clouds, "points"},
                                      {t.imu, "imu"}}) {
        if (has) holds.append(what);
      }
      d["holds"] = holds;
      d["caller_columns"] = t.caller_columns;
      d["reads_rotations"] = data::serves(f, data::FormatUse::read_rotations);
      d["writes_rotations"] = data::serves(f, data::FormatUse::write_rotations);
      d["reads_points"] = data::serves(f, data::FormatUse::read_point_clouds);
      d["writes_points"] = data::serves(f, data::FormatUse::write_point_clouds);
      out.append(d);
    }
    return out;
  }, "The file formats of rotkit.data (the registry): a list of dicts with name, extensions, summary, "
     "rotation_layout, holds, caller_columns and reads_/writes_ rotations and points; read_rotations takes "
     "the names whose reads_rotations is true.");
}

}  // namespace python
}  // namespace rotkit
