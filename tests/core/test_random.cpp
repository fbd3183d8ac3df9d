// Random rotations and noise models: statistics at fixed seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core_test_util.h"
#include "rotkit/core/random.h"

namespace rotkit::test {
namespace {

// Kolmogorov-Smirnov statistic sqrt(n) D_n of samples against a CDF.
template <typename Cdf>
double ks_statistic(std::vector<double> samples, const Cdf& cdf) {
  std::sort(samples.begin(), samples.end());
  const double n = static_cast<double>(samples.size());
  double d = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double f = cdf(samples[k]);
    d = std::max({d, f - k / n, (k + 1) / n - f});
  }
  return std::sqrt(n) * d;
}

// sqrt(n) D_n exceeds 1.63 with probability 1% under the null hypothesis.
constexpr double kKsCritical1Percent = 1.63;

TEST(UniformRotation, IsHaarDistributed) {
  std::mt19937_64 rng(91);
  const int n = 20000;
  Eigen::Matrix3d mean = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  std::vector<double> angles, cos_polar;
  for (int k = 0; k < n; ++k) {
    const Eigen::Quaterniond q = uniform_rotation(rng);
    ASSERT_NEAR(q.norm(), 1.0, 1e-15);
    ASSERT_GE(q.w(), 0.0);  // canonical
    const Eigen::Matrix3d r = q.toRotationMatrix();
    mean += r / n;
    second += r.cwiseAbs2() / n;
    angles.push_back(so3::log_quat(q).norm());
    cos_polar.push_back((r * Eigen::Vector3d::UnitZ()).z());  // image of a fixed vector
  }
  // E[R] = 0 under the Haar measure; each entry has variance 1/3.
  const double entry_sd = std::sqrt(1.0 / 3.0 / n);
  for (int k = 0; k < 9; ++k) EXPECT_LE(std::abs(mean.data()[k]), 5 * entry_sd) << "entry " << k;
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(second.data()[k], 1.0 / 3.0, 0.02) << "entry " << k;
  // The angle has density (1 - cos t) / pi on [0, pi]: CDF (t - sin t) / pi.
  const double ks_angle = ks_statistic(angles, [](double t) { return (t - std::sin(t)) / pi<double>(); });
  // R e_z is uniform on the sphere: its z is uniform on [-1, 1].
  const double ks_polar = ks_statistic(cos_polar, [](double z) { return (z + 1) / 2; });
  std::cout << "uniform_rotation, n = " << n << ": KS sqrt(n) D = " << ks_angle << " (angle), " << ks_polar
            << " (polar), 1% critical " << kKsCritical1Percent << "\n";
  ::testing::Test::RecordProperty("ks_angle", std::to_string(ks_angle));
  EXPECT_LT(ks_angle, kKsCritical1Percent);
  EXPECT_LT(ks_polar, kKsCritical1Percent);
  // The KS test has power: the angle of a uniform rotation is not uniform on [0, pi].
  EXPECT_GT(ks_statistic(angles, [](double t) { return t / pi<double>(); }), 5.0);
}

TEST(UniformRotation, IsReproducibleFromTheSeedAndWorksInFloat) {
  std::mt19937_64 a(92), b(92);
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(uniform_rotation(a).coeffs(), uniform_rotation(b).coeffs());
  }
  std::mt19937_64 c(92), d(92);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Quaternionf f = uniform_rotation<float>(c);
    EXPECT_NEAR(f.norm(), 1.0f, 1e-6f);
    EXPECT_LE((f.cast<double>().coeffs() - uniform_rotation(d).coeffs()).norm(), 1e-7);
  }
}

TEST(GaussianNoise, HasIsotropicVarianceSigmaSquaredPerAxis) {
  std::mt19937_64 rng(93);
  const int n = 20000;
  for (double sigma : {1e-3, 0.05, 0.3}) {
    double sum_sq = 0;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d e = gaussian_tangent(sigma, rng);
      sum_sq += e.squaredNorm();
      mean += e / n;
      cov += e * e.transpose() / n;
    }
    // |e|^2 / sigma^2 is chi-square with 3 degrees of freedom: mean 3, variance 6.
    const double mean_sq = sum_sq / n / (sigma * sigma);
    EXPECT_NEAR(mean_sq, 3.0, 5 * std::sqrt(6.0 / n)) << "sigma " << sigma;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(mean[i] / sigma, 0.0, 5 / std::sqrt(double(n)));
      for (int j = 0; j < 3; ++j)
        EXPECT_NEAR(cov(i, j) / (sigma * sigma), i == j ? 1.0 : 0.0, 5 * std::sqrt(2.0 / n));
    }
  }
  // perturb_gaussian is a right perturbation: the angle to the original is |e|.
  std::mt19937_64 r1(94), r2(94);
  const Eigen::Quaterniond q = random_quats<double>(1, 95)[0];
  for (int k = 0; k < 100; ++k) {
    const Eigen::Quaterniond noisy = perturb_gaussian(q, 0.1, r1);
    const Eigen::Vector3d e = gaussian_tangent(0.1, r2);
    EXPECT_LE(angle_between(noisy, Eigen::Quaterniond(q * so3::exp_quat(e))), 1e-15);
    EXPECT_GE(noisy.w(), 0.0);
  }
}

TEST(BoundedNoise, NeverExceedsTheBoundAndFillsIt) {
  std::mt19937_64 rng(96);
  const int n = 20000;
  for (double bound : {1e-6, 0.1, 1.0, pi<double>()}) {
    double max_angle = 0, sum = 0;
    Eigen::Vector3d mean_axis = Eigen::Vector3d::Zero();
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d e = bounded_tangent(bound, rng);
      const double a = e.norm();
      ASSERT_LE(a, bound * (1 + 1e-15));
      max_angle = std::max(max_angle, a);
      sum += a;
      if (a > 0) mean_axis += e / a / n;
    }
    EXPECT_GT(max_angle, 0.999 * bound);
    EXPECT_NEAR(sum / n / bound, 0.5, 5 * std::sqrt(1.0 / 12 / n));  // uniform on [0, bound]
    EXPECT_LE(mean_axis.norm(), 5 * std::sqrt(1.0 / n));             // isotropic axis
  }
  const Eigen::Quaterniond q = random_quats<double>(1, 97)[0];
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Quaterniond noisy = perturb_bounded(q, 0.2, rng);
    ASSERT_LE(angle_between(noisy, q), 0.2 + 1e-15);
  }
}

}  // namespace
}  // namespace rotkit::test
