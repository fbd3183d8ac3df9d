// Batched residuals of unit quaternions against one reference rotation: the
// inner loop of every mean's statistics and of the iterative means, written
// once for 4 (AVX2) samples at a time with a portable fallback.
//
// For d_i = m^-1 q_i = (w_i, v_i): theta_i = 2 atan2(|v_i|, |w_i|) in [0, pi]
// (the sign of q_i is irrelevant) and e_i = log(d_i) = theta_i v_i / |v_i|
// (right tangent space of m), as so3::log_quat, to the same accuracy (tested
// against a 113-bit reference in tests/core).
//
// An implementation detail of rotkit's modules (detail/), not part of the API.
#pragma once

#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rotkit {
namespace detail {

/// angles[i] = theta_i for i in [0, n); samples are unit quaternions (not
/// checked), m_conj = m^-1.
void residual_angles(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                     double* angles);

/// rotvecs[3 i .. 3 i + 2] = e_i and, when `angles` is not null,
/// angles[i] = theta_i = |e_i|.
void residual_rotvecs(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                      double* rotvecs, double* angles);

}  // namespace detail
}  // namespace rotkit
