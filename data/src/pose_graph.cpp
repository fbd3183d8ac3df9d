#include "rotkit/data/pose_graph.h"

#include <Eigen/Cholesky>

#include "rotkit/core/error.h"

namespace rotkit {
namespace data {

bool rotation_weight_from_information(const Eigen::Matrix<double, 6, 6>& information, double* weight) {
  if (!information.allFinite()) return false;
  Eigen::LLT<Eigen::Matrix<double, 6, 6>> full(information);
  Eigen::Matrix3d sigma_rot;
  if (full.info() == Eigen::Success) {
    const Eigen::Matrix<double, 6, 6> sigma = full.solve(Eigen::Matrix<double, 6, 6>::Identity());
    sigma_rot = sigma.bottomRightCorner<3, 3>();
  } else {
    const Eigen::Matrix3d rot = information.bottomRightCorner<3, 3>();
    Eigen::LLT<Eigen::Matrix3d> block(rot);
    if (block.info() != Eigen::Success) return false;
    sigma_rot = block.solve(Eigen::Matrix3d::Identity());
  }
  const double trace = sigma_rot.trace();
  if (!(trace > 0) || !std::isfinite(trace)) return false;
  *weight = 3.0 / trace;
  return true;
}

PoseGraph read_pose_graph(const std::string& path, const FileFormat& format, bool lenient) {
  if (!format.traits.relative_rotations || format.rotation_reader == nullptr) {
    std::string graphs;
    for (const FileFormat& f : file_formats(FormatUse::read_rotations)) {
      if (!f.traits.relative_rotations) continue;
      graphs += graphs.empty() ? "" : ", ";
      graphs += f.name;
    }
    throw InvalidInput("read_pose_graph reads " + graphs + ", not " + format.name);
  }
  if (path == "-") throw InvalidInput("read_pose_graph needs a file (it reads it twice), not standard input");
  RotationReaderOptions options;
  options.lenient = lenient;
  PoseGraph graph;
  if (format.traits.orientations) {
    options.graph = GraphElements::vertices;
    graph.vertices = read_rotations(path, format, options);
  }
  options.graph = GraphElements::edges;
  graph.edges = read_rotations(path, format, options);
  return graph;
}

PoseGraph read_pose_graph(const std::string& path, std::string_view format, bool lenient) {
  return read_pose_graph(path, file_format(format), lenient);
}

ViewGraph view_graph_of(const PoseGraph& graph, const std::string& source) {
  ViewGraph out;
  out.source = source;
  out.views.reserve(graph.vertices.size());
  for (const RotationSample& v : graph.vertices) out.views.push_back(v.id);
  out.edges.reserve(graph.edges.size());
  for (const RotationSample& e : graph.edges) {
    RelativeRotation r;
    r.from = e.from_id;
    r.to = e.to_id;
    r.rotation = e.rotation;
    r.information = e.has_information ? Eigen::Matrix3d(e.information.bottomRightCorner<3, 3>())
                                      : Eigen::Matrix3d(e.weight * Eigen::Matrix3d::Identity());
    r.line = e.line;
    out.edges.push_back(r);
  }
  return out;
}

ViewGraph read_view_graph(const std::string& path, std::string_view format, bool lenient) {
  return view_graph_of(read_pose_graph(path, format, lenient), path);
}

}  // namespace data
}  // namespace rotkit
