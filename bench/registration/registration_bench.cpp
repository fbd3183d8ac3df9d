// rotkit_bench_registration (`rotkit bench registration`): point-cloud
// registration by rotkit, PCL and Open3D in one process, on the same clouds,
// from the same initial guess, with the same thread count and stopping rule
// (tools.h; each peer's file says how the rule maps onto its API).
//
// Cases: synthetic pairs (one non-symmetric surface sampled twice, the
// second copy moved by a known rotation of 5..180 degrees and translation;
// Gaussian noise; partial overlap; outliers) with every method, and the two
// real Stanford bunny scans bun0/bun4 of the shared data (no ground truth:
// fitness, RMSE and the agreement between the tools). Per case and tool:
// wall time (median of warm runs), rotation and translation error against
// the truth, fitness and inlier RMSE (one evaluator for all tools, Open3D's
// definitions), iterations; rotkit/peer time ratios.
//
// Output: the report as Markdown on stdout, or --out DIR: DIR/registration.md
// (written to a temporary file, then renamed: never half written).
// --smoke: rotkit only, small clouds, exit 1 unless rotkit recovers the
// synthetic transforms (the ctest bench.registration_smoke).
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nanoflann.hpp>

#ifdef ROTKIT_BENCH_HAVE_OPENMP
#include <omp.h>
#endif

#include "rotkit/core/registry.h"
#include "rotkit/data/point_cloud.h"
#include "rotkit/estimate/registration.h"
#include "tools.h"

