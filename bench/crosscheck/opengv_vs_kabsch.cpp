// Cross-check of rotkit_bench_estimate's OpenGV threept_arun / rotkit kabsch
// ratio, written apart from it (no shared code): wall time by
// std::chrono::steady_clock and process CPU time by std::clock (the
// benchmark uses this thread's CPU clock and loops of calls), the median
// call (see median_per_call).
//
// threept_arun reads each correspondence through the adapter's virtual
// getters (a copy of each 3-vector per call) and then forms the centered
// cross-covariance; the adapter's points_t arrays are built once, outside
// the timing, as a user of OpenGV holds them. States as in the umeyama
// cross-check: glibc defaults first, then settled (mallopt: mmap threshold
// 32 MiB, trim threshold 1 GiB), then cold (malloc_trim(0) before each call).
//   rotkit_bench_crosscheck_opengv [samples of the N = 1e5 calls, default 41]
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <opengv/point_cloud/PointCloudAdapter.hpp>
#include <opengv/point_cloud/methods.hpp>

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
  // Points on a sphere shell of radius 2 to 6, a rotation about (0, 1, 2), a
  // shift, Gaussian noise of 2 mm (noisy, as a user's data: see the umeyama check).
  std::mt19937 gen(4242);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> radius(2.0, 6.0);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(-2.0, Eigen::Vector3d(0, 1, 2).normalized()).toRotationMatrix();
  std::printf("crosscheck: OpenGV threept_arun(adapter) vs rotkit::estimate::kabsch, median call\n");
  std::printf("  %-8s %8s %7s %6s %23s %23s %15s\n", "state", "N", "samples", "batch", "arun ns/pt wall, cpu",
              "kabsch ns/pt wall, cpu", "ratio wall, cpu");
  struct Set {
    Eigen::Matrix3Xd src, dst;
    opengv::points_t world, body;
  };
  std::vector<Set> sets;
  for (int n : {100000, 10}) {
    Set s{Eigen::Matrix3Xd(3, n), Eigen::Matrix3Xd(3, n), {}, {}};
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d d(normal(gen), normal(gen), normal(gen));
      s.src.col(i) = radius(gen) * d.normalized();
    }
    s.dst = (rot * s.src).colwise() + Eigen::Vector3d(-3.0, 0.25, 1.0);
    for (int i = 0; i < n; ++i) s.dst.col(i) += 2e-3 * Eigen::Vector3d(normal(gen), normal(gen), normal(gen));
    for (int i = 0; i < n; ++i) {
      s.world.push_back(s.dst.col(i));  // OpenGV: frame 1 = target, frame 2 = source
      s.body.push_back(s.src.col(i));
    }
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
      if (cold && n < 1000) continue;
      const int samples = n >= 1000 ? large_calls : 201, batch = n >= 1000 ? 1 : 500;
      const opengv::point_cloud::PointCloudAdapter adapter(s.world, s.body);
      const auto arun = [&] { return opengv::point_cloud::threept_arun(adapter)(0, 3); };
      const auto kabsch = [&] { return rotkit::estimate::kabsch(s.src, s.dst).translation(0); };
      for (int warm = 0; warm < 3; ++warm) sink = sink + arun() + kabsch();
      const PerCall a = median_per_call(arun, samples, batch, cold);
      const PerCall k = median_per_call(kabsch, samples, batch, cold);
      const double per = static_cast<double>(n);
      std::printf("  %-8s %8ld %7d %6d %11.3f %11.3f %11.3f %11.3f %7.2f %7.2f\n", state, n, samples, batch,
                  a.wall_ns / per, a.cpu_ns / per, k.wall_ns / per, k.cpu_ns / per, a.wall_ns / k.wall_ns,
                  a.cpu_ns / k.cpu_ns);
    }
  }
  std::printf("(sink %g)\n", sink * 0.0);
  return 0;
}
