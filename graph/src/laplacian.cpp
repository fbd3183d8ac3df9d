// The connection Laplacian and the fill test (laplacian.h).
#include "laplacian.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/OrderingMethods>
#include <Eigen/SVD>

#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"

namespace rotkit {
namespace graph {
namespace detail {

namespace {

// One end of an edge seen from a view: the other view, the edge, and whether
// the view is the edge's `from` (then Q_{other,view} = -w R_ij; else -w R_ij^T).
struct Incidence {
  int other;
  int edge;
  bool view_is_from;
};

// Incidences of every view, sorted by the other view (counting sort by view,
// then a sort within each view's list): offsets[v] .. offsets[v + 1].
void incidences(const ComponentProblem& problem, std::vector<int>& offsets, std::vector<Incidence>& list) {
  const int n = static_cast<int>(problem.size());
  offsets.assign(n + 1, 0);
  for (const ComponentEdge& e : problem.edges) {
    ++offsets[e.i + 1];
    ++offsets[e.j + 1];
  }
  std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
  list.resize(offsets[n]);
  std::vector<int> next(offsets.begin(), offsets.end() - 1);
  for (std::size_t k = 0; k < problem.edges.size(); ++k) {
    const ComponentEdge& e = problem.edges[k];
    list[next[e.i]++] = Incidence{e.j, static_cast<int>(k), true};
    list[next[e.j]++] = Incidence{e.i, static_cast<int>(k), false};
  }
  for (int v = 0; v < n; ++v) {
    std::sort(list.begin() + offsets[v], list.begin() + offsets[v + 1],
              [](const Incidence& a, const Incidence& b) { return a.other < b.other; });
  }
}

}  // namespace

SparseMatrix connection_laplacian(const ComponentProblem& problem, const std::vector<double>& weights) {
  const int n = static_cast<int>(problem.size());
  auto weight = [&](int k) { return weights.empty() ? problem.edges[k].kappa : weights[k]; };
  std::vector<int> offsets;
  std::vector<Incidence> list;
  incidences(problem, offsets, list);

  // Column block v holds the row blocks of v's distinct neighbours and v
  // itself, ascending; each of its 3 columns has 3 entries per row block.
  std::vector<int> outer(3 * n + 1, 0);
  std::vector<int> blocks_of(n, 1);
  for (int v = 0; v < n; ++v) {
    for (int k = offsets[v]; k < offsets[v + 1]; ++k) {
      if (k == offsets[v] || list[k].other != list[k - 1].other) ++blocks_of[v];
    }
  }
  for (int v = 0; v < n; ++v) {
    for (int a = 0; a < 3; ++a) outer[3 * v + a + 1] = outer[3 * v + a] + 3 * blocks_of[v];
  }
  const int nnz = outer[3 * n];
  SparseMatrix q(3 * n, 3 * n);
  q.resizeNonZeros(nnz);
  std::copy(outer.begin(), outer.end(), q.outerIndexPtr());
  int* inner = q.innerIndexPtr();
  double* values = q.valuePtr();
  std::fill(values, values + nnz, 0.0);
  for (int v = 0; v < n; ++v) {
    // Write the row blocks of column block v in order; `slot` counts blocks.
    int slot = 0;
    bool diagonal_written = false;
    double degree = 0;
    int diagonal_slot = -1;
    auto open_block = [&](int row_view) {
      for (int a = 0; a < 3; ++a) {
        const int base = outer[3 * v + a] + 3 * slot;
        for (int b = 0; b < 3; ++b) inner[base + b] = 3 * row_view + b;
      }
      return slot++;
    };
    int current_other = -1;
    int current_slot = -1;
    for (int k = offsets[v]; k < offsets[v + 1]; ++k) {
      const Incidence& inc = list[k];
      if (!diagonal_written && inc.other > v) {
        diagonal_slot = open_block(v);
        diagonal_written = true;
      }
      if (inc.other != current_other) {
        current_other = inc.other;
        current_slot = open_block(inc.other);
      }
      const ComponentEdge& e = problem.edges[inc.edge];
      const double w = weight(inc.edge);
      degree += w;
      // Block (other, v): -w R_ij if v = j (other = i), -w R_ij^T if v = i.
      for (int a = 0; a < 3; ++a) {
        const int base = outer[3 * v + a] + 3 * current_slot;
        for (int b = 0; b < 3; ++b) values[base + b] -= w * (inc.view_is_from ? e.R_ij(a, b) : e.R_ij(b, a));
      }
    }
    if (!diagonal_written) diagonal_slot = open_block(v);
    for (int a = 0; a < 3; ++a) values[outer[3 * v + a] + 3 * diagonal_slot + a] = degree;
  }
  return q;
}

ViewOrdering view_ordering(const ComponentProblem& problem) {
  const int n = static_cast<int>(problem.size());
  ViewOrdering result;
  std::vector<int> offsets;
  std::vector<Incidence> list;
  incidences(problem, offsets, list);
  // The n x n pattern of the view graph (with its diagonal), AMD-ordered.
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(list.size() + n);
  for (int v = 0; v < n; ++v) {
    entries.emplace_back(v, v, 1.0);
    for (int k = offsets[v]; k < offsets[v + 1]; ++k) entries.emplace_back(list[k].other, v, 1.0);
  }
  SparseMatrix pattern(n, n);
  pattern.setFromTriplets(entries.begin(), entries.end());
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> inverse;  // AMD's: indices()[new] = old
  Eigen::AMDOrdering<int>()(pattern, inverse);
  result.order.assign(inverse.indices().data(), inverse.indices().data() + n);
  const Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> forward = inverse.inverse();
  SparseMatrix ordered(n, n);
  ordered = pattern.twistedBy(forward);
  // Column counts of the Cholesky factor by the elimination tree (row
  // subtrees: L(k, :) is every node reachable from A(0:k-1, k)); the sum of
  // squared counts grows by 2c + 1 with each entry, so the loop stops as soon
  // as the flop budget is exceeded and costs at most that budget.
  // Sparse graphs (mean degree <= 16: meshes, trajectories with loop
  // closures) get a larger budget, 1e10 flops (seconds): conjugate gradients
  // converge slowly on them (condition number ~ diameter^2; on a 250 x 250
  // grid 5000 Jacobi-CG iterations were not enough), so the factor is the
  // only accurate answer. Dense graphs (expanders) are left to CG beyond 4e8.
  const double mean_degree = 2.0 * static_cast<double>(problem.edges.size()) / std::max(n, 1);
  const double flop_budget = mean_degree <= 16 ? 1e10 : 4e8;
  const double budget = flop_budget / 27.0;
  std::vector<int> parent(n, -1), tag(n, -1), count(n, 0);
  double squares = 0;
  result.affordable = true;
  for (int k = 0; k < n && result.affordable; ++k) {
    tag[k] = k;
    for (SparseMatrix::InnerIterator it(ordered, k); it && result.affordable; ++it) {
      for (int i = static_cast<int>(it.index()); i < k && tag[i] != k; i = parent[i]) {
        if (parent[i] == -1) parent[i] = k;
        squares += 2.0 * count[i] + 1.0;
        ++count[i];
        tag[i] = k;
        if (squares > budget) {
          result.affordable = false;
          break;
        }
      }
    }
  }
  return result;
}

std::vector<int> scalar_order(const std::vector<int>& view_order, int skip) {
  std::vector<int> order;
  order.reserve(3 * view_order.size());
  for (int v : view_order) {
    if (v == skip) continue;
    const int base = 3 * (skip >= 0 && v > skip ? v - 1 : v);
    for (int a = 0; a < 3; ++a) order.push_back(base + a);
  }
  return order;
}

void PatternFactor::analyze(const SparseMatrix& a, const std::vector<int>& order) {
  permutation_.resize(static_cast<int>(a.rows()));
  if (order.empty()) {
    permutation_.setIdentity();
  } else {
    for (std::size_t k = 0; k < order.size(); ++k) permutation_.indices()[order[k]] = static_cast<int>(k);
  }
  llt_.analyzePattern(permuted(a));
  ok_ = false;
}

SparseMatrix PatternFactor::permuted(const SparseMatrix& a) const {
  SparseMatrix p(a.rows(), a.cols());
  p = a.selfadjointView<Eigen::Lower>().twistedBy(permutation_);
  return p;
}

bool PatternFactor::factor(const SparseMatrix& a) {
  llt_.factorize(permuted(a));
  ok_ = llt_.info() == Eigen::Success;
  return ok_;
}

Eigen::MatrixXd PatternFactor::solve(const Eigen::MatrixXd& b) const {
  const Eigen::MatrixXd y = llt_.solve(permutation_ * b);
  return permutation_.inverse() * y;
}

Eigen::Matrix3d project_to_rotation(const Eigen::Matrix3d& m) {
  try {
    return closest_rotation(m);
  } catch (const InvalidInput&) {
    if (!m.allFinite() || m.cwiseAbs().maxCoeff() == 0) return Eigen::Matrix3d::Identity();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
    if (r.determinant() < 0) {
      Eigen::Matrix3d u = svd.matrixU();
      u.col(2) = -u.col(2);
      r = u * svd.matrixV().transpose();
    }
    return r;
  }
}

}  // namespace detail
}  // namespace graph
}  // namespace rotkit
