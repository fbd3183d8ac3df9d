#include "rotkit/core/types.h"
#include "rotkit/bench/sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

#include <Eigen/Geometry>
#include <opengv/point_cloud/PointCloudAdapter.hpp>
#include <opengv/point_cloud/methods.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/relative_pose/methods.hpp>

#include "rotkit/average/mean.h"
#include "rotkit/average/methods.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/random.h"
#include "rotkit/core/so3.h"
#include "rotkit/data/synthetic.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/ransac.h"
#include "rotkit/estimate/refine.h"
#include "rotkit/estimate/solvers.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace bench {

namespace {


// SplitMix64 (Steele, Lea, Flood 2014): decorrelates the per-trial seeds.
std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint64_t trial_seed(const Cell& cell, int trial) {
  return mix_seed(cell.seed * 0x100000001B3ull + static_cast<std::uint64_t>(trial));
}

// Multivariate Student t tangent vector: sigma z / sqrt(u / nu), u ~ chi^2_nu.
template <typename Rng>
Eigen::Vector3d student_tangent(double sigma_rad, double dof, Rng& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::chi_squared_distribution<double> chi2(dof);
  const Eigen::Vector3d z(normal(rng), normal(rng), normal(rng));
  return sigma_rad * z / std::sqrt(chi2(rng) / dof);
}

// Heavy-tailed orientation set (not in rotkit::data): truth uniform, the
// outliers uniform rotations at random positions, like generate_orientations.
data::OrientationSet heavy_orientations(std::size_t n, double sigma_rad, double outlier_fraction, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  data::OrientationSet set;
  set.truth = uniform_rotation(rng);
  const std::size_t outliers = static_cast<std::size_t>(std::llround(outlier_fraction * static_cast<double>(n)));
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  set.outlier.assign(n, false);
  for (std::size_t k = 0; k < outliers && k < n; ++k) set.outlier[order[k]] = true;
  set.samples.resize(n);
  set.weights.assign(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    set.samples[i] = set.outlier[i] ? uniform_rotation(rng)
                                    : canonical(Eigen::Quaterniond(
                                          set.truth * so3::exp_quat(student_tangent(sigma_rad, kStudentDof, rng))));
  }
  return set;
}

Eigen::Matrix3Xd inlier_columns(const Eigen::Matrix3Xd& m, const std::vector<bool>& outlier) {
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < m.cols(); ++i) {
    if (outlier.empty() || !outlier[static_cast<std::size_t>(i)]) keep.push_back(i);
  }
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = m.col(keep[k]);
  return out;
}

Eigen::Quaterniond quat_of(const Eigen::Matrix3d& r) { return canonical(Eigen::Quaterniond(so3::quat_from_matrix(r))); }

// The robust loss scale used by the benchmark for the robust means: twice the
// RMS residual sqrt(3) sigma of an inlier (sigma known to the benchmark).
double robust_scale_rad(const Problem& p) { return std::min(2.0 * std::sqrt(3.0) * p.sigma_rad, 3.14159265358979); }

constexpr const char* kMeanTimed =
    "the whole call as `rotkit average` makes it: the rotation and its diagnostics (residuals, scatter and "
    "covariance, uniqueness ball; robust means: weights and outlier list)";

// A mean of the registry, with the benchmark's robust scale for the robust
// ones; the Ceres entries only up to N = 10^4 (their cost per sample is ~50x
// IRLS). Timed twice per trial: the whole call (what `rotkit average` reports)
// and the rotation alone (MeanOptions::rotation_only), since the diagnostics
// cost can dwarf the estimate (a residual pass, and the uniqueness ball when
// the samples spread widely).
Method registry_average(const average::MeanMethod& mean) {
  const auto run = mean.run;
  Method m;
  m.name = mean.name;
  m.task = Task::average;
  m.max_n = mean.uses_ceres ? 10000 : static_cast<std::size_t>(-1);
  m.timed = kMeanTimed;
  const auto solve = [run](const Problem& p, bool rotation_only) {
    average::MeanMethodOptions o;
    o.loss.scale = robust_scale_rad(p);
    o.rotation_only = rotation_only;
    return run(p.samples, {}, o).rotation;
  };
  m.solve = [solve](const Problem& p) { return solve(p, false); };
  m.solve_rotation_only = [solve](const Problem& p) { return solve(p, true); };
  return m;
}

