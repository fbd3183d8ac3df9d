#include "rotkit/estimate/vector_alignment.h"

#include <cmath>

#include <Eigen/Dense>

#include "fit_detail.h"
#include "rotkit/core/error.h"
#include "rotkit/core/scipy_convention.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace estimate {

namespace {
using Vec = Eigen::Vector3d;
using Mat = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

double residual_sum(const double* a, const double* b, const double* w, std::size_t n, const Mat& c,
                    std::size_t skip) {
  double ssd = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i == skip) continue;
    ssd += w[i] * (Vec(a + 3 * i) - c * Vec(b + 3 * i)).squaredNorm();
  }
  return ssd;
}
}  // namespace

VectorAlignment align_vectors_svd(const double* a, const double* b, const double* w, std::size_t n) {
  if (n == 0) throw InvalidInput("align_vectors: no vector pairs");
  Mat big_b = Mat::Zero();
  double weight_sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    big_b.noalias() += (w[i] * Vec(a + 3 * i)) * Vec(b + 3 * i).transpose();
    weight_sum += w[i];
  }
  const detail::SvdFactors f = detail::cross_svd(big_b);
  Vec s = f.s;
  s[2] *= f.d;
  Mat c = f.u * Vec(1.0, 1.0, f.d).asDiagonal() * f.v.transpose();
  VectorAlignment result;
  result.poorly_defined = s[1] + s[2] < 1e-16 * s[0];
  // One Newton step on SO(3): at the optimum S = C^T B is symmetric; C exp(d)
  // with ((tr S) I - sym S) d = vee(S - S^T) cancels skew(S) to first order
  // (d/dd skew(exp(-d) S) = -[((tr S) I - S) d]_x / 2 for symmetric S).
  // (tr S) I - S has eigenvalues s_i + s_j >= s1 + s2, so the step is taken
  // only for a well-defined problem and as a correction (|d| < 1e-6 rad), never a jump.
  if (!result.poorly_defined) {
    const Mat sm = c.transpose() * big_b;
    const Vec skew_part(sm(2, 1) - sm(1, 2), sm(0, 2) - sm(2, 0), sm(1, 0) - sm(0, 1));
    const Mat hessian = sm.trace() * Mat::Identity() - 0.5 * (sm + sm.transpose());
    const Vec d = hessian.partialPivLu().solve(skew_part);
    if (d.allFinite() && d.norm() < 1e-6) c = c * so3::exp(d);
  }
  result.rssd = std::sqrt(residual_sum(a, b, w, n, c, n));
  const double zeta = (s[0] + s[1]) * (s[1] + s[2]) * (s[2] + s[0]);
  const double kappa = s[0] * s[1] + s[1] * s[2] + s[2] * s[0];
  result.sensitivity =
      (weight_sum / static_cast<double>(n)) / zeta * (kappa * Mat::Identity() + big_b * big_b.transpose());
  result.rotation = scipy_convention::quat_from_rotation_matrix(c);
  return result;
}

VectorAlignment align_vectors_primary(const double* a, const double* b, const double* w, std::size_t n,
                                      std::size_t primary, bool drop_primary_from_rssd) {
  if (primary >= n) throw InvalidInput("align_vectors: the primary pair's index is out of range");
  Vec a_pri(a + 3 * primary), b_pri(b + 3 * primary);
  const double a_norm = a_pri.norm(), b_norm = b_pri.norm();
  if (a_norm == 0 || b_norm == 0) throw InvalidInput("Cannot align zero length primary vectors");
  a_pri /= a_norm;
  b_pri /= b_norm;
  // Half-angle trig of the atan2 angle keeps full precision at 0 and pi.
  const Vec cross = b_pri.cross(a_pri);
  const double cross_norm = cross.norm();
  const double theta = std::atan2(cross_norm, a_pri.dot(b_pri));
  Vec axis;
  if (cross_norm == 0 && theta > 1) {
    int i = 0;
    for (int k = 1; k < 3; ++k) {
      if (std::abs(a_pri[k]) < std::abs(a_pri[i])) i = k;
    }
    axis = Vec::Zero();
    axis[(i + 2) % 3] = a_pri[(i + 1) % 3];
    axis[(i + 1) % 3] = -a_pri[(i + 2) % 3];
    axis.normalize();
  } else if (cross_norm == 0) {
    axis = Vec::UnitX();  // theta == 0: any axis, sin(theta/2) = 0
  } else {
    axis = cross / cross_norm;
  }
  const double sh = std::sin(0.5 * theta);
  const Quat q_pri(std::cos(0.5 * theta), sh * axis.x(), sh * axis.y(), sh * axis.z());
  Quat q_opt = q_pri;
  if (n > 1) {
    const Mat r_pri = q_pri.toRotationMatrix();
    double sin_sum = 0, cos_sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (i == primary) continue;
      const Vec ai(a + 3 * i);
      const Vec ci = r_pri * Vec(b + 3 * i);
      sin_sum += w[i] * ci.cross(ai).dot(a_pri);
      cos_sum += w[i] * (ci.dot(ai) - ci.dot(a_pri) * ai.dot(a_pri));
    }
    const double phi = std::atan2(sin_sum, cos_sum);
    q_opt = scipy_convention::quat_from_rotvec(Vec(phi * a_pri)) * q_pri;
  }
  VectorAlignment result;
  result.rotation = q_opt;
  result.rssd = std::sqrt(residual_sum(a, b, w, n, q_opt.toRotationMatrix(), drop_primary_from_rssd ? primary : n));
  return result;
}

}  // namespace estimate
}  // namespace rotkit
