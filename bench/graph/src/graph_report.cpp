// Writers of `rotkit bench graph`: graph_results.json (read by
// scripts/bench_graph_plots.py), graph.md and the stdout summary.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "rotkit/bench/accuracy.h"
#include "rotkit/bench/graph_bench.h"
#include "rotkit/bench/report.h"
#include "rotkit/bench/scipy_peer.h"
#include "rotkit/bench/sweep.h"
#include "rotkit/core/types.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace bench {

namespace {

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}
std::string general(double v, int digits = 4) {
  if (!std::isfinite(v)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.*g", digits, v);
  return text;
}
std::string seconds_text(double s) {
  if (!std::isfinite(s)) return "-";
  char text[64];
  if (s < 1e-3) {
    std::snprintf(text, sizeof text, "%.0f us", s * 1e6);
  } else if (s < 1) {
    std::snprintf(text, sizeof text, "%.1f ms", s * 1e3);
  } else {
    std::snprintf(text, sizeof text, "%.2f s", s);
  }
  return text;
}
// A failure message fit for one table cell (no '|' or newline).
std::string cell_text(std::string s) {
  for (char& c : s) {
    if (c == '|' || c == '\n' || c == '\r') c = ' ';
  }
  if (s.size() > 120) s = s.substr(0, 117) + "...";
  return s;
}
std::string failed(const std::string& why) { return "failed: " + cell_text(why); }

std::string run_json(const MethodRun& r) {
  std::ostringstream o;
  o << "{\"method\": " << json_string(r.method) << ", \"ok\": " << (r.ok ? "true" : "false")
    << ", \"failure\": " << (r.ok ? "null" : json_string(r.failure)) << ", \"seconds\": " << json_number(r.seconds);
  if (r.ok) {
    o << ", \"views\": " << r.views << ", \"components\": " << r.components << ", \"cost\": " << json_number(r.cost)
      << ", \"chordal_cost\": " << json_number(r.chordal_cost) << ", \"iterations\": " << r.iterations
      << ", \"converged\": " << (r.converged ? "true" : "false")
      << ", \"certificate_computed\": " << (r.certificate_computed ? "true" : "false")
      << ", \"certified\": " << (r.certified ? "true" : "false") << ", \"lambda_min\": " << json_number(r.lambda_min)
      << ", \"suboptimality_bound\": " << json_number(r.suboptimality_bound)
      << ", \"outlier_edges\": " << r.outlier_edges << ", \"rms_error_deg\": " << json_number(r.rms_error_deg)
      << ", \"median_error_deg\": " << json_number(r.median_error_deg)
      << ", \"mean_error_deg\": " << json_number(r.mean_error_deg)
      << ", \"max_error_deg\": " << json_number(r.max_error_deg)
      << ", \"truth_failure\": " << (r.truth_failure.empty() ? "null" : json_string(r.truth_failure))
      << ", \"median_residual_deg\": " << json_number(r.median_residual_deg)
      << ", \"share_residual_under_5deg\": " << json_number(r.share_residual_under_5deg);
  }
  o << "}";
  return o.str();
}

std::string synthetic_json(const SyntheticRecord& r) {
  std::ostringstream o;
  o << "{\"sweep\": " << json_string(r.sweep) << ", \"topology\": " << json_string(to_string(r.spec.topology))
    << ", \"views\": " << r.spec.views << ", \"edges\": " << r.edges << ", \"noise_deg\": " << json_number(r.spec.noise_deg)
    << ", \"outlier_fraction\": " << json_number(r.spec.outlier_fraction)
    << ", \"outliers\": " << json_string(to_string(r.spec.outliers)) << ", \"seed\": " << r.spec.seed
    << ", \"method\": " << json_string(r.method) << ", \"peer\": " << (r.peer ? "true" : "false")
    << ", \"trials\": " << r.trials << ", \"failures\": " << r.failures
    << ", \"failure\": " << (r.failure.empty() ? "null" : json_string(r.failure))
    << ", \"rms_error_deg\": " << json_number(r.rms_error_deg)
    << ", \"median_error_deg\": " << json_number(r.median_error_deg)
    << ", \"inlier_only_median_error_deg\": " << json_number(r.inlier_only_median_error_deg)
    << ", \"max_error_deg\": " << json_number(r.max_error_deg) << ", \"crb_rms_deg\": " << json_number(r.crb_rms_deg)
    << ", \"crb_failure\": " << (r.crb_failure.empty() ? "null" : json_string(r.crb_failure))
    << ", \"ratio_to_crb\": " << json_number(r.ratio_to_crb) << ", \"seconds\": " << json_number(r.seconds)
    << ", \"certified_all\": " << (r.certified_all ? "true" : "false") << "}";
  return o.str();
}

// The value of a synthetic cell for a table: the RMS error, or why not.
std::string error_cell(const SyntheticRecord& r, bool median) {
  const std::optional<double>& v = median ? r.median_error_deg : r.rms_error_deg;
  if (v) {
    std::string s = general(*v, 3);
    if (r.failures > 0) s += " (" + std::to_string(r.failures) + "/" + std::to_string(r.trials) + " failed)";
    return s;
  }
  return r.failures == r.trials ? "failed" : "n/a";
}

// The distinct (topology, outlier kind) groups of a sweep, in run order.
std::vector<std::pair<GraphTopology, OutlierKind>> groups_of(const std::vector<SyntheticRecord>& records,
                                                             const std::string& sweep) {
  std::vector<std::pair<GraphTopology, OutlierKind>> out;
  for (const SyntheticRecord& r : records) {
    if (r.sweep != sweep) continue;
    const auto key = std::make_pair(r.spec.topology, r.spec.outliers);
    if (std::find(out.begin(), out.end(), key) == out.end()) out.push_back(key);
  }
  return out;
}

double swept_value(const SyntheticRecord& r) {
  if (r.sweep == "noise") return r.spec.noise_deg;
  if (r.sweep == "outliers") return r.spec.outlier_fraction;
  return static_cast<double>(r.spec.views);
}

std::string swept_label(const std::string& sweep, double v) {
  if (sweep == "noise") return general(v) + " deg";
  if (sweep == "outliers") return fixed(100 * v, 0) + "%";
  return "n=" + general(v, 6);
}

// One table per group: methods x swept values, RMS (or median) error in
// degrees, the bound as the last row; failures listed below the table.
std::string sweep_tables(const std::vector<SyntheticRecord>& records, const std::string& sweep, bool median,
                         bool with_seconds) {
  std::ostringstream o;
  for (const auto& [topology, kind] : groups_of(records, sweep)) {
    std::vector<const SyntheticRecord*> group;
    std::vector<double> values;
    std::vector<std::string> methods;
    for (const SyntheticRecord& r : records) {
      if (r.sweep != sweep || r.spec.topology != topology || r.spec.outliers != kind) continue;
      group.push_back(&r);
      if (std::find(values.begin(), values.end(), swept_value(r)) == values.end()) values.push_back(swept_value(r));
      if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) methods.push_back(r.method);
    }
    const SyntheticRecord& first = *group.front();
    o << "\n**" << to_string(topology) << " graph";
    if (sweep != "size") o << ", n = " << first.spec.views;
    if (sweep != "noise") o << ", noise " << general(first.spec.noise_deg) << " deg";
    if (sweep == "outliers") o << ", " << to_string(kind) << " outliers";
    o << "** (" << (median ? "median" : "RMS") << " error over views after gauge alignment, degrees; "
      << first.trials << " trial" << (first.trials == 1 ? "" : "s") << " per cell)\n\n| method |";
    for (double v : values) o << " " << swept_label(sweep, v) << " |";
    o << "\n|---|";
    for (std::size_t k = 0; k < values.size(); ++k) o << "---:|";
    o << "\n";
    auto find = [&](const std::string& m, double v) -> const SyntheticRecord* {
      for (const SyntheticRecord* r : group) {
        if (r->method == m && swept_value(*r) == v) return r;
      }
      return nullptr;
    };
    std::map<std::string, std::string> failures, truth_failures;
    for (const std::string& m : methods) {
      o << "| " << m << (m == kCeresPeerName ? " (peer)" : "") << " |";
      for (double v : values) {
        const SyntheticRecord* r = find(m, v);
        o << " " << (r ? error_cell(*r, median) : "") << " |";
        if (r && !r->failure.empty() && !failures.count(m)) failures[m] = r->failure;
        if (r && !r->truth_failure.empty() && !truth_failures.count(m)) truth_failures[m] = r->truth_failure;
      }
      o << "\n";
    }
    o << "| **Cramer-Rao bound** (RMS) |";
    std::string crb_failure;
    for (double v : values) {
      const SyntheticRecord* r = find(methods.front(), v);
      o << " " << (r && r->crb_rms_deg ? general(*r->crb_rms_deg, 3) : "n/a") << " |";
      if (r && !r->crb_rms_deg && crb_failure.empty()) crb_failure = r->crb_failure;
    }
    o << "\n";
    if (!median) {
      o << "| *edges* |";
      for (double v : values) {
        const SyntheticRecord* r = find(methods.front(), v);
        o << " " << (r ? std::to_string(r->edges) : "") << " |";
      }
      o << "\n";
    }
    if (with_seconds) {
      o << "\nTime per solve:\n\n| method |";
      for (double v : values) o << " " << swept_label(sweep, v) << " |";
      o << "\n|---|";
      for (std::size_t k = 0; k < values.size(); ++k) o << "---:|";
      o << "\n";
      for (const std::string& m : methods) {
        o << "| " << m << " |";
        for (double v : values) {
          const SyntheticRecord* r = find(m, v);
          o << " " << (r && r->failures < r->trials ? seconds_text(r->seconds) : "failed") << " |";
        }
        o << "\n";
      }
    }
    if (!failures.empty() || !truth_failures.empty() || !crb_failure.empty()) o << "\n";
    for (const auto& [m, why] : failures) o << "- " << m << ": " << failed(why) << "\n";
    for (const auto& [m, why] : truth_failures) {
      o << "- " << m << ": ran, but no errors against the truth (alignment " << failed(why) << ")\n";
    }
    if (!crb_failure.empty()) o << "- Cramer-Rao bound: " << failed(crb_failure) << "\n";
  }
  return o.str();
}

