// Pose graphs (g2o, TORO, 1DSfM EGs) as a whole: vertices (absolute
// orientations, body -> world) and edges (relative rotations R_ij = R_i^T R_j
// with their information), for multiple rotation averaging. The streaming
// readers behind it are the graph formats of rotation_reader.h.
#pragma once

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

struct PoseGraph {
  std::vector<RotationSample> vertices;  ///< id, rotation (body -> world), translation
  std::vector<RotationSample> edges;     ///< from_id, to_id, R_ij, t_ij, information, weight
};

/// Reads both parts of a graph file (two passes: not for standard input).
/// format: one whose traits hold relative_rotations (g2o, toro or egs; egs
/// has no vertices).
PoseGraph read_pose_graph(const std::string& path, const FileFormat& format, bool lenient = false);
PoseGraph read_pose_graph(const std::string& path, std::string_view format, bool lenient = false);

/// The view graph of a graph file (rotkit/core/view_graph.h): its edges as
/// RelativeRotations (information: the rotation block of the file's, in
/// rotkit's right-tangent convention; formats without one: weight * I), and
/// the ids of its vertices as `views` (edge-only formats: none).
ViewGraph read_view_graph(const std::string& path, std::string_view format, bool lenient = false);

/// A pose graph's edges as a view graph (the same conversion).
ViewGraph view_graph_of(const PoseGraph& graph, const std::string& source);

}  // namespace data
}  // namespace rotkit
