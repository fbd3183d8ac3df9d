// Root cause 5 of the hardening issue: random rotations and noise models with
// extreme scales (perturb with sigma 1e300 rad gave NaN through exp of a
// tangent whose squared norm overflowed). Every finite scale >= 0 now gives
// unit rotations; bad scales are refused.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <random>

#include "core_test_util.h"
#include "rotkit/core/error.h"
#include "rotkit/core/random.h"

namespace rotkit::test {
namespace {

/// For sigma >> 2 pi the rotation angle of exp(e), e ~ N(0, sigma^2 I), is
/// |e| modulo 2 pi folded into [0, pi]: |e| has the slowly varying density
/// r^2 exp(-r^2 / 2 sigma^2), so the angle is uniform on [0, pi] (to
/// O(2 pi / sigma)), P(angle <= pi/2) = 1/2. (Not the Haar measure, whose
/// angle density is (1 - cos theta) / pi, P = (pi/2 - 1) / pi = 0.18.)
double fraction_below_half_pi(const std::vector<Eigen::Quaterniond>& qs) {
  int below = 0;
  for (const auto& q : qs) below += 2 * std::atan2(q.vec().norm(), std::abs(q.w())) <= pi<double>() / 2;
  return static_cast<double>(below) / qs.size();
}

TEST(HardeningRandom, GaussianPerturbationOfAnyFiniteSigmaIsAUnitRotation) {
  std::mt19937_64 rng(1101);
  const Eigen::Quaterniond base = random_quats<double>(1, 1102)[0];
  for (double sigma : {0.0, 1e-300, 1.0, 10.0, 1e4, 1e5, 1e155, 1e300, 1e307, DBL_MAX}) {
    std::vector<Eigen::Quaterniond> noise;
    for (int k = 0; k < 4000; ++k) {
      const Eigen::Quaterniond q = perturb_gaussian(base, sigma, rng);
      ASSERT_TRUE(q.coeffs().allFinite()) << sigma;
      ASSERT_NEAR(q.norm(), 1.0, 1e-15) << sigma;
      ASSERT_GE(q.w(), 0.0);
      noise.push_back(base.conjugate() * q);
    }
    if (sigma == 0.0) {
      EXPECT_LE(angle_between(noise[0], Eigen::Quaterniond::Identity()), 1e-15);
    }
    // Large sigma: the push-forward is the same distribution at every scale,
    // including where sigma z overflows (sigma near DBL_MAX).
    if (sigma >= 1e3) {
      EXPECT_NEAR(fraction_below_half_pi(noise), 0.5, 5 * std::sqrt(0.25 / 4000)) << sigma;
    }
  }
  // Float works too.
  const Eigen::Quaternionf qf = perturb_gaussian(Eigen::Quaternionf::Identity(), 1e300, rng);
  EXPECT_NEAR(qf.norm(), 1.0f, 1e-6f);
}

TEST(HardeningRandom, BadNoiseScalesAreRefused) {
  std::mt19937_64 rng(1103);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (double bad : {-1.0, -1e-300, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_THROW(perturb_gaussian(q, bad, rng), InvalidInput) << bad;
    EXPECT_THROW(gaussian_tangent(bad, rng), InvalidInput) << bad;
    EXPECT_THROW(perturb_bounded(q, bad, rng), InvalidInput) << bad;
    EXPECT_THROW(bounded_tangent(bad, rng), InvalidInput) << bad;
  }
  // A tangent sample beyond the largest double is refused, not returned as inf.
  bool threw = false;
  for (int k = 0; k < 20 && !threw; ++k) {
    try {
      const Eigen::Vector3d e = gaussian_tangent(DBL_MAX, rng);
      EXPECT_TRUE(e.allFinite());
    } catch (const InvalidInput&) {
      threw = true;
    }
  }
  EXPECT_TRUE(threw);
}

TEST(HardeningRandom, BoundedPerturbationOfAnyFiniteBoundIsAUnitRotation) {
  std::mt19937_64 rng(1104);
  for (double bound : {0.0, 1e-300, 3.0, 1e10, 1e300, DBL_MAX}) {
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d e = bounded_tangent(bound, rng);
      ASSERT_TRUE(e.allFinite());
      ASSERT_LE(norm_scale_free(e), bound * (1 + 1e-15));
      const Eigen::Quaterniond q = perturb_bounded(Eigen::Quaterniond::Identity(), bound, rng);
      ASSERT_TRUE(q.coeffs().allFinite()) << bound;
      ASSERT_NEAR(q.norm(), 1.0, 1e-15) << bound;
    }
  }
}

TEST(HardeningRandom, UniformRotationsAreUnitInDoubleAndFloat) {
  std::mt19937_64 rng(1105);
  for (int k = 0; k < 1000; ++k) {
    EXPECT_NEAR(uniform_rotation(rng).norm(), 1.0, 1e-15);
    EXPECT_NEAR(uniform_rotation<float>(rng).norm(), 1.0f, 1e-6f);
  }
}

}  // namespace
}  // namespace rotkit::test
