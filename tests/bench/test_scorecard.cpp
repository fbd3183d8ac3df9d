// The scorecard and the accuracy report as two layers: the measured data
// (one row per method and condition, finite values, the properties the
// numbers must have) and the rendering of hand-built data (closed forms of
// the formatting: every number put where the table says).
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "rotkit/bench/accuracy.h"
#include "rotkit/bench/scorecard.h"

namespace rotkit {
namespace bench {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(BenchScorecard, MeasuredDataHasOneRowPerMethodAndCondition) {
  const ScorecardData card = measure_scorecard(/*quick=*/true);
  EXPECT_EQ(card.operations.size(), 5u);  // matrix, Euler, axis-angle, quaternion, rotation vector
  for (const OperationCosts& r : card.operations) {
    for (double v : {r.ensure_ns, r.compose_ns, r.inverse_ns, r.transform_ns, r.interpolate_ns,
                     r.average_ns_per_sample}) {
      EXPECT_TRUE(std::isfinite(v) && v >= 0) << r.representation << ": " << v;
    }
    EXPECT_FALSE(r.ensure.method.empty());
    if (!r.ensure.alternative.empty()) {
      EXPECT_GT(r.ensure.alternative_ns, 0) << r.representation;
    }
  }
  ASSERT_EQ(card.interpolation_angles_deg.size(), 2u);
  ASSERT_EQ(card.interpolation_methods.size(), 5u);
  // Interpolation: methods x angles, each pair exactly once.
  ASSERT_EQ(card.interpolation.size(), card.interpolation_methods.size() * card.interpolation_angles_deg.size());
  std::set<std::pair<std::string, double>> seen;
  for (const InterpolationUniformity& u : card.interpolation) {
    EXPECT_TRUE(seen.insert({u.method, u.angle_deg}).second) << u.method << " " << u.angle_deg;
    EXPECT_TRUE(std::isfinite(u.rate_ratio) && u.rate_ratio >= 1 - 1e-9) << u.method;
    EXPECT_TRUE(std::isfinite(u.path_ratio) && u.path_ratio >= 1 - 1e-9) << u.method;  // no path beats the geodesic
    if (u.method == "quaternion SLERP") {
      EXPECT_NEAR(u.rate_ratio, 1.0, 1e-3);  // constant angular speed
      EXPECT_NEAR(u.path_ratio, 1.0, 1e-6);  // along the geodesic
    }
  }
  EXPECT_EQ(card.compositions, 100000);
  EXPECT_EQ(card.drift.size(), 6u);
  for (const CompositionDrift& d : card.drift) {
    EXPECT_TRUE(std::isfinite(d.off_manifold) && std::isfinite(d.angle_error_rad)) << d.representation;
  }
  // Averaging: the limit is the closed form sqrt(3) sigma / sqrt(N); the
  // quaternion-eigen mean is efficient (within the Monte-Carlo spread of 20 trials).
  EXPECT_EQ(card.averaging.size(), 6u);
  EXPECT_NEAR(card.averaging_limit_deg, std::sqrt(3.0) * card.averaging_sigma_deg / std::sqrt(card.averaging_n),
              1e-12);
  for (const AveragingError& a : card.averaging) {
    EXPECT_TRUE(std::isfinite(a.rms_deg) && a.rms_deg > 0) << a.method;
    if (a.method == "quaternion: eigen mean (Markley)") {
      EXPECT_GT(a.rms_deg / card.averaging_limit_deg, 0.6);
      EXPECT_LT(a.rms_deg / card.averaging_limit_deg, 1.5);
    }
  }
  // Gimbal lock: the closer to the lock, the larger the amplification.
  ASSERT_EQ(card.gimbal_lock.size(), 4u);
  for (std::size_t i = 1; i < card.gimbal_lock.size(); ++i) {
    EXPECT_LT(card.gimbal_lock[i].distance_deg, card.gimbal_lock[i - 1].distance_deg);
    EXPECT_GT(card.gimbal_lock[i].amplification, card.gimbal_lock[i - 1].amplification);
  }
  EXPECT_LT(card.gimbal_lock_roundtrip_rad, 1e-9);
  // Angle pi: rotations 2 d apart (d = 1e-6), rotation vectors 2 pi - 2 d apart,
  // canonical quaternions near antipodes (distance ~2).
  EXPECT_NEAR(card.angle_pi_rotation_change_rad, 2e-6, 1e-9);
  EXPECT_NEAR(card.angle_pi_rotvec_jump, 2 * kPi - 2e-6, 1e-8);
  EXPECT_NEAR(card.angle_pi_quaternion_jump, 2.0, 1e-6);
  EXPECT_EQ(card.near_pi.size(), 5u);
  for (const NearPiPrecision& p : card.near_pi) {
    EXPECT_TRUE(std::isfinite(p.rotkit_error_rad) && std::isfinite(p.ceres_error_rad)) << p.delta;
    EXPECT_LT(p.rotkit_error_rad, 1e-6) << p.delta;
  }
  EXPECT_EQ(card.ceres.size(), 7u);
  for (const CeresComparison& c : card.ceres) EXPECT_GT(c.rotkit_ns, 0) << c.operation;
}

// A small scorecard with round numbers.
ScorecardData hand_built_scorecard() {
  ScorecardData card;
  card.machine = {"2000-01-02 03:04 UTC", "Test CPU", 3, "Linux test", "gcc test"};
  card.inputs = 16;
  card.average_timing_n = 10;
  OperationCosts op;
  op.representation = "unit quaternion";
  op.storage = "4 doubles (32 B)";
  op.ensure_ns = 3.14;
  op.compose_ns = 123.4;
  op.inverse_ns = 0;
  op.transform_ns = 9.96;
  op.interpolate_ns = 10.4;
  op.average_ns_per_sample = 2.5e3;
  op.ensure = {"normalize", "", 0, ""};
  op.interpolate = {"SLERP", "NLERP", 7.34, ""};
  op.average = {"eigen mean", "NLERP mean", 42, "includes statistics"};
  card.operations = {op};
  card.compositions = 1000;
  card.drift = {{"unit quaternion (double)", 2.5e-15, 1.26e-13, "abs(norm(q) - 1)"}};
  card.interpolation_pairs = 4;
  card.interpolation_steps = 8;
  card.interpolation_methods = {"SLERP", "NLERP"};
  card.interpolation_angles_deg = {90, 170};
  // Deliberately out of order: the table is laid out by method, then angle.
  card.interpolation = {{"NLERP", 170, 1.5, 1.25}, {"SLERP", 90, 1, 1}, {"NLERP", 90, 1.125, 1.0625},
                        {"SLERP", 170, 1, 1}};
  card.matrix_blend_off_manifold = 0.25;
  card.quaternion_blend_norm = 0.5;
  card.averaging_n = 4;
  card.averaging_sigma_deg = 2;
  card.averaging_trials = 3;
  card.averaging_limit_deg = 0.5;
  card.averaging = {{"quaternion: eigen mean", 0.625}};
  card.gimbal_lock = {{1, 100}, {0.01, 12345}};
  card.gimbal_lock_roundtrip_rad = 0;
  card.angle_pi_rotation_change_rad = 2e-6;
  card.angle_pi_rotvec_jump = 6.25;
  card.angle_pi_quaternion_jump = 2;
  card.angle_pi_euler_jump = 0.5;
  card.near_pi_axes = 7;
  card.near_pi = {{1e-2, 1e-15, std::nan("")}};
  card.ceres = {{"quaternion product", 2, 3}};
  return card;
}

TEST(BenchScorecard, MarkdownRendersHandBuiltData) {
  const std::string md = scorecard_markdown(hand_built_scorecard());
  EXPECT_EQ(md.rfind("# Rotation representations: the scorecard, measured\n\n", 0), 0u);
  EXPECT_TRUE(contains(md, "Generated 2000-01-02 03:04 UTC on Test CPU (3 logical CPUs, `nproc`)")) << md;
  EXPECT_TRUE(contains(md, "over 16 random inputs"));
  EXPECT_TRUE(contains(md, "average (per sample, N = 10) |"));
  // ns: one decimal below 10, none from 10 on.
  EXPECT_TRUE(contains(md, "| unit quaternion | 4 doubles (32 B) | 3.1 | 123 | 0.0 | 10.0 | 10 | 2500 |\n")) << md;
  EXPECT_TRUE(contains(md, "- **unit quaternion**: ensure = normalize; interpolate = SLERP (NLERP: 7.3 ns); "
                           "average = eigen mean (NLERP mean: 42 ns per sample); includes statistics.\n"))
      << md;
  EXPECT_TRUE(contains(md, "## Error after 1000 compositions without renormalization"));
  EXPECT_TRUE(contains(md, "| unit quaternion (double) | 2.5e-15 | abs(norm(q) - 1) | 1.3e-13 |\n")) << md;
  EXPECT_TRUE(contains(md, "Mean over 4 random pairs of rotations the given angle apart, 8 steps in t."));
  EXPECT_TRUE(contains(md, "| method | 90 deg: rate ratio | 90 deg: path ratio | 170 deg: rate ratio | 170 deg: "
                           "path ratio |\n|---|---:|---:|---:|---:|\n| SLERP | 1.0000 | 1.0000 | 1.0000 | 1.0000 |\n"
                           "| NLERP | 1.1250 | 1.0625 | 1.5000 | 1.2500 |\n"))
      << md;
  EXPECT_TRUE(contains(md, "||M^T M - I||_F = 0.250 (mean), for quaternions |q| = 0.5000 (cos 22.5 deg = 0.9239)"));
  EXPECT_TRUE(contains(md, "N = 4 readings R exp(e), e ~ N(0, sigma^2 I), sigma = 2 deg per axis, uniformly random "
                           "truth, 3 seeded trials. The statistical limit sqrt(3) sigma / sqrt(N) = 0.5000 deg"));
  EXPECT_TRUE(contains(md, "| quaternion: eigen mean | 0.6250 | 1.250 |\n"));  // error / limit = 0.625 / 0.5
  EXPECT_TRUE(contains(md, "| 1 | 100 |\n| 0.01 | 1.23e+04 |\n"));
  EXPECT_TRUE(contains(md, "rotation vectors differ by 6.2500 (2 pi - 2 d)"));
  EXPECT_TRUE(contains(md, "(worst of 7 axes,"));
  EXPECT_TRUE(contains(md, "| 0.01 | 1.0e-15 | - |\n"));  // NaN renders as "-"
  EXPECT_TRUE(contains(md, "| quaternion product | 2.0 | 3.0 | 1.50 |\n"));
}

TEST(BenchScorecard, JsonRendersHandBuiltData) {
  const std::string js = scorecard_json(hand_built_scorecard());
  EXPECT_EQ(js.rfind("{\"machine\": {\"date_utc\": \"2000-01-02 03:04 UTC\", \"cpu_model\": \"Test CPU\", \"cpus\": 3", 0),
            0u)
      << js;
  EXPECT_TRUE(contains(js, "\"operations_ns\": [{\"representation\": \"unit quaternion\", \"storage\": \"4 doubles "
                           "(32 B)\", \"ensure\": 3.14, \"compose\": 123.4, \"inverse\": 0, \"transform\": 9.96, "
                           "\"interpolate\": 10.4, \"average_per_sample\": 2500}]"))
      << js;
  EXPECT_TRUE(contains(js, "\"compositions\": 1000"));
  EXPECT_TRUE(contains(js, "{\"method\": \"NLERP\", \"angle_deg\": 170, \"rate_ratio\": 1.5, \"path_ratio\": 1.25}"));
  EXPECT_TRUE(contains(js, "\"averaging\": {\"limit_deg\": 0.5, \"methods\": [{\"method\": \"quaternion: eigen "
                           "mean\", \"rms_deg\": 0.625}]}"));
  EXPECT_TRUE(contains(js, "\"angle_pi\": {\"rotation_change_rad\": 2e-06, \"rotvec_jump\": 6.25, "
                           "\"quaternion_jump\": 2}"));
  EXPECT_TRUE(contains(js, "\"ceres\": [{\"operation\": \"quaternion product\", \"rotkit_ns\": 2, \"ceres_ns\": 3}]}\n"));
}

TEST(BenchAccuracy, MeasuredRecordsAreOnePerApplicableMethodAndCell) {
  AccuracyOptions options;
  options.quick = true;
  options.tasks = {"wahba"};
  options.max_n = 30;
  options.trials = 2;
  options.scipy = false;
  options.real_data = false;
  const AccuracyResults results = measure_accuracy(options);
  ASSERT_FALSE(results.grid.empty());
  std::size_t expected = 0;
  const std::vector<Method> methods = default_methods();
  for (const Cell& c : results.grid) {
    EXPECT_EQ(c.task, Task::wahba);
    EXPECT_LE(c.n, 30u);
    EXPECT_EQ(c.trials, 2);
    for (const Method& m : methods) expected += m.task == c.task && c.n <= m.max_n ? 1 : 0;
  }
  EXPECT_EQ(results.records.size(), expected);
  for (const Record& r : results.records) {
    EXPECT_TRUE(std::isfinite(r.rms_error_deg) && r.rms_error_deg >= 0) << r.method;
    EXPECT_TRUE(std::isfinite(r.seconds_per_solve)) << r.method;
    EXPECT_EQ(r.trials + r.failures, 2) << r.method;
  }
  EXPECT_TRUE(results.scipy.empty());
  EXPECT_EQ(results.scipy_message, "scipy peer not run (--no-scipy).");
  EXPECT_TRUE(results.real_data.empty());
}

TEST(BenchAccuracy, RenderingHandBuiltResults) {
  AccuracyResults results;
  results.machine = {"2000-01-02 03:04 UTC", "Test CPU", 3, "Linux test", "gcc test"};
  results.seconds = 12.4;
  Cell cell;
  cell.task = Task::wahba;
  cell.sweep = "noise";
  cell.sigma_deg = 1;
  cell.n = 10;
  results.grid = {cell};
  Record r;
  r.task = Task::wahba;
  r.sweep = "noise";
  r.method = "q-method";
  r.sigma_deg = 1;
  r.n = 10;
  r.trials = 4;
  r.rms_error_deg = 0.5;
  r.limit_deg = 0.25;
  r.ratio = 2.0;
  r.seconds_per_solve = 1.5e-6;
  results.records = {r};
  results.scipy_message = "scipy peer not run (--no-scipy).";
  const std::string md = accuracy_markdown(results, {});
  EXPECT_EQ(md.rfind("## Accuracy\n\nGenerated by `rotkit bench accuracy` in 12 s (1 cells, 1 records). ", 0), 0u)
      << md;
  EXPECT_TRUE(contains(md, "### Wahba's problem (vector observations)\n\n#### error vs noise, gaussian noise (N = 10)"))
      << md;
  EXPECT_TRUE(contains(md, "| method \\ sigma (deg) | 1 |\n|---|---:|\n| *trials* | *4* |\n| *limit* | *0.25* |\n| q-method | 0.5 |\n"))
      << md;
  EXPECT_TRUE(contains(md, "Error / limit:\n\n| method \\ sigma (deg) | 1 |\n|---|---:|\n| q-method | 2.00 |\n")) << md;
  EXPECT_TRUE(contains(md, "| q-method | 1.5e-06 |\n")) << md;
  EXPECT_FALSE(contains(md, "Single rotation averaging"));  // no records of that task
  EXPECT_TRUE(contains(md, "### scipy in the same run\n\n"));
  EXPECT_TRUE(contains(md, "\n\nscipy peer not run (--no-scipy).\n\n"));
  // What a time includes is said under the table; no rotation-only table without such times.
  EXPECT_TRUE(contains(md, "One timed solve includes:\n\n- q-method: not stated\n")) << md;
  EXPECT_FALSE(contains(md, "the rotation only (`MeanOptions::rotation_only`")) << md;
  EXPECT_TRUE(contains(real_data_markdown(results), "Not run (--no-real-data).\n"));
  const std::string js = accuracy_results_json(results);
  EXPECT_EQ(js.rfind("{\"generator\": \"rotkit bench accuracy\", \"machine\": {\"date_utc\": ", 0), 0u) << js;
  EXPECT_TRUE(contains(js, "\"seconds\": 12.4,\n\"records\": [\n  {\"task\": \"wahba\", \"sweep\": \"noise\", "
                           "\"method\": \"q-method\""))
      << js;
  EXPECT_TRUE(contains(js, "\"ratio\": 2, \"seconds_per_solve\": 1.5e-06, \"seconds_rotation_only\": null}"));
  EXPECT_TRUE(contains(js, "\"breakdown\": [],\n\"scipy\": [],\n\"real_data\": {\"broad\": null, \"trajectories\": null}}\n"))
      << js;
}

}  // namespace
}  // namespace bench
}  // namespace rotkit
