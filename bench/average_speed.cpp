// rotkit::average speed per sample, on clustered readings (10 degrees
// Gaussian about a random centre) and on readings uniform over SO(3), with
// peers timed in the same run:
//   - quaternion-eigen and chordal accumulation (N = 10^6) beside a naive
//     Eigen-only loop (Matrix4d K += q q^T / Matrix3d M += R(q)) and scipy's
//     Rotation.mean (bench/scripts/average_scipy_mean.py, /usr/bin/python3,
//     clustered input);
//     both ways a stream is fed: add() sample by sample, where the sums live
//     in the object (a load and a store per sum and sample), and add(span) a
//     block at a time, in registers;
//   - the batch closed-form means with every statistic (residuals, RMS,
//     median, max, scatter, standard error, uniqueness ball) and with
//     MeanOptions::rotation_only, as ratios to their accumulation (target:
//     at most 3x on both inputs; the accumulation is the faster of the
//     block add and the rotation_only mean, the same sums: judged against
//     the per-sample add, which is slower, the target would be easier than
//     the issue meant), and core's batched residual kernel alone
//     (detail/residual_kernels.h: the share of the statistics pass that the
//     vectorized kernel speeds up);
//   - the Karcher and L1 iterations per sample per iteration, from the
//     difference of two runs with different iteration caps (tolerance 0), so
//     that the one-off passes (start, statistics, uniqueness) cancel; the
//     whole Karcher call (targets: 25 ns/sample clustered; on uniform input at
//     most 10 iterations' worth).
// Each figure is the fastest of several runs, in thread CPU time (the
// closed forms' ratios from runs alternating round by round); scipy's
// script times with wall-clock timeit (best of 5). Plain program:
//   rotkit_bench_average_speed [N]
#include <algorithm>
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
#include "rotkit/core/detail/residual_kernels.h"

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

