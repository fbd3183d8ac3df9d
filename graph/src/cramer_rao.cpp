// The Cramer-Rao bound for synchronization of rotations (cramer_rao.h):
// the Fisher information F (the information-weighted connection Laplacian),
// the diagonal blocks of the inverse of F without the anchor by a sparse
// LDL^T and Takahashi's selected inversion, and the pseudo-inverse from them.
//
// Pseudo-inverse from the anchored inverse: let G be the inverse of F with
// the anchor's rows and columns removed, padded with zeros back to 3n x 3n.
// G is a generalized inverse of F (F G F = F), and F's null space is spanned
// by the columns of U = (1 kron I3) / sqrt(n) (a global rotation, eps_i = c),
// so F^+ = P G P with P = I - U U^T. Its diagonal blocks:
//   F^+_ii = G_ii - (c_i + c_i^T) / n + S / n^2,
//   c_i = sum_k G_ik (block row i of G (1 kron I3): three solves),
//   S = sum_i c_i.
// Only traces are needed: tr F^+_ii = tr G_ii - 2 tr c_i / n + tr S / n^2.
#include "rotkit/graph/cramer_rao.h"

#include <Eigen/Cholesky>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <unordered_map>

#include "measured_ldlt.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {

namespace {

// Budgets of one component (about 0.3 GB and a few seconds on this shared
// 2-core machine): the sparse factor's nonzeros, the rows of the dense path, the
// flops of either.
constexpr double kMaxFactorNonzeros = 4e7;
constexpr Eigen::Index kMaxDenseRows = 6000;
constexpr double kMaxFlops = 1e10;

// The diagonal of K^-1 and K^-1 * rhs for a symmetric positive definite K.
struct Inverted {
  Eigen::VectorXd diagonal;
  Eigen::MatrixXd solved;
};

// Takahashi, Fagan, Chen (1973); Erisman and Tinney (1975): with
// P K P^T = L D L^T (L unit lower triangular), Z = (P K P^T)^-1 satisfies
// Z = D^-1 L^-1 + (I - L^T) Z, so from the last column back, for i in the
// pattern S_j of column j of L:
//   Z_ij = - sum_{k in S_j} L_kj Z_ik,   Z_jj = 1/D_j - sum_{k in S_j} L_kj Z_kj,
// and every Z_ik needed lies on the (filled, chordal) pattern of L: for k in
// S_j, the pattern of column k holds S_j's rows below k. So for each k in
// S_j one walk down column k of Z (rows of S_j found through a marker array)
// gives both Z_ik L_kj (into row i) and, by symmetry, Z_ik L_ij (into row k):
// about sum_j |S_j|^2 / 2 multiply-adds, no searching.
Eigen::VectorXd selected_inverse_diagonal(const detail::MeasuredLDLT& ldlt) {
  const Eigen::SparseMatrix<double>& L = ldlt.matrixL().nestedExpression();
  const Eigen::VectorXd D = ldlt.vectorD();
  const Eigen::Index m = L.rows();
  const int* outer = L.outerIndexPtr();
  const int* inner = L.innerIndexPtr();
  const double* value = L.valuePtr();
  // The strictly lower part of each column starts at begin[c] (a stored
  // diagonal, if any, is skipped).
  std::vector<int> begin(static_cast<std::size_t>(m));
  for (Eigen::Index c = 0; c < m; ++c) {
    int p = outer[c];
    while (p < outer[c + 1] && inner[p] <= c) ++p;
    begin[static_cast<std::size_t>(c)] = p;
  }
  std::vector<double> z(static_cast<std::size_t>(L.nonZeros()), 0.0);
  Eigen::VectorXd zdiag(m);
  std::vector<int> slot(static_cast<std::size_t>(m), -1);  // row -> position in S_j
  std::vector<double> acc;
  for (Eigen::Index j = m - 1; j >= 0; --j) {
    const int first = begin[static_cast<std::size_t>(j)];
    const int last = outer[j + 1];
    const int size = last - first;
    acc.assign(static_cast<std::size_t>(size), 0.0);
    for (int p = 0; p < size; ++p) slot[static_cast<std::size_t>(inner[first + p])] = p;
    for (int q = 0; q < size; ++q) {
      const int k = inner[first + q];
      const double l_kj = value[first + q];
      acc[static_cast<std::size_t>(q)] += l_kj * zdiag[k];
      for (int r = begin[static_cast<std::size_t>(k)]; r < outer[k + 1]; ++r) {
        const int at = slot[static_cast<std::size_t>(inner[r])];
        if (at < 0) continue;
        const double z_ik = z[static_cast<std::size_t>(r)];
        acc[static_cast<std::size_t>(at)] += l_kj * z_ik;
        acc[static_cast<std::size_t>(q)] += value[first + at] * z_ik;
      }
    }
    double diag = 1.0 / D[j];
    for (int p = 0; p < size; ++p) {
      z[static_cast<std::size_t>(first + p)] = -acc[static_cast<std::size_t>(p)];
      diag += value[first + p] * acc[static_cast<std::size_t>(p)];
      slot[static_cast<std::size_t>(inner[first + p])] = -1;
    }
    zdiag[j] = diag;
  }
  // Back to K's order: P K P^T(P.indices()[i], P.indices()[i]) = K(i, i).
  const auto& perm = ldlt.permutationP().indices();
  Eigen::VectorXd out(m);
  for (Eigen::Index i = 0; i < m; ++i) out[i] = zdiag[perm[i]];
  return out;
}

// The inverse's diagonal and K^-1 rhs: sparse (LDL^T, selected inversion)
// or dense (LL^T; diag K^-1 = squared column norms of L^-1), whichever costs
// fewer flops (the sparse ones counted five times: simplicial and scattered,
// as measured on this machine); false (and why) when both exceed the budget.
// `views` (3x3 blocks only): the pattern of K at the view level, whose
// cheaper symbolic analysis (a factor with 9 times fewer entries) rules out
// hopeless cases first: a block factor has about 9 times its nonzeros and 27
// times its flops.
bool invert(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>* views, const Eigen::MatrixXd& rhs,
            Inverted& out, std::string& why) {
  const double rows = static_cast<double>(K.rows());
  const double dense_cost = rows <= static_cast<double>(kMaxDenseRows) ? 2.0 / 3.0 * rows * rows * rows
                                                                        : std::numeric_limits<double>::infinity();
  if (views && dense_cost > kMaxFlops) {
    detail::MeasuredLDLT coarse;
    coarse.analyzePattern(*views);
    // A factor of two of slack for the different orderings of the two patterns.
    if (27.0 * 5.0 * coarse.factor_flops() > 2.0 * kMaxFlops || 9.0 * coarse.factor_nonzeros() > 2.0 * kMaxFactorNonzeros) {
      why = "its sparse factor would take about " + format_number(27.0 * coarse.factor_flops()) + " flops (" +
            format_number(9.0 * coarse.factor_nonzeros()) + " nonzeros) and it has " + std::to_string(K.rows()) +
            " rows, beyond the budget of " + format_number(kMaxFlops) + " flops either way";
      return false;
    }
  }
  detail::MeasuredLDLT ldlt;
  ldlt.analyzePattern(K);
  const double sparse_cost = 5.0 * ldlt.factor_flops();
  if (sparse_cost <= dense_cost && ldlt.factor_nonzeros() <= kMaxFactorNonzeros && sparse_cost <= kMaxFlops) {
    ldlt.factorize(K);
    if (ldlt.info() != Eigen::Success) throw Error("cramer_rao_bound: the sparse LDL^T of the Fisher information failed");
    out.diagonal = selected_inverse_diagonal(ldlt);
    out.solved = ldlt.solve(rhs);
    return true;
  }
  if (dense_cost <= kMaxFlops) {
    const Eigen::LLT<Eigen::MatrixXd> llt{Eigen::MatrixXd(K)};
    if (llt.info() != Eigen::Success) throw Error("cramer_rao_bound: the Fisher information is not positive definite");
    Eigen::MatrixXd inverse_factor = Eigen::MatrixXd::Identity(K.rows(), K.rows());
    llt.matrixL().solveInPlace(inverse_factor);
    out.diagonal = inverse_factor.colwise().squaredNorm().transpose();
    out.solved = llt.solve(rhs);
    return true;
  }
  why = "its sparse factor would take " + format_number(ldlt.factor_flops()) + " flops (" +
        format_number(ldlt.factor_nonzeros()) + " nonzeros) and it has " + std::to_string(K.rows()) +
        " rows, beyond the budget of " + format_number(kMaxFlops) + " flops either way";
  return false;
}

// Components too large to invert: the traces of the bounds (their sums over
// the component's views) by Hutchinson's estimator with Rademacher probes z,
// tr(F^+) = E[z^T F^+ z], each F^+ z by conjugate gradients on F itself
// (singular but consistent: z projected off F's null space, the constant
// blocks; on the range F is as well conditioned as its graph, which is what
// makes these components expensive to factor: dense random graphs, whose
// Laplacian spectrum clusters around the mean degree). The anchored trace
// follows exactly: summing F^+_ii = G_ii - (c_i + c_i^T) / n + S / n^2 over
// the views gives tr G = tr F^+ + tr S / n, tr S = (1 kron I)^T G (1 kron I)
// from b solves with the anchored matrix. Probes are added until the
// standard error of the mean is below 0.2% of it (at least 16, at most 256;
// the variance of one Rademacher probe is 2 (||F^+||_F^2 - sum (F^+_kk)^2),
// small beside tr(F^+)^2 when F^+ is diagonally dominant, as on these graphs).
struct TraceEstimate {
  double intrinsic = 0, anchored = 0;
  /// Variance of both estimates (they differ by an exact term).
  double variance = 0;
  int probes = 0;
};

bool estimate_traces(const Eigen::SparseMatrix<double>& F, const Eigen::SparseMatrix<double>& K,
                     const Eigen::MatrixXd& ones, Eigen::Index n, Eigen::Index b, TraceEstimate& out,
                     std::string& failure) {
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg_anchored;
  cg_anchored.setTolerance(1e-12);
  cg_anchored.setMaxIterations(20000);
  cg_anchored.compute(K);
  const Eigen::MatrixXd y = cg_anchored.solve(ones);
  if (cg_anchored.info() != Eigen::Success) {
    failure = "conjugate gradients on the anchored information did not converge (" +
              std::to_string(cg_anchored.iterations()) + " iterations, error " + format_number(cg_anchored.error()) + ")";
    return false;
  }
  double trace_s = 0;
  for (Eigen::Index a = 0; a < b; ++a) trace_s += ones.col(a).dot(y.col(a));

  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(1e-10);
  cg.setMaxIterations(5000);
  cg.compute(F);
  std::mt19937_64 rng(0xc4a3e5);
  std::bernoulli_distribution coin(0.5);
  double sum = 0, squares = 0;
  int probes = 0;
  const Eigen::Index rows = F.rows();
  Eigen::VectorXd z(rows);
  for (; probes < 256; ++probes) {
    if (probes >= 16) {
      const double mean = sum / probes;
      const double variance = (squares / probes - mean * mean) / (probes - 1);
      if (std::sqrt(std::max(variance, 0.0)) <= 2e-3 * mean) break;
    }
    for (Eigen::Index r = 0; r < rows; ++r) z[r] = coin(rng) ? 1.0 : -1.0;
    for (Eigen::Index a = 0; a < b; ++a) {  // off the null space: per-axis mean removed
      double mean = 0;
      for (Eigen::Index v = 0; v < n; ++v) mean += z[b * v + a];
      mean /= static_cast<double>(n);
      for (Eigen::Index v = 0; v < n; ++v) z[b * v + a] -= mean;
    }
    const Eigen::VectorXd x = cg.solve(z);
    if (cg.info() != Eigen::Success) {
      failure = "conjugate gradients on the Fisher information did not converge (" + std::to_string(cg.iterations()) +
                " iterations, error " + format_number(cg.error()) + ")";
      return false;
    }
    const double sample = z.dot(x);
    sum += sample;
    squares += sample * sample;
  }
  const double mean = sum / probes;
  out.probes = probes;
  out.intrinsic = mean;
  out.anchored = mean + trace_s / static_cast<double>(n);
  out.variance = std::max(0.0, (squares / probes - mean * mean) / (probes - 1));
  return true;
}

bool isotropic(const Eigen::Matrix3d& information) {
  const double scale = information.trace() / 3.0;
  return (information - scale * Eigen::Matrix3d::Identity()).norm() <= 1e-12 * information.norm();
}

}  // namespace

