// Every mean's statistics against a naive multi-pass reference computed here
// from the returned rotation (so3::log_quat per sample, a full sort for the
// median, textbook sums), on clustered, spread, uniform, antipodal and
// weighted inputs, below and above the size where the median switches to its
// histogram; the one-pass uniqueness ball against a brute-force search for
// the smallest enclosing ball on small sets; MeanOptions::rotation_only.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "average_test_util.h"
#include "monte_carlo.h"

using namespace rotkit_test;
namespace avg = rotkit::average;

namespace {

constexpr double kHalfPi = kPi / 2;

struct Reference {
  std::vector<double> residuals;
  double rms = 0, median = 0, max = 0;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  double n_eff = 0;
};

// The statistics of mean.h, computed the slow and obvious way.
Reference naive_statistics(const Samples& s, const Weights& given, const Eigen::Quaterniond& mean) {
  Reference ref;
  Weights w = given.empty() ? Weights(s.size(), 1.0) : given;
  const double largest = *std::max_element(w.begin(), w.end());
  for (double& x : w) x /= largest;
  double sum_w = 0, sum_w2 = 0, sum_sq = 0;
  std::vector<std::pair<double, double>> positive;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3d e = rotkit::so3::log_quat(Eigen::Quaterniond(mean.conjugate() * s[i].normalized()));
    const double theta = std::min(e.norm(), kPi);
    ref.residuals.push_back(theta);
    if (w[i] == 0) continue;
    sum_w += w[i];
    sum_w2 += w[i] * w[i];
    sum_sq += w[i] * theta * theta;
    ref.scatter += w[i] * e * e.transpose();
    ref.max = std::max(ref.max, theta);
    positive.emplace_back(theta, w[i]);
  }
  ref.scatter /= sum_w;
  ref.rms = std::sqrt(sum_sq / sum_w);
  ref.n_eff = sum_w * sum_w / sum_w2;
  ref.median = 0;  // set by median_of below, from the method's own residuals
  return ref;
}

// mean.h's weighted median of `residuals` (positive weights only): a full sort.
double median_of(const std::vector<double>& residuals, const Weights& given) {
  Weights w = given.empty() ? Weights(residuals.size(), 1.0) : given;
  const double largest = *std::max_element(w.begin(), w.end());
  std::vector<std::pair<double, double>> v;
  bool equal = true;
  double first = 0;
  for (std::size_t i = 0; i < residuals.size(); ++i) {
    if (w[i] == 0) continue;
    const double x = w[i] / largest;
    if (first == 0) first = x;
    equal = equal && x == first;
    v.emplace_back(residuals[i], x);
  }
  std::sort(v.begin(), v.end());
  if (equal) return 0.5 * (v[(v.size() - 1) / 2].first + v[v.size() / 2].first);
  double total = 0;
  for (const auto& p : v) total += p.second;
  double cumulative = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    cumulative += v[k].second;
    if (cumulative >= 0.5 * total) {
      if (cumulative == 0.5 * total && k + 1 < v.size()) return 0.5 * (v[k].first + v[k + 1].first);
      return v[k].first;
    }
  }
  return v.back().first;
}

struct Input {
  std::string name;
  Samples samples;
  Weights weights;
};

