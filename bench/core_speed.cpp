// rotkit core vs Eigen, side by side in one run, with the rotkit/Eigen time
// ratio per operation printed at the end.
//
//   build-*/bench/rotkit_bench_core [google benchmark flags]
//
// Each benchmark applies one operation to kCount varied inputs (random
// rotations, angles across [0, pi], random points) per iteration; times are
// per operation. Unless the caller says otherwise the run uses 5 repetitions
// of at least 0.1 s with random interleaving (so that machine load hits both
// sides alike); the ratio table gives each side's fastest and median
// repetition.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/core/convert.h"
#include "rotkit/core/detail/matrix_kernels.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/so3.h"

namespace {

constexpr int kCount = 1024;
constexpr int kBatchPoints = 1000;

struct Inputs {
  std::vector<Eigen::Quaterniond> qa, qb;
  std::vector<Eigen::Matrix3d> ra;
  std::vector<Eigen::Vector3d> rotvec, points;
  std::vector<double> t;
  Eigen::Matrix3Xd batch;

  Inputs() {
    std::mt19937_64 rng(2026);
    std::normal_distribution<double> normal(0, 1);
    std::uniform_real_distribution<double> uniform(0, 1);
    auto random_quat = [&] {
      Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
      return q.normalized();
    };
    for (int k = 0; k < kCount; ++k) {
      qa.push_back(random_quat());
      qb.push_back(random_quat());
      ra.push_back(qa.back().toRotationMatrix());
      const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      // Mostly moderate angles, some tiny ones (small-angle branches).
      const double angle = k % 16 == 0 ? 1e-9 * uniform(rng) : 3.14159 * uniform(rng);
      rotvec.push_back(axis * angle);
      points.emplace_back(normal(rng), normal(rng), normal(rng));
      t.push_back(uniform(rng));
    }
    batch = Eigen::Matrix3Xd::Random(3, kBatchPoints);
  }
};

const Inputs& inputs() {
  static const Inputs in;
  return in;
}

template <typename F>
void over_inputs(benchmark::State& state, F op) {
  for (auto _ : state) {
    for (int k = 0; k < kCount; ++k) {
      auto result = op(k);
      benchmark::DoNotOptimize(result);
    }
  }
  state.SetItemsProcessed(state.iterations() * kCount);
}

// ---- compose ----
void rotkit_compose(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::compose(in.qa[k], in.qb[k]); });
}
void eigen_compose(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return Eigen::Quaterniond(in.qa[k] * in.qb[k]); });
}
// ---- rotate one point ----
void rotkit_rotate_point(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::rotate(in.qa[k], in.points[k]); });
}
void eigen_rotate_point(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return Eigen::Vector3d(in.qa[k] * in.points[k]); });
}
// ---- rotate a 3xN batch (N = 1000; time per batch) ----
void rotkit_batch_rotate(benchmark::State& s) {
  const auto& in = inputs();
  int k = 0;
  for (auto _ : s) {
    Eigen::Matrix3Xd out = rotkit::rotate(in.qa[k], in.batch);
    benchmark::DoNotOptimize(out.data());
    k = (k + 1) % kCount;
  }
}
void eigen_batch_rotate(benchmark::State& s) {
  const auto& in = inputs();
  int k = 0;
  for (auto _ : s) {
    Eigen::Matrix3Xd out = in.qa[k].toRotationMatrix() * in.batch;
    benchmark::DoNotOptimize(out.data());
    k = (k + 1) % kCount;
  }
}
// ---- quat -> matrix ----
void rotkit_quat_to_matrix(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::matrix_from_quat(in.qa[k]); });
}
void eigen_quat_to_matrix(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return Eigen::Matrix3d(in.qa[k].toRotationMatrix()); });
}
// ---- matrix -> quat ----
void rotkit_matrix_to_quat(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::quat_from_matrix(in.ra[k]); });
}
void eigen_matrix_to_quat(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return Eigen::Quaterniond(in.ra[k]); });
}
// ---- matrix -> quat over a batch (core's kernel, AVX2 where the CPU has
// it; Eigen's Quaterniond(Matrix3d) in a loop), kCount matrices per
// iteration into a preallocated array; "checked" adds the determinant and
// Gram tests of the same pass (what rotkit.Rotation.from_matrix runs) ----
std::vector<Eigen::Quaterniond>& batch_out() {
  static std::vector<Eigen::Quaterniond> out(kCount);
  return out;
}
void rotkit_batch_matrix_to_quat(benchmark::State& s) {
  const auto& in = inputs();
  auto& out = batch_out();
  for (auto _ : s) {
    rotkit::detail::quats_from_matrices(in.ra.data(), kCount, out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}
void eigen_batch_matrix_to_quat(benchmark::State& s) {
  const auto& in = inputs();
  auto& out = batch_out();
  for (auto _ : s) {
    for (int k = 0; k < kCount; ++k) out[k] = Eigen::Quaterniond(in.ra[k]);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}
void rotkit_batch_matrix_to_quat_checked(benchmark::State& s) {
  const auto& in = inputs();
  auto& out = batch_out();
  static std::vector<std::uint8_t> status(kCount);
  const rotkit::detail::GramTolerance tolerance{1e-12 + 1e-5, 1e-12};
  for (auto _ : s) {
    const std::size_t first = rotkit::detail::quats_from_matrices(
        in.ra[0].data(), kCount, rotkit::detail::MatrixLayout::column_major, rotkit::detail::QuatSign::pivot_positive,
        out[0].coeffs().data(), &tolerance, status.data());
    benchmark::DoNotOptimize(first);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}
// ---- exp: rotation vector -> quaternion ----
void rotkit_exp_quat(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::so3::exp_quat(in.rotvec[k]); });
}
void eigen_exp_quat(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) {
    const double angle = in.rotvec[k].norm();
    const Eigen::Vector3d axis = angle > 0 ? Eigen::Vector3d(in.rotvec[k] / angle) : Eigen::Vector3d::UnitX();
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
  });
}
// ---- exp: rotation vector -> matrix ----
void rotkit_exp_matrix(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::so3::exp(in.rotvec[k]); });
}
void eigen_exp_matrix(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) {
    const double angle = in.rotvec[k].norm();
    const Eigen::Vector3d axis = angle > 0 ? Eigen::Vector3d(in.rotvec[k] / angle) : Eigen::Vector3d::UnitX();
    return Eigen::Matrix3d(Eigen::AngleAxisd(angle, axis).toRotationMatrix());
  });
}
// ---- log: quaternion -> rotation vector ----
void rotkit_log_quat(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::so3::log_quat(in.qa[k]); });
}
void eigen_log_quat(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) {
    const Eigen::AngleAxisd aa(in.qa[k]);
    return Eigen::Vector3d(aa.angle() * aa.axis());
  });
}
// ---- log: matrix -> rotation vector ----
void rotkit_log_matrix(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::so3::log(in.ra[k]); });
}
void eigen_log_matrix(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) {
    const Eigen::AngleAxisd aa(in.ra[k]);
    return Eigen::Vector3d(aa.angle() * aa.axis());
  });
}
// ---- slerp ----
void rotkit_slerp(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return rotkit::slerp(in.qa[k], in.qb[k], in.t[k]); });
}
void eigen_slerp(benchmark::State& s) {
  const auto& in = inputs();
  over_inputs(s, [&](int k) { return in.qa[k].slerp(in.t[k], in.qb[k]); });
}