// The fastest of `rounds` runs of each of `runs`, called in turn (one run of
// each per round): the ratios of these figures are of runs made at the same
// times, so that a slow stretch of a shared machine (this host's steal time
// comes in bursts of seconds) slows both sides of a ratio alike, where
// timing one block of runs after another put it on one side only (the same
// build gave 2.85 and 3.80 for one ratio on two runs a minute apart).
std::vector<double> best_seconds_alternating(const std::vector<std::function<void()>>& runs, int rounds) {
  std::vector<double> best(runs.size(), 1e300);
  for (int r = 0; r < rounds; ++r) {
    for (std::size_t j = 0; j < runs.size(); ++j) {
      const double t0 = cpu_seconds();
      runs[j]();
      best[j] = std::min(best[j], cpu_seconds() - t0);
    }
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

const char* verdict(bool met) { return met ? "met" : "NOT met"; }

struct InputFigures {
  double eigen_acc = 0, chordal_acc = 0;              // add() sample by sample
  double eigen_block = 0, chordal_block = 0;          // add(span)
};

// Everything for one input set; returns the accumulators' figures.
InputFigures run_input(const char* label, const avg::Samples& samples, bool clustered) {
  const long n = static_cast<long>(samples.size());
  const double per = 1e9 / static_cast<double>(n);
  std::printf("\n=== %s input, N = %ld ===\n", label, n);
  std::printf("%-52s %12s\n", "closed forms", "ns/sample");
  InputFigures f;
  f.eigen_acc = per * best_seconds([&] {
    avg::QuaternionEigenAccumulator acc;
    for (const auto& q : samples) acc.add(q);
    g_sink = g_sink + acc.result().rotation.w();
  });
  f.chordal_acc = per * best_seconds([&] {
    avg::ChordalAccumulator acc;
    for (const auto& q : samples) acc.add(q);
    g_sink = g_sink + acc.result().rotation.w();
  });
  avg::MeanOptions rotation_only;
  rotation_only.rotation_only = true;
  avg::MeanResult eigen_result, chordal_result;
  // The ratios' figures alternating (best_seconds_alternating): the block
  // add, rotation_only and all statistics of each mean, round by round.
  const std::vector<double> closed = best_seconds_alternating(
      {[&] {
         avg::QuaternionEigenAccumulator acc;
         acc.add(avg::SampleSpan(samples));
         g_sink = g_sink + acc.result().rotation.w();
       },
       [&] { g_sink = g_sink + avg::quaternion_eigen_mean(samples, {}, rotation_only).rotation.w(); },
       [&] { eigen_result = avg::quaternion_eigen_mean(samples, {}); },
       [&] {
         avg::ChordalAccumulator acc;
         acc.add(avg::SampleSpan(samples));
         g_sink = g_sink + acc.result().rotation.w();
       },
       [&] { g_sink = g_sink + avg::chordal_mean(samples, {}, rotation_only).rotation.w(); },
       [&] { chordal_result = avg::chordal_mean(samples, {}); }},
      3 * kRepeats);  // ~1 s in all; the fastest of more rounds is steadier where the machine is shared
  f.eigen_block = per * closed[0];
  const double eigen_rot = per * closed[1], eigen_full = per * closed[2];
  f.chordal_block = per * closed[3];
  const double chordal_rot = per * closed[4], chordal_full = per * closed[5];
  // core's batched residual kernel over every sample (what the statistics pass calls, chunk by chunk).
  const Eigen::Quaterniond m_conj = eigen_result.rotation.conjugate();
  std::vector<double> rotvecs(3 * 256), angles(samples.size());
  const double kernel = per * best_seconds([&] {
    for (long first = 0; first < n; first += 256) {
      const long len = std::min(256L, n - first);
      rotkit::detail::residual_rotvecs(m_conj, samples.data() + first, static_cast<std::size_t>(len), rotvecs.data(),
                                       angles.data() + first);
    }
    g_sink = g_sink + angles[0];
  });
  std::printf("%-52s %12.3f\n", "QuaternionEigenAccumulator, add() per sample", f.eigen_acc);
  std::printf("%-52s %12.3f\n", "QuaternionEigenAccumulator, add(span)", f.eigen_block);
  std::printf("%-52s %12.3f\n", "ChordalAccumulator (quaternions), add() per sample", f.chordal_acc);
  std::printf("%-52s %12.3f\n", "ChordalAccumulator (quaternions), add(span)", f.chordal_block);
  std::printf("%-52s %12.3f\n", "quaternion_eigen_mean, rotation_only", eigen_rot);
  std::printf("%-52s %12.3f\n", "quaternion_eigen_mean, all statistics", eigen_full);
  std::printf("%-52s %12.3f\n", "chordal_mean, rotation_only", chordal_rot);
  std::printf("%-52s %12.3f\n", "chordal_mean, all statistics", chordal_full);
  std::printf("%-52s %12.3f\n", "  of which core residual_rotvecs kernel alone", kernel);
  std::printf("  (uniqueness: quat-eigen unique %d, within ball %d, enclosing radius %.1f deg; %s)\n",
              eigen_result.uniqueness.unique, eigen_result.uniqueness.within_uniqueness_ball,
              eigen_result.uniqueness.enclosing_radius_rad * rotkit::kDegreesPerRadian,
              eigen_result.uniqueness.reason.empty() ? "no reason" : eigen_result.uniqueness.reason.substr(0, 90).c_str());
  const double eigen_accumulation = std::min(f.eigen_block, eigen_rot);
  const double chordal_accumulation = std::min(f.chordal_block, chordal_rot);
  const double eigen_ratio = eigen_full / eigen_accumulation, chordal_ratio = chordal_full / chordal_accumulation;
  std::printf("ratios to the accumulation (the faster of add(span) and rotation_only; target <= 3 with all statistics)\n");
  std::printf("  quaternion_eigen_mean all stats / accumulation : %6.2f  %s  (%.2f of add() per sample)\n", eigen_ratio,
              verdict(eigen_ratio <= 3), eigen_full / f.eigen_acc);
  std::printf("  chordal_mean all stats          / accumulation : %6.2f  %s  (%.2f of add() per sample)\n",
              chordal_ratio, verdict(chordal_ratio <= 3), chordal_full / f.chordal_acc);
  std::printf("  residual kernel alone           / accumulation : %6.2f\n", kernel / eigen_accumulation);

  // Iterations: tolerance 0 runs max_iterations updates (clustered), or up
  // to the stall rule (uniform input, which cannot stop before 3 updates).
  const int cap_lo = clustered ? 2 : 1, cap_hi = clustered ? 12 : 3;
  auto per_iteration = [&](const std::function<avg::MeanResult(const avg::MeanOptions&)>& run, int* it_lo, int* it_hi) {
    avg::MeanOptions lo, hi;
    lo.tolerance_rad = hi.tolerance_rad = 0;
    lo.max_iterations = cap_lo;
    hi.max_iterations = cap_hi;
    *it_lo = run(lo).iterations;
    *it_hi = run(hi).iterations;
    const double t_lo = best_seconds([&] { g_sink = g_sink + run(lo).rotation.w(); }, 3);
    const double t_hi = best_seconds([&] { g_sink = g_sink + run(hi).rotation.w(); }, 3);
    return (t_hi - t_lo) * 1e9 / (static_cast<double>(n) * (*it_hi - *it_lo));
  };
  int k_lo = 0, k_hi = 0;
  double karcher_it =
      per_iteration([&](const avg::MeanOptions& o) { return avg::karcher_mean(samples, {}, o); }, &k_lo, &k_hi);
  // One update is a pass of core's weighted residual sums plus an exp: on
  // uniform input (which stalls after 3 updates whatever the cap) the
  // difference of two runs is within the noise of the one-off passes, so
  // the update is timed as that pass directly.
  const double update_pass = per * best_seconds([&] {
    g_sink = g_sink + rotkit::detail::residual_sums(m_conj, samples.data(), samples.size(), nullptr).angle_sq_sum;
  });
  const bool difference_measured = karcher_it > 0.5 * update_pass;
  if (!difference_measured) karcher_it = update_pass;
  avg::MeanResult karcher;
  const double karcher_total = per * best_seconds([&] { karcher = avg::karcher_mean(samples); }, 3);
  const double karcher_rot =
      per * best_seconds([&] { g_sink = g_sink + avg::karcher_mean(samples, {}, rotation_only).rotation.w(); }, 3);
  std::printf("\n%-52s %12s\n", "iterative means", "ns/sample");
  if (difference_measured) {
    std::printf("%-52s %12.3f  (iterations %d vs %d; one residual-sums pass: %.3f)\n", "karcher_mean, per update",
                karcher_it, k_hi, k_lo, update_pass);
  } else {
    std::printf("%-52s %12.3f  (one residual-sums pass; the difference of %d and %d iterations was noise)\n",
                "karcher_mean, per update", karcher_it, k_hi, k_lo);
  }
  std::printf("%-52s %12.3f  (%d iterations, converged %s)\n", "karcher_mean, whole call, default options",
              karcher_total, karcher.iterations, karcher.converged ? "yes" : "no");
  std::printf("%-52s %12.3f\n", "karcher_mean, whole call, rotation_only", karcher_rot);
  if (clustered) {
    int l_lo = 0, l_hi = 0;
    const double l1_it =
        per_iteration([&](const avg::MeanOptions& o) { return avg::l1_median(samples, {}, o); }, &l_lo, &l_hi);
    avg::MeanResult l1, nlerp, huber;
    const double l1_total = per * best_seconds([&] { l1 = avg::l1_median(samples); }, 1);
    const double nlerp_total = per * best_seconds([&] { nlerp = avg::nlerp_mean(samples); }, 3);
    const double huber_total = per * best_seconds([&] { huber = avg::robust_mean(samples); }, 1);
    std::printf("%-52s %12.3f  (iterations %d vs %d)\n", "l1_median, per update", l1_it, l_hi, l_lo);
    std::printf("%-52s %12.3f  (%d iterations)\n", "l1_median, whole call", l1_total, l1.iterations);
    std::printf("%-52s %12.3f\n", "nlerp_mean, whole call", nlerp_total);
    std::printf("%-52s %12.3f  (%d iterations)\n", "robust_mean (huber 5 deg), whole call", huber_total,
                huber.iterations);
    std::printf("  target: Karcher whole call <= 25 ns/sample: %s\n", verdict(karcher_total <= 25));
  } else {
    const double worth = karcher_total / karcher_it;
    std::printf("  Karcher whole call = %.1f iterations' worth; target <= 10: %s\n", worth, verdict(worth <= 10));
    if (!karcher.uniqueness.reason.empty()) std::printf("  (reason: %.160s...)\n", karcher.uniqueness.reason.c_str());
  }
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 1000000;
  std::mt19937_64 rng(2024);
  const Eigen::Quaterniond center = rotkit::uniform_rotation(rng);
  avg::Samples clustered(n), uniform(n);
  for (auto& q : clustered) q = rotkit::perturb_gaussian(center, 10 * rotkit::kRadiansPerDegree, rng);
  for (auto& q : uniform) q = rotkit::uniform_rotation(rng);
  avg::Weights weights(n);
  for (auto& w : weights) w = std::uniform_real_distribution<double>(0.5, 2.0)(rng);
  const double per = 1e9 / static_cast<double>(n);

  std::printf("rotkit::average speed, N = %ld samples, fastest of several runs (thread CPU time)\n", n);
  const InputFigures c = run_input("clustered (10 deg)", clustered, true);
  run_input("uniform over SO(3)", uniform, false);

  // Peers on the clustered input: the loops one writes with Eigen alone, and scipy.
  const double eigen_acc_w = per * best_seconds([&] {
    avg::QuaternionEigenAccumulator acc;
    for (long i = 0; i < n; ++i) acc.add(clustered[i], weights[i]);
    g_sink = g_sink + acc.result().rotation.w();
  });
  const double naive_eigen = per * best_seconds([&] {
    Eigen::Matrix4d k = Eigen::Matrix4d::Zero();
    for (const auto& q : clustered) k.noalias() += q.coeffs() * q.coeffs().transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(k);
    g_sink = g_sink + solver.eigenvectors()(3, 3);
  });
  const double naive_chordal = per * best_seconds([&] {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (const auto& q : clustered) m.noalias() += q.toRotationMatrix();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    g_sink = g_sink + (svd.matrixU() * svd.matrixV().transpose())(0, 0);
  });
  const double weighted_full = per * best_seconds([&] { g_sink = g_sink + avg::quaternion_eigen_mean(clustered, weights).rotation.w(); }, 3);
  const double scipy = scipy_ns_per_sample(n);
  std::printf("\n=== peers (clustered input) ===\n");
  std::printf("%-52s %12.3f\n", "QuaternionEigenAccumulator, weighted", eigen_acc_w);
  std::printf("%-52s %12.3f\n", "quaternion_eigen_mean, weighted, all statistics", weighted_full);
  std::printf("%-52s %12.3f\n", "peer: Eigen Matrix4d K += q q^T + eigensolver", naive_eigen);
  std::printf("%-52s %12.3f\n", "peer: Eigen Matrix3d M += R(q) + SVD", naive_chordal);
  if (scipy > 0) {
    std::printf("%-52s %12.3f\n", "peer: scipy Rotation.mean (same N)", scipy);
  } else {
    std::printf("%-52s %12s\n", "peer: scipy Rotation.mean", "unavailable");
  }
  std::printf("ratios (lower is faster for rotkit)\n");
  std::printf("  quat-eigen accumulator / Eigen naive loop : %.3f add(span), %.3f add() per sample\n",
              c.eigen_block / naive_eigen, c.eigen_acc / naive_eigen);
  std::printf("  chordal accumulator    / Eigen naive loop : %.3f add(span), %.3f add() per sample\n",
              c.chordal_block / naive_chordal, c.chordal_acc / naive_chordal);
  std::printf("  weighted mean all stats / weighted accumulator : %.2f\n", weighted_full / eigen_acc_w);
  if (scipy > 0) {
    std::printf("  quat-eigen accumulator / scipy mean       : %.4f  (scipy %.1fx slower; add() per sample: %.1fx)\n",
                c.eigen_block / scipy, scipy / c.eigen_block, scipy / c.eigen_acc);
  }
  std::printf("  target: <= 2 ns/sample for both accumulators: add(span) %s, add() per sample %s\n",
              verdict(c.eigen_block <= 2 && c.chordal_block <= 2), verdict(c.eigen_acc <= 2 && c.chordal_acc <= 2));
  return g_sink == 12345.678 ? 1 : 0;
}
