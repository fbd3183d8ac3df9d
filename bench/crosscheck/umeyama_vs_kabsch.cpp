// Cross-check of rotkit_bench_estimate's Eigen::umeyama / rotkit kabsch
// ratio, written apart from it (no shared code): wall time by
// std::chrono::steady_clock, every call timed on its own, the median call.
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
//   rotkit_bench_crosscheck_umeyama [calls]
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/estimate/point_set.h"

namespace {

volatile double sink = 0.0;

template <typename Call>
double median_call_ns(Call call, int calls, bool trim_before_each) {
  std::vector<double> ns;
  ns.reserve(static_cast<std::size_t>(calls));  // before any timed call
  for (int i = 0; i < calls; ++i) {
    if (trim_before_each) malloc_trim(0);
    const auto t0 = std::chrono::steady_clock::now();
    sink = sink + call();
    const auto t1 = std::chrono::steady_clock::now();
    ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  std::nth_element(ns.begin(), ns.begin() + calls / 2, ns.end());
  return ns[static_cast<std::size_t>(calls / 2)];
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
  std::printf("crosscheck: Eigen::umeyama(src, dst, false) vs rotkit::estimate::kabsch, wall time, median call\n");
  std::printf("  %-8s %8s %7s %14s %14s %8s\n", "state", "N", "calls", "umeyama ns/pt", "kabsch ns/pt", "ratio");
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
      // Small sets: many more calls (each is ~1 us); cold is the large set's state only.
      if (cold && n < 1000) continue;
      const int calls = n >= 1000 ? large_calls : 20001;
      const auto umeyama = [&] { return Eigen::umeyama(s.src, s.dst, false)(0, 3); };
      const auto kabsch = [&] { return rotkit::estimate::kabsch(s.src, s.dst).translation(0); };
      for (int warm = 0; warm < 3; ++warm) sink = sink + umeyama() + kabsch();
      const double u = median_call_ns(umeyama, calls, cold) / static_cast<double>(n);
      const double k = median_call_ns(kabsch, calls, cold) / static_cast<double>(n);
      std::printf("  %-8s %8ld %7d %14.3f %14.3f %8.2f\n", state, n, calls, u, k, u / k);
    }
  }
  std::printf("(sink %g)\n", sink * 0.0);
  return 0;
}
