// The driver's ComponentProblem for a graph on views 0..n-1 (anchor 0), for
// the tests that call a solver directly (chordal, certified).
#pragma once

#include <vector>

#include "../../graph/src/problem.h"

namespace rotkit {
namespace graph {
namespace testing_util {

inline detail::ComponentProblem problem_of(const ViewGraph& g, int n) {
  detail::ComponentProblem p;
  for (int i = 0; i < n; ++i) p.ids.push_back(i);
  for (std::size_t k = 0; k < g.edges.size(); ++k) {
    detail::ComponentEdge e;
    e.i = static_cast<int>(g.edges[k].from);
    e.j = static_cast<int>(g.edges[k].to);
    e.R_ij = g.edges[k].rotation.toRotationMatrix();
    e.information = g.edges[k].information;
    e.kappa = chordal_weight(g.edges[k]);
    e.input = k;
    p.edges.push_back(e);
  }
  return p;
}

}  // namespace testing_util
}  // namespace graph
}  // namespace rotkit
