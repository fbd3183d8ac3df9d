// STUB (to be replaced by its owner): robust.
#include "problem.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace graph {
namespace detail {

ComponentSolution solve_l1_irls(const ComponentProblem&, const GraphOptions&) { throw Error("l1-irls: not implemented yet"); }
ComponentSolution solve_gnc_tls(const ComponentProblem&, const GraphOptions&) { throw Error("gnc-tls: not implemented yet"); }

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