std::string lambda_text(const MethodRun& r) {
  if (!r.certificate_computed) return "-";
  return general(r.lambda_min, 3);
}

std::string sesync_match(const MethodRun& r, const DatasetResult& d) {
  if (!d.sesync || !r.ok) return "-";
  const double rel = (r.chordal_cost - d.sesync->optimal_cost) / d.sesync->optimal_cost;
  return general(rel, 2) + (matches_sesync_cost(r.chordal_cost, d.sesync->optimal_cost) ? " (match)" : "");
}

std::string dataset_table(const DatasetResult& d) {
  std::ostringstream o;
  o << "\n### " << d.name << "\n\n`" << d.path << "` (" << d.format << "): " << d.views << " views, " << d.edges
    << " edges.";
  if (!d.truth_note.empty()) o << " Truth: " << d.truth_note << ".";
  if (d.sesync) {
    o << " SE-Sync on this machine: " << seconds_text(d.sesync->seconds) << " to the certified optimum, cost "
      << general(d.sesync->optimal_cost, 12) << ".";
  }
  o << "\n\n| method | time | / ceres peer | chordal cost | rel. to SE-Sync | certified | lambda_min | iterations "
       "| converged | outlier edges | median residual | edges < 5 deg |"
    << (d.has_truth ? " RMS error | median error | max error |" : "") << "\n|---|---:|---:|---:|---:|---|---:|---:|---|---:|---:|---:|"
    << (d.has_truth ? "---:|---:|---:|" : "") << "\n";
  const double peer_seconds = d.peer && d.peer->ok ? d.peer->seconds : std::nan("");
  std::vector<const MethodRun*> rows;
  for (const MethodRun& r : d.runs) rows.push_back(&r);
  if (d.peer) rows.push_back(&*d.peer);
  for (const MethodRun* r : rows) {
    const bool peer = r->method == kCeresPeerName;
    o << "| " << r->method << (peer ? " (peer)" : "") << " |";
    if (!r->ok) {
      o << " " << failed(r->failure) << " |";
      for (int k = 0; k < (d.has_truth ? 13 : 10); ++k) o << " |";
      o << "\n";
      continue;
    }
    o << " " << seconds_text(r->seconds) << " | " << (peer ? "1" : general(r->seconds / peer_seconds, 3)) << " | "
      << general(r->chordal_cost, 11) << " | " << sesync_match(*r, d) << " | "
      << (r->certificate_computed ? (r->certified ? "yes" : "no") : "-") << " | " << lambda_text(*r) << " | "
      << r->iterations << " | " << (r->converged ? "yes" : "no") << " | "
      << (peer ? std::string("-") : std::to_string(r->outlier_edges)) << " | "
      << general(r->median_residual_deg, 3) << " deg | " << fixed(100 * r->share_residual_under_5deg, 1) << "% |";
    if (d.has_truth) {
      if (r->rms_error_deg) {
        o << " " << general(*r->rms_error_deg, 3) << " deg | " << general(*r->median_error_deg, 3) << " deg | "
          << general(*r->max_error_deg, 3) << " deg |";
      } else {
        o << " alignment " << failed(r->truth_failure) << " | | |";
      }
    }
    o << "\n";
  }
  return o.str();
}

