// rotkit::estimate benchmarks, peers in the same run:
//   1. accuracy of the Wahba solvers against Shuster's covariance P: the mean
//      normalized squared error e^T P^-1 e (3 for an efficient, consistent
//      estimator) for 3, 10 and 1000 observations;
//   2. speed: Kabsch per point at N = 10^5 beside Eigen's umeyama, OpenGV's
//      threept_arun and scipy's align_vectors (timed through
//      bench/estimate_scipy_align.py with /usr/bin/python3), ratios printed;
//      Wahba solves with 10 observations.
//
// How the times are taken (every row says which state it is in):
//   warm  the state of a program that calls the function over and over: the
//         allocator settled (glibc's trim and mmap thresholds raised at start,
//         so that a freed 2.4 MB block is kept for the next call instead of
//         going back to the kernel), 3+ warm-up calls, then R repetitions of
//         a loop of >= min_seconds each; the median repetition is the
//         figure, min and max the spread. Without the settling glibc unmaps
//         or trims the two 3xN copies Eigen::umeyama makes on every call, and
//         every call pays ~1,100 page faults: that is the cold figure, not
//         the algorithm (issue 13).
//   cold  what a call pays when its buffers are new memory: malloc_trim(0)
//         (untimed) before each call returns the free heap to the kernel, so
//         the call's allocations fault in fresh zeroed pages; each call timed
//         on its own, median of the calls. Only where a call allocates
//         more than a few KB (the N = 10^5 fits); at N = 10 a call's
//         allocations are a few hundred bytes served from the thread cache.
//   default  (scipy only) the Python process under glibc's defaults, where
//         align_vectors' 2.4 MB temporaries go back to the kernel after
//         each call, beside its warm row (the same settling, by
//         GLIBC_TUNABLES). scipy's rows are the script's best of 5 timeit
//         repeats (process CPU time), one figure each.
//   faults/call (minor page faults, getrusage) shows what a time includes.
// Times are this thread's CPU time (user + system, so page faults count),
// which on a shared machine leaves out the other processes' slices; the
// wall time of a page fault can be several times its CPU time on a virtual
// machine (bench/crosscheck prints both).
// bench/crosscheck/ times the surprising peer ratios again in separate
// programs (std::chrono and std::clock; scipy_align_vectors.py for scipy).
//   rotkit_bench_estimate [--quick]
#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opengv/point_cloud/PointCloudAdapter.hpp>
#include <opengv/point_cloud/methods.hpp>

#include "rotkit/core/core.h"
#include "rotkit/estimate/estimate.h"

namespace est = rotkit::estimate;

namespace {

volatile double g_sink = 0.0;

// This thread's CPU time: on a shared machine wall time counts the other
// processes' time slices too; CPU time does not (SMT siblings still slow it).
double thread_cpu_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

long minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_minflt;
}

