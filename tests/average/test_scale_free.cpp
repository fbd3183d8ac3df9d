// Root cause 1: weights are scale-free. Every mean, both accumulators and
// their merge give the same rotation and statistics for weights w and c w at
// any scale a double can hold (subnormal 1e-320 up to 1e300), and Kish's
// effective count stays right at extreme ratios. References: the same method
// at c = 1 (the invariance itself) and Kish's formula in long double, whose
// exponent range (x87: +-4932) holds (1e300)^2 and subnormal doubles exactly.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <random>
#include <string>

#include "average_test_util.h"

using namespace rotkit_test;
namespace avg = rotkit::average;

namespace {

// Kish's n_eff = (sum w)^2 / sum w^2 in long double: an independent reference.
double kish_reference(const Weights& w) {
  static_assert(LDBL_MAX_EXP > 2 * DBL_MAX_EXP, "long double must hold (1e300)^2");
  long double sum = 0, sq = 0;
  for (double x : w) {
    sum += static_cast<long double>(x);
    sq += static_cast<long double>(x) * static_cast<long double>(x);
  }
  return static_cast<double>(sum * sum / sq);
}

double relative(double a, double b) {
  if (a == b) return 0;  // both zero (or both the same infinity)
  return std::abs(a - b) / std::max(std::abs(a), std::abs(b));
}

double relative(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double scale = std::max(a.norm(), b.norm());
  return scale == 0 ? 0.0 : (a - b).norm() / scale;
}

// Weights exactly representable at every scale tested: w_i = m_i 2^e with
// integer m_i < 2^10, so that 2^-1064 w (subnormal, 10 bits kept) is exact.
Weights small_integer_weights(std::size_t n, std::mt19937_64& rng) {
  Weights w(n);
  std::uniform_int_distribution<int> m(1, 1000);
  for (double& x : w) x = m(rng);
  w[n / 3] = 0;  // a zero weight among them
  return w;
}

void expect_same_result(const MeanResult& a, const MeanResult& b, const std::string& what, bool batch) {
  EXPECT_LT(angle(a.rotation, b.rotation), 1e-12) << what;
  EXPECT_LT(relative(a.effective_count, b.effective_count), 1e-12) << what;
  EXPECT_LT(relative(a.rms_residual_rad, b.rms_residual_rad), 1e-12) << what;
  EXPECT_LT(relative(a.scatter_covariance, b.scatter_covariance), 1e-12) << what;
  EXPECT_TRUE(a.mean_covariance.allFinite()) << what;
  EXPECT_LT(relative(a.mean_covariance, b.mean_covariance), 1e-9) << what;  // iterative means: to their tolerance
  EXPECT_EQ(a.uniqueness.unique, b.uniqueness.unique) << what << ": " << a.uniqueness.reason;
  EXPECT_EQ(a.converged, b.converged) << what;
  if (batch) {
    EXPECT_LT(relative(a.median_residual_rad, b.median_residual_rad), 1e-12) << what;
    EXPECT_LT(relative(a.max_residual_rad, b.max_residual_rad), 1e-12) << what;
    EXPECT_EQ(a.uniqueness.within_uniqueness_ball, b.uniqueness.within_uniqueness_ball) << what;
    EXPECT_EQ(a.outlier_indices, b.outlier_indices) << what;
    ASSERT_EQ(a.residuals_rad.size(), b.residuals_rad.size()) << what;
    for (std::size_t i = 0; i < a.residuals_rad.size(); ++i) {
      EXPECT_NEAR(a.residuals_rad[i], b.residuals_rad[i], 1e-12) << what << " sample " << i;
    }
  }
  if (!std::isnan(a.uniqueness.eigengap) || !std::isnan(b.uniqueness.eigengap)) {
    EXPECT_NEAR(a.uniqueness.eigengap, b.uniqueness.eigengap, 1e-12) << what;
  }
}

// Scales c: the smallest weight 1e-320-ish (subnormal; exact by construction),
// 1e-300, 1 and the largest weight ~1e300.
std::vector<std::pair<std::string, double>> scales(const Weights& w) {
  double largest = 0;
  for (double x : w) largest = std::max(largest, x);
  return {{"2^-1064 (weights subnormal)", std::ldexp(1.0, -1064)},
          {"1e-300", 1e-300},
          {"1", 1.0},
          {"1e300 / max", 1e300 / largest}};
}

TEST(ScaleFree, EveryMethodIgnoresTheScaleOfTheWeights) {
  std::mt19937_64 rng(101);
  for (int trial = 0; trial < 6; ++trial) {
    // A cluster with two gross outliers: exercises the robust weights too.
    Samples s = noisy_samples(rotkit::uniform_rotation(rng), 24, 6 * kRadiansPerDegree, rng);
    s.push_back(rotkit::uniform_rotation(rng));
    s.push_back(rotkit::uniform_rotation(rng));
    const Weights w = small_integer_weights(s.size(), rng);
    for (const AnyMethod& m : every_method()) {
      const MeanResult reference = m.run(s, w);
      for (const auto& [name, c] : scales(w)) {
        Weights scaled(w.size());
        for (std::size_t i = 0; i < w.size(); ++i) scaled[i] = c * w[i];
        MeanResult r;
        ASSERT_NO_THROW(r = m.run(s, scaled)) << m.name << " at c = " << name;
        const std::string what = m.name + " at c = " + name + ", trial " + std::to_string(trial);
        expect_same_result(r, reference, what, m.batch);
        // total_weight is the one number that scales (finite at every c here).
        double sum = 0;
        for (double x : w) sum += x;
        EXPECT_LT(relative(r.total_weight, c * sum), 1e-13) << what;
      }
    }
  }
}

TEST(ScaleFree, UniformExtremeWeightsEqualNoWeights) {
  // All weights 1e-320 (subnormal), 1e-300, 1e300 and the largest double:
  // the same answer as no weights at all, for every method.
  std::mt19937_64 rng(102);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 15, 10 * kRadiansPerDegree, rng);
  for (const AnyMethod& m : every_method()) {
    const MeanResult reference = m.run(s, {});
    for (double value : {1e-320, 4.9406564584124654e-324, 1e-300, 1e300, DBL_MAX}) {
      MeanResult r;
      ASSERT_NO_THROW(r = m.run(s, Weights(s.size(), value))) << m.name << " at " << value;
      const std::string what = m.name + " with every weight " + rotkit::format_number(value);
      expect_same_result(r, reference, what, m.batch);
      EXPECT_LT(relative(r.effective_count, 15.0), 1e-14) << what;
    }
  }
}

