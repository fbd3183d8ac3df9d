// Batched residuals of unit quaternions against one reference rotation: the
// inner loop of every mean's statistics and of the iterative means, written
// once for 4 (AVX2) samples at a time with a portable fallback.
//
// For d_i = m^-1 q_i = (w_i, v_i): theta_i = 2 atan2(|v_i|, |w_i|) in [0, pi]
// (the sign of q_i is irrelevant) and e_i = log(d_i) = theta_i v_i / |v_i|
// (right tangent space of m), as so3::log_quat, to the same accuracy (tested
// against a 113-bit reference in tests/core/test_residual_kernels.cpp).
//
// Method (core/src/residual_kernels.cpp): atan2 without a libm call, by a
// three-way range reduction of the ratio of |v| and |w| to [-0.66, 0.66] and
// Cephes' degree 4/5 rational for atan there (S. Moshier, Cephes Math
// Library, atan.c), branch-free so that 4 samples share one AVX2 register.
// The paths (core's simd_dispatch.h: AVX2 + FMA where the CPU has it, the
// baseline otherwise, ROTKIT_FORCE_SCALAR=1 forces the baseline) run the
// same operations and differ only by FMA contraction. On the AVX2 path,
// residual_angles and residual_rotvecs run 8 lanes with AVX-512 F + DQ
// where the CPU has them (simd::use_avx512(); ROTKIT_DISABLE_AVX512=1 turns
// it off): the same operations, bitwise the 4-lane results.
//
// Accuracy (measured against __float128 in the tests, both paths): for the
// d_i the double product m^-1 q_i gives, theta_i and e_i are within a few
// ulps (relative) of the exact log of that d_i at every angle, from
// subnormal |v_i| to theta = pi with w of either sign. The product itself
// rounds each component of d_i by a few eps (absolute), as so3::log_quat's
// caller does: for general m the residual is therefore within a few ulps
// plus a few eps absolute of the exact residual of the given m and q_i.
// theta_i <= fl(pi) always (never one ulp above, unlike |e_i|). Measured
// on both paths: at most 1.5 ulp (theta) and 2.0 ulp (e, normwise) for exact
// d_i over every regime; for random m, |theta_i - exact| at most 2.1 eps,
// where a loop of so3::log_quat(m^-1 q_i) reaches 4.0 eps. Unlike
// 2 atan2(d.vec().norm(), |w|) (whose |v|^2 underflows below 1e-154), tiny
// and subnormal angles keep full relative precision.
//
// Cost: O(n), no allocation, no libm call, no data-dependent branch (but
// one, almost never taken, for a block holding a |v| below 2^-479); per
// sample 1 square root and 2 divisions (3 for the rotation vector), shared
// by 4 lanes on the AVX2 path. The blocks are software-pipelined (a block's
// dependency chain, not the units, limited the plain loop). Measured
// (bench/residual_speed.cpp, before the pipelining): about 3.5 ns per angle
// and 6 ns per rotation vector with AVX2, 5 to 9 times faster than a loop of
// so3::log_quat or Eigen's AngleAxisd; the baseline about 14 and 20 ns (a
// loop of libm atan2: 18 ns). Pipelined (bench/average_speed.cpp, AMD EPYC
// Zen 4, 10^6 samples): 4.9 ns per rotation vector with AVX2, 2.7 with
// AVX-512; residual_sums (AVX2 only) 4.1. The divider bounds it in part:
// in cache on another Zen 4 host (3.06 ns per rotation vector, AVX-512), a
// copy without the square root ran at 2.59, without one of the divisions at
// 2.78-2.93 (a measurement only, the results then wrong).
//
// Preconditions (not checked): samples of norm 1 up to rounding (any norm
// in [2^-400, 2^400] gives the residual of q / |q|, the formulas being scale
// invariant); the zero quaternion gives NaN, a NaN component gives NaN.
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

/// residual_rotvecs' results as arrays: e_i = (ex[i], ey[i], ez[i]) and
/// angles[i] = theta_i (no pointer null), bitwise the same values; the
/// layout the vector paths compute them in, so nothing is transposed on the
/// way out or (for a caller summing them in lanes) back in.
/// When `half_cot` is not null, also half_cot[i] = (theta_i / 2) cot(theta_i
/// / 2), the factor of the Riemannian Hessian of a function of theta (1 at
/// theta = 0, 0 at pi): (theta / 2) |w| / |v| = |k| |w| / 2 with the kernel's
/// own k = theta / |v| (e = k v), two multiplications per sample where a
/// caller computing it from cos(theta/2) = |m . q| needs a dot product, a
/// square root and a division. Accuracy (tested against __float128): a few
/// ulps relative for the exact d_i, at every angle.
void residual_rotvecs_soa(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                          double* ex, double* ey, double* ez, double* angles, double* half_cot = nullptr);

/// Weighted sums of the residuals in one pass, nothing stored per sample.
struct ResidualSums {
  Eigen::Vector3d rotvec_sum = Eigen::Vector3d::Zero();  ///< sum_i w_i e_i
  double angle_sq_sum = 0;                               ///< sum_i w_i theta_i^2
  double max_angle = 0;                                  ///< max theta_i over w_i > 0 (0 for none)
};

/// The sums of residual_rotvecs' results with weights w_i = weights[i]
/// (all 1 when `weights` is null; weights are finite and >= 0, not checked).
/// The two paths sum in different orders (4 lanes, then across them, on the
/// AVX2 path), so the sums agree to the rounding of a sum of n terms.
ResidualSums residual_sums(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond* samples, std::size_t n,
                           const double* weights);

}  // namespace detail
}  // namespace rotkit