namespace rotkit {
namespace bench_registration {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

const char* method_name(Method m) {
  switch (m) {
    case Method::point_to_point: return "point-to-point";
    case Method::point_to_plane: return "point-to-plane";
    case Method::generalized: return "generalized";
    case Method::global: return "global";
  }
  return "?";
}

// ---- the synthetic surface ---------------------------------------------------
// A wavy height field with a sphere cap, a cylinder and a wall on it: no
// symmetry, so the truth is the only alignment (object about 1 x 0.8 x 0.4).
Eigen::Matrix3Xd sample_surface(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    const double pick = u(rng);
    Eigen::Vector3d q;
    if (pick < 0.5) {  // height field over [-0.5, 0.5] x [-0.4, 0.4]
      const double x = u(rng) - 0.5, y = 0.8 * u(rng) - 0.4;
      q = {x, y, 0.08 * std::sin(5.0 * x + 1.0) * std::cos(3.0 * y) + 0.05 * std::sin(7.0 * x * y + 0.3)};
    } else if (pick < 0.7) {  // upper half of a sphere, radius 0.15, at (0.25, 0.1)
      const double z = u(rng), phi = 2.0 * kPi * u(rng), r = std::sqrt(1.0 - z * z);
      q = Eigen::Vector3d(0.25, 0.1, 0.05) + 0.15 * Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
    } else if (pick < 0.85) {  // cylinder, radius 0.08, height 0.35, axis z at (-0.3, -0.2)
      const double phi = 2.0 * kPi * u(rng);
      q = {-0.3 + 0.08 * std::cos(phi), -0.2 + 0.08 * std::sin(phi), 0.35 * u(rng)};
    } else {  // a wall at y = 0.4, x in [-0.5, 0.1], z in [0, 0.3]
      q = {-0.5 + 0.6 * u(rng), 0.4, 0.3 * u(rng)};
    }
    p.col(i) = q;
  }
  return p;
}

struct Condition {
  const char* name;
  const char* description;
  double noise = 0.0;     // Gaussian sigma per coordinate, both clouds
  double keep = 1.0;      // each cloud keeps this share, cut from opposite sides
  double outliers = 0.0;  // uniform points in the bounding box, share of n, both clouds
};

struct Pair {
  Eigen::Matrix3Xd source, target;
  Eigen::Matrix4d truth = Eigen::Matrix4d::Identity();  // target ~ truth * source
};

Pair make_pair(const Condition& c, double degrees, int n, unsigned seed,
               const Eigen::Vector3d& axis = Eigen::Vector3d(1.0, -2.0, 1.5)) {
  Eigen::Matrix3Xd a = sample_surface(n, seed), b = sample_surface(n, seed + 7919);
  std::mt19937_64 rng(seed + 104729);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d lo = a.rowwise().minCoeff(), hi = a.rowwise().maxCoeff();
  const Eigen::Vector3d center = 0.5 * (lo + hi);
  a.colwise() -= center;
  b.colwise() -= center;
  auto crop = [&](Eigen::Matrix3Xd& m, bool low_side) {
    if (c.keep >= 1.0) return;
    const Eigen::Vector3d dir = Eigen::Vector3d(1.0, 0.3, 0.0).normalized();
    std::vector<double> s(static_cast<std::size_t>(m.cols()));
    for (Eigen::Index i = 0; i < m.cols(); ++i) s[static_cast<std::size_t>(i)] = dir.dot(m.col(i));
    std::vector<double> sorted = s;
    std::sort(sorted.begin(), sorted.end());
    const double cut = low_side ? sorted[static_cast<std::size_t>(c.keep * (sorted.size() - 1))]
                                : sorted[static_cast<std::size_t>((1.0 - c.keep) * (sorted.size() - 1))];
    Eigen::Matrix3Xd kept(3, m.cols());
    Eigen::Index k = 0;
    for (Eigen::Index i = 0; i < m.cols(); ++i)
      if (low_side ? s[static_cast<std::size_t>(i)] <= cut : s[static_cast<std::size_t>(i)] >= cut) kept.col(k++) = m.col(i);
    m = kept.leftCols(k);
  };
  crop(a, true);
  crop(b, false);
  // Every coordinate drawn in sequence, not as constructor arguments (whose
  // order of evaluation is unspecified: the clouds differed between GCC and
  // clang), z first: the order GCC took, that of the committed report.
  auto draw = [&rng](auto& distribution) {
    Eigen::Vector3d v;
    for (int k = 2; k >= 0; --k) v[k] = distribution(rng);
    return v;
  };
  auto perturb = [&](Eigen::Matrix3Xd& m) {
    for (Eigen::Index i = 0; i < m.cols(); ++i) m.col(i) += c.noise * draw(g);
    const int extra = static_cast<int>(c.outliers * n);
    if (extra == 0) return;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Eigen::Vector3d l = 1.1 * (lo - center), h = 1.1 * (hi - center);
    Eigen::Matrix3Xd grown(3, m.cols() + extra);
    grown.leftCols(m.cols()) = m;
    for (int i = 0; i < extra; ++i) grown.col(m.cols() + i) = l + draw(u).cwiseProduct(h - l);
    m = grown;
  };
  perturb(a);
  perturb(b);
  Pair p;
  p.truth.topLeftCorner<3, 3>() = Eigen::AngleAxisd(degrees * kDeg, axis.normalized()).toRotationMatrix();
  p.truth.topRightCorner<3, 1>() = Eigen::Vector3d(0.05, -0.03, 0.02);
  p.source = a;
  p.target = (p.truth.topLeftCorner<3, 3>() * b).colwise() + p.truth.topRightCorner<3, 1>();
  return p;
}

// ---- one evaluator for every tool: Open3D's fitness and inlier RMSE ---------
struct CloudAdaptor {
  const Eigen::Matrix3Xd& m;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(m.cols()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return m(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(i));
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>, CloudAdaptor, 3>;

struct Fit {
  double fitness = 0.0;  // share of source points within max_distance of the target
  double rmse = 0.0;     // RMS distance over those
};

Fit evaluate(const Eigen::Matrix3Xd& source, const Tree& target, const Eigen::Matrix4d& t, double max_distance) {
  Fit f;
  std::size_t inliers = 0;
  double sum = 0.0;
  for (Eigen::Index i = 0; i < source.cols(); ++i) {
    const Eigen::Vector3d q = t.topLeftCorner<3, 3>() * source.col(i) + t.topRightCorner<3, 1>();
    uint32_t index = 0;
    double d2 = 0.0;
    target.knnSearch(q.data(), 1, &index, &d2);
    if (d2 <= max_distance * max_distance) {
      ++inliers;
      sum += d2;
    }
  }
  f.fitness = source.cols() ? double(inliers) / double(source.cols()) : 0.0;
  f.rmse = inliers ? std::sqrt(sum / double(inliers)) : 0.0;
  return f;
}

// The geodesic angle from the chordal distance, ||A - B||_F = 2 sqrt(2) sin(theta / 2)
// (docs/conventions.md): full precision near 0, where acos of the trace has none.
double rotation_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double chord = (a - b).norm() / (2.0 * std::sqrt(2.0));
  return 2.0 * std::asin(std::min(1.0, chord)) / kDeg;
}

// ---- runs --------------------------------------------------------------------
struct Cell {
  bool ran = false;
  bool not_applicable = false;  // the tool has no such option (trimmed ICP)
  std::string error;
  double ms = 0.0;      // median wall time of the timed runs
  double cpu_ms = 0.0;  // median process CPU time of the same runs (all threads)
  double rot_err = NAN, trans_err = NAN;
  Fit fit;
  int iterations = -1;
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
};

struct Row {
  std::string group, label;
  Method method;
  bool has_truth = true;
  double degrees = 0.0;
  std::size_t source_points = 0, target_points = 0;
  std::vector<Cell> cells;  // one per tool, in the order of the tool list
};

struct Options {
  std::string out_dir;
  bool quick = false, smoke = false;
  int threads = 1;
  int repeats = 3;
  int points = 5000;
  int basin_axes = 10;
  bool basin_only = false;
  std::string basin_condition;  // only this condition of the basin table (empty: all)
  double basin_angle = 0.0;     // only this angle of the basin table (0: all)
  std::string basin_method;     // only this method of the basin table (empty: both)
  bool basin_cases = false;     // each case's rotation and translation errors on stderr
  std::string only_case;        // only this timed case, by its summary name (empty: all)
  bool no_peers = false;
  std::string gicp_covariance;  // rotkit's model (empty: the library's default)
  double max_distance = 0.1;
  std::string shared_data;
  std::string command;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// CPU time of the whole process: with one thread, the wall time the run
// would take on an idle machine (the benchmark machine is shared).
double cpu_ms_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * double(ts.tv_sec) + 1e-6 * double(ts.tv_nsec);
}

Cell run_tool(Tool& tool, Method method, const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
              const Tree& target_tree, const Eigen::Matrix4d& initial, const Settings& s, int repeats,
              const Eigen::Matrix4d* truth) {
  Cell cell;
  cell.ran = true;
  tool.set_clouds(source, target);
  const double warm_cpu = cpu_ms_now();
  const auto warm_wall = std::chrono::steady_clock::now();
  Outcome out = tool.align(method, initial, s);  // warm-up run (caches, lazy allocations)
  if (!out.error.empty()) {
    cell.error = out.error;
    return cell;
  }
  // A first run of over a quarter second (in CPU time: the machine may be
  // loaded) is its own timing: caches matter little at that length, and the
  // full run stays near two minutes.
  std::vector<double> times, cpu_times;
  const double first_cpu = cpu_ms_now() - warm_cpu;
  if (first_cpu > 250.0) {
    times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - warm_wall).count());
    cpu_times.push_back(first_cpu);
    repeats = 0;
  }
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_ms_now();
    out = tool.align(method, initial, s);
    cpu_times.push_back(cpu_ms_now() - c0);
    times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  cell.ms = median(times);
  cell.cpu_ms = median(cpu_times);
  cell.transform = out.transform;
  cell.iterations = out.iterations;
  cell.fit = evaluate(source, target_tree, out.transform, s.max_distance);
  if (truth) {
    cell.rot_err = rotation_angle_deg(out.transform.topLeftCorner<3, 3>(), truth->topLeftCorner<3, 3>());
    cell.trans_err = (out.transform.topRightCorner<3, 1>() - truth->topRightCorner<3, 1>()).norm();
  }
  return cell;
}

// Success against the truth: under 1 degree and 1% of the object's size.
bool recovered(const Cell& c) { return c.ran && c.error.empty() && c.rot_err < 1.0 && c.trans_err < 0.01; }

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// The 1, 5 and 15 minute load averages (getloadavg; NaN where unavailable).
struct Load {
  double minutes[3] = {NAN, NAN, NAN};
  std::string text() const {
    if (!std::isfinite(minutes[0])) return "unknown";
    return fmt("%.2f", minutes[0]) + " " + fmt("%.2f", minutes[1]) + " " + fmt("%.2f", minutes[2]);
  }
};

Load load_average() {
  Load l;
  double v[3];
  const int n = ::getloadavg(v, 3);
  for (int k = 0; k < n && k < 3; ++k) l.minutes[k] = v[k];
  return l;
}

// Whether other work shared the machine: the 1-minute load above half a
// thread at the start (before this program ran), or above this program's own
// threads plus half a thread at the end (the average then includes it).
bool machine_was_busy(const Load& before, const Load& after, int threads) {
  if (!std::isfinite(before.minutes[0]) || !std::isfinite(after.minutes[0])) return true;  // unknown: say so
  return before.minutes[0] > 0.5 || after.minutes[0] > threads + 0.5;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "?";
}

