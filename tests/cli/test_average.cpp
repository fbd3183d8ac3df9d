// rotkit average on good and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "rotkit/core/core.h"

using rotkit_test::run_cli;
using rotkit_test::json_numbers;

namespace {

using rotkit::kRadiansPerDegree;

std::string rows(const std::vector<Eigen::Quaterniond>& qs, bool xyzw = false, const std::vector<double>& w = {}) {
  std::string s;
  char buf[160];
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const auto& q = qs[i];
    if (xyzw) {
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g", q.x(), q.y(), q.z(), q.w());
    } else {
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g", q.w(), q.x(), q.y(), q.z());
    }
    s += buf;
    if (!w.empty()) s += "," + std::to_string(w[i]);
    s += "\n";
  }
  return s;
}


bool json_has(const std::string& json, const std::string& text) { return json.find(text) != std::string::npos; }

Eigen::Quaterniond json_quaternion(const std::string& json) {
  const auto v = json_numbers(json, "quaternion");
  EXPECT_EQ(v.size(), 4u) << json;
  return v.size() == 4 ? Eigen::Quaterniond(v[0], v[1], v[2], v[3]) : Eigen::Quaterniond::Identity();
}

std::vector<Eigen::Quaterniond> noisy(const Eigen::Quaterniond& c, int n, double sigma, std::mt19937_64& rng) {
  std::vector<Eigen::Quaterniond> out;
  for (int i = 0; i < n; ++i) out.push_back(rotkit::perturb_gaussian(c, sigma, rng));
  return out;
}

// The spellings of --method before the registry: they must keep working.
const char* kMethods[] = {"chordal", "quat-eigen", "karcher", "l1", "nlerp", "huber", "cauchy", "geman-mcclure", "tls"};

// The methods `rotkit average --help` lists (one per line under "Methods:",
// from rotkit::average::mean_methods()), by name.
std::vector<std::string> listed_methods() {
  const std::string help = run_cli("average --help").out;
  std::vector<std::string> names;
  std::size_t at = help.find("\nMethods:\n");
  if (at == std::string::npos) return names;
  at += 10;
  while (at < help.size() && help.compare(at, 2, "  ") == 0) {
    const std::size_t end = help.find(' ', at + 2);
    names.push_back(help.substr(at + 2, end - at - 2));
    at = help.find('\n', at) + 1;
  }
  return names;
}

TEST(CliAverage, EveryMethodFindsTheSymmetricCenter) {
  std::mt19937_64 rng(41);
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  std::vector<Eigen::Quaterniond> qs;
  for (int k = 0; k < 3; ++k) {
    for (double s : {-1.0, 1.0}) qs.push_back(c * rotkit::quat_from_rotvec(Eigen::Vector3d(s * 2 * kRadiansPerDegree * Eigen::Vector3d::Unit(k))));
  }
  // Random signs: q and -q are one rotation.
  for (std::size_t i = 0; i < qs.size(); i += 2) qs[i].coeffs() = -qs[i].coeffs();
  for (const char* m : kMethods) {
    const auto r = run_cli(std::string("average --method ") + m, rows(qs));
    ASSERT_EQ(r.exit_code, 0) << m << ": " << r.err;
    const Eigen::Quaterniond q = json_quaternion(r.out);
    EXPECT_LT(rotkit::geodesic_distance(q, c), 1e-10) << m;
    EXPECT_GE(q.w(), 0.0) << m << ": canonical";
    EXPECT_TRUE(json_has(r.out, "\"method\": \"" + std::string(m) + "\"")) << r.out;
    EXPECT_TRUE(json_has(r.out, "\"count\": 6")) << r.out;
    EXPECT_TRUE(json_has(r.out, "\"unique\": true")) << r.out;
    EXPECT_TRUE(json_has(r.out, "\"converged\": true")) << r.out;
    // rms of six residuals of exactly 2 degrees (the streamed methods use 2 sin(theta/2)).
    EXPECT_NEAR(json_numbers(r.out, "rms_deg").at(0), 2.0, 2e-4) << m;
    // The matrix is the quaternion's, row-major.
    const auto mat = json_numbers(r.out, "matrix");
    ASSERT_EQ(mat.size(), 9u);
    const Eigen::Matrix3d expect = c.toRotationMatrix();
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(mat[i], expect(i / 3, i % 3), 1e-10) << m;
    // Covariance: 3x3, and here (residuals +-2 deg on each axis, n = 6) the
    // scatter is (2 deg)^2 / 3 I and the standard error scatter / 5.
    const auto cov = json_numbers(r.out, "covariance");
    ASSERT_EQ(cov.size(), 9u) << r.out;
    const std::string name = m;
    const bool robust = name == "huber" || name == "cauchy" || name == "geman-mcclure" || name == "tls";
    // (relative 1e-4: the streamed methods' chordal residuals, theta^2 / 12)
    if (!robust && name != "l1") {
      EXPECT_NEAR(cov[0], std::pow(2 * kRadiansPerDegree, 2) / 3 / 5, 2e-8) << m;
    }
    EXPECT_EQ(json_has(r.out, "\"outliers\""), robust) << m;
    // A stream keeps no samples: the uniqueness ball is unknown (null), not
    // false; the other methods measure it (six samples 2 degrees out).
    const bool streamed = name == "chordal" || name == "quat-eigen";
    EXPECT_EQ(json_has(r.out, "\"within_uniqueness_ball\": null"), streamed) << r.out;
    EXPECT_EQ(json_has(r.out, "\"within_uniqueness_ball\": true"), !streamed) << r.out;
  }
}

