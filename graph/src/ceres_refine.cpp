// STUB (to be replaced by its owner): ceres_refine.
#include "problem.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace graph {
namespace detail {

ComponentSolution solve_ceres(const ComponentProblem&, const GraphOptions&) { throw Error("ceres: not implemented yet"); }
std::vector<Eigen::Matrix3d> per_view_covariance(const ComponentProblem&, const std::vector<Eigen::Matrix3d>&, const std::vector<double>&) { throw Error("covariance: not implemented yet"); }

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
