// rotkit.estimate's trajectory evaluation in Python, on arrays: the compiled
// half of rotkit.evaluate() (python/rotkit/evaluate.py reads files and wraps
// the result). Quaternions (N, 4) in `order`, positions (N, 3) or None,
// times (N,) or None; angles in radians, distances in metres.
#include <cstddef>
#include <vector>

#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rotkit/core/error.h"
#include "rotkit/estimate/trajectory_evaluation.h"

namespace rotkit {
namespace python {

namespace {

namespace est = rotkit::estimate;

est::Trajectory trajectory_of(const py::object& times, const py::object& positions, const py::object& quaternions,
                              QuatOrder order, const std::string& name) {
  est::Trajectory t;
  const std::string q_name = name + "_quaternions", p_name = name + "_positions", t_name = name + "_times";
  const Batch q = as_batch(quaternions, {4}, q_name.c_str());
  if (q.single) throw InvalidInput(q_name + " must be (N, 4), one quaternion per pose");
  t.rotations.resize(static_cast<std::size_t>(q.count));
  for (py::ssize_t i = 0; i < q.count; ++i) {
    t.rotations[static_cast<std::size_t>(i)] = quaternion_at(q, i, order, q_name.c_str());
  }
  if (!positions.is_none()) {
    const Batch p = as_batch(positions, {3}, p_name.c_str());
    if (p.single || p.count != q.count) {
      throw InvalidInput(p_name + " must be (N, 3) with N = " + std::to_string(q.count) + " (one per quaternion)");
    }
    t.positions.resize(static_cast<std::size_t>(p.count));
    for (py::ssize_t i = 0; i < p.count; ++i) t.positions[static_cast<std::size_t>(i)] = vector_at(p, i, p_name.c_str());
  }
  if (!times.is_none()) {
    const Array a = numeric_array(times, t_name);
    if (a.ndim() != 1 || a.shape(0) != q.count) {
      throw InvalidInput(t_name + " must be (N,) with N = " + std::to_string(q.count) + " (one per quaternion)");
    }
    t.times_s.assign(a.data(), a.data() + a.shape(0));
  }
  return t;
}

py::dict statistics_dict(const est::ErrorStatistics& s) {
  py::dict d;
  d["count"] = s.count;
  d["rmse"] = s.rmse;
  d["mean"] = s.mean;
  d["median"] = s.median;
  d["std"] = s.std;
  d["min"] = s.min;
  d["max"] = s.max;
  d["sse"] = s.sse;
  d["p95"] = s.p95;
  return d;
}

template <class T>
py::array_t<T> array_of(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::array_t<long long> index_array(const std::vector<std::size_t>& v) {
  py::array_t<long long> a(static_cast<py::ssize_t>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) a.mutable_data()[i] = static_cast<long long>(v[i]);
  return a;
}

Array matrix_array(const Eigen::Matrix3d& m) {
  Array a(std::vector<py::ssize_t>{3, 3});
  for (int r = 0; r < 3; ++r) for (int c = 0; c < 3; ++c) a.mutable_data()[3 * r + c] = m(r, c);
  return a;
}

Array positions_array(const std::vector<Eigen::Vector3d>& p) {
  Array a = new_batch(static_cast<py::ssize_t>(p.size()), false, {3});
  for (std::size_t i = 0; i < p.size(); ++i) put_vector(a, static_cast<py::ssize_t>(i), p[i]);
  return a;
}

}  // namespace

void bind_evaluate(py::module_& m) {
  m.def(
      "_evaluate_trajectory",
      [](const py::object& reference_times, const py::object& reference_positions,
         const py::object& reference_quaternions, const py::object& estimate_times,
         const py::object& estimate_positions, const py::object& estimate_quaternions, const py::object& order_in,
         const py::object& max_diff, const py::object& offset, const py::object& align,
         const py::object& align_first, const py::object& remove_offset, const py::object& metric,
         const py::object& delta, const py::object& delta_unit, const py::object& all_pairs) {
        const QuatOrder order = parse_order(order_in);
        const est::Trajectory ref =
            trajectory_of(reference_times, reference_positions, reference_quaternions, order, "reference");
        const est::Trajectory estimate =
            trajectory_of(estimate_times, estimate_positions, estimate_quaternions, order, "estimate");
        est::EvaluationOptions o;
        o.association.max_difference_s = real_number(max_diff, "max_diff");
        o.association.offset_s = real_number(offset, "offset");
        o.alignment.kind = est::parse_alignment_kind(text(align, "align"));
        o.alignment.first_poses = static_cast<std::size_t>(integer_in(align_first, "align_first", 0, 1LL << 40));
        o.remove_rotation_offset = flag(remove_offset, "remove_offset");
        o.metric = est::parse_metric(text(metric, "metric"));
        o.rpe.delta = real_number(delta, "delta");
        o.rpe.unit = est::parse_delta_unit(text(delta_unit, "delta_unit"));
        o.rpe.all_pairs = flag(all_pairs, "all_pairs");
        const est::EvaluationResult r = without_gil([&] { return est::evaluate_trajectory(ref, estimate, o); });

        py::dict out;
        out["metric"] = est::to_string(r.metric);
        out["matched"] = r.association.size();
        out["unmatched_reference"] = r.association.unmatched_reference;
        out["unmatched_estimate"] = r.association.unmatched_estimate;
        out["associated_by_index"] = r.association.by_index;
        out["max_time_difference"] = r.association.max_time_difference_s;
        out["reference_index"] = index_array(r.association.reference_index);
        out["estimate_index"] = index_array(r.association.estimate_index);
        py::dict a;
        a["kind"] = est::to_string(r.alignment.kind);
        a["rotation"] = matrix_array(r.alignment.rotation);
        a["translation"] = positions_array({r.alignment.translation}).attr("reshape")(3);
        a["scale"] = r.alignment.scale;
        a["poses_used"] = r.alignment.poses_used;
        a["rmse"] = r.alignment.rmse_m;
        a["conditioning"] = r.alignment.conditioning;
        a["coplanar"] = r.alignment.coplanar;
        out["alignment"] = a;
        if (r.offset.removed) {
          py::dict b;
          b["rotation"] = matrix_array(r.offset.rotation);
          b["angle"] = r.offset.angle_rad;
          b["conditioning"] = r.offset.conditioning;
          out["rotation_offset"] = b;
        } else {
          out["rotation_offset"] = py::none();
        }
        out["has_positions"] = r.has_positions;
        py::dict stats;
        stats["translation"] = r.has_positions ? py::object(statistics_dict(r.translation)) : py::object(py::none());
        stats["rotation"] = statistics_dict(r.rotation);
        stats["full"] = statistics_dict(r.full);
        out["statistics"] = stats;
        py::dict e;
        e["time"] = array_of(r.errors.times_s);
        e["reference_index"] = index_array(r.errors.reference_first);
        e["estimate_index"] = index_array(r.errors.estimate_first);
        e["reference_index_2"] = index_array(r.errors.reference_second);
        e["estimate_index_2"] = index_array(r.errors.estimate_second);
        e["translation"] = r.has_positions ? py::object(array_of(r.errors.translation_m)) : py::object(py::none());
        e["rotation"] = array_of(r.errors.rotation_rad);
        e["full"] = array_of(r.errors.full);
        e["length"] = r.errors.length_m.empty() ? py::object(py::none()) : py::object(array_of(r.errors.length_m));
        out["errors"] = e;
        if (r.metric == est::Metric::kitti) {
          py::dict k;
          k["segments"] = r.kitti.segments;
          k["translation_drift"] = r.kitti.translation_drift;
          k["rotation_drift"] = r.kitti.rotation_drift_rad_per_m;
          py::list lengths;
          for (const auto& l : r.kitti.lengths) {
            py::dict ld;
            ld["length"] = l.length_m;
            ld["segments"] = l.segments;
            ld["translation_drift"] = l.translation_drift;
            ld["rotation_drift"] = l.rotation_drift_rad_per_m;
            lengths.append(ld);
          }
          k["lengths"] = lengths;
          out["kitti"] = k;
        } else {
          out["kitti"] = py::none();
        }
        out["matched_times"] = array_of(r.matched_reference.times_s);
        out["reference_positions"] =
            r.has_positions ? py::object(positions_array(r.matched_reference.positions)) : py::object(py::none());
        out["estimate_positions"] =
            r.has_positions ? py::object(positions_array(r.matched_estimate.positions)) : py::object(py::none());
        out["warnings"] = r.warnings;
        return out;
      },
      py::arg("reference_times"), py::arg("reference_positions"), py::arg("reference_quaternions"),
      py::arg("estimate_times"), py::arg("estimate_positions"), py::arg("estimate_quaternions"),
      py::arg("order") = "wxyz", py::arg("max_diff") = 0.01, py::arg("offset") = 0.0, py::arg("align") = "none",
      py::arg("align_first") = 0, py::arg("remove_offset") = false, py::arg("metric") = "ape", py::arg("delta") = 1.0,
      py::arg("delta_unit") = "frames", py::arg("all_pairs") = true,
      "The compiled evaluation behind rotkit.evaluate(): arrays in, a dict of arrays out (radians, metres).");
}

}  // namespace python
}  // namespace rotkit
