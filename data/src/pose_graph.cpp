#include "rotkit/data/pose_graph.h"

#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/Cholesky>

#include "rotkit/core/error.h"
#include "rotkit/data/rotation_writer.h"
#include "rotkit/data/text_source.h"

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

namespace {

const FileFormat& graph_format(const FileFormat& format) {
  if (!format.traits.relative_rotations || format.rotation_reader == nullptr) {
    throw InvalidInput(std::string("a view graph is read from ") +
                       file_format_list(FormatUse::read_rotations,
                                        [](const FormatTraits& t) { return t.relative_rotations; }, " or ") +
                       ", not " + format.name);
  }
  return format;
}

// The edge of a graph record: the rotation renormalized once more (the
// readers' normalize in double leaves |q| within a few ulps of 1; this makes
// it the correctly rounded unit quaternion of what was read, so that a file
// quaternion scaled by 1 + 1e-4 gives the same edge as the exact one), and
// the rotation block of the information. The block, not the rotation's
// marginal covariance: SE-Sync reads the rotation information Omega_rr of a
// g2o edge (Rosen et al., IJRR 2019, its g2o reader), and kappa = 3 / (2
// tr(Omega_rr^-1)) is defined on it (docs: CONVENTIONS, core chordal_weight).
RelativeRotation edge_of(const RotationSample& s) {
  RelativeRotation e;
  e.from = s.from_id;
  e.to = s.to_id;
  e.rotation = s.rotation.normalized();
  e.information = s.has_information ? Eigen::Matrix3d(s.information.bottomRightCorner<3, 3>())
                                    : Eigen::Matrix3d(s.weight * Eigen::Matrix3d::Identity());
  e.line = s.line;
  return e;
}

std::string edge_name(const RelativeRotation& e) {
  return "edge " + std::to_string(e.from) + " -> " + std::to_string(e.to);
}

}  // namespace

PoseGraph read_pose_graph(const std::string& path, const FileFormat& format, const GraphReadOptions& options) {
  RotationReaderOptions reader_options;
  reader_options.lenient = options.lenient;
  reader_options.values.tolerance = options.tolerance;
  reader_options.graph = format.traits.orientations ? GraphElements::both : GraphElements::edges;
  auto reader = open_rotation_reader(path, graph_format(format), reader_options);

  PoseGraph out;
  out.graph.source = reader->source();
  BadRowPolicy bad(options.lenient, reader->source());
  std::unordered_set<ViewId> declared;
  RotationSample s;
  while (reader->next(s)) {
    if (s.is_edge()) {
      RelativeRotation e = edge_of(s);
      if (e.from == e.to) {
        bad.reject(s.line, edge_name(e) + " is a self-loop (a relative rotation needs two views)");
        continue;
      }
      out.graph.edges.push_back(e);
    } else {
      if (!declared.insert(s.id).second) {
        bad.reject(s.line, "vertex " + std::to_string(s.id) + " is declared twice");
        continue;
      }
      s.rotation = s.rotation.normalized();
      out.graph.views.push_back(s.id);
      out.vertices.push_back(s);
    }
  }
  // Vertices may follow the edges that name them: the ends are checked once
  // every declaration is in, in one pass over the edges.
  if (!declared.empty()) {
    std::size_t kept = 0;
    for (std::size_t k = 0; k < out.graph.edges.size(); ++k) {
      const RelativeRotation& e = out.graph.edges[k];
      const bool from_known = declared.count(e.from) > 0, to_known = declared.count(e.to) > 0;
      if (!from_known || !to_known) {
        const ViewId missing = from_known ? e.to : e.from;
        bad.reject(e.line, edge_name(e) + " names vertex " + std::to_string(missing) +
                               ", which the file does not declare (it declares " + std::to_string(declared.size()) +
                               " vertices)");
        continue;
      }
      out.graph.edges[kept++] = e;
    }
    out.graph.edges.resize(kept);
  }
  out.lines = reader->line();
  out.skipped_rows = reader->skipped_rows() + bad.skipped();
  out.skipped_messages = reader->skipped_messages();
  for (const std::string& m : bad.messages()) {
    if (out.skipped_messages.size() < BadRowPolicy::kKeptMessages) out.skipped_messages.push_back(m);
  }
  return out;
}

