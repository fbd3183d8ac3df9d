// Root cause 2: one honest uniqueness rule (mean.h) for every mean. The
// expected flags come from the geometry of each set, worked out here, not
// from the code:
//   - degenerate sets have no unique mean of any kind: two opposite readings
//     of equal weight, the identity with the rotations by pi about x, y, z,
//     readings spread evenly over a circle, the orbits of the tetrahedral and
//     octahedral groups (sum q q^T = N/4 I: every eigenvalue equal);
//   - a heavy reading with a lighter one at exactly pi (weights 3:1 and 2:1):
//     the chordal mean is the heavy one (sum w q q^T = diag(3, 1): a gap); the
//     L1 median too (a sample with a weight majority, triangle inequality);
//     tls too (the far one is beyond the scale, it has no pull). The Karcher
//     mean is not unique: the cost 3 t^2 + (pi - t)^2 along +x and along -x
//     has two minima at t = pi/4. Huber, Cauchy and Geman-McClure: the far
//     reading pulls with rho'(pi) > 0 in whichever of +-x the estimate
//     leans: two mirror minima. nlerp: q . q_far = 0, so the hemisphere of the
//     far reading is a coin toss: two answers.
//   - well-posed sets (a tight cluster; one with gross outliers for the
//     closed forms and robust means; q / -q copies) have a unique mean.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <string>

#include "average_test_util.h"

using namespace rotkit_test;
namespace avg = rotkit::average;