CramerRaoBound cramer_rao_bound(const ViewGraph& graph, double sigma_rad, const std::vector<ViewRotation>& truth,
                                std::optional<ViewId> anchor) {
  if (!std::isfinite(sigma_rad)) {
    throw InvalidInput("cramer_rao_bound: sigma_rad must be finite, got " + format_number(sigma_rad));
  }
  // The driver's checks, components and anchors (and the spanning tree's
  // rotations, the transport's fallback).
  GraphOptions options;
  options.anchor = anchor;
  const GraphResult tree = average_graph(graph, "spanning-tree", options);

  const std::size_t views = tree.rotations.size();
  std::unordered_map<ViewId, std::size_t> position;
  position.reserve(views);
  for (std::size_t k = 0; k < views; ++k) position.emplace(tree.rotations[k].id, k);

  bool all_isotropic = sigma_rad > 0;
  if (!all_isotropic) {
    all_isotropic = std::all_of(graph.edges.begin(), graph.edges.end(),
                                [](const RelativeRotation& e) { return isotropic(e.information); });
  }
  // World-frame rotations for the transport B = R_j Omega R_j^T.
  std::vector<Eigen::Matrix3d> rotation(views);
  if (!all_isotropic) {
    if (truth.empty()) {
      for (std::size_t k = 0; k < views; ++k) rotation[k] = tree.rotations[k].rotation.toRotationMatrix();
    } else {
      std::vector<char> seen(views, 0);
      for (const ViewRotation& t : truth) {
        const auto it = position.find(t.id);
        if (it == position.end()) continue;
        const double norm = t.rotation.coeffs().norm();
        if (!t.rotation.coeffs().allFinite() || !(std::abs(norm - 1.0) <= 1e-6)) {
          throw InvalidInput("cramer_rao_bound: the truth of view " + std::to_string(t.id) +
                             " is not a unit quaternion (norm " + format_number(norm) + ")");
        }
        rotation[it->second] = Eigen::Quaterniond(t.rotation.coeffs() / norm).toRotationMatrix();
        seen[it->second] = 1;
      }
      for (std::size_t k = 0; k < views; ++k) {
        if (!seen[k]) {
          throw InvalidInput("cramer_rao_bound: view " + std::to_string(tree.rotations[k].id) +
                             " is in an edge but not in the truth");
        }
      }
    }
  }

  CramerRaoBound out;
  const std::size_t components = tree.components.size();
  for (const GraphComponent& c : tree.components) out.anchors.push_back(c.anchor);
  out.views.resize(views);
  // Per component: its views (global positions, ascending id) and local index.
  std::vector<std::vector<std::size_t>> members(components);
  std::vector<Eigen::Index> local(views);
  for (std::size_t k = 0; k < views; ++k) {
    const std::size_t c = tree.component_of[k];
    local[k] = static_cast<Eigen::Index>(members[c].size());
    members[c].push_back(k);
    out.views[k].id = tree.rotations[k].id;
    out.views[k].component = c;
  }
  std::vector<std::vector<std::size_t>> edges_of(components);
  for (std::size_t e = 0; e < graph.edges.size(); ++e) {
    edges_of[tree.component_of[position.at(graph.edges[e].from)]].push_back(e);
  }

  const Eigen::Index b = all_isotropic ? 1 : 3;                 // rows per view
  const double per_view_factor = all_isotropic ? 3.0 : 1.0;     // kron I3: 3 equal diagonal entries
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Sums over views of the bounds, and the variance of the estimated part.
  double anchored_total = 0, intrinsic_total = 0, variance_total = 0;
  for (std::size_t c = 0; c < components; ++c) {
    const Eigen::Index n = static_cast<Eigen::Index>(members[c].size());
    const Eigen::Index anchor_local = local[position.at(out.anchors[c])];
    // Reduced position of a local view (the anchor's rows removed); -1 for the anchor.
    auto reduced = [&](Eigen::Index v) { return v == anchor_local ? Eigen::Index{-1} : (v < anchor_local ? v : v - 1); };
    const Eigen::Index rows = b * (n - 1);
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<std::size_t>(4 * b * b) * edges_of[c].size());
    for (std::size_t e : edges_of[c]) {
      const RelativeRotation& edge = graph.edges[e];
      const std::size_t gi = position.at(edge.from), gj = position.at(edge.to);
      Eigen::Matrix3d B;
      if (sigma_rad > 0) {
        B = Eigen::Matrix3d::Identity() / (sigma_rad * sigma_rad);
      } else {
        const Eigen::Matrix3d omega = 0.5 * (edge.information + edge.information.transpose());
        B = all_isotropic ? Eigen::Matrix3d(omega.trace() / 3.0 * Eigen::Matrix3d::Identity())
                          : Eigen::Matrix3d(rotation[gj] * omega * rotation[gj].transpose());
      }
      const Eigen::Index li = local[gi], lj = local[gj];
      for (Eigen::Index r = 0; r < b; ++r) {
        for (Eigen::Index s = 0; s < b; ++s) {
          const double v = B(r, s);
          triplets.emplace_back(b * li + r, b * li + s, v);
          triplets.emplace_back(b * lj + r, b * lj + s, v);
          triplets.emplace_back(b * li + r, b * lj + s, -v);
          triplets.emplace_back(b * lj + r, b * li + s, -v);
        }
      }
    }
    // F (all views) and K = F without the anchor's rows and columns.
    Eigen::SparseMatrix<double> F(b * n, b * n);
    F.setFromTriplets(triplets.begin(), triplets.end());
    triplets = {};
    Eigen::SparseMatrix<double> K(rows, rows);
    {
      Eigen::VectorXi per_column(rows);
      for (Eigen::Index col = 0; col < F.outerSize(); ++col) {
        if (col / b == anchor_local) continue;
        per_column[reduced(col / b) * b + col % b] = static_cast<int>(F.innerVector(col).nonZeros());
      }
      K.reserve(per_column);
      for (Eigen::Index col = 0; col < F.outerSize(); ++col) {
        if (col / b == anchor_local) continue;
        const Eigen::Index kc = reduced(col / b) * b + col % b;
        for (Eigen::SparseMatrix<double>::InnerIterator it(F, col); it; ++it) {
          if (it.row() / b == anchor_local) continue;
          K.insert(reduced(it.row() / b) * b + it.row() % b, kc) = it.value();
        }
      }
      K.makeCompressed();
    }
    // The right-hand sides 1 kron I_b (over the non-anchor views).
    Eigen::MatrixXd ones = Eigen::MatrixXd::Zero(rows, b);
    for (Eigen::Index v = 0; v < n - 1; ++v)
      for (Eigen::Index a = 0; a < b; ++a) ones(b * v + a, a) = 1.0;

    Inverted inv;
    std::string why;
    Eigen::SparseMatrix<double> view_pattern;
    if (b == 3) {
      std::vector<Eigen::Triplet<double>> coarse;
      coarse.reserve(2 * edges_of[c].size() + static_cast<std::size_t>(n));
      for (Eigen::Index v = 0; v + 1 < n; ++v) coarse.emplace_back(v, v, 1.0);
      for (std::size_t e : edges_of[c]) {
        const Eigen::Index ri = reduced(local[position.at(graph.edges[e].from)]);
        const Eigen::Index rj = reduced(local[position.at(graph.edges[e].to)]);
        if (ri >= 0 && rj >= 0) {
          coarse.emplace_back(ri, rj, 1.0);
          coarse.emplace_back(rj, ri, 1.0);
        }
      }
      view_pattern.resize(n - 1, n - 1);
      view_pattern.setFromTriplets(coarse.begin(), coarse.end());
    }
    if (!invert(K, b == 3 ? &view_pattern : nullptr, ones, inv, why)) {
      for (std::size_t k : members[c]) out.views[k].anchored_rad2 = out.views[k].intrinsic_rad2 = nan;
      const std::string which = "component anchored at " + std::to_string(out.anchors[c]) + " (" +
                                std::to_string(n) + " views)";
      TraceEstimate estimate;
      std::string failure;
      if (estimate_traces(F, K, ones, n, b, estimate, failure)) {
        out.exact = false;
        anchored_total += per_view_factor * estimate.anchored;
        intrinsic_total += per_view_factor * estimate.intrinsic;
        variance_total += per_view_factor * per_view_factor * estimate.variance;
        out.reason += (out.reason.empty() ? "" : "; ") + which + ": no per-view bounds, the means estimated from " +
                      std::to_string(estimate.probes) + " probes (" + why + ")";
      } else {
        out.computed = false;
        anchored_total = intrinsic_total = nan;
        out.reason += (out.reason.empty() ? "" : "; ") + which + " not bounded: " + why + "; " + failure;
      }
      continue;
    }
    // tr G_ii and tr c_i per local view (0 for the anchor), tr S.
    std::vector<double> trace_g(static_cast<std::size_t>(n), 0.0), trace_c(static_cast<std::size_t>(n), 0.0);
    double trace_s = 0;
    for (Eigen::Index v = 0; v < n; ++v) {
      const Eigen::Index r = reduced(v);
      if (r < 0) continue;
      for (Eigen::Index a = 0; a < b; ++a) {
        trace_g[static_cast<std::size_t>(v)] += inv.diagonal[b * r + a];
        trace_c[static_cast<std::size_t>(v)] += inv.solved(b * r + a, a);
      }
      trace_s += trace_c[static_cast<std::size_t>(v)];
    }
    const double nn = static_cast<double>(n);
    for (Eigen::Index v = 0; v < n; ++v) {
      ViewBound& bound = out.views[members[c][static_cast<std::size_t>(v)]];
      const std::size_t u = static_cast<std::size_t>(v);
      bound.anchored_rad2 = per_view_factor * trace_g[u];
      bound.intrinsic_rad2 = per_view_factor * (trace_g[u] - 2.0 * trace_c[u] / nn + trace_s / (nn * nn));
      anchored_total += bound.anchored_rad2;
      intrinsic_total += bound.intrinsic_rad2;
    }
  }

  const double count = static_cast<double>(views);
  out.mean_squared_error_rad2 = anchored_total / count;
  out.rms_error_rad = std::sqrt(out.mean_squared_error_rad2);
  out.intrinsic_mean_squared_error_rad2 = intrinsic_total / count;
  out.intrinsic_rms_error_rad = std::sqrt(out.intrinsic_mean_squared_error_rad2);
  out.mean_standard_error_rad2 = std::sqrt(variance_total) / count;
  return out;
}

}  // namespace graph
}  // namespace rotkit
