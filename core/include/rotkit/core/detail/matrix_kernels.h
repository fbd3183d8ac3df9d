// Batched rotation matrix -> unit quaternion (Shepperd 1978, "Quaternion
// from rotation matrix", J. Guidance and Control 1(3)), written once for 4
// matrices at a time (AVX2 + FMA) with a portable fallback, and optionally
// the tests a caller makes on each matrix before it trusts it (determinant
// sign, Gram matrix M M^T against the identity), in the same pass.
//
// Method (core/src/matrix_kernels.cpp): the pivot is the largest of
// (R00, R11, R22, trace) -- the first maximum in that order, as scipy's
// from_matrix takes it -- i.e. the largest |q_i|, so d = 4 q_i^2 >= 1 and
// the divisor is well away from 0 at every angle, pi included. The pivot's
// branch forms c = 4 q_i q, e.g. for the trace branch (1 + trace, R21 - R12,
// R02 - R20, R10 - R01), and divides it by its own norm |c| (one sqrt, one
// division per matrix): the output has norm 1 to an ulp whether or not R is
// exactly orthogonal, and for a non-rotation it is scipy's q / |q| of the
// same branch. The four branches differ only by selects (no data-dependent branch: the
// pivot is a coin toss for random rotations).
//
// Accuracy: as so3::quat_from_matrix (which scales by 0.5 / sqrt(d) instead
// of 1 / |c|), measured against 113-bit references in
// tests/core/test_matrix_kernels.cpp on both paths, over random rotations,
// angles near 0 and pi, each branch and the exact ties between them: at most
// 1.2 eps per component from the exact q / |q| of the given entries, 1.2 eps
// from the quaternion the matrix was rounded from (so3::quat_from_matrix:
// 1.0 eps), ||q| - 1| at most 1.2 eps.
//
// Huge entries: a matrix with |R|_F above 2^340 (no rotation, but finite)
// is converted, as so3::quat_from_matrix does, as
// R * 2^-e with 2^e <= max |R_ij| (exact), so nothing overflows and the
// result is finite; its determinant sign is that of the scaled matrix (the
// sign is scale invariant, the unscaled product would overflow). A NaN or
// infinite entry gives a quaternion of four NaNs.
//
// Paths (core's simd_dispatch.h: AVX2 + FMA where the CPU has it, the
// baseline otherwise, ROTKIT_FORCE_SCALAR=1 forces the baseline): the same
// operations, differing only by FMA contraction; a lane with a huge or
// infinite entry takes the baseline's code for that matrix on either path.
//
// Cost: O(n), no allocation, no libm call; per matrix 1 sqrt, 1 division,
// about 40 flops (about 30 more with the checks), 4 matrices per AVX2
// register. Measured in bench/core_speed.cpp (batch_matrix_to_quat and
// batch_matrix_to_quat_checked beside a loop of Eigen's Quaterniond(Matrix3d),
// 1024 matrices in cache): about 2.6 ns per matrix, 3.6 ns with the checks,
// Eigen's loop 6.6 ns (so3::quat_from_matrix alone: about 20 ns in
// rotkit.Rotation's reference loop at N = 1e5).
//
// An implementation detail of rotkit's modules and front ends (detail/),
// not part of the API.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rotkit {
namespace detail {

/// How the 9 entries of each matrix are stored (numpy's C order is row
/// major, Eigen's Matrix3d column major).
enum class MatrixLayout { row_major, column_major };

/// The sign of the output quaternion (q and -q are the same rotation):
/// w >= 0 (core's convention; w == -0 is left as it comes), or the pivot
/// component positive (scipy's from_matrix).
enum class QuatSign { w_nonnegative, pivot_positive };

/// Per-matrix test bits written to `status` when checks are asked for.
enum MatrixStatus : std::uint8_t {
  kMatrixOk = 0,
  /// det(R) <= 0 (false for a NaN determinant).
  kNonPositiveDeterminant = 1,
  /// G = R R^T is not within the tolerances of I: some |G_aa - 1| >
  /// diagonal or |G_ab| > off_diagonal (a < b), or G is not finite; always
  /// set for a matrix with |R|_F above 2^340 or a NaN/inf entry.
  kNotOrthogonal = 2,
};

/// Tolerances of the orthogonality test (absolute, on the Gram matrix).
struct GramTolerance {
  double diagonal = 0;
  double off_diagonal = 0;
};

/// quats[4 i .. 4 i + 3] = the unit quaternion of matrix i, stored x, y, z, w
/// (Eigen's coefficient order, and scipy's), for i in [0, n); `matrices`
/// holds 9 doubles per matrix in `layout`. Precondition for a meaningful
/// rotation: each matrix is a rotation (not checked here; see `status`).
///
/// When `status` is not null, status[i] gets the MatrixStatus bits of
/// matrix i under `tolerance`, and the return value is the index of the
/// first matrix with a bit set (n when none). Without status, returns n.
std::size_t quats_from_matrices(const double* matrices, std::size_t n, MatrixLayout layout, QuatSign sign,
                                double* quats, const GramTolerance* tolerance = nullptr,
                                std::uint8_t* status = nullptr);

/// Eigen's types: column-major Matrix3d in, Quaterniond out, w >= 0.
inline void quats_from_matrices(const Eigen::Matrix3d* matrices, std::size_t n, Eigen::Quaterniond* quats) {
  static_assert(sizeof(Eigen::Matrix3d) == 9 * sizeof(double), "Matrix3d is 9 packed doubles");
  static_assert(sizeof(Eigen::Quaterniond) == 4 * sizeof(double), "Quaterniond is 4 packed doubles");
  quats_from_matrices(n == 0 ? nullptr : matrices[0].data(), n, MatrixLayout::column_major, QuatSign::w_nonnegative,
                      n == 0 ? nullptr : quats[0].coeffs().data());
}

}  // namespace detail
}  // namespace rotkit