Eigen::Matrix3Xd read_cloud(const std::string& path) {
  auto reader = data::PointCloudReader::open(path, data::point_cloud_format_of(path));
  std::vector<Eigen::Vector3d> pts;
  Eigen::Vector3d p;
  while (reader->next(p)) pts.push_back(p);
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = pts[i];
  return m;
}

bool file_exists(const std::string& path) { return ::access(path.c_str(), R_OK) == 0; }

// A timed row's name in the summary and for --case: "noise 5 deg
// point-to-plane", the condition from the group's title ("Synthetic, noise:
// local methods"), so that the list is unambiguous.
std::string case_name(const Row& r) {
  std::string condition = r.group;
  if (condition.rfind("Synthetic, ", 0) == 0) condition = condition.substr(11, condition.find(':') - 11);
  if (!r.has_truth) condition = "bunny";
  if (r.has_truth && (r.method == Method::global || r.degrees >= 120))
    condition = r.label.find(',') == std::string::npos ? "noise" : "";  // "90 deg, outliers" names its own
  return (condition.empty() ? "" : condition + " ") + r.label + " " + method_name(r.method);
}

// ---- the report --------------------------------------------------------------
// The basin of convergence: how often each tool recovers the truth from the
// identity at one angle over rotations about many random axes (one ICP run
// each, untimed). One fixed axis per angle says little there: a case near
// the basin's edge goes one way or the other on details such as the
// update's parametrization (Open3D and PCL compose the small-angle step as
// Z-Y-X Euler angles, rotkit as exp of the tangent vector), and with the
// bench's fixed axis those details favoured the peers at 90 degrees (over
// 30 random axes, 3000 points, rotkit and Open3D point-to-plane each
// recovered 18 at 90 degrees and 29 at 60, measured when this was added).
// Over the noise, partial-overlap and outlier conditions: the outliers are
// where generalized ICP's covariance models differ (registration.h's
// GicpCovariance; --gicp-covariance NAME runs rotkit with another).
struct Basin {
  std::string condition;
  double degrees = 0.0;
  Method method = Method::point_to_plane;
  int axes = 0;
  std::vector<int> recovered;  // per tool
  std::vector<int> errors;     // per tool: runs that threw
  // Accuracy where every tool converged: the median rotation (deg) and
  // translation errors per tool over the axes that EVERY tool recovered (the
  // same cases for all: a fair comparison of how close each gets, not of
  // which cases each gets), and how many such axes there were.
  int common = 0;
  std::vector<double> median_rotation_error, median_translation_error;
};

struct Report {
  std::vector<std::string> tool_names;
  std::vector<Basin> basins;
  std::vector<std::string> skipped;  // "PCL: ..." lines
  std::vector<Row> rows;
  std::vector<std::string> notes;
  Settings synthetic, bunny;
  double seconds = 0.0;
  Load load_before, load_after;
  int basin_points = 0;
};

std::string settings_lines(const Settings& s) {
  std::ostringstream o;
  o << "max correspondence distance " << s.max_distance << ", at most " << s.max_iterations
    << " iterations per ICP run, stop when the relative RMSE change < " << s.relative_rmse
    << " or the update < " << s.rotation_tolerance << " rad and " << s.translation_tolerance
    << " (units), k = " << s.normal_neighbors << " neighbours for normals and GICP covariances, " << s.threads
    << " thread(s); global: voxel " << s.voxel << ", normal radius " << s.normal_radius << ", FPFH radius "
    << s.feature_radius << ", RANSAC inlier distance " << s.inlier_threshold << ", at most " << s.ransac_iterations
    << " RANSAC iterations, seed " << s.seed;
  return o.str();
}

std::string cell_time(const Cell& c) {
  if (c.not_applicable) return "n/a";
  if (!c.ran) return "skipped";
  if (!c.error.empty()) return "error";
  return fmt("%.1f", c.ms) + " (" + fmt("%.1f", c.cpu_ms) + ")";
}

