// rotkit::average speed per sample, with peers timed in the same run:
//   - quaternion-eigen and chordal accumulation (N = 10^6) beside a naive
//     Eigen-only loop (Matrix4d K += q q^T / Matrix3d M += R(q)) and scipy's
//     Rotation.mean (bench/scripts/average_scipy_mean.py, /usr/bin/python3);
//   - the Karcher and L1 iterations per sample per iteration, from the
//     difference of two runs with different iteration caps (tolerance 0), so
//     that the one-off passes (start, statistics, uniqueness) cancel.
// Each figure is the fastest of kRepeats runs, in thread CPU time; scipy's
// script times with wall-clock timeit (best of 5). Plain program:
//   rotkit_bench_average_speed [N]
#include <algorithm>
#include <array>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "rotkit/average/average.h"
#include "rotkit/core/core.h"

namespace {

namespace avg = rotkit::average;
constexpr int kRepeats = 7;
volatile double g_sink = 0;

// Thread CPU time, not wall time: on a shared machine the wall clock also
// counts the time this thread waits for a core.
double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double best_seconds(const std::function<void()>& run, int repeats = kRepeats) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = cpu_seconds();
    run();
    best = std::min(best, cpu_seconds() - t0);
  }
  return best;
}

double scipy_ns_per_sample(long n) {
  const std::string cmd = std::string("/usr/bin/python3 '") + ROTKIT_SOURCE_DIR +
                          "/bench/scripts/average_scipy_mean.py' " + std::to_string(n) + " 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return -1;
  char name[64];
  long count = 0;
  double ns = -1;
  if (std::fscanf(pipe, "%63s %ld %lf", name, &count, &ns) != 3) ns = -1;
  pclose(pipe);
  return ns;
}

}  // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 1000000;
  std::mt19937_64 rng(2024);
  const Eigen::Quaterniond center = rotkit::uniform_rotation(rng);
  avg::Samples samples(n);
  for (auto& q : samples) q = rotkit::perturb_gaussian(center, 10 * rotkit::kRadiansPerDegree, rng);
  avg::Weights weights(n);
  for (auto& w : weights) w = std::uniform_real_distribution<double>(0.5, 2.0)(rng);
  const double per = 1e9 / static_cast<double>(n);

  std::printf("rotkit::average speed, N = %ld samples (10 deg spread), fastest of %d runs (thread CPU time)\n\n", n, kRepeats);
  std::printf("%-44s %12s\n", "accumulation (add every sample, read the mean)", "ns/sample");

  const double eigen_acc = per * best_seconds([&] {
    avg::QuaternionEigenAccumulator acc;
    for (const auto& q : samples) acc.add(q);
    g_sink = g_sink + acc.result().rotation.w();
  });
  const double eigen_acc_w = per * best_seconds([&] {
    avg::QuaternionEigenAccumulator acc;
    for (long i = 0; i < n; ++i) acc.add(samples[i], weights[i]);
    g_sink = g_sink + acc.result().rotation.w();
  });
  const double chordal_acc = per * best_seconds([&] {
    avg::ChordalAccumulator acc;
    for (const auto& q : samples) acc.add(q);
    g_sink = g_sink + acc.result().rotation.w();
  });
  const double chordal_acc_w = per * best_seconds([&] {
    avg::ChordalAccumulator acc;
    for (long i = 0; i < n; ++i) acc.add(samples[i], weights[i]);
    g_sink = g_sink + acc.result().rotation.w();
  });
  // Peers: the loops one writes with Eigen alone.
  const double naive_eigen = per * best_seconds([&] {
    Eigen::Matrix4d k = Eigen::Matrix4d::Zero();
    for (const auto& q : samples) k.noalias() += q.coeffs() * q.coeffs().transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(k);
    g_sink = g_sink + solver.eigenvectors()(3, 3);
  });
  const double naive_chordal = per * best_seconds([&] {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (const auto& q : samples) m.noalias() += q.toRotationMatrix();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    g_sink = g_sink + (svd.matrixU() * svd.matrixV().transpose())(0, 0);
  });
  const double batch_eigen = per * best_seconds([&] { g_sink = g_sink + avg::quaternion_eigen_mean(samples).rotation.w(); }, 3);
  const double scipy = scipy_ns_per_sample(n);

  std::printf("%-44s %12.3f\n", "rotkit QuaternionEigenAccumulator", eigen_acc);
  std::printf("%-44s %12.3f\n", "rotkit QuaternionEigenAccumulator, weighted", eigen_acc_w);
  std::printf("%-44s %12.3f\n", "rotkit ChordalAccumulator (quaternions)", chordal_acc);
  std::printf("%-44s %12.3f\n", "rotkit ChordalAccumulator, weighted", chordal_acc_w);
  std::printf("%-44s %12.3f\n", "peer: Eigen Matrix4d K += q q^T + eigensolver", naive_eigen);
  std::printf("%-44s %12.3f\n", "peer: Eigen Matrix3d M += R(q) + SVD", naive_chordal);
  if (scipy > 0) {
    std::printf("%-44s %12.3f\n", "peer: scipy Rotation.mean (same N)", scipy);
  } else {
    std::printf("%-44s %12s\n", "peer: scipy Rotation.mean", "unavailable");
  }
  std::printf("%-44s %12.3f\n", "rotkit quaternion_eigen_mean (batch + stats)", batch_eigen);
  std::printf("\nratios (lower is faster for rotkit)\n");
  std::printf("  quat-eigen accumulator / Eigen naive loop : %.3f\n", eigen_acc / naive_eigen);
  std::printf("  chordal accumulator    / Eigen naive loop : %.3f\n", chordal_acc / naive_chordal);
  if (scipy > 0) {
    std::printf("  quat-eigen accumulator / scipy mean       : %.4f  (scipy %.1fx slower)\n", eigen_acc / scipy,
                scipy / eigen_acc);
    std::printf("  chordal accumulator    / scipy mean       : %.4f\n", chordal_acc / scipy);
  }
  std::printf("  target: <= 2 ns/sample for both accumulators: %s\n",
              eigen_acc <= 2 && chordal_acc <= 2 ? "met" : "NOT met");

  // Iterations: tolerance 0 runs exactly max_iterations updates.
  auto per_iteration = [&](const std::function<avg::MeanResult(const avg::MeanOptions&)>& run, int* it_lo, int* it_hi) {
    avg::MeanOptions lo, hi;
    lo.tolerance_rad = hi.tolerance_rad = 0;
    lo.max_iterations = 2;
    hi.max_iterations = 12;
    *it_lo = run(lo).iterations;
    *it_hi = run(hi).iterations;
    const double t_lo = best_seconds([&] { g_sink = g_sink + run(lo).rotation.w(); }, 3);
    const double t_hi = best_seconds([&] { g_sink = g_sink + run(hi).rotation.w(); }, 3);
    return (t_hi - t_lo) * 1e9 / (static_cast<double>(n) * (*it_hi - *it_lo));
  };
  int k_lo = 0, k_hi = 0, l_lo = 0, l_hi = 0;
  const double karcher = per_iteration([&](const avg::MeanOptions& o) { return avg::karcher_mean(samples, {}, o); }, &k_lo, &k_hi);
  const double l1 = per_iteration([&](const avg::MeanOptions& o) { return avg::l1_median(samples, {}, o); }, &l_lo, &l_hi);
  avg::MeanResult converged_karcher;
  const double karcher_total = best_seconds([&] { converged_karcher = avg::karcher_mean(samples); }, 3);
  std::printf("\n%-44s %12s\n", "iterative means", "ns/sample/it");
  std::printf("%-44s %12.3f  (iterations %d vs %d)\n", "rotkit karcher_mean, per update", karcher, k_hi, k_lo);
  std::printf("%-44s %12.3f  (iterations %d vs %d)\n", "rotkit l1_median, per update", l1, l_hi, l_lo);
  std::printf("%-44s %12.3f  ns/sample for the whole call (%d iterations, converged %s)\n",
              "rotkit karcher_mean, default options", karcher_total * per, converged_karcher.iterations,
              converged_karcher.converged ? "yes" : "no");
  std::printf("  target: Karcher <= 10 ns/sample/iteration: %s\n", karcher <= 10 ? "met" : "NOT met");
  return g_sink == 12345.678 ? 1 : 0;
}
