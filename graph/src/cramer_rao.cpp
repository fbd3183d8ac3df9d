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
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "measured_ldlt.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/graph/methods.h"

namespace rotkit {
namespace graph {

namespace {

// Budgets of one component (about 0.3 GB and a few seconds on this 2-core
// machine): the sparse factor's nonzeros, the rows of the dense path, the
// flops of either.
constexpr double kMaxFactorNonzeros = 4e7;
constexpr Eigen::Index kMaxDenseRows = 6000;
constexpr double kMaxFlops = 4e10;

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
bool invert(const Eigen::SparseMatrix<double>& K, const Eigen::MatrixXd& rhs, Inverted& out, std::string& why) {
  detail::MeasuredLDLT ldlt;
  ldlt.analyzePattern(K);
  const double rows = static_cast<double>(K.rows());
  const double sparse_cost = 5.0 * ldlt.factor_flops();
  const double dense_cost = rows <= static_cast<double>(kMaxDenseRows) ? 2.0 / 3.0 * rows * rows * rows
                                                                        : std::numeric_limits<double>::infinity();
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
      const Eigen::Index ri = reduced(local[gi]), rj = reduced(local[gj]);
      for (Eigen::Index r = 0; r < b; ++r) {
        for (Eigen::Index s = 0; s < b; ++s) {
          const double v = B(r, s);
          if (ri >= 0) triplets.emplace_back(b * ri + r, b * ri + s, v);
          if (rj >= 0) triplets.emplace_back(b * rj + r, b * rj + s, v);
          if (ri >= 0 && rj >= 0) {
            triplets.emplace_back(b * ri + r, b * rj + s, -v);
            triplets.emplace_back(b * rj + r, b * ri + s, -v);
          }
        }
      }
    }
    Eigen::SparseMatrix<double> K(rows, rows);
    K.setFromTriplets(triplets.begin(), triplets.end());
    // The right-hand sides 1 kron I_b (over the non-anchor views).
    Eigen::MatrixXd ones = Eigen::MatrixXd::Zero(rows, b);
    for (Eigen::Index v = 0; v < n - 1; ++v)
      for (Eigen::Index a = 0; a < b; ++a) ones(b * v + a, a) = 1.0;

    Inverted inv;
    std::string why;
    if (!invert(K, ones, inv, why)) {
      out.computed = false;
      out.reason += (out.reason.empty() ? "" : "; ") + std::string("component anchored at ") +
                    std::to_string(out.anchors[c]) + " (" + std::to_string(n) + " views) not bounded: " + why;
      for (std::size_t k : members[c]) out.views[k].anchored_rad2 = out.views[k].intrinsic_rad2 = nan;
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
    }
  }

  double anchored = 0, intrinsic = 0;
  for (const ViewBound& v : out.views) {
    anchored += v.anchored_rad2;
    intrinsic += v.intrinsic_rad2;
  }
  const double count = static_cast<double>(views);
  out.mean_squared_error_rad2 = anchored / count;
  out.rms_error_rad = std::sqrt(out.mean_squared_error_rad2);
  out.intrinsic_mean_squared_error_rad2 = intrinsic / count;
  out.intrinsic_rms_error_rad = std::sqrt(out.intrinsic_mean_squared_error_rad2);
  return out;
}

}  // namespace graph
}  // namespace rotkit
