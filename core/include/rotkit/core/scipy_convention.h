// scipy.spatial.transform's sign rules, for the scipy drop-in
// (rotkit.Rotation, Slerp, RotationSpline) and anyone who must reproduce
// scipy's quaternions bit for bit in sign. rotkit's own conversions return
// canonical quaternions (w >= 0, docs/conventions.md); scipy keeps the sign a
// formula gives and canonicalizes only in as_rotvec / as_quat(canonical=True).
// Every formula here is core's (so3.h, convert.h, matrix_kernels.h): what
// differs is only which of q and -q is returned.
#pragma once

#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/convert.h"
#include "rotkit/core/detail/matrix_kernels.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace scipy_convention {

/// scipy's storage: a quaternion row (x, y, z, w), scalar last. (Eigen's
/// constructor takes (w, x, y, z): the named conversion, never a raw buffer.)
inline Eigen::Quaterniond quat_from_xyzw(const double* row) {
  return Eigen::Quaterniond(row[3], row[0], row[1], row[2]);
}
inline void write_xyzw(double* row, const Eigen::Quaterniond& q) {
  row[0] = q.x();
  row[1] = q.y();
  row[2] = q.z();
  row[3] = q.w();
}

/// scipy's as_quat on n stored rows `xyzw` (scalar last, any sign) into n
/// rows of `out`: the canonical cover (core's canonical(): w > 0, or w == 0
/// and the first non-zero of x, y, z positive) when `canonical`, the stored
/// sign otherwise; (w, x, y, z) when `scalar_first`, (x, y, z, w) otherwise.
/// The flags pick one of four loops (none tests them per row); `out` may
/// equal `xyzw` (in place), no other overlap.
void quats_to_rows(const double* xyzw, std::size_t n, double* out, bool canonical, bool scalar_first);

/// as_mrp on n stored rows `xyzw` into n rows (x, y, z) of `mrp`
/// (mrp_from_quat on each; the buffers must not overlap: the loop is written
/// for the compiler to vectorize, which it cannot when they may alias).
void mrps_from_quats(const double* xyzw, std::size_t n, double* mrp);

/// from_euler on n rows of k angles (1 <= k <= 3; angle j about axis
/// axes[j], 0, 1, 2 = x, y, z) into n scalar-last rows `xyzw`: the product of
/// core's axis_quat, R0 R1 R2 when intrinsic, R2 R1 R0 when extrinsic, each
/// angle multiplied by `scale` first (numpy's deg2rad factor for degrees, no
/// reduction, so the sign is scipy's). One loop per (k, intrinsic); the
/// buffers must not overlap.
void quats_from_euler(const double* angles, std::size_t n, const int* axes, int k, bool intrinsic, double scale,
                      double* xyzw);

/// from_rotvec: q = (cos(theta/2), sin(theta/2) n) NOT folded, so theta > pi
/// gives w < 0 (scipy; core's quat_from_rotvec returns the canonical cover).
template <typename T>
Quaternion<T> quat_from_rotvec(const Vector3<T>& w) {
  return so3::exp_quat(w);
}

/// The rotation vector of the canonical cover (w > 0, or w == 0 and the first
/// non-zero of x, y, z positive), |r| <= pi: at exactly pi the result is the
/// canonical one of r and -r, independent of the stored sign (the rule of
/// scipy's Slerp and RotationSpline keyframe differences).
template <typename T>
Vector3<T> rotvec_from_quat_canonical(const Quaternion<T>& q) {
  return so3::log_quat(canonical(q));
}

/// from_mrp: scipy's vector part is 2 p / (1 + |p|^2), along p, so |p| > 1
/// (the shadow set) gives w < 0; core's quat_from_mrp is canonical.
template <typename T>
Quaternion<T> quat_from_mrp(const Vector3<T>& p) {
  Quaternion<T> q = rotkit::quat_from_mrp(p);
  if (q.vec().dot(p) < T(0)) q.coeffs() = -q.coeffs();
  return q;
}

/// as_mrp: the MRP of the angle <= pi (core's mrp_from_quat); at exactly pi
/// (w == 0) p and -p both have |p| = 1 and scipy keeps the stored sign
/// v / (1 + 0). Only the sign of w is tested (scipy's rule), by a select and
/// an exact multiplication by +-1: for w != 0 this is core's canonical
/// v / (1 + w) bit for bit, and the batch loop has no branch to mispredict.
template <typename T>
Vector3<T> mrp_from_quat(const Quaternion<T>& q) {
  const T sign = q.w() < T(0) ? T(-1) : T(1);
  return Vector3<T>(sign * q.vec()) / (T(1) + sign * q.w());
}

/// Shepperd's method with scipy's sign: the largest of (R00, R11, R22, tr R)
/// (first maximum on ties) picks the component computed first, and that
/// component is positive; q / |q| (core's batch kernel on one matrix).
/// Precondition: m orthogonal with det +1 (no check).
inline Eigen::Quaterniond quat_from_rotation_matrix(const Eigen::Matrix3d& m) {
  Eigen::Quaterniond q;
  detail::quats_from_matrices(m.data(), 1, detail::MatrixLayout::column_major, detail::QuatSign::pivot_positive,
                              q.coeffs().data());
  return q;
}

/// scipy's from_matrix on n row-major 3x3 matrices into n scalar-last
/// quaternions `xyzw` (scipy's storage), sign as quat_from_rotation_matrix:
///  - a determinant <= 0 is refused: the index of the first such matrix is
///    returned (scipy raises "Non-positive determinant ... index i");
///  - a matrix whose Gramian M M^T is not the identity within
///    np.isclose(atol=1e-12) (|G_ab - I_ab| <= 1e-12 + 1e-5 |I_ab|) is
///    replaced by its closest rotation U V^T (orthogonal Procrustes, core's
///    closest_rotation), then converted;
///  - NaN/Inf entries give four NaNs (no error, as scipy).
/// assume_valid skips both tests (scipy's assume_valid). Returns -1 when every
/// matrix was converted. One pass of core's (AVX2 where available) kernel;
/// the fallback touches only the flagged matrices.
std::ptrdiff_t quats_from_matrices(const double* row_major, std::size_t n, double* xyzw, bool assume_valid);

}  // namespace scipy_convention
}  // namespace rotkit
