// rows.h: the means over a caller's buffer of quaternion rows.
#include "rotkit/average/rows.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "rotkit/core/convert.h"
#include "rotkit/core/detail/residual_kernels.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace average {

namespace detail {

Samples samples_of_rows(const QuaternionRows& rows) {
  Samples out(rows.count);
  for (std::size_t i = 0; i < rows.count; ++i) out[i] = quat_from_buffer(rows.data + 4 * i, rows.order);
  return out;
}

MeanResult from_permuted_rows(MeanResult r) {
  // a = (1, 0, 1, 0) / sqrt 2 and b = (0, 1, 0, 1) / sqrt 2, Eigen's
  // constructor order (w, x, y, z): p = a conj(q) b for every quaternion q
  // whose w, x, y, z are read as x, y, z, w.
  const double c = std::sqrt(0.5);
  const Eigen::Quaterniond a(c, 0, c, 0), b(0, c, 0, c);
  r.rotation = canonical(Eigen::Quaterniond(b * r.rotation.conjugate() * a));
  const Eigen::Matrix3d m = matrix_from_quat(r.rotation).transpose() * matrix_from_quat(b);
  r.scatter_covariance = m * r.scatter_covariance * m.transpose();
  if (r.mean_covariance.allFinite()) r.mean_covariance = m * r.mean_covariance * m.transpose();
  if (r.inlier_scatter_covariance.allFinite()) {
    r.inlier_scatter_covariance = m * r.inlier_scatter_covariance * m.transpose();
  }
  return r;
}

}  // namespace detail

std::vector<double> residual_angles_of_rows(const QuaternionRows& rows, const Eigen::Quaterniond& rotation,
                                            const Eigen::Quaterniond* span_rotation) {
  std::vector<double> out(rows.count);
  Samples copy;
  const Eigen::Quaterniond* samples = reinterpret_cast<const Eigen::Quaterniond*>(rows.data);
  Eigen::Quaterniond m = canonical(span_rotation ? *span_rotation : rotation);
  if (!detail::readable_in_place(rows.data)) {
    copy = detail::samples_of_rows(rows);  // in the right order: no permutation
    samples = copy.data();
  } else if (rows.order == QuatOrder::wxyz && !span_rotation) {
    // The rotation of the permuted rows: mean(p) = a conj(mean(q)) b (from_permuted_rows).
    const double c = std::sqrt(0.5);
    const Eigen::Quaterniond a(c, 0, c, 0), b(0, c, 0, c);
    m = canonical(Eigen::Quaterniond(a * m.conjugate() * b));
  }
  const Eigen::Quaterniond m_conj = m.conjugate();
  // In chunks, as the statistics pass (detail::pass_residual's kernel and clamp).
  constexpr std::size_t kChunk = 256;
  double rotvecs[3 * kChunk];
  for (std::size_t first = 0; first < rows.count; first += kChunk) {
    const std::size_t len = std::min(kChunk, rows.count - first);
    rotkit::detail::residual_rotvecs(m_conj, samples + first, len, rotvecs, out.data() + first);
  }
  constexpr double kPi = 3.141592653589793;  // the pass clamps at fl(pi) too
  for (double& theta : out) theta = std::min(theta, kPi);
  return out;
}

MeanResult run_on_rows(const MeanMethod& method, const QuaternionRows& rows, const Weights& weights,
                       const MeanMethodOptions& options, Eigen::Quaterniond* span_rotation) {
  return mean_of_rows(rows, [&](SampleSpan s) -> MeanResult {
    if (method.robust()) {
      RobustMeanOptions robust = options;
      robust.loss.kind = method.loss;  // the entry's loss, as method.run
      return method.uses_ceres ? robust_mean_ceres(s, weights, robust) : robust_mean(s, weights, robust);
    }
    const std::string name = method.name;
    if (name == "chordal") return chordal_mean(s, weights, options);
    if (name == "quat-eigen") return quaternion_eigen_mean(s, weights, options);
    if (name == "karcher") return karcher_mean(s, weights, options);
    if (name == "l1") return l1_median(s, weights, options);
    if (name == "nlerp") return nlerp_mean(s, weights, options);
    throw InvalidInput("run_on_rows: no in-place form of the mean '" + name + "'");
  }, span_rotation);
}

}  // namespace average
}  // namespace rotkit