TEST(CliAverage, OrderWeightsAndFileInput) {
  std::mt19937_64 rng(42);
  const auto qs = noisy(rotkit::uniform_rotation(rng), 20, 10 * kRadiansPerDegree, rng);
  const auto a = run_cli("average --method karcher", rows(qs));
  const auto b = run_cli("average --method karcher --order xyzw", rows(qs, true));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_LT(rotkit::geodesic_distance(json_quaternion(a.out), json_quaternion(b.out)), 1e-14);
  // Integer weights == duplicated rows.
  std::vector<double> w;
  std::vector<Eigen::Quaterniond> dup;
  for (std::size_t i = 0; i < qs.size(); ++i) {
    w.push_back(1 + i % 3);
    for (std::size_t k = 0; k < 1 + i % 3; ++k) dup.push_back(qs[i]);
  }
  for (const char* m : {"chordal", "quat-eigen", "karcher", "l1"}) {
    const auto weighted = run_cli(std::string("average --weights --method ") + m, rows(qs, false, w));
    const auto duplicated = run_cli(std::string("average --method ") + m, rows(dup));
    ASSERT_EQ(weighted.exit_code, 0) << weighted.err;
    EXPECT_LT(rotkit::geodesic_distance(json_quaternion(weighted.out), json_quaternion(duplicated.out)), 1e-10) << m;
  }
  // A file path instead of standard input, and -o.
  const std::string dir = rotkit_test::scratch_dir("average");
  rotkit_test::write_file(dir + "/q.csv", "# w,x,y,z\n" + rows(qs));
  const auto f = run_cli("average --method karcher '" + dir + "/q.csv' -o '" + dir + "/out.json'");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  EXPECT_LT(rotkit::geodesic_distance(json_quaternion(rotkit_test::read_file(dir + "/out.json")), json_quaternion(a.out)),
            1e-15);
}

TEST(CliAverage, RobustMethodsListOutlierRows) {
  std::mt19937_64 rng(43);
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  auto qs = noisy(c, 30, 1 * kRadiansPerDegree, rng);
  qs[4] = c * rotkit::quat_from_rotvec(Eigen::Vector3d(1.0, 0.5, 0));
  qs[17] = c * rotkit::quat_from_rotvec(Eigen::Vector3d(0, -2.0, 0.3));
  for (const char* m : {"huber", "cauchy", "geman-mcclure", "tls"}) {
    // Line numbers: one comment line first, so data row k is on line k + 2.
    const auto r = run_cli(std::string("average --scale 5 --method ") + m, "# header comment\n" + rows(qs));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(json_has(r.out, "\"outliers\": [4, 17]")) << m << ": " << r.out;
    EXPECT_TRUE(json_has(r.out, "\"outlier_lines\": [6, 19]")) << m << ": " << r.out;
    EXPECT_LT(rotkit::geodesic_distance(json_quaternion(r.out), c), 1 * kRadiansPerDegree) << m;
  }
  // The L2 mean is dragged away by the same two rows.
  const auto k = run_cli("average --method karcher", rows(qs));
  EXPECT_GT(rotkit::geodesic_distance(json_quaternion(k.out), c), 2 * kRadiansPerDegree);
}

TEST(CliAverage, NonUniqueMeanIsFlagged) {
  const Eigen::Quaterniond a = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond b(0, 0, 0, 1);  // 180 degrees about z
  for (const char* m : {"chordal", "quat-eigen", "karcher"}) {
    const auto r = run_cli(std::string("average --method ") + m, rows({a, b}));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(json_has(r.out, "\"unique\": false")) << m << ": " << r.out;
    EXPECT_TRUE(json_has(r.out, "\"uniqueness_reason\"")) << r.out;
    EXPECT_TRUE(json_has(r.err, "not unique")) << r.err;
  }
  // Copies of q and -q: one rotation, unique.
  const auto r = run_cli("average --method quat-eigen", rows({b, Eigen::Quaterniond(-b.coeffs()), b}));
  EXPECT_TRUE(json_has(r.out, "\"unique\": true")) << r.out;
}

TEST(CliAverage, OtherFormatsGoThroughTheSharedReader) {
  // TUM: timestamp tx ty tz qx qy qz qw.
  const double s = std::sin(0.25), co = std::cos(0.25);
  const std::string tum = "0.0 0 0 0 0 0 " + std::to_string(s) + " " + std::to_string(co) + "\n" +
                          "0.1 1 2 3 0 0 " + std::to_string(s) + " " + std::to_string(co) + "\n";
  const auto r = run_cli("average --method karcher --format tum", tum);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(rotkit::geodesic_distance(json_quaternion(r.out), Eigen::Quaterniond(co, 0, 0, s)), 1e-6);
  EXPECT_EQ(run_cli("average --format nosuch", "1 0 0 0\n").exit_code, 2);
}

