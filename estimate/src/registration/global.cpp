// The global method's coarse stage (registration.h): FPFH matches between the
// clouds and their robust rigid fit, with no initial guess.
//
//  1. Both clouds voxel-downsampled at the coarsest of options.voxel_sizes,
//     or at diagonal / 40 of the larger of the clouds' boxes (each box from
//     the 1st to the 99th percentile per axis, so that far outliers do not
//     set it); the size used is reported.
//  2. Normals (the clouds' own, averaged per voxel, when both have them;
//     else PCA over options.normal_neighbors neighbours on both, oriented
//     towards each cloud's centroid: a choice that moves with the cloud, so
//     that the source and a rigidly moved copy get the same orientation;
//     the sensor origin would not).
//  3. FPFH on both (features.cpp), radius options.feature_radius or 5 x voxel.
//  4. Putative matches: MUTUAL nearest neighbours in the 33-D feature space
//     (a nanoflann KD-tree of dynamic dimension per cloud; O(N log N) to
//     build and, in practice, to query), as Open3D's mutual filter and
//     TEASER++'s examples; no ratio test. Points with an empty descriptor
//     (no usable neighbour) are not matched.
//  5. The robust fit, options.global_fit:
//     - RANSAC (Fischler & Bolles 1981) over 3-match samples. A sample whose
//       three pairwise source distances differ from the target ones by more
//       than 2 x threshold cannot be three inliers (each inlier moves by at
//       most `threshold`, so an edge by at most twice that: TEASER's pairwise
//       invariant, the cheap check Open3D's edge-length checker makes) and is
//       discarded before any fit; the others are fitted by rotkit's Kabsch
//       (point_set.h) and scored by their inlier count (ties: the smaller sum
//       of squared inlier residuals). Samples come from std::mt19937 seeded
//       with options.seed in batches of fixed size, scored in parallel and
//       reduced in sample order: repeatable, whatever the thread count. Stops
//       at options.global_max_iterations samples or once
//       1 - (1 - w^3)^k >= options.global_confidence (w the best inlier
//       ratio so far, k the samples drawn).
//     - GNC-TLS (Yang, Antonante, Tzoumas & Carlone, "Graduated
//       non-convexity for robust spatial perception", RA-L 2020): the
//       truncated-least-squares fit reached by weighted Kabsch fits while the
//       surrogate's parameter mu grows by 1.4 per step (the paper's
//       closed-form TLS weights, TEASER++'s factor). As TEASER++ does, the matches are first pruned to a large
//       set of mutually consistent ones (greedy maximal clique of the
//       pairwise edge-length graph, at most kMaxCliqueMatches matches), since
//       GNC alone breaks down at the outlier rates of feature matches.
//     Both finish with Kabsch on the inliers, re-selected until stable.
//  6. Significance (found): a wrong hypothesis also gathers inliers by
//     chance. Their mean count lambda (besides the hypothesis' own 3) is
//     measured on kChanceSamples hypotheses formed as RANSAC forms them
//     (edge-screened random triples of matches, Kabsch), leaving out those
//     that agree with the answer, by the Poisson zero-count estimate
//     lambda = -ln(share with no extra inlier). The answer is kept (found) when its
//     inliers beyond its 3 defining matches, k >= 3, satisfy
//     budget x P(Poisson(lambda) >= k) <= kFalseAlarm: an a-contrario test
//     (Moisan & Stival 2004) against every sample the budget allows. Pure
//     noise is therefore reported as not found instead of returning a chance
//     alignment.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nanoflann.hpp>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "detail.h"
#include "rotkit/core/error.h"
#include "rotkit/estimate/point_set.h"

