#include "rotkit/data/synthetic.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/random.h"
#include "rotkit/core/so3.h"
#include "rotkit/core/types.h"
#include "rotkit/data/number_table.h"
#include "rotkit/data/pose_graph.h"
#include "rotkit/data/rotation_writer.h"
#include "rotkit/data/text_source.h"

namespace rotkit {
namespace data {

NoiseModel parse_noise_model(const std::string& name) {
  if (name == "gaussian") return NoiseModel::gaussian;
  if (name == "vmf") return NoiseModel::vmf;
  if (name == "bounded") return NoiseModel::bounded;
  throw InvalidInput("unknown noise model " + quote_for_message(name) + " (expected gaussian, vmf or bounded)");
}
const char* to_string(NoiseModel model) {
  switch (model) {
    case NoiseModel::gaussian: return "gaussian";
    case NoiseModel::vmf: return "vmf";
    case NoiseModel::bounded: return "bounded";
  }
  return "?";
}
PointLayout parse_point_layout(const std::string& name) {
  if (name == "general") return PointLayout::general;
  if (name == "collinear") return PointLayout::collinear;
  if (name == "coplanar") return PointLayout::coplanar;
  throw InvalidInput("unknown point layout " + quote_for_message(name) + " (expected general, collinear or coplanar)");
}
const char* to_string(PointLayout layout) {
  switch (layout) {
    case PointLayout::general: return "general";
    case PointLayout::collinear: return "collinear";
    case PointLayout::coplanar: return "coplanar";
  }
  return "?";
}

namespace {

constexpr double kMaxPointNoiseSigma = 1e300;

void check_fraction(double f) {
  if (!(f >= 0 && f <= 1)) throw InvalidInput("outlier fraction must be in [0, 1], found " + format_number(f));
}
void check_noise(double v, const char* what) {
  if (!(v >= 0) || !std::isfinite(v)) {
    throw InvalidInput(std::string(what) + " must be finite and >= 0, found " + format_number(v));
  }
}
void check_count(std::size_t n, const char* what) {
  if (n == 0) throw InvalidInput(std::string(what) + " must be at least 1");
  if (n > kMaxGeneratedCount) {
    throw InvalidInput(std::string(what) + " " + std::to_string(n) + " is beyond the generators' limit of " +
                       std::to_string(kMaxGeneratedCount));
  }
}

// The noise scale in radians of noise_deg * scale degrees. The product in
// the order of earlier versions (same seeded output), unless noise_deg *
// scale overflows (noise_deg near DBL_MAX, scale up to 2): then the degrees
// are converted first, which cannot overflow.
double noise_rad(double noise_deg, double scale) {
  const double deg = noise_deg * scale;
  return std::isfinite(deg) ? deg * kRadiansPerDegree : noise_deg * kRadiansPerDegree * scale;
}

// Which of n items are outliers: round(f n) distinct positions, by the first
// k steps of a Fisher-Yates shuffle (written out: std::shuffle's algorithm
// is not specified across standard libraries). The permutation is kept
// sparse (only the displaced entries), so memory is O(k), not O(n).
std::vector<bool> choose_outliers(std::size_t n, double fraction, std::mt19937_64& rng) {
  check_fraction(fraction);
  const std::size_t k = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n)));
  std::unordered_map<std::size_t, std::size_t> displaced;
  auto at = [&](std::size_t i) {
    const auto it = displaced.find(i);
    return it == displaced.end() ? i : it->second;
  };
  std::vector<bool> out(n, false);
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t j = i + static_cast<std::size_t>(rng() % (n - i));
    const std::size_t vi = at(i), vj = at(j);
    displaced[i] = vj;
    displaced[j] = vi;
    out[vj] = true;
  }
  return out;
}