constexpr const char* kFitTimed =
    "the whole FitResult: rotation, translation (points), rmse, covariance, conditioning";

Method fit_method(Task task, const std::string& name,
                  std::function<estimate::FitResult(const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&)> f) {
  Method m;
  m.name = name;
  m.task = task;
  m.timed = kFitTimed;
  m.solve = [f](const Problem& p) { return f(p.source, p.target).quaternion; };
  return m;
}

opengv::points_t to_opengv(const Eigen::Matrix3Xd& m) {
  opengv::points_t out(static_cast<std::size_t>(m.cols()));
  for (Eigen::Index i = 0; i < m.cols(); ++i) out[static_cast<std::size_t>(i)] = m.col(i);
  return out;
}

}  // namespace

const char* to_string(Task task) {
  switch (task) {
    case Task::average: return "average";
    case Task::fit: return "fit";
    case Task::wahba: return "wahba";
  }
  return "?";
}

const char* to_string(NoiseKind noise) {
  switch (noise) {
    case NoiseKind::gaussian: return "gaussian";
    case NoiseKind::bounded: return "bounded";
    case NoiseKind::heavy: return "heavy";
  }
  return "?";
}

NoiseKind parse_noise_kind(const std::string& name) {
  if (name == "gaussian") return NoiseKind::gaussian;
  if (name == "bounded") return NoiseKind::bounded;
  if (name == "heavy") return NoiseKind::heavy;
  throw InvalidInput("unknown noise model '" + name + "' (expected gaussian, bounded or heavy)");
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  // 2 atan2(|vec(a^-1 b)|, |w(a^-1 b)|): full precision near 0 and pi.
  const Eigen::Quaterniond d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

Problem make_problem(const Cell& cell, int trial) {
  Problem p;
  p.task = cell.task;
  p.outlier_fraction = cell.outlier_fraction;
  const std::uint64_t seed = trial_seed(cell, trial);
  const double sigma_rad = cell.sigma_deg * kRadiansPerDegree;
  p.sigma_rad = sigma_rad;
  if (cell.task == Task::average) {
    data::OrientationSet set;
    if (cell.noise == NoiseKind::heavy) {
      set = heavy_orientations(cell.n, sigma_rad, cell.outlier_fraction, seed);
    } else {
      data::OrientationSetOptions o;
      o.count = cell.n;
      o.noise = cell.noise == NoiseKind::gaussian ? data::NoiseModel::gaussian : data::NoiseModel::bounded;
      o.noise_deg = cell.sigma_deg;
      o.outlier_fraction = cell.outlier_fraction;
      o.seed = seed;
      set = data::generate_orientations(o);
    }
    p.truth = set.truth;
    p.samples = std::move(set.samples);
    p.inliers = static_cast<std::size_t>(std::count(set.outlier.begin(), set.outlier.end(), false));
    if (p.inliers == 0) {
      p.limit_rad = std::nan("");
    } else if (cell.noise == NoiseKind::gaussian) {
      p.limit_rad = averaging_gaussian_limit_rad(sigma_rad, p.inliers);
    } else if (cell.noise == NoiseKind::heavy) {
      p.limit_rad = averaging_student_limit_rad(sigma_rad, p.inliers);
    } else {
      p.limit_rad = std::nan("");
    }
  } else if (cell.task == Task::fit) {
    if (cell.noise != NoiseKind::gaussian) throw InvalidInput("point-set fits are benchmarked with Gaussian noise only");
    data::PointPairOptions o;
    o.count = cell.n;
    // The source points are uniform in [-1, 1]^3, RMS radius 1: a coordinate
    // noise of sigma_deg in radians subtends about sigma_deg at that radius.
    o.noise_sigma = sigma_rad;
    o.outlier_fraction = cell.outlier_fraction;
    o.translation = true;
    o.seed = seed;
    data::PointPairSet set = data::generate_point_pairs(o);
    p.truth = set.rotation;
    p.noise_sigma = o.noise_sigma;
    p.source = std::move(set.source);
    p.target = std::move(set.target);
    const Eigen::Matrix3Xd inliers = inlier_columns(p.source, set.outlier);
    p.inliers = static_cast<std::size_t>(inliers.cols());
    try {
      p.limit_rad = p.inliers >= 3 ? point_set_crb_rad(inliers, o.noise_sigma, true) : std::nan("");
    } catch (const DegenerateInput&) {
      p.limit_rad = std::nan("");
    }
  } else {
    if (cell.noise != NoiseKind::gaussian) throw InvalidInput("Wahba fits are benchmarked with Gaussian noise only");
    data::VectorObservationOptions o;
    o.count = cell.n;
    o.sensor_sigmas_deg = {cell.sigma_deg};
    o.outlier_fraction = cell.outlier_fraction;
    o.seed = seed;
    data::VectorObservationSet set = data::generate_vector_observations(o);
    // reference = R * body: the body directions are the source.
    p.truth = set.rotation;
    p.source = std::move(set.body);
    p.target = std::move(set.reference);
    p.sigmas_rad = set.sigma_rad;
    const Eigen::Matrix3Xd inliers = inlier_columns(p.source, set.outlier);
    std::vector<double> inlier_sigmas;
    for (std::size_t i = 0; i < set.sigma_rad.size(); ++i) {
      if (set.outlier.empty() || !set.outlier[i]) inlier_sigmas.push_back(set.sigma_rad[i]);
    }
    p.inliers = inlier_sigmas.size();
    try {
      p.limit_rad = p.inliers >= 2 ? wahba_quest_limit_rad(inliers, inlier_sigmas) : std::nan("");
    } catch (const InvalidInput&) {
      p.limit_rad = std::nan("");
    }
  }
  return p;
}

Record make_record(const Cell& cell, const Method& method, const std::vector<double>& errors_rad,
                   const std::vector<double>& limits_rad, const std::vector<double>& seconds, int failures,
                   const std::vector<double>& seconds_rotation_only) {
  Record r;
  r.timed = method.timed;
  r.seconds_rotation_only = seconds_rotation_only.empty() ? std::nan("") : quantile(seconds_rotation_only, 0.5);
  r.task = cell.task;
  r.sweep = cell.sweep;
  r.method = method.name;
  r.peer = method.peer;
  r.peer_of = method.peer_of;
  r.noise = cell.noise;
  r.sigma_deg = cell.sigma_deg;
  r.noise_sigma = cell.task == Task::fit ? cell.sigma_deg * kRadiansPerDegree : std::nan("");
  r.n = cell.n;
  r.outlier_fraction = cell.outlier_fraction;
  r.trials = static_cast<int>(errors_rad.size());
  r.failures = failures;
  if (!errors_rad.empty()) {
    const ErrorStats s = summarize_errors(errors_rad);
    r.rms_error_deg = s.rms / kRadiansPerDegree;
    r.mean_error_deg = s.mean / kRadiansPerDegree;
    r.median_error_deg = s.median / kRadiansPerDegree;
    r.p95_error_deg = s.p95 / kRadiansPerDegree;
    r.max_error_deg = s.max / kRadiansPerDegree;
    r.seconds_per_solve = seconds.empty() ? std::nan("") : quantile(seconds, 0.5);
  } else {
    r.rms_error_deg = r.mean_error_deg = r.median_error_deg = r.p95_error_deg = r.max_error_deg = std::nan("");
    r.seconds_per_solve = std::nan("");
  }
  std::vector<double> finite_limits;
  for (double l : limits_rad) {
    if (std::isfinite(l)) finite_limits.push_back(l);
  }
  if (!finite_limits.empty() && finite_limits.size() == limits_rad.size()) {
    r.limit_deg = combine_limits_rad(finite_limits) / kRadiansPerDegree;
    if (!errors_rad.empty() && *r.limit_deg > 0) r.ratio = r.rms_error_deg / *r.limit_deg;
  }
  return r;
}

std::size_t work_units(const Cell& cell, const std::vector<Method>& methods) {
  std::size_t active = 0;
  for (const Method& m : methods) active += m.task == cell.task && cell.n <= m.max_n && m.solve ? 1 : 0;
  return static_cast<std::size_t>(cell.trials) * cell.n * active;
}

std::vector<Record> run_cell(const Cell& cell, const std::vector<Method>& methods, const RunOptions& options,
                             std::size_t* done, std::size_t total) {
  std::vector<const Method*> active;
  for (const Method& m : methods) {
    if (m.task == cell.task && cell.n <= m.max_n && m.solve) active.push_back(&m);
  }
  std::vector<std::vector<double>> errors(active.size());
  std::vector<std::vector<double>> seconds(active.size()), seconds_rotation_only(active.size());
  std::vector<int> failures(active.size(), 0);
  std::vector<double> limits;
  for (int trial = 0; trial < cell.trials; ++trial) {
    if (options.stop && options.stop->load()) throw Interrupted{};
    const Problem problem = make_problem(cell, trial);
    limits.push_back(problem.limit_rad);
    if (options.on_problem) options.on_problem(cell, trial, problem);
    for (std::size_t k = 0; k < active.size(); ++k) {
      if (options.stop && options.stop->load()) throw Interrupted{};
      try {
        const auto t0 = std::chrono::steady_clock::now();
        const Eigen::Quaterniond estimate = active[k]->solve(problem);
        const auto t1 = std::chrono::steady_clock::now();
        const double e = angle_between(problem.truth, estimate);
        if (std::isfinite(e)) {
          errors[k].push_back(e);
          seconds[k].push_back(std::chrono::duration<double>(t1 - t0).count());
          if (active[k]->solve_rotation_only) {
            // The same estimate without the diagnostics, timed on the same problem.
            const auto r0 = std::chrono::steady_clock::now();
            static_cast<void>(active[k]->solve_rotation_only(problem));
            const auto r1 = std::chrono::steady_clock::now();
            seconds_rotation_only[k].push_back(std::chrono::duration<double>(r1 - r0).count());
          }
        } else {
          ++failures[k];
        }
      } catch (const std::exception&) {
        ++failures[k];
      }
    }
    if (done) *done += cell.n * active.size();
    if (options.progress) {
      options.progress(done ? *done : 0, total, std::string(to_string(cell.task)) + " " + cell.sweep + " N=" +
                                                    std::to_string(cell.n) + " " + to_string(cell.noise));
    }
  }
  std::vector<Record> records;
  for (std::size_t k = 0; k < active.size(); ++k) {
    records.push_back(make_record(cell, *active[k], errors[k], limits, seconds[k], failures[k],
                                  seconds_rotation_only[k]));
  }
  return records;
}

namespace {

// RANSAC and Ceres with a Cauchy loss for point fits or Wahba's problem.
// Scales from the noise the benchmark knows: an inlier's residual norm has
// RMS sqrt(3) s for points (3 coordinates) and sqrt(2) sigma for directions
// (2 tangential axes); RANSAC's inlier threshold is 3x that, the Cauchy
// scale 2x.
void add_robust_methods(Task task, std::vector<Method>* methods) {
  const bool points = task == Task::fit;
  const double axes = std::sqrt(points ? 3.0 : 2.0);
  const auto noise = [points](const Problem& p) { return points ? p.noise_sigma : p.sigma_rad; };
  Method r;
  r.name = "ransac";
  r.task = task;
  r.max_n = 10000;
  r.timed = "sample consensus, then the least-squares fit of the inliers and its FitResult (with the inlier list)";
  r.solve = [points, axes, noise](const Problem& p) {
    estimate::RansacOptions o;
    o.threshold = std::max(3.0 * axes * noise(p), 1e-9);
    return (points ? estimate::ransac_point_cloud(p.source, p.target, o)
                   : estimate::ransac_rotation_only(p.source, p.target, o))
        .quaternion;
  };
  methods->push_back(r);
  Method c;
  c.name = "ceres-cauchy";
  c.task = task;
  c.max_n = 10000;
  c.timed = "the least-squares start and the Ceres refinement (no covariance)";
  c.solve = [points, axes, noise](const Problem& p) {
    estimate::RefineOptions o;
    o.directions = !points;
    o.estimate_translation = points;
    o.loss = {rotkit::LossKind::cauchy, std::max(2.0 * axes * noise(p), 1e-9)};
    o.compute_covariance = false;
    return estimate::ceres_fit(p.source, p.target, o).quaternion;
  };
  methods->push_back(c);
}
}  // namespace

std::vector<Method> default_methods() {
  std::vector<Method> m;
  // Every mean of the registry; of the Ceres cross-checks those of the convex
  // losses (one minimum, so IRLS and Ceres must agree), not the redescending
  // ones (several stationary points: a comparison of starting basins).
  for (const average::MeanMethod& mean : average::mean_methods()) {
    if (mean.uses_ceres && !RobustLoss{mean.loss, 1.0}.convex()) continue;
    m.push_back(registry_average(mean));
  }

  // Every least-squares solver of estimate's registry, with its defaults, on
  // its task (points: fit; directions: wahba); the robust ones below with
  // the benchmark's own thresholds and scales.
  const auto add_registry_fits = [&m](estimate::SolverKind kind, Task task) {
    for (const estimate::FitSolver& solver : estimate::fit_solvers()) {
      if (solver.kind != kind || solver.robust) continue;
      const estimate::SolverEntry entry = solver.fit;
      m.push_back(fit_method(task, solver.name, [entry](const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t) {
        return entry(s, t, estimate::SolverOptions{});
      }));
    }
  };
  add_registry_fits(estimate::SolverKind::points, Task::fit);
  {
    Method e;
    e.name = "eigen-umeyama";
    e.task = Task::fit;
    e.peer = true;
    e.peer_of = "kabsch";
    e.timed = "R and t (Eigen's 4x4 transform)";
    e.solve = [](const Problem& p) {
      // Eigen::umeyama(src, dst, with_scaling = false): the Kabsch/Umeyama
      // rotation and translation, dst = R src + t (Umeyama 1991, Eq. 38-42).
      const Eigen::Matrix4d t = Eigen::umeyama(p.source, p.target, false);
      return quat_of(t.topLeftCorner<3, 3>());
    };
    m.push_back(e);
  }
  {
    Method o;
    o.name = "opengv-threept_arun";
    o.task = Task::fit;
    o.peer = true;
    o.peer_of = "kabsch";
    o.timed = "R and t, with the copy into OpenGV's point vectors";
    o.solve = [](const Problem& p) {
      // OpenGV: points1 = R points2 + t ("rotation from frame 2 to frame 1"):
      // frame 1 is the target. The time includes copying into OpenGV's vectors.
      const opengv::points_t target = to_opengv(p.target), source = to_opengv(p.source);
      opengv::point_cloud::PointCloudAdapter adapter(target, source);
      const opengv::transformation_t t = opengv::point_cloud::threept_arun(adapter);
      return quat_of(t.leftCols<3>());
    };
    m.push_back(o);
  }

  add_robust_methods(Task::fit, &m);
  add_registry_fits(estimate::SolverKind::directions, Task::wahba);
  {
    Method o;
    o.name = "opengv-rotationOnly";
    o.task = Task::wahba;
    o.peer = true;
    o.peer_of = "svd";
    o.timed = "R, with the copy into OpenGV's bearing vectors";
    o.solve = [](const Problem& p) {
      // OpenGV's relative_pose::rotationOnly: f1 = R12 f2, viewpoint 1 is the
      // target. It centers the bearing vectors before Arun's SVD, so it is
      // not exactly Wahba's estimator (see the report).
      const opengv::bearingVectors_t target = to_opengv(p.target), source = to_opengv(p.source);
      opengv::relative_pose::CentralRelativeAdapter adapter(target, source);
      return quat_of(opengv::relative_pose::rotationOnly(adapter));
    };
    m.push_back(o);
  }
  add_robust_methods(Task::wahba, &m);
  return m;
}

std::vector<Cell> default_grid(bool quick) {
  std::vector<Cell> cells;
  std::uint64_t seed = 1;
  // Trials per cell: about `budget` samples in all, within [min, max].
  auto trials_for = [quick](std::size_t n) {
    const double budget = quick ? 2e4 : 3e5;
    const int lo = quick ? 8 : 20, hi = quick ? 40 : 300;
    return std::clamp(static_cast<int>(budget / static_cast<double>(n)), lo, hi);
  };
  auto add = [&](Task task, const std::string& sweep, NoiseKind noise, double sigma, std::size_t n, double f) {
    Cell c;
    c.task = task;
    c.sweep = sweep;
    c.noise = noise;
    c.sigma_deg = sigma;
    c.n = n;
    c.outlier_fraction = f;
    c.trials = trials_for(n);
    c.seed = seed++;
    cells.push_back(c);
  };
  const std::vector<double> sigmas =
      quick ? std::vector<double>{0.1, 1, 10, 30} : std::vector<double>{0.1, 0.3, 1, 3, 10, 30};
  const std::vector<std::size_t> ns = quick ? std::vector<std::size_t>{3, 10, 100, 1000}
                                            : std::vector<std::size_t>{3, 10, 30, 100, 1000, 10000, 100000};
  const std::vector<double> fractions = quick ? std::vector<double>{0, 0.2, 0.4}
                                              : std::vector<double>{0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.45, 0.5};
  const std::size_t n_fixed = 100;
  const double sigma_fixed = 2.0;
  for (NoiseKind noise : {NoiseKind::gaussian, NoiseKind::bounded, NoiseKind::heavy}) {
    for (double s : sigmas) add(Task::average, "noise", noise, s, n_fixed, 0);
    for (std::size_t n : ns) add(Task::average, "n", noise, sigma_fixed, n, 0);
  }
  for (double f : fractions) add(Task::average, "outliers", NoiseKind::gaussian, sigma_fixed, n_fixed, f);
  for (Task task : {Task::fit, Task::wahba}) {
    for (double s : sigmas) add(task, "noise", NoiseKind::gaussian, s, n_fixed, 0);
    for (std::size_t n : ns) add(task, "n", NoiseKind::gaussian, sigma_fixed, n, 0);
    for (double f : fractions) add(task, "outliers", NoiseKind::gaussian, sigma_fixed, n_fixed, f);
  }
  return cells;
}

std::vector<Breakdown> breakdown_points(const std::vector<Record>& records, double factor) {
  // (task, method) -> records of its outlier sweep, by fraction.
  std::map<std::pair<int, std::string>, std::vector<const Record*>> sweeps;
  std::vector<std::pair<int, std::string>> order;
  for (const Record& r : records) {
    if (r.sweep != "outliers") continue;
    const auto key = std::make_pair(static_cast<int>(r.task), r.method);
    if (!sweeps.count(key)) order.push_back(key);
    sweeps[key].push_back(&r);
  }
  std::vector<Breakdown> out;
  for (const auto& key : order) {
    auto& list = sweeps[key];
    std::sort(list.begin(), list.end(),
              [](const Record* a, const Record* b) { return a->outlier_fraction < b->outlier_fraction; });
    Breakdown b;
    b.task = static_cast<Task>(key.first);
    b.method = key.second;
    b.factor = factor;
    for (const Record* r : list) {
      b.largest_swept = std::max(b.largest_swept, r->outlier_fraction);
      const bool failed_all = r->trials == 0;
      const bool broke = failed_all || !r->limit_deg || !(r->median_error_deg <= factor * *r->limit_deg);
      if (broke && !b.fraction) b.fraction = r->outlier_fraction;
    }
    out.push_back(b);
  }
  return out;
}

}  // namespace bench
}  // namespace rotkit
