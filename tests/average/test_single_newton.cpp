// The robust means' early Newton passes in single precision
// (m_estimator_sums_single): their sums must be the double ones at the point
// they report (`base`), to float rounding, on the AVX2 and the portable
// kernel, in every range of the angle (0, the range switches at pi/4 and
// 3 pi/4, pi) and for either quaternion sign; Newton with them must reach the
// same minimizer in the same number of passes, and the means that use them
// must return a fixed point of double-precision Newton over every sample
// with statistics that are the direct double computation's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../../average/src/m_estimator.h"
#include "../../average/src/mean_internal.h"
#include "average_test_util.h"
#include "rotkit/core/detail/simd_dispatch.h"

namespace single_newton_test {

using namespace rotkit_test;
namespace avg = rotkit::average;
namespace ad = rotkit::average::detail;
using rotkit::LossKind;

constexpr LossKind kSingleKinds[] = {LossKind::huber, LossKind::soft_l1, LossKind::cauchy, LossKind::arctan,
                                     LossKind::geman_mcclure};

// The Newton sums at `mean` from their definition (m_estimator.h's MSums),
// independently of the kernels: e = so3::log_quat(mean^-1 q), the loss from
// core's RobustLoss::evaluate, (theta/2) cot(theta/2) from std::tan.
struct Reference {
  Eigen::Vector3d pull = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
};
Reference reference_sums(const Samples& s, const Weights& w, const Eigen::Quaterniond& mean,
                         const rotkit::RobustLoss& loss, std::vector<double>* thetas = nullptr) {
  Reference r;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double wi = w.empty() ? 1.0 : w[i];
    const Eigen::Vector3d e = rotkit::so3::log_quat(Eigen::Quaterniond(mean.conjugate() * s[i]));
    const double theta = e.norm();
    if (thetas) thetas->push_back(theta);
    if (wi == 0) continue;
    double rho[3];
    loss.evaluate(theta * theta, rho);
    const double omega = rho[1], f2 = rho[1] + theta * theta * 2.0 * rho[2];
    r.pull += wi * omega * e;
    if (theta == 0) {
      r.hessian += wi * omega * Eigen::Matrix3d::Identity();
      continue;
    }
    const Eigen::Vector3d u = e / theta;
    const double c = 0.5 * theta / std::tan(0.5 * theta);
    r.hessian += wi * (f2 * u * u.transpose() + omega * c * (Eigen::Matrix3d::Identity() - u * u.transpose()));
  }
  return r;
}

std::vector<rotkit::simd::Path> paths() { return rotkit::simd::available_paths(); }

ad::Prepared prepared(const Samples& s, const Weights& w) {
  avg::MeanOptions o;
  return ad::prepare(avg::SampleSpan(s), w, "test", o);
}

TEST(SingleNewton, SumsMatchTheDefinitionInEveryRangeAndSign) {
  // Each angle 8 times (the AVX2 kernel takes 8 samples at a time; fewer go
  // to the portable loop), about one axis, half of them with the sign of q
  // flipped; the estimate a generic rotation.
  std::mt19937_64 rng(3);
  const Eigen::Quaterniond mean = rotkit::uniform_rotation<double>(rng);
  const double angles[] = {0.0, 1e-20, 1e-7, 0.3, 0.785, 0.7854, 0.786, 1.5, 2.356, 2.3562, 2.357,
                           3.0, kPi - 1e-4, kPi - 1e-7, kPi};
  for (const double a_rad : angles) {
    Samples s;
    const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
    for (int k = 0; k < 8; ++k) {
      Eigen::Quaterniond q = mean * rotkit::so3::exp_quat(Eigen::Vector3d(a_rad * axis));
      if (k % 2) q.coeffs() = -q.coeffs();
      s.push_back(q);
    }
    const ad::Prepared in = prepared(s, {});
    for (const LossKind kind : kSingleKinds) {
      const rotkit::RobustLoss loss{kind, 0.4};
      for (const rotkit::simd::Path path : paths()) {
        const rotkit::simd::ScopedPath scoped(path);
        Eigen::Quaterniond base;
        const ad::MSums got = ad::m_estimator_sums_single(in, mean, &base, ad::Influence{false, loss});
        EXPECT_LE(angle(base, mean), 3e-7);  // float rounding of each coefficient
        EXPECT_NEAR(base.norm(), 1.0, 1e-15);
        const Reference ref = reference_sums(s, {}, base, loss);
        const std::string what = std::string(rotkit::to_string(kind)) + " angle " + std::to_string(a_rad) + " " +
                                 rotkit::simd::to_string(path);
        // Float rounding of each term (~1e-7 relative; the angle near pi
        // from a float w of ~1e-7 absolute).
        const double scale = 8.0 * (1.0 + a_rad);
        // Within ~1e-7 of pi the sign of a float w, and so of e, is rounding:
        // the direction of the pull is not resolved there (nor defined at pi).
        if (a_rad <= kPi - 1e-4) {
          EXPECT_LE((got.pull - ref.pull).norm(), 1e-6 * scale) << what;
        }
        EXPECT_LE((got.hessian - ref.hessian).norm(), 1e-6 * std::max(scale, ref.hessian.norm())) << what;
        EXPECT_TRUE(got.pull.allFinite() && got.hessian.allFinite()) << what;
      }
    }
  }
}

