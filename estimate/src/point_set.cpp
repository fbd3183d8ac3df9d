// Kabsch, Horn and Umeyama on weighted point sets (target = c R source + t).
#include "rotkit/estimate/point_set.h"

#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "fit_detail.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {

namespace {

const char* degenerate_reason(bool translation) {
  return translation ? "fewer than 3 non-collinear points: the rotation is not unique"
                     : "fewer than 2 non-parallel vectors: the rotation is not unique";
}

// The common shape of the three point fits: moments, rotation, translation,
// statistics.
template <typename Solve>
FitResult point_fit(PointsView source, PointsView target, const FitOptions& options,
                    const char* method, bool with_scale, Solve solve) {
  detail::check_inputs(source, target, options.weights, method);
  detail::check_fit_options(options, method);
  const detail::Moments m = detail::accumulate(source, target, options.weights, options.estimate_translation);
  FitResult result;
  result.method = method;
  const detail::Geometry geometry{&source, &target, false, options.estimate_translation, &options.weights};
  solve(m, geometry, &result);
  if (with_scale) result.has_scale = true;
  if (options.estimate_translation) {
    result.has_translation = true;
    // Umeyama Eq. (41): t = mean_t - c R mean_s.
    result.translation = m.mean_target - result.scale * result.rotation * m.mean_source;
  }
  const int parameters = 3 + (options.estimate_translation ? 3 : 0) + (with_scale ? 1 : 0);
  detail::point_statistics(source, target, options.weights, m, parameters, &result);
  return result;
}

}  // namespace

FitResult kabsch(PointsView source, PointsView target, const FitOptions& options) {
  return point_fit(source, target, options, "kabsch", false, [&](const detail::Moments& m, const detail::Geometry& g, FitResult* r) {
    const detail::SvdFactors f = detail::cross_svd(m.cross);
    detail::set_conditioning(f.s, f.d, m, options, degenerate_reason(options.estimate_translation), r, &g);
    // R = U diag(1, 1, d) V^T maximizes tr(R^T B) over rotations (Kabsch 1978).
    const Eigen::Matrix3d r_mat = f.u * Eigen::Vector3d(1.0, 1.0, f.d).asDiagonal() * f.v.transpose();
    detail::set_rotation(r_mat, r);
  });
}

FitResult horn(PointsView source, PointsView target, const FitOptions& options) {
  return point_fit(source, target, options, "horn", false, [&](const detail::Moments& m, const detail::Geometry& g, FitResult* r) {
    detail::set_conditioning(detail::fast_singular_values(m.cross), m.cross.determinant(), m, options,
                             degenerate_reason(options.estimate_translation), r, &g);
    // Horn's N (Sec. 4.A) is Davenport's K of B = M^T (M = sum s t^T): the
    // eigenvector of its largest eigenvalue is q = (w, x, y, z). Horn solves
    // the quartic; a symmetric eigensolver is as exact and simpler.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(detail::davenport_matrix(m.cross));
    const Eigen::Vector4d q = eig.eigenvectors().col(3);
    detail::set_rotation(Eigen::Quaterniond(q(0), q(1), q(2), q(3)), r);
    r->iterations = 0;
  });
}

FitResult umeyama(PointsView source, PointsView target, const FitOptions& options) {
  return point_fit(source, target, options, "umeyama", true, [&](const detail::Moments& m, const detail::Geometry& g, FitResult* r) {
    // Sigma_xy = B / W (Eq. 38) = U D V^T; S = diag(1, 1, d) (Eqs. 39, 43).
    const detail::SvdFactors f = detail::cross_svd(m.cross);
    detail::set_conditioning(f.s, f.d, m, options, degenerate_reason(options.estimate_translation), r, &g);
    const Eigen::Vector3d s_diag(1.0, 1.0, f.d);
    detail::set_rotation(Eigen::Matrix3d(f.u * s_diag.asDiagonal() * f.v.transpose()), r);  // Eq. (40)
    // Eq. (42): c = tr(D S) / sigma_s^2; the 1/W of Sigma_xy and sigma_s^2 cancel.
    // In m's normalized units that is the scale between the normalized sets;
    // the data's c is target_scale / source_scale times it.
    r->scale = f.s.dot(s_diag) / m.source_scatter.trace() * (m.target_scale / m.source_scale);
    if (!(std::isfinite(r->scale) && r->scale > 0.0)) {
      // Kabsch's rotation exists, but c (e.g. 1e600 for sets at 1e-300 and
      // 1e300) is not a double: say so rather than return inf / 0 and a NaN t.
      throw InvalidInput("umeyama: the scale between the point sets is outside double's range (target spread " +
                         format_number(m.target_scale) + " vs source " + format_number(m.source_scale) + ")");
    }
  });
}

}  // namespace estimate
}  // namespace rotkit
