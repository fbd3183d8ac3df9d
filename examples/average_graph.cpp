// Averaging over a graph: a ring of 12 cameras (a rig or a turntable
// sequence) with chords, relative rotations measured with 1 degree of noise
// and 4 gross outliers. The certified chordal solve reports its certificate
// of global optimality; the robust L1-IRLS solve flags the outliers. Errors
// are taken against the truth after aligning the gauge. Exits non-zero if a
// check fails.
#include <cstdio>
#include <random>

#include "rotkit/core/random.h"
#include "rotkit/graph/evaluate.h"
#include "rotkit/graph/methods.h"

int main() {
  using namespace rotkit;
  const double deg = 180.0 / 3.14159265358979323846;
  std::mt19937_64 rng(12);
  const int n = 12;
  std::vector<ViewRotation> truth;
  for (int i = 0; i < n; ++i) truth.push_back({100 + 10 * i, uniform_rotation<double>(rng)});  // ids need not be 0..n-1

  ViewGraph graph;
  graph.source = "ring of 12 cameras";
  auto add_edge = [&](int i, int j, bool outlier) {
    RelativeRotation e;
    e.from = truth[i].id;
    e.to = truth[j].id;
    const Eigen::Quaterniond exact = truth[i].rotation.conjugate() * truth[j].rotation;  // R_ij = R_i^T R_j
    e.rotation = outlier ? uniform_rotation<double>(rng) : perturb_gaussian(exact, 1.0 / deg, rng);
    e.information = Eigen::Matrix3d::Identity() * (deg * deg);  // sigma = 1 degree per axis
    graph.edges.push_back(e);
  };
  for (int i = 0; i < n; ++i) add_edge(i, (i + 1) % n, false);       // the ring
  for (int i = 0; i < n; ++i) add_edge(i, (i + 3) % n, i % 3 == 0);  // chords, 4 of them wrong
  for (int i = 0; i < n; i += 2) add_edge(i, (i + 5) % n, false);

  const graph::GraphResult l2 = graph::average_graph(graph, "certified");
  const graph::GraphResult robust = graph::average_graph(graph, "l1-irls");
  const graph::GraphErrors l2_errors = graph::compare_to_truth(l2, truth);
  const graph::GraphErrors robust_errors = graph::compare_to_truth(robust, truth);

  std::printf("%-10s %12s %12s %10s %9s\n", "method", "median deg", "max deg", "outliers", "certified");
  std::printf("%-10s %12.3f %12.3f %10zu %9s\n", "certified", l2_errors.median_rad * deg, l2_errors.max_rad * deg,
              l2.outlier_edges, l2.certified ? "yes" : "no");
  std::printf("%-10s %12.3f %12.3f %10zu %9s\n", "l1-irls", robust_errors.median_rad * deg,
              robust_errors.max_rad * deg, robust.outlier_edges, "-");
  std::printf("certificate: lambda_min %.3g, suboptimality bound %.3g\n", l2.lambda_min, l2.suboptimality_bound);
  // The L2 answer is optimal for its cost but dragged by the outliers; the
  // robust one is within a few noise levels of the truth and finds the 4 outliers.
  const bool ok = l2.certified && robust_errors.max_rad * deg < 3.0 && robust.outlier_edges == 4;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