// Readings with the hard cases mixed in: a 10-degree cluster, 15% uniform
// outliers, readings near pi from the cluster's centre, every other sign
// flipped, and weights (some zero) when `weighted`.
void hard_readings(std::size_t n, bool weighted, double near_pi_band_rad, std::mt19937_64& rng, Samples* s,
                   Weights* w, Eigen::Quaterniond* center) {
  *center = rotkit::uniform_rotation<double>(rng);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  s->clear();
  w->clear();
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Quaterniond q;
    const double u = unit(rng);
    if (u < 0.15) {
      q = rotkit::uniform_rotation<double>(rng);
    } else if (u < 0.2) {
      // Within near_pi_band_rad of pi from the centre (and beyond half of it).
      // Drawn in sequence (a constructor's arguments are evaluated in an
      // unspecified order: clang and GCC would see other readings).
      Eigen::Vector3d axis;
      for (int c = 0; c < 3; ++c) axis[c] = unit(rng) - 0.5;
      const double theta = kPi - near_pi_band_rad * (0.5 + 0.5 * unit(rng));
      q = *center * rotkit::so3::exp_quat(Eigen::Vector3d(theta * axis.normalized()));
    } else {
      q = rotkit::perturb_gaussian(*center, 10 * kRadiansPerDegree, rng);
    }
    if (i % 2) q.coeffs() = -q.coeffs();
    s->push_back(q);
    if (weighted) w->push_back(i % 11 == 0 ? 0.0 : 0.1 + 2.0 * unit(rng));
  }
}

TEST(SingleNewton, NewtonReachesTheSameMinimizerInTheSamePasses) {
  // From a start 0.005 rad off (a subsample's start is ~1e-3 to 1e-2 off;
  // the readings near pi stay on their side of the cut locus on the way):
  // the passes in single precision must cost no update and move the answer
  // by no more than the tolerance; the final check is a double pass.
  std::mt19937_64 rng(17);
  for (const bool weighted : {false, true}) {
    Samples s;
    Weights w;
    Eigen::Quaterniond center;
    hard_readings(4000, weighted, 0.1, rng, &s, &w, &center);
    const ad::Prepared in = prepared(s, w);
    const Eigen::Quaterniond start = center * rotkit::so3::exp_quat(Eigen::Vector3d(0.003, -0.0025, 0.0028));
    std::size_t references_converged = 0;
    for (const LossKind kind : kSingleKinds) {
      const ad::Influence f{false, rotkit::RobustLoss{kind, 5 * kRadiansPerDegree}};
      auto none = [](const Eigen::Quaterniond&) { return ad::MSums{}; };
      const ad::NewtonOutcome ref = ad::newton_iterate(in, start, f, 1e-12, 20, false, none);
      references_converged += ref.converged;
      // Double Newton may fail from this start (Huber on these readings: its
      // second step is refused); robust_mean then goes on with IRLS. Where
      // it converges, the float passes must reach the same minimizer in the
      // same updates; either way, an answer they call converged must be a
      // fixed point of double Newton over every sample.
      for (const rotkit::simd::Path path : paths()) {
        const rotkit::simd::ScopedPath scoped(path);
        const std::string what = std::string(rotkit::to_string(kind)) + (weighted ? " weighted " : " ") +
                                 rotkit::simd::to_string(path);
        const ad::NewtonOutcome got = ad::newton_iterate(in, start, f, 1e-12, 20, false, none, false,
                                                         std::numeric_limits<double>::infinity(), true);
        if (ref.converged) {
          EXPECT_TRUE(got.converged) << what;
          EXPECT_EQ(got.updates, ref.updates) << what;
          EXPECT_LE(angle(got.mean, ref.mean), 1e-12) << what;
        }
        if (!got.converged) continue;
        // A fixed point of double Newton over every sample: its step there.
        const ad::MSums at = ad::m_estimator_sums(in, got.mean, f, true);
        EXPECT_LE(at.hessian.llt().solve(at.pull).norm(), 1e-12) << what;
      }
    }
    // Not a test of nothing: double Newton converges for all kinds but at most one.
    EXPECT_GE(references_converged + 1, std::size(kSingleKinds)) << (weighted ? "weighted" : "unweighted");
  }
}