std::string markdown(const Report& rep, const Options& opt) {
  std::ostringstream md;
  const std::size_t nt = rep.tool_names.size();
  md << "# Point-cloud registration: rotkit beside PCL and Open3D\n\n"
     << "Generated by `" << opt.command << "` (bench/registration/registration_bench.cpp) in "
     << fmt("%.0f", rep.seconds) << " s.\n\n"
     << "Machine: " << cpu_model() << ", " << sysconf(_SC_NPROCESSORS_ONLN)
     << " hardware threads; load average (1, 5, 15 min) " << rep.load_before.text() << " at the start, "
     << rep.load_after.text() << " at the end"
     << (machine_was_busy(rep.load_before, rep.load_after, opt.threads)
             ? " (other work was running: the times are noisy, compare the ratios of one run).\n\n"
             : " (the machine was otherwise idle).\n\n");
  for (const std::string& s : rep.skipped) md << "- peer skipped: " << s << "\n";
  if (!rep.skipped.empty()) md << "\n";
  md << "## Settings (the same for every tool)\n\n"
     << "- Synthetic pairs: " << settings_lines(rep.synthetic) << ".\n"
     << "- Bunny scans: " << settings_lines(rep.bunny) << ".\n"
     << "- Same clouds, same initial guess (identity: the truth is the whole rotation of the case), same thread "
        "count (Open3D's OpenMP loops capped by OMP_THREAD_LIMIT, which the program sets and runs itself again with; PCL's ICP and GICP are single-threaded whatever the "
        "setting, only its normal and FPFH estimators take it).\n"
     << "- Timed: everything from the tool's own cloud type to the answer (KD-trees, normals for point-to-plane, "
        "covariances for generalized ICP, downsampling, features and RANSAC for global); the conversion into the "
        "tool's types is not timed. Median of " << opt.repeats << " runs after one warm-up run (when the first run takes over "
        "0.25 s of CPU, that run alone), as wall time and as the process's CPU time (all threads; with one thread the "
        "CPU time is what an idle machine's wall time would be).\n"
     << "- Fitness and inlier RMSE are computed by the benchmark for every tool with one evaluator (Open3D's "
        "definitions: share of source points within the max correspondence distance of the target after the "
        "transform, RMS distance over them), not taken from each API (PCL's fitness score is a mean squared "
        "distance).\n"
     << "- Where the APIs differ: the stopping rule. rotkit and PCL stop when the update is below both "
        "tolerances or the relative RMSE change is (PCL: relative MSE change < 2x, squared translation, cosine of "
        "the angle; PCL's GICP compares every entry of the update's matrix). Open3D has no test on the update: it "
        "stops when the relative changes of both fitness and RMSE are below the threshold. Open3D 0.16 does not "
        "report iterations (\"-\"). PCL computes in float. Global: rotkit and Open3D match features to their mutual "
        "nearest neighbours and Open3D stops RANSAC early at 0.999 confidence; PCL's SampleConsensusPrerejective "
        "takes the nearest feature (no mutual filter), prerejects by edge length 0.9 like Open3D's checker, and runs "
        "all its iterations. Every global pipeline ends with point-to-plane ICP on the full clouds.\n"
     << "- Recovered (\"ok\"): rotation error < 1 degree and translation error < 0.01 (1% of the object).\n\n";
  for (const std::string& n : rep.notes) md << n << "\n\n";

  std::string group;
  for (const Row& r : rep.rows) {
    if (r.group != group) {
      group = r.group;
      md << "\n## " << group << "\n\n| case | method | points (src/tgt) |";
      for (const auto& t : rep.tool_names) md << " " << t << " ms, wall (CPU) |";
      for (std::size_t k = 1; k < nt; ++k)
        md << " time " << rep.tool_names[0] << "/" << rep.tool_names[k] << ", wall (CPU) |";
      md << (r.has_truth ? " rotation error deg |" : " rotation vs rotkit deg |")
         << (r.has_truth ? " translation error |" : " translation vs rotkit |")
         << " fitness | inlier RMSE | iterations |" << (r.has_truth ? " ok |" : " rotation of the answer deg |")
         << "\n|---|---|---|";
      for (std::size_t k = 0; k < nt + nt - 1 + 6; ++k) md << "---|";
      md << "\n";
      if (nt > 1) {
        md << "| | | |";
        for (std::size_t k = 0; k < nt + nt - 1; ++k) md << " |";
        std::string who;
        for (std::size_t k = 0; k < nt; ++k) who += (k ? " / " : "") + rep.tool_names[k];
        for (int k = 0; k < 6; ++k) md << " " << who << " |";
        md << "\n";
      }
    }
    md << "| " << r.label << " | " << method_name(r.method) << " | " << r.source_points << "/" << r.target_points
       << " |";
    for (const Cell& c : r.cells) md << " " << cell_time(c) << " |";
    const Cell& ours = r.cells[0];
    for (std::size_t k = 1; k < nt; ++k) {
      const Cell& peer = r.cells[k];
      const bool both = ours.ran && ours.error.empty() && peer.ran && peer.error.empty();
      md << " " << (both ? fmt("%.2f", ours.ms / peer.ms) + " (" + fmt("%.2f", ours.cpu_ms / peer.cpu_ms) + ")" : "-")
         << " |";
    }
    auto joined = [&](auto value) {
      std::string s;
      for (std::size_t k = 0; k < nt; ++k) {
        const Cell& c = r.cells[k];
        s += (k ? " / " : "") + ((c.ran && c.error.empty()) ? value(c) : std::string("-"));
      }
      return s;
    };
    if (r.has_truth) {
      md << " " << joined([](const Cell& c) { return fmt("%.3f", c.rot_err); }) << " |";
      md << " " << joined([](const Cell& c) { return fmt("%.4f", c.trans_err); }) << " |";
    } else {
      md << " " << joined([&](const Cell& c) {
        return ours.ran && ours.error.empty()
                   ? fmt("%.3f", rotation_angle_deg(c.transform.topLeftCorner<3, 3>(),
                                                    ours.transform.topLeftCorner<3, 3>()))
                   : std::string("-");
      }) << " |";
      md << " " << joined([&](const Cell& c) {
        return ours.ran && ours.error.empty()
                   ? fmt("%.5f", (c.transform.topRightCorner<3, 1>() - ours.transform.topRightCorner<3, 1>()).norm())
                   : std::string("-");
      }) << " |";
    }
    md << " " << joined([](const Cell& c) { return fmt("%.3f", c.fit.fitness); }) << " |";
    md << " " << joined([](const Cell& c) { return fmt("%.4f", c.fit.rmse); }) << " |";
    md << " " << joined([](const Cell& c) { return c.iterations >= 0 ? std::to_string(c.iterations) : "-"; }) << " |";
    if (r.has_truth)
      md << " " << joined([](const Cell& c) { return std::string(recovered(c) ? "ok" : "no"); }) << " |";
    else
      md << " " << joined([](const Cell& c) {
        return fmt("%.2f", rotation_angle_deg(c.transform.topLeftCorner<3, 3>(), Eigen::Matrix3d::Identity()));
      }) << " |";
    md << "\n";
  }
  // The errors, once each, below the tables.
  std::vector<std::string> errors;
  for (const Row& r : rep.rows)
    for (std::size_t k = 0; k < nt; ++k)
      if (!r.cells[k].error.empty()) {
        const std::string e = rep.tool_names[k] + ", " + method_name(r.method) + ": " + r.cells[k].error;
        if (std::find(errors.begin(), errors.end(), e) == errors.end()) errors.push_back(e);
      }
  if (!errors.empty()) {
    md << "\n## Errors\n\n";
    for (const auto& e : errors) md << "- " << e << "\n";
  }
  if (!rep.basins.empty()) {
    md << "\n## Basin of convergence: random rotation axes\n\n"
       << "The noise, partial-overlap and outlier conditions of the tables above, " << rep.basin_points
       << " points per cloud; each angle about " << rep.basins.front().axes
       << " random axes (seeded; the same clouds and axes for every tool), one untimed run from the identity each. "
          "Recovered: rotation error < 1 degree and translation error < 0.01. The tables above use one fixed axis "
          "per angle, where a case near the basin's edge goes one way or the other on details of a tool's update "
          "(Open3D and PCL compose the small-angle step as Z-Y-X Euler angles, rotkit as exp of the tangent "
          "vector); these counts are the fairer comparison of how far from the truth each tool still converges. "
          "Generalized ICP's per-point covariances: rotkit's default model (planarity: Segal's plane where the "
          "neighbourhood is planar, larger volumetric ones such as an outlier's kept volumetric), PCL's Segal plane "
          "everywhere, Open3D's raw neighbourhood covariances (EstimateCovariances), rotkit's last 3 iterations on "
          "them where the answer looks right (where its plane residuals have a tail, as below: over the pairs "
          "within two target point spacings, weighted by Tukey's biweight of the plane residual). rotkit's "
          "point-to-plane "
          "(no loss given) goes on with Tukey's biweight at 4.685 robust sigmas for at most 5 iterations once its "
          "least-squares answer settles, where more than 0.5% of the plane residuals lie beyond them (outliers, "
          "partial overlap); PCL and Open3D stay least squares.\n\n";
    std::string tool_list;
    for (std::size_t k = 0; k < nt; ++k) tool_list += (k ? " / " : "") + rep.tool_names[k];
    md << "Accuracy, in the last two columns: the median rotation error (degrees) and translation error of each "
          "tool over the axes that every tool recovered (the same cases for all; their count first), "
       << tool_list << ".\n\n";
    md << "| condition | angle | method |";
    for (const auto& n : rep.tool_names) md << " " << n << " recovered |";
    md << " recovered by all | median rotation error deg | median translation error |";
    md << "\n|---|---|---|";
    for (std::size_t k = 0; k < nt; ++k) md << "---|";
    md << "---|---|---|\n";
    for (const Basin& b : rep.basins) {
      md << "| " << b.condition << " | " << fmt("%.0f deg", b.degrees) << " | " << method_name(b.method) << " |";
      for (std::size_t k = 0; k < nt; ++k) {
        md << " " << b.recovered[k] << " of " << b.axes;
        if (b.errors[k]) md << " (" << b.errors[k] << " errors)";
        md << " |";
      }
      md << " " << b.common << " |";
      for (int which = 0; which < 2; ++which) {
        const std::vector<double>& v = which == 0 ? b.median_rotation_error : b.median_translation_error;
        for (std::size_t k = 0; k < nt; ++k) {
          md << (k ? " / " : " ");
          md << (b.common ? fmt(which == 0 ? "%.3f" : "%.4f", v[k]) : std::string("-"));
        }
        md << " |";
      }
      md << "\n";
    }
  }
  // Summary of the ratios.
  md << "\n## Summary\n\n";
  for (std::size_t k = 1; k < nt; ++k) {
    std::vector<double> ratios, cpu_ratios;
    int ours_ok = 0, peer_ok = 0, with_truth = 0;
    std::vector<std::string> slower, less_accurate;
    for (const Row& r : rep.rows) {
      const Cell &a = r.cells[0], &b = r.cells[k];
      if (b.not_applicable) continue;
      const std::string name = case_name(r);
      if (a.ran && a.error.empty() && b.ran && b.error.empty()) {
        ratios.push_back(a.ms / b.ms);
        cpu_ratios.push_back(a.cpu_ms / b.cpu_ms);
        if (a.cpu_ms > b.cpu_ms) slower.push_back(name + " (" + fmt("%.2f", a.cpu_ms / b.cpu_ms) + ")");
      }
      if (r.has_truth) {
        ++with_truth;
        ours_ok += recovered(a);
        peer_ok += recovered(b);
        if (recovered(b) && !recovered(a)) less_accurate.push_back(name);
      }
    }
    md << "- " << rep.tool_names[0] << " / " << rep.tool_names[k] << ": median time ratio "
       << (ratios.empty() ? std::string("-") : fmt("%.2f", median(ratios))) << " wall, "
       << (cpu_ratios.empty() ? std::string("-") : fmt("%.2f", median(cpu_ratios))) << " CPU, over " << ratios.size()
       << " cases (below 1: rotkit faster); recovered " << ours_ok << " vs " << peer_ok << " of " << with_truth
       << " synthetic cases.";
    auto list = [&](const char* what, const std::vector<std::string>& v) {
      md << " " << what << " (" << v.size() << "): ";
      for (std::size_t i = 0; i < v.size(); ++i) md << (i ? "; " : "") << v[i];
      if (v.empty()) md << "none";
      md << ".";
    };
    list("rotkit slower (CPU ratio)", slower);
    list(("recovered by " + rep.tool_names[k] + " but not by rotkit").c_str(), less_accurate);
    // The basin cells where rotkit's median error over the commonly recovered
    // axes is above this peer's (rotation, or translation).
    std::vector<std::string> less_precise;
    for (const Basin& b : rep.basins) {
      if (b.common == 0) continue;
      const bool rotation = b.median_rotation_error[0] > b.median_rotation_error[k];
      const bool translation = b.median_translation_error[0] > b.median_translation_error[k];
      if (rotation || translation)
        less_precise.push_back(b.condition + " " + fmt("%.0f deg ", b.degrees) + method_name(b.method) + " (" +
                               fmt("%.3f", b.median_rotation_error[0]) + " vs " + fmt("%.3f", b.median_rotation_error[k]) +
                               " deg, " + fmt("%.4f", b.median_translation_error[0]) + " vs " +
                               fmt("%.4f", b.median_translation_error[k]) + ")");
    }
    if (!rep.basins.empty())
      list(("basin cells where rotkit's median error over the axes all recovered is above " + rep.tool_names[k] + "'s").c_str(),
           less_precise);
    md << "\n";
  }
  return md.str();
}

