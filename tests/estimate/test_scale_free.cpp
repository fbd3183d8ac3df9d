// Scale-free fits: point sets and vector observations anywhere in double's
// range (1e-300 .. 1e300) give the rotation of scale 1; weights w and c w give
// the same answer; extreme weight ratios agree with the q-method and scipy;
// degenerate sets are refused at every scale.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "rotkit/core/core.h"
#include "rotkit/estimate/bearing.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/ransac.h"
#include "rotkit/estimate/refine.h"
#include "rotkit/estimate/wahba.h"
#include "test_util.h"

namespace est = rotkit::estimate;
using rotkit_test::angle_between;
using rotkit_test::expect_proper;

namespace {

// Powers of ten over double's range; 1e-160 is the scale where the squares
// of the coordinates become subnormal (the reported 0.0042 degree error).
const double kScales[] = {1e-300, 1e-250, 1e-200, 1e-160, 1e-155, 1e-100, 1e-20, 1.0,
                          1e20,   1e100,  1e150,  1e155,  1e200,  1e250,  1e300};

// The weighted point fits of the registry: the closed forms and ceres.
const std::vector<rotkit_test::NamedFit> kPointFits =
    rotkit_test::registry_fits(est::SolverKind::points, /*with_robust=*/true);

// The Wahba solvers, and two more that solve Wahba's problem: the Ceres
// refinement on directions and kabsch on unit vectors about the origin.
std::vector<rotkit_test::NamedWahbaFit> all_wahba_fits() {
  std::vector<rotkit_test::NamedWahbaFit> fits = rotkit_test::wahba_solvers();
  const rotkit_test::NamedWahbaFit more[] = {
    {"ceres",
     [](const auto& s, const auto& t, const auto& o) {
       est::RefineOptions r;
       r.weights = o.weights;
       r.directions = true;
       r.degeneracy_tolerance = o.degeneracy_tolerance;
       return est::ceres_fit(s, t, r);
     }},
    {"kabsch-about-origin",
     [](const auto& s, const auto& t, const auto& o) {
       // Unit vectors about the origin: Wahba's objective (normalized first).
       Eigen::Matrix3Xd su = s, tu = t;
       for (Eigen::Index i = 0; i < s.cols(); ++i) {
         su.col(i) = s.col(i) / s.col(i).stableNorm();
         tu.col(i) = t.col(i) / t.col(i).stableNorm();
       }
       est::FitOptions a = o;
       a.estimate_translation = false;
       return est::kabsch(su, tu, a);
     }},
  };
  fits.insert(fits.end(), std::begin(more), std::end(more));
  return fits;
}
const std::vector<rotkit_test::NamedWahbaFit> kWahbaFits = all_wahba_fits();

std::string scale_text(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", s);
  return buffer;
}

// Well-spread points (N(0, 1) about an offset of 3 spreads).
Eigen::Matrix3Xd spread_points(int n, std::mt19937_64& rng) {
  Eigen::Matrix3Xd p = rotkit_test::random_points(n, 1.0, rng);
  p.colwise() += Eigen::Vector3d(3.0, -2.0, 1.0);
  return p;
}

TEST(ScaleFree, NoiseFreePointSetsAreRecoveredAtEveryScale) {
  std::mt19937_64 rng(101);
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const int n = 3 + 4 * trial;
    const Eigen::Matrix3Xd unit_source = spread_points(n, rng);
    const Eigen::Vector3d shift(0.5, 1.5, -2.0);
    for (double scale : kScales) {
      for (bool translation : {true, false}) {
        const Eigen::Matrix3Xd source = scale * unit_source;
        Eigen::Matrix3Xd target = truth * source;
        if (translation) target.colwise() += scale * shift;
        est::FitOptions o;
        o.estimate_translation = translation;
        for (const auto& f : kPointFits) {
          SCOPED_TRACE(std::string(f.name) + " scale=" + scale_text(scale) + " n=" + std::to_string(n) +
                       (translation ? " with t" : " about 0"));
          est::FitResult r;
          ASSERT_NO_THROW(r = f.fit(source, target, o));
          expect_proper(r);
          EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
          if (translation) {
            EXPECT_LT((r.translation / scale - shift).norm(), 1e-11);
          }
          EXPECT_TRUE(std::isfinite(r.rmse));
          EXPECT_LT(r.rmse / scale, 1e-11);
          if (r.has_scale) {
            EXPECT_NEAR(r.scale, 1.0, 1e-12);
          }
          EXPECT_GT(r.conditioning, 1e-3);
        }
      }
    }
  }
}

