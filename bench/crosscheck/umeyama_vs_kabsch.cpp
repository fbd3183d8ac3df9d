// Cross-check of rotkit_bench_estimate's Eigen::umeyama / rotkit kabsch
// ratio, written apart from it (no shared code): wall time by
// std::chrono::steady_clock and process CPU time by std::clock (the
// benchmark uses this thread's CPU clock and loops of calls), the median
// call (see median_per_call).
//
// Eigen::umeyama copies both 3xN inputs, de-meaned, on every call (2 x 2.4 MB
// at N = 1e5): whether those pages are new to the process decides its time.
// Three allocator states, in this order (the first cannot be restored):
//   default  glibc as the process starts. Each call's two blocks are above
//            the mmap threshold at first; after the first free glibc raises
//            its thresholds, but the freed top of the heap still exceeds the
//            trim threshold and is returned to the kernel: fresh pages again.
//   settled  mallopt: mmap threshold 32 MiB, trim threshold 1 GiB; the freed
//            blocks stay in the heap (a long-running program's state).
//   cold     settled, but malloc_trim(0) before every call (outside the
//            timed call): the call's buffers are fresh pages.
// rotkit::estimate::kabsch allocates nothing; it is timed in the same state.
//   rotkit_bench_crosscheck_umeyama [samples of the N = 1e5 calls, default 41]
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/estimate/point_set.h"

namespace {

volatile double sink = 0.0;

// Median over `samples` of the time per call of a batch of `batch` calls,
// by wall time (steady_clock) and by process CPU time (std::clock, ~1 us
// resolution: hence batches for the short calls). On a loaded machine the
// wall time of a long call includes other processes' slices; CPU does not.
struct PerCall {
  double wall_ns, cpu_ns;
};

template <typename Call>
PerCall median_per_call(Call call, int samples, int batch, bool trim_before_each) {
  std::vector<double> wall, cpu;
  wall.reserve(static_cast<std::size_t>(samples));  // before any timed call
  cpu.reserve(static_cast<std::size_t>(samples));
  for (int i = 0; i < samples; ++i) {
    if (trim_before_each) malloc_trim(0);
    const std::clock_t c0 = std::clock();
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < batch; ++k) sink = sink + call();
    const auto t1 = std::chrono::steady_clock::now();
    const std::clock_t c1 = std::clock();
    wall.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / batch);
    cpu.push_back(static_cast<double>(c1 - c0) * (1e9 / CLOCKS_PER_SEC) / batch);
  }
  std::nth_element(wall.begin(), wall.begin() + samples / 2, wall.end());
  std::nth_element(cpu.begin(), cpu.begin() + samples / 2, cpu.end());
  return {wall[static_cast<std::size_t>(samples / 2)], cpu[static_cast<std::size_t>(samples / 2)]};
}

}  // namespace

int main(int argc, char** argv) {
  const int large_calls = argc > 1 ? std::max(5, std::atoi(argv[1])) : 41;
  // Uniform points in a cube, a fixed rotation about (1, 1, 1), a shift and
  // uniform noise of 1 mm (noise-free data would send rotkit's kabsch down
  // its exact-residual path: a second pass, not what a user's data does).
  std::mt19937 gen(31337);
  std::uniform_real_distribution<double> coord(-5.0, 5.0), noise(-1e-3, 1e-3);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 1, 1).normalized()).toRotationMatrix();
  std::printf("crosscheck: Eigen::umeyama(src, dst, false) vs rotkit::estimate::kabsch, median call\n");
  std::printf("  %-8s %8s %7s %6s %23s %23s %15s\n", "state", "N", "samples", "batch", "umeyama ns/pt wall, cpu",
              "kabsch ns/pt wall, cpu", "ratio wall, cpu");
  struct Set {
    Eigen::Matrix3Xd src, dst;
  };
  std::vector<Set> sets;
  for (int n : {100000, 10}) {
    Set s{Eigen::Matrix3Xd(3, n), Eigen::Matrix3Xd(3, n)};
    for (int i = 0; i < n; ++i) s.src.col(i) << coord(gen), coord(gen), coord(gen);
    s.dst = (rot * s.src).colwise() + Eigen::Vector3d(0.5, -1.0, 2.0);
    for (int i = 0; i < n; ++i) s.dst.col(i) += Eigen::Vector3d(noise(gen), noise(gen), noise(gen));
    sets.push_back(s);
  }
  for (const char* state : {"default", "settled", "cold"}) {
    if (state[0] == 's') {
      if (mallopt(M_MMAP_THRESHOLD, 32 << 20) != 1 || mallopt(M_TRIM_THRESHOLD, 1 << 30) != 1) {
        std::printf("  mallopt refused: the settled and cold rows are not what they say\n");
      }
    }
    const bool cold = state[0] == 'c';
    for (const Set& s : sets) {
      const long n = s.src.cols();
      // Small sets: batches of calls (each is ~1 us); cold is the large set's state only.
      if (cold && n < 1000) continue;
      const int samples = n >= 1000 ? large_calls : 201, batch = n >= 1000 ? 1 : 500;
      const auto umeyama = [&] { return Eigen::umeyama(s.src, s.dst, false)(0, 3); };
      const auto kabsch = [&] { return rotkit::estimate::kabsch(s.src, s.dst).translation(0); };
      for (int warm = 0; warm < 3; ++warm) sink = sink + umeyama() + kabsch();
      const PerCall u = median_per_call(umeyama, samples, batch, cold);
      const PerCall k = median_per_call(kabsch, samples, batch, cold);
      const double per = static_cast<double>(n);
      std::printf("  %-8s %8ld %7d %6d %11.3f %11.3f %11.3f %11.3f %7.2f %7.2f\n", state, n, samples, batch,
                  u.wall_ns / per, u.cpu_ns / per, k.wall_ns / per, k.cpu_ns / per, u.wall_ns / k.wall_ns,
                  u.cpu_ns / k.cpu_ns);
    }
  }
  std::printf("(sink %g)\n", sink * 0.0);
  return 0;
}
