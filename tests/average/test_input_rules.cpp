// Root causes 3 and 4: one documented rule for the input of every mean and
// accumulator (mean.h, accumulator.h), and the edge cases of the input:
// NaN/Inf/empty, one reading, two, identical readings.
//   - a quaternion whose norm is off 1 by more than unit_norm_tolerance
//     (core's kUnitNormTolerance = 1e-6 by default, the command line's rule)
//     is refused with InvalidInput naming the row; within it, it counts as q / |q|;
//   - weights finite, >= 0, not all zero, everywhere the same words.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "average_test_util.h"

using namespace rotkit_test;
namespace avg = rotkit::average;

namespace {


Eigen::Quaterniond scaled(const Eigen::Quaterniond& q, double norm) { return Eigen::Quaterniond(q.coeffs() * norm); }


TEST(InputRules, FarFromUnitQuaternionsAreRefusedNamingTheRow) {
  std::mt19937_64 rng(301);
  const Samples good = noisy_samples(rotkit::uniform_rotation(rng), 5, 5 * kRadiansPerDegree, rng);
  const Eigen::Quaterniond q = good[2];
  struct Bad {
    Eigen::Quaterniond q;
    std::string message;
  } bad[] = {
      {scaled(q, 2.0), "has norm 2"},
      {scaled(q, 0.5), "has norm 0.5"},
      {scaled(q, 1e-300), "has norm 1e-300"},  // not an underflowed 0
      {scaled(q, 1e300), "has norm 1e+300"},
      {scaled(q, 1.0 + 3e-6), "not 1"},
      {scaled(q, 1.0 - 3e-6), "not 1"},
      {Eigen::Quaterniond(0, 0, 0, 0), "has zero norm"},
      {Eigen::Quaterniond(kNaN, 0, 0, 1), "non-finite"},
      {Eigen::Quaterniond(1, kInf, 0, 0), "non-finite"},
  };
  for (const auto& b : bad) {
    Samples s = good;
    s[3] = b.q;
    for (const AnyMethod& m : every_method()) {
      const std::string row = m.batch ? "samples[3]" : "sample 3";
      expect_invalid([&] { m.run(s, {}); }, {row, b.message}, m.name + " with " + b.message);
      // A zero weight does not excuse a bad sample.
      Weights w(s.size(), 1.0);
      w[3] = 0;
      expect_invalid([&] { m.run(s, w); }, {row, b.message}, m.name + " (zero weight) with " + b.message);
    }
  }
}

TEST(InputRules, NearUnitQuaternionsCountAsNormalized) {
  // Within the tolerance (text files with 6+ digits): the same result as the
  // normalized sample, for every method.
  std::mt19937_64 rng(302);
  const Samples unit = noisy_samples(rotkit::uniform_rotation(rng), 8, 10 * kRadiansPerDegree, rng);
  Samples sloppy = unit;
  for (std::size_t i = 0; i < sloppy.size(); ++i) sloppy[i] = scaled(unit[i], i % 2 ? 1 + 9e-7 : 1 - 9e-7);
  for (const AnyMethod& m : every_method()) {
    const MeanResult a = m.run(unit, {}), b = m.run(sloppy, {});
    EXPECT_LT(angle(a.rotation, b.rotation), 1e-12) << m.name;
    EXPECT_NEAR(a.rms_residual_rad, b.rms_residual_rad, 1e-12) << m.name;
  }
  // The tolerance is an option of every mean and of the accumulators.
  avg::MeanOptions loose;
  loose.unit_norm_tolerance = 1e-3;
  Samples off = unit;
  off[1] = scaled(unit[1], 1 + 5e-4);
  EXPECT_NO_THROW(avg::chordal_mean(off, {}, loose));
  EXPECT_NO_THROW(avg::quaternion_eigen_mean(off, {}, loose));
  EXPECT_NO_THROW(avg::nlerp_mean(off, {}, loose));
  EXPECT_NO_THROW(avg::karcher_mean(off, {}, loose));
  EXPECT_NO_THROW(avg::l1_median(off, {}, loose));
  avg::RobustMeanOptions robust_loose;
  robust_loose.unit_norm_tolerance = 1e-3;
  EXPECT_NO_THROW(avg::robust_mean(off, {}, robust_loose));
  EXPECT_NO_THROW(avg::robust_mean_ceres(off, {}, robust_loose));
  EXPECT_THROW(avg::karcher_mean(off), rotkit::InvalidInput);  // default 1e-6
  avg::QuaternionEigenAccumulator loose_acc(1e-3), strict_acc;
  EXPECT_NO_THROW(loose_acc.add(off[1]));
  EXPECT_THROW(strict_acc.add(off[1]), rotkit::InvalidInput);
  avg::MeanOptions strict;
  strict.unit_norm_tolerance = 0;  // only unit norm to rounding of |q|^2
  EXPECT_NO_THROW(avg::chordal_mean(unit, {}, strict));
  EXPECT_THROW(avg::chordal_mean(off, {}, strict), rotkit::InvalidInput);
  avg::MeanOptions nonsense;
  nonsense.unit_norm_tolerance = kNaN;
  expect_invalid([&] { avg::chordal_mean(unit, {}, nonsense); }, {"unit_norm_tolerance"}, "NaN tolerance");
  nonsense.unit_norm_tolerance = -1;
  expect_invalid([&] { avg::karcher_mean(unit, {}, nonsense); }, {"unit_norm_tolerance"}, "negative tolerance");
  EXPECT_THROW(avg::ChordalAccumulator(-1.0), rotkit::InvalidInput);
  // An absurdly loose tolerance still never takes an overflowed or a zero
  // quaternion for a rotation: huge components are rescaled, zero is refused.
  avg::MeanOptions anything;
  anything.unit_norm_tolerance = 1e300;
  const Eigen::Quaterniond huge(1e200, 1e200, 0, 0), quarter_turn_x(1, 1, 0, 0);
  EXPECT_LT(angle(avg::chordal_mean({huge}, {}, anything).rotation, quarter_turn_x.normalized()), 1e-15);
  EXPECT_LT(angle(avg::karcher_mean({huge, huge}, {}, anything).rotation, quarter_turn_x.normalized()), 1e-15);
  avg::QuaternionEigenAccumulator anything_acc(1e300);
  anything_acc.add(huge);
  EXPECT_LT(angle(anything_acc.result().rotation, quarter_turn_x.normalized()), 1e-15);
  expect_invalid([&] { avg::chordal_mean({Eigen::Quaterniond(0, 0, 0, 0)}, {}, anything); }, {"zero norm"}, "zero");
}

TEST(InputRules, WeightsHaveOneRuleEverywhere) {
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const Samples s = {q, q, q};
  struct Bad {
    Weights w;
    std::vector<std::string> batch, stream;
  } bad[] = {
      {{1.0, -1.0, 1.0}, {"weights[1] is -1", "finite and >= 0"}, {"sample 1 has weight -1", "finite and >= 0"}},
      {{kNaN, 1.0, 1.0}, {"weights[0] is nan"}, {"sample 0 has weight nan"}},
      {{1.0, 1.0, kInf}, {"weights[2] is inf"}, {"sample 2 has weight inf"}},
      {{1.0, 1.0, -kInf}, {"weights[2] is -inf"}, {"sample 2 has weight -inf"}},
      {{-0.0, 0.0, 0.0}, {"all weights are zero"}, {"no sample with positive weight"}},
      {{4.9406564584124654e-324, -4.9406564584124654e-324, 1.0}, {"weights[1]"}, {"sample 1"}},
  };
  for (const auto& b : bad) {
    for (const AnyMethod& m : every_method()) {
      expect_invalid([&] { m.run(s, b.w); }, m.batch ? b.batch : b.stream, m.name + " with bad weights");
    }
  }
  // The count must match.
  for (const Method& m : all_methods()) {
    expect_invalid([&] { m.run(s, {1.0, 1.0}); }, {"2 weights for 3 samples"}, m.name);
  }
}

TEST(InputRules, AccumulatorsRefuseBadSamplesAndStayUnchanged) {
  std::mt19937_64 rng(303);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 10, 10 * kRadiansPerDegree, rng);
  avg::QuaternionEigenAccumulator e, e_ref;
  avg::ChordalAccumulator c, c_ref;
  for (const auto& q : s) {
    e.add(q, 2.0);
    e_ref.add(q, 2.0);
    c.add(q, 2.0);
    c_ref.add(q, 2.0);
  }
  EXPECT_THROW(e.add(scaled(s[0], 2.0), 1e300), rotkit::InvalidInput);
  EXPECT_THROW(e.add(s[0], kNaN), rotkit::InvalidInput);
  EXPECT_THROW(c.add(Eigen::Matrix3d(2.0 * Eigen::Matrix3d::Identity()), 1e300), rotkit::InvalidInput);
  EXPECT_THROW(c.add(Eigen::Matrix3d(-Eigen::Matrix3d::Identity())), rotkit::InvalidInput);  // det -1
  Eigen::Matrix3d nan_matrix = Eigen::Matrix3d::Identity();
  nan_matrix(1, 2) = kNaN;
  expect_invalid([&] { c.add(nan_matrix); }, {"ChordalAccumulator: sample 10", "non-finite"}, "NaN matrix");
  EXPECT_THROW(c.add(Eigen::Matrix3d(Eigen::Matrix3d::Identity()), -1.0), rotkit::InvalidInput);
  // Nothing of the refused samples got in (a 1e300 weight would dominate).
  EXPECT_EQ(e.count(), e_ref.count());
  EXPECT_EQ(c.count(), c_ref.count());
  EXPECT_EQ(angle(e.result().rotation, e_ref.result().rotation), 0.0);
  EXPECT_EQ(angle(c.result().rotation, c_ref.result().rotation), 0.0);
  EXPECT_EQ(e.result().effective_count, e_ref.result().effective_count);
  // A matrix off orthonormal by less than the tolerance is projected, not refused.
  Eigen::Matrix3d drift = s[0].toRotationMatrix();
  drift(0, 1) += 1e-8;
  EXPECT_NO_THROW(c.add(drift));
}

