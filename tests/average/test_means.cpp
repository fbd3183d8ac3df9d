// The single-rotation means against closed forms, scipy, and the invariances
// each one must have; uniqueness flags; bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "average_test_util.h"
#include "rotkit/core/detail/simd_dispatch.h"

using namespace rotkit_test;
namespace avg = rotkit::average;

namespace {

// Iterative means stop at a 1e-12 rad step; the closed forms are exact to rounding.
constexpr double kTolRad = 1e-10;

TEST(Means, SingleSampleIsItsOwnMean) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Quaterniond q = rotkit::uniform_rotation(rng);
    for (const auto& m : all_methods()) {
      const MeanResult r = m.run({q}, {});
      EXPECT_LT(angle(r.rotation, q), 1e-15) << m.name;
      EXPECT_GE(r.rotation.w(), 0.0) << m.name << ": output must be canonical";
      EXPECT_EQ(r.count, 1u);
      EXPECT_LT(r.max_residual_rad, 1e-15) << m.name;
      EXPECT_TRUE(r.converged) << m.name;
      EXPECT_TRUE(r.uniqueness.unique) << m.name << ": " << r.uniqueness.reason;
      EXPECT_TRUE(std::isnan(r.mean_covariance(0, 0))) << m.name << ": one sample has no standard error";
    }
  }
}

TEST(Means, TwoRotationsClosedForms) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Quaterniond a = rotkit::uniform_rotation(rng);
    const Eigen::Vector3d axis = rotkit::gaussian_tangent(1.0, rng).normalized();
    const double theta = (20 + 15 * trial) * kRadiansPerDegree;  // up to 155 degrees apart
    const Eigen::Quaterniond b = a * rotkit::quat_from_rotvec(Eigen::Vector3d(theta * axis));
    const Eigen::Quaterniond mid = rotkit::slerp(a, b, 0.5);
    for (const auto& m : all_methods()) {
      const MeanResult r = m.run({a, b}, {});
      if (m.name == "l1") {
        // Any point of the geodesic from a to b is an L1 median, and it is flagged.
        EXPECT_NEAR(angle(r.rotation, a) + angle(r.rotation, b), theta, 1e-9) << "not on the geodesic";
        EXPECT_FALSE(r.uniqueness.unique);
        continue;
      }
      // By symmetry every mean of two equally weighted rotations is the midpoint.
      EXPECT_LT(angle(r.rotation, mid), kTolRad) << m.name << " theta " << theta;
      // (The robust means, scale 20 degrees, rightly flag samples this far apart as outliers.)
      if (!m.geodesic || m.name == "karcher") {
        EXPECT_TRUE(r.uniqueness.unique) << m.name << ": " << r.uniqueness.reason;
      }
      EXPECT_NEAR(r.residuals_rad[0], theta / 2, 1e-9) << m.name;
    }
    // Weighted: the geodesic L2 mean of two is slerp(a, b, w_b / (w_a + w_b)).
    const MeanResult k = avg::karcher_mean({a, b}, {1.0, 3.0});
    EXPECT_LT(angle(k.rotation, rotkit::slerp(a, b, 0.75)), kTolRad);
    // ... and the weighted L1 median is the heavier sample (Weiszfeld safeguard).
    const MeanResult l = avg::l1_median({a, b}, {1.0, 3.0});
    EXPECT_LT(angle(l.rotation, b), 1e-11);
    EXPECT_TRUE(l.converged);
    EXPECT_TRUE(l.uniqueness.unique) << l.uniqueness.reason;
  }
}

TEST(Means, SymmetricSetsAverageToTheirCenter) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
    const double a = (5 + 10 * trial) * kRadiansPerDegree;
    Samples s;
    for (int k = 0; k < 3; ++k) {
      s.push_back(c * rotkit::quat_from_rotvec(Eigen::Vector3d(a * Eigen::Vector3d::Unit(k))));
      s.push_back(c * rotkit::quat_from_rotvec(Eigen::Vector3d(-a * Eigen::Vector3d::Unit(k))));
    }
    for (const auto& m : all_methods()) {
      const MeanResult r = m.run(s, {});
      EXPECT_LT(angle(r.rotation, c), kTolRad) << m.name << " a=" << a;
      EXPECT_NEAR(r.rms_residual_rad, a, 1e-9) << m.name;
      // Residuals +-a along each axis: the scatter is a^2/3 I.
      EXPECT_LT((r.scatter_covariance - a * a / 3 * Eigen::Matrix3d::Identity()).norm(), 1e-9) << m.name;
    }
  }
}

