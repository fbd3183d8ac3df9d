// The runs of `rotkit bench graph`: every registry method (and the Ceres
// peer) on the synthetic sweeps and the real graphs. See graph_bench.h.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "graph_internal.h"
#include "rotkit/bench/graph_bench.h"
#include "rotkit/bench/report.h"
#include "rotkit/bench/sweep.h"
#include "rotkit/core/error.h"
#include "rotkit/core/types.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/graph/cramer_rao.h"
#include "rotkit/graph/evaluate.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace bench {

namespace {

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median_of(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
  return m;
}

void check_stop(const std::atomic<bool>* stop) {
  if (stop && stop->load()) throw Interrupted{};
}

}  // namespace

void detail_fill_residual_statistics(const std::vector<double>& residual_rad, MethodRun* run) {
  std::size_t under = 0;
  for (double r : residual_rad) under += r < 5 * kRadiansPerDegree ? 1 : 0;
  run->median_residual_deg = median_of(residual_rad) * kDegreesPerRadian;
  run->share_residual_under_5deg =
      residual_rad.empty() ? 0 : static_cast<double>(under) / static_cast<double>(residual_rad.size());
}

void detail_fill_truth_errors(const GraphResult& result, const std::vector<ViewRotation>& truth, MethodRun* run) {
  try {
    const graph::GraphErrors errors = graph::compare_to_truth(result, truth);
    run->rms_error_deg = errors.rms_rad * kDegreesPerRadian;
    run->median_error_deg = errors.median_rad * kDegreesPerRadian;
    run->mean_error_deg = errors.mean_rad * kDegreesPerRadian;
    run->max_error_deg = errors.max_rad * kDegreesPerRadian;
  } catch (const std::exception& e) {
    run->truth_failure = e.what();
  }
}

MethodRun run_graph_method(const char* method, const ViewGraph& graph, const std::vector<ViewRotation>* truth,
                           int repeats, GraphResult* result_out) {
  MethodRun run;
  run.method = method;
  try {
    GraphResult result;
    run.seconds = std::numeric_limits<double>::infinity();
    for (int r = 0; r < std::max(1, repeats); ++r) {
      const double start = now_seconds();
      result = graph::average_graph(graph, method);
      run.seconds = std::min(run.seconds, now_seconds() - start);
    }
    run.ok = true;
    run.views = result.rotations.size();
    run.components = result.components.size();
    run.cost = result.cost;
    run.chordal_cost = result.chordal_cost;
    run.iterations = result.iterations;
    run.converged = result.converged;
    run.certificate_computed = result.certificate_computed;
    run.certified = result.certified;
    run.lambda_min = result.lambda_min;
    run.suboptimality_bound = result.suboptimality_bound;
    run.outlier_edges = result.outlier_edges;
    detail_fill_residual_statistics(result.edge_residual_rad, &run);
    if (truth) detail_fill_truth_errors(result, *truth, &run);
    if (result_out) *result_out = std::move(result);
  } catch (const std::exception& e) {
    run.ok = false;
    run.failure = e.what();
  }
  return run;
}

const std::vector<std::string>& graph_sweeps() {
  static const std::vector<std::string> sweeps = {"noise", "outliers", "noise-free", "size"};
  return sweeps;
}

const char* to_string(GraphTopology topology) {
  return topology == GraphTopology::erdos_renyi ? "erdos-renyi" : "cycle-chords";
}
const char* to_string(OutlierKind kind) { return kind == OutlierKind::uniform ? "uniform" : "adversarial"; }

double default_edge_probability(std::size_t views) {
  const double n = static_cast<double>(views);
  const double wanted = views <= 1000 ? 0.05 : 20.0 / (n - 1);
  return std::min(1.0, std::max(wanted, 2.0 * std::log(n) / n));
}

std::size_t default_chord_count(std::size_t views) { return std::max<std::size_t>(1, views / 4); }

bool matches_sesync_cost(double cost, double optimal_cost) {
  return std::isfinite(cost) && std::abs(cost - optimal_cost) <= 1e-8 * std::abs(optimal_cost);
}

