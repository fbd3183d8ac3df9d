// The residuals of rotation fitting, written once as templates over the
// core's scalar-generic functions so that Ceres differentiates them
// automatically (ceres::AutoDiffCostFunction) and they evaluate on double.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/convert.h"
#include "rotkit/core/types.h"

namespace rotkit {
namespace estimate {

/// r = sqrt(w) (target - (R(q) source + t)), 3 residuals.
/// Parameter blocks: q as a unit quaternion in Eigen's memory order
/// (x, y, z, w) — the layout of rotkit::SO3Manifold and of Ceres'
/// EigenQuaternionManifold — and t (3). For unit directions pass normalized
/// vectors and hold t constant at zero.
struct AlignmentResidual {
  AlignmentResidual(const Eigen::Vector3d& source, const Eigen::Vector3d& target, double weight)
      : source_(source), target_(target), sqrt_weight_(std::sqrt(weight)) {}

  template <typename T>
  bool operator()(const T* q_xyzw, const T* translation, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q(q_xyzw);
    const Eigen::Map<const Vector3<T>> t(translation);
    const Vector3<T> predicted = rotate(Quaternion<T>(q), Vector3<T>(source_.cast<T>())) + t;
    Eigen::Map<Vector3<T>> r(residual);
    r = T(sqrt_weight_) * (target_.cast<T>() - predicted);
    return true;
  }

 private:
  Eigen::Vector3d source_, target_;
  double sqrt_weight_;
};

}  // namespace estimate
}  // namespace rotkit