TEST(Means, ChordalAndQuaternionEigenAreTheSameRotation) {
  std::mt19937_64 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 5 + trial, (5 + 5 * trial) * kRadiansPerDegree, rng);
    Weights w;
    for (std::size_t i = 0; i < s.size(); ++i) w.push_back(std::uniform_real_distribution<double>(0.1, 2)(rng));
    const MeanResult c = avg::chordal_mean(s, w), e = avg::quaternion_eigen_mean(s, w);
    EXPECT_LT(angle(c.rotation, e.rotation), 1e-12) << trial;
    EXPECT_NEAR(c.uniqueness.eigengap, e.uniqueness.eigengap, 1e-12) << trial;
    // The chordal mean minimizes sum w ||R - R_i||_F^2: no nearby rotation does better.
    auto cost = [&](const Eigen::Quaterniond& q) {
      double sum = 0;
      for (std::size_t i = 0; i < s.size(); ++i) sum += w[i] * std::pow(rotkit::chordal_distance(q, s[i]), 2);
      return sum;
    };
    for (int k = 0; k < 6; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k % 3] = k < 3 ? 1e-4 : -1e-4;
      EXPECT_GT(cost(c.rotation * rotkit::quat_from_rotvec(d)), cost(c.rotation)) << trial;
    }
  }
}

// scipy's Rotation.mean (Markley's method) on vectors from
// scripts/gen_average_vectors.py, samples with random signs.
TEST(Means, QuaternionEigenMatchesScipy) {
  const std::string dir = std::string(ROTKIT_SOURCE_DIR) + "/tests/average/data/";
  std::ifstream fs(dir + "quat_mean_samples.csv"), fe(dir + "quat_mean_expected.csv");
  ASSERT_TRUE(fs.good() && fe.good()) << "missing " << dir << "quat_mean_*.csv";
  std::map<int, Samples> samples;
  std::map<int, Weights> weights;
  std::map<int, Eigen::Quaterniond> expected;
  std::string line;
  while (std::getline(fs, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream in(line);
    int k;
    double w, qw, qx, qy, qz;
    in >> k >> w >> qw >> qx >> qy >> qz;
    samples[k].emplace_back(qw, qx, qy, qz);
    weights[k].push_back(w);
  }
  while (std::getline(fe, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream in(line);
    int k;
    double qw, qx, qy, qz;
    in >> k >> qw >> qx >> qy >> qz;
    expected[k] = Eigen::Quaterniond(qw, qx, qy, qz);
  }
  ASSERT_EQ(expected.size(), 7u);
  for (const auto& [k, q] : expected) {
    const MeanResult e = avg::quaternion_eigen_mean(samples[k], weights[k]);
    EXPECT_LT(angle(e.rotation, q), 1e-12) << "case " << k;
    const MeanResult c = avg::chordal_mean(samples[k], weights[k]);
    EXPECT_LT(angle(c.rotation, q), 1e-12) << "case " << k;
    // Streaming gives the same rotation.
    avg::QuaternionEigenAccumulator acc;
    for (std::size_t i = 0; i < samples[k].size(); ++i) acc.add(samples[k][i].normalized(), weights[k][i]);
    EXPECT_LT(angle(acc.result().rotation, q), 1e-12) << "case " << k;
  }
}

TEST(Means, KarcherMeanIsAStationaryPointAndReportsConvergence) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 30, 20 * kRadiansPerDegree, rng);
    const MeanResult r = avg::karcher_mean(s);
    ASSERT_TRUE(r.converged);
    EXPECT_GT(r.iterations, 0);
    EXPECT_LE(r.final_gradient_norm, 1e-12);
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const auto& q : s) g += rotkit::so3::log_quat(Eigen::Quaterniond(r.rotation.conjugate() * q));
    EXPECT_LT(g.norm() / s.size(), 1e-12);
    // Its RMS residual is the smallest of all means (it minimizes sum theta^2).
    for (const auto& m : all_methods()) {
      EXPECT_LE(r.rms_residual_rad, m.run(s, {}).rms_residual_rad + 1e-14) << m.name;
    }
  }
  // An iteration cap that is too small is reported, never hidden.
  const Samples s = noisy_samples(Eigen::Quaterniond::Identity(), 30, 40 * kRadiansPerDegree, rng);
  avg::MeanOptions capped;
  capped.max_iterations = 1;
  const MeanResult r = avg::karcher_mean(s, {}, capped);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_GT(r.final_gradient_norm, capped.tolerance_rad);
}