std::vector<Input> inputs(std::size_t n, std::mt19937_64& rng) {
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  std::vector<Input> out;
  out.push_back({"clustered 10 deg", noisy_samples(c, static_cast<int>(n), 10 * kRadiansPerDegree, rng), {}});
  out.push_back({"spread 50 deg", noisy_samples(c, static_cast<int>(n), 50 * kRadiansPerDegree, rng), {}});
  Samples uniform;
  for (std::size_t i = 0; i < n; ++i) uniform.push_back(rotkit::uniform_rotation(rng));
  out.push_back({"uniform", uniform, {}});
  // Antipodal: random signs (q and -q), and a share of readings at exactly pi
  // about random axes from the centre (residuals at the cut locus).
  Samples antipodal = noisy_samples(c, static_cast<int>(n), 5 * kRadiansPerDegree, rng);
  for (std::size_t i = 0; i < antipodal.size(); ++i) {
    if (i % 2 == 0) antipodal[i].coeffs() *= -1;
    if (i % 5 == 0) {
      const Eigen::Vector3d axis = rotkit::gaussian_tangent(1.0, rng).normalized();
      antipodal[i] = c * rotkit::quat_from_rotvec(Eigen::Vector3d(kPi * axis));
    }
  }
  out.push_back({"antipodal", antipodal, {}});
  // Weighted: real weights over 6 decades, some zero.
  Input weighted{"weighted", noisy_samples(c, static_cast<int>(n), 20 * kRadiansPerDegree, rng), {}};
  for (std::size_t i = 0; i < n; ++i) {
    weighted.weights.push_back(i % 7 == 3 ? 0.0 : std::pow(10.0, std::uniform_real_distribution<double>(-3, 3)(rng)));
  }
  out.push_back(weighted);
  // Integer weights with exact ties of the cumulative weight at half.
  // (Largest 4, a power of two: the scaled weights and every sum of them are
  // exact, so a tie is a tie in any order of summation.)
  Input ties{"integer weights", noisy_samples(c, static_cast<int>(n), 15 * kRadiansPerDegree, rng), {}};
  for (std::size_t i = 0; i < n; ++i) ties.weights.push_back(1.0 + static_cast<double>(i % 4));
  out.push_back(ties);
  return out;
}

// The L2 means report scatter / (n_eff - 1) as the standard error.
bool l2_standard_error(const std::string& method) {
  return method == "chordal" || method == "quat-eigen" || method == "karcher" || method == "nlerp";
}

void check_statistics(std::size_t n, std::uint64_t seed, bool with_iterative) {
  std::mt19937_64 rng(seed);
  for (const Input& input : inputs(n, rng)) {
    for (const Method& m : all_methods()) {
      const bool closed_form = m.name == "chordal" || m.name == "quat-eigen" || m.name == "nlerp";
      if (!closed_form && !with_iterative) continue;
      SCOPED_TRACE(m.name + " on " + input.name + ", n = " + std::to_string(n));
      const MeanResult r = m.run(input.samples, input.weights);
      const Reference ref = naive_statistics(input.samples, input.weights, r.rotation);
      ASSERT_EQ(r.residuals_rad.size(), input.samples.size());
      double worst = 0;
      for (std::size_t i = 0; i < ref.residuals.size(); ++i) {
        worst = std::max(worst, std::abs(r.residuals_rad[i] - ref.residuals[i]));
      }
      EXPECT_LT(worst, 1e-12);
      EXPECT_NEAR(r.rms_residual_rad, ref.rms, 1e-12);
      EXPECT_NEAR(r.max_residual_rad, ref.max, 1e-12);
      // The median of the method's own residuals, exactly (the histogram
      // selects the same element a full sort does), and of the reference's.
      EXPECT_DOUBLE_EQ(r.median_residual_rad, median_of(r.residuals_rad, input.weights));
      EXPECT_NEAR(r.median_residual_rad, median_of(ref.residuals, input.weights), 1e-12);
      EXPECT_LT((r.scatter_covariance - ref.scatter).norm(), 1e-12);
      EXPECT_NEAR(r.effective_count, ref.n_eff, 1e-9 * ref.n_eff);
      if (l2_standard_error(m.name)) {
        EXPECT_LT((r.mean_covariance - ref.scatter / (ref.n_eff - 1)).norm(), 1e-12 + 1e-12 * ref.scatter.norm());
      }
      // The ball is an upper bound on the smallest one: never above the mean's
      // own ball, never below half the angle between two samples of positive
      // weight (triangle inequality; the first one against all, a sound bound).
      EXPECT_LE(r.uniqueness.enclosing_radius_rad, ref.max + 1e-12);
      std::size_t anchor = 0;
      while (!input.weights.empty() && input.weights[anchor] == 0) ++anchor;
      double half_spread = 0;
      for (std::size_t i = 0; i < input.samples.size(); ++i) {
        if (input.weights.empty() || input.weights[i] > 0) {
          half_spread = std::max(half_spread, 0.5 * angle(input.samples[anchor], input.samples[i]));
        }
      }
      EXPECT_GE(r.uniqueness.enclosing_radius_rad, half_spread - 1e-12);
      EXPECT_EQ(r.uniqueness.within_uniqueness_ball, r.uniqueness.enclosing_radius_rad < kHalfPi - 1e-9);
    }
  }
}

