// Speed of rotkit::estimate's trajectory evaluation on a 1e6-pose pair:
// association by timestamp, SE(3) alignment (Kabsch), APE, and RPE (delta 1
// frame, every pair), timed step by step and as the whole evaluation.
// Usage: rotkit_bench_trajectory_evaluation [POSES [RUNS]]   (default 1000000 poses, best of 3 runs;
// target < 1 s)
// Cold, as a one-shot evaluation of two trajectory files is: every step
// allocates its outputs (vectors of 1e6 entries, 8 to 72 MB, above glibc's
// mmap threshold), so each run faults in fresh pages and the times include
// that; the page faults per run are printed. No peer is timed here.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>

#include <sys/resource.h>

#include <Eigen/Geometry>

#include "rotkit/estimate/trajectory_evaluation.h"

namespace {

// Wall time and this process's CPU time: on a shared, loaded machine the CPU
// time is the figure to compare with the target (the wall time waits for others).
struct Stamp {
  std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
  std::clock_t cpu = std::clock();
};
struct Span {
  double wall, cpu;
};
Span since(const Stamp& t0) {
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0.wall).count(),
          static_cast<double>(std::clock() - t0.cpu) / CLOCKS_PER_SEC};
}

long minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace rotkit::estimate;
  const std::size_t n = argc > 1 ? static_cast<std::size_t>(std::strtoull(argv[1], nullptr, 10)) : 1000000;
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
  std::mt19937_64 rng(42);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> jitter(-0.002, 0.002);
  // Reference at 100 Hz along a wandering path; the estimate: a rigid motion of it, noise, 2 ms clock jitter.
  Trajectory ref, est;
  ref.times_s.reserve(n);
  ref.rotations.reserve(n);
  ref.positions.reserve(n);
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  const Eigen::Quaterniond s_rot(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Vector3d s_t(3, -2, 1);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 1.0e9 + 0.01 * static_cast<double>(i);
    ref.times_s.push_back(t);
    ref.rotations.push_back(q);
    ref.positions.push_back(p);
    const Eigen::Vector3d w = 0.01 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    est.times_s.push_back(t + jitter(rng));
    est.rotations.push_back((s_rot * q * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()))).normalized());
    est.positions.push_back(s_rot * (p + 0.01 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng))) + s_t);
    q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(0.005, Eigen::Vector3d(std::sin(1e-4 * i), 0.3, 1).normalized())))
            .normalized();
    p += q * Eigen::Vector3d(0.01, 0, 0);
  }
  std::printf("trajectory evaluation, %zu poses per trajectory, best of %d runs (the machine may be shared);\n"
              "  cold (at 1e6 poses): every step allocates its outputs in fresh pages each run, page faults included\n",
              n, repeats);
  const long faults_before = minor_faults();
  auto best = [](Span& acc, const Span& s) {
    acc.wall = std::min(acc.wall, s.wall);
    acc.cpu = std::min(acc.cpu, s.cpu);
  };
  Span t_assoc{1e30, 1e30}, t_align{1e30, 1e30}, t_ape{1e30, 1e30}, t_rpe{1e30, 1e30};
  Association a;
  Alignment al;
  ErrorStatistics ape_stats, rpe_stats;
  std::size_t rpe_pairs = 0;
  for (int run = 0; run < repeats; ++run) {
    Stamp t0;
    a = associate(ref, est);
    best(t_assoc, since(t0));
    Trajectory mr, me;
    for (std::size_t k = 0; k < a.size(); ++k) {
      mr.times_s.push_back(ref.times_s[a.reference_index[k]]);
      mr.rotations.push_back(ref.rotations[a.reference_index[k]]);
      mr.positions.push_back(ref.positions[a.reference_index[k]]);
      me.rotations.push_back(est.rotations[a.estimate_index[k]]);
      me.positions.push_back(est.positions[a.estimate_index[k]]);
    }
    me.times_s = mr.times_s;
    AlignmentOptions ao;
    ao.kind = AlignmentKind::se3;
    t0 = Stamp();
    al = align(mr, me, ao);
    const Trajectory aligned = apply_alignment(al, me);
    best(t_align, since(t0));
    t0 = Stamp();
    const PoseErrors ape = absolute_pose_errors(mr, aligned);
    ape_stats = error_statistics(ape.translation_m);
    best(t_ape, since(t0));
    t0 = Stamp();
    const PoseErrors rpe = relative_pose_errors(mr, aligned, RpeOptions{});
    rpe_stats = error_statistics(rpe.translation_m);
    best(t_rpe, since(t0));
    rpe_pairs = rpe.size();
  }
  std::printf("  minor page faults per run (all steps): %.0f\n",
              static_cast<double>(minor_faults() - faults_before) / repeats);
  std::printf("  step               cpu (s)  wall (s)\n");
  std::printf("  association        %7.3f  %7.3f  (%zu matched)\n", t_assoc.cpu, t_assoc.wall, a.size());
  std::printf("  SE(3) alignment    %7.3f  %7.3f  (Kabsch, rmse %.4f m)\n", t_align.cpu, t_align.wall, al.rmse_m);
  std::printf("  APE + statistics   %7.3f  %7.3f  (translation rmse %.4f m)\n", t_ape.cpu, t_ape.wall, ape_stats.rmse);
  std::printf("  RPE + statistics   %7.3f  %7.3f  (delta 1 frame, %zu pairs, rmse %.4f m)\n", t_rpe.cpu, t_rpe.wall,
              rpe_pairs, rpe_stats.rmse);
  std::printf("  steps total        %7.3f  %7.3f\n", t_assoc.cpu + t_align.cpu + t_ape.cpu + t_rpe.cpu,
              t_assoc.wall + t_align.wall + t_ape.wall + t_rpe.wall);

  // The whole library call, as `rotkit evaluate` makes it (APE and RPE each a call: each
  // associates, copies the matched poses and aligns again, and checks every input pose).
  EvaluationOptions o;
  o.alignment.kind = AlignmentKind::se3;
  Span t_eval_ape{1e30, 1e30}, t_eval_rpe{1e30, 1e30};
  std::size_t ape_poses = 0, rpe_poses = 0;
  for (int run = 0; run < repeats; ++run) {
    o.metric = Metric::ape;
    Stamp t0;
    ape_poses = evaluate_trajectory(ref, est, o).errors.size();
    best(t_eval_ape, since(t0));
    o.metric = Metric::rpe;
    t0 = Stamp();
    rpe_poses = evaluate_trajectory(ref, est, o).errors.size();
    best(t_eval_rpe, since(t0));
  }
  std::printf("  evaluate_trajectory, whole call: APE cpu %.3f s (wall %.3f), RPE cpu %.3f s (wall %.3f)\n",
              t_eval_ape.cpu, t_eval_ape.wall, t_eval_rpe.cpu, t_eval_rpe.wall);
  std::printf("  one evaluation of the pair with APE and RPE (association and alignment once): cpu %.3f s, "
              "wall %.3f s (target < 1 s)\n",
              t_assoc.cpu + t_align.cpu + t_ape.cpu + t_rpe.cpu, t_assoc.wall + t_align.wall + t_ape.wall + t_rpe.wall);
  return ape_poses == a.size() && rpe_poses == rpe_pairs ? 0 : 1;
}
