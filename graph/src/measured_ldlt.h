// Internal to rotkit::graph: Eigen's SimplicialLDLT (AMD ordering) with the
// size and cost of its factor known after the symbolic analysis, so that a
// caller can refuse a factorization that would fill in (dense random graphs)
// before paying for it. Eigen 3.4 keeps the column counts of the analysis in
// the protected member m_nonZerosPerCol.
#pragma once

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace rotkit {
namespace graph {
namespace detail {

class MeasuredLDLT
    : public Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> {
 public:
  /// Nonzeros of the factor L below the diagonal (after analyzePattern).
  double factor_nonzeros() const { return m_nonZerosPerCol.template cast<double>().sum(); }
  /// The factorization's flops, sum over columns of count^2 (after analyzePattern).
  double factor_flops() const { return m_nonZerosPerCol.template cast<double>().squaredNorm(); }
};

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
