// Synthetic data with ground truth, seeded and reproducible: the same options
// (seed included) give the same numbers on every run and machine that has
// the same standard library (std::mt19937_64 is fully specified; the
// distributions are libstdc++'s).
//
// Frames follow docs/conventions.md: rotations are body -> world (p_world = R
// p_body); noise is a right perturbation R exp(e).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/view_graph.h"

namespace rotkit {
namespace data {

/// Noise on a rotation, all as R exp(e):
/// - gaussian: e ~ N(0, sigma^2 I), sigma = noise_deg per axis;
/// - vmf: the quaternion drawn from the von Mises-Fisher distribution on
///   the unit sphere S^3 about the true quaternion (Wood, "Simulation of the
///   von Mises Fisher distribution", 1994) with kappa = 4 / sigma^2: for small
///   sigma the same spread as gaussian (the S^3 angle is half the rotation
///   angle), with heavier tails for large sigma; for kappa > 1e8 (sigma below
///   0.011 deg) it is drawn as gaussian, which it equals there to 1e-8;
/// - bounded: a uniformly random axis and an angle uniform in [0, noise_deg].
/// Every finite noise_deg >= 0 gives unit quaternions: exp(e) of a huge
/// angle is the rotation by that angle mod 2 pi (gaussian, bounded: the angle
/// of the rotation becomes uniform in [0, pi], which is not the uniform
/// (Haar) distribution); vmf tends to uniform on S^3 (Haar) as kappa -> 0.
/// NaN, infinite or negative noise is refused with InvalidInput.
///
/// Counts (samples, pairs, observations, nodes, edges) are at least 1 and at
/// most kMaxGeneratedCount, else InvalidInput.
enum class NoiseModel { gaussian, vmf, bounded };
constexpr std::size_t kMaxGeneratedCount = 1000000000;
NoiseModel parse_noise_model(const std::string& name);  ///< "gaussian", "vmf", "bounded"
const char* to_string(NoiseModel model);

/// Sensor orientation sets: N readings of one true orientation.
struct OrientationSetOptions {
  std::size_t count = 100;
  NoiseModel noise = NoiseModel::gaussian;
  double noise_deg = 1.0;
  /// This fraction of the samples (rounded) are gross outliers: uniform
  /// random rotations, at random positions.
  double outlier_fraction = 0.0;
  /// Per-sample weights w_i = 1/s_i^2 with s_i uniform in [0.5, 2]: sample i
  /// gets noise of scale noise_deg * s_i, so weights are inverse variances.
  bool weights = false;
  std::uint64_t seed = 1;
};
struct OrientationSet {
  Eigen::Quaterniond truth = Eigen::Quaterniond::Identity();  ///< uniform random, canonical
  std::vector<Eigen::Quaterniond> samples;                      ///< canonical
  std::vector<double> weights;                                  ///< 1 each unless weights
  std::vector<bool> outlier;
};
OrientationSet generate_orientations(const OrientationSetOptions& options);
/// The same samples (the same random draws, in order), streamed: calls
/// `sample(index, q, weight, outlier)` for each and returns the truth, so
/// that 10^7 samples need no memory beyond one bit each.
Eigen::Quaterniond generate_orientations(
    const OrientationSetOptions& options,
    const std::function<void(std::size_t, const Eigen::Quaterniond&, double, bool)>& sample);

/// Point-set pairs: target = R * source + t (+ noise), outliers replaced.
enum class PointLayout { general, collinear, coplanar };
PointLayout parse_point_layout(const std::string& name);  ///< "general", "collinear", "coplanar"
const char* to_string(PointLayout layout);
struct PointPairOptions {
  std::size_t count = 100;
  /// Isotropic Gaussian noise on each target coordinate (length units; the
  /// source points lie in [-1, 1]^3). At most 1e300, so that every target
  /// coordinate is finite.
  double noise_sigma = 0.01;
  /// Fraction of the targets replaced by uniform points in [-2, 2]^3 + t.
  double outlier_fraction = 0.0;
  PointLayout layout = PointLayout::general;
  /// A random translation in [-1, 1]^3 (zero otherwise).
  bool translation = true;
  std::uint64_t seed = 1;
};
struct PointPairSet {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Matrix3Xd source, target;
  std::vector<bool> outlier;
};
PointPairSet generate_point_pairs(const PointPairOptions& options);

/// Vector observations (Wahba): reference directions r_i (world, uniform on
/// the sphere) and measured body directions b_i = R^T r_i perturbed in the
/// plane orthogonal to it by N(0, sigma_s^2) per axis (the QUEST measurement
/// model), sigma_s of the sensor s = i mod S. Then target r_i = R * b_i up to
/// the noise. Outliers: b_i replaced by a uniform random direction. A sigma
/// is 0 or large enough that the weight 1/sigma^2 is finite (> 1e-152 deg).
struct VectorObservationOptions {
  std::size_t count = 10;
  std::vector<double> sensor_sigmas_deg = {1.0};
  double outlier_fraction = 0.0;
  std::uint64_t seed = 1;
};
struct VectorObservationSet {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Matrix3Xd body, reference;  ///< unit columns; reference = R body (+ noise)
  std::vector<int> sensor;
  std::vector<double> sigma_rad;     ///< of each observation
  std::vector<bool> outlier;
};
VectorObservationSet generate_vector_observations(const VectorObservationOptions& options);

/// Relative-rotation graphs (multiple rotation averaging) with their truth.
///
/// Views k = 0..n-1 have ids id_offset + id_stride * k (arbitrary,
/// non-contiguous, negative ids for testing that they are kept end to end)
/// and true absolute orientations (body -> world) drawn uniformly (Haar),
/// except the view with the lowest id, which is the identity (the default
/// anchor of the solvers keeps its rotation).
///
/// Topologies (edges are pairs of distinct views, no parallel edges; an edge
/// goes from the lower index to the higher one, the cycle's closing edge from
/// n-1 to 0; every construction is O(n + m), never over all n^2 pairs):
/// - random: a random recursive tree (view k joined to a uniformly chosen
///   earlier view, so the graph is connected) plus uniformly random extra
///   pairs up to `edges` in all;
/// - erdos_renyi: G(n, p) (each pair independently with probability
///   edge_probability; sampled by geometric skips over the pairs, Batagelj
///   and Brandes, Phys. Rev. E 71, 2005) or, when edge_probability is NaN,
///   G(n, M): `edges` distinct uniformly random pairs. Not forced connected:
///   at small p it has several components and isolated views (they are
///   declared views without edges; write_rotation_graph's truth file says how
///   many components);
/// - cycle: 0-1-...-(n-1)-0 (n >= 3) plus `chords` distinct random pairs not
///   on the cycle (the Shonan averaging paper's cycle-with-chords graphs).
///
/// Each inlier edge measures R_ij = R_i^T R_j exp(e) with the noise model;
/// its information is isotropic I / s^2 (rad^-2), s the per-axis standard
/// deviation of e: noise_deg for gaussian and vmf, noise_deg / 3 for bounded
/// (E[theta^2] / 3 for theta uniform in [0, S]), clamped to [1e-6, 1e6] rad
/// so that it stays finite and positive definite.
///
/// Outlier edges (round(outlier_fraction * m) of them, at random positions):
/// - uniform: the measurement replaced by a Haar-random rotation (outliers
///   agree with nothing);
/// - adversarial: every outlier edge measures W_i^T W_j exp(e) of ONE other
///   assignment W (independent Haar rotations of all views), with the same
///   noise as the inliers: the outliers agree with each other (every cycle of
///   outlier edges closes) and support a competing solution, the hard case
///   for robust methods (above half the edges, W is the majority answer).
enum class GraphTopology { random, erdos_renyi, cycle };
GraphTopology parse_graph_topology(const std::string& name);  ///< "random", "erdos-renyi", "cycle"
const char* to_string(GraphTopology topology);
enum class OutlierModel { uniform, adversarial };
OutlierModel parse_outlier_model(const std::string& name);  ///< "uniform", "adversarial"
const char* to_string(OutlierModel model);

struct RotationGraphOptions {
  std::size_t nodes = 20;
  GraphTopology topology = GraphTopology::random;
  /// random: total edges, at least nodes - 1 (the tree) and at most
  /// n(n-1)/2; 0: min(2n, n(n-1)/2). erdos_renyi with edge_probability NaN:
  /// exactly this many edges (0: the same default). cycle: unused.
  std::size_t edges = 0;
  /// erdos_renyi: G(n, p) with this p in [0, 1]; NaN: G(n, M) with `edges`.
  /// The expected edge count p n(n-1)/2 is at most kMaxGeneratedCount.
  double edge_probability = std::numeric_limits<double>::quiet_NaN();
  /// cycle: random chords, at most n(n-1)/2 - n.
  std::size_t chords = 0;
  NoiseModel noise = NoiseModel::gaussian;
  double noise_deg = 1.0;
  double outlier_fraction = 0.0;
  OutlierModel outliers = OutlierModel::uniform;
  /// View k has id id_offset + id_stride * k (stride not 0; every id must fit in int64).
  std::int64_t id_offset = 0;
  std::int64_t id_stride = 1;
  std::uint64_t seed = 1;
};
struct RotationGraph {
  /// views: every view's id in index order; edges with `line` 0 and
  /// source "rotkit generate graph (TOPOLOGY, seed K)".
  ViewGraph graph;
  /// The true absolute rotation of each view, in the order of graph.views.
  std::vector<ViewRotation> truth;
  /// Per edge of graph.edges: an outlier.
  std::vector<bool> outlier;
  /// Connected components of the graph (views without edges count as one each).
  std::size_t components = 0;
};
RotationGraph generate_rotation_graph(const RotationGraphOptions& options);

// ---- files: data and FILE.truth ---------------------------------------------
//
// Data files are what the consumers read: orientations `w,x,y,z[,weight]`
// (rotkit average), points `x,y,z,x',y',z'` (rotkit fit, target = R source +
// t), vectors `x,y,z,x',y',z',weight` (rotkit fit with a Wahba method,
// target = R source, weight = 1/sigma^2 in rad^-2), graph: g2o EDGE_SE3:QUAT
// VERTEX_SE3:QUAT lines for the views (identity estimates: the truth is in
// the truth file only) then EDGE_SE3:QUAT lines (zero translation;
// information: rotation block I/s^2 in rotkit's convention, i.e. 4/s^2 in the
// file; translation block identity, unused): write_view_graph (pose_graph.h).
// Each starts with a '#' comment line naming the generator and its options.
//
// Truth files are `key values...` lines ('#' comments):
//   rotation_wxyz w x y z        (orientations, points, vectors)
//   translation x y z            (points)
//   outlier_rows r1 r2 ...       (0-based data rows; may be empty)
//   sensor_sigma_deg s1 s2 ...   (vectors)
//   vertex id w x y z            (graph, one line per view, the lowest id the identity)
//   outlier_edges i j i j ...    (graph: the ends of each outlier edge, by id)
//   components C                 (graph)
//   and the options: count, noise, noise_deg, outlier_fraction, seed, ...

void write_orientations(std::ostream& data, std::ostream& truth, const OrientationSetOptions& options,
                        const OrientationSet& set);
/// Generates and writes in one pass (rotkit generate orientations): the same
/// files as write_orientations(generate_orientations(options)).
void write_orientations(std::ostream& data, std::ostream& truth, const OrientationSetOptions& options);
void write_point_pairs(std::ostream& data, std::ostream& truth, const PointPairOptions& options,
                       const PointPairSet& set);
void write_vector_observations(std::ostream& data, std::ostream& truth, const VectorObservationOptions& options,
                               const VectorObservationSet& set);
void write_rotation_graph(std::ostream& data, std::ostream& truth, const RotationGraphOptions& options,
                          const RotationGraph& graph);

/// A truth file read back: its `key values...` lines in order.
struct GroundTruth {
  struct Entry {
    std::string key;
    std::vector<std::string> words;  ///< the values as written
    std::vector<double> values;      ///< the same as numbers (NaN for a word)
  };
  std::vector<Entry> entries;
  /// The values of the first line with this key; throws InvalidInput if none.
  const std::vector<double>& get(const std::string& key) const;
  /// All lines with this key.
  std::vector<std::vector<double>> all(const std::string& key) const;
};
GroundTruth read_ground_truth(const std::string& path);

}  // namespace data
}  // namespace rotkit
