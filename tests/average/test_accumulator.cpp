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

namespace {

// The moments as numbers: K / unit, the scaled weight sums, the unit, the count.
void expect_same_moments(const avg::QuaternionMoments& a, const avg::QuaternionMoments& b, const std::string& what) {
  EXPECT_EQ(a.count(), b.count()) << what;
  EXPECT_EQ(a.weight_unit(), b.weight_unit()) << what;
  const double scale = std::max(1e-300, b.scaled_matrix().norm());
  EXPECT_LE((a.scaled_matrix() - b.scaled_matrix()).norm(), 1e-14 * scale) << what;
  EXPECT_NEAR(a.scaled_total_weight(), b.scaled_total_weight(), 1e-14 * std::abs(b.scaled_total_weight())) << what;
  EXPECT_NEAR(a.scaled_total_weight_squared(), b.scaled_total_weight_squared(),
              1e-14 * std::abs(b.scaled_total_weight_squared()))
      << what;
}

// K = sum w q q^T / |q|^2 in long double, from the samples themselves (not from
// the accumulator's code): the reference for both ways of adding.
Eigen::Matrix4d reference_k(const Samples& s, const Weights& w, double unit) {
  long double k[4][4] = {};
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector4d q = s[i].coeffs();
    const long double n2 = static_cast<long double>(q.squaredNorm());
    const long double wi = (w.empty() ? 1.0L : static_cast<long double>(w[i])) / unit / n2;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) k[r][c] += wi * q[r] * q[c];
    }
  }
  Eigen::Matrix4d out;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out(r, c) = static_cast<double>(k[r][c]);
  }
  return out;
}

}  // namespace

TEST(Accumulator, BlockAddEqualsAddOneByOne) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 8; ++trial) {
    Samples s = noisy_samples(rotkit::uniform_rotation(rng), 300, (2 + 20 * trial) * kRadiansPerDegree, rng);
    // Some samples off unit norm within the tolerance (the general path), some antipodal.
    for (std::size_t i = 0; i < s.size(); i += 7) s[i].coeffs() *= 1.0 + (u(rng) - 0.5) * 1e-6;
    for (std::size_t i = 3; i < s.size(); i += 11) s[i].coeffs() = -s[i].coeffs();
    Weights w;
    // Weights over many scales: zeros, tiny, huge (trial 5: every weight subnormal).
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double scale = trial == 5 ? 1e-310 : std::pow(10.0, (trial % 3 == 0 ? 0 : 1) * (u(rng) * 600 - 300));
      w.push_back(i % 13 == 0 ? 0.0 : scale * (0.5 + u(rng)));
    }
    if (trial == 1) w.clear();  // unit weights
    avg::QuaternionMoments one_by_one, block, split;
    // Samples already in (with a smaller unit: the block raises it).
    for (int j = 0; j < 5; ++j) {
      const double w0 = trial == 1 ? 1.0 : (trial == 5 ? 1e-312 : 1e-3);
      one_by_one.add(s[j], w0);
      block.add(s[j], w0);
      split.add(s[j], w0);
    }
    for (std::size_t i = 0; i < s.size(); ++i) one_by_one.add(s[i], w.empty() ? 1.0 : w[i]);
    block.add(avg::SampleSpan(s), w);
    // In three blocks of other lengths.
    const std::size_t cut1 = 17, cut2 = 200;
    const auto part = [&](std::size_t a, std::size_t b) {
      return w.empty() ? Weights{} : Weights(w.begin() + static_cast<long>(a), w.begin() + static_cast<long>(b));
    };
    split.add(avg::SampleSpan(s.data(), cut1), part(0, cut1));
    split.add(avg::SampleSpan(s.data() + cut1, cut2 - cut1), part(cut1, cut2));
    split.add(avg::SampleSpan(s.data() + cut2, s.size() - cut2), part(cut2, s.size()));
    const std::string what = "trial " + std::to_string(trial);
    expect_same_moments(block, one_by_one, what);
    expect_same_moments(split, one_by_one, what + " split");
    // Both equal K computed independently (the 5 first samples included).
    Samples all(s.begin(), s.begin() + 5);
    all.insert(all.end(), s.begin(), s.end());
    Weights all_w(5, trial == 1 ? 1.0 : (trial == 5 ? 1e-312 : 1e-3));
    if (w.empty()) {
      all_w.insert(all_w.end(), s.size(), 1.0);
    } else {
      all_w.insert(all_w.end(), w.begin(), w.end());
    }
    const Eigen::Matrix4d k_ref = reference_k(all, all_w, block.weight_unit());
    EXPECT_LE((block.scaled_matrix() - k_ref).norm(), 1e-13 * k_ref.norm()) << what;
    EXPECT_LE((one_by_one.scaled_matrix() - k_ref).norm(), 1e-13 * k_ref.norm()) << what;
  }
  // An empty block changes nothing; the accumulators forward it.
  avg::QuaternionMoments empty;
  empty.add(avg::SampleSpan(nullptr, 0));
  EXPECT_EQ(empty.count(), 0u);
  EXPECT_EQ(empty.weight_unit(), 0.0);
  std::mt19937_64 rng2(78);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng2), 50, 5 * kRadiansPerDegree, rng2);
  avg::QuaternionEigenAccumulator e_block, e_one;
  avg::ChordalAccumulator c_block, c_one;
  e_block.add(avg::SampleSpan(s));
  c_block.add(avg::SampleSpan(s));
  for (const auto& q : s) {
    e_one.add(q);
    c_one.add(q);
  }
  EXPECT_LT(angle(e_block.result().rotation, e_one.result().rotation), 1e-14);
  EXPECT_LT(angle(c_block.result().rotation, c_one.result().rotation), 1e-14);
  EXPECT_EQ(c_block.count(), 50u);
}

