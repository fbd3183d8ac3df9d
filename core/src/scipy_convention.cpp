#include "rotkit/core/scipy_convention.h"

#include <cstdint>
#include <memory>

#include "rotkit/core/projection.h"

namespace rotkit {
namespace scipy_convention {

namespace {

// One loop per flag pair, the flags as template arguments: with them tested
// per row (the Python binding's first version) GCC 12 kept canonical()'s
// selects out of the vectorized body, 7.4 ns against 2.7 per quaternion.
template <bool Canonical, bool ScalarFirst>
void quats_to_rows_loop(const double* in, std::size_t n, double* out) {
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Quaterniond q = quat_from_xyzw(in + 4 * i);
    if (Canonical) q = canonical(q);
    double* o = out + 4 * i;
    if (ScalarFirst) {
      o[0] = q.w();
      o[1] = q.x();
      o[2] = q.y();
      o[3] = q.z();
    } else {
      write_xyzw(o, q);
    }
  }
}

}  // namespace

void quats_to_rows(const double* xyzw, std::size_t n, double* out, bool canonical, bool scalar_first) {
  if (canonical) {
    scalar_first ? quats_to_rows_loop<true, true>(xyzw, n, out) : quats_to_rows_loop<true, false>(xyzw, n, out);
  } else {
    scalar_first ? quats_to_rows_loop<false, true>(xyzw, n, out) : quats_to_rows_loop<false, false>(xyzw, n, out);
  }
}

void mrps_from_quats(const double* xyzw, std::size_t n, double* mrp) {
  // __restrict: without it the stores into `mrp` may alias the next row's
  // reads and GCC 12 keeps the loop scalar (9.7 ns per row against 2.3).
  const double* __restrict in = xyzw;
  double* __restrict out = mrp;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = mrp_from_quat(quat_from_xyzw(in + 4 * i));
    out[3 * i] = p[0];
    out[3 * i + 1] = p[1];
    out[3 * i + 2] = p[2];
  }
}

std::ptrdiff_t quats_from_matrices(const double* row_major, std::size_t n, double* xyzw, bool assume_valid) {
  using detail::MatrixLayout;
  using detail::QuatSign;
  using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  if (assume_valid) {
    detail::quats_from_matrices(row_major, n, MatrixLayout::row_major, QuatSign::pivot_positive, xyzw);
    return -1;
  }
  // np.isclose(M M^T, I, atol=1e-12): |G_ab - I_ab| <= 1e-12 + 1e-5 |I_ab|.
  const detail::GramTolerance tolerance{1e-12 + 1e-5, 1e-12};
  std::unique_ptr<std::uint8_t[]> status(new std::uint8_t[n == 0 ? 1 : n]);
  const std::size_t first = detail::quats_from_matrices(row_major, n, MatrixLayout::row_major,
                                                        QuatSign::pivot_positive, xyzw, &tolerance, status.get());
  for (std::size_t i = first; i < n; ++i) {
    if (status[i] == detail::kMatrixOk) continue;
    if (status[i] & detail::kNonPositiveDeterminant) return static_cast<std::ptrdiff_t>(i);
    const Eigen::Matrix3d r = Eigen::Map<const RowMat>(row_major + 9 * i);
    if (!r.allFinite()) continue;  // left as the pass made it: four NaNs
    const Eigen::Matrix3d projected = closest_rotation(r);
    detail::quats_from_matrices(projected.data(), 1, MatrixLayout::column_major, QuatSign::pivot_positive,
                                xyzw + 4 * i);
  }
  return -1;
}

}  // namespace scipy_convention
}  // namespace rotkit
