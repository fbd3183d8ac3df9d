// Internal to rotkit::graph: the Ceres residual of one edge (ceres_refine.cpp;
// the tests compare its analytic Jacobian with automatic differentiation).
//
// Parameter blocks: the unit quaternions of views i and j in Eigen's memory
// order (x, y, z, w), on rotkit::SO3Manifold (right perturbation q exp(d)).
// Residual: e = U log(R_ij^T R_i^T R_j), U the upper Cholesky factor of the
// edge's information (U^T U = information, so |e|^2 = r^T information r).
// Tangent Jacobians (tangent.h): with E = R_ij^T R_i^T R_j and r = log(E),
//   de/dd_j = U J_r^-1(r),   de/dd_i = -U J_r^-1(r) R_j^T R_i.
// Ceres asks for the Jacobian with respect to the 4 ambient coordinates and
// multiplies it by SO3Manifold::PlusJacobian P(q); we return J_tangent M(q)
// with M = SO3Manifold::MinusJacobian, since M P = I, so Ceres' product is
// exactly J_tangent (no 4-dimensional chain rule through the quaternion).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/so3.h"

namespace rotkit {
namespace graph {
namespace detail {

/// M(q) = d/dy Log(q^-1 y) at y = q: 2 [w I - hat(v), -v], columns (x, y, z, w).
inline Eigen::Matrix<double, 3, 4> quaternion_minus_jacobian(const Eigen::Quaterniond& q) {
  Eigen::Matrix<double, 3, 4> m;
  m.leftCols<3>() = 2.0 * (q.w() * Eigen::Matrix3d::Identity() - so3::hat(Eigen::Vector3d(q.vec())));
  m.col(3) = -2.0 * q.vec();
  return m;
}

/// The upper Cholesky factor U of a symmetric positive definite information.
inline Eigen::Matrix3d information_sqrt(const Eigen::Matrix3d& information) {
  return Eigen::LLT<Eigen::Matrix3d>(information).matrixU();
}

class GeodesicEdgeCost final : public ceres::SizedCostFunction<3, 4, 4> {
 public:
  GeodesicEdgeCost(const Eigen::Matrix3d& R_ij, const Eigen::Matrix3d& sqrt_information)
      : R_ij_transpose_(R_ij.transpose()), sqrt_information_(sqrt_information) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::Quaterniond> q_i(parameters[0]);
    const Eigen::Map<const Eigen::Quaterniond> q_j(parameters[1]);
    const Eigen::Matrix3d R_i = q_i.normalized().toRotationMatrix();
    const Eigen::Matrix3d R_j = q_j.normalized().toRotationMatrix();
    const Eigen::Vector3d r = so3::log(Eigen::Matrix3d(R_ij_transpose_ * R_i.transpose() * R_j));
    Eigen::Map<Eigen::Vector3d> e(residuals);
    e = sqrt_information_ * r;
    if (jacobians == nullptr) return true;
    const Eigen::Matrix3d UJ = sqrt_information_ * so3::right_jacobian_inverse(r);
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> J(jacobians[0]);
      J = -UJ * (R_j.transpose() * R_i) * quaternion_minus_jacobian(Eigen::Quaterniond(q_i));
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> J(jacobians[1]);
      J = UJ * quaternion_minus_jacobian(Eigen::Quaterniond(q_j));
    }
    return true;
  }

 private:
  Eigen::Matrix3d R_ij_transpose_;
  Eigen::Matrix3d sqrt_information_;
};

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