TEST(Means, L1MedianMinimizesTheSumOfAngles) {
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 25, 15 * kRadiansPerDegree, rng);
    const MeanResult r = avg::l1_median(s);
    EXPECT_TRUE(r.converged);
    EXPECT_TRUE(r.uniqueness.unique) << r.uniqueness.reason;
    auto cost = [&](const Eigen::Quaterniond& q) {
      double sum = 0;
      for (const auto& x : s) sum += angle(q, x);
      return sum;
    };
    const double best = cost(r.rotation);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d d = rotkit::gaussian_tangent(1e-3, rng);
      EXPECT_GT(cost(r.rotation * rotkit::quat_from_rotvec(d)), best - 1e-12);
    }
  }
}

TEST(Means, PermutationAndSignFlipsChangeNothing) {
  std::mt19937_64 rng(7);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 40, 15 * kRadiansPerDegree, rng);
  Weights w;
  for (std::size_t i = 0; i < s.size(); ++i) w.push_back(std::uniform_real_distribution<double>(0.5, 2)(rng));
  std::vector<std::size_t> order(s.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  Samples shuffled, flipped = s;
  Weights shuffled_w;
  for (std::size_t i : order) {
    shuffled.push_back(s[i]);
    shuffled_w.push_back(w[i]);
  }
  for (std::size_t i = 0; i < s.size(); i += 2) flipped[i].coeffs() = -flipped[i].coeffs();
  for (const auto& m : all_methods()) {
    const MeanResult base = m.run(s, w);
    EXPECT_LT(angle(base.rotation, m.run(shuffled, shuffled_w).rotation), kTolRad) << m.name;
    const MeanResult f = m.run(flipped, w);
    EXPECT_LT(angle(base.rotation, f.rotation), kTolRad) << m.name;
    EXPECT_NEAR(base.rms_residual_rad, f.rms_residual_rad, 1e-12) << m.name;
  }
}

TEST(Means, IntegerWeightsEqualDuplicatedSamples) {
  std::mt19937_64 rng(8);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 12, 20 * kRadiansPerDegree, rng);
  Weights w;
  Samples duplicated;
  for (std::size_t i = 0; i < s.size(); ++i) w.push_back(std::uniform_int_distribution<int>(0, 4)(rng));
  w[0] = 2;  // at least one positive weight
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (int j = 0; j < static_cast<int>(w[i]); ++j) duplicated.push_back(s[i]);
  }
  for (const auto& m : all_methods()) {
    const MeanResult a = m.run(s, w), b = m.run(duplicated, {});
    EXPECT_LT(angle(a.rotation, b.rotation), kTolRad) << m.name;
    EXPECT_NEAR(a.rms_residual_rad, b.rms_residual_rad, 1e-10) << m.name;
    EXPECT_NEAR(a.median_residual_rad, b.median_residual_rad, 1e-10) << m.name;
    EXPECT_LT((a.scatter_covariance - b.scatter_covariance).norm(), 1e-10) << m.name;
    EXPECT_DOUBLE_EQ(a.total_weight, static_cast<double>(duplicated.size()));
  }
  // Scaling every weight changes nothing (reliability weights).
  Weights scaled = w;
  for (double& x : scaled) x *= 0.37;
  for (const auto& m : all_methods()) {
    const MeanResult a = m.run(s, w), b = m.run(s, scaled);
    EXPECT_LT(angle(a.rotation, b.rotation), kTolRad) << m.name;
    EXPECT_LT((a.mean_covariance - b.mean_covariance).norm(), 1e-12) << m.name;
  }
}

