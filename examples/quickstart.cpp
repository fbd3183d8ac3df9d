// rotkit quick start: representations, composition, exp/log, distances,
// interpolation. Exits non-zero if any of its checks fails.
#include <cstdio>
#include <random>

#include "rotkit/core/core.h"

int main() {
  using namespace rotkit;
  // 30 degrees about z, then 20 about the new y: intrinsic ZYX Euler angles.
  const EulerSequence zyx = EulerSequence::parse("ZYX");
  const Eigen::Quaterniond q = quat_from_euler(Eigen::Vector3d(30, 20, 0), zyx, AngleUnit::degrees);
  const Eigen::Matrix3d r = matrix_from_quat(q);
  const Eigen::Vector3d w = so3::log(r);  // rotation vector, |w| in [0, pi]
  std::printf("q (wxyz) = %.6f %.6f %.6f %.6f, angle = %.6f deg\n", q.w(), q.x(), q.y(), q.z(),
              w.norm() * 180 / pi<double>());

  // p_world = R p_body; R_ac = R_ab R_bc; between(A, B) = A^T B.
  const Eigen::Vector3d p_world = rotate(q, Eigen::Vector3d(1, 0, 0));
  const Eigen::Quaterniond q2 = compose(q, quat_from_rotvec(Eigen::Vector3d(0, 0, 0.1)));
  const double angle = geodesic_distance(q, q2);
  std::printf("p_world = %.6f %.6f %.6f, geodesic(q, q2) = %.6f rad\n", p_world.x(), p_world.y(), p_world.z(),
              angle);

  // Halfway between q and q2 along the geodesic.
  const Eigen::Quaterniond mid = slerp(q, q2, 0.5);
  const double half = geodesic_distance(q, mid);

  // A noisy reading: R exp(e), e ~ N(0, (1 deg)^2 I).
  std::mt19937_64 rng(42);
  const Eigen::Quaterniond noisy = perturb_gaussian(q, 1.0 * pi<double>() / 180, rng);
  std::printf("noisy reading is %.4f deg away\n", geodesic_distance(q, noisy) * 180 / pi<double>());

  const bool ok = std::abs(angle - 0.1) < 1e-12 && std::abs(half - 0.05) < 1e-12 &&
                  geodesic_distance(quat_from_matrix(r), q) < 1e-14;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
