// Internals of registration.h shared by its source files: the local ICP
// engine (icp.cpp), the global coarse alignment (global.cpp, features.cpp)
// and the dispatcher (registry.cpp).
#pragma once

#include <algorithm>
#include <cstddef>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "rotkit/estimate/registration.h"

namespace rotkit {
namespace estimate {
namespace registration {

/// The local methods (point-to-point, point-to-plane, generalized): every
/// voxel level of options.voxel_sizes from options' initial guess, the
/// covariance and degeneracy report of the finest level. Inputs are
/// validated by the dispatcher.
RegistrationResult icp(const PointCloud& source, const PointCloud& target, const RegistrationOptions& options);

/// The global method's coarse stage: FPFH matches and their robust fit.
struct CoarseAlignment {
  bool found = false;  ///< a fit with at least 3 inlier matches
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  std::size_t matches = 0;
  std::size_t inliers = 0;
  /// The voxel size the features were computed at (the refinement's first level).
  double voxel_size = 0.0;
  std::vector<std::string> warnings;
};
CoarseAlignment global_coarse_alignment(const PointCloud& source, const PointCloud& target,
                                        const RegistrationOptions& options);

/// Worker count for options.threads (0: every hardware thread), at most `work` items' worth.
inline int worker_count(int threads, std::size_t work) {
  int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (work < 2048) n = 1;  // not worth a thread
  return std::max(1, n);
}

/// Runs body(begin, end, worker) over [0, n) split into `workers` contiguous
/// chunks (deterministic: the split depends only on n and workers). Exceptions
/// from a worker are rethrown on the caller's thread.
template <class Body>
void parallel_for(std::size_t n, int workers, Body&& body) {
  if (workers <= 1 || n < 2) {
    body(std::size_t{0}, n, 0);
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(workers));
  const std::size_t chunk = (n + static_cast<std::size_t>(workers) - 1) / static_cast<std::size_t>(workers);
  for (int w = 1; w < workers; ++w) {
    const std::size_t b = std::min(n, chunk * static_cast<std::size_t>(w));
    const std::size_t e = std::min(n, b + chunk);
    pool.emplace_back([&, b, e, w] {
      try {
        body(b, e, w);
      } catch (...) {
        errors[static_cast<std::size_t>(w)] = std::current_exception();
      }
    });
  }
  try {
    body(std::size_t{0}, std::min(n, chunk), 0);
  } catch (...) {
    errors[0] = std::current_exception();
  }
  for (auto& t : pool) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
