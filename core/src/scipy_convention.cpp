#include "rotkit/core/scipy_convention.h"

#include <cstdint>
#include <memory>

#include "rotkit/core/projection.h"

namespace rotkit {
namespace scipy_convention {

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