namespace rotkit {
namespace estimate {
namespace registration {

namespace {

using Features = Eigen::Matrix<double, 33, Eigen::Dynamic>;

constexpr int kRansacBatch = 256;
constexpr int kChanceSamples = 256;
constexpr std::size_t kMaxCliqueMatches = 2000;
constexpr int kCliqueStarts = 16;
constexpr int kGncMaxIterations = 100;
constexpr double kGncFactor = 1.4;
constexpr double kFalseAlarm = 1e-3;
/// Warnings: fewer putative matches than this, or an inlier share below this.
constexpr std::size_t kFewMatches = 30;
constexpr double kLowInlierRatio = 0.05;

struct Match {
  std::uint32_t source = 0, target = 0;
  double feature_distance = 0.0;
};

// ---- feature matching ----

/// nanoflann's dataset over some columns of a 33 x N feature matrix.
struct FeatureColumns {
  const Features& features;
  const std::vector<std::uint32_t>& columns;
  std::size_t kdtree_get_point_count() const { return columns.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return features(static_cast<Eigen::Index>(dim), static_cast<Eigen::Index>(columns[i]));
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using FeatureTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, FeatureColumns>,
                                                        FeatureColumns, -1, std::uint32_t>;

/// The columns with a descriptor (a zero column: the point had no usable
/// neighbour, and every such point would "match" every other).
std::vector<std::uint32_t> described(const Features& f) {
  std::vector<std::uint32_t> out;
  for (Eigen::Index i = 0; i < f.cols(); ++i)
    if (f.col(i).squaredNorm() > 0.0) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

/// For every column of `queries` in `query_columns`, the nearest of the tree
/// (as a position in the tree's column list) and its squared distance.
void nearest_features(const FeatureTree& tree, const Features& queries, const std::vector<std::uint32_t>& query_columns,
                      int threads, std::vector<std::uint32_t>& nearest, std::vector<double>& squared) {
  nearest.assign(query_columns.size(), 0);
  squared.assign(query_columns.size(), 0.0);
  parallel_for(query_columns.size(), worker_count(threads, query_columns.size()),
               [&](std::size_t begin, std::size_t end, int) {
                 Eigen::Matrix<double, 33, 1> q;
                 for (std::size_t i = begin; i < end; ++i) {
                   q = queries.col(static_cast<Eigen::Index>(query_columns[i]));
                   nanoflann::KNNResultSet<double, std::uint32_t> result(1);
                   result.init(&nearest[i], &squared[i]);
                   tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
                 }
               });
}

std::vector<Match> mutual_matches(const Features& source, const Features& target, int threads) {
  const std::vector<std::uint32_t> source_columns = described(source), target_columns = described(target);
  std::vector<Match> matches;
  if (source_columns.empty() || target_columns.empty()) return matches;
  const FeatureColumns source_set{source, source_columns}, target_set{target, target_columns};
  const FeatureTree source_tree(33, source_set, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  const FeatureTree target_tree(33, target_set, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  std::vector<std::uint32_t> forward, backward;
  std::vector<double> forward_d2, backward_d2;
  nearest_features(target_tree, source, source_columns, threads, forward, forward_d2);
  nearest_features(source_tree, target, target_columns, threads, backward, backward_d2);
  for (std::size_t i = 0; i < source_columns.size(); ++i) {
    const std::uint32_t j = forward[i];
    if (backward[j] != i) continue;
    matches.push_back({source_columns[i], target_columns[j], std::sqrt(forward_d2[i])});
  }
  return matches;
}

// ---- robust fit ----

struct Rigid {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

/// The matched points, columns in match order.
struct MatchedPoints {
  Eigen::Matrix3Xd source, target;
  Eigen::Index size() const { return source.cols(); }
};

/// Kabsch on the listed matches (weights optional, > 0); false when the
/// rotation is not unique (collinear points): rotkit's fit refuses those.
bool fit(const MatchedPoints& m, const std::vector<int>& which, const std::vector<double>* weights, Rigid& out) {
  if (which.size() < 3) return false;
  Eigen::Matrix3Xd s(3, static_cast<Eigen::Index>(which.size())), t(3, s.cols());
  for (std::size_t k = 0; k < which.size(); ++k) {
    s.col(static_cast<Eigen::Index>(k)) = m.source.col(which[k]);
    t.col(static_cast<Eigen::Index>(k)) = m.target.col(which[k]);
  }
  FitOptions options;
  if (weights) options.weights.values = *weights;
  try {
    const FitResult r = kabsch(s, t, options);
    out.rotation = r.rotation;
    out.translation = r.translation;
    return true;
  } catch (const DegenerateInput&) {
    return false;
  }
}

double squared_residual(const MatchedPoints& m, const Rigid& x, Eigen::Index i) {
  return (x.rotation * m.source.col(i) + x.translation - m.target.col(i)).squaredNorm();
}

/// Inlier count and sum of squared inlier residuals of x.
std::pair<int, double> support(const MatchedPoints& m, const Rigid& x, double threshold2) {
  int count = 0;
  double sum = 0.0;
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const double r2 = squared_residual(m, x, i);
    if (r2 <= threshold2) {
      ++count;
      sum += r2;
    }
  }
  return {count, sum};
}

std::vector<int> inliers_of(const MatchedPoints& m, const Rigid& x, double threshold2) {
  std::vector<int> out;
  for (Eigen::Index i = 0; i < m.size(); ++i)
    if (squared_residual(m, x, i) <= threshold2) out.push_back(static_cast<int>(i));
  return out;
}

/// Three distinct match indices.
std::array<int, 3> draw_triple(std::mt19937& rng, int n) {
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::array<int, 3> s{pick(rng), 0, 0};
  do s[1] = pick(rng);
  while (s[1] == s[0]);
  do s[2] = pick(rng);
  while (s[2] == s[0] || s[2] == s[1]);
  return s;
}

/// Two matches can both be inliers only when their source and target
/// distances differ by at most twice the inlier threshold.
bool edge_consistent(const MatchedPoints& m, int a, int b, double tolerance) {
  const double ds = (m.source.col(a) - m.source.col(b)).norm();
  const double dt = (m.target.col(a) - m.target.col(b)).norm();
  return std::abs(ds - dt) <= tolerance;
}

/// A triangle far enough from a line for Kabsch's rotation to be unique
/// (sin of its largest angle's supplement ~ area / edge products).
bool spread(const MatchedPoints& m, const std::array<int, 3>& s) {
  const Eigen::Vector3d e1 = m.source.col(s[1]) - m.source.col(s[0]);
  const Eigen::Vector3d e2 = m.source.col(s[2]) - m.source.col(s[0]);
  return e1.cross(e2).norm() > 1e-6 * e1.norm() * e2.norm();
}

/// Refit on the inliers and re-select them until the set is stable (at most
/// 10 rounds, as rotkit's RANSAC refinement).
std::vector<int> polish(const MatchedPoints& m, double threshold2, Rigid& x) {
  std::vector<int> inliers = inliers_of(m, x, threshold2);
  for (int round = 0; round < 10; ++round) {
    Rigid refit;
    if (!fit(m, inliers, nullptr, refit)) break;
    std::vector<int> next = inliers_of(m, refit, threshold2);
    if (next.size() < inliers.size()) break;  // the refit lost support: keep the consensus model
    x = refit;
    const bool same = next == inliers;
    inliers = std::move(next);
    if (same) break;
  }
  return inliers;
}

struct FitOutcome {
  Rigid transform;
  std::vector<int> inliers;
  int iterations = 0;
  bool converged = false;  ///< RANSAC: confidence reached; GNC: weights settled
  bool any = false;        ///< some hypothesis could be formed
};

FitOutcome ransac(const MatchedPoints& m, double threshold, const RegistrationOptions& options) {
  FitOutcome out;
  const int n = static_cast<int>(m.size());
  const double threshold2 = threshold * threshold;
  std::mt19937 rng(options.seed);
  int best_count = 0;
  double best_sum = HUGE_VAL;
  Rigid best;
  std::vector<std::array<int, 3>> batch(kRansacBatch);
  std::vector<Rigid> models(kRansacBatch);
  std::vector<std::pair<int, double>> scores(kRansacBatch);
  const int workers = worker_count(options.threads, static_cast<std::size_t>(kRansacBatch) * m.size());
  int drawn = 0;
  while (drawn < options.global_max_iterations) {
    const int count = std::min(kRansacBatch, options.global_max_iterations - drawn);
    for (int b = 0; b < count; ++b) batch[b] = draw_triple(rng, n);
    parallel_for(static_cast<std::size_t>(count), workers, [&](std::size_t begin, std::size_t end, int) {
      for (std::size_t b = begin; b < end; ++b) {
        const auto& s = batch[b];
        scores[b] = {-1, 0.0};
        const double tolerance = 2.0 * threshold;
        if (!edge_consistent(m, s[0], s[1], tolerance) || !edge_consistent(m, s[0], s[2], tolerance) ||
            !edge_consistent(m, s[1], s[2], tolerance) || !spread(m, s))
          continue;
        if (!fit(m, {s[0], s[1], s[2]}, nullptr, models[b])) continue;
        scores[b] = support(m, models[b], threshold2);
      }
    });
    for (int b = 0; b < count; ++b) {  // in sample order: the same winner for any thread count
      if (scores[b].first < 0) continue;
      out.any = true;
      if (scores[b].first > best_count || (scores[b].first == best_count && scores[b].second < best_sum)) {
        best_count = scores[b].first;
        best_sum = scores[b].second;
        best = models[b];
      }
    }
    drawn += count;
    if (best_count >= 3) {
      // Samples needed for `confidence` of one all-inlier draw: log(1-p) / log(1-w^3).
      const double w = static_cast<double>(best_count) / n;
      const double all_inlier = w * w * w;
      const double needed =
          all_inlier >= 1.0 ? 1.0 : std::log(1.0 - options.global_confidence) / std::log1p(-all_inlier);
      if (drawn >= needed) {
        out.converged = true;
        break;
      }
    }
  }
  out.iterations = drawn;
  if (!out.any) return out;
  out.transform = best;
  out.inliers = polish(m, threshold2, out.transform);
  return out;
}

/// Greedy maximal clique of the pairwise-consistency graph: from each of the
/// kCliqueStarts highest-degree matches, add matches in decreasing degree
/// that are consistent with every member; the largest clique wins.
std::vector<int> consistent_clique(const MatchedPoints& m, double threshold, int threads) {
  const std::size_t n = static_cast<std::size_t>(m.size());
  const std::size_t words = (n + 63) / 64;
  std::vector<std::uint64_t> adjacency(n * words, 0);
  std::vector<int> degree(n, 0);
  const double tolerance = 2.0 * threshold;
  // Rows computed independently (each row its own bits): deterministic.
  parallel_for(n, worker_count(threads, n * n / 64), [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t a = begin; a < end; ++a)
      for (std::size_t b = 0; b < n; ++b) {
        if (a == b || !edge_consistent(m, static_cast<int>(a), static_cast<int>(b), tolerance)) continue;
        adjacency[a * words + b / 64] |= std::uint64_t{1} << (b % 64);
        ++degree[a];
      }
  });
  auto adjacent = [&](int a, int b) {
    return (adjacency[static_cast<std::size_t>(a) * words + static_cast<std::size_t>(b) / 64] >> (b % 64)) & 1u;
  };
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return degree[a] > degree[b]; });
  std::vector<int> best;
  for (int start = 0; start < kCliqueStarts && start < static_cast<int>(n); ++start) {
    const int seed_vertex = order[static_cast<std::size_t>(start)];
    if (static_cast<std::size_t>(degree[seed_vertex]) < best.size()) break;  // cannot beat it
    std::vector<int> clique{seed_vertex};
    for (int v : order) {
      if (v == seed_vertex || !adjacent(seed_vertex, v)) continue;
      bool all = true;
      for (int c : clique)
        if (!adjacent(c, v)) {
          all = false;
          break;
        }
      if (all) clique.push_back(v);
    }
    if (clique.size() > best.size()) best = std::move(clique);
  }
  std::sort(best.begin(), best.end());
  return best;
}

/// GNC-TLS (Yang et al. 2020, Sec. V-B): min sum_i w_i r_i^2 + Phi_mu(w_i),
/// starting from least squares with mu = cbar^2 / (2 r_max^2 - cbar^2),
/// closed-form weights, mu *= 1.4 until every weight is 0 or 1.
FitOutcome gnc_tls(const MatchedPoints& all, double threshold, const RegistrationOptions& options) {
  FitOutcome out;
  const double threshold2 = threshold * threshold;
  // Prune to the mutually consistent core (TEASER++'s max-clique step). The
  // quadratic graph is bounded by keeping the best-described matches.
  std::vector<int> pool(static_cast<std::size_t>(all.size()));
  std::iota(pool.begin(), pool.end(), 0);
  if (pool.size() > kMaxCliqueMatches) pool.resize(kMaxCliqueMatches);  // matches arrive sorted by feature distance
  MatchedPoints m;
  m.source.resize(3, static_cast<Eigen::Index>(pool.size()));
  m.target.resize(3, m.source.cols());
  for (std::size_t k = 0; k < pool.size(); ++k) {
    m.source.col(static_cast<Eigen::Index>(k)) = all.source.col(pool[k]);
    m.target.col(static_cast<Eigen::Index>(k)) = all.target.col(pool[k]);
  }
  const std::vector<int> clique = consistent_clique(m, threshold, options.threads);
  if (clique.size() < 3) return out;

  Rigid x;
  if (!fit(m, clique, nullptr, x)) return out;
  out.any = true;
  std::vector<double> r2(clique.size());
  auto residuals = [&] {
    double largest = 0.0;
    for (std::size_t k = 0; k < clique.size(); ++k) {
      r2[k] = squared_residual(m, x, clique[k]);
      largest = std::max(largest, r2[k]);
    }
    return largest;
  };
  const double r2_max = residuals();
  if (r2_max > threshold2) {
    double mu = threshold2 / (2.0 * r2_max - threshold2);
    std::vector<int> active;
    std::vector<double> weights;
    for (int it = 0; it < kGncMaxIterations; ++it) {
      out.iterations = it + 1;
      active.clear();
      weights.clear();
      bool binary = true;
      for (std::size_t k = 0; k < clique.size(); ++k) {
        double w;
        if (r2[k] >= (mu + 1.0) / mu * threshold2) {
          w = 0.0;
        } else if (r2[k] <= mu / (mu + 1.0) * threshold2) {
          w = 1.0;
        } else {
          w = threshold / std::sqrt(r2[k]) * std::sqrt(mu * (mu + 1.0)) - mu;
          binary = false;
        }
        if (w > 0.0) {
          active.push_back(clique[k]);
          weights.push_back(w);
        }
      }
      Rigid next;
      if (!fit(m, active, &weights, next)) break;
      x = next;
      residuals();
      if (binary) {
        out.converged = true;
        break;
      }
      mu *= kGncFactor;
    }
  } else {
    out.converged = true;  // least squares is already within the threshold everywhere
  }
  // Back to every match: inliers of the GNC answer, polished.
  out.transform = x;
  out.inliers = polish(all, threshold2, out.transform);
  return out;
}

/// The chance level lambda: the count of matches a WRONG hypothesis gathers
/// besides its own 3, over kChanceSamples hypotheses formed as RANSAC forms
/// them (edge-screened random triples, Kabsch), leaving out those that agree
/// with the answer (rotation within 10 degrees and the matches' centroid
/// mapped within 3 thresholds of where the answer maps it). Estimated as
/// -ln(share of hypotheses with no extra match), the Poisson zero-count
/// estimate: the mean would be dominated by the near-right hypotheses (a
/// few degrees beyond the exclusion still share many inliers), the share of
/// empty ones moves only by their proportion.
struct ChanceLevel {
  double lambda = 0.0;
  int hypotheses = 0, empty = 0;
};
ChanceLevel chance_support(const MatchedPoints& m, double threshold, unsigned seed, const Rigid& answer) {
  const int n = static_cast<int>(m.size());
  const double threshold2 = threshold * threshold;
  const Eigen::Vector3d centroid = m.source.rowwise().mean();
  const Eigen::Vector3d mapped = answer.rotation * centroid + answer.translation;
  std::mt19937 rng(seed ^ 0x9e3779b9u);
  ChanceLevel level;
  for (int attempt = 0; attempt < 64 * kChanceSamples && level.hypotheses < kChanceSamples; ++attempt) {
    const auto s = draw_triple(rng, n);
    const double tolerance = 2.0 * threshold;
    if (!edge_consistent(m, s[0], s[1], tolerance) || !edge_consistent(m, s[0], s[2], tolerance) ||
        !edge_consistent(m, s[1], s[2], tolerance) || !spread(m, s))
      continue;
    Rigid x;
    if (!fit(m, {s[0], s[1], s[2]}, nullptr, x)) continue;
    const double angle = Eigen::AngleAxisd(x.rotation.transpose() * answer.rotation).angle();
    if (angle < 10.0 * 3.14159265358979323846 / 180.0 &&
        (x.rotation * centroid + x.translation - mapped).norm() < 3.0 * threshold)
      continue;  // agrees with the answer: not a wrong hypothesis
    bool any = false;
    for (Eigen::Index i = 0; i < m.size() && !any; ++i)
      any = i != s[0] && i != s[1] && i != s[2] && squared_residual(m, x, i) <= threshold2;
    ++level.hypotheses;
    if (!any) ++level.empty;
  }
  // No empty hypothesis among them: at most half a one (lambda <= ln(2 K)).
  if (level.hypotheses > 0)
    level.lambda = -std::log(std::max(0.5, static_cast<double>(level.empty)) / level.hypotheses);
  return level;
}

/// The smallest k >= 3 with trials x P(Poisson(mean) >= k) <= kFalseAlarm.
int significant_support(const ChanceLevel& level, double trials) {
  const double mu = level.lambda;
  double pmf = std::exp(-mu), tail = 1.0;  // P(X = k), P(X >= k)
  for (int k = 0; k < 1000000; ++k) {
    if (k >= 3 && trials * tail <= kFalseAlarm) return k;
    tail = std::max(0.0, tail - pmf);
    pmf *= mu / (k + 1);
  }
  return 1000000;
}

/// The diagonal of the box holding the central 98% of the points along each
/// axis (1st to 99th percentile): a few far outliers do not inflate it.
double robust_diagonal(const Eigen::Matrix3Xd& p) {
  const std::size_t n = static_cast<std::size_t>(p.cols());
  if (n == 0) return 0.0;
  const std::size_t lo = n / 100, hi = n - 1 - n / 100;
  std::vector<double> axis(n);
  double squared = 0.0;
  for (int a = 0; a < 3; ++a) {
    for (std::size_t i = 0; i < n; ++i) axis[i] = p(a, static_cast<Eigen::Index>(i));
    std::nth_element(axis.begin(), axis.begin() + static_cast<std::ptrdiff_t>(lo), axis.end());
    const double low = axis[lo];
    std::nth_element(axis.begin(), axis.begin() + static_cast<std::ptrdiff_t>(hi), axis.end());
    const double high = axis[hi];
    squared += (high - low) * (high - low);
  }
  return std::sqrt(squared);
}

std::string fixed(double v, int digits = 3) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, v);
  return buffer;
}

}  // namespace

CoarseAlignment global_coarse_alignment(const PointCloud& source, const PointCloud& target,
                                        const RegistrationOptions& options) {
  if (!(options.global_confidence > 0.0 && options.global_confidence < 1.0))
    throw InvalidInput("register: global_confidence must be in (0, 1), got " +
                       format_number(options.global_confidence));
  CoarseAlignment out;
  // 1. The voxel of the features.
  double voxel = options.voxel_sizes.empty() ? 0.0 : options.voxel_sizes.front();
  if (voxel == 0.0) {
    voxel = std::max(robust_diagonal(source.points), robust_diagonal(target.points)) / 40.0;
    if (!(voxel > 0.0)) {
      out.warnings.push_back(
          "global registration: the clouds have no extent (their points coincide); nothing to match");
      return out;
    }
  }
  out.voxel_size = voxel;
  PointCloud src = voxel_downsample(source, voxel);
  PointCloud tgt = voxel_downsample(target, voxel);
  // 2. Normals: the clouds' own only when both have them (FPFH compares the
  // two clouds' normals, so both must follow one orientation rule); else
  // PCA normals on both, oriented towards each cloud's own centroid (a rule
  // that moves with the cloud).
  if (src.size() < 3 || tgt.size() < 3) {
    out.warnings.push_back("global registration: " + std::to_string(src.size()) + " and " + std::to_string(tgt.size()) +
                           " points after downsampling at voxel " + fixed(voxel) + ": too few for features");
    return out;
  }
  const bool own_normals = src.has_normals() && tgt.has_normals();
  for (PointCloud* c : {&src, &tgt})
    if (!own_normals)
      c->normals = estimate_normals(c->points, options.normal_neighbors, c->points.rowwise().mean(), options.threads,
                                    options.feature_normal_radius);
  // 3. Features.
  const double radius = options.feature_radius > 0.0 ? options.feature_radius : 5.0 * voxel;
  const Features fs = fpfh_features(src, radius, options.threads);
  const Features ft = fpfh_features(tgt, radius, options.threads);
  // 4. Mutual matches, best described first (GNC's pool keeps the head).
  std::vector<Match> matches = mutual_matches(fs, ft, options.threads);
  std::stable_sort(matches.begin(), matches.end(),
                   [](const Match& a, const Match& b) { return a.feature_distance < b.feature_distance; });
  out.matches = matches.size();
  const std::string where = "global registration (voxel " + fixed(voxel) + ", " + std::to_string(src.size()) + " and " +
                            std::to_string(tgt.size()) + " points after downsampling)";
  if (matches.size() < kFewMatches)
    out.warnings.push_back(where + ": only " + std::to_string(matches.size()) + " putative feature matches");
  if (matches.size() < 3) return out;
  MatchedPoints m;
  m.source.resize(3, static_cast<Eigen::Index>(matches.size()));
  m.target.resize(3, m.source.cols());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    m.source.col(static_cast<Eigen::Index>(k)) = src.points.col(matches[k].source);
    m.target.col(static_cast<Eigen::Index>(k)) = tgt.points.col(matches[k].target);
  }
  // 5. The robust fit.
  const double threshold = options.global_inlier_threshold > 0.0 ? options.global_inlier_threshold : 1.5 * voxel;
  const FitOutcome outcome =
      options.global_fit == GlobalFit::ransac ? ransac(m, threshold, options) : gnc_tls(m, threshold, options);
  const char* fit_name = options.global_fit == GlobalFit::ransac ? "RANSAC" : "GNC-TLS";
  out.inliers = outcome.inliers.size();
  out.rotation = outcome.transform.rotation;
  out.translation = outcome.transform.translation;
  if (!outcome.any) {
    out.warnings.push_back(where + ": " + fit_name + " found no 3 consistent matches among " +
                           std::to_string(matches.size()));
    return out;
  }
  // 6. Significance against the chance level.
  const ChanceLevel chance = chance_support(m, threshold, options.seed, outcome.transform);
  const int needed = significant_support(chance, static_cast<double>(options.global_max_iterations));
  const int extra = static_cast<int>(outcome.inliers.size()) - 3;
  out.found = extra >= needed;
  const double ratio = static_cast<double>(outcome.inliers.size()) / static_cast<double>(matches.size());
  if (!out.found) {
    out.warnings.push_back(where + ": " + fit_name + "'s best fit has " + std::to_string(outcome.inliers.size()) +
                           " inliers of " + std::to_string(matches.size()) + " matches; a chance alignment gets " +
                           fixed(chance.lambda) + " besides its 3 (Poisson mean, from " + std::to_string(chance.empty) +
                           " of " + std::to_string(chance.hypotheses) + " wrong hypotheses with none), so " +
                           std::to_string(needed + 3) + " are needed: no significant alignment");
    return out;
  }
  if (extra < 2 * needed)
    out.warnings.push_back(where + ": weak support: " + std::to_string(outcome.inliers.size()) + " inliers where " +
                           std::to_string(needed + 3) + " are needed to rule out chance");
  if (ratio < kLowInlierRatio)
    out.warnings.push_back(where + ": low inlier ratio " + fixed(ratio) + " (" +
                           std::to_string(outcome.inliers.size()) + " of " + std::to_string(matches.size()) +
                           " feature matches)");
  if (!outcome.converged) {
    if (options.global_fit == GlobalFit::ransac)
      out.warnings.push_back(where + ": RANSAC used its whole budget of " +
                             std::to_string(options.global_max_iterations) + " samples before confidence " +
                             fixed(options.global_confidence) + " (inlier ratio " + fixed(ratio) + ")");
    else
      out.warnings.push_back(where + ": GNC-TLS weights did not settle in " + std::to_string(kGncMaxIterations) +
                             " steps");
  }
  return out;
}

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
