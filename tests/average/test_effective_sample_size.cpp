// Correlated standard errors (effective_sample_size.h) against what AR(1)
// noise is known to give: tau = (1 + phi) / (1 - phi), n_eff = n (1 - phi) /
// (1 + phi), and the standard error of the mean against the spread of the
// means of many independent replicate series (Monte Carlo).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "rotkit/average/effective_sample_size.h"
#include "rotkit/average/mean.h"
#include "rotkit/core/error.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace average {
namespace {

// Stationary AR(1): x_0 ~ N(0, s^2 / (1 - phi^2)), x_t = phi x_{t-1} + e_t.
std::vector<double> ar1(std::size_t n, double phi, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, sigma);
  std::vector<double> x(n);
  x[0] = normal(rng) / std::sqrt(1 - phi * phi);
  for (std::size_t i = 1; i < n; ++i) x[i] = phi * x[i - 1] + normal(rng);
  return x;
}

// Readings R_i = R0 exp(e_i) with each tangent axis an independent AR(1)
// series of its own coefficient.
Samples ar1_rotations(const Eigen::Quaterniond& r0, std::size_t n, const Eigen::Vector3d& phi, double sigma_rad,
                      std::mt19937_64& rng) {
  std::vector<double> axes[3];
  for (int k = 0; k < 3; ++k) axes[k] = ar1(n, phi[k], sigma_rad, rng);
  Samples out(n);
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = r0 * so3::exp_quat(Eigen::Vector3d(axes[0][i], axes[1][i], axes[2][i]));
  }
  return out;
}

TEST(GeyerAutocorrelation, Ar1TauMatchesClosedForm) {
  std::mt19937_64 rng(17);
  for (double phi : {0.0, 0.5, 0.9}) {
    const std::size_t n = 10000;
    double tau_sum = 0;
    const int reps = 20;
    for (int r = 0; r < reps; ++r) tau_sum += geyer_autocorrelation(ar1(n, phi, 1.0, rng)).autocorrelation_time;
    const double expected = (1 + phi) / (1 - phi);
    EXPECT_NEAR(tau_sum / reps / expected, 1.0, 0.1) << "phi " << phi;
  }
}

TEST(GeyerAutocorrelation, EffectiveSampleSizeOfAr1) {
  std::mt19937_64 rng(3);
  const std::size_t n = 10000;
  const double phi = 0.8;
  double ess = 0;
  const int reps = 20;
  for (int r = 0; r < reps; ++r) ess += geyer_autocorrelation(ar1(n, phi, 2.0, rng)).effective_sample_size;
  EXPECT_NEAR(ess / reps, n * (1 - phi) / (1 + phi), 0.1 * n * (1 - phi) / (1 + phi));
}

TEST(GeyerAutocorrelation, WhiteNoiseHasEssNearN) {
  std::mt19937_64 rng(5);
  const std::size_t n = 5000;
  for (int r = 0; r < 10; ++r) {
    const SeriesAutocorrelation a = geyer_autocorrelation(ar1(n, 0.0, 1.0, rng));
    EXPECT_GT(a.effective_sample_size, 0.75 * n);
    EXPECT_LT(a.effective_sample_size, 1.35 * n);
  }
}

TEST(GeyerAutocorrelation, ConstantAndAlternatingSeries) {
  const SeriesAutocorrelation c = geyer_autocorrelation(std::vector<double>(100, 2.5));
  EXPECT_EQ(c.variance, 0.0);
  EXPECT_EQ(c.autocorrelation_time, 1.0);
  std::vector<double> alt(100);
  for (std::size_t i = 0; i < alt.size(); ++i) alt[i] = i % 2 ? 1.0 : -1.0;
  const SeriesAutocorrelation a = geyer_autocorrelation(alt);
  // Antithetic: the mean is known better than independence says, bounded.
  EXPECT_LE(a.autocorrelation_time, 1.0);
  EXPECT_GE(a.autocorrelation_time, 1.0 / 100);
}

TEST(GeyerAutocorrelation, BadInput) {
  EXPECT_THROW(geyer_autocorrelation({}), InvalidInput);
  EXPECT_THROW(geyer_autocorrelation({1.0}), InvalidInput);
  EXPECT_THROW(geyer_autocorrelation({1.0, NAN, 2.0}), InvalidInput);
  EXPECT_THROW(geyer_autocorrelation({1.0, INFINITY}), InvalidInput);
}

