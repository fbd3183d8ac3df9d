// Averaging sensor orientations: 1000 noisy readings of one orientation
// (2 degrees per axis, 10% gross outliers) averaged four ways, the streaming
// accumulator included. Exits non-zero if a check fails.
#include <cstdio>

#include "rotkit/average/accumulator.h"
#include "rotkit/average/mean.h"
#include "rotkit/core/distance.h"
#include "rotkit/data/synthetic.h"

int main() {
  using namespace rotkit;
  data::OrientationSetOptions options;
  options.count = 1000;
  options.noise_deg = 2.0;
  options.outlier_fraction = 0.1;
  options.seed = 7;
  const data::OrientationSet set = data::generate_orientations(options);
  const double deg = 180.0 / 3.14159265358979323846;

  const average::MeanResult l2 = average::karcher_mean(set.samples);
  const average::MeanResult l1 = average::l1_median(set.samples);
  average::RobustMeanOptions robust;
  robust.loss = {LossKind::cauchy, 5.0 / deg};
  const average::MeanResult cauchy = average::robust_mean(set.samples, {}, robust);

  average::QuaternionEigenAccumulator stream;  // O(1) memory
  for (const auto& q : set.samples) stream.add(q);
  const average::MeanResult streamed = stream.result();

  std::printf("%-22s %10s %12s\n", "method", "error deg", "outliers");
  for (const auto* r : {&l2, &l1, &cauchy, &streamed}) {
    const char* name = r == &l2 ? "karcher (geodesic L2)" : r == &l1 ? "l1 median" : r == &cauchy ? "cauchy (robust)" : "quat-eigen, streamed";
    std::printf("%-22s %10.4f %12zu\n", name, geodesic_distance(r->rotation, set.truth) * deg,
                r->outlier_indices.size());
  }
  // Outliers pull the L2 means; the median and the robust mean resist them.
  const bool ok = geodesic_distance(l1.rotation, set.truth) * deg < 0.5 &&
                  geodesic_distance(cauchy.rotation, set.truth) * deg < 0.5 && cauchy.outlier_indices.size() >= 90;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
