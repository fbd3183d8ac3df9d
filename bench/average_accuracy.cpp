// rotkit::average accuracy against the Cramer-Rao bound.
//
// Samples R_i = R exp(e_i), e_i ~ N(0, sigma^2 I) per axis (right tangent).
// For small sigma the Fisher information of R from N samples is N / sigma^2 I
// (3x3), so any unbiased estimator has E|log(R^T R_hat)|^2 >= 3 sigma^2 / N:
// the bound on the RMS angular error is sqrt(3) sigma / sqrt(N) (Boumal,
// Singer, Absil, Blondel, "Cramer-Rao bounds for synchronization of
// rotations", 2014, for the anchored single-rotation case; the curvature
// corrections are O(sigma^2)). The L2 means are efficient for small sigma
// (ratio 1); the L1 median's asymptotic relative efficiency in 3-D under
// Gaussian noise is 0.849, so its ratio is sqrt(1/0.849) = 1.085.
//
// Every method sees the same samples in each trial; the ratio's Monte Carlo
// standard error is about 1/sqrt(6 T) for T trials (printed).
//   rotkit_bench_average_accuracy [TRIALS]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "rotkit/average/average.h"
#include "rotkit/core/core.h"

namespace {
namespace avg = rotkit::average;

struct Method {
  const char* name;
  std::function<avg::MeanResult(const avg::Samples&)> run;
  double limit;  // allowed ratio for small sigma
};
}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 2000;
  const std::vector<Method> methods = {
      {"chordal", [](const avg::Samples& s) { return avg::chordal_mean(s); }, 1.05},
      {"quat-eigen", [](const avg::Samples& s) { return avg::quaternion_eigen_mean(s); }, 1.05},
      {"karcher", [](const avg::Samples& s) { return avg::karcher_mean(s); }, 1.05},
      {"nlerp", [](const avg::Samples& s) { return avg::nlerp_mean(s); }, 1.05},
      {"l1", [](const avg::Samples& s) { return avg::l1_median(s); }, 1.10},
      {"huber(5deg)", [](const avg::Samples& s) { return avg::robust_mean(s); }, 1.05},
  };
  const double deg = rotkit::kRadiansPerDegree;
  std::printf("RMS angular error / Cramer-Rao bound sqrt(3) sigma / sqrt(N), %d trials per cell "
              "(Monte Carlo s.e. of each ratio ~ %.3f)\n\n",
              trials, 1.0 / std::sqrt(6.0 * trials));
  std::printf("%-12s %6s %10s", "method", "N", "");
  for (double sigma : {0.5, 2.0, 10.0}) std::printf("  sigma=%4.1fdeg", sigma);
  std::printf("   limit\n");
  std::vector<std::vector<std::vector<double>>> ratio(methods.size(), std::vector<std::vector<double>>(3));
  const int sizes[] = {10, 100, 1000};
  for (int ni = 0; ni < 3; ++ni) {
    const int n = sizes[ni];
    int si = 0;
    for (double sigma_deg : {0.5, 2.0, 10.0}) {
      const double sigma = sigma_deg * deg;
      std::mt19937_64 rng(1000 * n + static_cast<int>(10 * sigma_deg));
      std::vector<double> sq(methods.size(), 0.0);
      for (int t = 0; t < trials; ++t) {
        const Eigen::Quaterniond truth = rotkit::uniform_rotation(rng);
        avg::Samples s(n);
        for (auto& q : s) q = rotkit::perturb_gaussian(truth, sigma, rng);
        for (std::size_t m = 0; m < methods.size(); ++m) {
          sq[m] += std::pow(rotkit::geodesic_distance(methods[m].run(s).rotation, truth), 2);
        }
      }
      const double bound = std::sqrt(3.0) * sigma / std::sqrt(static_cast<double>(n));
      for (std::size_t m = 0; m < methods.size(); ++m) ratio[m][si].push_back(std::sqrt(sq[m] / trials) / bound);
      ++si;
    }
  }
  for (std::size_t m = 0; m < methods.size(); ++m) {
    for (int ni = 0; ni < 3; ++ni) {
      std::printf("%-12s %6d %10s", methods[m].name, sizes[ni], "");
      for (int si = 0; si < 3; ++si) std::printf("  %13.3f", ratio[m][si][ni]);
      std::printf("   %.2f\n", methods[m].limit);
    }
  }
  std::printf("\n(the limits are for small sigma: 0.5 and 2 degrees; at 10 degrees the bound itself carries\n"
              " O(sigma^2) curvature corrections. huber uses its default 5 degree scale: at sigma = 10 deg it\n"
              " is no longer an L2 mean and the L1-like efficiency applies.)\n");
  return 0;
}
