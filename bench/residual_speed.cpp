// core's batched residual kernels (rotkit/core/detail/residual_kernels.h)
// against the per-sample loops they replace, side by side in one run:
//
//   angles:   residual_angles on the AVX2 + FMA path and on the baseline
//             (forced scalar), beside a loop of so3::log_quat(m^-1 q).norm(),
//             a loop of 2 atan2(|v|, |w|) (libm) and a loop of Eigen's
//             AngleAxisd(m^-1 q).angle();
//   rotvecs:  residual_rotvecs (both paths) beside a loop of so3::log_quat;
//   sums:     residual_sums (both paths) beside a log_quat loop summing e
//             and theta^2.
//
// at n = 1e3, 1e5 and 1e6 samples (random rotations: every angle in
// [0, pi]) against one random reference. The table at the end gives ns per
// sample (fastest and median repetition) and each loop's time over the
// kernel's on the active (fastest available) path.
//
//   build/bench/rotkit_bench_residual [google benchmark flags]
//
// Default: 5 repetitions of at least 0.1 s, randomly interleaved (machine
// load hits every side alike).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/detail/residual_kernels.h"
#include "rotkit/core/detail/simd_dispatch.h"
#include "rotkit/core/so3.h"

namespace {

using rotkit::simd::Path;

constexpr std::size_t kSizes[] = {1000, 100000, 1000000};

struct Data {
  std::vector<Eigen::Quaterniond> samples;
  Eigen::Quaterniond m_conj;
  Data() {
    std::mt19937_64 rng(1313);
    std::normal_distribution<double> g(0, 1);
    const auto random_quat = [&] { return Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized(); };
    samples.resize(kSizes[2]);
    for (auto& q : samples) q = random_quat();
    m_conj = random_quat().conjugate();
  }
};

const Data& data() {
  static const Data d;
  return d;
}

/// Runs body(n, out, out3) per iteration over the first n samples, into
/// buffers allocated (and touched) once outside the timing.
template <typename Body>
void run(benchmark::State& state, Body body) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<double> out(n, 0.0), out3(3 * n, 0.0);
  for (auto _ : state) {
    body(n, out.data(), out3.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::DoNotOptimize(out3.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
}

void kernel_angles(benchmark::State& s, Path path) {
  rotkit::simd::ScopedPath scoped(path);
  run(s, [](std::size_t n, double* out, double*) {
    rotkit::detail::residual_angles(data().m_conj, data().samples.data(), n, out);
  });
}
void log_quat_angles(benchmark::State& s) {
  run(s, [](std::size_t n, double* out, double*) {
    const auto& d = data();
    for (std::size_t i = 0; i < n; ++i) out[i] = rotkit::so3::log_quat(Eigen::Quaterniond(d.m_conj * d.samples[i])).norm();
  });
}
void atan2_angles(benchmark::State& s) {
  run(s, [](std::size_t n, double* out, double*) {
    const auto& d = data();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Quaterniond q = d.m_conj * d.samples[i];
      out[i] = 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
    }
  });
}
void eigen_angles(benchmark::State& s) {
  run(s, [](std::size_t n, double* out, double*) {
    const auto& d = data();
    for (std::size_t i = 0; i < n; ++i) out[i] = Eigen::AngleAxisd(d.m_conj * d.samples[i]).angle();
  });
}

void kernel_rotvecs(benchmark::State& s, Path path) {
  rotkit::simd::ScopedPath scoped(path);
  run(s, [](std::size_t n, double* out, double* out3) {
    rotkit::detail::residual_rotvecs(data().m_conj, data().samples.data(), n, out3, out);
  });
}
void log_quat_rotvecs(benchmark::State& s) {
  run(s, [](std::size_t n, double* out, double* out3) {
    const auto& d = data();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d e = rotkit::so3::log_quat(Eigen::Quaterniond(d.m_conj * d.samples[i]));
      out3[3 * i] = e.x();
      out3[3 * i + 1] = e.y();
      out3[3 * i + 2] = e.z();
      out[i] = e.norm();
    }
  });
}

void kernel_sums(benchmark::State& s, Path path) {
  rotkit::simd::ScopedPath scoped(path);
  run(s, [](std::size_t n, double* out, double*) {
    const auto r = rotkit::detail::residual_sums(data().m_conj, data().samples.data(), n, nullptr);
    out[0] = r.rotvec_sum.x() + r.angle_sq_sum;
  });
}
void log_quat_sums(benchmark::State& s) {
  run(s, [](std::size_t n, double* out, double*) {
    const auto& d = data();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double sq = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d e = rotkit::so3::log_quat(Eigen::Quaterniond(d.m_conj * d.samples[i]));
      sum += e;
      sq += e.squaredNorm();
    }
    out[0] = sum.x() + sq;
  });
}