TEST(ScaleFree, EffectiveCountAtExtremeRatios) {
  // Kish's (sum w)^2 / sum w^2 against long double, where the double
  // formula under- or overflows: 1 : 1e300 has n_eff = 1 (to 1e-300), k equal
  // dominant weights give k, and moderate ratios at subnormal scale keep
  // their exact value ((1 + t)^2 / (1 + t^2) for two weights).
  const double sub = std::ldexp(1.0, -1060);  // subnormal, with 14 bits of room
  const std::vector<Weights> cases = {
      {1.0, 1e300},   {1e300, 1.0},  {1e-300, 1.0},     {1.0, 1e-300, 1e-300},
      {1e300, 1e300, 1e300, 1.0, 1.0},  {1e-160, 1.0},  {1e-300, 1e-300},
      {sub, 0.5 * sub}, {sub, 0.25 * sub, 0.75 * sub}, {1e300, 0.5e300, 0.25e300},
      {DBL_MAX, DBL_MAX, 1.0}, {4.9406564584124654e-324, 1.0},
  };
  const Eigen::Quaterniond a = Eigen::Quaterniond::Identity();
  for (const Weights& w : cases) {
    Samples s;
    for (std::size_t i = 0; i < w.size(); ++i) {
      s.push_back(rotkit::quat_from_rotvec(Eigen::Vector3d(0.01 * static_cast<double>(i), 0, 0)) * a);
    }
    const double expected = kish_reference(w);
    std::string label;
    for (double x : w) label += rotkit::format_number(x) + " ";
    for (const AnyMethod& m : every_method()) {
      const MeanResult r = m.run(s, w);
      EXPECT_TRUE(std::isfinite(r.effective_count)) << m.name << " on " << label;
      EXPECT_LT(relative(r.effective_count, expected), 1e-14) << m.name << " on " << label;
      EXPECT_TRUE(r.scatter_covariance.allFinite()) << m.name << " on " << label;
      EXPECT_TRUE(std::isfinite(r.rms_residual_rad)) << m.name << " on " << label;
      if (m.batch) {
        EXPECT_TRUE(std::isfinite(r.median_residual_rad)) << m.name << " on " << label;
      }
      // Standard errors: finite exactly when n_eff > 1 (documented NaN
      // otherwise). The L1 median of these sets sits on a sample, where its
      // sandwich covariance is singular (documented NaN): not checked.
      if (m.name == "l1") continue;
      if (r.effective_count > 1) {
        EXPECT_TRUE(r.mean_covariance.allFinite()) << m.name << " on " << label;
      } else {
        EXPECT_TRUE(std::isnan(r.mean_covariance(0, 0))) << m.name << " on " << label;
      }
    }
  }
  // Closed forms checked directly (not only against long double).
  EXPECT_EQ(avg::chordal_mean({a, a}, {1.0, 1e300}).effective_count, 1.0);
  EXPECT_EQ(avg::karcher_mean({a, a, a}, {1e300, 1e300, 1.0}).effective_count, 2.0);
  EXPECT_DOUBLE_EQ(avg::nlerp_mean({a, a}, {sub, 0.5 * sub}).effective_count, 2.25 / 1.25);
}