const std::vector<DatasetSpec>& graph_datasets() {
  // SE-Sync's figures: issue 10 (its rotation-only solver on this machine,
  // single thread, quaternions renormalised, tight tolerances).
  static const std::vector<DatasetSpec> datasets = {
      {"smallGrid3D", "pose-graphs/smallGrid3D.g2o", "g2o", "", "", SeSyncReference{0.057, 484.97607268}, true},
      {"sphere2500", "pose-graphs/sphere2500.g2o", "g2o", "pose-graphs/sphere2500_toro_groundtruth.txt", "toro",
       SeSyncReference{0.90, 885.36270059}, false},
      {"parking-garage", "pose-graphs/parking-garage.g2o", "g2o", "", "", SeSyncReference{0.53, 0.0017325779699},
       false},
      {"torus3D", "pose-graphs/torus3D.g2o", "g2o", "", "", SeSyncReference{2.51, 12188.386283}, false},
      {"smallGrid3D_SO3", "rotation-graphs/smallGrid3D_SO3.g2o", "g2o", "", "", std::nullopt, true},
      {"parking-garage_SO3", "rotation-graphs/parking-garage_SO3.g2o", "g2o", "", "", std::nullopt, false},
      {"inputGrid3D-noOutliers", "rotation-graphs/inputGrid3D-noOutliers.g2o", "g2o", "", "", std::nullopt, true},
      {"inputGrid3D-withOutliers", "rotation-graphs/inputGrid3D-withOutliers.g2o", "g2o", "", "", std::nullopt,
       true},
      {"cycle20", "rotation-graphs/cycle20_0.5_SO3.g2o", "g2o", "", "", std::nullopt, true},
      {"cycle50", "rotation-graphs/cycle50_0.5_SO3.g2o", "g2o", "", "", std::nullopt, true},
      {"cycle100", "rotation-graphs/cycle100_0.5_SO3.g2o", "g2o", "", "", std::nullopt, true},
      {"cycle200", "rotation-graphs/cycle200_0.5_SO3.g2o", "g2o", "", "", std::nullopt, true},
      {"madrid-metropolis", "rotation-graphs/1dsfm-madrid-metropolis/EGs.txt", "egs", "", "", std::nullopt, false},
  };
  return datasets;
}