TEST(Accumulator, BlockAddRefusesBadInputAndAddsNothing) {
  std::mt19937_64 rng(79);
  Samples s = noisy_samples(rotkit::uniform_rotation(rng), 40, 10 * kRadiansPerDegree, rng);
  avg::QuaternionEigenAccumulator acc;
  for (int j = 0; j < 5; ++j) acc.add(s[j]);
  const avg::QuaternionMomentsState before = acc.state();
  const auto unchanged = [&](const std::string& what) {
    const avg::QuaternionMomentsState now = acc.state();
    EXPECT_EQ(now.count, before.count) << what;
    EXPECT_EQ(now.k, before.k) << what;
    EXPECT_EQ(now.weight_sum, before.weight_sum) << what;
    EXPECT_EQ(now.weight_unit, before.weight_unit) << what;
  };
  Samples bad = s;
  bad[7].coeffs()(2) = kNaN;  // the 13th sample of this accumulator (5 before)
  expect_invalid([&] { acc.add(avg::SampleSpan(bad)); }, {"QuaternionEigenAccumulator: sample 12"}, "NaN sample");
  unchanged("NaN sample");
  bad = s;
  bad[30].coeffs() *= 1.01;  // off unit norm beyond the tolerance
  expect_invalid([&] { acc.add(avg::SampleSpan(bad)); }, {"sample 35", "not a unit quaternion"}, "norm 1.01");
  unchanged("norm 1.01");
  Weights w(s.size(), 1.0);
  w[3] = -1.0;
  expect_invalid([&] { acc.add(avg::SampleSpan(s), w); }, {"sample 8", "weight -1"}, "negative weight");
  unchanged("negative weight");
  w[3] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(acc.add(avg::SampleSpan(s), w), rotkit::InvalidInput);
  unchanged("infinite weight");
  expect_invalid([&] { acc.add(avg::SampleSpan(s), Weights{1.0, 2.0}); }, {"2 weights for 40 samples"}, "sizes");
  unchanged("sizes");
}