TEST(Statistics, EqualANaiveReferenceBelowTheHistogramSize) { check_statistics(301, 81, true); }

TEST(Statistics, EqualANaiveReferenceWithTheHistogramMedian) {
  // 5000 > 4096 samples: the median comes from the histogram. The closed
  // forms only (the iterative means run the same statistics code).
  check_statistics(5000, 82, false);
  // One iterative mean at this size too.
  std::mt19937_64 rng(83);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 5000, 30 * kRadiansPerDegree, rng);
  const MeanResult r = avg::karcher_mean(s);
  EXPECT_DOUBLE_EQ(r.median_residual_rad, median_of(r.residuals_rad, {}));
  EXPECT_NEAR(r.rms_residual_rad, naive_statistics(s, {}, r.rotation).rms, 1e-12);
}

TEST(Statistics, MedianAtExtremeScalesOfTheResiduals) {
  // Residuals of 1e-9 rad, some exactly 0 (copies of the mean), and a few at
  // pi: bins of relative width 1/128 at every scale, 0 in the first bin.
  std::mt19937_64 rng(84);
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  Samples s = noisy_samples(c, 6000, 1e-9, rng);
  for (std::size_t i = 0; i < 40; ++i) s[i] = c;
  for (std::size_t i = 40; i < 60; ++i) s[i] = c * rotkit::quat_from_rotvec(Eigen::Vector3d(0, 0, kPi));
  const MeanResult r = avg::quaternion_eigen_mean(s);
  EXPECT_DOUBLE_EQ(r.median_residual_rad, median_of(r.residuals_rad, {}));
  // Integer weights with a power-of-two largest: exact sums, exact ties at half.
  Weights w(s.size());
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 1.0 + static_cast<double>(i % 4);
  const MeanResult rw = avg::quaternion_eigen_mean(s, w);
  EXPECT_DOUBLE_EQ(rw.median_residual_rad, median_of(rw.residuals_rad, w));
}

// --- the uniqueness ball against brute force -------------------------------

// max_i theta(c, R_i) over samples of positive weight.
double radius_about(const Eigen::Quaterniond& c, const Samples& s, const Weights& w) {
  double r = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (w.empty() || w[i] > 0) r = std::max(r, angle(c, s[i]));
  }
  return r;
}

// The smallest enclosing radius by brute force: every sample and every
// geodesic midpoint of two samples as a start, then a shrinking random local
// search (the radius function is a max of distances: no gradient needed).
double brute_force_radius(const Samples& s, const Weights& w, std::mt19937_64& rng) {
  std::vector<Eigen::Quaterniond> starts(s.begin(), s.end());
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (std::size_t j = i + 1; j < s.size(); ++j) starts.push_back(rotkit::slerp(s[i], s[j], 0.5));
  }
  for (int k = 0; k < 10; ++k) starts.push_back(rotkit::uniform_rotation(rng));
  double best = 10;
  for (const Eigen::Quaterniond& start : starts) {
    Eigen::Quaterniond c = start;
    double r = radius_about(c, s, w);
    for (double step = 0.3; step > 1e-7; step *= 0.6) {
      for (int t = 0; t < 20; ++t) {
        const Eigen::Quaterniond cand = c * rotkit::quat_from_rotvec(rotkit::gaussian_tangent(step, rng));
        const double rc = radius_about(cand, s, w);
        if (rc < r) {
          r = rc;
          c = cand;
        }
      }
    }
    best = std::min(best, r);
  }
  return best;
}

// The lower bound a reason states ("at least X degrees" when provably
// outside, "no ball holding them is smaller than X degrees" when undecided),
// in radians; NaN when the reason states none.
double stated_lower_bound(const std::string& reason) {
  for (const std::string key : {"has a radius of at least ", "no ball holding them is smaller than "}) {
    const std::size_t at = reason.find(key);
    if (at != std::string::npos) return std::stod(reason.substr(at + key.size())) * rotkit::kRadiansPerDegree;
  }
  return std::nan("");
}

