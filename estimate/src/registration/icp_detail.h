// Internals of the local ICP engine (icp.cpp) shared with its helpers:
// a persistent worker pool for the per-iteration passes, the PCA normals
// (normals.cpp) and the covariance / degeneracy analysis (icp_covariance.cpp).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "detail.h"
#include "kdtree.h"

namespace rotkit {
namespace estimate {
namespace registration {

/// Threads kept for the whole ICP run: an iteration runs two short passes
/// over the source points and starting std::threads for each (parallel_for)
/// would cost tens of microseconds per pass and allocate. run() splits
/// [0, n) into `workers` contiguous chunks exactly as parallel_for does, the
/// caller's thread taking the first; exceptions are rethrown on the caller.
class WorkerPool {
 public:
  explicit WorkerPool(int workers);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int workers() const { return workers_; }

  /// body(begin, end, worker) over [0, n).
  template <class Body>
  void run(std::size_t n, Body& body) {
    if (workers_ <= 1 || n < 2) {
      body(std::size_t{0}, n, 0);
      return;
    }
    dispatch(n, &invoke<Body>, &body);
  }

 private:
  using Trampoline = void (*)(void*, std::size_t, std::size_t, int);
  template <class Body>
  static void invoke(void* body, std::size_t begin, std::size_t end, int worker) {
    (*static_cast<Body*>(body))(begin, end, worker);
  }
  void dispatch(std::size_t n, Trampoline fn, void* body);
  void loop(int worker);
  void chunk(int worker);

  int workers_;
  std::vector<std::thread> threads_;
  std::vector<std::exception_ptr> errors_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  std::size_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  Trampoline fn_ = nullptr;
  void* body_ = nullptr;
  std::size_t n_ = 0;
};

/// A spatially coherent order of the points: ascending Morton (Z-order)
/// code of their cell in a 2^21 grid over the bounding cube, ties by index
/// (deterministic). Nearest-neighbour queries issued in this order reuse
/// the tree's cells in cache.
std::vector<std::uint32_t> morton_order(const Eigen::Matrix3Xd& points);

/// Unit normals by PCA of the k nearest neighbours in `tree` (built over
/// `points`) of the points `indices` (every point when null), written to
/// normals->col(i) (normals is resized to points' size when it has another).
/// A point with fewer than 3 distinct neighbours gets the zero vector (no
/// constraint). Not oriented; each point's answer does not depend on workers.
/// `centroids` (optional, sized like normals, initialised to the points):
/// the neighbourhoods' centroids, the point the fitted plane passes through
/// (and where its normal is the surface's: on a curved surface the PCA
/// normal is the one at the centroid, not at the query point).
/// `max_radius` > 0: only those of the k nearest within it (a hybrid search).
/// `covariances` (optional, resized to the points' count, zero where not
/// computed): each neighbourhood's covariance sum (p - mean)(p - mean)^T / k,
/// zero for fewer than 3 neighbours.
void pca_normals(const Eigen::Matrix3Xd& points, const KdTree& tree, int neighbors, int workers,
                 Eigen::Matrix3Xd* normals, const std::vector<std::uint32_t>* indices = nullptr,
                 Eigen::Matrix3Xd* centroids = nullptr, double max_radius = 0.0,
                 std::vector<Eigen::Matrix3d>* covariances = nullptr);

/// The 6x6 Gauss-Newton system of the ICP cost in the right tangent
/// xi = (e, d) of the header (R exp(e), t + R d), over the final correspondences.
struct FinalHessian {
  Matrix6d hessian = Matrix6d::Zero();  ///< sum w J^T J (J^T M J for generalized)
  double weighted_squared_residuals = 0.0;  ///< sum w r^T M r
  double weight_sum = 0.0;                  ///< sum w (the effective count)
  std::size_t count = 0;
  /// The source points' weighted centroid and RMS radius about it (the
  /// degeneracy report's centre and translation scale).
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double rms_radius = 0.0;
};

/// sigma^2 H^-1 (sigma^2 = sum w r^2 / (sum w - parameters)); false when H is
/// singular or there are too few residuals. `rotation_only`: only the 3x3
/// rotation block is estimated (the translation block stays zero).
bool icp_covariance(const FinalHessian& h, bool rotation_only, Matrix6d* covariance);

/// The degeneracy report of registration.h from the point-to-plane Hessian
/// (the geometry's own constraints, whatever the method).
DegeneracyReport degeneracy_report(const FinalHessian& h, bool rotation_only, double relative_threshold);

/// The report's free_directions, in words, from its vectors (free_translations,
/// free_rotation_axes / _points / _pitches, centre and radius): called again
/// when the report's frame moves (register_point_clouds' centring).
void describe_free_directions(DegeneracyReport* report);

/// The result's warning for a degenerate report: "degenerate geometry, not
/// constrained: " and the free directions.
std::string degeneracy_warning(const DegeneracyReport& report);

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