// Wood (1994) for the von Mises-Fisher distribution on S^{p-1}, p = 4, mean
// direction e_w = (1, 0, 0, 0): returns the w component; the rest is a
// uniform direction scaled by sqrt(1 - w^2).
Eigen::Quaterniond vmf_about_identity(double kappa, std::mt19937_64& rng) {
  const double p1 = 3.0;  // p - 1
  // b = (-2k + sqrt(4k^2 + (p-1)^2)) / (p-1), in the cancellation-free form.
  const double b = p1 / (2.0 * kappa + std::sqrt(4.0 * kappa * kappa + p1 * p1));
  const double x0 = (1.0 - b) / (1.0 + b);
  const double c = kappa * x0 + p1 * std::log(1.0 - x0 * x0);
  std::gamma_distribution<double> gamma(1.5, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  double w = 1.0;
  for (int attempt = 0; attempt < 100000; ++attempt) {
    const double g1 = gamma(rng), g2 = gamma(rng);
    const double z = g1 / (g1 + g2);  // Beta(3/2, 3/2)
    w = (1.0 - (1.0 + b) * z) / (1.0 - (1.0 - b) * z);
    const double u = uniform(rng);
    if (kappa * w + p1 * std::log(1.0 - x0 * w) - c >= std::log(u)) break;
  }
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  } while (v.squaredNorm() < 1e-24);
  v = v.normalized() * std::sqrt(std::max(0.0, 1.0 - w * w));
  return Eigen::Quaterniond(w, v.x(), v.y(), v.z()).normalized();
}

// Above this concentration the von Mises-Fisher distribution on S^3 is the
// Gaussian model: near the mean, exp(kappa cos(phi)) ~ exp(-kappa phi^2 / 2)
// and the volume factor (sin(phi)/phi)^2 = 1 - O(phi^2), so the tangent
// vector v = phi u is N(0, I/kappa) up to O(1/kappa) = 1e-8 relative, and the
// rotation vector e = 2 v is N(0, sigma^2 I) for kappa = 4 / sigma^2 (sigma
// below 2e-4 rad = 0.011 deg). Wood's w = 1 - O(1/kappa) loses those digits in
// 1 - w, and kappa = 4 / sigma^2 overflows to inf (NaN) for sigma < 1e-154.
constexpr double kVmfGaussianKappa = 1e8;

// The noise models of synthetic.h. Gaussian and bounded are core's
// perturb_gaussian / perturb_bounded (random.h): a unit quaternion for any
// finite sigma.
Eigen::Quaterniond perturb(const Eigen::Quaterniond& q, NoiseModel model, double sigma_rad, std::mt19937_64& rng) {
  if (sigma_rad == 0) return canonical(q);
  switch (model) {
    case NoiseModel::gaussian:
      return perturb_gaussian(q, sigma_rad, rng);
    case NoiseModel::bounded:
      return perturb_bounded(q, sigma_rad, rng);
    case NoiseModel::vmf: {
      // kappa = 4 / sigma^2: 0 (uniform on S^3, Wood's method handles it) once sigma^2 overflows.
      const double kappa = 4.0 / (sigma_rad * sigma_rad);
      if (kappa > kVmfGaussianKappa) return perturb_gaussian(q, sigma_rad, rng);
      return canonical(Eigen::Quaterniond(q * vmf_about_identity(kappa, rng)));
    }
  }
  return q;
}

Eigen::Vector3d uniform_in_cube(double half, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-half, half);
  const double x = u(rng), y = u(rng), z = u(rng);
  return Eigen::Vector3d(x, y, z);
}

Eigen::Vector3d uniform_direction(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    const double x = normal(rng), y = normal(rng), z = normal(rng);
    v = Eigen::Vector3d(x, y, z);
  } while (v.squaredNorm() < 1e-24);
  return v.normalized();
}

std::string q_wxyz(const Eigen::Quaterniond& q, char sep) {
  return format_exact(q.w()) + sep + format_exact(q.x()) + sep + format_exact(q.y()) + sep + format_exact(q.z());
}

void write_outlier_rows(std::ostream& truth, const std::vector<bool>& outlier) {
  truth << "outlier_rows";
  for (std::size_t i = 0; i < outlier.size(); ++i) {
    if (outlier[i]) truth << ' ' << i;
  }
  truth << '\n';
}

}  // namespace

Eigen::Quaterniond generate_orientations(
    const OrientationSetOptions& o,
    const std::function<void(std::size_t, const Eigen::Quaterniond&, double, bool)>& sample) {
  check_count(o.count, "count");
  check_noise(o.noise_deg, "noise_deg");
  std::mt19937_64 rng(o.seed);
  const Eigen::Quaterniond truth = uniform_rotation(rng);
  const std::vector<bool> outlier = choose_outliers(o.count, o.outlier_fraction, rng);
  std::uniform_real_distribution<double> scale(0.5, 2.0);
  for (std::size_t i = 0; i < o.count; ++i) {
    const double s = o.weights ? scale(rng) : 1.0;
    const Eigen::Quaterniond q =
        outlier[i] ? uniform_rotation(rng) : perturb(truth, o.noise, noise_rad(o.noise_deg, s), rng);
    sample(i, q, 1.0 / (s * s), outlier[i]);
  }
  return truth;
}