// Noisy data: the answer at scale k is the answer at scale 1 (the fit is
// equivariant): the same rotation and conditioning, rmse and translation
// times k, and the same covariance (radians: relative noise does not change).
TEST(ScaleFree, NoisyPointFitsAreEquivariantUnderScaling) {
  std::mt19937_64 rng(102);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const int n = 5 + 7 * trial;
    const Eigen::Matrix3Xd source = spread_points(n, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.05, rng);
    target.colwise() += Eigen::Vector3d(1, 2, 3);
    est::FitOptions o;
    std::uniform_real_distribution<double> u(0.5, 2.0);
    for (int i = 0; i < n; ++i) o.weights.values.push_back(u(rng));
    for (const auto& f : kPointFits) {
      const est::FitResult reference = f.fit(source, target, o);
      for (double scale : kScales) {
        SCOPED_TRACE(std::string(f.name) + " scale=" + scale_text(scale));
        est::FitResult r;
        ASSERT_NO_THROW(r = f.fit(scale * source, scale * target, o));
        EXPECT_LT(angle_between(r.rotation, reference.rotation), 1e-12);
        EXPECT_NEAR(r.rmse / scale, reference.rmse, 1e-12 * reference.rmse);
        EXPECT_LT((r.translation / scale - reference.translation).norm(), 1e-11);
        EXPECT_NEAR(r.conditioning, reference.conditioning, 1e-12);
        if (reference.has_covariance) {
          EXPECT_TRUE(r.has_covariance);
          EXPECT_LT((r.covariance - reference.covariance).norm(), 1e-9 * reference.covariance.norm());
        }
      }
    }
  }
}

// Source and target at unrelated scales: the rotation (the maximizer of
// tr(R^T B)) does not depend on either; Umeyama's scale is their ratio.
TEST(ScaleFree, SourceAndTargetAtUnrelatedScales) {
  std::mt19937_64 rng(103);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  const Eigen::Matrix3Xd source = spread_points(8, rng);
  const Eigen::Matrix3Xd target = truth * source;
  for (double a : {1e-300, 1e-150, 1.0, 1e150, 1e300}) {
    for (double b : {1e-300, 1e-150, 1.0, 1e150, 1e300}) {
      SCOPED_TRACE("source x " + scale_text(a) + ", target x " + scale_text(b));
      for (const char* name : {"kabsch", "horn", "umeyama"}) {
        est::FitResult r;
        const Eigen::Matrix3Xd s = a * source, t = b * target;
        if (std::string(name) == "umeyama" && !(std::isfinite(b / a) && b / a >= std::numeric_limits<double>::min())) {
          // c = b / a is not a double: refused clearly, not inf and NaN.
          EXPECT_THROW(est::umeyama(s, t), rotkit::InvalidInput);
          continue;
        }
        if (std::string(name) == "kabsch") r = est::kabsch(s, t);
        if (std::string(name) == "horn") r = est::horn(s, t);
        if (std::string(name) == "umeyama") r = est::umeyama(s, t);
        EXPECT_LT(angle_between(r.rotation, truth), 1e-12) << name;
        if (r.has_scale) {
          EXPECT_NEAR(r.scale / (b / a), 1.0, 1e-12);
          EXPECT_TRUE(r.translation.allFinite());
        }
      }
    }
  }
}