TEST(Statistics, UniquenessBallIsSoundAgainstBruteForce) {
  // Two independent bounds on the smallest enclosing radius r*: half the
  // largest pairwise angle (r* >= theta(R_i, R_j) / 2 by the triangle
  // inequality: exact, a lower bound) and the best ball of a brute-force
  // search (an upper bound). A sound diagnosis never reports an upper bound
  // below the first, nor a lower bound above the second, and never claims the
  // ball when the first already excludes it.
  std::mt19937_64 rng(85);
  int decided_within = 0, decided_outside = 0, undecided = 0, missed = 0;
  // The brute-force search is most of the cost (~45 s under the sanitizers
  // at 45 trials): a third of the trials there still cover every set size
  // and spread of the cycle below.
  const int trials = rotkit_test::monte_carlo_draws(45, 3, 18);
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
    const int n = 3 + trial % 6;
    const double sigma = (20 + 10 * (trial % 9)) * kRadiansPerDegree;
    Samples s = noisy_samples(c, n, sigma, rng);
    Weights w;
    if (trial % 3 == 1) {
      // One heavy reading pulls the mean toward itself (the mean's own ball is then too big).
      w.assign(s.size(), 1.0);
      w[0] = 50;
    }
    double half_diameter = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      for (std::size_t j = i + 1; j < s.size(); ++j) half_diameter = std::max(half_diameter, 0.5 * angle(s[i], s[j]));
    }
    const double searched = brute_force_radius(s, w, rng);
    ASSERT_LE(half_diameter, searched + 1e-12);
    for (const Method& m : all_methods()) {
      SCOPED_TRACE(m.name + ", trial " + std::to_string(trial));
      const MeanResult r = m.run(s, w);
      const avg::UniquenessDiagnosis& u = r.uniqueness;
      EXPECT_GE(u.enclosing_radius_rad, half_diameter - 1e-12);
      if (u.within_uniqueness_ball) {
        EXPECT_LT(half_diameter, kHalfPi);
        ++decided_within;
        continue;
      }
      const double lower = stated_lower_bound(u.reason);
      ASSERT_FALSE(std::isnan(lower)) << u.reason;
      EXPECT_LE(lower, searched + 1e-9) << u.reason;
      EXPECT_LE(lower, u.enclosing_radius_rad + 1e-12) << u.reason;
      if (u.reason.find("do not lie in any geodesic ball") != std::string::npos) {
        EXPECT_GE(lower, kHalfPi - 1e-9) << u.reason;
        ++decided_outside;
      } else {
        EXPECT_NE(u.reason.find("were not shown"), std::string::npos) << u.reason;
        EXPECT_LT(lower, kHalfPi) << u.reason;
        ++undecided;
        if (searched < kHalfPi - 0.02) ++missed;  // a ball existed that one pass did not find
      }
      // The geodesic means rest their uniqueness on the ball.
      if (m.name == "karcher") {
        EXPECT_FALSE(u.unique);
      }
    }
  }
  EXPECT_GT(decided_within, 0);
  EXPECT_GT(decided_outside, 0);
  RecordProperty("undecided", undecided);
  std::printf("ball outcomes: %d within, %d outside, %d undecided (%d of them with a ball < 88.9 deg)\n",
              decided_within, decided_outside, undecided, missed);
}

TEST(Statistics, OnePassBallFindsTheBallAHeavyWeightHides) {
  // Readings at +-85 degrees about one axis, weights 100 : 1: every mean sits
  // near the heavy one, 168+ degrees from the light one, but both lie in the
  // ball of radius 85 degrees about their midpoint, found in one pass by the
  // candidates on the geodesic toward the farthest sample.
  std::mt19937_64 rng(86);
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  const Eigen::Vector3d axis = rotkit::gaussian_tangent(1.0, rng).normalized();
  const Samples s = {c * rotkit::quat_from_rotvec(Eigen::Vector3d(85 * kRadiansPerDegree * axis)),
                     c * rotkit::quat_from_rotvec(Eigen::Vector3d(-85 * kRadiansPerDegree * axis))};
  for (const Method& m : all_methods()) {
    const MeanResult r = m.run(s, {100.0, 1.0});
    EXPECT_TRUE(r.uniqueness.within_uniqueness_ball) << m.name << " " << r.uniqueness.reason;
    EXPECT_LT(r.uniqueness.enclosing_radius_rad, 87 * kRadiansPerDegree) << m.name;
    EXPECT_GE(r.uniqueness.enclosing_radius_rad, 85 * kRadiansPerDegree - 1e-9) << m.name;
  }
}