OrientationSet generate_orientations(const OrientationSetOptions& o) {
  check_count(o.count, "count");  // before reserving
  OrientationSet set;
  set.samples.reserve(o.count);
  set.weights.reserve(o.count);
  set.outlier.reserve(o.count);
  set.truth = generate_orientations(o, [&](std::size_t, const Eigen::Quaterniond& q, double w, bool out) {
    set.samples.push_back(q);
    set.weights.push_back(w);
    set.outlier.push_back(out);
  });
  return set;
}

PointPairSet generate_point_pairs(const PointPairOptions& o) {
  check_count(o.count, "count");
  check_noise(o.noise_sigma, "noise_sigma");
  // |N(0,1)| draws stay below 13 (Marsaglia's polar method: sqrt(-2 ln s)
  // for s >= 2^-106), so a coordinate of |r p + t| <= 3 plus 13 sigma is finite.
  if (o.noise_sigma > kMaxPointNoiseSigma) {
    throw InvalidInput("noise_sigma " + format_number(o.noise_sigma) + " is beyond " +
                       format_number(kMaxPointNoiseSigma) + ": the noisy targets would overflow to inf");
  }
  std::mt19937_64 rng(o.seed);
  PointPairSet set;
  set.rotation = uniform_rotation(rng);
  set.translation = o.translation ? uniform_in_cube(1.0, rng) : Eigen::Vector3d::Zero();
  set.outlier = choose_outliers(o.count, o.outlier_fraction, rng);
  const Eigen::Vector3d origin = uniform_in_cube(0.2, rng);
  const Eigen::Vector3d d1 = uniform_direction(rng);
  const Eigen::Vector3d d2 = d1.cross(uniform_direction(rng)).normalized();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  set.source.resize(3, static_cast<Eigen::Index>(o.count));
  set.target.resize(3, static_cast<Eigen::Index>(o.count));
  const Eigen::Matrix3d r = matrix_from_quat(set.rotation);
  for (std::size_t i = 0; i < o.count; ++i) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    switch (o.layout) {
      case PointLayout::general: p = uniform_in_cube(1.0, rng); break;
      case PointLayout::collinear: p = origin + u(rng) * d1; break;
      case PointLayout::coplanar: {
        const double a = u(rng), b = u(rng);
        p = origin + a * d1 + b * d2;
        break;
      }
    }
    const auto k = static_cast<Eigen::Index>(i);
    set.source.col(k) = p;
    if (set.outlier[i]) {
      set.target.col(k) = uniform_in_cube(2.0, rng) + set.translation;
    } else {
      const double nx = noise(rng), ny = noise(rng), nz = noise(rng);
      set.target.col(k) = r * p + set.translation + o.noise_sigma * Eigen::Vector3d(nx, ny, nz);
    }
  }
  return set;
}

VectorObservationSet generate_vector_observations(const VectorObservationOptions& o) {
  check_count(o.count, "count");
  if (o.sensor_sigmas_deg.empty()) throw InvalidInput("at least one sensor sigma is needed");
  for (double s : o.sensor_sigmas_deg) {
    check_noise(s, "sensor sigma");
    // The data file's weight is 1 / sigma^2 (rad^-2): it must be finite.
    if (s > 0 && !std::isfinite(1.0 / (noise_rad(s, 1.0) * noise_rad(s, 1.0)))) {
      throw InvalidInput("sensor sigma " + format_number(s) +
                         " deg is so small that its weight 1/sigma^2 overflows (use 0 for noise-free)");
    }
  }
  std::mt19937_64 rng(o.seed);
  VectorObservationSet set;
  set.rotation = uniform_rotation(rng);
  set.outlier = choose_outliers(o.count, o.outlier_fraction, rng);
  const Eigen::Matrix3d r = matrix_from_quat(set.rotation);
  std::normal_distribution<double> normal(0.0, 1.0);
  set.body.resize(3, static_cast<Eigen::Index>(o.count));
  set.reference.resize(3, static_cast<Eigen::Index>(o.count));
  for (std::size_t i = 0; i < o.count; ++i) {
    const int sensor = static_cast<int>(i % o.sensor_sigmas_deg.size());
    const double sigma = o.sensor_sigmas_deg[static_cast<std::size_t>(sensor)] * kRadiansPerDegree;
    const Eigen::Vector3d ref = uniform_direction(rng);
    Eigen::Vector3d b = r.transpose() * ref;
    if (set.outlier[i]) {
      b = uniform_direction(rng);
    } else {
      // Two axes orthogonal to b; noise in that plane (QUEST's model).
      const Eigen::Vector3d e1 = b.unitOrthogonal();
      const Eigen::Vector3d e2 = b.cross(e1);
      const double n1 = normal(rng), n2 = normal(rng);
      const Eigen::Vector3d noisy = b + sigma * (n1 * e1 + n2 * e2);
      // A huge sigma makes |noisy|^2 overflow: normalize by the scaled norm then.
      b = std::isfinite(noisy.squaredNorm()) ? noisy.normalized() : noisy.stableNormalized();
    }
    const auto k = static_cast<Eigen::Index>(i);
    set.body.col(k) = b;
    set.reference.col(k) = ref;
    set.sensor.push_back(sensor);
    set.sigma_rad.push_back(sigma);
  }
  return set;
}