TEST(Means, BiInvarianceAndInversion) {
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 5; ++trial) {
    const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 20, 25 * kRadiansPerDegree, rng);
    const Eigen::Quaterniond left = rotkit::uniform_rotation(rng), right = rotkit::uniform_rotation(rng);
    Samples moved, inverted;
    for (const auto& q : s) {
      moved.push_back(left * q * right);
      inverted.push_back(q.conjugate());
    }
    for (const auto& m : all_methods()) {
      const MeanResult base = m.run(s, {});
      // mean(A R_i B) = A mean(R_i) B: the geodesic distance and the Frobenius
      // norm are both invariant under left and right multiplication.
      EXPECT_LT(angle(m.run(moved, {}).rotation, left * base.rotation * right), kTolRad) << m.name;
      // mean(R_i^T) = mean(R_i)^T.
      EXPECT_LT(angle(m.run(inverted, {}).rotation, base.rotation.conjugate()), kTolRad) << m.name;
    }
  }
}

TEST(Means, NonUniqueMeansAreFlagged) {
  std::mt19937_64 rng(10);
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  const Eigen::Vector3d axis = rotkit::gaussian_tangent(1.0, rng).normalized();
  auto about_axis = [&](double angle_rad) { return Eigen::Quaterniond(c * rotkit::quat_from_rotvec(Eigen::Vector3d(angle_rad * axis))); };
  // Two samples 180 degrees apart.
  const Samples opposite = {c, Eigen::Quaterniond(c * rotkit::quat_from_rotvec(Eigen::Vector3d(M_PI * axis)))};
  // Samples spread evenly over a great circle: 3 (120 degrees apart) and 4 (90 degrees apart).
  const Samples circle3 = {about_axis(0), about_axis(2 * M_PI / 3), about_axis(4 * M_PI / 3)};
  const Samples circle4 = {about_axis(0), about_axis(M_PI / 2), about_axis(M_PI), about_axis(3 * M_PI / 2)};
  for (const auto* set : {&opposite, &circle3, &circle4}) {
    for (const auto& m : all_methods()) {
      if (m.name == "huber" || m.name == "cauchy" || m.name == "geman-mcclure" || m.name == "tls") continue;
      const MeanResult r = m.run(*set, {});
      EXPECT_FALSE(r.uniqueness.unique) << m.name << " on " << set->size() << " samples";
      EXPECT_FALSE(r.uniqueness.reason.empty()) << m.name;
      EXPECT_FALSE(r.uniqueness.within_uniqueness_ball) << m.name;
    }
    const MeanResult e = avg::quaternion_eigen_mean(*set);
    EXPECT_LT(e.uniqueness.eigengap, 1e-12);
  }
  // Copies of q and -q: one rotation, a unique mean q.
  const Samples copies = {c, Eigen::Quaterniond(-c.coeffs()), c, Eigen::Quaterniond(-c.coeffs())};
  for (const auto& m : all_methods()) {
    const MeanResult r = m.run(copies, {});
    EXPECT_TRUE(r.uniqueness.unique) << m.name << ": " << r.uniqueness.reason;
    EXPECT_LT(angle(r.rotation, c), 1e-15) << m.name;
    EXPECT_LT(r.max_residual_rad, 1e-15) << m.name;
  }
  // Two samples 170 degrees apart: still in a ball of radius < 90 degrees.
  const MeanResult near = avg::karcher_mean({c, about_axis(170 * kRadiansPerDegree)});
  EXPECT_TRUE(near.uniqueness.unique) << near.uniqueness.reason;
  EXPECT_NEAR(near.uniqueness.enclosing_radius_rad, 85 * kRadiansPerDegree, 1e-9);
  // Samples in a ball of radius 85 degrees around c whose (weighted) mean is
  // 168 degrees from one of them are still recognised as unique.
  const MeanResult w = avg::karcher_mean({about_axis(85 * kRadiansPerDegree), about_axis(-85 * kRadiansPerDegree)}, {100.0, 1.0});
  EXPECT_GT(w.max_residual_rad, 160 * kRadiansPerDegree);
  EXPECT_TRUE(w.uniqueness.within_uniqueness_ball) << w.uniqueness.enclosing_radius_rad;
  EXPECT_TRUE(w.uniqueness.unique) << w.uniqueness.reason;
}

