// Batched residual angles and rotation vectors (detail/residual_kernels.h).
// First version: the scalar reference (so3::log_quat per sample); the
// vectorized kernels replace the loop bodies.
#include "rotkit/core/detail/residual_kernels.h"

#include <cmath>

#include "rotkit/core/so3.h"

namespace rotkit {
namespace detail {

void residual_angles(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                     double* angles) {
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Quaterniond d = m_conj * samples[i];
    angles[i] = 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
  }
}

void residual_rotvecs(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                      double* rotvecs, double* angles) {
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d e = so3::log_quat(m_conj * samples[i]);
    rotvecs[3 * i] = e.x();
    rotvecs[3 * i + 1] = e.y();
    rotvecs[3 * i + 2] = e.z();
    if (angles) angles[i] = e.norm();
  }
}

}  // namespace detail
}  // namespace rotkit
