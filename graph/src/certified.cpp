// STUB (to be replaced by its owner): certified.
#include "problem.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace graph {
namespace detail {

ComponentSolution solve_certified(const ComponentProblem&, const GraphOptions&) { throw Error("certified: not implemented yet"); }

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