TEST(Means, BadInputIsRejectedWithAClearMessage) {
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const double nan = std::nan("");
  struct Case {
    Samples s;
    Weights w;
    std::string expect;
  } cases[] = {
      {{}, {}, "no samples"},
      {{q, Eigen::Quaterniond(nan, 0, 0, 1)}, {}, "samples[1] has a non-finite component"},
      {{q, Eigen::Quaterniond(0, 0, 0, 0)}, {}, "samples[1] has zero norm"},
      {{q, q}, {1.0}, "1 weights for 2 samples"},
      {{q, q}, {1.0, -1.0}, "weights[1] is -1"},
      {{q, q}, {nan, 1.0}, "weights[0] is nan"},
      {{q, q}, {1.0, INFINITY}, "weights[1] is inf"},
      {{q, q}, {0.0, 0.0}, "all weights are zero"},
  };
  for (const auto& c : cases) {
    for (const auto& m : all_methods()) {
      try {
        m.run(c.s, c.w);
        ADD_FAILURE() << m.name << ": no error for '" << c.expect << "'";
      } catch (const rotkit::InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << m.name << ": " << e.what();
      }
    }
  }
  avg::RobustMeanOptions bad;
  bad.loss.scale = 0;
  EXPECT_THROW(avg::robust_mean({q}, {}, bad), rotkit::InvalidInput);
  EXPECT_THROW(avg::robust_mean_ceres({q}, {}, bad), rotkit::InvalidInput);
  // Far-from-unit input is refused (test_input_rules.cpp has the full rule).
  EXPECT_THROW(avg::karcher_mean({Eigen::Quaterniond(2, 0, 0, 0)}), rotkit::InvalidInput);
}

TEST(Means, ZeroWeightSamplesAreIgnored) {
  std::mt19937_64 rng(11);
  const Samples s = noisy_samples(rotkit::uniform_rotation(rng), 10, 10 * kRadiansPerDegree, rng);
  Samples with_junk = s;
  Weights w(s.size(), 1.0);
  with_junk.push_back(rotkit::uniform_rotation(rng));
  w.push_back(0.0);
  for (const auto& m : all_methods()) {
    const MeanResult a = m.run(s, {}), b = m.run(with_junk, w);
    EXPECT_LT(angle(a.rotation, b.rotation), kTolRad) << m.name;
    EXPECT_EQ(b.residuals_rad.size(), with_junk.size());
    EXPECT_NEAR(a.max_residual_rad, b.max_residual_rad, 1e-10) << m.name;
  }
}

// median_residual_rad against a full sort of the residuals: odd and even
// counts, ties (duplicated samples), zero-weight samples, one far outlier
// that squeezes the rest into one histogram bin, and large N.
double sorted_median(const MeanResult& r, const Weights& w) {
  std::vector<double> v;
  for (std::size_t i = 0; i < r.residuals_rad.size(); ++i) {
    if (w.empty() || w[i] != 0) v.push_back(r.residuals_rad[i]);
  }
  std::sort(v.begin(), v.end());
  return 0.5 * (v[(v.size() - 1) / 2] + v[v.size() / 2]);
}

TEST(Means, MedianResidualIsTheMedianOfTheResiduals) {
  std::mt19937_64 rng(13);
  const Eigen::Quaterniond center = rotkit::uniform_rotation(rng);
  for (std::size_t n : {1u, 2u, 3u, 4u, 5u, 10u, 11u, 1000u, 1001u, 200000u}) {
    Samples s = noisy_samples(center, static_cast<int>(n), 5 * kRadiansPerDegree, rng);
    Weights zero_weights;
    if (n >= 4) {
      s[1] = s[0];  // ties
      s[3] = s[2];
      zero_weights.assign(n, 1.0);
      zero_weights[n / 2] = 0.0;
      s[n - 1] = center * rotkit::quat_from_rotvec(Eigen::Vector3d(3.0, 0.0, 0.0));  // one far outlier
    }
    for (const auto& m : all_methods()) {
      for (const Weights& w : {Weights{}, zero_weights}) {
        if (n > 1001 && m.name != std::string("quat-eigen")) continue;  // one method is enough at 2e5
        const MeanResult r = m.run(s, w);
        EXPECT_DOUBLE_EQ(r.median_residual_rad, sorted_median(r, w))
            << m.name << " n=" << n << (w.empty() ? "" : " with a zero weight");
      }
    }
  }
  // A spread of 1e-7 rad and one sample 3 rad away: every other residual in
  // the first histogram bin.
  Samples tight = noisy_samples(center, 1000, 1e-7, rng);
  tight.push_back(center * rotkit::quat_from_rotvec(Eigen::Vector3d(0.0, 3.0, 0.0)));
  const MeanResult r = avg::quaternion_eigen_mean(tight);
  EXPECT_DOUBLE_EQ(r.median_residual_rad, sorted_median(r, {}));
  EXPECT_LT(r.median_residual_rad, 1e-3);  // the L2 mean moves ~1e-4 rad toward the outlier
}

