#include <gtest/gtest.h>
#include <chrono>
#include "graph_test_util.h"
#include "rotkit/graph/methods.h"
#include "rotkit/graph/cramer_rao.h"
using namespace rotkit_test;
using namespace rotkit::graph;
TEST(TmpPerf, Crb) {
  std::mt19937_64 rng(1);
  for (int which = 0; which < 5; ++which) {
    int n = which == 4 ? 3000 : 10000;
    Pairs p = which == 0 ? erdos_renyi_pairs(n, 0.005, rng) : which == 1 ? cycle_with_chords_pairs(n, 1000, rng) : which == 2 ? cycle_with_chords_pairs(n, 5000, rng): which==3? cycle_pairs(n) : erdos_renyi_pairs(n, 0.01, rng);
    PlantedGraph g = planted_graph(p, contiguous_ids(n), 0.0, rng);
    for (int aniso = 0; aniso < 2; ++aniso) {
      if (aniso) for (auto& e : g.graph.edges) { e.information = Eigen::Matrix3d::Identity(); e.information(0,1)=e.information(1,0)=0.3; }
      auto t0 = std::chrono::steady_clock::now();
      CramerRaoBound b = cramer_rao_bound(g.graph, aniso ? 0.0 : 0.01, aniso ? g.truth : std::vector<rotkit::ViewRotation>{});
      double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      printf("%d n=%d edges=%zu aniso=%d %.3fs exact=%d se=%g computed=%d mse=%g intr=%g %s\n", which, n, g.graph.edges.size(), aniso, s, b.exact, b.mean_standard_error_rad2, b.computed, b.mean_squared_error_rad2, b.intrinsic_mean_squared_error_rad2, b.reason.c_str());
    }
  }
}
