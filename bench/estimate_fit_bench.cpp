// rotkit::estimate benchmarks, peers in the same run:
//   1. accuracy of the Wahba solvers against Shuster's covariance P: the mean
//      normalized squared error e^T P^-1 e (3 for an efficient, consistent
//      estimator) for 3, 10 and 1000 observations;
//   2. speed: Kabsch per point at N = 10^5 beside Eigen's umeyama, OpenGV's
//      threept_arun and scipy's align_vectors (timed through
//      bench/estimate_scipy_align.py with /usr/bin/python3), ratios printed;
//      Wahba solves with 10 observations.
// Plain program (thread CPU time, best of 7 repeats of >= 0.2 s loops; scipy
// by process time), so that the ratio table is computed from the same run.
//   rotkit_bench_estimate [--quick]
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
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
struct ThreadCpuClock {
  using duration = std::chrono::nanoseconds;
  using time_point = std::chrono::time_point<ThreadCpuClock>;
  static time_point now() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return time_point(duration(static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec));
  }
};

// Best CPU time per call, in ns, of `fn` over `repeats` loops of >= min_seconds.
double ns_per_call(const std::function<double()>& fn, double min_seconds, int repeats = 7) {
  using clock = ThreadCpuClock;
  long long calls = 1;
  for (;;) {  // calibrate the loop length
    const auto t0 = clock::now();
    for (long long i = 0; i < calls; ++i) g_sink = g_sink + fn();
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    if (s >= min_seconds) break;
    calls = s > 0 ? std::max(calls * 2, static_cast<long long>(calls * min_seconds / s * 1.1)) : calls * 10;
  }
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = clock::now();
    for (long long i = 0; i < calls; ++i) g_sink = g_sink + fn();
    best = std::min(best, std::chrono::duration<double, std::nano>(clock::now() - t0).count() / calls);
  }
  return best;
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

double scipy_ns_per_point(int n) {
  const std::string cmd = std::string("OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 /usr/bin/python3 '") + ROTKIT_SOURCE_DIR +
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

void speed_tables(double min_seconds, bool with_scipy) {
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

  struct Row {
    const char* name;
    double ns;
  };
  std::vector<Row> rows = {
      {"rotkit kabsch (R, t, stats)", ns_per_call([&] { return est::kabsch(source, target).rmse; }, min_seconds)},
      {"rotkit kabsch, no translation",
       ns_per_call([&] { return est::kabsch(source, target, about_origin).rmse; }, min_seconds)},
      {"rotkit horn", ns_per_call([&] { return est::horn(source, target).rmse; }, min_seconds)},
      {"rotkit umeyama (R, t, c)", ns_per_call([&] { return est::umeyama(source, target).scale; }, min_seconds)},
      {"Eigen::umeyama (no scaling)",
       ns_per_call([&] { return Eigen::umeyama(source, target, false)(0, 0); }, min_seconds)},
      {"OpenGV threept_arun",
       ns_per_call([&] { return opengv::point_cloud::threept_arun(adapter)(0, 0); }, min_seconds)},
  };
  const double scipy = with_scipy ? scipy_ns_per_point(n) : NAN;
  const double kabsch = rows[0].ns / n;
  std::printf("Point-set fit, N = %d (ns per point; ratio = peer / rotkit kabsch; target <= 2 ns/point)\n", n);
  std::printf("  %-34s %10s %8s\n", "method", "ns/point", "ratio");
  for (const Row& r : rows) std::printf("  %-34s %10.3f %8.2f\n", r.name, r.ns / n, r.ns / n / kabsch);
  std::printf("  %-34s %10.3f %8.2f\n", "scipy Rotation.align_vectors", scipy, scipy / kabsch);
  std::printf("  kabsch %s the 2 ns/point target\n\n", kabsch <= 2.0 ? "meets" : "MISSES");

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
  wahba.push_back({quest.name, ns_per_call([&] { return quest.fit(s, t, defaults).rmse; }, min_seconds)});
  for (const est::FitSolver& solver : est::fit_solvers()) {
    if (solver.kind != est::SolverKind::directions || solver.robust || &solver == &quest) continue;
    wahba.push_back({solver.name, ns_per_call([&] { return solver.fit(s, t, defaults).rmse; }, min_seconds)});
  }
  wahba.push_back(
      {"kabsch about the origin", ns_per_call([&] { return est::kabsch(s, t, about_origin).rmse; }, min_seconds)});
  opengv::points_t q1, q2;
  for (int i = 0; i < m; ++i) {
    q1.push_back(t.col(i));
    q2.push_back(s.col(i));
  }
  const opengv::point_cloud::PointCloudAdapter small(q1, q2);
  wahba.push_back({"OpenGV threept_arun (peer)",
                   ns_per_call([&] { return opengv::point_cloud::threept_arun(small)(0, 0); }, min_seconds)});
  wahba.push_back({"Eigen::umeyama (peer)", ns_per_call([&] { return Eigen::umeyama(s, t, false)(0, 0); }, min_seconds)});
  const double scipy_small = with_scipy ? scipy_ns_per_point(m) * m : NAN;
  std::printf("Wahba solve, 10 observations (ns per solve, with conditioning, rmse, covariance; target < 300 ns)\n");
  std::printf("  %-34s %10s %8s\n", "method", "ns", "ratio");
  for (const Row& r : wahba) std::printf("  %-34s %10.1f %8.2f\n", r.name, r.ns, r.ns / wahba[0].ns);
  std::printf("  %-34s %10.1f %8.2f\n", "scipy Rotation.align_vectors (peer)", scipy_small, scipy_small / wahba[0].ns);
  std::printf("  quest %s the 300 ns target\n", wahba[0].ns < 300.0 ? "meets" : "MISSES");
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  accuracy_table(quick ? 200 : 4000);
  speed_tables(quick ? 0.02 : 0.2, true);
  std::printf("(sink %g)\n", static_cast<double>(g_sink) * 0.0);
  return 0;
}
