// STUB (to be replaced by its owner): spectral.
#include "problem.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace graph {
namespace detail {

ComponentSolution solve_spectral(const ComponentProblem&, const GraphOptions&) { throw Error("spectral: not implemented yet"); }

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