PoseGraph read_pose_graph(const std::string& path, std::string_view format, const GraphReadOptions& options) {
  return read_pose_graph(path, file_format(format, FormatUse::read_rotations), options);
}

PoseGraph read_pose_graph(const std::string& path, std::string_view format, bool lenient) {
  GraphReadOptions options;
  options.lenient = lenient;
  return read_pose_graph(path, format, options);
}

ViewGraph read_view_graph(const std::string& path, const FileFormat& format, const GraphReadOptions& options) {
  PoseGraph read = read_pose_graph(path, format, options);
  if (read.graph.edges.empty()) {
    if (read.lines == 0) throw InvalidInput(read.graph.source + ": the file is empty: no edges (a view graph needs relative rotations)");
    std::string what = "no edges in " + std::to_string(read.lines) + " lines (a view graph needs relative rotations";
    if (!read.vertices.empty()) what += "; the file has " + std::to_string(read.vertices.size()) + " vertices only";
    if (read.skipped_rows > 0) what += "; " + std::to_string(read.skipped_rows) + " bad records were skipped";
    throw ParseError(read.graph.source, read.lines, what + ")");
  }
  // What the readers cannot see record by record (and a guard on all the
  // rest): core's check, whose messages say SOURCE:LINE from `line`.
  check_view_graph(read.graph);
  return std::move(read.graph);
}

ViewGraph read_view_graph(const std::string& path, std::string_view format, const GraphReadOptions& options) {
  return read_view_graph(path, file_format(format, FormatUse::read_rotations), options);
}

ViewGraph read_view_graph(const std::string& path, std::string_view format, bool lenient) {
  GraphReadOptions options;
  options.lenient = lenient;
  return read_view_graph(path, format, options);
}

void write_view_graph(std::ostream& out, const ViewGraph& graph, const FileFormat& format,
                      const std::vector<ViewRotation>& vertex_estimates) {
  if (!format.traits.relative_rotations || format.rotation_writer == nullptr) {
    throw InvalidInput(std::string("a view graph is written as ") +
                       file_format_list(FormatUse::write_rotations,
                                        [](const FormatTraits& t) { return t.relative_rotations; }, " or ") +
                       ", not " + format.name);
  }
  auto writer = make_rotation_writer(out, format);
  if (format.traits.orientations) {
    std::unordered_map<ViewId, Eigen::Quaterniond> estimate;
    for (const ViewRotation& v : vertex_estimates) estimate[v.id] = v.rotation;
    RotationSample s;
    for (ViewId id : graph.views) {
      s.id = id;
      s.has_id = true;
      const auto it = estimate.find(id);
      s.rotation = it == estimate.end() ? Eigen::Quaterniond::Identity() : it->second.normalized();
      s.has_translation = true;
      s.translation.setZero();
      writer->write(s);
    }
  }
  RotationSample s;
  s.edge = true;
  s.has_translation = true;
  s.has_information = true;
  for (const RelativeRotation& e : graph.edges) {
    if (!e.rotation.coeffs().allFinite() || !e.information.allFinite()) {
      throw InvalidInput(graph.source + ": " + edge_name(e) + ": its rotation or information is not finite");
    }
    s.from_id = e.from;
    s.to_id = e.to;
    s.rotation = e.rotation.normalized();
    s.translation.setZero();
    // Block diagonal: the rotation block is both the conditional and the
    // marginal information, so read_view_graph gets e.information back.
    s.information.setIdentity();
    s.information.bottomRightCorner<3, 3>() = e.information;
    writer->write(s);
  }
  out.flush();
}

void write_view_graph(std::ostream& out, const ViewGraph& graph, std::string_view format,
                      const std::vector<ViewRotation>& vertex_estimates) {
  write_view_graph(out, graph, file_format(format, FormatUse::write_rotations), vertex_estimates);
}

}  // namespace data
}  // namespace rotkit