TEST(Statistics, ReadingsOverTheWholeGroupAreProvablyOutsideTheBall) {
  // 2000 Haar-random readings: lambda_max(sum q q^T) / N is about 1/4, so every
  // ball holding them has a radius of at least 2 acos(sqrt(1/4 + O(1/sqrt(N))))
  // ~ 115+ degrees (mean_internal.h): decided without any search.
  std::mt19937_64 rng(87);
  Samples s;
  for (int i = 0; i < 2000; ++i) s.push_back(rotkit::uniform_rotation(rng));
  for (const Method& m : all_methods()) {
    const MeanResult r = m.run(s, {});
    EXPECT_FALSE(r.uniqueness.within_uniqueness_ball) << m.name;
    EXPECT_NE(r.uniqueness.reason.find("do not lie in any geodesic ball"), std::string::npos)
        << m.name << ": " << r.uniqueness.reason;
  }
}

TEST(Statistics, KarcherStopsWhenItWandersOnIllPosedSetsOnly) {
  std::mt19937_64 rng(88);
  Samples uniform;
  for (int i = 0; i < 3000; ++i) uniform.push_back(rotkit::uniform_rotation(rng));
  const MeanResult r = avg::karcher_mean(uniform);
  EXPECT_FALSE(r.converged);
  EXPECT_LT(r.iterations, 10);
  EXPECT_FALSE(r.uniqueness.unique);
  EXPECT_NE(r.uniqueness.reason.find("Gauss-Newton stopped"), std::string::npos) << r.uniqueness.reason;
  // Widely spread but concentrated (60 and 70 degrees per axis: no ball of
  // 90 degrees holds them, and Gauss-Newton's first steps may plateau, yet it
  // converges): the full iteration, as before.
  for (double sigma_deg : {60.0, 70.0}) {
    for (int trial = 0; trial < 3; ++trial) {
      const Samples wide = noisy_samples(rotkit::uniform_rotation(rng), 3000, sigma_deg * kRadiansPerDegree, rng);
      const MeanResult k = avg::karcher_mean(wide);
      EXPECT_TRUE(k.converged) << sigma_deg << ": " << k.iterations << " " << k.uniqueness.reason;
      EXPECT_LE(k.final_gradient_norm, 1e-12);
    }
  }
}

// The L1 median and the robust means on readings over the whole group stop
// once Weiszfeld / IRLS wander (bounded cost), say so, and are not unique; a
// tight 10% cluster among 90% uniform readings still converges onto the
// cluster (the rule does not stop an iteration that contracts).
TEST(Statistics, L1AndRobustMeansStopWhenTheyWanderOnIllPosedSetsOnly) {
  std::mt19937_64 rng(91);
  Samples uniform;
  for (int i = 0; i < 3000; ++i) uniform.push_back(rotkit::uniform_rotation(rng));
  const MeanResult l1 = avg::l1_median(uniform);
  EXPECT_FALSE(l1.converged);
  EXPECT_LT(l1.iterations, 10);
  EXPECT_FALSE(l1.uniqueness.unique);
  EXPECT_NE(l1.uniqueness.reason.find("Weiszfeld stopped"), std::string::npos) << l1.uniqueness.reason;
  avg::RobustMeanOptions tukey;
  tukey.loss = rotkit::parse_robust_loss("tukey:0.1");
  const MeanResult robust = avg::robust_mean(uniform, {}, tukey);
  EXPECT_LT(robust.iterations, 10);
  EXPECT_FALSE(robust.uniqueness.unique);

  const Eigen::Quaterniond center = rotkit::uniform_rotation(rng);
  Samples mixed = noisy_samples(center, 400, 1.0 * kRadiansPerDegree, rng);
  for (int i = 0; i < 3600; ++i) mixed.push_back(rotkit::uniform_rotation(rng));
  for (const char* loss : {"tukey", "geman-mcclure", "tls"}) {
    avg::RobustMeanOptions o;
    o.loss = rotkit::parse_robust_loss(std::string(loss) + ":0.1");
    const MeanResult r = avg::robust_mean(mixed, {}, o);
    EXPECT_TRUE(r.converged) << loss << ": " << r.uniqueness.reason;
    EXPECT_LT(rotkit::geodesic_distance(r.rotation, center), 0.5 * kRadiansPerDegree) << loss;
  }
}

