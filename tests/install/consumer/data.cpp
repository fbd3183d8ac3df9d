// rotkit::data alone (no Ceres, no OpenGV): synthetic orientations with
// their ground truth.
#include <cstdio>

#include "rotkit/core/distance.h"
#include "rotkit/data/synthetic.h"

int main() {
  rotkit::data::OrientationSetOptions options;
  options.count = 50;
  const rotkit::data::OrientationSet set = rotkit::data::generate_orientations(options);
  bool ok = set.samples.size() == 50;
  for (const Eigen::Quaterniond& q : set.samples) ok = ok && std::abs(q.norm() - 1.0) < 1e-12;
  std::printf("data: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
