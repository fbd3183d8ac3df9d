// Streaming chordal and quaternion-eigen means: add samples one at a time,
// merge accumulators (from threads or file chunks), read the mean at any time.
// O(1) memory: the means depend on the samples only through
//   K = sum w_i q_i q_i^T  (4x4 symmetric, 10 numbers)  and/or  M = sum w_i R_i,
// plus sum w_i and sum w_i^2. The rotation matrix R(q) is quadratic in q, so M
// of quaternion samples is a linear function of K and is never formed per
// sample (R = (w^2 - |v|^2) I + 2 v v^T + 2 w [v]_x).
//
// What a streaming result can and cannot report (the samples are gone):
//   - rotation, eigengap, count, weights, n_eff: exactly as the batch means;
//   - residual statistics: the residual of sample i is taken as the chordal
//     tangent vector c_i = 2 sin(theta_i/2) n_i (n_i the axis of R^T R_i),
//     whose second moments follow exactly from K (or M). |c_i| = theta_i to a
//     relative theta_i^2 / 24, so scatter_covariance = sum w c_i c_i^T / sum w
//     equals the batch (log) scatter up to a relative theta^2 / 12;
//     rms_residual_rad = sqrt(trace(scatter_covariance)). median and max
//     residuals are NaN and residuals_rad is empty;
//   - uniqueness: decided by the eigengap; the uniqueness ball is not tested
//     (enclosing_radius_rad NaN, within_uniqueness_ball false).
//
// add() is the hot path: its preconditions (finite unit quaternion, finite
// weight >= 0) are checked in debug builds only. result() throws InvalidInput
// when no positive weight was added.
#pragma once

#include <cassert>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/average/mean.h"

namespace rotkit {
namespace average {

/// The sufficient statistics shared by both accumulators: the upper triangle of
/// K = sum w q q^T over the quaternion components in Eigen's storage order
/// (x, y, z, w), the weight sums and the count.
class QuaternionMoments {
 public:
  void add(const Eigen::Quaterniond& q, double weight = 1.0) {
    assert(std::isfinite(weight) && weight >= 0 && "weights must be finite and >= 0");
    assert(std::abs(q.squaredNorm() - 1.0) < 1e-6 && "samples must be unit quaternions");
    const double x = q.x(), y = q.y(), z = q.z(), w = q.w();
    const double wx = weight * x, wy = weight * y, wz = weight * z, ww = weight * w;
    k_[0] += wx * x; k_[1] += wx * y; k_[2] += wx * z; k_[3] += wx * w;
    k_[4] += wy * y; k_[5] += wy * z; k_[6] += wy * w;
    k_[7] += wz * z; k_[8] += wz * w;
    k_[9] += ww * w;
    weight_sum_ += weight;
    weight_sq_sum_ += weight * weight;
    ++count_;
  }
  void merge(const QuaternionMoments& other) {
    for (int i = 0; i < 10; ++i) k_[i] += other.k_[i];
    weight_sum_ += other.weight_sum_;
    weight_sq_sum_ += other.weight_sq_sum_;
    count_ += other.count_;
  }
  /// K in Eigen's coefficient order (x, y, z, w).
  Eigen::Matrix4d matrix() const;
  /// sum w_i R(q_i), a linear function of K.
  Eigen::Matrix3d matrix_sum() const;
  std::size_t count() const { return count_; }
  double total_weight() const { return weight_sum_; }
  double total_weight_squared() const { return weight_sq_sum_; }

 private:
  double k_[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  double weight_sum_ = 0;
  double weight_sq_sum_ = 0;
  std::size_t count_ = 0;
};

/// Streaming quaternion-eigen mean (Markley et al. 2007): result() is the
/// dominant eigenvector of K, by SelfAdjointEigenSolver.
class QuaternionEigenAccumulator {
 public:
  void add(const Eigen::Quaterniond& q, double weight = 1.0) { moments_.add(q, weight); }
  void merge(const QuaternionEigenAccumulator& other) { moments_.merge(other.moments_); }
  std::size_t count() const { return moments_.count(); }
  double total_weight() const { return moments_.total_weight(); }
  MeanResult result() const;
  const QuaternionMoments& moments() const { return moments_; }

 private:
  QuaternionMoments moments_;
};

/// Streaming chordal mean: result() projects M = sum w_i R_i onto SO(3) by SVD.
/// Quaternion samples go into K (10 multiply-adds, no matrix per sample),
/// matrix samples straight into M; both kinds may be mixed.
class ChordalAccumulator {
 public:
  void add(const Eigen::Quaterniond& q, double weight = 1.0) { moments_.add(q, weight); }
  /// Precondition (debug-checked): r is a rotation matrix.
  void add(const Eigen::Matrix3d& r, double weight = 1.0) {
    assert(std::isfinite(weight) && weight >= 0 && "weights must be finite and >= 0");
    matrix_sum_.noalias() += weight * r;
    matrix_weight_sum_ += weight;
    matrix_weight_sq_sum_ += weight * weight;
    ++matrix_count_;
  }
  void merge(const ChordalAccumulator& other) {
    moments_.merge(other.moments_);
    matrix_sum_ += other.matrix_sum_;
    matrix_weight_sum_ += other.matrix_weight_sum_;
    matrix_weight_sq_sum_ += other.matrix_weight_sq_sum_;
    matrix_count_ += other.matrix_count_;
  }
  std::size_t count() const { return moments_.count() + matrix_count_; }
  double total_weight() const { return moments_.total_weight() + matrix_weight_sum_; }
  /// sum w_i R_i over every sample added.
  Eigen::Matrix3d matrix_sum() const { return matrix_sum_ + moments_.matrix_sum(); }
  MeanResult result() const;

 private:
  QuaternionMoments moments_;
  Eigen::Matrix3d matrix_sum_ = Eigen::Matrix3d::Zero();
  double matrix_weight_sum_ = 0;
  double matrix_weight_sq_sum_ = 0;
  std::size_t matrix_count_ = 0;
};

}  // namespace average
}  // namespace rotkit