// Large sets on every dispatch path (the histogram's bins are selected by a
// vector scan where AVX2 is available): the equal-weight median and the
// weighted rule (the smallest residual whose cumulative weight reaches half)
// against a full sort, with zero weights inside the median's bins, and the
// farthest sample's ball on uniform input alike on every path.
TEST(Means, MedianOfLargeSetsIsTheSortedMedianOnEveryPath) {
  std::mt19937_64 rng(1301);
  const Eigen::Quaterniond center = rotkit::uniform_rotation(rng);
  const std::size_t n = 60001;
  Samples clustered = noisy_samples(center, static_cast<int>(n), 8 * kRadiansPerDegree, rng);
  Samples uniform(n);
  for (auto& q : uniform) q = rotkit::uniform_rotation(rng);
  Weights weights(n);
  std::uniform_real_distribution<double> w_dist(0.25, 4.0);
  for (auto& w : weights) w = w_dist(rng);
  for (std::size_t i = 0; i < n; i += 97) weights[i] = 0.0;
  std::vector<double> enclosing;
  for (const rotkit::simd::Path path : rotkit::simd::available_paths()) {
    rotkit::simd::ScopedPath scoped(path);
    const std::string where = rotkit::simd::to_string(path);
    for (const Samples* s : {&clustered, &uniform}) {
      const MeanResult plain = avg::quaternion_eigen_mean(*s);
      EXPECT_DOUBLE_EQ(plain.median_residual_rad, sorted_median(plain, {})) << where;
      const MeanResult weighted = avg::chordal_mean(*s, weights);
      std::vector<std::pair<double, double>> pairs;
      double total = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (weights[i] == 0) continue;
        pairs.emplace_back(weighted.residuals_rad[i], weights[i]);
        total += weights[i];
      }
      std::sort(pairs.begin(), pairs.end());
      double cumulative = 0, expected = pairs.back().first;
      for (const auto& [theta, w] : pairs) {
        cumulative += w;
        if (cumulative >= 0.5 * total) {
          expected = theta;
          break;
        }
      }
      EXPECT_EQ(weighted.median_residual_rad, expected) << where;
      // Without stored residuals (each sample's bin instead, scanned 16 at a
      // time on the vector path): the same medians.
      avg::MeanOptions none;
      none.keep_residuals = false;
      EXPECT_EQ(avg::quaternion_eigen_mean(*s, {}, none).median_residual_rad, plain.median_residual_rad) << where;
      EXPECT_EQ(avg::chordal_mean(*s, weights, none).median_residual_rad, expected) << where;
    }
    const MeanResult spread = avg::quaternion_eigen_mean(uniform);
    EXPECT_FALSE(spread.uniqueness.within_uniqueness_ball) << where;
    enclosing.push_back(spread.uniqueness.enclosing_radius_rad);
  }
  for (double r : enclosing) EXPECT_NEAR(r, enclosing.front(), 1e-9);
}

// The reported standard error matches the actual scatter of the estimator
// over repeated experiments (first-order theory, small noise).
TEST(Means, MeanCovarianceIsCalibrated) {
  std::mt19937_64 rng(12);
  const double sigma = 2 * kRadiansPerDegree;
  const int n = 40, trials = 400;
  for (const std::string name : {"karcher", "l1", "chordal"}) {
    double predicted = 0, actual = 0;
    for (int t = 0; t < trials; ++t) {
      const Eigen::Quaterniond truth = rotkit::uniform_rotation(rng);
      const Samples s = noisy_samples(truth, n, sigma, rng);
      const MeanResult r = name == "karcher" ? avg::karcher_mean(s) : name == "l1" ? avg::l1_median(s) : avg::chordal_mean(s);
      predicted += r.mean_covariance.trace();
      actual += std::pow(angle(r.rotation, truth), 2);
    }
    // 400 trials of a chi-square with 3 dof: the ratio is known to ~4%.
    EXPECT_NEAR(actual / predicted, 1.0, 0.15) << name;
  }
}

}  // namespace