// Karcher's Newton step (the Hessian from K): on clustered readings it reaches
// the stationary point of sum theta^2 in at most 3 updates, where the mean
// residual recomputed here with so3::log_quat vanishes.
TEST(Statistics, KarcherNewtonStepReachesTheStationaryPointInFewUpdates) {
  std::mt19937_64 rng(90);
  // 20 degrees per axis (tr S = 0.37 rad^2) is beyond the expansion: plain
  // Gauss-Newton steps there, to the same stationary point.
  for (double sigma_deg : {0.5, 5.0, 10.0, 15.0, 20.0}) {
    const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 4000, sigma_deg * kRadiansPerDegree, rng);
    const MeanResult k = avg::karcher_mean(s);
    EXPECT_TRUE(k.converged) << sigma_deg;
    if (sigma_deg <= 15) {
      EXPECT_LE(k.iterations, 3) << sigma_deg;
    }
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& q : s) sum += rotkit::so3::log_quat(Eigen::Quaterniond(k.rotation.conjugate() * q));
    EXPECT_LT((sum / static_cast<double>(s.size())).norm(), 1e-11) << sigma_deg;
  }
}

// --- MeanOptions::rotation_only ---------------------------------------------

TEST(Statistics, RotationOnlyGivesTheSameRotationForEveryEntry) {
  std::mt19937_64 rng(89);
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  Samples s = noisy_samples(c, 40, 8 * kRadiansPerDegree, rng);
  for (int k = 0; k < 5; ++k) s.push_back(rotkit::uniform_rotation(rng));  // outliers
  Weights w;
  for (std::size_t i = 0; i < s.size(); ++i) w.push_back(0.5 + 0.1 * static_cast<double>(i % 6));
  for (const avg::MeanMethod& m : avg::mean_methods()) {
    SCOPED_TRACE(m.name);
    avg::MeanMethodOptions full = test_method_options(), lean = full;
    lean.rotation_only = true;
    const MeanResult a = m.run(s, w, full), b = m.run(s, w, lean);
    // The same computation of the rotation: the same bits.
    EXPECT_EQ(a.rotation.coeffs(), b.rotation.coeffs());
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.count, b.count);
    EXPECT_DOUBLE_EQ(a.total_weight, b.total_weight);
    EXPECT_DOUBLE_EQ(a.effective_count, b.effective_count);
    EXPECT_NEAR(a.uniqueness.eigengap, b.uniqueness.eigengap, 1e-15);
    // Nothing that needs the residual pass is claimed.
    EXPECT_TRUE(b.residuals_rad.empty());
    EXPECT_TRUE(std::isnan(b.rms_residual_rad) && std::isnan(b.median_residual_rad) && std::isnan(b.max_residual_rad));
    EXPECT_FALSE(b.scatter_covariance.allFinite());
    EXPECT_FALSE(b.mean_covariance.allFinite());
    EXPECT_TRUE(std::isnan(b.uniqueness.enclosing_radius_rad));
    EXPECT_FALSE(b.uniqueness.within_uniqueness_ball);
    EXPECT_TRUE(b.robust_weights.empty() && b.outlier_indices.empty());
    const std::string name = m.name;
    if (name == "chordal" || name == "quat-eigen") {
      EXPECT_EQ(b.uniqueness.unique, a.uniqueness.eigengap > 1e-9);  // their own rule
    } else {
      EXPECT_FALSE(b.uniqueness.unique);
      EXPECT_NE(b.uniqueness.reason.find("rotation_only"), std::string::npos) << b.uniqueness.reason;
    }
  }
}

}  // namespace
