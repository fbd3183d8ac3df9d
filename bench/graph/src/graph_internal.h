// Internal to the graph suite (bench/graph/src): statistics shared by the
// method runner and the Ceres peer.
#pragma once

#include <vector>

#include "rotkit/bench/graph_bench.h"
#include "rotkit/core/view_graph.h"
#include "rotkit/graph/graph.h"

namespace rotkit {
namespace bench {

/// MethodRun's median residual and share of edges under 5 deg.
void detail_fill_residual_statistics(const std::vector<double>& residual_rad, MethodRun* run);
/// MethodRun's errors against the truth (graph::compare_to_truth); a failure
/// of the alignment is kept in truth_failure.
void detail_fill_truth_errors(const GraphResult& result, const std::vector<ViewRotation>& truth, MethodRun* run);

}  // namespace bench
}  // namespace rotkit