GraphTopology parse_graph_topology(const std::string& name) {
  if (name == "random") return GraphTopology::random;
  if (name == "erdos-renyi") return GraphTopology::erdos_renyi;
  if (name == "cycle") return GraphTopology::cycle;
  throw InvalidInput("unknown graph topology " + quote_for_message(name) + " (expected random, erdos-renyi or cycle)");
}
const char* to_string(GraphTopology topology) {
  switch (topology) {
    case GraphTopology::random: return "random";
    case GraphTopology::erdos_renyi: return "erdos-renyi";
    case GraphTopology::cycle: return "cycle";
  }
  return "?";
}
OutlierModel parse_outlier_model(const std::string& name) {
  if (name == "uniform") return OutlierModel::uniform;
  if (name == "adversarial") return OutlierModel::adversarial;
  throw InvalidInput("unknown outlier model " + quote_for_message(name) + " (expected uniform or adversarial)");
}
const char* to_string(OutlierModel model) {
  switch (model) {
    case OutlierModel::uniform: return "uniform";
    case OutlierModel::adversarial: return "adversarial";
  }
  return "?";
}

namespace {

using IndexPair = std::pair<std::size_t, std::size_t>;  // view indices, first < second

// A set of unordered pairs of n <= 1e9 views, keyed by i * n + j (< 1e18).
class PairSet {
 public:
  explicit PairSet(std::size_t n) : n_(n) {}
  bool insert(std::size_t i, std::size_t j) {
    if (i > j) std::swap(i, j);
    return keys_.insert(static_cast<std::uint64_t>(i) * n_ + j).second;
  }
  bool contains(std::size_t i, std::size_t j) const {
    if (i > j) std::swap(i, j);
    return keys_.count(static_cast<std::uint64_t>(i) * n_ + j) > 0;
  }
  void reserve(std::size_t m) { keys_.reserve(m); }
  std::size_t size() const { return keys_.size(); }