// Directions of any length (1e-300 .. 1e300, a different one per vector).
TEST(ScaleFree, VectorObservationsOfAnyLength) {
  std::mt19937_64 rng(104);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(std::size(kScales)) - 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const int n = 2 + trial % 7;
    const Eigen::Matrix3Xd unit = rotkit_test::random_directions(n, rng);
    Eigen::Matrix3Xd noisy = rotkit_test::add_noise(truth * unit, 0.02, rng);
    noisy.colwise().normalize();
    est::FitOptions o;
    std::uniform_real_distribution<double> u(0.5, 2.0);
    for (int i = 0; i < n; ++i) o.weights.values.push_back(u(rng));
    const est::FitResult reference = est::davenport_q_method(unit, noisy, o);
    for (double common : kScales) {
      Eigen::Matrix3Xd source = unit, target_exact = truth * unit, target_noisy = noisy;
      for (int i = 0; i < n; ++i) {
        // One common scale, or each vector its own (trial parity).
        const double ks = trial % 2 ? kScales[pick(rng)] : common, kt = trial % 2 ? kScales[pick(rng)] : common;
        source.col(i) *= ks;
        target_exact.col(i) *= kt;
        target_noisy.col(i) *= kt;
      }
      for (const auto& f : kWahbaFits) {
        SCOPED_TRACE(std::string(f.name) + " trial=" + std::to_string(trial) + " scale=" + scale_text(common));
        est::FitResult exact, noisy_fit;
        ASSERT_NO_THROW(exact = f.fit(source, target_exact, o));
        expect_proper(exact);
        EXPECT_LT(angle_between(exact.rotation, truth), 1e-12);
        EXPECT_LT(exact.rmse, 1e-7);
        ASSERT_NO_THROW(noisy_fit = f.fit(source, target_noisy, o));
        EXPECT_LT(angle_between(noisy_fit.rotation, reference.rotation), 1e-11);
        EXPECT_NEAR(noisy_fit.rmse, reference.rmse, 1e-9);
      }
    }
  }
}

// Weights w and c w: the same answer for every c in double's range, for
// every solver; the relative-weight covariance is the same too.
TEST(ScaleFree, WeightsAreScaleFree) {
  std::mt19937_64 rng(105);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  const int n = 9;
  const Eigen::Matrix3Xd points = spread_points(n, rng);
  const Eigen::Matrix3Xd points_target = rotkit_test::add_noise(truth * points, 0.05, rng);
  const Eigen::Matrix3Xd dirs = rotkit_test::random_directions(n, rng);
  Eigen::Matrix3Xd dirs_target = rotkit_test::add_noise(truth * dirs, 0.02, rng);
  dirs_target.colwise().normalize();
  std::vector<double> w;
  std::uniform_real_distribution<double> u(0.5, 2.0);
  for (int i = 0; i < n; ++i) w.push_back(u(rng));
  est::FitOptions base;
  base.weights.values = w;
  for (double c : {1e-300, 1e-200, 1e-100, 1e-10, 1.0, 1e10, 1e100, 1e200, 1e300}) {
    est::FitOptions scaled = base;
    for (double& v : scaled.weights.values) v *= c;
    SCOPED_TRACE("weights x " + scale_text(c));
    for (const auto& f : kPointFits) {
      const auto a = f.fit(points, points_target, base);
      est::FitResult b;
      ASSERT_NO_THROW(b = f.fit(points, points_target, scaled)) << f.name;
      EXPECT_LT(angle_between(a.rotation, b.rotation), 1e-13) << f.name;
      EXPECT_NEAR(a.rmse, b.rmse, 1e-12 * a.rmse) << f.name;
      EXPECT_LT((a.covariance - b.covariance).norm(), 1e-9 * a.covariance.norm()) << f.name;
    }
    for (const auto& f : kWahbaFits) {
      const auto a = f.fit(dirs, dirs_target, base);
      est::FitResult b;
      ASSERT_NO_THROW(b = f.fit(dirs, dirs_target, scaled)) << f.name;
      EXPECT_LT(angle_between(a.rotation, b.rotation), 1e-13) << f.name;
      EXPECT_NEAR(a.rmse, b.rmse, 1e-12) << f.name;
      EXPECT_LT((a.covariance - b.covariance).norm(), 1e-9 * a.covariance.norm()) << f.name;
    }
  }
}

// Weights 1e10 : 1 and beyond on a well-posed set: a few heavy points whose
// weighted centroid is far from the first (light) point. Raw moments about
// the first point cancelled log10(ratio) digits; about the heaviest point at
// most log10(N + 1).
TEST(ScaleFree, ExtremeWeightRatiosOnPointSetsAreNotRefused) {
  std::mt19937_64 rng(106);
  for (double ratio : {1e4, 1e8, 1e10, 1e12, 1e14}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
      const int n = 6 + trial;
      const Eigen::Matrix3Xd source = spread_points(n, rng);
      const Eigen::Matrix3Xd target = truth * source;
      est::FitOptions o;
      o.weights.values.assign(n, 1.0);
      // Heavy: all but the first two (still three or more non-collinear).
      for (int i = 2; i < n; ++i) o.weights.values[i] = ratio;
      if (trial % 2) std::swap(o.weights.values[0], o.weights.values[n - 1]);
      for (const auto& f : kPointFits) {
        SCOPED_TRACE(std::string(f.name) + " ratio=" + scale_text(ratio) + " trial=" + std::to_string(trial));
        est::FitResult r;
        ASSERT_NO_THROW(r = f.fit(source, target, o));
        EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
      }
    }
  }
}