std::string speed_table(const GraphBenchResults& results) {
  std::ostringstream o;
  o << "\n| dataset | views | edges |";
  for (const std::string& m : results.methods) o << " " << m << " |";
  o << " ceres peer | SE-Sync (published, this machine) |\n|---|---:|---:|";
  for (std::size_t k = 0; k < results.methods.size() + 2; ++k) o << "---:|";
  o << "\n";
  for (const DatasetResult& d : results.datasets) {
    if (!d.present || !d.skipped.empty()) continue;
    const double peer = d.peer && d.peer->ok ? d.peer->seconds : std::nan("");
    o << "| " << d.name << " | " << d.views << " | " << d.edges << " |";
    for (const MethodRun& r : d.runs) {
      if (!r.ok) {
        o << " failed |";
      } else {
        o << " " << seconds_text(r.seconds) << (std::isfinite(peer) ? " (" + general(r.seconds / peer, 2) + "x)" : "")
          << " |";
      }
    }
    o << " " << (d.peer ? (d.peer->ok ? seconds_text(d.peer->seconds) : "failed") : "not run") << " | "
      << (d.sesync ? seconds_text(d.sesync->seconds) : "") << " |\n";
  }
  return o.str();
}

// Why a synthetic record has no value: the method failed, the alignment
// failed, or the bound could not be computed.
std::string missing_value(const SyntheticRecord& r, bool bound) {
  if (!r.failure.empty()) return failed(r.failure);
  if (!r.truth_failure.empty()) return "alignment " + failed(r.truth_failure);
  if (bound && !r.crb_failure.empty()) return "bound " + failed(r.crb_failure);
  return "n/a";
}

