#include "rotkit/bench/summary.h"
#include "rotkit/bench/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

namespace rotkit {
namespace bench {

namespace {

std::string seconds_text(double s) {
  if (!std::isfinite(s)) return "-";
  if (s < 1e-6) return fmt("%.3g ns", s * 1e9);
  if (s < 1e-3) return fmt("%.3g us", s * 1e6);
  if (s < 1) return fmt("%.3g ms", s * 1e3);
  return fmt("%.3g s", s);
}

// An excess over the best as a percentage: one decimal below 10 %.
std::string percent(double excess) {
  const double p = 100.0 * (excess - 1.0);
  return fmt(p < 10 ? "%.1f%%" : "%.0f%%", p);
}

// A cell of a regime: the swept axis and its place on the grid.
using CellKey = std::tuple<std::string, double, std::size_t, double>;

CellKey key_of(const Record& r) { return {r.sweep, r.sigma_deg, r.n, r.outlier_fraction}; }

std::string cell_text(const CellKey& k, bool outliers) {
  const auto& [sweep, sigma, n, fraction] = k;
  std::string out = "sigma " + fmt("%g", sigma) + " deg, N " + std::to_string(n);
  if (outliers) out += ", outliers " + fmt("%g", fraction);
  return out;
}

// The time that ranks methods: rotation only where measured, else the whole call.
double ranking_seconds(const Record& r) {
  return std::isfinite(r.seconds_rotation_only) ? r.seconds_rotation_only : r.seconds_per_solve;
}

// Breakdown fractions compare with "none up to the largest swept" as the best.
bool more_robust(const std::optional<double>& a, const std::optional<double>& b) {
  if (!a) return static_cast<bool>(b);
  return b && *a > *b;
}

std::string breakdown_text(const std::optional<double>& fraction, double largest) {
  return fraction ? fmt("%g", *fraction) : "> " + fmt("%g", largest) + " (none up to the largest fraction swept)";
}

struct Regime {
  Task task;
  NoiseKind noise;
  bool outliers;
  std::vector<const Record*> records;  // rotkit's own (no peers)
};

Recommendation recommend_in(const Regime& regime, const std::vector<Breakdown>& breakdowns) {
  Recommendation rec;
  rec.task = regime.task;
  rec.noise = regime.noise;
  rec.outliers = regime.outliers;

  std::map<CellKey, std::map<std::string, const Record*>> cells;
  std::vector<std::string> methods;
  std::set<double> sigmas, fractions;
  std::set<std::size_t> ns;
  for (const Record* r : regime.records) {
    cells[key_of(*r)][r->method] = r;
    if (std::find(methods.begin(), methods.end(), r->method) == methods.end()) methods.push_back(r->method);
    sigmas.insert(r->sigma_deg);
    ns.insert(r->n);
    fractions.insert(r->outlier_fraction);
  }
  const auto range = [](const auto& set, const char* format) {
    const std::string lo = fmt(format, static_cast<double>(*set.begin()));
    const std::string hi = fmt(format, static_cast<double>(*set.rbegin()));
    return lo == hi ? lo : lo + ".." + hi;
  };
  rec.regime = std::string(to_string(regime.noise)) + " noise, " +
               (regime.outliers ? "outlier fraction " + range(fractions, "%g") : std::string("no outliers")) +
               " (sigma " + range(sigmas, "%g") + " deg, N " + range(ns, "%.0f") + "; " +
               std::to_string(cells.size()) + " cells)";

  // 1. Candidates: an estimate in every trial of every cell.
  std::vector<std::string> candidates;
  for (const std::string& m : methods) {
    bool complete = true;
    for (const auto& [key, by_method] : cells) {
      const auto it = by_method.find(m);
      complete = complete && it != by_method.end() && it->second->trials > 0 && it->second->failures == 0 &&
                 std::isfinite(it->second->rms_error_deg);
    }
    if (complete) candidates.push_back(m);
  }
  if (candidates.empty()) {
    rec.why = "no rotkit method has an estimate in every trial of every cell of this regime";
    return rec;
  }

  // 2. With outliers: the highest breakdown point only.
  std::map<std::string, std::optional<double>> breakdown;
  double largest_swept = 0;
  for (const Breakdown& b : breakdowns) {
    if (b.task == regime.task) {
      breakdown[b.method] = b.fraction;
      largest_swept = std::max(largest_swept, b.largest_swept);
    }
  }
  std::vector<std::string> less_robust;
  if (regime.outliers) {
    std::optional<double> best = breakdown.count(candidates[0]) ? breakdown[candidates[0]] : std::optional<double>(0.0);
    for (const std::string& m : candidates) {
      if (breakdown.count(m) && more_robust(breakdown[m], best)) best = breakdown[m];
    }
    std::vector<std::string> kept;
    for (const std::string& m : candidates) {
      const bool as_robust = breakdown.count(m) && !more_robust(best, breakdown[m]);
      (as_robust ? kept : less_robust).push_back(m);
    }
    candidates = kept;
    rec.breakdown = best;
  }

  // 3. Accuracy: the worst excess over the best candidate of each cell.
  std::map<CellKey, double> best_rms;
  for (const auto& [key, by_method] : cells) {
    double b = INFINITY;
    for (const std::string& m : candidates) b = std::min(b, by_method.at(m)->rms_error_deg);
    best_rms[key] = b;
  }
  struct Score {
    std::string method;
    double typical = 1;  // geometric mean of the excess over the cells
    double worst = 1;
    CellKey worst_cell;
    std::optional<double> worst_ratio;
    double seconds = 0;
    bool rotation_only = true;
  };
  std::vector<Score> scores;
  for (const std::string& m : candidates) {
    Score s;
    s.method = m;
    double log_seconds = 0, log_excess = 0;
    for (const auto& [key, by_method] : cells) {
      const Record& r = *by_method.at(m);
      const double excess = best_rms[key] > 0 ? r.rms_error_deg / best_rms[key] : 1.0;
      log_excess += std::log(excess);
      if (excess >= s.worst) {
        s.worst = excess;
        s.worst_cell = key;
      }
      if (r.ratio && (!s.worst_ratio || *r.ratio > *s.worst_ratio)) s.worst_ratio = r.ratio;
      log_seconds += std::log(std::max(ranking_seconds(r), 1e-12));
      s.rotation_only = s.rotation_only && std::isfinite(r.seconds_rotation_only);
    }
    s.seconds = std::exp(log_seconds / static_cast<double>(cells.size()));
    s.typical = std::exp(log_excess / static_cast<double>(cells.size()));
    scores.push_back(s);
  }
  double best_typical = INFINITY;
  for (const Score& s : scores) best_typical = std::min(best_typical, s.typical);
  std::vector<Score> accurate, others;
  for (const Score& s : scores) (s.typical <= best_typical * kAccuracyTolerance ? accurate : others).push_back(s);
  // 4. The fastest of the accurate ones.
  std::sort(accurate.begin(), accurate.end(), [](const Score& a, const Score& b) { return a.seconds < b.seconds; });
  std::sort(others.begin(), others.end(), [](const Score& a, const Score& b) { return a.typical < b.typical; });
  const Score& pick = accurate.front();
  rec.method = pick.method;
  rec.worst_excess = pick.worst;
  rec.typical_excess = pick.typical;
  rec.worst_ratio = pick.worst_ratio;
  rec.seconds = pick.seconds;
  rec.rotation_only_time = pick.rotation_only;
  for (const Score& s : accurate) rec.as_accurate.push_back(s.method);

  std::ostringstream why;
  if (regime.outliers) {
    why << "breakdown point " << breakdown_text(rec.breakdown, largest_swept) << ", the highest measured";
    if (candidates.size() > 1) why << " (shared by " << candidates.size() << " methods)";
    if (!less_robust.empty()) {
      const std::string& first = less_robust.front();
      why << "; e.g. " << first << " breaks down at " << breakdown_text(breakdown[first], largest_swept);
    }
    why << ". ";
  }
  if (pick.worst < 1.005) {
    why << "The smallest RMS error (within 0.5%) in " << (cells.size() == 1 ? "the cell" : "every cell");
  } else {
    why << "RMS error " << percent(pick.typical) << " above the best method's in the geometric mean over the "
        << cells.size() << " cells, at most " << percent(pick.worst) << " (" << cell_text(pick.worst_cell, regime.outliers)
        << ")";
  }
  if (pick.worst_ratio) why << ", at most " << fmt("%.2f", *pick.worst_ratio) << "x the statistical limit";
  why << ". ";
  const std::string time = seconds_text(pick.seconds) + " per solve" + (pick.rotation_only ? ", rotation only" : "") +
                           " (geometric mean over the cells)";
  if (accurate.size() > 1) {
    why << "The fastest of the " << accurate.size() << " methods that accurate: " << time << "; next "
        << accurate[1].method << ", " << fmt("%.1f", accurate[1].seconds / pick.seconds) << "x the time.";
  } else {
    why << "The only method that accurate";
    if (!others.empty()) {
      why << " (the next, " << others.front().method << ", is " << percent(others.front().typical)
          << " above the best in the geometric mean)";
    }
    why << ": " << time << ".";
  }
  rec.why = why.str();
  return rec;
}

}  // namespace

std::vector<Recommendation> recommend(const std::vector<Record>& records, const std::vector<Breakdown>& breakdowns) {
  std::vector<Recommendation> out;
  for (Task task : {Task::average, Task::fit, Task::wahba}) {
    for (NoiseKind noise : {NoiseKind::gaussian, NoiseKind::heavy, NoiseKind::bounded}) {
      for (bool outliers : {false, true}) {
        Regime regime{task, noise, outliers, {}};
        for (const Record& r : records) {
          if (r.peer || r.task != task || r.noise != noise) continue;
          const bool in = outliers ? r.sweep == "outliers" : (r.sweep == "noise" || r.sweep == "n");
          if (in) regime.records.push_back(&r);
        }
        if (!regime.records.empty()) out.push_back(recommend_in(regime, breakdowns));
      }
    }
  }
  return out;
}

std::string summary_text(const std::vector<Recommendation>& recommendations, const RunNotes& notes,
                         const std::string& report) {
  std::ostringstream o;
  o << "Recommendations measured in this run" << (notes.quick ? " (--quick: a small grid, few trials)" : "")
    << (report.empty() ? "" : "; the tables are in " + report) << ":\n";
  if (recommendations.empty()) o << "  (no sweep was run)\n";
  for (const Recommendation& r : recommendations) {
    o << "  " << to_string(r.task) << ", " << r.regime << ": "
      << (r.method.empty() ? std::string("no recommendation") : r.method) << "\n      " << r.why << "\n";
  }
  if (!notes.skipped.empty()) {
    o << "Not measured, or measured differently from the full report:\n";
    for (const std::string& s : notes.skipped) o << "  - " << s << "\n";
  }
  return o.str();
}

std::string summary_markdown(const std::vector<Recommendation>& recommendations, const RunNotes& notes) {
  std::ostringstream md;
  md << "## Summary\n\n"
     << "Which estimator to use, read from the measured tables below by one rule (`rotkit bench accuracy` prints "
        "the same on standard output): of rotkit's methods with an estimate in every trial of every cell of a "
        "regime (with outliers: of those with the highest breakdown point), the ones whose RMS error is within "
     << fmt("%.0f", 100 * (kAccuracyTolerance - 1))
     << "% of the best method's in the geometric mean over the regime's cells (the excess over the most accurate "
        "method of each cell), and of these the fastest (geometric mean of the time per solve; rotation only where "
        "the method has that mode). The reasons quote the figures that decided.\n\n"
     << "| task | regime | use | why |\n|---|---|---|---|\n";
  for (const Recommendation& r : recommendations) {
    md << "| " << to_string(r.task) << " | " << r.regime << " | " << (r.method.empty() ? "-" : "**" + r.method + "**")
       << " | " << r.why << " |\n";
  }
  if (notes.quick) md << "\nMeasured with `--quick`: a small grid with few trials; the figures are rough.\n";
  if (!notes.skipped.empty()) {
    md << "\nNot measured in this run, or measured differently from the full report:\n\n";
    for (const std::string& s : notes.skipped) md << "- " << s << "\n";
  }
  md << "\n";
  return md.str();
}

}  // namespace bench
}  // namespace rotkit