namespace {

// ---- the synthetic sweeps -----------------------------------------------------

struct SweepCell {
  std::string sweep;
  SyntheticGraphSpec spec;
  int trials = 1;
};

std::vector<SweepCell> synthetic_cells(const GraphBenchOptions& o) {
  std::vector<SweepCell> cells;
  const std::vector<GraphTopology> topologies = {GraphTopology::erdos_renyi, GraphTopology::cycle_chords};
  // Full mode: n = 1000 for the noise and outlier sweeps, one trial per cell
  // at n >= 1000 (each trial's errors are over 1000 views already), three
  // below. Sizes: Erdos-Renyi up to 1000 views (beyond, the sparse Cholesky
  // of a random graph fills in densely: 30,000^2 doubles at 10,000 views),
  // cycles with chords up to 10,000.
  const std::size_t n = o.quick ? 100 : 1000;
  auto trials_for = [&](std::size_t views) { return o.trials > 0 ? o.trials : (o.quick || views >= 1000 ? 1 : 3); };
  const int trials = trials_for(n);
  const std::vector<double> noises = o.quick ? std::vector<double>{1, 5, 20} : std::vector<double>{1, 2, 5, 10, 20};
  const std::vector<double> fractions =
      o.quick ? std::vector<double>{0, 0.2, 0.4} : std::vector<double>{0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  auto sizes = [&](GraphTopology t) {
    if (o.quick) return std::vector<std::size_t>{100, 200};
    return t == GraphTopology::erdos_renyi ? std::vector<std::size_t>{100, 300, 1000}
                                           : std::vector<std::size_t>{100, 1000, 10000};
  };
  std::uint64_t seed = 1;
  for (GraphTopology t : topologies) {
    for (double noise : noises) {
      SyntheticGraphSpec s;
      s.topology = t;
      s.views = n;
      s.noise_deg = noise;
      s.seed = seed;
      seed += 1000;
      cells.push_back({"noise", s, trials});
    }
  }
  for (GraphTopology t : topologies) {
    for (OutlierKind kind : {OutlierKind::uniform, OutlierKind::adversarial}) {
      if (o.quick && t == GraphTopology::cycle_chords) continue;
      for (double f : fractions) {
        SyntheticGraphSpec s;
        s.topology = t;
        s.views = n;
        s.noise_deg = 2;
        s.outlier_fraction = f;
        s.outliers = kind;
        s.seed = seed;
        seed += 1000;
        cells.push_back({"outliers", s, trials});
      }
    }
  }
  // Noise-free graphs: every method that averages must recover the truth
  // (to 1e-9 rad, issue 10's target); no bound (it is 0).
  for (GraphTopology t : topologies) {
    SyntheticGraphSpec s;
    s.topology = t;
    s.views = n;
    s.noise_deg = 0;
    s.seed = seed;
    seed += 1000;
    cells.push_back({"noise-free", s, 1});
  }
  for (GraphTopology t : topologies) {
    for (std::size_t views : sizes(t)) {
      SyntheticGraphSpec s;
      s.topology = t;
      s.views = views;
      s.noise_deg = 2;
      s.seed = seed;
      seed += 1000;
      cells.push_back({"size", s, trials_for(views)});
    }
  }
  if (!o.sweeps.empty()) {
    cells.erase(std::remove_if(cells.begin(), cells.end(),
                               [&](const SweepCell& c) {
                                 return std::find(o.sweeps.begin(), o.sweeps.end(), c.sweep) == o.sweeps.end();
                               }),
                cells.end());
  }
  if (o.max_views > 0) {
    cells.erase(std::remove_if(cells.begin(), cells.end(), [&](const SweepCell& c) { return c.spec.views > o.max_views; }),
                cells.end());
  }
  return cells;
}

struct Accumulator {
  int trials = 0, failures = 0, certified = 0;
  std::string failure, truth_failure;
  double sum_rms2 = 0, sum_median = 0, sum_max = 0, sum_seconds = 0;
  int with_errors = 0;
  void add(const MethodRun& run) {
    ++trials;
    if (!run.ok) {
      ++failures;
      if (failure.empty()) failure = run.failure;
      return;
    }
    sum_seconds += run.seconds;
    certified += run.certified ? 1 : 0;
    if (run.rms_error_deg) {
      ++with_errors;
      sum_rms2 += *run.rms_error_deg * *run.rms_error_deg;
      sum_median += *run.median_error_deg;
      sum_max += *run.max_error_deg;
    } else if (truth_failure.empty()) {
      truth_failure = run.truth_failure;
    }
  }
};

void run_synthetic(const GraphBenchOptions& o, const std::vector<std::string>& methods, GraphBenchResults* out,
                   std::size_t* done, std::size_t total) {
  for (const SweepCell& cell : synthetic_cells(o)) {
    std::map<std::string, Accumulator> acc;
    std::map<std::string, Accumulator> inlier_only;  // robust methods on the inlier subgraph
    double sum_crb2 = 0;
    int crb_count = 0;
    std::string crb_failure;
    std::size_t edges = 0;
    for (int trial = 0; trial < cell.trials; ++trial) {
      check_stop(o.stop);
      SyntheticGraphSpec spec = cell.spec;
      spec.seed += static_cast<std::uint64_t>(trial);
      const SyntheticGraph g = make_synthetic_graph(spec);
      if (trial == 0) edges = g.graph.edges.size();
      const std::string what = std::string(to_string(spec.topology)) + " n=" + std::to_string(spec.views) + " " +
                               cell.sweep;
      if (o.progress) o.progress(*done, total, what);
      if (spec.noise_deg == 0) {
        crb_failure = "noise-free: the bound is 0";
      } else {
        try {
          // The intrinsic (gauge-free) form: it bounds the errors after the
          // global alignment, which compare_to_truth reports (cramer_rao.h).
          const graph::CramerRaoBound bound =
              graph::cramer_rao_bound(inlier_subgraph(g), spec.noise_deg * kRadiansPerDegree, g.truth);
          if (!bound.computed) {
            if (crb_failure.empty()) crb_failure = bound.reason;
          } else {
            const double rms_deg = bound.intrinsic_rms_error_rad * kDegreesPerRadian;
            sum_crb2 += rms_deg * rms_deg;
            ++crb_count;
          }
        } catch (const std::exception& e) {
          if (crb_failure.empty()) crb_failure = e.what();
        }
      }
      GraphResult tree;
      bool have_tree = false;
      for (const std::string& m : methods) {
        check_stop(o.stop);
        GraphResult result;
        acc[m].add(run_graph_method(m.c_str(), g.graph, &g.truth, 1, &result));
        // The robustness target's reference (SyntheticRecord): the robust
        // methods again without the outlier edges. Ceres is plain L2 unless
        // given a loss, so it is not among them.
        const graph::GraphMethod* entry = graph::find_graph_method(m);
        if (entry && entry->robust && !entry->uses_ceres && spec.outlier_fraction > 0) {
          inlier_only[m].add(run_graph_method(m.c_str(), inlier_subgraph(g), &g.truth, 1));
        }
        if (m == "spanning-tree" && !result.rotations.empty()) {
          tree = std::move(result);
          have_tree = true;
        }
      }
      if (o.peer) {
        if (!have_tree) run_graph_method("spanning-tree", g.graph, nullptr, 1, &tree);
        acc[kCeresPeerName].add(run_ceres_peer(g.graph, tree, &g.truth, 1));
      }
      ++*done;
    }
    std::vector<std::string> names = methods;
    if (o.peer) names.push_back(kCeresPeerName);
    for (const std::string& m : names) {
      const Accumulator& a = acc[m];
      SyntheticRecord r;
      r.sweep = cell.sweep;
      r.spec = cell.spec;
      r.edges = edges;
      r.method = m;
      r.peer = m == kCeresPeerName;
      r.trials = a.trials;
      r.failures = a.failures;
      r.failure = a.failure;
      r.truth_failure = a.truth_failure;
      if (a.with_errors > 0) {
        r.rms_error_deg = std::sqrt(a.sum_rms2 / a.with_errors);
        r.median_error_deg = a.sum_median / a.with_errors;
        r.max_error_deg = a.sum_max / a.with_errors;
      }
      const auto reference = inlier_only.find(m);
      if (reference != inlier_only.end() && reference->second.with_errors > 0) {
        r.inlier_only_median_error_deg = reference->second.sum_median / reference->second.with_errors;
      }
      if (crb_count > 0) {
        r.crb_rms_deg = std::sqrt(sum_crb2 / crb_count);
      } else {
        r.crb_failure = crb_failure;
      }
      if (r.rms_error_deg && r.crb_rms_deg && *r.crb_rms_deg > 0) r.ratio_to_crb = *r.rms_error_deg / *r.crb_rms_deg;
      const int solved = a.trials - a.failures;
      r.seconds = solved > 0 ? a.sum_seconds / solved : 0;
      r.certified_all = solved > 0 && a.certified == solved;
      out->synthetic.push_back(r);
    }
  }
}

// ---- the real graphs ----------------------------------------------------------

bool dataset_selected(const GraphBenchOptions& o, const DatasetSpec& d) {
  if (!o.datasets.empty()) return std::find(o.datasets.begin(), o.datasets.end(), d.name) != o.datasets.end();
  return !o.quick || d.in_quick;
}

// The true rotations of a graph with noise-free edges: its spanning tree
// chains them. Checked: every edge's residual under 1e-4 rad (0.006 deg;
// TORO files print 6 significant digits of roll, pitch and yaw, so the
// chained truth closes the cycles only to a few 1e-6 rad).
std::vector<ViewRotation> truth_from_noise_free(const ViewGraph& exact, std::string* note) {
  GraphResult tree = graph::average_graph(exact, "spanning-tree");
  double worst = 0;
  for (double r : tree.edge_residual_rad) worst = std::max(worst, r);
  if (worst > 1e-4) {
    *note = "the noise-free graph is not consistent (largest residual " + std::to_string(worst) +
            " rad after chaining its spanning tree): no truth";
    return {};
  }
  char text[96];
  std::snprintf(text, sizeof text, "the spanning tree of its noise-free edges (which then close to %.1e rad)", worst);
  *note = text;
  return tree.rotations;
}

void run_datasets(const GraphBenchOptions& o, const std::vector<std::string>& methods, GraphBenchResults* out,
                  std::size_t* done, std::size_t total) {
  for (const DatasetSpec& d : graph_datasets()) {
    if (!dataset_selected(o, d)) continue;
    check_stop(o.stop);
    if (o.progress) o.progress(*done, total, d.name);
    DatasetResult r;
    r.name = d.name;
    r.path = d.path;
    r.format = d.format;
    r.sesync = d.sesync;
    const std::string path = o.shared_data + "/" + d.path;
    if (!file_exists(path)) {
      r.skipped = path + " is absent";
      if (o.message) o.message("skipped " + d.name + ": " + r.skipped);
      out->datasets.push_back(r);
      ++*done;
      continue;
    }
    r.present = true;
    ViewGraph graph;
    try {
      graph = data::read_view_graph(path, d.format);
    } catch (const std::exception& e) {
      r.skipped = std::string("cannot read: ") + e.what();
      if (o.message) o.message("skipped " + d.name + ": " + r.skipped);
      out->datasets.push_back(r);
      ++*done;
      continue;
    }
    r.edges = graph.edges.size();
    {
      std::vector<ViewId> ids = graph.views;
      for (const RelativeRotation& e : graph.edges) {
        ids.push_back(e.from);
        ids.push_back(e.to);
      }
      std::sort(ids.begin(), ids.end());
      r.views = static_cast<std::size_t>(std::unique(ids.begin(), ids.end()) - ids.begin());
    }
    std::vector<ViewRotation> truth;
    if (!d.truth_path.empty()) {
      const std::string truth_path = o.shared_data + "/" + d.truth_path;
      if (!file_exists(truth_path)) {
        r.truth_note = truth_path + " is absent: no truth";
      } else {
        try {
          truth = truth_from_noise_free(data::read_view_graph(truth_path, d.truth_format), &r.truth_note);
        } catch (const std::exception& e) {
          r.truth_note = std::string("truth unusable: ") + e.what();
        }
      }
      r.truth_note = d.truth_path + ": " + r.truth_note;
    }
    r.has_truth = !truth.empty();
    const std::vector<ViewRotation>* truth_ptr = r.has_truth ? &truth : nullptr;
    // Timing: the fastest of 3 in the full run (1 in quick mode, or when a
    // solve takes over 2 s).
    const int repeats = o.quick ? 1 : 3;
    GraphResult tree;
    for (const std::string& m : methods) {
      check_stop(o.stop);
      if (o.progress) o.progress(*done, total, d.name + " " + m);
      GraphResult result;
      MethodRun run = run_graph_method(m.c_str(), graph, truth_ptr, 1, &result);
      if (run.ok && repeats > 1 && run.seconds < 2) {
        const MethodRun again = run_graph_method(m.c_str(), graph, nullptr, repeats - 1);
        if (again.ok) run.seconds = std::min(run.seconds, again.seconds);
      }
      if (m == "spanning-tree" && run.ok) tree = std::move(result);
      r.runs.push_back(run);
    }
    if (o.peer) {
      check_stop(o.stop);
      if (o.progress) o.progress(*done, total, d.name + " " + kCeresPeerName);
      if (tree.rotations.empty()) run_graph_method("spanning-tree", graph, nullptr, 1, &tree);
      MethodRun peer = run_ceres_peer(graph, tree, truth_ptr, 1);
      if (peer.ok && repeats > 1 && peer.seconds < 2) {
        const MethodRun again = run_ceres_peer(graph, tree, nullptr, repeats - 1);
        if (again.ok) peer.seconds = std::min(peer.seconds, again.seconds);
      }
      r.peer = peer;
    }
    out->datasets.push_back(r);
    ++*done;
  }
}

}  // namespace

GraphBenchResults measure_graph_bench(const GraphBenchOptions& o) {
  const double start = now_seconds();
  GraphBenchResults out;
  out.quick = o.quick;
  out.shared_data = o.shared_data;
  for (const std::string& name : o.methods) graph::lookup_graph_method(name);  // InvalidInput naming the registry
  for (const std::string& name : o.datasets) {
    const auto& all = graph_datasets();
    if (std::none_of(all.begin(), all.end(), [&](const DatasetSpec& d) { return d.name == name; })) {
      std::string names;
      for (const DatasetSpec& d : all) names += (names.empty() ? "" : ", ") + d.name;
      throw InvalidInput("unknown dataset '" + name + "' (expected " + names + ")");
    }
  }
  for (const std::string& sweep : o.sweeps) {
    if (std::find(graph_sweeps().begin(), graph_sweeps().end(), sweep) == graph_sweeps().end()) {
      throw InvalidInput("unknown sweep '" + sweep + "' (expected noise, outliers, noise-free or size)");
    }
  }
  for (const graph::GraphMethod& m : graph::graph_methods()) {
    if (o.methods.empty() || std::find(o.methods.begin(), o.methods.end(), m.name) != o.methods.end()) {
      out.methods.push_back(m.name);
    }
  }
  std::size_t total = 0, done = 0;
  if (o.synthetic) {
    for (const SweepCell& c : synthetic_cells(o)) total += static_cast<std::size_t>(c.trials);
  }
  if (o.real_data) {
    for (const DatasetSpec& d : graph_datasets()) total += dataset_selected(o, d) ? 1 : 0;
  }
  if (o.synthetic) run_synthetic(o, out.methods, &out, &done, total);
  if (o.real_data) run_datasets(o, out.methods, &out, &done, total);
  if (o.progress) o.progress(total, total, "done");
  out.seconds = now_seconds() - start;
  return out;
}

}  // namespace bench
}  // namespace rotkit