// Truly degenerate sets stay refused at every scale: collinear and
// coincident points, one vector pair, parallel directions.
TEST(ScaleFree, DegenerateSetsAreRefusedAtEveryScale) {
  std::mt19937_64 rng(107);
  const Eigen::Matrix3d r = rotkit::uniform_rotation(rng).toRotationMatrix();
  Eigen::Matrix3Xd collinear(3, 5);
  for (int i = 0; i < 5; ++i) collinear.col(i) = Eigen::Vector3d(1, -2, 0.5) * (0.3 * i - 0.7) + Eigen::Vector3d(1, 1, 1);
  Eigen::Matrix3Xd coincident = Eigen::Vector3d(0.3, -1, 2).replicate(1, 4);
  Eigen::Matrix3Xd parallel(3, 3);
  parallel << 1, -2, 3, 1, -2, 3, 0.5, -1, 1.5;  // all along (1, 1, 0.5)
  const Eigen::Matrix3Xd single = Eigen::Vector3d(0.2, 0.9, -0.4);
  for (double scale : kScales) {
    SCOPED_TRACE("scale=" + scale_text(scale));
    for (const auto& f : kPointFits) {
      EXPECT_THROW(f.fit(scale * collinear, scale * (r * collinear), {}), rotkit::DegenerateInput) << f.name;
      EXPECT_THROW(f.fit(scale * coincident, scale * (r * coincident), {}), rotkit::DegenerateInput) << f.name;
      est::FitOptions about_origin;
      about_origin.estimate_translation = false;
      EXPECT_THROW(f.fit(scale * parallel, scale * (r * parallel), about_origin), rotkit::DegenerateInput)
          << f.name;
    }
    for (const auto& f : kWahbaFits) {
      EXPECT_THROW(f.fit(scale * parallel, scale * (r * parallel), {}), rotkit::DegenerateInput) << f.name;
      EXPECT_THROW(f.fit(scale * single, scale * (r * single), {}), rotkit::DegenerateInput) << f.name;
    }
    // Collinear points with weights of any scale: still collinear.
    est::FitOptions weighted;
    weighted.weights.values = {scale, 1.0, scale, 1.0, 1.0};
    EXPECT_THROW(est::kabsch(collinear, r * collinear, weighted), rotkit::DegenerateInput);
  }
}

TEST(ScaleFree, BadInputIsStillRefusedClearly) {
  Eigen::Matrix3Xd s(3, 3), t(3, 3);
  s << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  t = s;
  est::FitOptions zero_weights;
  zero_weights.weights.values = {0.0, 0.0, 0.0};
  for (const auto& f : kPointFits) EXPECT_THROW(f.fit(s, t, zero_weights), rotkit::InvalidInput) << f.name;
  for (const auto& f : kWahbaFits) EXPECT_THROW(f.fit(s, t, zero_weights), rotkit::InvalidInput) << f.name;
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    for (double scale : {1e-300, 1.0, 1e300}) {
      Eigen::Matrix3Xd b = scale * s;
      b(1, 2) = bad;
      for (const auto& f : kPointFits) {
        EXPECT_THROW(f.fit(b, scale * t, {}), rotkit::InvalidInput) << f.name;
        EXPECT_THROW(f.fit(scale * s, b, {}), rotkit::InvalidInput) << f.name;
      }
      for (const auto& f : kWahbaFits) EXPECT_THROW(f.fit(b, scale * t, {}), rotkit::InvalidInput) << f.name;
    }
  }
  // Finite coordinates whose differences overflow: a clear error, not NaN.
  Eigen::Matrix3Xd huge = 1.5e308 * s;
  huge.col(1) = -huge.col(0);
  try {
    est::kabsch(huge, huge);
    ADD_FAILURE() << "overflowing differences accepted";
  } catch (const rotkit::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("overflow"), std::string::npos) << e.what();
  }
}

}  // namespace

