// `rotkit bench graph`: benchmarks of multiple rotation averaging (issue 10,
// deliverable 6). Every method of graph::graph_methods() -- the registry,
// never a hand-written list -- is run on
//   - synthetic graphs with ground truth (Erdos-Renyi graphs and cycles with
//     chords; noise, outlier fraction and kind, size swept), beside the
//     Cramer-Rao bound for synchronization of rotations of the same graph
//     (Boumal, Singer, Absil, Blondel 2014; graph::cramer_rao_bound) and the
//     errors after gauge alignment (graph::compare_to_truth);
//   - the real graphs of the shared data folder (pose-graphs/,
//     rotation-graphs/), with the cost, the certificate and the time, and
//     SE-Sync's published optimal costs and times on this machine;
// and, in the same run, beside the peer: a plain Ceres solve of the same
// problem as a user would write it (graph_ceres_peer.cpp).
//
// A method that throws is reported as "failed: <what()>" in its row; the run
// goes on. The bench holds no domain logic: the graphs come from the data
// module's generator where it has the case (graph_synthetic.cpp), the
// solvers, the alignment and the bound from rotkit::graph.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "rotkit/core/view_graph.h"
#include "rotkit/graph/graph.h"

namespace rotkit {
namespace bench {

using graph::GraphComponent;
using graph::GraphResult;

// ---- synthetic graphs ---------------------------------------------------------

enum class GraphTopology {
  /// Erdos-Renyi G(n, p): every pair of views an edge with probability p
  /// (not forced connected; p is chosen so that it is with high probability).
  erdos_renyi,
  /// A cycle 0-1-...-(n-1)-0 plus random chords (the Shonan paper's set-up).
  cycle_chords,
};
enum class OutlierKind {
  /// An outlier edge measures a uniform (Haar) random rotation.
  uniform,
  /// The outlier edges all agree with one wrong set of absolute rotations
  /// (W_i Haar random: an outlier edge measures W_i^T W_j with the inliers'
  /// noise), so that they support a consistent competing answer instead of
  /// cancelling out.
  adversarial,
};
const char* to_string(GraphTopology topology);
const char* to_string(OutlierKind kind);

struct SyntheticGraphSpec {
  GraphTopology topology = GraphTopology::erdos_renyi;
  std::size_t views = 100;
  /// Erdos-Renyi: the edge probability (0: default_edge_probability).
  double edge_probability = 0;
  /// Cycles: the number of chords (0: default_chord_count).
  std::size_t chords = 0;
  /// Per-axis standard deviation of the Gaussian tangent noise of each
  /// edge, R_ij exp(e), e ~ N(0, sigma^2 I) (degrees).
  double noise_deg = 1;
  double outlier_fraction = 0;
  OutlierKind outliers = OutlierKind::uniform;
  std::uint64_t seed = 1;
};

/// The edge probability of the Erdos-Renyi graphs: p = 0.05 up to 1000 views
/// (the n = 1000, p = 0.05 case), then mean degree 20 (p = 0.05 at
/// n = 10,000 would be 2.5 million edges); at least 2 ln(n) / n, above the
/// connectivity threshold ln(n) / n, so that the graph is connected with
/// high probability.
double default_edge_probability(std::size_t views);

/// The chords of a cycle of `views` views: views / 4 (mean degree 2.5), at
/// least 1. Random graphs have no small separators, so sparse Cholesky fills
/// in almost densely on them; a sparse chord set keeps the 10,000-view cycle
/// within memory for the Cholesky-based methods and the peer.
std::size_t default_chord_count(std::size_t views);

struct SyntheticGraph {
  /// Edges with information I / sigma^2 (rad^-2), views 0..n-1.
  ViewGraph graph;
  /// The true rotations, view 0 the identity.
  std::vector<ViewRotation> truth;
  /// Per edge of graph.edges.
  std::vector<bool> outlier;
  /// Where the graph came from.
  std::string generator;
};

/// Seeded and reproducible. Throws InvalidInput for fewer than 3 views, a
/// fraction outside [0, 1) or a negative or non-finite noise.
SyntheticGraph make_synthetic_graph(const SyntheticGraphSpec& spec);

/// The graph without its outlier edges (the graph whose Cramer-Rao bound is
/// the limit: an oracle that knew the outliers could do no better).
ViewGraph inlier_subgraph(const SyntheticGraph& graph);

// ---- one solve ----------------------------------------------------------------

/// What one method (or the peer) gave on one graph.
struct MethodRun {
  std::string method;
  bool ok = false;
  /// what() of the exception when !ok.
  std::string failure;
  /// Wall-clock seconds of the call (the fastest of the repeats).
  double seconds = 0;
  std::size_t views = 0;
  double cost = 0, chordal_cost = 0;
  int iterations = 0;
  bool converged = false;
  bool certificate_computed = false, certified = false;
  double lambda_min = 0, suboptimality_bound = 0;
  std::size_t outlier_edges = 0;
  std::size_t components = 0;
  /// Against the truth after gauge alignment (graph::compare_to_truth), in
  /// degrees; absent without truth or when the alignment failed
  /// (truth_failure says why).
  std::optional<double> rms_error_deg, median_error_deg, mean_error_deg, max_error_deg;
  std::string truth_failure;
  /// Edge residual angles |log(R_ij^T R_i^T R_j)|: median (deg), share of
  /// edges under 5 deg.
  double median_residual_deg = 0;
  double share_residual_under_5deg = 0;
};

/// Runs registry method `method` on `graph` `repeats` times (the time is the
/// fastest), catching any exception into MethodRun::failure. `truth` may be null.
/// The result of the last repeat is returned through `result` when given.
MethodRun run_graph_method(const char* method, const ViewGraph& graph, const std::vector<ViewRotation>* truth,
                           int repeats, GraphResult* result = nullptr);

/// The peer: a plain Ceres problem as a user would write it -- one
/// Eigen-quaternion parameter block per view (ceres::EigenQuaternionManifold),
/// an autodiff residual sqrt(information) * log(R_ij^T R_i^T R_j) per edge,
/// SPARSE_NORMAL_CHOLESKY, one thread, the anchor of each component held
/// constant, Ceres' default tolerances -- started from `initial` (a
/// GraphResult with a rotation for every view in an edge and its components,
/// e.g. the spanning tree's). Its time includes building the problem, not
/// `initial`. Failures are caught as in run_graph_method.
MethodRun run_ceres_peer(const ViewGraph& graph, const GraphResult& initial, const std::vector<ViewRotation>* truth,
                         int repeats);

/// The name of the peer in tables and JSON.
constexpr const char* kCeresPeerName = "ceres-peer";

// ---- the suite ----------------------------------------------------------------

struct GraphBenchOptions {
  /// A small grid (n = 100, one trial, the small real graphs): seconds.
  bool quick = false;
  bool synthetic = true;
  bool real_data = true;
  bool peer = true;
  /// The shared data folder (pose-graphs/, rotation-graphs/); absent files
  /// are skipped with a message.
  std::string shared_data;
  /// Run only these registry methods (empty: all of graph_methods()); names
  /// are checked against the registry.
  std::vector<std::string> methods;
  /// The real graphs to run, by DatasetSpec::name (empty: all, or quick
  /// mode's subset); names are checked against graph_datasets().
  std::vector<std::string> datasets;
  /// The synthetic sweeps to run, of graph_sweeps() (empty: all).
  std::vector<std::string> sweeps;
  /// Leave out synthetic cells with more views than this (0: none).
  std::size_t max_views = 0;
  /// Override the number of trials per synthetic cell (0: the mode's).
  int trials = 0;
  const std::atomic<bool>* stop = nullptr;
  std::function<void(std::size_t done, std::size_t total, const std::string& what)> progress;
  std::function<void(const std::string&)> message;
};

/// The synthetic sweeps: noise (1..20 deg), outliers (0..60%, uniform and
/// adversarial), noise-free (recovery), size (100..10,000 views).
const std::vector<std::string>& graph_sweeps();

/// One method in one synthetic cell, over the cell's trials.
struct SyntheticRecord {
  /// One of graph_sweeps(): the swept parameter.
  std::string sweep;
  SyntheticGraphSpec spec;  ///< the first trial's (seed)
  std::size_t edges = 0;    ///< of the first trial
  std::string method;
  bool peer = false;
  int trials = 0;
  int failures = 0;
  std::string failure;  ///< the first failure's message
  /// Why the errors are missing although the method ran (the alignment failed).
  std::string truth_failure;
  /// sqrt(mean over trials of RMS^2), mean of the medians, mean of the max
  /// (degrees); absent when every trial failed.
  std::optional<double> rms_error_deg, median_error_deg, max_error_deg;
  /// Robust methods on graphs with outliers: the mean median error of the same
  /// method on the same graphs with the outlier edges removed
  /// (inlier_subgraph): the outlier-free reference of the robustness target.
  /// (A graph of as many edges all inliers is not the reference: it has more
  /// information, and even an oracle that dropped the outliers would be
  /// sqrt(1 / (1 - fraction)) worse than on it, 1.29 at 40%.)
  std::optional<double> inlier_only_median_error_deg;
  /// The Cramer-Rao bound on the RMS error over views after the global
  /// alignment (the intrinsic form of graph::cramer_rao_bound) for the same
  /// graphs' inlier edges, sqrt(mean over trials of the bound^2), degrees;
  /// absent when it could not be computed (crb_failure).
  std::optional<double> crb_rms_deg;
  std::string crb_failure;
  std::optional<double> ratio_to_crb;
  double seconds = 0;  ///< mean per solve
  bool certified_all = false;
};

/// SE-Sync's rotation-only solver on this machine (single thread,
/// quaternions renormalised, tight tolerances; issue 10): time to the
/// certified optimum and the optimal cost.
struct SeSyncReference {
  double seconds = 0;
  double optimal_cost = 0;
};

struct DatasetResult {
  std::string name;
  std::string path;    ///< relative to the shared data folder
  std::string format;  ///< data::read_view_graph's format name
  bool present = false;
  std::string skipped;  ///< why it was not run (absent, unreadable)
  std::size_t views = 0, edges = 0;
  bool has_truth = false;
  std::string truth_note;  ///< where the truth comes from / why it is not used
  std::vector<MethodRun> runs;  ///< registry order
  std::optional<MethodRun> peer;
  std::optional<SeSyncReference> sesync;
};

struct GraphBenchResults {
  bool quick = false;
  std::vector<std::string> methods;  ///< registry order, as run
  std::vector<SyntheticRecord> synthetic;
  std::vector<DatasetResult> datasets;
  std::string shared_data;
  std::vector<std::string> messages;
  double seconds = 0;
};

/// Runs the suite. Throws Interrupted when `stop` is set.
GraphBenchResults measure_graph_bench(const GraphBenchOptions& options);

/// The real graphs the suite reads (name, path under the shared folder,
/// format, truth, SE-Sync's figures), quick mode's subset when `quick`.
struct DatasetSpec {
  std::string name, path, format;
  /// A TORO graph with noise-free edges whose spanning tree gives the true
  /// rotations ("" when none).
  std::string truth_path, truth_format;
  std::optional<SeSyncReference> sesync;
  bool in_quick = false;
};
const std::vector<DatasetSpec>& graph_datasets();

// ---- reports ------------------------------------------------------------------

std::string graph_results_json(const GraphBenchResults& results);
/// docs/benchmarks/graph.md: `command` is the command line that made it;
/// `plots` the PNG files present beside it.
std::string graph_markdown(const GraphBenchResults& results, const std::set<std::string>& plots,
                           const std::string& command);
/// A few lines for stdout: per dataset the fastest method, the certified
/// cost against SE-Sync's, the failures.
std::string graph_summary(const GraphBenchResults& results);
/// Runs scripts/bench_graph_plots.py RESULTS_JSON OUT_DIR; returns the PNG
/// files it wrote ({} with a message when Python or matplotlib is missing).
std::set<std::string> render_graph_plots(const std::string& python, const std::string& scripts_dir,
                                         const std::string& results_json, const std::string& out_dir,
                                         const std::string& log_file, const std::atomic<bool>* stop,
                                         const std::function<void(const std::string&)>& message);

/// Whether `cost` equals SE-Sync's optimal cost to 1e-8 relative.
bool matches_sesync_cost(double cost, double optimal_cost);

}  // namespace bench
}  // namespace rotkit
