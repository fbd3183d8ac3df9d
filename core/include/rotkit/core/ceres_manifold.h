// rotkit's SO(3) manifold for Ceres (target rotkit::core_ceres).
//
// Parameter block: a unit quaternion in Eigen's memory order (x, y, z, w), so
// that Eigen::Map<Eigen::Quaterniond> reads it directly.
// Tangent: the right perturbation of docs/conventions.md, full angle:
//   Plus(q, d)  = q * Exp(d)
//   Minus(p, q) = Log(q^-1 p)  with the angle in [0, 2 pi]: the chart of the
//                 double cover S^3, so that Plus(q, Minus(p, q)) == p holds
//                 for every unit p (Ceres' invariant), not only up to sign
//                 (p == -q gives (2 pi, 0, 0)). For p in q's hemisphere it
//                 equals so3::minus (angle <= pi).
// Relation to Ceres' own manifolds (Ceres 2.1, manifold.h): QuaternionManifold
// (w, x, y, z) and EigenQuaternionManifold (x, y, z, w) both use
//   Plus(q, d_c) = [cos|d_c|, sin|d_c| d_c/|d_c|] * q,
// a left perturbation with a half-angle tangent. The two tangents relate by
//   d_right = 2 R(q)^T d_c,  so covariances by  C_right = 4 R^T C_c R.
// Passes ceres/manifold_test_utils.h's EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD.
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/so3.h"

namespace rotkit {

class SO3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Eigen::Map<const Eigen::Quaterniond> q(x);
    const Eigen::Map<const Eigen::Vector3d> d(delta);
    Eigen::Map<Eigen::Quaterniond> out(x_plus_delta);
    out = q * so3::exp_quat(Eigen::Vector3d(d));
    return true;
  }

  /// d/dd (q * Exp(d)) at d = 0, rows in (x, y, z, w) order:
  /// 0.5 [w I + hat(v); -v^T] for q = (w, v).
  bool PlusJacobian(const double* x, double* jacobian) const override {
    const Eigen::Map<const Eigen::Quaterniond> q(x);
    Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> j(jacobian);
    j.topRows<3>() = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + so3::hat(Eigen::Vector3d(q.vec())));
    j.row(3) = -0.5 * q.vec().transpose();
    return true;
  }

  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const Eigen::Map<const Eigen::Quaterniond> p(y);
    const Eigen::Map<const Eigen::Quaterniond> q(x);
    const Eigen::Quaterniond d = q.conjugate() * p;
    Eigen::Map<Eigen::Vector3d> out(y_minus_x);
    const double s = d.vec().norm();
    if (d.w() >= 0) {
      out = so3::log_quat(d);
    } else if (s > 0) {
      // Angle in (pi, 2 pi): keep the sign of d instead of folding it.
      out = d.vec() * (2.0 * std::atan2(s, d.w()) / s);
    } else {
      // p == -q: every delta of norm 2 pi reaches it (Exp(2 pi n) = -1);
      // pick x so that Plus(q, Minus(p, q)) == p holds here too.
      out = Eigen::Vector3d(2.0 * pi<double>(), 0.0, 0.0);
    }
    return true;
  }

  /// d/dy Log(x^-1 y) at y = x: 2 [w I - hat(v), -v] for x = (w, v), columns
  /// in (x, y, z, w) order. It is 4 * PlusJacobian^T, its left inverse.
  bool MinusJacobian(const double* x, double* jacobian) const override {
    const Eigen::Map<const Eigen::Quaterniond> q(x);
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> j(jacobian);
    j.leftCols<3>() = 2.0 * (q.w() * Eigen::Matrix3d::Identity() - so3::hat(Eigen::Vector3d(q.vec())));
    j.col(3) = -2.0 * q.vec();
    return true;
  }
};

}  // namespace rotkit