const char* const kOps[] = {"compose",      "rotate_point", "batch_rotate", "quat_to_matrix",
                            "matrix_to_quat", "exp_quat",   "exp_matrix",   "log_quat",
                            "log_matrix",   "slerp",        "batch_matrix_to_quat", "batch_matrix_to_quat_checked"};

// Registration order: rotkit and Eigen alternate, op by op.
void register_all() {
  using Fn = void (*)(benchmark::State&);
  const std::pair<Fn, Fn> pairs[] = {
      {rotkit_compose, eigen_compose},           {rotkit_rotate_point, eigen_rotate_point},
      {rotkit_batch_rotate, eigen_batch_rotate}, {rotkit_quat_to_matrix, eigen_quat_to_matrix},
      {rotkit_matrix_to_quat, eigen_matrix_to_quat}, {rotkit_exp_quat, eigen_exp_quat},
      {rotkit_exp_matrix, eigen_exp_matrix},     {rotkit_log_quat, eigen_log_quat},
      {rotkit_log_matrix, eigen_log_matrix},     {rotkit_slerp, eigen_slerp},
      {rotkit_batch_matrix_to_quat, eigen_batch_matrix_to_quat},
      {rotkit_batch_matrix_to_quat_checked, eigen_batch_matrix_to_quat}};
  for (std::size_t n = 0; n < std::size(kOps); ++n) {
    benchmark::RegisterBenchmark((std::string("rotkit/") + kOps[n]).c_str(), pairs[n].first);
    // (the checked kernel's peer is the same Eigen loop, registered twice)
    benchmark::RegisterBenchmark((std::string("eigen/") + kOps[n]).c_str(), pairs[n].second);
  }
}

