// tukey and tls on large inputs: the iterations over the active samples
// (active_subset) and Newton's cut first steps must give the minimizer of the
// plain IRLS over every sample run to convergence, with honest flags; the
// active set's sums must be the full data's wherever it is valid.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../../average/src/m_estimator.h"
#include "rotkit/core/detail/loss_slope.h"
#include "../../average/src/mean_internal.h"
#include "average_test_util.h"

namespace active_set_test {

using namespace rotkit_test;
namespace avg = rotkit::average;
namespace ad = rotkit::average::detail;
using rotkit::LossKind;

constexpr std::size_t kActiveN = 20000;  // above the 16384 samples where the subsample starts

Samples active_cluster(std::size_t n, double sigma_rad, const Eigen::Quaterniond& center, std::mt19937_64& rng) {
  Samples s;
  for (std::size_t i = 0; i < n; ++i) s.push_back(rotkit::perturb_gaussian(center, sigma_rad, rng));
  return s;
}

TEST(ActiveSet, HalfRhoIsHalfOfCoreRho) {
  for (const LossKind kind : rotkit::kAllLossKinds) {
    const rotkit::RobustLoss loss{kind, 0.3};
    for (double s : {0.0, 1e-300, 1e-20, 1e-4, 0.0899, 0.09, 0.0901, 0.5, 2.0, 9.8696}) {
      const double f = rotkit::detail::with_loss_kind(kind, [&](auto tag) {
        return ad::half_rho<decltype(tag)::kind>(s, loss.scale, loss.scale * loss.scale);
      });
      EXPECT_DOUBLE_EQ(f, 0.5 * loss.rho(s)) << rotkit::to_string(kind) << " s=" << s;
    }
  }
}

/// kActiveN 10-degree readings about a random centre, and weights in [0, 2)
/// with every `zero_every`-th one 0 (drawn after the readings).
struct WeightedCluster {
  Eigen::Quaterniond center;
  Samples samples;
  Weights weights;
};
WeightedCluster weighted_cluster(std::uint64_t seed, std::size_t zero_every) {
  std::mt19937_64 rng(seed);
  WeightedCluster c;
  c.center = rotkit::uniform_rotation<double>(rng);
  c.samples = active_cluster(kActiveN, 10 * kRadiansPerDegree, c.center, rng);
  std::uniform_real_distribution<double> u(0.0, 2.0);
  for (std::size_t i = 0; i < kActiveN; ++i) c.weights.push_back(i % zero_every == 0 ? 0.0 : u(rng));
  return c;
}

// The active set's sums equal the full data's (cost included) at estimates
// closer than the margin to its centre; the cost is the direct sum.
TEST(ActiveSet, SumsEqualTheFullDataWithinTheMargin) {
  const WeightedCluster c = weighted_cluster(3, 5);
  const Eigen::Quaterniond& center = c.center;
  const Samples& s = c.samples;
  const Weights& w = c.weights;
  for (const LossKind kind : {LossKind::tukey, LossKind::truncated_least_squares}) {
    avg::RobustMeanOptions o;
    o.loss = {kind, 5 * kRadiansPerDegree};
    const ad::Prepared in = ad::prepare(avg::SampleSpan(s), w, "test", o);
    ad::Prepared active;
    double margin = 0;
    ASSERT_TRUE(ad::active_subset(in, center, o.loss, &active, &margin));
    EXPECT_LE(active.samples().size(), kActiveN / 8);
    EXPECT_GT(active.samples().size(), 0u);
    const ad::Influence f{false, o.loss};
    for (const double along : {0.0, 0.5, 0.95}) {
      const Eigen::Quaterniond at = center * rotkit::so3::exp_quat(Eigen::Vector3d(Eigen::Vector3d(0.6, -0.48, 0.64) * (along * margin)));
      const ad::MSums full = ad::m_estimator_sums(in, at, f, true, true);
      const ad::MSums part = ad::m_estimator_sums(active, at, f, true, true);
      const std::string what = std::string(rotkit::to_string(kind)) + " at " + std::to_string(along) + " margin";
      EXPECT_LE((full.pull - part.pull).norm(), 1e-12 * full.pull.norm() + 1e-12) << what;
      EXPECT_NEAR(full.omega_sum, part.omega_sum, 1e-12 * full.omega_sum) << what;
      EXPECT_LE((full.hessian - part.hessian).norm(), 1e-12 * full.hessian.norm()) << what;
      EXPECT_NEAR(full.cost, part.cost, 1e-12 * full.cost) << what;
      // The cost against the direct sum of w rho(theta^2) / 2 (scaled weights).
      double direct = 0;
      for (std::size_t i = 0; i < kActiveN; ++i) {
        const double t = angle(at, s[i]);
        direct += in.weight(i) * 0.5 * o.loss.rho(t * t);
      }
      EXPECT_NEAR(full.cost, direct, 1e-10 * direct) << what;
    }
  }
  // No compact support, or too many samples within even the smallest margin.
  avg::RobustMeanOptions o;
  const ad::Prepared in = ad::prepare(avg::SampleSpan(s), {}, "test", o);
  ad::Prepared active;
  double margin = 0;
  EXPECT_FALSE(ad::active_subset(in, center, rotkit::RobustLoss{LossKind::cauchy, 0.1}, &active, &margin));
  EXPECT_FALSE(ad::active_subset(in, center, rotkit::RobustLoss{LossKind::tukey, 0.5}, &active, &margin));
}

// Narrowed in place around a moved centre (narrow_active_subset): exactly
// the samples of the full input within scale + the narrow margin of the new
// centre, in their order, and the full data's sums within that margin.
TEST(ActiveSet, NarrowedSetIsTheFullDataScreenedAroundTheNewCentre) {
  const WeightedCluster c = weighted_cluster(11, 7);
  const Eigen::Quaterniond& center = c.center;
  const Samples& s = c.samples;
  const Weights& w = c.weights;
  for (const bool weighted : {false, true}) {
    for (const LossKind kind : {LossKind::tukey, LossKind::truncated_least_squares}) {
      avg::RobustMeanOptions o;
      o.loss = {kind, 5 * kRadiansPerDegree};
      const ad::Prepared in = ad::prepare(avg::SampleSpan(s), weighted ? w : Weights{}, "test", o);
      ad::Prepared active;
      double margin = 0;
      ASSERT_TRUE(ad::active_subset(in, center, o.loss, &active, &margin));
      const std::size_t before = active.samples().size();
      // Moved by 3/4 of the margin, narrowed to 1/8 of it (7/8 in all: within).
      const double narrow = margin / 8;
      const Eigen::Quaterniond moved =
          center * rotkit::so3::exp_quat(Eigen::Vector3d(Eigen::Vector3d(-0.36, 0.8, 0.48) * (0.75 * margin)));
      ad::narrow_active_subset(&active, moved, o.loss, narrow);
      const std::string what = std::string(rotkit::to_string(kind)) + (weighted ? " weighted" : " unweighted");
      // Brute force: the samples within scale + narrow of `moved`, in order.
      std::vector<std::size_t> expected;
      for (std::size_t i = 0; i < kActiveN; ++i) {
        if (std::abs(moved.coeffs().dot(in.samples()[i].coeffs())) > std::cos(0.5 * (o.loss.scale + narrow))) {
          expected.push_back(i);
        }
      }
      ASSERT_EQ(active.samples().size(), expected.size()) << what;
      EXPECT_LT(active.samples().size(), before) << what;
      for (std::size_t k = 0; k < expected.size(); ++k) {
        ASSERT_EQ(active.samples()[k].coeffs(), in.samples()[expected[k]].coeffs()) << what << " sample " << k;
        ASSERT_EQ(active.weight(k), in.weight(expected[k])) << what << " sample " << k;
      }
      const ad::Influence f{false, o.loss};
      for (const double along : {0.0, 0.5, 0.95}) {
        const Eigen::Quaterniond at =
            moved * rotkit::so3::exp_quat(Eigen::Vector3d(Eigen::Vector3d(0.6, -0.48, 0.64) * (along * narrow)));
        const ad::MSums full = ad::m_estimator_sums(in, at, f, true, true);
        const ad::MSums part = ad::m_estimator_sums(active, at, f, true, true);
        EXPECT_LE((full.pull - part.pull).norm(), 1e-12 * full.pull.norm() + 1e-12) << what << " " << along;
        EXPECT_NEAR(full.omega_sum, part.omega_sum, 1e-12 * full.omega_sum) << what << " " << along;
        EXPECT_LE((full.hessian - part.hessian).norm(), 1e-12 * full.hessian.norm()) << what << " " << along;
        EXPECT_NEAR(full.cost, part.cost, 1e-12 * full.cost) << what << " " << along;
      }
    }
  }
}

struct Case {
  std::string name;
  Samples samples;
  Weights weights;
  double scale;
};

std::vector<Case> active_cases() {
  std::mt19937_64 rng(2025);
  const Eigen::Quaterniond center = rotkit::uniform_rotation<double>(rng);
  std::vector<Case> out;
  const Samples ten = active_cluster(kActiveN, 10 * kRadiansPerDegree, center, rng);
  for (const double deg : {2.5, 5.0, 10.0, 20.0}) out.push_back({"10 deg, scale " + std::to_string(deg), ten, {}, deg});
  {
    Case c{"30% uniform outliers", active_cluster(kActiveN * 7 / 10, 4 * kRadiansPerDegree, center, rng), {}, 5.0};
    while (c.samples.size() < kActiveN) c.samples.push_back(rotkit::uniform_rotation<double>(rng));
    out.push_back(c);
  }
  {
    Case c{"weighted", ten, {}, 5.0};
    std::uniform_real_distribution<double> w(0.0, 3.0);
    for (std::size_t i = 0; i < kActiveN; ++i) c.weights.push_back(i % 7 == 0 ? 0.0 : w(rng));
    out.push_back(c);
  }
  // Near pi: a 10-degree cluster about a rotation of 179 degrees (q and -q
  // mixed), with samples on both sides of the cut locus of the identity.
  {
    const Eigen::Quaterniond far = rotkit::so3::exp_quat(Eigen::Vector3d(0, 0, 179 * kRadiansPerDegree));
    Case c{"near pi", active_cluster(kActiveN, 10 * kRadiansPerDegree, far, rng), {}, 5.0};
    for (std::size_t i = 0; i < kActiveN; i += 2) c.samples[i].coeffs() *= -1.0;
    out.push_back(c);
  }
  return out;
}

// The answer is a fixed point of the plain IRLS over every sample (started
// there, it does not move), the converged flag says so (the full data's
// gradient vanishes), and where the minimum is well separated (Tukey at or
// above the spread, the outlier set) it is the plain iteration's answer from
// the L1 median. tls's cost is piecewise quadratic: every self-consistent
// inlier set is a fixed point, and starts a few hundredths of a radian apart
// may settle on different ones (as they did before the active set).
TEST(ActiveSet, TukeyAndTlsAreFixedPointsOfTheFullIrls) {
  int compared = 0, checked = 0;
  for (const Case& c : active_cases()) {
    for (const LossKind kind : {LossKind::tukey, LossKind::truncated_least_squares}) {
      avg::RobustMeanOptions o;
      o.loss = {kind, c.scale * kRadiansPerDegree};
      avg::RobustMeanOptions ref_options = o, fast_options = o;
      ref_options.subsample_min_count = std::numeric_limits<std::size_t>::max();  // plain IRLS over every sample
      ref_options.max_iterations = 20000;
      ref_options.tolerance_rad = 1e-14;
      fast_options.subsample_min_count = 0;
      const std::string what = std::string(rotkit::to_string(kind)) + " " + c.name;
      const MeanResult fast = avg::robust_mean(c.samples, c.weights, fast_options);
      if (!fast.converged) continue;
      ++checked;
      EXPECT_LE(fast.final_gradient_norm, 1e-11) << what;
      EXPECT_LE(fast.iterations, 160) << what;
      const ad::Prepared in = ad::prepare(avg::SampleSpan(c.samples), c.weights, "test", ref_options);
      const ad::IterationOutcome again = ad::robust_irls(in, fast.rotation, ref_options);
      EXPECT_TRUE(again.converged) << what;
      EXPECT_LE(angle(again.mean, fast.rotation), 1e-10) << what;
      if (kind == LossKind::tukey && (c.scale >= 10 || c.name == "30% uniform outliers")) {
        const MeanResult ref = avg::robust_mean(c.samples, c.weights, ref_options);
        ASSERT_TRUE(ref.converged) << what;
        EXPECT_LE(angle(fast.rotation, ref.rotation), 1e-10) << what;
        EXPECT_EQ(fast.outlier_indices, ref.outlier_indices) << what;
        EXPECT_NEAR(fast.rms_residual_rad, ref.rms_residual_rad, 1e-11) << what;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 3);
  EXPECT_GE(checked, 10);
}

// Tukey at its default 5-degree scale on 10-degree readings (about 3% of the
// samples within the scale): its minimum is the readings' mode, where IRLS
// contracts by ~0.98 per update. The flags stay honest whether the cut Newton
// steps reach it (1e6 readings in bench/python_means_vs_scipy.py: 27 updates)
// or not (here, 2e5 readings: the subsample's start is too far).
TEST(ActiveSet, TukeyAtFiveDegreesOnTenDegreeReadingsIsHonest) {
  std::mt19937_64 rng(9);
  const Samples s = active_cluster(10 * kActiveN, 10 * kRadiansPerDegree, rotkit::uniform_rotation<double>(rng), rng);
  avg::RobustMeanOptions o;
  o.loss = {LossKind::tukey, 5 * kRadiansPerDegree};
  o.subsample_min_count = 0;
  const MeanResult r = avg::robust_mean(s, {}, o);
  EXPECT_LE(r.iterations, o.max_iterations);
  if (r.converged) {
    EXPECT_LE(r.final_gradient_norm, 1e-12);
  }
  // A cap below what the iteration needs is reported as not converged.
  o.max_iterations = 8;
  const MeanResult capped = avg::robust_mean(s, {}, o);
  EXPECT_FALSE(capped.converged);
  EXPECT_LE(capped.iterations, 8);
  EXPECT_GT(capped.final_gradient_norm, 1e-12);
}

// The safeguarded Anderson acceleration of IRLS lands on the plain
// iteration's fixed point (run from the same start to 1e-14), in fewer
// updates where IRLS contracts slowly, for losses convex and not, scales
// below, near and above the spread, outliers and weights. tls: a fixed point
// of the plain iteration (started there, it does not move).
TEST(ActiveSet, AcceleratedIrlsFindsThePlainIrlsFixedPoint) {
  std::mt19937_64 rng(17);
  const Eigen::Quaterniond center = rotkit::uniform_rotation<double>(rng);
  Samples s = active_cluster(2400, 10 * kRadiansPerDegree, center, rng);
  while (s.size() < 3000) s.push_back(rotkit::uniform_rotation<double>(rng));  // 20% outliers
  Weights w;
  std::uniform_real_distribution<double> u(0.0, 2.0);
  for (std::size_t i = 0; i < s.size(); ++i) w.push_back(i % 9 == 0 ? 0.0 : u(rng));
  int faster = 0, compared = 0;
  for (const Weights& weights : {Weights{}, w}) {
    for (const LossKind kind : {LossKind::huber, LossKind::cauchy, LossKind::geman_mcclure, LossKind::tukey,
                                LossKind::truncated_least_squares}) {
      for (const double deg : {4.0, 10.0, 30.0}) {
        avg::RobustMeanOptions o;
        o.loss = {kind, deg * kRadiansPerDegree};
        o.tolerance_rad = 1e-14;
        o.max_iterations = 20000;
        const std::string what = std::string(rotkit::to_string(kind)) + " " + std::to_string(deg) + " deg" +
                                 (weights.empty() ? "" : " weighted");
        const ad::Prepared in = ad::prepare(avg::SampleSpan(s), weights, "test", o);
        const ad::IterationOutcome plain = ad::robust_irls(in, center, o);
        o.max_iterations = 200;
        const ad::IterationOutcome fast = ad::accelerated_irls(in, center, o, false);
        ASSERT_TRUE(plain.converged) << what;
        EXPECT_TRUE(fast.converged) << what;
        EXPECT_LE(fast.gradient, 1e-12) << what;
        if (kind == LossKind::truncated_least_squares) {
          o.max_iterations = 20000;
          EXPECT_LE(angle(ad::robust_irls(in, fast.mean, o).mean, fast.mean), 1e-10) << what;
        } else {
          EXPECT_LE(angle(fast.mean, plain.mean), 1e-10) << what;
        }
        faster += fast.iterations < plain.iterations;
        ++compared;
      }
    }
  }
  EXPECT_GE(faster, compared * 2 / 3);
}

// settle_rad: the iteration stops settled (not converged) once its moves
// are that short, no later than the run without it; resumed from there it
// converges to a fixed point of the plain iteration, as the run without it.
TEST(ActiveSet, AcceleratedIrlsSettlesBeforeConvergingAndResumes) {
  std::mt19937_64 rng(23);
  const Eigen::Quaterniond center = rotkit::uniform_rotation<double>(rng);
  const Samples s = active_cluster(kActiveN, 10 * kRadiansPerDegree, center, rng);
  for (const LossKind kind : {LossKind::tukey, LossKind::truncated_least_squares}) {
    avg::RobustMeanOptions o;
    o.loss = {kind, 5 * kRadiansPerDegree};
    o.tolerance_rad = 1e-14;
    o.max_iterations = 400;
    const std::string what = rotkit::to_string(kind);
    const ad::Prepared in = ad::prepare(avg::SampleSpan(s), {}, "test", o);
    const ad::IterationOutcome whole = ad::accelerated_irls(in, center, o, false);
    ASSERT_TRUE(whole.converged) << what;
    const ad::IterationOutcome settled = ad::accelerated_irls(in, center, o, false, 1e-3);
    EXPECT_TRUE(settled.settled) << what;
    EXPECT_FALSE(settled.converged) << what;
    EXPECT_LT(settled.iterations, whole.iterations) << what;
    EXPECT_LE(settled.last_step, 1e-3) << what;
    const ad::IterationOutcome resumed = ad::accelerated_irls(in, settled.mean, o, false);
    ASSERT_TRUE(resumed.converged) << what;
    EXPECT_FALSE(resumed.settled) << what;
    o.max_iterations = 20000;
    EXPECT_LE(angle(ad::robust_irls(in, resumed.mean, o).mean, resumed.mean), 1e-10) << what;
    if (kind == LossKind::tukey) {
      EXPECT_LE(angle(resumed.mean, whole.mean), 1e-10) << what;
    }
  }
}

}  // namespace active_set_test