namespace {

struct RatioCase {
  std::string name;
  Eigen::Matrix3Xd source, target;
  std::vector<double> weights;
  Eigen::Quaterniond exact, scipy;
};

std::vector<RatioCase> read_ratio_cases() {
  std::ifstream in(std::string(ROTKIT_SOURCE_DIR) + "/tests/estimate/data/weight_ratio_table.txt");
  std::vector<RatioCase> cases;
  std::string word;
  while (in >> word) {
    if (word == "#") {
      std::getline(in, word);
      continue;
    }
    if (word != "case") break;
    RatioCase c;
    int n = 0;
    in >> c.name >> n;
    c.source.resize(3, n);
    c.target.resize(3, n);
    c.weights.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      in >> c.source(0, i) >> c.source(1, i) >> c.source(2, i) >> c.target(0, i) >> c.target(1, i) >>
          c.target(2, i) >> c.weights[static_cast<std::size_t>(i)];
    }
    double w, x, y, z;
    in >> word >> w >> x >> y >> z;
    c.exact = Eigen::Quaterniond(w, x, y, z);
    in >> word >> w >> x >> y >> z;
    c.scipy = Eigen::Quaterniond(w, x, y, z);
    cases.push_back(c);
  }
  return cases;
}

constexpr double kEps = std::numeric_limits<double>::epsilon();

// The error of any solver that forms B = sum w t s^T in double: B's rounding
// (~eps s1) over the eigen-gap, eps / conditioning rad (times a small
// constant), plus a few eps.
double backward_error_bound(double conditioning) { return 1e-12 + 8.0 * kEps / conditioning; }

// The committed table (tests/estimate/data/gen_weight_ratio_table.py): two
// arbitrary (inconsistent) pairs and ten noisy pairs, weights 1 : 1 ..
// 1 : 1e12, against the 60-digit optimum of the same doubles and scipy.
TEST(WeightRatio, SolversAgreeWithTheExactOptimumScipyAndTheQMethod) {
  const auto cases = read_ratio_cases();
  ASSERT_EQ(cases.size(), 30u) << "tests/estimate/data/weight_ratio_table.txt";
  int refused = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    est::FitOptions o;
    o.weights.values = c.weights;
    est::FitResult reference;
    try {
      reference = est::davenport_q_method(c.source, c.target, o);
    } catch (const rotkit::DegenerateInput& e) {
      // Refused only where B's rounding decides the rotation, and saying so.
      est::FitOptions loose = o;
      loose.degeneracy_tolerance = 0.0;
      EXPECT_LT(est::wahba_svd(c.source, c.target, loose).conditioning, 2e-13);
      EXPECT_NE(std::string(e.what()).find("double precision"), std::string::npos) << e.what();
      for (const auto& f : kWahbaFits) EXPECT_THROW(f.fit(c.source, c.target, o), rotkit::DegenerateInput) << f.name;
      ++refused;
      continue;
    }
    const double bound = backward_error_bound(reference.conditioning);
    EXPECT_LT(rotkit::geodesic_distance(c.scipy, c.exact), bound) << "the table's scipy column";
    for (const auto& f : kWahbaFits) {
      const auto r = f.fit(c.source, c.target, o);
      EXPECT_LT(rotkit::geodesic_distance(r.quaternion, c.exact), bound) << f.name;
      EXPECT_LT(rotkit::geodesic_distance(r.quaternion, c.scipy), 2.0 * bound) << f.name;
      EXPECT_NEAR(r.conditioning, reference.conditioning, 1e-9 * reference.conditioning + 1e-15) << f.name;
      const std::string name = f.name;
      // QUEST and FLAE: the q-method's answer to 1e-10 at every ratio.
      if (name == "quest" || name == "flae") {
        EXPECT_LT(angle_between(r.rotation, reference.rotation), 1e-10) << f.name;
      }
    }
    // Well-conditioned cases (the heavy observations fix the rotation) stay
    // at full precision whatever the ratio.
    if (reference.conditioning > 0.1) {
      EXPECT_LT(rotkit::geodesic_distance(reference.quaternion, c.exact), 1e-14);
    }
  }
  EXPECT_LE(refused, 2);
}