TEST(SingleNewton, RobustMeansAreDoubleFixedPointsWithDirectStatistics) {
  // Through robust_mean's large-input path (subsample, then Newton with its
  // first passes in single precision), on both kernels.
  std::mt19937_64 rng(29);
  Samples s;
  Weights w;
  Eigen::Quaterniond center;
  hard_readings(17000, true, 1e-3, rng, &s, &w, &center);  // above the 16384 samples where the subsample starts
  for (const LossKind kind : {LossKind::arctan, LossKind::geman_mcclure}) {
    avg::RobustMeanOptions o;
    o.loss = {kind, 5 * kRadiansPerDegree};
    o.subsample_min_count = 0;
    std::vector<MeanResult> results;
    for (const rotkit::simd::Path path : paths()) {
      const rotkit::simd::ScopedPath scoped(path);
      results.push_back(avg::robust_mean(s, w, o));
      ASSERT_TRUE(results.back().converged) << rotkit::to_string(kind) << " " << rotkit::simd::to_string(path);
    }
    const MeanResult& r = results.front();
    // The Newton step of the definition's sums (double, every sample) at
    // the answer: within the tolerance.
    std::vector<double> theta;
    const Reference ref = reference_sums(s, w, r.rotation, o.loss, &theta);
    EXPECT_LE(ref.hessian.llt().solve(ref.pull).norm(), 1e-12) << rotkit::to_string(kind);
    // Statistics: the direct computation at the returned rotation.
    double sw = 0, sq = 0, mx = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!(w[i] > 0)) continue;
      sw += w[i];
      sq += w[i] * theta[i] * theta[i];
      mx = std::max(mx, theta[i]);
    }
    EXPECT_NEAR(r.rms_residual_rad, std::sqrt(sq / sw), 1e-13);
    EXPECT_NEAR(r.max_residual_rad, mx, 1e-13);
    ASSERT_EQ(r.residuals_rad.size(), s.size());
    for (std::size_t i = 0; i < s.size(); i += 37) EXPECT_NEAR(r.residuals_rad[i], theta[i], 1e-13);
    // The other kernel: the same minimizer and statistics.
    for (const MeanResult& other : results) {
      EXPECT_LE(angle(other.rotation, r.rotation), 1e-12) << rotkit::to_string(kind);
      EXPECT_NEAR(other.rms_residual_rad, r.rms_residual_rad, 1e-13);
      EXPECT_NEAR(other.median_residual_rad, r.median_residual_rad, 1e-12);
      EXPECT_EQ(other.iterations, r.iterations);
    }
  }
}

TEST(SingleNewton, AppliesOnlyWhereFloatHoldsTheLoss) {
  EXPECT_TRUE(ad::single_precision_applies(ad::Influence{false, {LossKind::arctan, 0.1}}));
  EXPECT_FALSE(ad::single_precision_applies(ad::Influence{true, {LossKind::arctan, 0.1}}));  // L1
  EXPECT_FALSE(ad::single_precision_applies(ad::Influence{false, {LossKind::tukey, 0.1}}));
  EXPECT_FALSE(ad::single_precision_applies(ad::Influence{false, {LossKind::truncated_least_squares, 0.1}}));
  EXPECT_FALSE(ad::single_precision_applies(ad::Influence{false, {LossKind::none, 1.0}}));
  EXPECT_FALSE(ad::single_precision_applies(ad::Influence{false, {LossKind::cauchy, 1e-5}}));
  EXPECT_FALSE(ad::single_precision_applies(ad::Influence{false, {LossKind::cauchy, 1e5}}));
}

}  // namespace single_newton_test
