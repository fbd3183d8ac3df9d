#include <gtest/gtest.h>
#include <chrono>
#include "graph_test_util.h"
#include "rotkit/graph/methods.h"
using namespace rotkit_test;
using namespace rotkit::graph;
TEST(TmpPerf, Big) {
  std::mt19937_64 rng(1);
  for (int which = 0; which < 3; ++which) {
    int n = 10000;
    Pairs p = which == 0 ? erdos_renyi_pairs(n, 0.005, rng) : which == 1 ? cycle_with_chords_pairs(n, 1000, rng) : cycle_pairs(n);
    PlantedGraph g = planted_graph(p, contiguous_ids(n), 0.05, rng);
    for (const char* m : {"spanning-tree", "spectral"}) {
      auto t0 = std::chrono::steady_clock::now();
      GraphResult r = average_graph(g.graph, m);
      double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      printf("%d edges=%zu %s %.3fs it=%d conv=%d maxerr=%g\n", which, g.graph.edges.size(), m, s, r.iterations, r.converged, max_error_in_anchor_gauge(r, g.truth));
    }
  }
}
