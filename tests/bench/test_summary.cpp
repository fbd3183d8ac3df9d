// The recommendations of `rotkit bench accuracy` follow the measured records
// by the documented rule (rotkit/bench/summary.h), nothing typed in: the same
// regime with other figures gives another answer; peers, methods that failed
// a trial or missed a cell are never recommended; with outliers the highest
// breakdown point comes first; ties in accuracy go to the fastest, by the
// rotation-only time where there is one.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rotkit/bench/summary.h"

namespace rotkit {
namespace bench {
namespace {

Record record(const std::string& method, const std::string& sweep, double sigma, std::size_t n, double fraction,
              double rms, double seconds, double limit = NAN) {
  Record r;
  r.task = Task::average;
  r.noise = NoiseKind::gaussian;
  r.sweep = sweep;
  r.method = method;
  r.sigma_deg = sigma;
  r.n = n;
  r.outlier_fraction = fraction;
  r.trials = 100;
  r.rms_error_deg = rms;
  r.median_error_deg = rms;
  r.seconds_per_solve = seconds;
  r.seconds_rotation_only = NAN;
  if (std::isfinite(limit)) {
    r.limit_deg = limit;
    r.ratio = rms / limit;
  }
  return r;
}

// Three methods over a noise sweep of three cells, each `excess` x the limit.
std::vector<Record> noise_sweep(double exact_slow, double exact_fast, double biased) {
  std::vector<Record> out;
  for (double sigma : {0.1, 1.0, 10.0}) {
    const double limit = 0.17 * sigma;
    out.push_back(record("slow-exact", "noise", sigma, 100, 0, exact_slow * limit, 1e-5, limit));
    out.push_back(record("fast-exact", "noise", sigma, 100, 0, exact_fast * limit, 1e-6, limit));
    out.push_back(record("biased", "noise", sigma, 100, 0, biased * limit, 1e-7, limit));
  }
  return out;
}

const Recommendation& only(const std::vector<Recommendation>& recs) {
  EXPECT_EQ(recs.size(), 1u);
  return recs.front();
}

TEST(BenchSummary, TheFastestOfTheAsAccurateMethodsFromTheFigures) {
  const Recommendation r = only(recommend(noise_sweep(1.0, 1.01, 1.5), {}));
  EXPECT_EQ(r.method, "fast-exact");
  EXPECT_EQ(r.as_accurate, (std::vector<std::string>{"fast-exact", "slow-exact"}));
  EXPECT_NEAR(*r.worst_ratio, 1.01, 1e-12);
  EXPECT_NE(r.regime.find("gaussian noise, no outliers (sigma 0.1..10 deg, N 100; 3 cells)"), std::string::npos)
      << r.regime;
  EXPECT_NE(r.why.find("next slow-exact, 10.0x the time"), std::string::npos) << r.why;
  // Other figures, another answer: the fastest is now accurate, the fast one is not.
  const Recommendation other = only(recommend(noise_sweep(1.0, 1.3, 1.02), {}));
  EXPECT_EQ(other.method, "biased");
  EXPECT_EQ(other.as_accurate, (std::vector<std::string>{"biased", "slow-exact"}));
  // Only the slow one accurate: it is recommended, and the reason names the next best.
  const Recommendation alone = only(recommend(noise_sweep(1.0, 1.3, 1.5), {}));
  EXPECT_EQ(alone.method, "slow-exact");
  EXPECT_NE(alone.why.find("The only method that accurate (the next, fast-exact, is 30% above"), std::string::npos)
      << alone.why;
}

TEST(BenchSummary, PeersFailuresAndMissingCellsAreNotRecommended) {
  std::vector<Record> records = noise_sweep(1.2, 1.3, 1.5);
  for (double sigma : {0.1, 1.0, 10.0}) {
    Record peer = record("peer-best", "noise", sigma, 100, 0, 0.1 * sigma, 1e-9, 0.17 * sigma);
    peer.peer = true;
    records.push_back(peer);
  }
  // Best and fastest, but failed one trial of one cell.
  for (double sigma : {0.1, 1.0, 10.0}) records.push_back(record("flaky", "noise", sigma, 100, 0, 0.1 * sigma, 1e-9));
  records.back().failures = 1;
  // Best and fastest, but absent from a cell (as a method limited to small N).
  for (double sigma : {0.1, 1.0}) records.push_back(record("partial", "noise", sigma, 100, 0, 0.1 * sigma, 1e-9));
  const Recommendation r = only(recommend(records, {}));
  EXPECT_EQ(r.method, "slow-exact");
}

TEST(BenchSummary, RotationOnlyTimeRanksWhereMeasured) {
  std::vector<Record> records;
  for (double sigma : {1.0, 10.0}) {
    Record a = record("diagnosed", "noise", sigma, 100, 0, sigma, 1e-5);
    a.seconds_rotation_only = 1e-7;  // cheap estimate, costly diagnostics
    records.push_back(a);
    records.push_back(record("plain", "noise", sigma, 100, 0, sigma, 1e-6));
  }
  const Recommendation r = only(recommend(records, {}));
  EXPECT_EQ(r.method, "diagnosed");
  EXPECT_TRUE(std::isnan(r.worst_ratio.value_or(NAN)));  // no limit in these cells
  EXPECT_NE(r.why.find("100 ns per solve, rotation only"), std::string::npos) << r.why;
}

TEST(BenchSummary, WithOutliersTheHighestBreakdownPointComesFirst) {
  std::vector<Record> records;
  for (double f : {0.0, 0.2, 0.4}) {
    const double limit = 0.35;
    // Least squares: best without outliers, broken from 20 %; robust: 10 % worse, never broken.
    records.push_back(record("least-squares", "outliers", 2, 100, f, f == 0 ? limit : 40 * limit, 1e-6, limit));
    records.push_back(record("robust", "outliers", 2, 100, f, 1.1 * limit, 1e-5, limit));
  }
  std::vector<Breakdown> breakdowns(2);
  breakdowns[0].method = "least-squares";
  breakdowns[0].fraction = 0.2;
  breakdowns[0].largest_swept = 0.4;
  breakdowns[1].method = "robust";
  breakdowns[1].largest_swept = 0.4;
  const Recommendation r = only(recommend(records, breakdowns));
  EXPECT_TRUE(r.outliers);
  EXPECT_EQ(r.method, "robust");
  EXPECT_FALSE(r.breakdown.has_value());
  EXPECT_NE(r.why.find("breakdown point > 0.4"), std::string::npos) << r.why;
  EXPECT_NE(r.why.find("least-squares breaks down at 0.2"), std::string::npos) << r.why;
  EXPECT_NE(r.regime.find("outlier fraction 0..0.4"), std::string::npos) << r.regime;
}

TEST(BenchSummary, TextAndMarkdownCarryEveryRecommendationAndWhatWasSkipped) {
  const std::vector<Recommendation> recs = recommend(noise_sweep(1.0, 1.01, 1.5), {});
  RunNotes notes;
  notes.quick = true;
  notes.skipped = {"trajectories skipped: /x absent"};
  const std::string text = summary_text(recs, notes, "out/report.md");
  EXPECT_NE(text.find("(--quick"), std::string::npos) << text;
  EXPECT_NE(text.find("out/report.md"), std::string::npos) << text;
  EXPECT_NE(text.find("  average, gaussian noise, no outliers"), std::string::npos) << text;
  EXPECT_NE(text.find(": fast-exact\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  - trajectories skipped: /x absent"), std::string::npos) << text;
  const std::string md = summary_markdown(recs, notes);
  EXPECT_EQ(md.rfind("## Summary\n", 0), 0u) << md;
  EXPECT_NE(md.find("| average | gaussian noise, no outliers"), std::string::npos) << md;
  EXPECT_NE(md.find("**fast-exact**"), std::string::npos) << md;
  EXPECT_NE(md.find("- trajectories skipped: /x absent"), std::string::npos) << md;
}

}  // namespace
}  // namespace bench
}  // namespace rotkit
