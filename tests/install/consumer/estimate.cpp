// rotkit::estimate alone (no data): Kabsch recovers a known rotation.
#include <cstdio>

#include "rotkit/core/distance.h"
#include "rotkit/core/so3.h"
#include "rotkit/estimate/point_set.h"

int main() {
  const Eigen::Matrix3d r = rotkit::so3::exp(Eigen::Vector3d(-0.2, 0.9, 0.3));
  Eigen::Matrix3Xd source(3, 5), target(3, 5);
  source << 1, 0, 0, 2, -1,  //
      0, 1, 0, 1, 3,         //
      0, 0, 1, -2, 0.5;
  target = r * source;
  const auto fit = rotkit::estimate::kabsch(source, target);
  const bool ok = rotkit::geodesic_distance(Eigen::Matrix3d(fit.rotation), r) < 1e-12;
  std::printf("estimate: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
