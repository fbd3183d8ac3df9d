// rotkit::core_ceres: the SO(3) manifold's plus and minus are inverse.
#include <cmath>
#include <cstdio>

#include "rotkit/core/ceres_manifold.h"

int main() {
  const rotkit::SO3Manifold manifold;
  const double x[4] = {0.1, -0.3, 0.2, 0.9};  // Ceres' (x, y, z, w) order
  double n = 0;
  for (double v : x) n += v * v;
  double q[4];
  for (int i = 0; i < 4; ++i) q[i] = x[i] / std::sqrt(n);
  const double delta[3] = {0.01, -0.02, 0.03};
  double moved[4], back[3];
  const bool ran = manifold.Plus(q, delta, moved) && manifold.Minus(moved, q, back);
  const bool ok = ran && std::abs(back[0] - delta[0]) < 1e-12 && std::abs(back[1] - delta[1]) < 1e-12 &&
                  std::abs(back[2] - delta[2]) < 1e-12;
  std::printf("core_ceres: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