 private:
  std::uint64_t n_;
  std::unordered_set<std::uint64_t> keys_;
};

// Adds `count` distinct uniformly random pairs not in `used` (which gets
// them) to `pairs`. Rejection while the pairs taken stay under half of all
// (at most 2 draws per pair expected); beyond, selection sampling over the
// free pairs in order (Knuth, TAOCP vol. 2, Algorithm S), which visits all
// n(n-1)/2 pairs, i.e. O(m) since m is then at least a quarter of them.
void add_random_pairs(std::size_t n, std::size_t count, PairSet& used, std::vector<IndexPair>& pairs,
                      std::mt19937_64& rng) {
  const std::size_t all = n * (n - 1) / 2;
  if (used.size() + count <= all / 2) {
    used.reserve(used.size() + count);
    std::size_t added = 0;
    while (added < count) {
      std::size_t a = static_cast<std::size_t>(rng() % n), b = static_cast<std::size_t>(rng() % n);
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      if (!used.insert(a, b)) continue;
      pairs.emplace_back(a, b);
      ++added;
    }
    return;
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t free_left = all - used.size(), need = count;
  std::vector<IndexPair> chosen;
  chosen.reserve(count);
  for (std::size_t i = 0; i < n && need > 0; ++i) {
    for (std::size_t j = i + 1; j < n && need > 0; ++j) {
      if (used.contains(i, j)) continue;
      // Take this free pair with probability need / free_left.
      if (static_cast<double>(free_left) * u(rng) < static_cast<double>(need)) {
        chosen.emplace_back(i, j);
        --need;
      }
      --free_left;
    }
  }
  for (const IndexPair& p : chosen) {
    used.insert(p.first, p.second);
    pairs.push_back(p);
  }
}

// G(n, p) by geometric skips over the pairs (j, i), i > j, in order:
// Batagelj and Brandes, "Efficient generation of large random networks",
// Phys. Rev. E 71 (2005), algorithm G(n, p). O(n + m).
void erdos_renyi_pairs(std::size_t n, double p, std::vector<IndexPair>& pairs, std::mt19937_64& rng) {
  if (!(p > 0)) return;
  if (p >= 1) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) pairs.emplace_back(i, j);
    return;
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double log_q = std::log1p(-p);
  const double all = static_cast<double>(n) * static_cast<double>(n - 1) / 2;
  // i: the row (the later view), j: the column (j < i), as in the paper (v, w).
  std::size_t i = 1;
  long double j = -1;
  while (i < n) {
    const double skip = std::floor(std::log1p(-u(rng)) / log_q);
    if (!(skip < all)) break;  // beyond every remaining pair (or inf)
    j += 1 + static_cast<long double>(skip);
    while (j >= static_cast<long double>(i) && i < n) {
      j -= static_cast<long double>(i);
      ++i;
    }
    if (i < n) pairs.emplace_back(static_cast<std::size_t>(j), i);
  }
}

// Number of connected components by union-find (path halving, union by size).
std::size_t count_components(std::size_t n, const std::vector<IndexPair>& pairs) {
  std::vector<std::size_t> parent(n), size(n, 1);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto find = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::size_t components = n;
  for (const IndexPair& e : pairs) {
    std::size_t a = find(e.first), b = find(e.second);
    if (a == b) continue;
    if (size[a] < size[b]) std::swap(a, b);
    parent[b] = a;
    size[a] += size[b];
    --components;
  }
  return components;
}

std::vector<ViewId> view_ids(const RotationGraphOptions& o) {
  if (o.id_stride == 0) throw InvalidInput("the id stride must not be 0 (views need distinct ids)");
  std::vector<ViewId> ids(o.nodes);
  // The last id decides overflow: the ids are monotone in k.
  std::int64_t last = 0;
  if (__builtin_mul_overflow(o.id_stride, static_cast<std::int64_t>(o.nodes - 1), &last) ||
      __builtin_add_overflow(o.id_offset, last, &last)) {
    throw InvalidInput("ids " + std::to_string(o.id_offset) + " + " + std::to_string(o.id_stride) + " k for k < " +
                       std::to_string(o.nodes) + " do not fit in a 64-bit integer");
  }
  for (std::size_t k = 0; k < o.nodes; ++k) ids[k] = o.id_offset + o.id_stride * static_cast<std::int64_t>(k);
  return ids;
}

// The per-axis standard deviation of the noise e (rad), for the information.
double noise_axis_sigma(const RotationGraphOptions& o) {
  const double s = noise_rad(o.noise_deg, 1.0);
  return o.noise == NoiseModel::bounded ? s / 3.0 : s;
}

}  // namespace

