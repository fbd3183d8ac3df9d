// Pose graphs (g2o 3D and planar, TORO 3D and planar, 1DSfM EGs) as a
// whole, for multiple rotation averaging: the core ViewGraph (view ids and
// relative rotations R_ij = R_i^T R_j with their 3x3 rotation information,
// rotkit/core/view_graph.h) read in one pass, so that standard input ("-")
// and .gz files work; and the writer of a ViewGraph to a graph format. The
// streaming readers behind it are the graph formats of rotation_reader.h.
#pragma once

#include <cstddef>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "rotkit/core/view_graph.h"
#include "rotkit/data/rotation_reader.h"

namespace rotkit {
namespace data {

/// The weight of an edge rotation from its 6x6 information (translation,
/// rotation; rotkit's right-tangent convention): 3 / trace(Sigma_rot), the
/// inverse mean per-axis variance in rad^-2, with Sigma the inverse of the
/// whole information (the rotation's marginal covariance), or of its rotation
/// block alone when the whole is singular (rotation-only graphs). False when
/// neither is positive definite.
bool rotation_weight_from_information(const Eigen::Matrix<double, 6, 6>& information, double* weight);

struct GraphReadOptions {
  /// Skip and count bad records (PoseGraph::skipped_rows) instead of stopping
  /// at the first with FILE:LINE: what. Graph-level problems are records too:
  /// a self-loop, an edge naming an undeclared view, a view declared twice
  /// (the later declaration) are skipped when lenient. An empty graph (no
  /// edges, for read_view_graph) always stops.
  bool lenient = false;
  /// How far a file's quaternion may be from unit norm (or its matrix from
  /// orthonormality) before it is an error: max(tolerance, 1e-3), the file
  /// formats' floor (rotation_reader.h). Accepted ones are renormalized, so
  /// every rotation of the result is unit to rounding (|norm - 1| < 1e-15):
  /// real g2o files carry norms off by 1e-4, which would shift optimal
  /// chordal costs by percents.
  double tolerance = 1e-3;
};

/// A graph file's vertices (their estimates, with positions) and its view
/// graph. graph.views are the declared vertex ids in file order (edge-only
/// files such as EGs.txt or rotation-only g2o files: none); graph.edges carry
/// `line` (1-based) and graph.source is the path, so that every later error
/// (core's check_view_graph, the solvers) says FILE:LINE.
struct PoseGraph {
  std::vector<RotationSample> vertices;  ///< id, rotation (body -> world), translation, line
  ViewGraph graph;
  /// Lines of the file read (for "FILE:LINE: no edges").
  std::size_t lines = 0;
  /// Lenient reading: records skipped and the first messages (FILE:LINE: why).
  std::size_t skipped_rows = 0;
  std::vector<std::string> skipped_messages;
};

/// Reads a graph file in one pass (path "-": standard input; "*.gz":
/// decompressed). format: one whose traits hold relative_rotations (g2o,
/// toro, egs). Each edge: from, to, R_ij as read (renormalized), the
/// information the rotation block of the file's (g2o's halved-angle block
/// converted to rotkit's right tangent of R_ij, rad^-2; egs: I), its line.
/// Throws ParseError "FILE:LINE: what" for a bad record (not a number, NaN,
/// a quaternion or matrix that is not a rotation, an information whose
/// rotation block is not positive definite), a self-loop, a view declared
/// twice, and an edge naming a view the file does not declare when it
/// declares any (vertices may come after the edges that name them: this is
/// checked at the end). A file with vertices and no edges is read (e.g. a
/// g2o file of estimates or of ground truth).
PoseGraph read_pose_graph(const std::string& path, const FileFormat& format, const GraphReadOptions& options);
PoseGraph read_pose_graph(const std::string& path, std::string_view format, const GraphReadOptions& options);
PoseGraph read_pose_graph(const std::string& path, std::string_view format, bool lenient = false);

/// The view graph of a graph file (read_pose_graph's `graph`), checked as a
/// whole by core's check_view_graph; an empty graph (no edges) is
/// ParseError "FILE:LAST_LINE: no edges ..." ("FILE: the file is empty ..."
/// for a file without a line). Every edge quaternion is unit to
/// rounding; ids are kept as the file has them (any int64).
ViewGraph read_view_graph(const std::string& path, const FileFormat& format, const GraphReadOptions& options);
ViewGraph read_view_graph(const std::string& path, std::string_view format, const GraphReadOptions& options);
/// The first version's signature, kept: read_view_graph(path, format, {lenient}).
ViewGraph read_view_graph(const std::string& path, std::string_view format, bool lenient = false);

/// Writes a view graph in a graph format that has a writer (default g2o):
/// one vertex line per declared view (g2o VERTEX_SE3:QUAT / TORO VERTEX3,
/// zero position; the rotation of `vertex_estimates` when it has the view,
/// else the identity), then one edge line per edge with zero translation
/// and a 6x6 information of identity translation block and the edge's
/// rotation information (written back in the format's own convention: g2o's
/// q.vec ~ e/2 block is 4 times rotkit's). egs has no vertices and no
/// information: edges only, R_ij as a matrix. read_view_graph of the output
/// gives the same views, edge ends, rotations (to 1e-16) and information
/// (to rounding). Throws InvalidInput for a rotation or information that is
/// not finite.
void write_view_graph(std::ostream& out, const ViewGraph& graph, const FileFormat& format,
                      const std::vector<ViewRotation>& vertex_estimates = {});
void write_view_graph(std::ostream& out, const ViewGraph& graph, std::string_view format = "g2o",
                      const std::vector<ViewRotation>& vertex_estimates = {});

}  // namespace data
}  // namespace rotkit