TEST(CliAverage, BadInputNamesFileAndLine) {
  struct Case {
    std::string args, input, expect;
  } cases[] = {
      {"--method karcher", "", "no rotations to average"},
      {"--method chordal", "# only a comment\n", "no rotations to average"},
      {"--method chordal", "1 0 0 0\nnan 0 0 1\n", "<stdin>:2:"},
      {"--method karcher", "1 0 0 0\n0 0 0 0\n", "<stdin>:2: quaternion has zero norm"},
      {"--method quat-eigen", "1 0 0 0\n2 0 0 0\n", "<stdin>:2: quaternion has norm 2"},
      {"--method l1", "1 0 0 0\n1 0 0\n", "<stdin>:2: quat"},
      {"--method karcher --weights", "1 0 0 0 1\n1 0 0 0 -1\n", "<stdin>:2: weight must be finite and >= 0"},
      {"--method karcher --weights", "1 0 0 0 1\n1 0 0 0 inf\n", "<stdin>:2:"},
      {"--method karcher --weights", "1 0 0 0 0\n1 0 0 0 0\n", "all weights are zero"},
      {"--method chordal --weights", "1 0 0 0 0\n1 0 0 0 0\n", "all weights are zero"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli("average " + c.args, c.input);
    EXPECT_EQ(r.exit_code, 2) << c.args << " | " << c.input;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << " stderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << "no JSON on bad input: " << r.out;
  }
  const std::string dir = rotkit_test::scratch_dir("average_bad");
  rotkit_test::write_file(dir + "/bad.csv", "1 0 0 0\n1 0 0 0\n0 0 0 0\n");
  const auto f = run_cli("average --method karcher '" + dir + "/bad.csv'");
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_NE(f.err.find(dir + "/bad.csv:3: quaternion has zero norm"), std::string::npos) << f.err;
  EXPECT_EQ(run_cli("average --method karcher '" + dir + "/missing.csv'").exit_code, 2);
}

TEST(CliAverage, EveryListedMethodRunsAndTheOldSpellingsAreListed) {
  const std::vector<std::string> names = listed_methods();
  for (const char* m : kMethods) {
    EXPECT_NE(std::find(names.begin(), names.end(), m), names.end()) << m << " is not in --help";
  }
  std::mt19937_64 rng(47);
  const Eigen::Quaterniond c = rotkit::uniform_rotation(rng);
  auto qs = noisy(c, 12, 1 * kRadiansPerDegree, rng);
  qs[3] = c * rotkit::quat_from_rotvec(Eigen::Vector3d(1.5, 0.5, 0));
  const auto refused = run_cli("average --method bogus", rows(qs));
  EXPECT_EQ(refused.exit_code, 2);
  for (const std::string& m : names) {
    EXPECT_NE(refused.err.find(m), std::string::npos) << "the usage error does not name " << m << ": " << refused.err;
    const auto r = run_cli("average --method " + m, rows(qs));
    ASSERT_EQ(r.exit_code, 0) << m << ": " << r.err;
    EXPECT_TRUE(json_has(r.out, "\"method\": \"" + m + "\"")) << r.out;
    EXPECT_LT(rotkit::geodesic_distance(json_quaternion(r.out), c), 10 * kRadiansPerDegree) << m;
    // The robust ones (and only they) take --scale and report outliers.
    const bool robust = json_has(r.out, "\"outliers\": ");
    EXPECT_EQ(run_cli("average --scale 3 --method " + m, rows(qs)).exit_code, robust ? 0 : 2) << m;
    if (robust) {
      EXPECT_TRUE(json_has(r.out, "\"outliers\": [3]")) << m << ": " << r.out;
    }
  }
  EXPECT_GE(names.size(), sizeof kMethods / sizeof kMethods[0]);
}

TEST(CliAverage, UsageErrorsAndHelp) {
  EXPECT_EQ(run_cli("average --method median", "1 0 0 0\n").exit_code, 2);
  EXPECT_EQ(run_cli("average --method karcher --scale 3", "1 0 0 0\n").exit_code, 2);
  EXPECT_EQ(run_cli("average --method huber --scale -1", "1 0 0 0\n").exit_code, 2);
  EXPECT_EQ(run_cli("average --method huber --scale abc", "1 0 0 0\n").exit_code, 2);
  EXPECT_EQ(run_cli("average --order zyxw", "1 0 0 0\n").exit_code, 2);
  EXPECT_EQ(run_cli("average --bogus", "1 0 0 0\n").exit_code, 2);
  const auto h = run_cli("average --help");
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.out.find("usage: rotkit average"), std::string::npos);
  EXPECT_NE(h.out.find("right tangent space"), std::string::npos);
  EXPECT_NE(run_cli("--help").out.find("average"), std::string::npos);
}

}  // namespace