RotationGraph generate_rotation_graph(const RotationGraphOptions& o) {
  const std::size_t n = o.nodes;
  if (n < 2) throw InvalidInput("a rotation graph needs at least 2 nodes");
  check_count(n, "nodes");
  check_noise(o.noise_deg, "noise_deg");
  check_fraction(o.outlier_fraction);
  const std::vector<ViewId> ids = view_ids(o);
  const std::size_t all_pairs = n * (n - 1) / 2;  // n <= 1e9: no overflow
  const std::size_t default_edges = std::min(2 * n, all_pairs);
  std::size_t m_wanted = 0;  // exact edge count where the topology fixes it
  switch (o.topology) {
    case GraphTopology::random:
      m_wanted = o.edges == 0 ? default_edges : o.edges;
      if (m_wanted < n - 1 || m_wanted > all_pairs) {
        throw InvalidInput("a random graph of " + std::to_string(n) + " nodes has between " + std::to_string(n - 1) +
                           " (a spanning tree) and " + std::to_string(all_pairs) + " edges, not " +
                           std::to_string(m_wanted));
      }
      break;
    case GraphTopology::erdos_renyi:
      if (std::isnan(o.edge_probability)) {
        m_wanted = o.edges == 0 ? default_edges : o.edges;
        if (m_wanted > all_pairs) {
          throw InvalidInput("G(n, M) with n = " + std::to_string(n) + " has at most " + std::to_string(all_pairs) +
                             " edges, not " + std::to_string(m_wanted));
        }
      } else {
        if (!(o.edge_probability >= 0 && o.edge_probability <= 1)) {
          throw InvalidInput("the edge probability must be in [0, 1], found " + format_number(o.edge_probability));
        }
        if (o.edges != 0) throw InvalidInput("G(n, p) takes an edge probability or an edge count, not both");
        if (o.edge_probability * static_cast<double>(all_pairs) > static_cast<double>(kMaxGeneratedCount)) {
          throw InvalidInput("G(n, p) with n = " + std::to_string(n) + " and p = " + format_number(o.edge_probability) +
                             " has about " + format_number(o.edge_probability * static_cast<double>(all_pairs)) +
                             " edges, beyond the generators' limit of " + std::to_string(kMaxGeneratedCount));
        }
      }
      break;
    case GraphTopology::cycle:
      if (n < 3) throw InvalidInput("a cycle needs at least 3 nodes");
      if (o.chords > all_pairs - n) {
        throw InvalidInput("a cycle of " + std::to_string(n) + " nodes has room for " + std::to_string(all_pairs - n) +
                           " chords, not " + std::to_string(o.chords));
      }
      m_wanted = n + o.chords;
      break;
  }
  if (m_wanted > kMaxGeneratedCount) check_count(m_wanted, "edges");

  std::mt19937_64 rng(o.seed);
  RotationGraph g;
  g.graph.source = std::string("rotkit generate graph (") + to_string(o.topology) + ", seed " + std::to_string(o.seed) + ")";
  g.graph.views = ids;
  const std::size_t lowest = o.id_stride > 0 ? 0 : n - 1;
  std::vector<Eigen::Quaterniond> truth(n);
  for (std::size_t k = 0; k < n; ++k) truth[k] = k == lowest ? Eigen::Quaterniond::Identity() : uniform_rotation(rng);

  std::vector<IndexPair> pairs;
  // G(n, p): the mean plus 6 standard deviations, so that it rarely grows.
  const double mean_edges = std::isnan(o.edge_probability) ? 0.0 : o.edge_probability * static_cast<double>(all_pairs);
  pairs.reserve(o.topology == GraphTopology::erdos_renyi && m_wanted == 0
                    ? static_cast<std::size_t>(mean_edges + 6 * std::sqrt(mean_edges) + 16)
                    : m_wanted);
  switch (o.topology) {
    case GraphTopology::random: {
      PairSet used(n);
      used.reserve(m_wanted);
      for (std::size_t k = 1; k < n; ++k) {
        const std::size_t parent = static_cast<std::size_t>(rng() % k);
        pairs.emplace_back(parent, k);
        used.insert(parent, k);
      }
      add_random_pairs(n, m_wanted - (n - 1), used, pairs, rng);
      break;
    }
    case GraphTopology::erdos_renyi:
      if (std::isnan(o.edge_probability)) {
        PairSet used(n);
        add_random_pairs(n, m_wanted, used, pairs, rng);
      } else {
        erdos_renyi_pairs(n, o.edge_probability, pairs, rng);
      }
      break;
    case GraphTopology::cycle: {
      PairSet used(n);
      used.reserve(m_wanted);
      for (std::size_t k = 0; k + 1 < n; ++k) {
        pairs.emplace_back(k, k + 1);
        used.insert(k, k + 1);
      }
      pairs.emplace_back(n - 1, 0);  // the closing edge, n-1 -> 0
      used.insert(n - 1, 0);
      add_random_pairs(n, o.chords, used, pairs, rng);
      break;
    }
  }
  const std::size_t m = pairs.size();
  if (m == 0) throw InvalidInput("the graph has no edges (G(n, p) drew none: raise p or n)");
  g.components = count_components(n, pairs);
  g.outlier = choose_outliers(m, o.outlier_fraction, rng);
  std::vector<Eigen::Quaterniond> wrong;  // the adversarial assignment W
  if (o.outliers == OutlierModel::adversarial && o.outlier_fraction > 0) {
    wrong.resize(n);
    for (auto& w : wrong) w = uniform_rotation(rng);
  }
  const double sigma = noise_rad(o.noise_deg, 1.0);
  const double s = std::min(std::max(noise_axis_sigma(o), 1e-6), 1e6);
  const Eigen::Matrix3d information = Eigen::Matrix3d::Identity() / (s * s);
  g.graph.edges.resize(m);
  for (std::size_t e = 0; e < m; ++e) {
    const auto [i, j] = pairs[e];
    RelativeRotation& edge = g.graph.edges[e];
    edge.from = ids[i];
    edge.to = ids[j];
    edge.information = information;
    if (!g.outlier[e]) {
      edge.rotation = perturb(between(truth[i], truth[j]), o.noise, sigma, rng);
    } else if (o.outliers == OutlierModel::uniform) {
      edge.rotation = uniform_rotation(rng);
    } else {
      edge.rotation = perturb(between(wrong[i], wrong[j]), o.noise, sigma, rng);
    }
  }
  g.truth.resize(n);
  for (std::size_t k = 0; k < n; ++k) g.truth[k] = ViewRotation{ids[k], truth[k]};
  return g;
}