TEST(ScaleFree, WeightedMedianAtExtremeRatios) {
  // Residuals 0, 1, 2, 3 degrees about the x axis from the identity, with one
  // weight 1e300 times the others: the weighted median is that sample's residual.
  const Samples s = {Eigen::Quaterniond::Identity(),
                     rotkit::quat_from_rotvec(Eigen::Vector3d(1 * kRadiansPerDegree, 0, 0)),
                     rotkit::quat_from_rotvec(Eigen::Vector3d(2 * kRadiansPerDegree, 0, 0)),
                     rotkit::quat_from_rotvec(Eigen::Vector3d(3 * kRadiansPerDegree, 0, 0))};
  // The chordal mean is pulled to ~the heavy sample; residuals measured from it.
  const MeanResult r = avg::chordal_mean(s, {1.0, 1.0, 1e300, 1.0});
  EXPECT_LT(angle(r.rotation, s[2]), 1e-12);
  EXPECT_LT(r.median_residual_rad, 1e-12);
  const MeanResult tiny = avg::chordal_mean(s, {1e-320, 1e-320, 1e-320, 1e-310});
  EXPECT_LT(angle(tiny.rotation, s[3]), 1e-9);  // 1e-310 dominates 3e-320
  EXPECT_TRUE(std::isfinite(tiny.median_residual_rad));
  EXPECT_LT(tiny.median_residual_rad, 1e-9);
}

TEST(ScaleFree, AccumulatorMergeAcrossScales) {
  // Three chunks accumulated separately, their weights scaled by very
  // different factors, then merged: the same as the batch mean of the
  // (exactly representable) scaled weights, and as one pass.
  std::mt19937_64 rng(103);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 60, 15 * kRadiansPerDegree, rng);
  const Weights base = small_integer_weights(s.size(), rng);
  for (const double c : {std::ldexp(1.0, -1064), 1e-300, 1.0, 1e300 / 1000}) {
    Weights w(base.size());
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = c * base[i];
    avg::QuaternionEigenAccumulator e_one, e_part[3];
    avg::ChordalAccumulator c_one, c_part[3];
    for (std::size_t i = 0; i < s.size(); ++i) {
      e_one.add(s[i], w[i]);
      c_one.add(s[i], w[i]);
      e_part[i % 3].add(s[i], w[i]);
      // The chordal chunks mix quaternion and matrix samples.
      if (i % 2) {
        c_part[i % 3].add(s[i], w[i]);
      } else {
        c_part[i % 3].add(Eigen::Matrix3d(s[i].toRotationMatrix()), w[i]);
      }
    }
    e_part[1].merge(e_part[0]);
    e_part[1].merge(e_part[2]);
    c_part[0].merge(c_part[2]);
    c_part[0].merge(c_part[1]);
    const MeanResult batch = avg::quaternion_eigen_mean(s, base);
    const std::string what = "c = " + rotkit::format_number(c);
    for (const MeanResult& r : {e_one.result(), e_part[1].result(), c_one.result(), c_part[0].result()}) {
      EXPECT_LT(angle(r.rotation, batch.rotation), 1e-12) << what;
      EXPECT_LT(relative(r.effective_count, kish_reference(base)), 1e-13) << what;
      EXPECT_NEAR(r.uniqueness.eigengap, batch.uniqueness.eigengap, 1e-12) << what;
      EXPECT_TRUE(r.scatter_covariance.allFinite()) << what;
    }
    EXPECT_LT(relative(e_part[1].result().scatter_covariance, e_one.result().scatter_covariance), 1e-12) << what;
    EXPECT_LT(relative(c_part[0].result().scatter_covariance, c_one.result().scatter_covariance), 1e-12) << what;
  }
  // Chunks at scales 1e300 apart: the light chunk is negligible, as in one pass.
  avg::QuaternionEigenAccumulator heavy, light, one_pass;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double w = i < 30 ? 1e150 : 1e-150;
    (i < 30 ? heavy : light).add(s[i], w);
    one_pass.add(s[i], w);
  }
  light.merge(heavy);  // the small unit grows to the large one
  Weights w_heavy(s.size(), 0.0);
  for (std::size_t i = 0; i < 30; ++i) w_heavy[i] = 1.0;
  const MeanResult only_heavy = avg::quaternion_eigen_mean(s, w_heavy);
  EXPECT_LT(angle(light.result().rotation, only_heavy.rotation), 1e-12);
  EXPECT_LT(angle(one_pass.result().rotation, only_heavy.rotation), 1e-12);
  EXPECT_LT(relative(light.result().effective_count, 30.0), 1e-13);
  EXPECT_LT(relative(light.result().total_weight, 30e150), 1e-13);
}

}  // namespace