// The reported cases: QUEST / FLAE were 4e-4 and 1.4e-3 rad off on two pairs
// weighted 1e6 : 1 and 1e-7 off on ten noisy pairs with one weighted 1e6.
// A sweep of such problems, 1 : 1 .. 1 : 1e12, either order.
TEST(WeightRatio, QuestAndFlaeMatchTheQMethodAtEveryRatio) {
  std::mt19937_64 rng(108);
  for (double ratio = 1.0; ratio <= 1e12; ratio *= 10.0) {
    for (int trial = 0; trial < 12; ++trial) {
      const int n = trial % 3 == 0 ? 2 : 3 + trial;
      const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
      const Eigen::Matrix3Xd source = rotkit_test::random_directions(n, rng);
      Eigen::Matrix3Xd target = n == 2 ? rotkit_test::random_directions(n, rng)
                                       : rotkit_test::add_noise(truth * source, 0.05, rng);
      target.colwise().normalize();
      est::FitOptions o;
      o.weights.values.assign(static_cast<std::size_t>(n), 1.0);
      o.weights.values[static_cast<std::size_t>(trial % n)] = trial % 2 ? ratio : 1.0 / ratio;
      SCOPED_TRACE("ratio=" + scale_text(ratio) + " trial=" + std::to_string(trial));
      est::FitResult reference;
      try {
        reference = est::davenport_q_method(source, target, o);
      } catch (const rotkit::DegenerateInput&) {
        for (const auto& f : kWahbaFits) EXPECT_THROW(f.fit(source, target, o), rotkit::DegenerateInput) << f.name;
        continue;
      }
      for (const auto& f : kWahbaFits) {
        const auto r = f.fit(source, target, o);
        const std::string name = f.name;
        const double tol = name == "quest" || name == "flae" ? 1e-10 : 2.0 * backward_error_bound(r.conditioning);
        EXPECT_LT(angle_between(r.rotation, reference.rotation), tol) << f.name << " cond " << r.conditioning;
      }
      // Noise-free data with the same weights: every solver recovers the
      // truth to the backward-error bound.
      const Eigen::Matrix3Xd exact = truth * source;
      for (const auto& f : kWahbaFits) {
        try {
          const auto r = f.fit(source, exact, o);
          EXPECT_LT(angle_between(r.rotation, truth), backward_error_bound(r.conditioning)) << f.name;
        } catch (const rotkit::DegenerateInput& e) {
          EXPECT_NE(std::string(e.what()).find("double precision"), std::string::npos) << e.what();
        }
      }
    }
  }
}

// Just above the fallback threshold (conditioning 1e-2 .. 0.1) the quartic
// root is used: its error ~eps / conditioning^2 must stay below 1e-10 there.
TEST(WeightRatio, QuestAndFlaeNearTheFallbackThreshold) {
  std::mt19937_64 rng(114);
  for (int trial = 0; trial < 200; ++trial) {
    // Two directions an angle a apart: conditioning ~ sin^2(a / 2).
    const double a = 0.05 + 0.6 * trial / 200.0;
    Eigen::Matrix3Xd source(3, 2);
    source << 1, std::cos(a), 0, std::sin(a), 0, 0;
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.02, rng);
    target.colwise().normalize();
    est::FitOptions o;
    o.weights.values.push_back(1.0);
    o.weights.values.push_back(std::exp(std::uniform_real_distribution<double>(-3.0, 3.0)(rng)));
    const auto reference = est::davenport_q_method(source, target, o);
    for (const auto& f : kWahbaFits) {
      const auto r = f.fit(source, target, o);
      EXPECT_LT(angle_between(r.rotation, reference.rotation), 1e-10)
          << f.name << " a=" << a << " cond " << r.conditioning;
    }
  }
}

// The fallback is for ill-conditioned problems only: ordinary data keeps
// QUEST's Newton iteration (no eigen-solve on the common path).
TEST(WeightRatio, QuestIteratesHalleyOnOrdinaryData) {
  std::mt19937_64 rng(109);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
    const Eigen::Matrix3Xd source = rotkit_test::random_directions(10, rng);
    Eigen::Matrix3Xd target = rotkit_test::add_noise(truth * source, 0.01, rng);
    target.colwise().normalize();
    const auto r = est::quest(source, target);
    EXPECT_GT(r.conditioning, 1e-2);
    EXPECT_GE(r.iterations, 1);
    EXPECT_TRUE(r.converged);
    EXPECT_LT(angle_between(r.rotation, est::davenport_q_method(source, target).rotation), 1e-12);
  }
}