// Issue 10's targets (deliverable 7), each checked on what this run
// measured; the methods concerned are chosen by their registry traits.
std::string targets_markdown(const GraphBenchResults& results) {
  std::ostringstream o;
  o << "\n| target | method | case | measured | met |\n|---|---|---|---|---|\n";
  auto traits = [](const std::string& m) { return graph::find_graph_method(m); };
  auto yes = [](bool met) { return met ? "yes" : "**no**"; };
  int rows = 0;
  const std::set<std::string> certified_sets = {"sphere2500", "torus3D", "parking-garage", "smallGrid3D",
                                                "cycle20", "cycle50", "cycle100", "cycle200"};
  for (const DatasetResult& d : results.datasets) {
    if (!d.skipped.empty() || !certified_sets.count(d.name)) continue;
    for (const MethodRun& r : d.runs) {
      const graph::GraphMethod* m = traits(r.method);
      if (!m || !m->certifies) continue;
      ++rows;
      if (!r.ok) {
        o << "| certified" << (d.sesync ? " at SE-Sync's optimal cost (1e-8)" : "") << " | " << r.method << " | " << d.name << " | " << failed(r.failure) << " | **no** |\n";
        continue;
      }
      const bool cost_ok = !d.sesync || matches_sesync_cost(r.chordal_cost, d.sesync->optimal_cost);
      o << "| certified" << (d.sesync ? " at SE-Sync's optimal cost (1e-8)" : "") << " | " << r.method << " | "
        << d.name << " | " << (r.certified ? "certified" : "not certified") << ", lambda_min " << general(r.lambda_min, 3)
        << (d.sesync ? ", cost rel. " + general((r.chordal_cost - d.sesync->optimal_cost) / d.sesync->optimal_cost, 2)
                     : std::string())
        << " | " << yes(r.certified && cost_ok) << " |\n";
      if (d.sesync && d.name != "smallGrid3D") {
        const double limit = 0.5 * d.sesync->seconds;
        o << "| certified in at most half of SE-Sync's time | " << r.method << " | " << d.name << " | "
          << seconds_text(r.seconds) << " (limit " << seconds_text(limit) << ") | " << yes(r.seconds <= limit)
          << " |\n";
      }
    }
  }
  for (const DatasetResult& d : results.datasets) {
    if (!d.skipped.empty() || d.name != "madrid-metropolis") continue;
    for (const MethodRun& r : d.runs) {
      const graph::GraphMethod* m = traits(r.method);
      if (!m || !m->robust) continue;
      ++rows;
      o << "| robust solve on Madrid Metropolis in at most 1 s | " << r.method << " | " << d.name << " | "
        << (r.ok ? seconds_text(r.seconds) : failed(r.failure)) << " | " << yes(r.ok && r.seconds <= 1) << " |\n";
    }
  }
  auto find = [&](const std::string& sweep, const std::string& method, GraphTopology t, double fraction,
                  double noise) -> const SyntheticRecord* {
    for (const SyntheticRecord& r : results.synthetic) {
      if (r.sweep == sweep && r.method == method && r.spec.topology == t && r.spec.outliers == OutlierKind::uniform &&
          r.spec.outlier_fraction == fraction && r.spec.noise_deg == noise) {
        return &r;
      }
    }
    return nullptr;
  };
  for (const std::string& method : results.methods) {
    const graph::GraphMethod* m = traits(method);
    if (!m) continue;
    if (m->robust && !m->uses_ceres) {  // ceres is plain L2 unless given a loss (the sweep's rule too)
      // Outlier-free: the same graphs without their outlier edges
      // (SyntheticRecord::inlier_only_median_error_deg says why not the 0% cell).
      const SyntheticRecord* with = find("outliers", method, GraphTopology::erdos_renyi, 0.4, 2);
      if (with) {
        ++rows;
        const bool have = with->median_error_deg && with->inlier_only_median_error_deg;
        const double ratio = have ? *with->median_error_deg / *with->inlier_only_median_error_deg : std::nan("");
        o << "| 40% random outliers: median error at most 1.2 x outlier-free (same graph, outlier edges removed) | "
          << method << " | erdos-renyi, n = " << with->spec.views << ", 2 deg | "
          << (have ? general(*with->median_error_deg, 3) + " / " + general(*with->inlier_only_median_error_deg, 3) +
                         " deg = " + general(ratio, 3)
                   : missing_value(*with, false))
          << " | " << yes(have && ratio <= 1.2) << " |\n";
      }
    }
    if (m->certifies) {
      for (GraphTopology t : {GraphTopology::erdos_renyi, GraphTopology::cycle_chords}) {
        const SyntheticRecord* r = find("noise", method, t, 0, 1);
        if (!r) continue;
        ++rows;
        o << "| error within 10% of the Cramer-Rao bound at small noise | " << method << " | " << to_string(t)
          << ", n = " << r->spec.views << ", 1 deg | "
          << (r->ratio_to_crb ? "RMS / bound = " + general(*r->ratio_to_crb, 3)
                              : missing_value(*r, true))
          << " | " << yes(r->ratio_to_crb && *r->ratio_to_crb <= 1.1) << " |\n";
      }
    }
    for (GraphTopology t : {GraphTopology::erdos_renyi, GraphTopology::cycle_chords}) {
      const SyntheticRecord* r = find("noise-free", method, t, 0, 0);
      if (!r) continue;
      ++rows;
      const double limit_deg = 1e-9 * kDegreesPerRadian;
      o << "| noise-free graph recovered to 1e-9 rad | " << method << " | " << to_string(t) << ", n = "
        << r->spec.views << " | "
        << (r->max_error_deg ? "max error " + general(*r->max_error_deg / kDegreesPerRadian, 2) + " rad"
                             : missing_value(*r, false))
        << " | " << yes(r->max_error_deg && *r->max_error_deg <= limit_deg) << " |\n";
    }
  }
  return rows > 0 ? o.str() : std::string();
}

}  // namespace

