#include "rotkit/core/rotation_group.h"

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/core/error.h"

namespace rotkit {

namespace {
using Quat = Eigen::Quaterniond;
Quat quat_at(const double* p) { return Quat(p[3], p[0], p[1], p[2]); }
}  // namespace

void reduce_by_groups(const double* p, std::size_t n, const double* l, std::size_t nl, const double* r,
                      std::size_t nr, double* o, std::int64_t* lo, std::int64_t* ro) {
  if (nl == 0 || nr == 0) throw InvalidInput("reduce_by_groups: the left and right groups must not be empty");
  std::vector<Quat> lefts(nl), rights(nr);
  for (std::size_t j = 0; j < nl; ++j) lefts[j] = quat_at(l + 4 * j);
  for (std::size_t k = 0; k < nr; ++k) rights[k] = quat_at(r + 4 * k);
  for (std::size_t i = 0; i < n; ++i) {
    const Quat pi = quat_at(p + 4 * i);
    double best = -1;
    std::size_t best_l = 0, best_r = 0;
    for (std::size_t j = 0; j < nl; ++j) {
      const Quat lp = lefts[j] * pi;
      for (std::size_t k = 0; k < nr; ++k) {
        const Quat& rk = rights[k];
        // w of (l p) r: w_a w_b - v_a . v_b
        const double s = std::abs(lp.w() * rk.w() - lp.vec().dot(rk.vec()));
        if (s > best) {
          best = s;
          best_l = j;
          best_r = k;
        }
      }
    }
    Eigen::Map<Eigen::Vector4d>(o + 4 * i) = Quat(lefts[best_l] * (pi * rights[best_r])).coeffs();
    lo[i] = static_cast<std::int64_t>(best_l);
    ro[i] = static_cast<std::int64_t>(best_r);
  }
}

}  // namespace rotkit
