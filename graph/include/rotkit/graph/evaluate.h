// Accuracy of a multiple-rotation-averaging answer against ground truth.
// The answer's gauge is arbitrary (one global rotation G per component:
// R_i_true ~ G R_i), so the errors are taken after aligning the gauge:
// G minimizes the summed geodesic error sum_i d(R_i_true, G R_i) (the L1
// alignment, robust to a minority of badly wrong views), found as the
// geodesic L1 median (Weiszfeld on SO(3), Hartley, Aftab, Trumpf, CVPR 2011)
// of the samples R_i_true R_i^T started from their chordal mean (as
// Chatterjee and Govindu, TPAMI 2018, and the 1DSfM evaluations report it):
// d(R_i_true, G R_i) = d(R_i_true R_i^T, G), so this is exactly the L1
// median of those samples (rotkit::average::l1_median). One G for the whole
// graph when it is connected; one per component otherwise (each component's
// gauge is its own).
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
  /// Angular errors d(R_i_true, G R_i) in radians over the matched views:
  /// mean, median (the mean of the two middle values for an even count),
  /// root mean square and maximum.
  double mean_rad = 0, median_rad = 0, rms_rad = 0, max_rad = 0;
  /// Per entry of result.rotations, in its order: the error (NaN where the
  /// view is not in the truth).
  std::vector<double> error_rad;
  /// Per entry of result.components: the aligning rotation G (truth ~ G
  /// answer; identity for a component with no view in the truth), canonical.
  std::vector<Eigen::Quaterniond> alignment;
};

/// Throws InvalidInput when no solved view is in the truth, when a truth id
/// appears twice, or when a truth quaternion is not finite or is far from
/// unit norm (more than 1e-6; those within are renormalized).
GraphErrors compare_to_truth(const GraphResult& result, const std::vector<ViewRotation>& truth);

}  // namespace graph
}  // namespace rotkit