std::string graph_results_json(const GraphBenchResults& results) {
  std::ostringstream o;
  o << "{\"suite\": \"graph\", \"quick\": " << (results.quick ? "true" : "false")
    << ", \"seconds\": " << json_number(results.seconds) << ", \"machine\": " << machine_json(machine_info())
    << ",\n \"methods\": [";
  for (std::size_t k = 0; k < results.methods.size(); ++k) o << (k ? ", " : "") << json_string(results.methods[k]);
  o << "],\n \"peer\": " << json_string(kCeresPeerName) << ",\n \"synthetic\": [";
  for (std::size_t k = 0; k < results.synthetic.size(); ++k) {
    o << (k ? ",\n  " : "\n  ") << synthetic_json(results.synthetic[k]);
  }
  o << "],\n \"datasets\": [";
  for (std::size_t k = 0; k < results.datasets.size(); ++k) {
    const DatasetResult& d = results.datasets[k];
    o << (k ? ",\n  " : "\n  ") << "{\"name\": " << json_string(d.name) << ", \"path\": " << json_string(d.path)
      << ", \"format\": " << json_string(d.format) << ", \"present\": " << (d.present ? "true" : "false")
      << ", \"skipped\": " << (d.skipped.empty() ? "null" : json_string(d.skipped)) << ", \"views\": " << d.views
      << ", \"edges\": " << d.edges << ", \"has_truth\": " << (d.has_truth ? "true" : "false")
      << ", \"truth_note\": " << json_string(d.truth_note) << ", \"sesync_seconds\": "
      << (d.sesync ? json_number(d.sesync->seconds) : "null")
      << ", \"sesync_cost\": " << (d.sesync ? json_number(d.sesync->optimal_cost) : "null") << ",\n   \"runs\": [";
    for (std::size_t j = 0; j < d.runs.size(); ++j) o << (j ? ",\n    " : "\n    ") << run_json(d.runs[j]);
    o << "],\n   \"ceres_peer\": " << (d.peer ? run_json(*d.peer) : "null") << "}";
  }
  o << "]}\n";
  return o.str();
}

