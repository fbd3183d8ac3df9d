// Streaming accumulators: merge == one pass == batch; matrix and quaternion
// samples are interchangeable; streaming statistics track the batch ones.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "average_test_util.h"

using namespace rotkit_test;
namespace avg = rotkit::average;

namespace {

TEST(Accumulator, MergeEqualsOnePassEqualsBatch) {
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 10; ++trial) {
    const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 100, (3 + 8 * trial) * kRadiansPerDegree, rng);
    Weights w;
    for (std::size_t i = 0; i < s.size(); ++i) w.push_back(std::uniform_real_distribution<double>(0, 3)(rng));
    avg::QuaternionEigenAccumulator all_e, part_e[3];
    avg::ChordalAccumulator all_c, part_c[3];
    for (std::size_t i = 0; i < s.size(); ++i) {
      all_e.add(s[i], w[i]);
      all_c.add(s[i], w[i]);
      part_e[i % 3].add(s[i], w[i]);
      part_c[i % 3].add(s[i], w[i]);
    }
    part_e[0].merge(part_e[1]);
    part_e[0].merge(part_e[2]);
    part_c[2].merge(part_c[0]);
    part_c[2].merge(part_c[1]);
    const MeanResult e1 = all_e.result(), e2 = part_e[0].result(), c1 = all_c.result(), c2 = part_c[2].result();
    const MeanResult batch = avg::quaternion_eigen_mean(s, w);
    EXPECT_EQ(e2.count, s.size());
    EXPECT_NEAR(e2.total_weight, batch.total_weight, 1e-12);
    EXPECT_NEAR(e2.effective_count, batch.effective_count, 1e-10);
    EXPECT_LT(angle(e1.rotation, e2.rotation), 1e-13);
    EXPECT_LT(angle(c1.rotation, c2.rotation), 1e-13);
    EXPECT_LT(angle(e1.rotation, batch.rotation), 1e-13);
    EXPECT_LT(angle(c1.rotation, batch.rotation), 1e-12);
    EXPECT_NEAR(e2.uniqueness.eigengap, batch.uniqueness.eigengap, 1e-12);
    EXPECT_NEAR(c2.uniqueness.eigengap, batch.uniqueness.eigengap, 1e-12);
    // Both accumulators give the same chordal-residual scatter (from K and from M).
    EXPECT_LT((e2.scatter_covariance - c2.scatter_covariance).norm(), 1e-12);
    // It equals the batch scatter of the chordal residuals 2 sin(theta/2) n exactly ...
    Eigen::Matrix3d chordal_scatter = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d log_scatter = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < s.size(); ++i) {
      Eigen::Quaterniond d = batch.rotation.conjugate() * s[i];
      if (d.w() < 0) d.coeffs() = -d.coeffs();
      const Eigen::Vector3d c = 2.0 * d.vec();
      chordal_scatter += w[i] * c * c.transpose();
      const Eigen::Vector3d e = rotkit::so3::log_quat(d);
      log_scatter += w[i] * e * e.transpose();
    }
    chordal_scatter /= batch.total_weight;
    log_scatter /= batch.total_weight;
    EXPECT_LT((e2.scatter_covariance - chordal_scatter).norm(), 1e-13 + 1e-12 * chordal_scatter.norm());
    EXPECT_LT((log_scatter - batch.scatter_covariance).norm(), 1e-14);
    // ... and the log scatter to a relative theta^2 / 12.
    const double spread = batch.max_residual_rad;
    EXPECT_LT((e2.scatter_covariance - batch.scatter_covariance).norm(),
              spread * spread / 12 * batch.scatter_covariance.trace() + 1e-15);
    EXPECT_TRUE(std::isnan(e2.max_residual_rad));
    EXPECT_TRUE(e2.residuals_rad.empty());
  }
}

TEST(Accumulator, MatrixAndQuaternionSamplesAreInterchangeable) {
  std::mt19937_64 rng(22);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 50, 30 * kRadiansPerDegree, rng);
  avg::ChordalAccumulator quats, mats, mixed;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double w = 0.5 + (i % 4);
    quats.add(s[i], w);
    mats.add(Eigen::Matrix3d(s[i].toRotationMatrix()), w);
    if (i % 2) {
      mixed.add(s[i], w);
    } else {
      mixed.add(Eigen::Matrix3d(s[i].toRotationMatrix()), w);
    }
  }
  double quat_unit = 0, matrix_unit = 0;
  const Eigen::Matrix3d quat_sum = quats.scaled_matrix_sum(&quat_unit), matrix_sum = mats.scaled_matrix_sum(&matrix_unit);
  EXPECT_EQ(quat_unit, matrix_unit);
  EXPECT_LT((quat_sum - matrix_sum).norm(), 1e-12);
  const MeanResult a = quats.result(), b = mats.result(), c = mixed.result();
  EXPECT_LT(angle(a.rotation, b.rotation), 1e-13);
  EXPECT_LT(angle(a.rotation, c.rotation), 1e-13);
  EXPECT_LT((a.scatter_covariance - b.scatter_covariance).norm(), 1e-12);
  EXPECT_EQ(c.count, s.size());
  EXPECT_NEAR(a.effective_count, c.effective_count, 1e-9);
}

TEST(Accumulator, SignsOfSamplesDoNotMatter) {
  std::mt19937_64 rng(23);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 30, 20 * kRadiansPerDegree, rng);
  avg::QuaternionEigenAccumulator a, b;
  avg::ChordalAccumulator c;
  for (std::size_t i = 0; i < s.size(); ++i) {
    a.add(s[i]);
    b.add(Eigen::Quaterniond(i % 2 ? -s[i].coeffs() : s[i].coeffs()));
    c.add(Eigen::Quaterniond(i % 3 ? -s[i].coeffs() : s[i].coeffs()));
  }
  EXPECT_LT(angle(a.result().rotation, b.result().rotation), 1e-14);
  EXPECT_LT(angle(a.result().rotation, c.result().rotation), 1e-13);
}

TEST(Accumulator, DegenerateAndEmpty) {
  avg::QuaternionEigenAccumulator e;
  avg::ChordalAccumulator c;
  EXPECT_THROW(e.result(), rotkit::InvalidInput);
  EXPECT_THROW(c.result(), rotkit::InvalidInput);
  e.add(Eigen::Quaterniond::Identity(), 0.0);
  EXPECT_THROW(e.result(), rotkit::InvalidInput);
  // Two rotations 180 degrees apart: a circle of optima, flagged.
  const Eigen::Quaterniond half_turn(0, 0, 0, 1);
  e.add(Eigen::Quaterniond::Identity());
  e.add(half_turn);
  c.add(Eigen::Quaterniond::Identity());
  c.add(half_turn);
  EXPECT_FALSE(e.result().uniqueness.unique);
  EXPECT_FALSE(c.result().uniqueness.unique);
  EXPECT_FALSE(c.result().uniqueness.reason.empty());
  // q and -q: unique.
  avg::QuaternionEigenAccumulator pm;
  pm.add(half_turn);
  pm.add(Eigen::Quaterniond(-half_turn.coeffs()));
  EXPECT_TRUE(pm.result().uniqueness.unique);
  EXPECT_LT(angle(pm.result().rotation, half_turn), 1e-15);
  EXPECT_NEAR(pm.result().uniqueness.eigengap, 1.0, 1e-15);
}

}  // namespace