namespace {
void write_orientation_truth(std::ostream& truth, const OrientationSetOptions& o, const Eigen::Quaterniond& q,
                             const std::vector<bool>& outlier) {
  truth << "# rotkit generate orientations: ground truth\n"
        << "rotation_wxyz " << q_wxyz(q, ' ') << "\n"
        << "count " << o.count << "\nnoise " << to_string(o.noise) << "\nnoise_deg " << format_exact(o.noise_deg)
        << "\noutlier_fraction " << format_exact(o.outlier_fraction) << "\nweights " << (o.weights ? 1 : 0)
        << "\nseed " << o.seed << "\n";
  write_outlier_rows(truth, outlier);
}
void write_orientation_header(std::ostream& data, const OrientationSetOptions& o) {
  data << "# rotkit generate orientations: w,x,y,z" << (o.weights ? ",weight" : "") << " (sensor -> world), seed "
       << o.seed << "\n";
}
void write_orientation_row(std::ostream& data, const OrientationSetOptions& o, const Eigen::Quaterniond& q,
                           double weight, std::string& line) {
  line = q_wxyz(q, ',');
  if (o.weights) line += ',' + format_exact(weight);
  line += '\n';
  data << line;
}
}  // namespace

void write_orientations(std::ostream& data, std::ostream& truth, const OrientationSetOptions& o,
                        const OrientationSet& set) {
  write_orientation_header(data, o);
  std::string line;
  for (std::size_t i = 0; i < set.samples.size(); ++i) write_orientation_row(data, o, set.samples[i], set.weights[i], line);
  write_orientation_truth(truth, o, set.truth, set.outlier);
}

void write_orientations(std::ostream& data, std::ostream& truth, const OrientationSetOptions& o) {
  write_orientation_header(data, o);
  std::string line;
  std::vector<bool> outlier;
  outlier.reserve(o.count);
  const Eigen::Quaterniond q = generate_orientations(o, [&](std::size_t, const Eigen::Quaterniond& s, double w, bool out) {
    write_orientation_row(data, o, s, w, line);
    outlier.push_back(out);
  });
  write_orientation_truth(truth, o, q, outlier);
}

void write_point_pairs(std::ostream& data, std::ostream& truth, const PointPairOptions& o, const PointPairSet& set) {
  data << "# rotkit generate points: x,y,z,x',y',z' with target = R * source + t, seed " << o.seed << "\n";
  std::string line;
  for (Eigen::Index k = 0; k < set.source.cols(); ++k) {
    line.clear();
    for (int r = 0; r < 3; ++r) line += format_exact(set.source(r, k)) + ',';
    for (int r = 0; r < 3; ++r) line += format_exact(set.target(r, k)) + (r < 2 ? "," : "\n");
    data << line;
  }
  truth << "# rotkit generate points: ground truth, target = R * source + t\n"
        << "rotation_wxyz " << q_wxyz(set.rotation, ' ') << "\n"
        << "translation " << format_exact(set.translation.x()) << ' ' << format_exact(set.translation.y()) << ' '
        << format_exact(set.translation.z()) << "\n"
        << "count " << o.count << "\nlayout " << to_string(o.layout) << "\nnoise_sigma " << format_exact(o.noise_sigma)
        << "\noutlier_fraction " << format_exact(o.outlier_fraction) << "\nseed " << o.seed << "\n";
  write_outlier_rows(truth, set.outlier);
}