namespace {


Eigen::Quaterniond about(const Eigen::Vector3d& axis, double angle_rad) {
  return rotkit::quat_from_rotvec(Eigen::Vector3d(angle_rad * axis.normalized()));
}

Samples moved(const Eigen::Quaterniond& c, const Samples& s) {
  Samples out;
  for (const auto& q : s) out.push_back(c * q);
  return out;
}

// The rotation groups of the tetrahedron (12) and the octahedron (24), from
// their unit quaternions: (+-1, 0, 0, 0) permuted, (+-1/2, +-1/2, +-1/2, +-1/2)
// and (octahedral) (+-1, +-1, 0, 0) / sqrt(2) permuted; q and -q kept once.
Samples group_orbit(bool octahedral) {
  std::vector<Eigen::Vector4d> v;
  for (int i = 0; i < 4; ++i) v.push_back(Eigen::Vector4d::Unit(i));
  for (int signs = 0; signs < 8; ++signs) {
    v.push_back(0.5 * Eigen::Vector4d(1, signs & 1 ? -1 : 1, signs & 2 ? -1 : 1, signs & 4 ? -1 : 1));
  }
  if (octahedral) {
    for (int i = 0; i < 4; ++i) {
      for (int j = i + 1; j < 4; ++j) {
        Eigen::Vector4d a = Eigen::Vector4d::Zero(), b = Eigen::Vector4d::Zero();
        a[i] = a[j] = b[i] = M_SQRT1_2;
        b[j] = -M_SQRT1_2;
        v.push_back(a);
        v.push_back(b);
      }
    }
  }
  Samples out;
  for (const auto& c : v) out.emplace_back(c[0], c[1], c[2], c[3]);
  return out;
}

struct Case {
  std::string name;
  Samples samples;
  Weights weights;
  /// Expected `unique` per method name ("X-ceres" and "stream-X" look up X);
  /// a method missing from the map is expected `default_unique`.
  bool default_unique;
  std::map<std::string, bool> unique;
  /// Expected within_uniqueness_ball of the batch methods (-1: not checked).
  int within_ball;
  /// Expected eigengap (lambda_1 - lambda_2) / sum w of sum w q q^T, the same
  /// for every method (NaN: not checked).
  double eigengap = std::nan("");
};

bool expected_unique(const Case& c, std::string method) {
  const std::string ceres = "-ceres";
  if (method.size() > ceres.size() && method.compare(method.size() - ceres.size(), ceres.size(), ceres) == 0) {
    method.resize(method.size() - ceres.size());
  }
  if (method.rfind("stream-", 0) == 0) method = method.substr(7);
  if (method == "quat-eigen") method = "chordal";
  const auto it = c.unique.find(method);
  return it == c.unique.end() ? c.default_unique : it->second;
}

void check(const Case& c, const std::vector<AnyMethod>& methods, const std::vector<std::string>& only = {}) {
  for (const AnyMethod& m : methods) {
    if (!only.empty() && std::find(only.begin(), only.end(), m.name) == only.end()) continue;
    MeanResult r;
    ASSERT_NO_THROW(r = m.run(c.samples, c.weights)) << m.name << " on " << c.name;
    const bool expect = expected_unique(c, m.name);
    EXPECT_EQ(r.uniqueness.unique, expect) << m.name << " on " << c.name << ": " << r.uniqueness.reason;
    if (!r.uniqueness.unique) {
      EXPECT_FALSE(r.uniqueness.reason.empty()) << m.name << " on " << c.name;
    }
    EXPECT_TRUE(r.rotation.coeffs().allFinite()) << m.name << " on " << c.name;
    EXPECT_TRUE(std::isfinite(r.rms_residual_rad)) << m.name << " on " << c.name;
    EXPECT_TRUE(r.scatter_covariance.allFinite()) << m.name << " on " << c.name;
    // The eigengap is a property of the data: every method reports it.
    EXPECT_TRUE(r.uniqueness.eigengap >= 0 && r.uniqueness.eigengap <= 1 + 1e-15) << m.name << " on " << c.name;
    if (!std::isnan(c.eigengap)) {
      EXPECT_NEAR(r.uniqueness.eigengap, c.eigengap, 1e-12) << m.name << " on " << c.name;
    }
    if (m.batch) {
      for (double x : r.residuals_rad) EXPECT_TRUE(std::isfinite(x) && x >= 0 && x <= kPi) << m.name;
      if (c.within_ball >= 0) {
        EXPECT_EQ(r.uniqueness.within_uniqueness_ball, c.within_ball == 1)
            << m.name << " on " << c.name << ", radius " << r.uniqueness.enclosing_radius_rad;
      }
    } else {
      EXPECT_FALSE(r.uniqueness.within_uniqueness_ball) << m.name << ": a stream cannot test the ball";
      EXPECT_TRUE(std::isnan(r.uniqueness.enclosing_radius_rad)) << m.name;
    }
  }
}

TEST(Uniqueness, DegenerateSetsAreNotUniqueForAnyMethod) {
  const auto methods = every_method();
  std::mt19937_64 rng(201);
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(), z = Eigen::Vector3d::UnitZ();
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  std::vector<Case> cases;
  // Exact constructions, then the same moved by a random rotation (bi-invariance;
  // the symmetry then holds only to rounding).
  const std::vector<std::pair<std::string, Samples>> sets = {
      {"identity and pi about x", {id, about(x, kPi)}},
      {"pi about z and pi about x", {about(z, kPi), about(x, kPi)}},
      {"identity and pi about x, y, z", {id, about(x, kPi), about(y, kPi), about(z, kPi)}},
      {"circle of 3", {id, about(z, 2 * kPi / 3), about(z, 4 * kPi / 3)}},
      {"circle of 5", {id, about(y, 2 * kPi / 5), about(y, 4 * kPi / 5), about(y, 6 * kPi / 5), about(y, 8 * kPi / 5)}},
      {"circle of 8", {id, about(x, kPi / 4), about(x, kPi / 2), about(x, 3 * kPi / 4), about(x, kPi),
                       about(x, 5 * kPi / 4), about(x, 3 * kPi / 2), about(x, 7 * kPi / 4)}},
      {"tetrahedral group", group_orbit(false)},
      {"octahedral group", group_orbit(true)},
  };
  for (const auto& [name, s] : sets) {
    // sum q q^T has a repeated top eigenvalue for every one of these sets.
    cases.push_back({name, s, {}, false, {}, 0, 0.0});
    const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
    cases.push_back({name + " (moved)", moved(c, s), {}, false, {}, 0, 0.0});
    // Equal weights of any scale are no weights at all.
    cases.push_back({name + " (weights 1e300)", moved(c, s), Weights(s.size(), 1e300), false, {}, 0, 0.0});
  }
  // Two opposite readings about a random axis from a random rotation.
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
    const Eigen::Vector3d axis = rotkit::gaussian_tangent(1.0, rng).normalized();
    cases.push_back({"random opposite pair " + std::to_string(trial), {c, c * about(axis, kPi)}, {}, false, {}, 0, 0.0});
  }
  for (const Case& c : cases) check(c, methods);
}

TEST(Uniqueness, RandomReadingsOverTheWholeGroup) {
  // 200 Haar-random readings: sum q q^T = 50 I + O(sqrt(200)) fluctuations,
  // whose top eigenvalue is simple almost surely: the chordal mean is unique
  // (if meaningless). No ball of radius pi/2 holds them (the enclosing radius
  // is ~pi), no sample is a majority, and within 60 degrees of any rotation
  // lies ~6% of them ((t - sin t) / pi at t = pi/3): every other method says no.
  std::mt19937_64 rng(204);
  Samples s;
  for (int i = 0; i < 200; ++i) s.push_back(rotkit::uniform_rotation(rng));
  check({"200 random readings", s, {}, false, {{"chordal", true}}, 0}, every_method());
}