// RANSAC on points anywhere in double's range (OpenGV's arun and its scores
// square the coordinates): the same inliers and the truth at every scale.
TEST(ScaleFree, RansacPointCloudAtEveryScale) {
  std::mt19937_64 rng(110);
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  const int n = 30;
  const Eigen::Matrix3Xd unit_source = spread_points(n, rng);
  Eigen::Matrix3Xd unit_target = truth * unit_source;
  unit_target.colwise() += Eigen::Vector3d(1, -1, 2);
  std::vector<int> expected_inliers;
  for (int i = 0; i < n; ++i) {
    if (i % 5 == 2) {
      unit_target.col(i) += Eigen::Vector3d(2.0, -1.5, 1.0);  // outliers
    } else {
      expected_inliers.push_back(i);
    }
  }
  for (double scale : kScales) {
    for (bool translation : {true, false}) {
      SCOPED_TRACE("scale=" + scale_text(scale) + (translation ? " with t" : " about 0"));
      Eigen::Matrix3Xd target = scale * unit_target;
      if (!translation) target = scale * (truth * unit_source);
      if (!translation) {
        for (int i = 2; i < n; i += 5) target.col(i) += scale * Eigen::Vector3d(2.0, -1.5, 1.0);
      }
      est::RansacOptions o;
      o.threshold = 0.01 * scale;
      o.estimate_translation = translation;
      est::FitResult r;
      ASSERT_NO_THROW(r = est::ransac_point_cloud(scale * unit_source, target, o));
      EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
      EXPECT_EQ(r.inliers, expected_inliers);
    }
  }
}

// Bearing vectors of any length: OpenGV's rotationOnly, its RANSAC and the
// eigensolver see unit vectors; the eigensolver's weights are scale-free.
TEST(ScaleFree, BearingFitsAtEveryScaleAndWeightScale) {
  std::mt19937_64 rng(111);
  const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(0.1, -0.2, 0.15));
  const int n = 12;
  const Eigen::Matrix3Xd source = rotkit_test::random_directions(n, rng);
  const Eigen::Matrix3Xd target = truth * source;
  for (double scale : kScales) {
    SCOPED_TRACE("scale=" + scale_text(scale));
    est::FitResult r;
    ASSERT_NO_THROW(r = est::bearing_rotation_only(scale * source, target / scale));
    EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
    est::RansacOptions o;
    o.threshold = 1e-3;
    ASSERT_NO_THROW(r = est::ransac_rotation_only(scale * source, target / scale, o));
    EXPECT_LT(angle_between(r.rotation, truth), 1e-12);
    EXPECT_EQ(static_cast<int>(r.inliers.size()), n);
  }
  // Two viewpoints that also translate: f1 ~ R f2 + t (a wide baseline
  // against the depth, so that the eigensolver's minimum is well defined).
  const int m = 40;
  Eigen::Matrix3Xd points = rotkit_test::random_points(m, 1.0, rng);
  points.row(2).array() += 3.0;
  const Eigen::Vector3d t(1.0, -0.5, 0.3);
  Eigen::Matrix3Xd f2 = points, f1(3, m);
  for (int i = 0; i < m; ++i) f1.col(i) = truth * points.col(i) + t;
  f1.colwise().normalize();
  f2.colwise().normalize();
  f1 = rotkit_test::add_noise(f1, 1e-4, rng);  // noisy: the residual is data, not rounding
  est::EigensolverOptions base;
  std::uniform_real_distribution<double> u(0.5, 2.0);
  for (int i = 0; i < m; ++i) base.weights.values.push_back(u(rng));
  const auto reference = est::bearing_eigensolver(f2, f1, base);
  EXPECT_LT(angle_between(reference.rotation, truth), 1e-3);
  for (double c : {1e-300, 1e-100, 1e100, 1e300}) {
    SCOPED_TRACE("weights x " + scale_text(c));
    est::EigensolverOptions o = base;
    for (double& w : o.weights.values) w *= c;
    est::FitResult r;
    ASSERT_NO_THROW(r = est::bearing_eigensolver(c * f2, f1 / c, o));
    // OpenGV's iteration stops on its own tolerance: weights over their
    // largest (equal to rounding for w and c w) give the same minimum.
    EXPECT_LT(angle_between(r.rotation, reference.rotation), 1e-9);
    EXPECT_NEAR(r.rmse, reference.rmse, 1e-6 * reference.rmse);
  }
}

