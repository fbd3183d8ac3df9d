// The sweep machinery on tiny cells: every method recovers noise-free data
// (frame conventions of the peers included), efficient estimators meet the
// limit (Monte-Carlo), biased or inefficient ones are reported above it with
// the ratio their closed form predicts, breakdown points, determinism.
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rotkit/core/types.h"
#include "rotkit/average/mean.h"
#include "rotkit/bench/sweep.h"
#include "rotkit/core/so3.h"
#include "monte_carlo.h"

namespace rotkit {
namespace bench {
namespace {


Cell cell(Task task, double sigma_deg, std::size_t n, int trials, NoiseKind noise = NoiseKind::gaussian,
          double outliers = 0, std::uint64_t seed = 11) {
  Cell c;
  c.task = task;
  c.sweep = "noise";
  c.noise = noise;
  c.sigma_deg = sigma_deg;
  c.n = n;
  c.trials = trials;
  c.outlier_fraction = outliers;
  c.seed = seed;
  return c;
}

const Record& find(const std::vector<Record>& records, const std::string& method) {
  for (const Record& r : records) {
    if (r.method == method) return r;
  }
  ADD_FAILURE() << "no record for " << method;
  return records.front();
}

TEST(BenchSweep, EveryMethodRecoversNoiseFreeData) {
  const std::vector<Method> methods = default_methods();
  std::set<Task> seen;
  for (Task task : {Task::average, Task::fit, Task::wahba}) {
    const std::vector<Record> records = run_cell(cell(task, 1e-9, 12, 3), methods);
    ASSERT_FALSE(records.empty());
    for (const Record& r : records) {
      seen.insert(r.task);
      EXPECT_EQ(r.failures, 0) << r.method;
      EXPECT_EQ(r.trials, 3) << r.method;
      // 1e-9 degree of noise: every estimator (and its frame convention) must be right to ~1e-8 degree.
      EXPECT_LT(r.max_error_deg, 1e-6) << r.method;
    }
  }
  EXPECT_EQ(seen.size(), 3u);
}

TEST(BenchSweep, EfficientEstimatorsMeetTheLimitMonteCarlo) {
  // Small noise, many trials: the ML estimators reach the CRB to first order.
  // 400 trials give the RMS to about 2-3% (|e|^2 of a 3-D Gaussian has relative SD sqrt(2/3));
  // under the sanitizers 100 trials and twice the tolerance (tests/monte_carlo.h).
  const std::vector<Method> methods = default_methods();
  const int full = 400, trials = rotkit_test::monte_carlo_draws(full, 4);
  const double tolerance = rotkit_test::monte_carlo_tolerance(0.1, full, trials);
  const auto avg = run_cell(cell(Task::average, 1.0, 20, trials), methods);
  EXPECT_NEAR(*find(avg, "karcher").ratio, 1.0, tolerance);
  EXPECT_NEAR(*find(avg, "chordal").ratio, 1.0, tolerance);
  EXPECT_NEAR(*find(avg, "karcher").limit_deg, std::sqrt(3.0) * 1.0 / std::sqrt(20.0), 1e-12);
  const auto fit = run_cell(cell(Task::fit, 0.5, 20, trials), methods);
  EXPECT_NEAR(*find(fit, "kabsch").ratio, 1.0, tolerance);
  const auto wahba = run_cell(cell(Task::wahba, 0.5, 10, trials), methods);
  EXPECT_NEAR(*find(wahba, "q-method").ratio, 1.0, tolerance);
}

TEST(BenchSweep, BiasedEstimatorIsReportedAboveTheLimit) {
  // The chordal mean turned by a fixed 3x the limit: RMS^2 ~ limit^2 + bias^2,
  // ratio ~ sqrt(1 + 9) = 3.16; the unbiased mean stays near 1.
  const double sigma_deg = 2.0;
  const std::size_t n = 25;
  const double limit_rad = std::sqrt(3.0) * sigma_deg * kRadiansPerDegree / std::sqrt(static_cast<double>(n));
  Method biased;
  biased.name = "biased";
  biased.task = Task::average;
  biased.solve = [limit_rad](const Problem& p) {
    return Eigen::Quaterniond(average::chordal_mean(p.samples).rotation *
                              so3::exp_quat(Eigen::Vector3d(3 * limit_rad, 0, 0)));
  };
  // The first sample alone: E|e|^2 = 3 sigma^2, ratio sqrt(N) = 5.
  Method first;
  first.name = "first-sample";
  first.task = Task::average;
  first.solve = [](const Problem& p) { return p.samples.front(); };
  Method chordal;
  chordal.name = "chordal";
  chordal.task = Task::average;
  chordal.solve = [](const Problem& p) { return average::chordal_mean(p.samples).rotation; };
  const auto records = run_cell(cell(Task::average, sigma_deg, n, 400), {biased, first, chordal});
  EXPECT_NEAR(*find(records, "biased").ratio, std::sqrt(10.0), 0.25);
  EXPECT_NEAR(*find(records, "first-sample").ratio, 5.0, 0.4);
  EXPECT_NEAR(*find(records, "chordal").ratio, 1.0, 0.1);
  EXPECT_GT(*find(records, "biased").ratio, 2.5);
}

TEST(BenchSweep, LimitsOnlyWhereKnown) {
  const std::vector<Method> methods = default_methods();
  const auto bounded = run_cell(cell(Task::average, 5, 10, 3, NoiseKind::bounded), methods);
  for (const Record& r : bounded) {
    EXPECT_FALSE(r.limit_deg.has_value()) << r.method;
    EXPECT_FALSE(r.ratio.has_value()) << r.method;
  }
  const auto heavy = run_cell(cell(Task::average, 1, 16, 3, NoiseKind::heavy), methods);
  // Student t, 3 dof: 2 sigma / sqrt(N) = 0.5 degree.
  EXPECT_NEAR(*heavy.front().limit_deg, 0.5, 1e-12);
  // With outliers the limit is that of the inliers alone: 20 of 25 -> sqrt(3) 2 / sqrt(20).
  const auto outl = run_cell(cell(Task::average, 2, 25, 3, NoiseKind::gaussian, 0.2), methods);
  EXPECT_NEAR(*outl.front().limit_deg, std::sqrt(3.0) * 2 / std::sqrt(20.0), 1e-12);
}

TEST(BenchSweep, ProblemsAreDeterministicAndSharedByMethods) {
  const Cell c = cell(Task::fit, 1, 8, 2);
  const Problem a = make_problem(c, 1), b = make_problem(c, 1), other = make_problem(c, 0);
  EXPECT_EQ((a.source - b.source).norm(), 0.0);
  EXPECT_EQ((a.target - b.target).norm(), 0.0);
  EXPECT_GT((a.source - other.source).norm(), 0.0);
}

TEST(BenchSweep, BreakdownPointIsTheFirstFractionAboveTenTimesTheLimit) {
  auto rec = [](const std::string& method, double f, double median, double limit) {
    Record r;
    r.task = Task::average;
    r.sweep = "outliers";
    r.method = method;
    r.outlier_fraction = f;
    r.trials = 10;
    r.median_error_deg = median;
    r.limit_deg = limit;
    return r;
  };
  const std::vector<Record> records = {rec("a", 0.0, 0.1, 0.1), rec("a", 0.2, 0.5, 0.1), rec("a", 0.1, 1.5, 0.1),
                                       rec("b", 0.0, 0.1, 0.1), rec("b", 0.4, 0.9, 0.1)};
  const auto b = breakdown_points(records, 10);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].method, "a");
  ASSERT_TRUE(b[0].fraction.has_value());
  EXPECT_DOUBLE_EQ(*b[0].fraction, 0.1);  // sorted by fraction: 0.1 is the first above 1.0
  EXPECT_FALSE(b[1].fraction.has_value());
  EXPECT_DOUBLE_EQ(b[1].largest_swept, 0.4);
}

TEST(BenchSweep, InterruptFlagStopsTheCell) {
  std::atomic<bool> stop{true};
  RunOptions o;
  o.stop = &stop;
  EXPECT_THROW(run_cell(cell(Task::average, 1, 10, 5), default_methods(), o), Interrupted);
}

TEST(BenchSweep, QuickGridCoversEveryAxisAndTask) {
  std::set<std::string> seen;
  for (const Cell& c : default_grid(true)) {
    seen.insert(std::string(to_string(c.task)) + "/" + c.sweep + "/" + to_string(c.noise));
  }
  for (const char* key : {"average/noise/gaussian", "average/n/bounded", "average/noise/heavy", "average/outliers/gaussian",
                          "fit/noise/gaussian", "fit/n/gaussian", "fit/outliers/gaussian", "wahba/noise/gaussian",
                          "wahba/n/gaussian", "wahba/outliers/gaussian"}) {
    EXPECT_TRUE(seen.count(key)) << key;
  }
  double lo = 1e9, hi = 0;
  std::size_t nmax = 0;
  for (const Cell& c : default_grid(false)) {
    lo = std::min(lo, c.sigma_deg);
    hi = std::max(hi, c.sigma_deg);
    nmax = std::max(nmax, c.n);
  }
  EXPECT_DOUBLE_EQ(lo, 0.1);
  EXPECT_DOUBLE_EQ(hi, 30);
  EXPECT_EQ(nmax, 100000u);
}

}  // namespace
}  // namespace bench
}  // namespace rotkit
