// Accuracy of a multiple-rotation-averaging answer against ground truth.
// The answer's gauge is arbitrary (one global rotation G per component:
// R_i_true ~ G R_i), so the errors are taken after aligning the gauge:
// G minimizes the summed geodesic error sum_i d(R_i_true, G R_i), found as the
// chordal mean of R_i_true R_i^T refined by the geodesic L1 median (as
// Chatterjee and Govindu 2018 and the 1DSfM evaluations report it). One G for
// the whole graph when it is connected; one per component otherwise.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/graph/graph.h"

namespace rotkit {
namespace graph {

struct GraphErrors {
  /// Views both solved and in the truth (the errors are over these).
  std::size_t views = 0;
  /// Solved views missing from the truth, and truth views not solved.
  std::size_t missing_in_truth = 0;
  std::size_t unsolved = 0;
  /// Angular errors d(R_i_true, G R_i) in radians.
  double mean_rad = 0, median_rad = 0, rms_rad = 0, max_rad = 0;
  /// Per matched view, in the order of result.rotations (NaN where unmatched).
  std::vector<double> error_rad;
};

/// Throws InvalidInput when no solved view is in the truth.
GraphErrors compare_to_truth(const GraphResult& result, const std::vector<ViewRotation>& truth);

}  // namespace graph
}  // namespace rotkit