// Shuster's covariance: P(c sigma) = c^2 P(sigma), directions of any length.
TEST(ScaleFree, AttitudeCovarianceIsScaleFree) {
  std::mt19937_64 rng(112);
  const Eigen::Matrix3Xd source = rotkit_test::random_directions(5, rng);
  const std::vector<double> sigmas = {0.001, 0.002, 0.004, 0.003, 0.01};
  const Eigen::Matrix3d p = est::attitude_covariance(source, sigmas);
  for (double c : {1e-150, 1e-100, 1e-10, 1e10, 1e100, 1e150}) {
    std::vector<double> scaled = sigmas;
    for (double& s : scaled) s *= c;
    Eigen::Matrix3d pc = Eigen::Matrix3d::Zero();
    ASSERT_NO_THROW(pc = est::attitude_covariance(source * (1.0 / c), scaled)) << c;
    EXPECT_LT((pc / (c * c) - p).norm(), 1e-12 * p.norm()) << c;
  }
}

// Weights 1e10 : 1 that make the weighted gap small by themselves: two
// heavy points (a line) and light ones that fix the rotation about it, or
// one heavy direction and light ones. The rotation is unique (with equal
// weights the set is far from degenerate) and was refused by the relative
// tolerance on the weighted singular values. Accepted now, to the accuracy
// B's rounding allows (eps / conditioning), for any scale of the weights.
TEST(WeightRatio, WeightOnlyIllConditioningIsNotRefused) {
  std::mt19937_64 rng(113);
  for (double ratio : {1e6, 1e8, 1e10, 1e12}) {
    for (int trial = 0; trial < 6; ++trial) {
      SCOPED_TRACE("ratio=" + scale_text(ratio) + " trial=" + std::to_string(trial));
      const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
      const int n = 5 + trial;
      const Eigen::Matrix3Xd source = spread_points(n, rng);
      const Eigen::Matrix3Xd target = truth * source;
      est::FitOptions o;
      o.weights.values.assign(static_cast<std::size_t>(n), 1.0);
      o.weights.values[static_cast<std::size_t>(trial % n)] = ratio;
      o.weights.values[static_cast<std::size_t>((trial + 2) % n)] = ratio;
      est::FitOptions scaled = o;
      // (c = 1e-200 is no power of two: the two differ by the rounding of B.)
      for (double& w : scaled.weights.values) w *= 1e-200;
      for (const auto& f : kPointFits) {
        est::FitResult r, rs;
        ASSERT_NO_THROW(r = f.fit(source, target, o)) << f.name;
        EXPECT_LT(r.conditioning, 1e-3) << f.name;  // the case in point: the weights alone make it small
        EXPECT_LT(angle_between(r.rotation, truth), backward_error_bound(r.conditioning)) << f.name;
        ASSERT_NO_THROW(rs = f.fit(source, target, scaled)) << f.name;
        EXPECT_LT(angle_between(rs.rotation, r.rotation), 2.0 * backward_error_bound(r.conditioning))
            << f.name;
      }
      // Directions: one heavy, the rest light.
      const Eigen::Matrix3Xd dirs = rotkit_test::random_directions(n, rng);
      for (const auto& f : kWahbaFits) {
        est::FitResult r;
        ASSERT_NO_THROW(r = f.fit(dirs, truth * dirs, o)) << f.name;
        EXPECT_LT(angle_between(r.rotation, truth), backward_error_bound(r.conditioning)) << f.name;
      }
    }
  }
  // Still refused where the data itself is degenerate, whatever the weights.
  Eigen::Matrix3Xd collinear(3, 4);
  for (int i = 0; i < 4; ++i) collinear.col(i) = Eigen::Vector3d(1, 2, 3) * (i + 1.0);
  est::FitOptions o;
  o.weights.values = {1e10, 1.0, 1e10, 1.0};
  const Eigen::Matrix3d r = rotkit::so3::exp(Eigen::Vector3d(0.3, 0.2, 0.1));
  for (const auto& f : kPointFits) EXPECT_THROW(f.fit(collinear, r * collinear, o), rotkit::DegenerateInput) << f.name;
  for (const auto& f : kWahbaFits) EXPECT_THROW(f.fit(collinear, r * collinear, o), rotkit::DegenerateInput) << f.name;
}

}  // namespace