std::string graph_markdown(const GraphBenchResults& results, const std::set<std::string>& plots,
                           const std::string& command) {
  std::ostringstream o;
  o << "# Multiple rotation averaging: accuracy, certificates and speed\n\n"
    << "Generated by `" << command << "` (" << (results.quick ? "quick" : "full") << " run, "
    << fixed(results.seconds, 0) << " s); do not edit by hand.\n\n" << machine_markdown(machine_info()) << "\n"
    << "Every method of the registry `graph::graph_methods()` is run (a method that throws is reported as "
       "\"failed: why\"), beside the peer *ceres-peer*: the Ceres problem a user would write without rotkit "
       "(Eigen quaternions on `ceres::EigenQuaternionManifold`, autodiff residual "
       "sqrt(information) log(R_ij^T R_i^T R_j), `SPARSE_NORMAL_CHOLESKY`, one thread, the anchor of each "
       "component constant, Ceres' default tolerances), started from the spanning tree; its time does not "
       "include the spanning tree. Times are wall clock of one call of `graph::average_graph` (the fastest of 3 "
       "on the real graphs in the full run), single thread.\n\n| method | summary |\n|---|---|\n";
  for (const graph::GraphMethod& m : graph::graph_methods()) {
    if (std::find(results.methods.begin(), results.methods.end(), m.name) == results.methods.end()) continue;
    o << "| " << m.name << " | " << cell_text(m.summary) << " |\n";
  }

  auto plot = [&](const std::string& name, const std::string& caption) {
    if (plots.count(name)) o << "\n![" << caption << "](" << name << ")\n";
  };

  if (!results.synthetic.empty()) {
    o << "\n## Synthetic graphs against the truth and the Cramer-Rao bound\n\n"
      << "Graphs with known rotations from the data module's `data::generate_rotation_graph` (view 0 the identity, "
         "the others uniform random): *erdos-renyi* G(n, p) (p = 0.05 up to 1000 views, mean degree 20 beyond, at "
         "least 2 ln(n) / n) and *cycle-chords* (a cycle plus n / 4 random chords). "
         "Erdos-Renyi graphs stop at 1000 views: a random graph has no small separators, so the sparse Cholesky "
         "factorizations (chordal, ceres, the peer) fill in densely (30,000^2 doubles at 10,000 views). "
         "Inlier edges measure "
         "R_i^T R_j exp(e), e ~ N(0, sigma^2 I), information I / sigma^2; *uniform* outliers measure Haar-random "
         "rotations, *adversarial* ones all agree with one wrong set of rotations (with the same noise). Errors are the angles "
         "d(R_i_true, G R_i) after the gauge G is aligned (`graph::compare_to_truth`). The bound is the "
         "Cramer-Rao bound for synchronization of rotations (Boumal, Singer, Absil, Blondel 2014; "
         "`graph::cramer_rao_bound`, its intrinsic form: the bound on the error after the global alignment) of "
         "the same graph's inlier edges: what an unbiased estimator that knew the outliers could reach.\n";
    o << "\n### Error against noise\n" << sweep_tables(results.synthetic, "noise", false, false);
    plot("graph_noise_erdos-renyi.png", "RMS error vs noise, Erdos-Renyi graphs");
    plot("graph_noise_cycle-chords.png", "RMS error vs noise, cycles with chords");
    o << "\n### Error against the outlier fraction\n" << sweep_tables(results.synthetic, "outliers", true, false);
    for (const char* t : {"erdos-renyi", "cycle-chords"}) {
      for (const char* k : {"uniform", "adversarial"}) {
        plot(std::string("graph_outliers_") + t + "_" + k + ".png",
             std::string("median error vs outlier fraction, ") + t + ", " + k);
      }
    }
    o << "\n### Noise-free graphs\n" << sweep_tables(results.synthetic, "noise-free", false, false);
    o << "\n### Error and time against the size\n" << sweep_tables(results.synthetic, "size", false, true);
    plot("graph_size.png", "time per solve vs views");
  }

  const std::string targets = targets_markdown(results);
  if (!targets.empty()) {
    o << "\n## Issue 10's targets, as measured in this run\n\nThe methods are those whose registry traits the "
         "target concerns (certifies, robust); every method for the noise-free recovery.\n"
      << targets;
  }

  if (!results.datasets.empty()) {
    o << "\n## Real graphs\n\nFrom the shared data folder (" << (results.shared_data.empty() ? "-" : results.shared_data)
      << "; see its SOURCES.md). *chordal cost* is sum kappa_ij ||R_j - R_i R_ij||_F^2 with SE-Sync's "
         "kappa_ij = 3 / (2 tr(Omega_rr^-1)) whatever the method minimized; *rel. to SE-Sync* is "
         "(cost - SE-Sync's optimal cost) / SE-Sync's, \"match\" within 1e-8. Residuals are |log(R_ij^T R_i^T R_j)| "
         "of every edge.\n";
    for (const DatasetResult& d : results.datasets) {
      if (!d.skipped.empty()) {
        o << "\n### " << d.name << "\n\nskipped: " << cell_text(d.skipped) << "\n";
        continue;
      }
      o << dataset_table(d);
    }
    o << "\n## Speed per dataset\n\nSeconds per solve, and the ratio to the Ceres peer in the same run. SE-Sync's "
         "rotation-only solver on this machine (issue 10; not run here) for context; the targets are half of it.\n"
      << speed_table(results);
    plot("graph_speed.png", "time per dataset, every method beside the Ceres peer and SE-Sync");
  }
  return o.str();
}