// The standard error against Monte Carlo: the spread of the means of many
// independent replicate series about the true rotation, per tangent axis.
TEST(CorrelatedStandardError, Ar1RotationsAgreeWithMonteCarlo) {
  std::mt19937_64 rng(2024);
  const Eigen::Quaterniond r0 = so3::exp_quat(Eigen::Vector3d(0.3, -1.1, 2.0));
  const Eigen::Vector3d phi(0.0, 0.6, 0.9);
  const std::size_t n = 1500;
  const double sigma = 0.01;  // rad per innovation
  const int reps = 200;
  Eigen::Vector3d mc_sq = Eigen::Vector3d::Zero(), corr_sq = Eigen::Vector3d::Zero(),
                  indep_sq = Eigen::Vector3d::Zero(), batch_sq = Eigen::Vector3d::Zero();
  int warnings = 0;
  for (int r = 0; r < reps; ++r) {
    const Samples s = ar1_rotations(r0, n, phi, sigma, rng);
    const MeanResult mean = chordal_mean(s);
    const CorrelatedError e = correlated_standard_error(s, mean);
    // The error of the mean in the right tangent space of the truth (= that of
    // the mean to first order in the spread).
    const Eigen::Vector3d err = so3::log_quat(Eigen::Quaterniond(r0.conjugate() * mean.rotation));
    mc_sq += err.cwiseProduct(err);
    corr_sq += e.correlated_standard_error_rad.cwiseProduct(e.correlated_standard_error_rad);
    indep_sq += e.independent_standard_error_rad.cwiseProduct(e.independent_standard_error_rad);
    batch_sq += e.batch_means_standard_error_rad.cwiseProduct(e.batch_means_standard_error_rad);
    warnings += e.correlated ? 1 : 0;
    if (r == 0) {
      for (int k = 0; k < 3; ++k) {
        const double expected_ess = n * (1 - phi[k]) / (1 + phi[k]);
        EXPECT_NEAR(e.effective_sample_size[k], expected_ess, 0.35 * expected_ess) << "axis " << k;
      }
      EXPECT_DOUBLE_EQ(e.effective_count, e.effective_sample_size.minCoeff());
    }
  }
  const Eigen::Vector3d mc = (mc_sq / reps).cwiseSqrt();
  const Eigen::Vector3d corr = (corr_sq / reps).cwiseSqrt();
  const Eigen::Vector3d indep = (indep_sq / reps).cwiseSqrt();
  const Eigen::Vector3d batch = (batch_sq / reps).cwiseSqrt();
  std::printf("correlated SE / Monte Carlo per axis (phi 0, 0.6, 0.9): %.3f %.3f %.3f; batch means: %.3f %.3f %.3f\n",
              corr[0] / mc[0], corr[1] / mc[1], corr[2] / mc[2], batch[0] / mc[0], batch[1] / mc[1], batch[2] / mc[2]);
  for (int k = 0; k < 3; ++k) {
    // 200 replicates: the Monte Carlo SE itself is known to ~5%.
    EXPECT_NEAR(corr[k] / mc[k], 1.0, 0.15) << "axis " << k << " phi " << phi[k];
    EXPECT_NEAR(batch[k] / mc[k], 1.0, 0.2) << "axis " << k << " phi " << phi[k];
    // The independent one is off by sqrt(tau) = sqrt((1 + phi) / (1 - phi)).
    EXPECT_NEAR(mc[k] / indep[k], std::sqrt((1 + phi[k]) / (1 - phi[k])),
                0.15 * std::sqrt((1 + phi[k]) / (1 - phi[k])))
        << "axis " << k;
  }
  // phi = 0.9 on one axis: sqrt(19) = 4.4x, far over the 2x warning.
  EXPECT_EQ(warnings, reps);
}

TEST(CorrelatedStandardError, IndependentReadingsDoNotWarn) {
  std::mt19937_64 rng(8);
  const Eigen::Quaterniond r0 = so3::exp_quat(Eigen::Vector3d(-0.4, 0.2, 0.1));
  int warnings = 0;
  for (int r = 0; r < 30; ++r) {
    const Samples s = ar1_rotations(r0, 3000, Eigen::Vector3d::Zero(), 0.02, rng);
    const MeanResult mean = karcher_mean(s);
    const CorrelatedError e = correlated_standard_error(s, mean);
    EXPECT_GT(e.effective_count, 0.7 * 3000);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(e.effective_sample_size[k] / 3000.0, 1.0, 0.3);
      EXPECT_NEAR(e.correlated_standard_error_rad[k] / e.independent_standard_error_rad[k], 1.0, 0.2);
    }
    warnings += e.correlated ? 1 : 0;
    EXPECT_TRUE(e.warning.empty() || e.correlated);
  }
  EXPECT_EQ(warnings, 0);
}

TEST(CorrelatedStandardError, WarningNamesTheAxis) {
  std::mt19937_64 rng(9);
  const Samples s = ar1_rotations(Eigen::Quaterniond::Identity(), 4000, Eigen::Vector3d(0, 0, 0.95), 0.01, rng);
  const CorrelatedError e = correlated_standard_error(s, chordal_mean(s));
  ASSERT_TRUE(e.correlated);
  EXPECT_GT(e.max_ratio, 2.0);
  EXPECT_NE(e.warning.find("axis z"), std::string::npos) << e.warning;
  // A looser threshold silences it.
  CorrelatedErrorOptions loose;
  loose.warn_ratio = 100;
  EXPECT_FALSE(correlated_standard_error(s, chordal_mean(s), {}, loose).correlated);
}

TEST(CorrelatedStandardError, UnitWeightsChangeNothingAndBadInputIsRefused) {
  std::mt19937_64 rng(10);
  const Samples s = ar1_rotations(Eigen::Quaterniond::Identity(), 500, Eigen::Vector3d(0.5, 0.5, 0.5), 0.01, rng);
  const MeanResult m = chordal_mean(s);
  const CorrelatedError plain = correlated_standard_error(s, m);
  const CorrelatedError weighted = correlated_standard_error(s, m, Weights(s.size(), 3.0));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(plain.autocorrelation_time[k], weighted.autocorrelation_time[k], 1e-9);
  }
  EXPECT_THROW(correlated_standard_error(Samples{Eigen::Quaterniond::Identity()}, m), InvalidInput);
  EXPECT_THROW(correlated_standard_error(s, m, Weights(3, 1.0)), InvalidInput);
  EXPECT_THROW(correlated_standard_error(s, m, Weights(s.size(), 0.0)), InvalidInput);
  Weights bad(s.size(), 1.0);
  bad[4] = NAN;
  EXPECT_THROW(correlated_standard_error(s, m, bad), InvalidInput);
}

}  // namespace
}  // namespace average
}  // namespace rotkit