struct Entry {
  const char* group;
  const char* name;
  std::function<void(benchmark::State&)> fn;
  bool is_kernel;  // the baseline the ratios divide by
};

std::vector<Entry> entries() {
  const bool avx = rotkit::simd::avx2_fma_available();
  std::vector<Entry> e;
  const auto add_kernel = [&](const char* group, void (*fn)(benchmark::State&, Path)) {
    if (avx) e.push_back({group, "kernel_avx2", [fn](benchmark::State& s) { fn(s, Path::avx2_fma); }, true});
    e.push_back({group, "kernel_scalar", [fn](benchmark::State& s) { fn(s, Path::scalar); }, !avx});
  };
  add_kernel("angles", kernel_angles);
  e.push_back({"angles", "log_quat_loop", log_quat_angles, false});
  e.push_back({"angles", "atan2_loop", atan2_angles, false});
  e.push_back({"angles", "eigen_angleaxis", eigen_angles, false});
  add_kernel("rotvecs", kernel_rotvecs);
  e.push_back({"rotvecs", "log_quat_loop", log_quat_rotvecs, false});
  add_kernel("sums", kernel_sums);
  e.push_back({"sums", "log_quat_loop", log_quat_sums, false});
  return e;
}

// Console output as usual; each repetition's CPU time per sample is kept for
// the table (fastest repetition: the least disturbed by other load; median).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type != Run::RT_Iteration || run.error_occurred) continue;
      std::string name = run.benchmark_name();
      name = name.substr(0, name.find("/repeats:"));
      const auto items = run.counters.find("items_per_second");
      if (items == run.counters.end()) continue;
      times_[name].push_back(1e9 / items->second.value);  // ns per sample (CPU time)
    }
  }

  void print_table(const std::vector<Entry>& list) const {
    std::printf("\n%-8s %-16s %9s %12s %12s %10s %10s\n", "group", "loop", "n", "min ns/smp", "med ns/smp",
                "min ratio", "med ratio");
    std::string group;
    for (const std::size_t n : kSizes) {
      for (const Entry& e : list) {
        const auto t = times_.find(key(e, n));
        if (t == times_.end()) continue;
        double kernel_min = 0, kernel_med = 0;
        for (const Entry& k : list) {
          const auto kt = times_.find(key(k, n));
          if (k.is_kernel && std::string(k.group) == e.group && kt != times_.end()) {
            kernel_min = min(kt->second);
            kernel_med = median(kt->second);
          }
        }
        const double mn = min(t->second), md = median(t->second);
        std::printf("%-8s %-16s %9zu %12.2f %12.2f %10.2f %10.2f\n", e.group, e.name, n, mn, md,
                    kernel_min > 0 ? mn / kernel_min : 0.0, kernel_med > 0 ? md / kernel_med : 0.0);
      }
    }
    std::printf("(CPU time per sample; ratio = this loop's time / the kernel's on the %s path, same group and n)\n",
                rotkit::simd::avx2_fma_available() ? "avx2+fma" : "scalar");
  }

  static std::string key(const Entry& e, std::size_t n) {
    return std::string(e.group) + "/" + e.name + "/" + std::to_string(n);
  }

 private:
  static double min(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
  static double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  }
  std::map<std::string, std::vector<double>> times_;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  bool has_repetitions = false, has_interleaving = false, has_min_time = false;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    has_repetitions |= a.rfind("--benchmark_repetitions", 0) == 0;
    has_interleaving |= a.rfind("--benchmark_enable_random_interleaving", 0) == 0;
    has_min_time |= a.rfind("--benchmark_min_time", 0) == 0;
  }
  std::string repetitions = "--benchmark_repetitions=5";
  std::string interleaving = "--benchmark_enable_random_interleaving=true";
  std::string min_time = "--benchmark_min_time=0.1";
  if (!has_repetitions) args.push_back(repetitions.data());
  if (!has_interleaving) args.push_back(interleaving.data());
  if (!has_min_time) args.push_back(min_time.data());
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  data();  // generate the samples before any timing
  const std::vector<Entry> list = entries();
  for (const Entry& e : list) {
    for (const std::size_t size : kSizes) {
      const std::string name = std::string(e.group) + "/" + e.name;
      benchmark::RegisterBenchmark(name.c_str(), e.fn)->Arg(static_cast<int64_t>(size));
    }
  }
  std::printf("residual kernels: samples uniformly random (every angle), active path %s\n",
              rotkit::simd::to_string(rotkit::simd::active_path()));
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_table(list);
  benchmark::Shutdown();
  return 0;
}
