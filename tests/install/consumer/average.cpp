// rotkit::average alone (no OpenGV, no data): the mean of readings about a
// known rotation is near it.
#include <cstdio>
#include <random>

#include "rotkit/average/mean.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/random.h"

int main() {
  const Eigen::Quaterniond truth = rotkit::so3::exp_quat(Eigen::Vector3d(0.4, 0.1, -0.7));
  std::mt19937_64 rng(7);
  std::vector<Eigen::Quaterniond> samples;
  for (int i = 0; i < 200; ++i) samples.push_back(rotkit::perturb_gaussian(truth, 0.01, rng));
  const auto mean = rotkit::average::karcher_mean(samples);
  const bool ok = mean.converged && rotkit::geodesic_distance(mean.rotation, truth) < 0.005;
  std::printf("average: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