void write_vector_observations(std::ostream& data, std::ostream& truth, const VectorObservationOptions& o,
                               const VectorObservationSet& set) {
  data << "# rotkit generate vectors: x,y,z (body),x',y',z' (reference) with reference = R * body, weight = "
          "1/sigma^2 (rad^-2), seed "
       << o.seed << "\n";
  std::string line;
  for (Eigen::Index k = 0; k < set.body.cols(); ++k) {
    line.clear();
    for (int r = 0; r < 3; ++r) line += format_exact(set.body(r, k)) + ',';
    for (int r = 0; r < 3; ++r) line += format_exact(set.reference(r, k)) + ',';
    const double s = set.sigma_rad[static_cast<std::size_t>(k)];
    line += format_exact(s > 0 ? 1.0 / (s * s) : 1.0) + '\n';
    data << line;
  }
  truth << "# rotkit generate vectors: ground truth, reference = R * body\n"
        << "rotation_wxyz " << q_wxyz(set.rotation, ' ') << "\n"
        << "count " << o.count << "\nsensor_sigma_deg";
  for (double s : o.sensor_sigmas_deg) truth << ' ' << format_exact(s);
  truth << "\noutlier_fraction " << format_exact(o.outlier_fraction) << "\nseed " << o.seed << "\n";
  write_outlier_rows(truth, set.outlier);
}

void write_rotation_graph(std::ostream& data, std::ostream& truth, const RotationGraphOptions& o,
                          const RotationGraph& g) {
  data << "# rotkit generate graph: g2o, " << to_string(o.topology) << ", R_ij = R_i^T R_j, vertex estimates "
       << "identity, zero translation, seed " << o.seed << "\n";
  write_view_graph(data, g.graph, "g2o");
  truth << "# rotkit generate graph: ground truth, vertex id w x y z (body -> world), the lowest id the identity\n"
        << "topology " << to_string(o.topology) << "\nnodes " << g.graph.views.size() << "\nedges "
        << g.graph.edges.size() << "\ncomponents " << g.components << "\n";
  if (o.topology == GraphTopology::erdos_renyi && !std::isnan(o.edge_probability)) {
    truth << "edge_probability " << format_exact(o.edge_probability) << "\n";
  }
  if (o.topology == GraphTopology::cycle) truth << "chords " << o.chords << "\n";
  truth << "noise " << to_string(o.noise) << "\nnoise_deg " << format_exact(o.noise_deg) << "\noutlier_fraction "
        << format_exact(o.outlier_fraction) << "\noutliers " << to_string(o.outliers) << "\nid_offset " << o.id_offset
        << "\nid_stride " << o.id_stride << "\nseed " << o.seed << "\n";
  std::string line;
  for (const ViewRotation& v : g.truth) {
    line = "vertex " + std::to_string(v.id) + ' ' + q_wxyz(canonical(v.rotation), ' ') + '\n';
    truth << line;
  }
  truth << "outlier_edges";
  for (std::size_t e = 0; e < g.graph.edges.size(); ++e) {
    if (g.outlier[e]) truth << ' ' << g.graph.edges[e].from << ' ' << g.graph.edges[e].to;
  }
  truth << '\n';
}

const std::vector<double>& GroundTruth::get(const std::string& key) const {
  for (const auto& e : entries) {
    if (e.key == key) return e.values;
  }
  throw InvalidInput("the truth file has no '" + key + "' line");
}

std::vector<std::vector<double>> GroundTruth::all(const std::string& key) const {
  std::vector<std::vector<double>> out;
  for (const auto& e : entries) {
    if (e.key == key) out.push_back(e.values);
  }
  return out;
}

GroundTruth read_ground_truth(const std::string& path) {
  auto lines = TextLineReader::open(path);
  GroundTruth truth;
  std::string text;
  while (lines->next_line(text)) {
    auto t = split_whitespace(text);
    if (t.empty() || t[0][0] == '#') continue;
    GroundTruth::Entry e;
    e.key = t[0];
    e.words.assign(t.begin() + 1, t.end());
    for (const auto& w : e.words) {
      double v;
      e.values.push_back(parse_number(w, &v) ? v : std::numeric_limits<double>::quiet_NaN());
    }
    truth.entries.push_back(std::move(e));
  }
  return truth;
}

}  // namespace data
}  // namespace rotkit