// Keeps freed blocks of any size in the heap for the next call (the state a
// long-running program reaches once its heap has grown): glibc's mmap
// threshold at its maximum (32 MiB on 64-bit; it also stops the dynamic
// adjustment) and a trim threshold no call reaches.
bool settle_allocator() {
  return mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// One row's time per call: the median and the spread (min, max) of its
// samples, and the minor page faults per call.
struct Timing {
  double median = NAN, low = NAN, high = NAN, faults = NAN;
  int samples = 0;
};

int g_repetitions = 9;

// Warm: warm-up calls, a loop length calibrated to >= min_seconds, then
// g_repetitions loops; per-call time of each loop, median and spread.
template <typename Fn>
Timing time_warm(Fn fn, double min_seconds) {
  for (int i = 0; i < 3; ++i) g_sink = g_sink + fn();
  long calls = 1;
  for (;;) {  // calibrate (and keep warming up)
    const double t0 = thread_cpu_ns();
    for (long i = 0; i < calls; ++i) g_sink = g_sink + fn();
    const double s = (thread_cpu_ns() - t0) * 1e-9;
    if (s >= min_seconds) break;
    calls = s > 0 ? std::max(calls * 2, static_cast<long>(calls * min_seconds / s * 1.1)) : calls * 10;
  }
  std::vector<double> per_call;
  const long f0 = minor_faults();
  for (int r = 0; r < g_repetitions; ++r) {
    const double t0 = thread_cpu_ns();
    for (long i = 0; i < calls; ++i) g_sink = g_sink + fn();
    per_call.push_back((thread_cpu_ns() - t0) / static_cast<double>(calls));
  }
  Timing t;
  t.faults = static_cast<double>(minor_faults() - f0) / (static_cast<double>(calls) * g_repetitions);
  t.median = median_of(per_call);
  t.low = *std::min_element(per_call.begin(), per_call.end());
  t.high = *std::max_element(per_call.begin(), per_call.end());
  t.samples = g_repetitions;
  return t;
}

// Cold: malloc_trim(0) (untimed) before each call, each call timed alone.
template <typename Fn>
Timing time_cold(Fn fn, int calls) {
  std::vector<double> per_call;
  long faults = 0;
  for (int i = 0; i < calls; ++i) {
    malloc_trim(0);
    const long f0 = minor_faults();
    const double t0 = thread_cpu_ns();
    g_sink = g_sink + fn();
    per_call.push_back(thread_cpu_ns() - t0);
    faults += minor_faults() - f0;
  }
  Timing t;
  t.faults = static_cast<double>(faults) / calls;
  t.median = median_of(per_call);
  t.low = *std::min_element(per_call.begin(), per_call.end());
  t.high = *std::max_element(per_call.begin(), per_call.end());
  t.samples = calls;
  return t;
}

Eigen::Matrix3Xd gaussian_points(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  return p;
}

// ---- 1. accuracy -----------------------------------------------------------

void accuracy_table(int trials) {
  std::printf("Wahba accuracy: mean e^T P^-1 e over %d trials (efficient and consistent: 3; pass: within 5%%)\n",
              trials);
  std::printf("  e = log(R_true^T R_hat) (right tangent), P = (sum sigma_i^-2 (I - s_i s_i^T))^-1,\n");
  std::printf("  sigma_i in [0.5, 2] mrad per sensor, target_i = R s_i + perpendicular noise, normalized\n");
  // The least-squares Wahba solvers of the registry, through its entry point.
  std::vector<const est::FitSolver*> solvers;
  for (const est::FitSolver& solver : est::fit_solvers()) {
    if (solver.kind == est::SolverKind::directions && !solver.robust) solvers.push_back(&solver);
  }
  std::printf("  %-6s", "N");
  for (const est::FitSolver* solver : solvers) std::printf(" %10s", solver->name);
  std::printf(" %10s\n", "verdict");
  std::mt19937_64 rng(2024);
  for (int n : {3, 10, 1000}) {
    std::vector<double> nees(solvers.size(), 0.0);
    for (int k = 0; k < trials; ++k) {
      const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
      Eigen::Matrix3Xd source = gaussian_points(n, rng);
      source.colwise().normalize();
      std::uniform_real_distribution<double> u(0.5e-3, 2e-3);
      std::vector<double> sigmas(n);
      est::SolverOptions o;
      Eigen::Matrix3Xd target = truth * source;
      for (int i = 0; i < n; ++i) {
        sigmas[i] = u(rng);
        o.weights.values.push_back(1.0 / (sigmas[i] * sigmas[i]));
        const Eigen::Vector3d t = target.col(i);
        const Eigen::Vector3d e1 = t.unitOrthogonal(), e2 = t.cross(e1);
        std::normal_distribution<double> normal(0.0, sigmas[i]);
        target.col(i) = (t + normal(rng) * e1 + normal(rng) * e2).normalized();
      }
      o.weights.inverse_variances = true;
      const Eigen::Matrix3d info = est::attitude_covariance(source, sigmas).inverse();
      for (std::size_t s = 0; s < solvers.size(); ++s) {
        const Eigen::Vector3d e = rotkit::so3::minus(solvers[s]->fit(source, target, o).rotation, truth);
        nees[s] += e.dot(info * e);
      }
    }
    bool pass = true;
    for (double& v : nees) {
      v /= trials;
      pass = pass && std::abs(v / 3.0 - 1.0) <= 0.05;
    }
    std::printf("  %-6d", n);
    for (double v : nees) std::printf(" %10.4f", v);
    std::printf(" %10s\n", pass ? "pass" : "FAIL");
  }
  std::printf("\n");
}

// ---- 2. speed --------------------------------------------------------------

// scipy's align_vectors per point (best of 5 timeit repeats, process CPU
// time: bench/estimate_scipy_align.py, which the caller settles or not). `settled`: the Python process gets
// the same allocator settling as this one (glibc tunables), else glibc's
// defaults.
double scipy_ns_per_point(int n, bool settled) {
  const std::string env = settled ? "GLIBC_TUNABLES=glibc.malloc.mmap_threshold=33554432:"
                                    "glibc.malloc.trim_threshold=1073741824 "
                                  : "";
  const std::string cmd = env + "OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 /usr/bin/python3 '" + ROTKIT_SOURCE_DIR +
                          "/bench/estimate_scipy_align.py' " + std::to_string(n) + " 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return NAN;
  char name[64];
  int got_n = 0;
  double per_point = NAN, per_call = NAN;
  if (std::fscanf(pipe, "%63s %d %lf %lf", name, &got_n, &per_point, &per_call) != 4) per_point = NAN;
  pclose(pipe);
  return per_point;
}

struct Row {
  std::string name;
  const char* state;  // "warm", "cold", or "default" (a quoted peer under glibc's defaults)
  Timing t;           // per call, ns
};

// One table: per-unit times (per point or per solve: `unit` divides the
// per-call time), median [min .. max], faults per call, and the ratio of
// each median to the first row's.
// A time with about four significant digits, without exponents.
std::string fixed4(double v) {
  char buf[32];
  const int decimals = v < 10 ? 3 : v < 100 ? 2 : v < 1000 ? 1 : 0;
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

void print_rows(const std::vector<Row>& rows, double unit, const char* unit_name) {
  std::printf("  %-36s %-7s %9s  %-20s %7s %7s\n", "method", "state", unit_name, "[min .. max]", "faults", "ratio");
  const double reference = rows.front().t.median / unit;
  for (const Row& r : rows) {
    const double median = r.t.median / unit;
    const std::string spread =
        r.t.samples > 1 ? "[" + fixed4(r.t.low / unit) + " .. " + fixed4(r.t.high / unit) + "]" : "(one figure)";
    char faults[32] = "-";
    if (std::isfinite(r.t.faults)) std::snprintf(faults, sizeof faults, "%.1f", r.t.faults);
    std::printf("  %-36s %-7s %9s  %-20s %7s %7.2f\n", r.name.c_str(), r.state, fixed4(median).c_str(),
                spread.c_str(), faults, median / reference);
  }
}

void speed_tables(double min_seconds, bool with_scipy, bool settled) {
  std::mt19937_64 rng(99);
  const int n = 100000;
  const Eigen::Matrix3d truth = rotkit::uniform_rotation(rng).toRotationMatrix();
  const Eigen::Matrix3Xd source = gaussian_points(n, rng);
  const Eigen::Matrix3Xd target = ((truth * source).colwise() + Eigen::Vector3d(1, 2, 3)) + 1e-3 * gaussian_points(n, rng);
  opengv::points_t p1, p2;
  for (int i = 0; i < n; ++i) {
    p1.push_back(target.col(i));
    p2.push_back(source.col(i));
  }
  const opengv::point_cloud::PointCloudAdapter adapter(p1, p2);
  est::FitOptions about_origin;
  about_origin.estimate_translation = false;
  const int cold_calls = min_seconds < 0.1 ? 7 : 21;

  std::vector<Row> rows;
  // Each function warm, then cold (the cold row right below its warm one).
  const auto both = [&](const std::string& name, auto fn) {
    rows.push_back({name, "warm", time_warm(fn, min_seconds)});
    rows.push_back({name, "cold", time_cold(fn, cold_calls)});
  };
  both("rotkit kabsch (R, t, stats)", [&] { return est::kabsch(source, target).rmse; });
  both("rotkit kabsch, no translation", [&] { return est::kabsch(source, target, about_origin).rmse; });
  both("rotkit horn", [&] { return est::horn(source, target).rmse; });
  both("rotkit umeyama (R, t, c)", [&] { return est::umeyama(source, target).scale; });
  both("Eigen::umeyama (no scaling)", [&] { return Eigen::umeyama(source, target, false)(0, 0); });
  both("OpenGV threept_arun", [&] { return opengv::point_cloud::threept_arun(adapter)(0, 0); });
  if (with_scipy) {
    Timing warm, defaults;
    warm.median = scipy_ns_per_point(n, true) * n;
    defaults.median = scipy_ns_per_point(n, false) * n;
    rows.push_back({"scipy align_vectors (best of 5)", "warm", warm});
    rows.push_back({"scipy align_vectors, glibc defaults", "default", defaults});
  }
  std::printf("Point-set fit, N = %d: ns per point, median of %d repetitions (warm) or of %d single calls (cold),\n"
              "  [min .. max] of them, minor page faults per call; ratio = median / rotkit kabsch's warm median.\n"
              "  Every call computes R and t (Eigen and OpenGV: the 3x4 [R t]; rotkit also rmse, covariance,\n"
              "  conditioning). Allocator settled for the warm rows: %s.\n",
              n, g_repetitions, cold_calls, settled ? "yes" : "NO (mallopt refused)");
  print_rows(rows, n, "ns/point");
  const double kabsch = rows[0].t.median / n;
  std::printf("  kabsch %s the 2 ns/point target (warm median %.3f)\n\n", kabsch <= 2.0 ? "meets" : "MISSES", kabsch);

  // Wahba with 10 observations.
  const int m = 10;
  Eigen::Matrix3Xd s = gaussian_points(m, rng);
  s.colwise().normalize();
  Eigen::Matrix3Xd t = truth * s + 1e-3 * gaussian_points(m, rng);
  t.colwise().normalize();
  // Every least-squares Wahba solver of the registry (through its entry
  // point), quest first: the ratios are to it.
  std::vector<Row> wahba;
  const est::SolverOptions defaults;
  const est::FitSolver& quest = est::find_solver("quest");
  wahba.push_back({quest.name, "warm", time_warm([&] { return quest.fit(s, t, defaults).rmse; }, min_seconds)});
  for (const est::FitSolver& solver : est::fit_solvers()) {
    if (solver.kind != est::SolverKind::directions || solver.robust || &solver == &quest) continue;
    wahba.push_back(
        {solver.name, "warm", time_warm([&] { return solver.fit(s, t, defaults).rmse; }, min_seconds)});
  }
  wahba.push_back({"kabsch about the origin", "warm",
                   time_warm([&] { return est::kabsch(s, t, about_origin).rmse; }, min_seconds)});
  opengv::points_t q1, q2;
  for (int i = 0; i < m; ++i) {
    q1.push_back(t.col(i));
    q2.push_back(s.col(i));
  }
  const opengv::point_cloud::PointCloudAdapter small(q1, q2);
  wahba.push_back({"OpenGV threept_arun (peer)", "warm",
                   time_warm([&] { return opengv::point_cloud::threept_arun(small)(0, 0); }, min_seconds)});
  wahba.push_back({"Eigen::umeyama (peer)", "warm",
                   time_warm([&] { return Eigen::umeyama(s, t, false)(0, 0); }, min_seconds)});
  if (with_scipy) {
    Timing scipy;
    scipy.median = scipy_ns_per_point(m, true) * m;
    wahba.push_back({"scipy align_vectors (best of 5)", "warm", scipy});
  }
  std::printf("Wahba solve, 10 observations: ns per solve, median of %d repetitions [min .. max]; ratio to quest.\n"
              "  Warm only: a solve allocates a few hundred bytes at most (thread cache, no page faults).\n"
              "  rotkit's solves include the checks, conditioning, rmse and covariance; the peers' R (and t).\n",
              g_repetitions);
  print_rows(wahba, 1.0, "ns");
  const Timing& q = wahba[0].t;
  std::printf("  quest %s the 300 ns target (median %.1f ns, repetitions %.1f .. %.1f)\n",
              q.median < 300.0 ? "meets" : "MISSES", q.median, q.low, q.high);
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  // Before any allocation of the benchmarks: every warm row then runs in
  // the settled state.
  const bool settled = settle_allocator();
  accuracy_table(quick ? 200 : 4000);
  speed_tables(quick ? 0.02 : 0.2, true, settled);
  std::printf("(sink %g)\n", static_cast<double>(g_sink) * 0.0);
  return 0;
}