std::string graph_summary(const GraphBenchResults& results) {
  std::ostringstream o;
  std::map<std::string, int> failures;
  std::map<std::string, std::string> why;
  auto count = [&](const std::string& m, bool ok, const std::string& failure) {
    if (ok) return;
    ++failures[m];
    if (!why.count(m)) why[m] = failure;
  };
  for (const SyntheticRecord& r : results.synthetic) {
    if (r.failures > 0) count(r.method, false, r.failure);
  }
  // (counted per synthetic cell and per dataset)
  for (const DatasetResult& d : results.datasets) {
    for (const MethodRun& r : d.runs) count(r.method, r.ok, r.failure);
    if (d.peer) count(d.peer->method, d.peer->ok, d.peer->failure);
  }
  o << "graph bench (" << (results.quick ? "quick" : "full") << ", " << fixed(results.seconds, 1) << " s): "
    << results.methods.size() << " methods, " << results.synthetic.size() << " synthetic records, "
    << results.datasets.size() << " datasets\n";
  for (const DatasetResult& d : results.datasets) {
    if (!d.skipped.empty()) {
      o << "  " << d.name << ": skipped (" << d.skipped << ")\n";
      continue;
    }
    o << "  " << d.name << " (" << d.views << " views, " << d.edges << " edges):";
    for (const MethodRun& r : d.runs) {
      if (!r.ok) continue;
      o << " " << r.method << " " << seconds_text(r.seconds);
      if (r.certificate_computed) o << (r.certified ? " certified" : " not certified");
      if (d.sesync && r.certificate_computed) {
        o << ", cost " << general(r.chordal_cost, 12) << " vs SE-Sync's " << general(d.sesync->optimal_cost, 12)
          << (matches_sesync_cost(r.chordal_cost, d.sesync->optimal_cost) ? " (matches to 1e-8)"
                                                                          : " (does NOT match to 1e-8)");
      }
      o << ";";
    }
    if (d.peer && d.peer->ok) o << " ceres-peer " << seconds_text(d.peer->seconds);
    o << "\n";
  }
  for (const auto& [m, n] : failures) o << "  " << m << ": failed in " << n << " cells/datasets (" << why[m] << ")\n";
  return o.str();
}

std::set<std::string> render_graph_plots(const std::string& python, const std::string& scripts_dir,
                                         const std::string& results_json, const std::string& out_dir,
                                         const std::string& log_file, const std::atomic<bool>* stop,
                                         const std::function<void(const std::string&)>& message) {
  if (scripts_dir.empty()) {
    if (message) message("plots skipped: no rotkit checkout found (set ROTKIT_SOURCE_DIR or --scripts-dir)");
    return {};
  }
  return run_plot_script(python, scripts_dir + "/bench_graph_plots.py", results_json, out_dir, log_file, stop, message);
}

}  // namespace bench
}  // namespace rotkit