// ---- the run -----------------------------------------------------------------
int usage(std::ostream& out, int code) {
  out << "usage: rotkit bench registration [--out DIR] [--quick] [--smoke] [--threads N] [--repeats N]\n"
         "                                 [--points N] [--max-distance D] [--shared-data DIR]\n\n"
         "Point-cloud registration by rotkit, PCL and Open3D in one process on the same clouds (synthetic pairs,\n"
         "5..180 degrees, noise, partial overlap, outliers; the bunny scans bun0/bun4 of the shared data).\n"
         "  --out DIR          write DIR/registration.md (else the report goes to stdout)\n"
         "  --quick            few cases, 1500 points, one timed run: seconds (CI)\n"
         "  --smoke            rotkit only, exit 1 unless it recovers the synthetic transforms\n"
         "  --threads N        threads of every tool (default 1)\n"
         "  --repeats N        timed runs per case after a warm-up, the median is reported (default 3)\n"
         "  --points N         points per synthetic cloud (default 5000)\n"
         "  --max-distance D   max correspondence distance of the synthetic cases (default 0.1)\n"
         "  --basin-axes N     random axes per angle of the basin-of-convergence table (default 10)\n"
         "  --basin-only       only the basin-of-convergence table (no timed cases, no bunny)\n"
         "  --basin-condition NAME  only this condition of the basin table (noise, partial overlap, outliers)\n"
         "  --basin-angle DEG  only this angle of the basin table (30, 60, 90, 120)\n"
         "  --basin-method NAME  only this method of the basin table (point-to-plane, generalized)\n"
         "  --basin-cases      each basin case's rotation (deg) and translation errors and iterations per tool on stderr\n"
         "  --case NAME        only this timed case, by its name in the summary (\"noise 5 deg point-to-plane\");\n"
         "                     no basin table, no bunny\n"
         "  --no-peers         rotkit alone\n"
         "  --gicp-covariance NAME  rotkit's generalized-ICP covariance model (default: the library's)\n"
         "  --shared-data DIR  the shared data (point-clouds/bun0.pcd, bun4.pcd); default $ROTKIT_SHARED_DATA_DIR\n";
  return code;
}

