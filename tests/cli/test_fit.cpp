// rotkit fit on good and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <regex>
#include <string>

#include "cli_runner.h"
#include "rotkit/core/core.h"

using rotkit_test::json_numbers;
using rotkit_test::run_cli;

namespace {

std::string rows(const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t, const std::vector<double>& w = {}) {
  std::string out;
  char buf[256];
  for (Eigen::Index i = 0; i < s.cols(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g %.17g %.17g", s(0, i), s(1, i), s(2, i), t(0, i),
                  t(1, i), t(2, i));
    out += buf;
    if (!w.empty()) {
      std::snprintf(buf, sizeof buf, " %.17g", w[static_cast<std::size_t>(i)]);
      out += buf;
    }
    out += "\n";
  }
  return out;
}

Eigen::Quaterniond quat_of(const std::string& json) {
  const auto q = json_numbers(json, "quaternion");
  EXPECT_EQ(q.size(), 4u) << json;
  if (q.size() != 4) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
}

TEST(CliFit, EveryMethodRecoversTheRotation) {
  std::mt19937_64 rng(41);
  const Eigen::Quaterniond truth = rotkit::uniform_rotation(rng);
  std::normal_distribution<double> normal;
  Eigen::Matrix3Xd source(3, 30);
  for (int i = 0; i < 30; ++i) source.col(i) = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  const Eigen::Vector3d t(1, -2, 0.5);
  const Eigen::Matrix3Xd moved = (truth.toRotationMatrix() * source).colwise() + t;
  const Eigen::Matrix3Xd turned = truth.toRotationMatrix() * source;
  for (const std::string m : {"kabsch", "horn", "umeyama", "ceres", "ransac"}) {
    const auto r = run_cli("fit --method " + m + (m == "ransac" ? " --threshold 1e-9" : ""), rows(source, moved));
    ASSERT_EQ(r.exit_code, 0) << m << ": " << r.err;
    EXPECT_LT(rotkit::geodesic_distance(quat_of(r.out), truth), 1e-12) << m;
    EXPECT_GE(quat_of(r.out).w(), 0.0);
    const auto tr = json_numbers(r.out, "translation");
    ASSERT_EQ(tr.size(), 3u) << m;
    EXPECT_NEAR(tr[0], 1.0, 1e-11);
    EXPECT_NEAR(tr[1], -2.0, 1e-11);
    EXPECT_EQ(json_numbers(r.out, "matrix").size(), 9u);
    EXPECT_EQ(json_numbers(r.out, "covariance").size(), 9u);
    EXPECT_EQ(json_numbers(r.out, "singular_values").size(), 3u);
    EXPECT_NE(r.out.find("\"method\": \"" + m + "\""), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("\"scale\"") != std::string::npos, m == "umeyama") << m;
    // Every row is an inlier: ransac says how many, and lists none (the list is for rejections).
    EXPECT_EQ(r.out.find("\"inlier_count\"") != std::string::npos, m == "ransac") << m;
    EXPECT_EQ(r.out.find("\"inliers\""), std::string::npos) << m;
  }
  for (const std::string m : {"q-method", "quest", "svd", "flae"}) {
    const auto r = run_cli("fit --method " + m, rows(source, turned));
    ASSERT_EQ(r.exit_code, 0) << m << ": " << r.err;
    EXPECT_LT(rotkit::geodesic_distance(quat_of(r.out), truth), 1e-12) << m;
    EXPECT_EQ(r.out.find("\"translation\""), std::string::npos) << "Wahba methods fit no translation";
  }
  const auto no_t = run_cli("fit --no-translation", rows(source, turned));
  ASSERT_EQ(no_t.exit_code, 0) << no_t.err;
  EXPECT_LT(rotkit::geodesic_distance(quat_of(no_t.out), truth), 1e-12);
  EXPECT_EQ(no_t.out.find("\"translation\""), std::string::npos);
}

TEST(CliFit, WeightsRobustLossAndRansacReportInliers) {
  std::mt19937_64 rng(42);
  const Eigen::Quaterniond truth = rotkit::uniform_rotation(rng);
  std::normal_distribution<double> normal;
  Eigen::Matrix3Xd source(3, 40);
  for (int i = 0; i < 40; ++i) source.col(i) = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  Eigen::Matrix3Xd target = truth.toRotationMatrix() * source;
  for (int i = 0; i < 10; ++i) target.col(4 * i + 1) = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * 3.0;
  const auto cauchy = run_cli("fit --method ceres --loss cauchy:0.01", rows(source, target));
  ASSERT_EQ(cauchy.exit_code, 0) << cauchy.err;
  // Cauchy never gives an outlier zero weight: (0.01 / 3)^2 of it biases the fit by ~1e-6.
  EXPECT_LT(rotkit::geodesic_distance(quat_of(cauchy.out), truth), 1e-4);
  EXPECT_EQ(json_numbers(cauchy.out, "inliers").size(), 30u);
  const auto ransac = run_cli("fit --method ransac --threshold 1e-6", rows(source, target));
  ASSERT_EQ(ransac.exit_code, 0) << ransac.err;
  const auto inliers = json_numbers(ransac.out, "inliers");
  ASSERT_EQ(inliers.size(), 30u);
  for (double i : inliers) EXPECT_NE(static_cast<int>(i) % 4, 1) << "outlier row " << i << " taken as inlier";
  // Weights: tiny weights on the outliers bring the least-squares fit close.
  std::vector<double> w(40, 1.0);
  for (int i = 0; i < 10; ++i) w[4 * i + 1] = 1e-12;
  const auto weighted = run_cli("fit --weights", rows(source, target, w));
  ASSERT_EQ(weighted.exit_code, 0) << weighted.err;
  EXPECT_LT(rotkit::geodesic_distance(quat_of(weighted.out), truth), 1e-9);
}

TEST(CliFit, BadInputNamesFileAndLine) {
  struct Case {
    std::string args, input, expect;
  } cases[] = {
      {"fit", "1 0 0 1 0 0\n0 1 0 0 1\n", "<stdin>:2: expected 6 numbers"},
      {"fit", "1 0 0 1 0 0 1\n", "<stdin>:1: expected 6 numbers (x y z x' y' z'), found 7 (use --weights"},
      {"fit", "# c\n1 0 0 1 0 x\n", "<stdin>:2:"},
      {"fit", "1 0 0 1 0 0\nnan 0 0 1 0 0\n", "<stdin>:2:"},
      {"fit --weights", "1 0 0 1 0 0 1\n0 1 0 0 1 0 0\n", "<stdin>:2: weight 0 must be finite and > 0"},
      {"fit --weights", "1 0 0 1 0 0 -2\n", "<stdin>:1: weight -2 must be finite and > 0"},
      {"fit --method quest", "1 0 0 1 0 0\n0 0 0 0 1 0\n", "<stdin>:2: source direction is the zero vector"},
      {"fit", "", "<stdin>: no correspondences"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli(c.args, c.input);
    EXPECT_EQ(r.exit_code, 2) << c.input;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << "stderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

TEST(CliFit, DegenerateInputExitsTwoWithTheReason) {
  const auto collinear = run_cli("fit", "0 0 0 0 0 0\n1 1 1 2 2 2\n2 2 2 4 4 4\n");
  EXPECT_EQ(collinear.exit_code, 2);
  EXPECT_NE(collinear.err.find("degenerate input: fewer than 3 non-collinear points"), std::string::npos)
      << collinear.err;
  // The symmetric mirror image: the best rotation is not unique (s2 == s3).
  const auto symmetric = run_cli("fit", "1 0 0 1 0 0\n0 1 0 0 1 0\n0 0 1 0 0 -1\n1 1 1 1 1 -1\n");
  EXPECT_EQ(symmetric.exit_code, 2);
  EXPECT_NE(symmetric.err.find("reflection with two equal singular values"), std::string::npos) << symmetric.err;
  const auto parallel = run_cli("fit --method q-method", "1 0 0 0 1 0\n2 0 0 0 3 0\n");
  EXPECT_EQ(parallel.exit_code, 2);
  EXPECT_NE(parallel.err.find("fewer than 2 non-parallel directions"), std::string::npos) << parallel.err;
  // A mirror image (z negated) of an asymmetric set: fit, but say that a reflection fits better.
  const auto mirror = run_cli("fit", "0 0 0 0 0 0\n2 0 0 2 0 0\n0 1 0 0 1 0\n0 0 0.5 0 0 -0.5\n1 1 1 1 1 -1\n");
  EXPECT_EQ(mirror.exit_code, 0) << mirror.err;
  EXPECT_NE(mirror.out.find("\"reflection_fits_better\": true"), std::string::npos) << mirror.out;
}

TEST(CliFit, UsageErrors) {
  for (const std::string args : {"fit --method bogus", "fit --method ransac", "fit --loss cauchy:1",
                                 "fit --method ceres --loss huber", "fit --threshold 1", "fit --frobnicate"}) {
    const auto r = run_cli(args, "1 0 0 1 0 0\n");
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_NE(r.err.find("--help"), std::string::npos) << args << ": " << r.err;
  }
  const auto help = run_cli("fit --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--method"), std::string::npos);
  EXPECT_NE(help.out.find("target = R * source"), std::string::npos);
}

TEST(CliFit, OutputFileIsAtomic) {
  const std::string dir = rotkit_test::scratch_dir("fit");
  const std::string path = dir + "/out.json";
  const auto bad = run_cli("fit -o '" + path + "'", "1 0 0 1 0 0\n1 0 0\n");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_TRUE(rotkit_test::read_file(path).empty()) << "no partial output file";
  const auto good = run_cli("fit -o '" + path + "'", "0 0 0 0 0 0\n1 0 0 1 0 0\n0 1 0 0 1 0\n0 0 1 0 0 1\n");
  EXPECT_EQ(good.exit_code, 0) << good.err;
  EXPECT_NE(rotkit_test::read_file(path).find("\"quaternion\""), std::string::npos);
}

}  // namespace
