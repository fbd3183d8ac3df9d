// STUB (to be replaced by its owner): chordal.
#include "problem.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace graph {
namespace detail {

std::vector<Eigen::Matrix3d> chordal_rotations(const ComponentProblem&, const std::vector<double>&) { throw Error("chordal: not implemented yet"); }
ComponentSolution solve_chordal(const ComponentProblem&, const GraphOptions&) { throw Error("chordal: not implemented yet"); }

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
