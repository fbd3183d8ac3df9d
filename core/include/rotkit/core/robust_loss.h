// Robust losses: the one vocabulary shared by rotkit::average (robust means),
// rotkit::estimate (robust fits, RANSAC refinement) and rotkit::graph.
//
// Convention (Ceres' ceres::LossFunction, so that the same loss means the same
// cost in every solver): with s = |r|^2 the squared norm of a residual, the
// cost of one residual is (1/2) rho(s), with rho(s) = s + O(s^2) for s << c^2,
// where c = `scale` is in the units of the residual norm (radians for angles,
// data units for points). Equivalently, per residual norm r, the cost is
//   none           r^2/2
//   huber          r^2/2 for r <= c,  c r - c^2/2 beyond          (convex)
//   soft_l1        c^2 (sqrt(1 + r^2/c^2) - 1)                    (convex)
//   cauchy         c^2/2 log(1 + r^2/c^2)
//   arctan         c^2/2 atan(r^2/c^2)
//   geman_mcclure  (r^2/2) c^2 / (c^2 + r^2)
//   tukey          c^2/6 (1 - (1 - r^2/c^2)^3) for r <= c, c^2/6 beyond
//   tls            min(r^2, c^2)/2       (truncated least squares)
// (Black and Rangarajan, IJCV 1996; Yang, Antonante, Tzoumas, Carlone, RA-L
// 2020, Table I). The IRLS weight of a residual is rho'(s) (weight()), the
// same for a mean's angle residuals and a fit's point residuals: minimizing
// sum (1/2) rho(|r_i|^2) by reweighted least squares weighs r_i by rho'(|r_i|^2).
//
// Note on arctan: Ceres' ArctanLoss(a) is rho(s) = a atan(s / a) with `a` in
// the units of s; rotkit's scale is a residual norm as for every other loss,
// so arctan:c is ceres::ArctanLoss(c^2).
#pragma once

#include <string>
#include <string_view>

namespace rotkit {

enum class LossKind { none, huber, soft_l1, cauchy, arctan, geman_mcclure, tukey, truncated_least_squares };

/// Every kind, in the order of the table above.
inline constexpr LossKind kAllLossKinds[] = {LossKind::none,   LossKind::huber,         LossKind::soft_l1,
                                             LossKind::cauchy, LossKind::arctan,        LossKind::geman_mcclure,
                                             LossKind::tukey,  LossKind::truncated_least_squares};

struct RobustLoss {
  LossKind kind = LossKind::none;
  /// c, in the units of the residual norm; finite and > 0 (ignored for none).
  double scale = 1.0;

  /// rho(s), rho'(s), rho''(s) at s = |r|^2 >= 0 (s = +inf gives the limits),
  /// exactly as ceres::LossFunction::Evaluate.
  void evaluate(double s, double rho[3]) const;
  /// rho(s): twice the cost of a residual of squared norm s.
  double rho(double s) const;
  /// rho'(s) in [0, 1]: the IRLS weight of a residual of squared norm s.
  double weight(double s) const;
  /// Is rho(r^2) convex in r (none, huber, soft_l1)? A convex loss has one
  /// minimum; the others (redescending) may have several.
  bool convex() const;
  bool robust() const { return kind != LossKind::none; }
};

/// The canonical name: "none", "huber", "soft_l1", "cauchy", "arctan",
/// "geman-mcclure", "tukey", "tls".
const char* to_string(LossKind kind);
/// "NAME:SCALE" with the scale printed to round-trip ("none" alone).
std::string to_string(const RobustLoss& loss);

/// A loss name: the canonical names above, with '-' and '_' interchangeable,
/// and the aliases "geman_mcclure", "gm", "truncated", "truncated_least_squares";
/// case-sensitive. Throws InvalidInput naming the accepted names.
LossKind parse_loss_kind(std::string_view name);

/// Parses "NAME" or "NAME:SCALE" ("none" takes no scale). NAME alone takes
/// `default_scale`; a scale must be a whole finite number > 0. Throws
/// InvalidInput saying what is wrong with the text.
RobustLoss parse_robust_loss(std::string_view text, double default_scale);
/// As above, but a robust NAME needs its SCALE.
RobustLoss parse_robust_loss(std::string_view text);

/// Throws InvalidInput ("<where>: loss scale ...") unless the scale of a
/// robust loss is finite and > 0.
void check_robust_loss(const RobustLoss& loss, const char* where);

/// The accepted syntax, for help texts: "none, huber[:S], soft_l1[:S], ...".
const char* robust_loss_syntax();

}  // namespace rotkit