TEST(InputRules, EdgeCasesGiveFiniteResultsAndHonestFlags) {
  std::mt19937_64 rng(304);
  const Eigen::Quaterniond q = rotkit::uniform_rotation(rng);
  for (const AnyMethod& m : every_method()) {
    // Empty input.
    expect_invalid([&] { m.run({}, {}); }, {m.batch ? "no samples" : "no sample"}, m.name + " on no samples");
    // One reading: itself, unique, no standard error (n_eff = 1, documented NaN).
    const MeanResult one = m.run({q}, {});
    EXPECT_LT(angle(one.rotation, q), 1e-15) << m.name;
    EXPECT_TRUE(one.uniqueness.unique) << m.name << ": " << one.uniqueness.reason;
    EXPECT_EQ(one.effective_count, 1.0) << m.name;
    EXPECT_TRUE(one.mean_covariance.array().isNaN().all()) << m.name;
    EXPECT_TRUE(one.scatter_covariance.allFinite()) << m.name;
    // Identical readings: that reading, unique, zero spread and zero standard error.
    const MeanResult same = m.run({q, q, Eigen::Quaterniond(-q.coeffs()), q, q}, {});
    EXPECT_LT(angle(same.rotation, q), 1e-15) << m.name;
    EXPECT_TRUE(same.uniqueness.unique) << m.name << ": " << same.uniqueness.reason;
    // (A stream's rms is sqrt of a second moment that cancels to rounding: ~1e-8.)
    EXPECT_LT(same.rms_residual_rad, m.batch ? 1e-15 : 1e-7) << m.name;
    EXPECT_TRUE(same.mean_covariance.allFinite()) << m.name;
    // (A stream gets the scatter from sum w R_i, which cancels to rounding.)
    EXPECT_LT(same.mean_covariance.norm(), m.batch ? 1e-28 : 1e-15) << m.name;
    EXPECT_EQ(same.effective_count, 5.0) << m.name;
    // Two readings 60 degrees apart (equal weights): the midpoint for every
    // method but L1, whose median is any point of the arc between them.
    const Eigen::Quaterniond b = q * rotkit::quat_from_rotvec(Eigen::Vector3d(0, 60 * kRadiansPerDegree, 0));
    const MeanResult two = m.run({q, b}, {});
    if (m.name != "l1") {
      EXPECT_LT(angle(two.rotation, rotkit::slerp(q, b, 0.5)), 1e-10) << m.name;
    } else {
      EXPECT_NEAR(angle(two.rotation, q) + angle(two.rotation, b), 60 * kRadiansPerDegree, 1e-9);
      EXPECT_FALSE(two.uniqueness.unique);
    }
    // The robust costs are flat or curve down between two readings 60 degrees
    // apart with a 20 degree scale (their sandwich may be singular: NaN, documented).
    if (!m.robust && m.name != "l1") {
      EXPECT_TRUE(two.mean_covariance.allFinite()) << m.name;
    }
    EXPECT_EQ(two.effective_count, 2.0) << m.name;
  }
}

}  // namespace
