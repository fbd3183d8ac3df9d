// rotkit::core alone (Eigen only): exp/log round trip and a distance.
#include <cmath>
#include <cstdio>

#include "rotkit/core/core.h"

int main() {
  const Eigen::Vector3d w(0.3, -0.2, 1.1);
  const Eigen::Quaterniond q = rotkit::so3::exp_quat(w);
  const Eigen::Vector3d back = rotkit::so3::log_quat(q);
  const double angle = rotkit::geodesic_distance(q, Eigen::Quaterniond::Identity());
  const bool ok = (back - w).norm() < 1e-14 && std::abs(angle - w.norm()) < 1e-14;
  std::printf("core: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