TEST(Uniqueness, HeavyReadingWithALighterOneAtExactlyPi) {
  const auto methods = every_method();
  std::mt19937_64 rng(202);
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const std::map<std::string, bool> truth = {
      {"chordal", true}, {"karcher", false}, {"l1", true},          {"nlerp", false},
      {"huber", false},  {"cauchy", false},  {"geman-mcclure", false}, {"tls", true},
      // Like tls, Tukey's biweight gives the sample at pi no pull at all;
      // soft_l1 and arctan, like huber and cauchy, still do.
      {"soft_l1", false}, {"arctan", false}, {"tukey", true}};
  std::vector<Case> cases = {
      // sum w q q^T = diag(3, 1, 0, 0) and diag(2, 1, 0, 0): gaps 2/4 and 1/3.
      {"three identities and pi about x", {id, id, id, about(x, kPi)}, {}, false, truth, 0, 0.5},
      {"identity (weight 2) and pi about x", {id, about(x, kPi)}, {2.0, 1.0}, false, truth, 0, 1.0 / 3.0},
  };
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  const Eigen::Vector3d axis = rotkit::gaussian_tangent(1.0, rng).normalized();
  cases.push_back({"weights 3:1 moved", {c, c * about(axis, kPi)}, {3e-300, 1e-300}, false, truth, 0, 0.5});
  // Not on one axis: the identity and rotations by +-12 degrees about y and z,
  // plus pi about x. Conjugation by pi about y maps the set onto itself and
  // Rx(t) to Rx(-t): whatever pulls the estimate toward +x has a mirror
  // pulling it toward -x. Same flags as above but for the L1 median: no
  // sample holds a majority and the set is not in a ball, so its uniqueness
  // (true here: the cost along x is pi + 4 sqrt(t^2 + a^2) to first order)
  // is beyond the documented sufficient conditions; not asserted.
  for (const Case& k : cases) check(k, methods);
  const Eigen::Vector3d yy = Eigen::Vector3d::UnitY(), zz = Eigen::Vector3d::UnitZ();
  const double a = 12 * kRadiansPerDegree;
  std::vector<std::string> all_but_l1;
  for (const AnyMethod& m : methods) {
    if (m.name != "l1") all_but_l1.push_back(m.name);
  }
  check({"a symmetric cluster and pi about x",
         {id, about(yy, a), about(yy, -a), about(zz, a), about(zz, -a), about(x, kPi)}, {}, false, truth, 0},
        methods, all_but_l1);
}

TEST(Uniqueness, WellPosedSetsAreUnique) {
  const auto methods = every_method();
  // The chordal means (streams too) and every robust mean (IRLS and Ceres).
  std::vector<std::string> chordal_and_robust;
  for (const AnyMethod& m : methods) {
    const bool chordal = m.name.find("chordal") != std::string::npos || m.name.find("quat-eigen") != std::string::npos;
    if (chordal || m.robust) chordal_and_robust.push_back(m.name);
  }
  std::mt19937_64 rng(203);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::Quaterniond truth = rotkit::uniform_rotation(rng);
    // A tight cluster, with random signs (q and -q are one rotation).
    Samples cluster = noisy_samples(truth, 20, 5 * kRadiansPerDegree, rng);
    for (std::size_t i = 0; i < cluster.size(); i += 2) cluster[i].coeffs() *= -1;
    check({"cluster " + std::to_string(trial), cluster, {}, true, {}, 1}, methods);
    // Copies of q and -q: one rotation.
    const Samples copies = {truth, Eigen::Quaterniond(-truth.coeffs()), truth, Eigen::Quaterniond(-truth.coeffs())};
    check({"q and -q", copies, {}, true, {}, 1, 1.0}, methods);
    // The cluster with 20% gross outliers (uniform rotations): the chordal
    // mean stays unique (its eigengap is set by the cluster) and so do the
    // robust means (majority inlier set, no pull from a cut locus). The ball of
    // all samples is not asked for: it depends on where the outliers fall.
    Samples dirty = cluster;
    for (int k = 0; k < 5; ++k) dirty.push_back(rotkit::uniform_rotation(rng));
    check({"cluster with outliers " + std::to_string(trial), dirty, {}, true, {}, -1}, methods,
          chordal_and_robust);
  }
  // A single reading and two readings 170 degrees apart (in a ball of 85
  // degrees): the geodesic L2 mean is unique; the L1 median is any point of
  // the arc between them; robust means with a 20 degree scale see two
  // far-apart readings of equal weight: no majority, not unique.
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  check({"single reading", {c}, {}, true, {}, 1, 1.0}, methods);
  const Eigen::Vector3d axis = rotkit::gaussian_tangent(1.0, rng).normalized();
  // sum q q^T of two unit quaternions at q1 . q2 = cos(85 deg) has eigenvalues
  // 1 +- cos(85 deg): the relative gap is cos(85 deg).
  check({"170 degrees apart", {c, c * about(axis, 170 * kRadiansPerDegree)}, {}, true,
         {{"l1", false}, {"huber", false}, {"cauchy", false}, {"geman-mcclure", false}, {"tls", false},
          {"soft_l1", false}, {"arctan", false}, {"tukey", false}}, 1,
         std::cos(85 * kRadiansPerDegree)},
        methods);
}

}  // namespace