int run(int argc, char** argv) {
  Options opt;
  opt.command = "rotkit bench registration";
  if (const char* env = std::getenv("ROTKIT_SHARED_DATA_DIR"); env && *env) opt.shared_data = env;
#ifdef ROTKIT_DEFAULT_SHARED_DATA_DIR
  if (opt.shared_data.empty()) opt.shared_data = ROTKIT_DEFAULT_SHARED_DATA_DIR;
#endif
  bool repeats_given = false, points_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    auto number = [&](const std::string& v) {
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !std::isfinite(d)) throw std::invalid_argument(a + ": not a number: '" + v + "'");
      return d;
    };
    if (a == "--help" || a == "-h") return usage(std::cout, 0);
    if (a == "--out") opt.out_dir = value();
    else if (a == "--quick") opt.quick = true;
    else if (a == "--smoke") opt.smoke = true;
    else if (a == "--threads") opt.threads = static_cast<int>(number(value()));
    else if (a == "--repeats") { opt.repeats = static_cast<int>(number(value())); repeats_given = true; }
    else if (a == "--points") { opt.points = static_cast<int>(number(value())); points_given = true; }
    else if (a == "--max-distance") opt.max_distance = number(value());
    else if (a == "--basin-axes") opt.basin_axes = static_cast<int>(number(value()));
    else if (a == "--basin-only") opt.basin_only = true;
    else if (a == "--basin-condition") opt.basin_condition = value();
    else if (a == "--basin-angle") opt.basin_angle = number(value());
    else if (a == "--basin-method") opt.basin_method = value();
    else if (a == "--basin-cases") opt.basin_cases = true;
    else if (a == "--case") opt.only_case = value();
    else if (a == "--no-peers") opt.no_peers = true;
    else if (a == "--gicp-covariance") opt.gicp_covariance = value();
    else if (a == "--shared-data") opt.shared_data = value();
    else throw std::invalid_argument("unknown option '" + a + "'");
    opt.command += " " + a;
    if (a != "--quick" && a != "--smoke" && a != "--basin-only" && a != "--no-peers" && a != "--basin-cases") opt.command += std::string(" ") + argv[i];
  }
  if (opt.threads < 1) throw std::invalid_argument("--threads must be >= 1");
  if (opt.repeats < 1) throw std::invalid_argument("--repeats must be >= 1");
  if (opt.points < 100) throw std::invalid_argument("--points must be >= 100");
  if (opt.basin_axes < 1) throw std::invalid_argument("--basin-axes must be >= 1");
  if (!opt.basin_condition.empty() && opt.basin_condition != "noise" && opt.basin_condition != "partial overlap" &&
      opt.basin_condition != "outliers")
    throw std::invalid_argument("--basin-condition must be noise, partial overlap or outliers");
  if (opt.basin_angle != 0.0 && opt.basin_angle != 30.0 && opt.basin_angle != 60.0 && opt.basin_angle != 90.0 &&
      opt.basin_angle != 120.0)
    throw std::invalid_argument("--basin-angle must be 30, 60, 90 or 120");
  if (!opt.basin_method.empty() && opt.basin_method != "point-to-plane" && opt.basin_method != "generalized")
    throw std::invalid_argument("--basin-method must be point-to-plane or generalized");
  if (!opt.gicp_covariance.empty() &&
      !find_in_registry(estimate::gicp_covariance_models(), opt.gicp_covariance))
    throw std::invalid_argument("--gicp-covariance must be " + registry_names(estimate::gicp_covariance_models(), ", ") +
                                ", not '" + opt.gicp_covariance + "'");
  if (!(opt.max_distance > 0)) throw std::invalid_argument("--max-distance must be > 0");
  if (opt.quick || opt.smoke) {
    if (!repeats_given) opt.repeats = 1;
    if (!points_given) opt.points = 1500;
  }
  if (!opt.out_dir.empty() && ::access(opt.out_dir.c_str(), W_OK) != 0)
    throw std::invalid_argument("--out " + opt.out_dir + ": not a writable directory");
#ifdef ROTKIT_BENCH_HAVE_OPENMP
  // Open3D's loops ask for every processor (num_threads(EstimateMaxThreads())),
  // which omp_set_num_threads does not cap; OMP_THREAD_LIMIT does, but libgomp
  // reads it when it loads: the program runs itself again with it set.
  if (const char* limit = std::getenv("OMP_THREAD_LIMIT"); !limit || std::to_string(opt.threads) != limit) {
    ::setenv("OMP_THREAD_LIMIT", std::to_string(opt.threads).c_str(), 1);
    ::setenv("OMP_NUM_THREADS", std::to_string(opt.threads).c_str(), 1);
    char self[4096] = {};
    if (::readlink("/proc/self/exe", self, sizeof self - 1) > 0) ::execv(self, argv);
    std::cerr << "warning: cannot run again with OMP_THREAD_LIMIT=" << opt.threads
              << ": Open3D may use more threads than the others\n";
  }
  omp_set_num_threads(opt.threads);
