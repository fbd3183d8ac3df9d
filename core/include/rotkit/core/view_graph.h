// The view graph of multiple rotation averaging, shared by data (its
// readers and generators), graph (its solvers), the command line and Python.
//
// A view i has an absolute rotation R_i (body -> world, rotkit's active
// convention). An edge (from = i, to = j) measures the relative rotation
//   R_ij = R_i^T R_j,            so  R_j = R_i R_ij,
// the pose of view j seen from view i, as g2o's EDGE_SE3:QUAT and TORO's
// EDGE3 store it. Its noise is in the right tangent space of R_ij:
//   R_ij_measured = R_ij exp(e),  e ~ N(0, Sigma),  information = Sigma^-1
// (radians; rad^-2). Formats with another convention are converted by their
// readers, never by the solvers: g2o's information is for q.vec ~ e / 2;
// 1DSfM's EGs.txt holds W_i W_j^T of Bundler's world -> camera rotations W
// (Wilson and Snavely's SfM_Init, scripts/coords_demo.py: "Rij = Ri * Rj.T,
// by definition"), which is R_i^T R_j of the camera -> world R = W^T, so
// rotkit's R_ij as written (tests/data: EgsTrianglesCloseInRotkitsOrder
// checks it by triangle closure on Madrid Metropolis).
//
// View ids are arbitrary 64-bit integers (negative and non-contiguous ids
// are kept end to end); the solvers map them to indices internally.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rotkit {

/// A view (vertex, image, keyframe, sensor) of a view graph.
using ViewId = std::int64_t;

/// One measured relative rotation R_ij = R_from^T R_to.
struct RelativeRotation {
  ViewId from = 0;
  ViewId to = 0;
  /// R_ij as a unit quaternion (readers renormalize what files hold).
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  /// Information of e (right tangent of R_ij, rad^-2), symmetric positive
  /// definite. Formats without one give weight * I (default: I, i.e. an
  /// isotropic 1 rad standard deviation per axis: only relative weights matter
  /// to the estimates, absolute ones to the covariances).
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  /// Where the edge came from (1-based line of its file; 0: not from a file),
  /// so that solvers' errors and reports can say FILE:LINE.
  std::size_t line = 0;
};

/// A view graph: edges, and the views a file declares (g2o / TORO vertices,
/// COLMAP images). Views in no edge are kept and reported by the solvers as
/// unsolved, never given a made-up rotation; an edge may name a view not in
/// `views` (edge-only formats such as 1DSfM EGs.txt: then views lists none).
struct ViewGraph {
  std::vector<ViewId> views;
  std::vector<RelativeRotation> edges;
  /// The file (or "-", or a generator's description) for error messages.
  std::string source;
};

/// An absolute rotation of a view (a solver's output, a file's vertices,
/// ground truth).
struct ViewRotation {
  ViewId id = 0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
};

/// The chordal weight of an edge as SE-Sync reads g2o files (Rosen et al.,
/// IJRR 2019, eq. 5 and its g2o reader): kappa = 3 / (2 tr(Omega_g2o^-1)),
/// with Omega_g2o the information of g2o's q.vec ~ e / 2, i.e. 4 times
/// rotkit's `information`:  kappa = 6 / tr(information^-1). The chordal cost
/// of a graph is sum kappa_ij ||R_j - R_i R_ij||_F^2 (chordal_cost()). For an
/// isotropic information w I, kappa = 2 w. Throws InvalidInput when the
/// information is not symmetric positive definite and finite.
double chordal_weight(const RelativeRotation& edge);

/// sum over edges of chordal_weight(e) ||R_to - R_from R_ij||_F^2 for the
/// given absolute rotations (looked up by id; every edge's views must be
/// present, else InvalidInput naming the edge).
double chordal_cost(const ViewGraph& graph, const std::vector<ViewRotation>& rotations);

/// Checks a view graph before solving; throws InvalidInput "SOURCE:LINE: what"
/// (or "SOURCE: edge K: what" without a line) for the first bad edge: a
/// self-loop, a quaternion that is not finite or not of unit norm within
/// 1e-6 (files are renormalized on reading), an information that is not
/// finite, symmetric (relative 1e-9) and positive definite, and a view id
/// that is not in `views` when `views` is not empty. An empty edge list is an
/// error ("no edges"). Duplicate views are an error; parallel edges (several
/// measurements of the same pair, either direction) are valid.
void check_view_graph(const ViewGraph& graph);

}  // namespace rotkit
