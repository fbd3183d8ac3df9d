#include "rotkit/bench/statistics.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "rotkit/core/error.h"

namespace rotkit {
namespace bench {

double quantile(std::vector<double> values, double q) {
  if (values.empty()) throw InvalidInput("quantile of an empty set");
  if (!(q >= 0 && q <= 1)) throw InvalidInput("quantile: q = " + format_number(q) + " is outside [0, 1]");
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1) * q;
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

ErrorStats summarize_errors(const std::vector<double>& errors_rad) {
  if (errors_rad.empty()) throw InvalidInput("error statistics of an empty set");
  ErrorStats s;
  s.count = errors_rad.size();
  double sum = 0, sum_sq = 0;
  for (std::size_t i = 0; i < errors_rad.size(); ++i) {
    const double e = errors_rad[i];
    if (!std::isfinite(e)) throw InvalidInput("error " + std::to_string(i) + " is not finite");
    sum += e;
    sum_sq += e * e;
    s.max = std::max(s.max, e);
  }
  const double n = static_cast<double>(s.count);
  s.mean = sum / n;
  s.rms = std::sqrt(sum_sq / n);
  s.median = quantile(errors_rad, 0.5);
  s.p95 = quantile(errors_rad, 0.95);
  return s;
}

double averaging_gaussian_limit_rad(double sigma_rad, std::size_t n) {
  if (n == 0) throw InvalidInput("averaging limit of zero samples");
  return std::sqrt(3.0) * sigma_rad / std::sqrt(static_cast<double>(n));
}

double averaging_student_limit_rad(double sigma_rad, std::size_t n, double dof) {
  if (n == 0) throw InvalidInput("averaging limit of zero samples");
  if (!(dof > 0)) throw InvalidInput("Student t: degrees of freedom must be > 0");
  const double p = 3.0;
  const double information_factor = (dof + p) / (dof + p + 2.0);
  return std::sqrt(3.0 / information_factor) * sigma_rad / std::sqrt(static_cast<double>(n));
}

double point_set_crb_rad(const Eigen::Matrix3Xd& source, double noise_sigma, bool translation) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  if (translation && source.cols() > 0) centre = source.rowwise().mean();
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < source.cols(); ++i) {
    const Eigen::Vector3d c = source.col(i) - centre;
    h += c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(h);
  const Eigen::Vector3d lambda = eig.eigenvalues();
  if (!(lambda(0) > 1e-12 * std::max(1.0, lambda(2)))) {
    throw DegenerateInput("point-set Cramer-Rao bound: the points are collinear (information is singular)");
  }
  return noise_sigma * std::sqrt((1.0 / lambda.array()).sum());
}

double wahba_quest_limit_rad(const Eigen::Matrix3Xd& source_directions, const std::vector<double>& sigmas_rad) {
  if (static_cast<std::size_t>(source_directions.cols()) != sigmas_rad.size()) {
    throw InvalidInput("QUEST limit: " + std::to_string(sigmas_rad.size()) + " sigmas for " +
                       std::to_string(source_directions.cols()) + " directions");
  }
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < source_directions.cols(); ++i) {
    const Eigen::Vector3d s = source_directions.col(i).normalized();
    const double sigma = sigmas_rad[static_cast<std::size_t>(i)];
    if (!(sigma > 0)) throw InvalidInput("QUEST limit: sigma " + std::to_string(i) + " must be > 0");
    information += (Eigen::Matrix3d::Identity() - s * s.transpose()) / (sigma * sigma);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(information);
  const Eigen::Vector3d lambda = eig.eigenvalues();
  if (!(lambda(0) > 1e-12 * std::max(1e-300, lambda(2)))) {
    throw DegenerateInput("QUEST limit: the directions are all parallel (P unbounded)");
  }
  return std::sqrt((1.0 / lambda.array()).sum());
}

double combine_limits_rad(const std::vector<double>& per_trial_limits_rad) {
  if (per_trial_limits_rad.empty()) return std::nan("");
  double sum_sq = 0;
  for (double l : per_trial_limits_rad) sum_sq += l * l;
  return std::sqrt(sum_sq / static_cast<double>(per_trial_limits_rad.size()));
}

}  // namespace bench
}  // namespace rotkit