// Console output as usual; every repetition's CPU time is kept for the ratio
// table, which shows the fastest repetition (the run least disturbed by other
// load) and the median, each as rotkit/Eigen.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type != Run::RT_Iteration || run.error_occurred) continue;
      std::string name = run.benchmark_name();
      name = name.substr(0, name.find("/repeats:"));
      times_[name].push_back(run.GetAdjustedCPUTime());  // per iteration, ns
    }
  }

  void print_ratios() const {
    std::printf("\n%-28s %12s %12s %9s %12s %12s %9s\n", "operation", "rotkit min", "Eigen min", "ratio",
                "rotkit med", "Eigen med", "ratio");
    for (const char* op : kOps) {
      const auto r = times_.find(std::string("rotkit/") + op);
      const auto e = times_.find(std::string("eigen/") + op);
      if (r == times_.end() || e == times_.end()) continue;
      // over_inputs and the batch conversions run kCount operations per
      // iteration; batch_rotate one batch.
      const double per = std::string(op) == "batch_rotate" ? 1.0 : kCount;
      const double r_min = min(r->second) / per, e_min = min(e->second) / per;
      const double r_med = median(r->second) / per, e_med = median(e->second) / per;
      std::printf("%-28s %9.2f ns %9.2f ns %9.3f %9.2f ns %9.2f ns %9.3f\n", op, r_min, e_min, r_min / e_min, r_med,
                  e_med, r_med / e_med);
    }
    std::printf("(CPU time; batch_rotate per batch of %d points, the others per operation; ratio = rotkit/Eigen)\n",
                kBatchPoints);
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
  if (!has_repetitions) args.push_back(repetitions.data());
  std::string min_time = "--benchmark_min_time=0.1";
  if (!has_interleaving) args.push_back(interleaving.data());
  if (!has_min_time) args.push_back(min_time.data());
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  register_all();
  // Read by `rotkit bench speed` (docs/benchmarks/speed.md): the state every
  // figure of this program is in, and what one time includes.
  benchmark::AddCustomContext(
      "rotkit_timing",
      "warm (no call allocates; " + std::to_string(kCount) +
          " varied inputs (about 190 KB) reused by every iteration, so in cache; warm-up "
          "by the iteration-count estimation). One time is one operation (batch_rotate: one batch of " +
          std::to_string(kBatchPoints) +
          " points), CPU time, over repetitions run in random interleaving with the peer so that machine load "
          "hits both sides alike.");
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  benchmark::Shutdown();
  return 0;
}
