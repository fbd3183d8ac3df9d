// rotkit's robust losses (robust_loss.h) as ceres::LossFunction (target
// rotkit::core_ceres), so that a Ceres solve and an IRLS loop of rotkit use the
// same rho: one definition, RobustLoss::evaluate, for every kind. For huber,
// cauchy, tukey and soft_l1 it equals Ceres' own HuberLoss(c), CauchyLoss(c),
// TukeyLoss(c), SoftLOneLoss(c); arctan:c is ArctanLoss(c^2) (the scale is a
// residual norm, see robust_loss.h); geman-mcclure and tls have no Ceres
// counterpart.
#pragma once

#include <memory>

#include <ceres/loss_function.h>

#include "rotkit/core/robust_loss.h"

namespace rotkit {

class CeresRobustLoss final : public ceres::LossFunction {
 public:
  explicit CeresRobustLoss(const RobustLoss& loss) : loss_(loss) {}
  void Evaluate(double s, double rho[3]) const override { loss_.evaluate(s, rho); }

 private:
  RobustLoss loss_;
};

/// The Ceres loss for `loss`, or nullptr for LossKind::none (Ceres' plain
/// squared loss). Pass `.release()` to AddResidualBlock, which takes
/// ownership by default. Checks the scale (check_robust_loss).
inline std::unique_ptr<ceres::LossFunction> make_ceres_loss(const RobustLoss& loss) {
  check_robust_loss(loss, "ceres loss");
  if (loss.kind == LossKind::none) return nullptr;
  return std::make_unique<CeresRobustLoss>(loss);
}

}  // namespace rotkit