#endif

  const auto start = std::chrono::steady_clock::now();
  Report rep;
  rep.load_before = load_average();
  std::vector<std::unique_ptr<Tool>> tools;
  tools.push_back(make_rotkit_tool());
  if (opt.smoke || opt.no_peers) {
    rep.skipped.push_back(std::string("PCL and Open3D: ") + (opt.smoke ? "--smoke" : "--no-peers") + " runs rotkit alone");
  } else {
#ifdef ROTKIT_BENCH_HAVE_PCL
    tools.push_back(make_pcl_tool());
#else
    rep.skipped.push_back("PCL: install libpcl-dev and reconfigure (cmake finds it with find_package(PCL))");
#endif
#ifdef ROTKIT_BENCH_HAVE_OPEN3D
    tools.push_back(make_open3d_tool());
#else
    rep.skipped.push_back("Open3D: install libopen3d-dev and reconfigure (cmake finds it with find_package(Open3D))");
#endif
  }
  for (const auto& t : tools) rep.tool_names.push_back(t->name());
  for (const auto& s : rep.skipped) std::cerr << "peer skipped: " << s << "\n";

  Settings synthetic;
  synthetic.max_distance = opt.max_distance;
  synthetic.threads = opt.threads;
  synthetic.gicp_covariance = opt.gicp_covariance;
  rep.synthetic = synthetic;

  auto add_row = [&](const std::string& group, const std::string& label, Method m, const Eigen::Matrix3Xd& src,
                     const Eigen::Matrix3Xd& tgt, const Eigen::Matrix4d* truth, double degrees, const Settings& s,
                     bool rotkit_only = false) {
    Row row;
    row.group = group;
    row.label = label;
    row.method = m;
    row.has_truth = truth != nullptr;
    row.degrees = degrees;
    if (!opt.only_case.empty() && case_name(row) != opt.only_case) return;
    row.source_points = static_cast<std::size_t>(src.cols());
    row.target_points = static_cast<std::size_t>(tgt.cols());
    CloudAdaptor adaptor{tgt};
    Tree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    for (auto& t : tools) {
      if (rotkit_only && row.cells.size() > 0) {
        Cell na;
        na.not_applicable = true;
        row.cells.push_back(na);
        continue;
      }
      row.cells.push_back(run_tool(*t, m, src, tgt, tree, Eigen::Matrix4d::Identity(), s, opt.repeats, truth));
      const Cell& c = row.cells.back();
      std::cerr << "  " << group << " | " << label << " | " << method_name(m) << " | " << t->name() << ": "
                << (c.error.empty() ? fmt("%.1f ms", c.ms) + fmt(" (CPU %.1f ms)", c.cpu_ms) + ", rotation error " + fmt("%.3f deg", c.rot_err) +
                                          ", translation error " + fmt("%.4f", c.trans_err) + ", fitness " +
                                          fmt("%.3f", c.fit.fitness)
                                    : "error: " + c.error)
                << "\n";
    }
    rep.rows.push_back(row);
  };

  const std::vector<Method> local = {Method::point_to_point, Method::point_to_plane, Method::generalized};
  const Condition noise{"noise", "Gaussian noise sigma 0.005 on both clouds", 0.005};
  const Condition partial{"partial overlap", "noise 0.005; each cloud keeps 70% of the object, cut from opposite sides",
                          0.005, 0.7};
  const Condition outliers{"outliers", "noise 0.005; 15% uniform outliers in the bounding box added to both clouds",
                           0.005, 1.0, 0.15};
  std::vector<Condition> conditions = {noise, partial, outliers};
  std::vector<double> angles = {5, 15, 30, 60, 90};
  std::vector<double> global_angles = {30, 90, 135, 180};
  if (opt.quick || opt.smoke) {
    conditions = {noise};
    angles = {15};
    global_angles = {150};
  }
  if (opt.basin_only) {
    conditions.clear();
    global_angles.clear();
  }
  std::ostringstream cond_note;
  cond_note << "Synthetic pairs: one surface (a wavy height field with a half sphere, a cylinder and a wall: no "
               "symmetry, about 1 x 0.8 x 0.4) sampled twice with " << opt.points
            << " points each (independent samples: no point has an exact partner), the target copy moved by a "
               "rotation of the given angle about the axis (1, -2, 1.5)/|.| and the translation (0.05, -0.03, 0.02); "
               "initial guess the identity.";
  for (const Condition& c : conditions) cond_note << " *" << c.name << "*: " << c.description << ".";
  rep.notes.push_back(cond_note.str());

  unsigned seed = 1000;
  for (const Condition& c : conditions) {
    for (double deg : angles) {
      const Pair p = make_pair(c, deg, opt.points, seed++);
      const std::string group = std::string("Synthetic, ") + c.name + ": local methods";
      for (Method m : local) add_row(group, fmt("%.0f deg", deg), m, p.source, p.target, &p.truth, deg, synthetic);
      if (c.keep < 1.0) {
        // rotkit's trimmed ICP (the peers have none): keep the closest 60% of
        // the correspondences, about the clouds' true overlap (57%).
        Settings trimmed = synthetic;
        trimmed.overlap = 0.6;
        add_row(group, fmt("%.0f deg, rotkit trimmed 0.6", deg), Method::point_to_plane, p.source, p.target, &p.truth,
                deg, trimmed, true);
      }
    }
  }
  // Global registration, and ICP alone on the same large rotations.
  for (double deg : global_angles) {
    const Pair p = make_pair(noise, deg, opt.points, seed++);
    add_row("Synthetic, noise: global registration (no initial guess) beside ICP alone", fmt("%.0f deg", deg),
            Method::global, p.source, p.target, &p.truth, deg, synthetic);
    if (deg >= 120)
      add_row("Synthetic, noise: global registration (no initial guess) beside ICP alone", fmt("%.0f deg", deg),
              Method::point_to_plane, p.source, p.target, &p.truth, deg, synthetic);
  }
  if (!opt.quick && !opt.smoke && !opt.basin_only) {
    for (const Condition* c : {&partial, &outliers}) {
      const Pair p = make_pair(*c, 90, opt.points, seed++);
      add_row("Synthetic, noise: global registration (no initial guess) beside ICP alone",
              std::string("90 deg, ") + c->name, Method::global, p.source, p.target, &p.truth, 90, synthetic);
    }
  }

  // The basin of convergence over random axes (Basin above), without and
  // with outliers (where the covariance models of generalized ICP differ
  // most: an outlier's scattered neighbourhood).
  if (!opt.quick && !opt.smoke && opt.only_case.empty()) {
    const int axes = opt.basin_axes, points = 3000;
    rep.basin_points = points;
    for (const Condition* c : {&noise, &partial, &outliers}) {
      if (!opt.basin_condition.empty() && opt.basin_condition != c->name) continue;
      // The same axes for every condition (the noise condition's: those of the committed report).
      std::mt19937_64 axis_rng(4242);
      std::normal_distribution<double> gauss(0.0, 1.0);
      for (double deg : {30.0, 60.0, 90.0, 120.0}) {
        std::vector<Pair> at_angle;
        for (int a = 0; a < axes; ++a) {
          // Drawn in sequence, not as constructor arguments (whose order of
          // evaluation differs between compilers): the same axes from every
          // build, in the order GCC took (z first), that of the committed report.
          Eigen::Vector3d axis;
          for (int k = 2; k >= 0; --k) axis[k] = gauss(axis_rng);
          at_angle.push_back(make_pair(*c, deg, points, 5000 + static_cast<unsigned>(a), axis));
        }
        if (opt.basin_angle > 0.0 && opt.basin_angle != deg) continue;
        for (Method m : {Method::point_to_plane, Method::generalized}) {
          if (!opt.basin_method.empty() && opt.basin_method != method_name(m)) continue;
          Basin b;
          b.condition = c->name;
          b.degrees = deg;
          b.method = m;
          b.axes = axes;
          b.recovered.assign(tools.size(), 0);
          b.errors.assign(tools.size(), 0);
          std::vector<std::vector<double>> rotation_errors(tools.size()), translation_errors(tools.size());
          for (const Pair& p : at_angle) {
            bool everyone = true;
            std::vector<double> rot_k(tools.size()), trans_k(tools.size());
            std::vector<int> iterations_k(tools.size(), -1);
            for (std::size_t k = 0; k < tools.size(); ++k) {
              tools[k]->set_clouds(p.source, p.target);
              const Outcome out = tools[k]->align(m, Eigen::Matrix4d::Identity(), synthetic);
              if (!out.error.empty()) {
                ++b.errors[k];
                everyone = false;
                continue;
              }
              iterations_k[k] = out.iterations;
              const double rot = rotation_angle_deg(out.transform.topLeftCorner<3, 3>(), p.truth.topLeftCorner<3, 3>());
              const double trans = (out.transform.topRightCorner<3, 1>() - p.truth.topRightCorner<3, 1>()).norm();
              const bool ok = rot < 1.0 && trans < 0.01;
              b.recovered[k] += ok;
              everyone = everyone && ok;
              rot_k[k] = rot;
              trans_k[k] = trans;
            }
            if (opt.basin_cases) {
              std::cerr << "  case " << c->name << " " << deg << " " << method_name(m) << " axis " << (&p - at_angle.data());
              for (std::size_t k = 0; k < tools.size(); ++k) std::cerr << " " << rep.tool_names[k] << " " << rot_k[k];
              std::cerr << "\n    translation";
              for (std::size_t k = 0; k < tools.size(); ++k) std::cerr << " " << trans_k[k];
              std::cerr << "\n    iterations";
              for (std::size_t k = 0; k < tools.size(); ++k) std::cerr << " " << iterations_k[k];
              std::cerr << "\n";
            }
            if (!everyone) continue;
            ++b.common;
            for (std::size_t k = 0; k < tools.size(); ++k) {
              rotation_errors[k].push_back(rot_k[k]);
              translation_errors[k].push_back(trans_k[k]);
            }
          }
          for (std::size_t k = 0; k < tools.size(); ++k) {
            b.median_rotation_error.push_back(b.common ? median(rotation_errors[k]) : 0.0);
            b.median_translation_error.push_back(b.common ? median(translation_errors[k]) : 0.0);
          }
          std::cerr << "  basin " << c->name << " " << deg << " deg " << method_name(m) << ":";
          for (std::size_t k = 0; k < tools.size(); ++k) std::cerr << " " << rep.tool_names[k] << " " << b.recovered[k] << "/" << axes;
          std::cerr << "\n";
          rep.basins.push_back(b);
        }
      }
    }
  }

  // The real scans: two views of the Stanford bunny (no ground truth).
  Settings bunny = synthetic;
  bunny.max_distance = 0.01;  // the bunny is 0.15 m tall, points ~3-7 mm apart
  bunny.voxel = 0.005;
  bunny.normal_radius = 0.01;
  bunny.feature_radius = 0.025;
  bunny.inlier_threshold = 0.0075;
  rep.bunny = bunny;
  const std::string dir = opt.shared_data + "/point-clouds/";
  if (opt.smoke || opt.basin_only || !opt.only_case.empty()) {
    // no real data in the smoke test
  } else if (opt.shared_data.empty() || !file_exists(dir + "bun0.pcd") || !file_exists(dir + "bun4.pcd")) {
    const std::string msg = "bunny scans skipped: " + (opt.shared_data.empty() ? std::string("no shared data dir")
                                                                                 : dir + "bun0.pcd or bun4.pcd") +
                            " absent (set ROTKIT_SHARED_DATA_DIR or --shared-data)";
    std::cerr << msg << "\n";
    rep.notes.push_back(msg + ".");
  } else {
    const Eigen::Matrix3Xd bun0 = read_cloud(dir + "bun0.pcd"), bun4 = read_cloud(dir + "bun4.pcd");
    rep.notes.push_back("Real scans: bun4.pcd registered onto bun0.pcd (two real views of the Stanford bunny, in the "
                        "shared data's point-clouds/; initial guess the identity). "
                        "No ground truth: fitness, RMSE and each tool's answer against rotkit's.");
    for (Method m : {Method::point_to_point, Method::point_to_plane, Method::generalized, Method::global})
      add_row("Real scans: bunny bun4 onto bun0", "bun4 -> bun0", m, bun4, bun0, nullptr, 0, bunny);
  }

  rep.load_after = load_average();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  if (opt.smoke) {
    int failed = 0;
    for (const Row& r : rep.rows) {
      const Cell& c = r.cells[0];
      const bool local_case = r.method != Method::global && r.degrees < 120;
      if ((local_case || r.method == Method::global) && !recovered(c)) {
        ++failed;
        std::cerr << "FAIL: rotkit " << method_name(r.method) << " at " << r.label << " did not recover the transform ("
                  << (c.error.empty() ? "rotation error " + fmt("%.3f deg", c.rot_err) + ", translation error " +
                                            fmt("%.4f", c.trans_err)
                                      : c.error)
                  << ")\n";
      }
    }
    std::cout << "registration smoke: " << rep.rows.size() << " cases, " << failed << " failed\n";
    return failed ? 1 : 0;
  }

  const std::string md = markdown(rep, opt);
  if (opt.out_dir.empty()) {
    std::cout << md;
  } else {
    const std::string path = opt.out_dir + "/registration.md", tmp = path + ".tmp";
    {
      std::ofstream out(tmp);
      out << md;
      if (!out.flush()) {
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot write " + tmp);
      }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      std::remove(tmp.c_str());
      throw std::runtime_error("cannot rename " + tmp + " to " + path);
    }
    std::cerr << "wrote " << path << " (" << fmt("%.0f", rep.seconds) << " s; load average " << rep.load_before.text()
              << " at the start, " << rep.load_after.text() << " at the end)\n";
  }
  return 0;
}

}  // namespace
}  // namespace bench_registration
}  // namespace rotkit

int main(int argc, char** argv) {
  try {
    return rotkit::bench_registration::run(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::cerr << "rotkit bench registration: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "rotkit bench registration: " << e.what() << "\n";
    return 1;
  }
}
