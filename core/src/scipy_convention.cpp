#include "rotkit/core/scipy_convention.h"

#include <cstdint>
#include <memory>
#include <string>

#include "rotkit/core/error.h"
#include "rotkit/core/euler.h"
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

namespace {

template <int K, bool Intrinsic>
void quats_from_euler_loop(const double* __restrict angles, std::size_t n, const int* axes, double scale,
                           double* __restrict xyzw) {
  int ax[3] = {0, 0, 0};
  for (int j = 0; j < K; ++j) ax[j] = axes[j];
  for (std::size_t i = 0; i < n; ++i) {
    const double* a = angles + K * i;
    Eigen::Quaterniond q = axis_quat(ax[0], a[0] * scale);
    for (int j = 1; j < K; ++j) {
      const Eigen::Quaterniond e = axis_quat(ax[j], a[j] * scale);
      q = Intrinsic ? Eigen::Quaterniond(compose(q, e)) : Eigen::Quaterniond(compose(e, q));
    }
    write_xyzw(xyzw + 4 * i, q);
  }
}

}  // namespace

void quats_from_euler(const double* angles, std::size_t n, const int* axes, int k, bool intrinsic, double scale,
                      double* xyzw) {
  switch (k * 2 + (intrinsic ? 1 : 0)) {
    case 2: return quats_from_euler_loop<1, false>(angles, n, axes, scale, xyzw);
    case 3: return quats_from_euler_loop<1, true>(angles, n, axes, scale, xyzw);
    case 4: return quats_from_euler_loop<2, false>(angles, n, axes, scale, xyzw);
    case 5: return quats_from_euler_loop<2, true>(angles, n, axes, scale, xyzw);
    case 6: return quats_from_euler_loop<3, false>(angles, n, axes, scale, xyzw);
    case 7: return quats_from_euler_loop<3, true>(angles, n, axes, scale, xyzw);
    default: throw InvalidInput("quats_from_euler: 1 to 3 axes, got " + std::to_string(k));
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
