// Numerical precision of exp, log and every conversion round trip, measured
// against references computed in __float128 (113-bit significand) with
// formulas independent of rotkit's:
//   - the quaternion of (theta, n) built directly, (cos(theta/2), sin(theta/2) n);
//   - the rotation matrix by Rodrigues, I + sin(theta) K + (1 - cos(theta)) K^2;
//   - the geodesic angle between two rotations from the quaternion product
//     (2 atan2(|v|, |w|)) or, for matrices, from atan2(|vee(M - M^T)|/2,
//     (tr M - 1)/2) of M = A^T B.
// Errors are geodesic angles in radians. The worst error of each quantity is
// printed (and recorded as a test property) and asserted against the bound:
// 1e-14 rad in double for angles across [0, pi], including within 1e-12 of 0
// and of pi.
#include <gtest/gtest.h>
#include <quadmath.h>

#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "core_test_util.h"
#include "float128_reference.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/so3.h"

namespace rotkit::test {
namespace {

/// Worst error per quantity, printed at the end of each test.
class WorstErrors {
 public:
  void add(const std::string& what, Q error, const std::string& where) {
    auto& e = worst_[what];
    if (error >= e.first) e = {error, where};
  }
  void report_and_check(double bound, const char* type_name, const char* kind = "geodesic error, rad") {
    std::printf("worst %s (%s, bound %.1e):\n", kind, type_name, bound);
    for (const auto& [what, e] : worst_) {
      const double err = static_cast<double>(e.first);
      std::printf("  %-38s %.3e  at %s\n", what.c_str(), err, e.second.c_str());
      ::testing::Test::RecordProperty(std::string(type_name) + " " + what, std::to_string(err));
      EXPECT_LE(err, bound) << what << " at " << e.second;
    }
    std::fflush(stdout);
  }

 private:
  std::map<std::string, std::pair<Q, std::string>> worst_;
};

/// Rotation vectors with angles across [0, pi]: exactly 0, tiny, the regimes
/// within 1e-12 of 0 and of pi, a uniform grid, and the double nearest below
/// pi; each along coordinate and random axes. Norms are kept <= pi.
template <typename T>
std::vector<std::pair<Vector3<T>, std::string>> precision_samples(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  const double p = pi<double>();
  std::vector<double> angles = {0, 1e-300, 1e-20, 1e-15, 1e-13, 1e-12, 1e-10, 1e-8, 1e-6, 1e-5, 1e-4, 1.2e-4,
                                1e-3, 1e-2, 0.0999, 0.1, 0.1001, 0.5, 1, 2, 3, 3.1};
  for (int k = 0; k < 8; ++k) angles.push_back(1e-12 * unit(rng));       // within 1e-12 of 0
  for (int k = 0; k < 8; ++k) angles.push_back(p - 1e-12 * unit(rng));   // within 1e-12 of pi
  for (double d : {1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-13, 1e-14, 0.0}) angles.push_back(p - d);
  for (int k = 1; k < 64; ++k) angles.push_back(p * k / 64);
  std::vector<Vector3<T>> axes = {Vector3<T>::UnitX(), Vector3<T>::UnitY(), Vector3<T>::UnitZ(),
                                  Vector3<T>(T(1), T(1), T(1)).normalized()};
  for (int k = 0; k < 12; ++k) axes.push_back(random_unit_vector<T>(rng));
  const T max_angle = largest_not_above_pi<T>();
  std::vector<std::pair<Vector3<T>, std::string>> out;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    for (double angle : angles) {
      T t = static_cast<T>(angle);
      if (t > max_angle) t = max_angle;
      char where[96];
      std::snprintf(where, sizeof where, "angle %.17g axis %zu", static_cast<double>(t), a);
      out.push_back({clamp_angle(Vector3<T>(axes[a] * t), max_angle), where});
    }
  }
  return out;
}

TEST(Precision, ExpLogAndRoundTripsInDoubleAgainstFloat128) {
  WorstErrors worst;
  for (const auto& [w, where] : precision_samples<double>(101)) {
    const QQuat q_ref = ref_quat(w);
    const QMat r_ref = ref_matrix(w);
    // Inputs for the inverse maps: the references rounded to double.
    const Eigen::Quaterniond q_d = to_t<double>(q_ref);
    const Eigen::Matrix3d r_d = to_t<double>(r_ref);
    const QQuat q_dq = to_q(q_d);
    const QMat r_dq = to_q(r_d);

    worst.add("exp_quat(w)", quat_angle(to_q(so3::exp_quat(w)), q_ref), where);
    worst.add("exp(w) (matrix)", matrix_angle(to_q(so3::exp(w)), r_ref), where);
    worst.add("log_quat(q)", quat_angle(ref_quat(so3::log_quat(q_d)), q_dq), where);
    worst.add("log(R) (matrix)", matrix_angle(ref_matrix(so3::log(r_d)), r_dq), where);
    worst.add("log_quat(exp_quat(w)) vs w", quat_angle(ref_quat(so3::log_quat(so3::exp_quat(w))), q_ref), where);
    worst.add("log(exp(w)) vs w", quat_angle(ref_quat(so3::log(so3::exp(w))), q_ref), where);
    // Conversions.
    worst.add("quat -> matrix -> quat", quat_angle(to_q(quat_from_matrix(matrix_from_quat(q_d))), q_dq), where);
    worst.add("matrix -> quat -> matrix", matrix_angle(to_q(matrix_from_quat(quat_from_matrix(r_d))), r_dq), where);
    worst.add("quat -> rotvec -> quat", quat_angle(to_q(quat_from_rotvec(rotvec_from_quat(q_d))), q_dq), where);
    worst.add("matrix -> rotvec -> matrix",
              matrix_angle(to_q(matrix_from_rotvec(rotvec_from_matrix(r_d))), r_dq), where);
    const AxisAngle<double> aa = axis_angle_from_quat(q_d);
    worst.add("quat -> axis-angle -> quat", quat_angle(to_q(quat_from_axis_angle(aa.axis, aa.angle)), q_dq), where);
    worst.add("quat -> mrp -> quat", quat_angle(to_q(quat_from_mrp(mrp_from_quat(q_d))), q_dq), where);
    for (const EulerSequence& seq : EulerSequence::all()) {
      const EulerAngles<double> e = euler_from_quat(q_d, seq);
      worst.add("quat -> euler -> quat (24 seqs)", quat_angle(to_q(quat_from_euler(e.angles, seq)), q_dq),
                where + " " + seq.name());
      worst.add("quat_from_euler(a) vs reference",
                quat_angle(to_q(quat_from_euler(e.angles, seq)), ref_quat_from_euler(e.angles, seq)),
                where + " " + seq.name());
      worst.add("matrix -> euler -> matrix (24 seqs)",
                matrix_angle(to_q(matrix_from_euler(euler_from_matrix(r_d, seq).angles, seq)), r_dq),
                where + " " + seq.name());
    }
  }
  worst.report_and_check(1e-14, "double");
}

TEST(Precision, EulerRoundTripNearGimbalLock) {
  // Second angle 10^-k away from its singular value: the first and third
  // angles are ill-conditioned there, the rotation they reproduce is not.
  WorstErrors worst;
  std::mt19937_64 rng(102);
  std::uniform_real_distribution<double> angle(-3, 3);
  for (const EulerSequence& seq : EulerSequence::all()) {
    const double lock = seq.proper() ? 0.0 : pi<double>() / 2;
    for (double offset : {1e-4, 1e-8, 1e-10, 1e-11, 1e-12, 1e-14, 1e-15, 0.0}) {
      for (int k = 0; k < 20; ++k) {
        const Eigen::Vector3d a(angle(rng), lock + (k % 2 == 0 ? 1 : -1) * offset, angle(rng));
        const QQuat ref = ref_quat_from_euler(a, seq);
        const Eigen::Quaterniond q_d = to_t<double>(ref);
        const EulerAngles<double> e = euler_from_quat(q_d, seq);
        char where[64];
        std::snprintf(where, sizeof where, "%s offset %.0e", seq.name().c_str(), offset);
        worst.add("euler round trip near lock", quat_angle(to_q(quat_from_euler(e.angles, seq)), to_q(q_d)), where);
      }
    }
  }
  worst.report_and_check(1e-14, "double");
}

TEST(Precision, SlerpAgainstFloat128) {
  // Reference: q0 exp(t log(q0^-1 q1)) in 113-bit arithmetic, with the half
  // angle by atan2 and the shortest-path fold, from the same double inputs.
  // Eigen's Quaternion::slerp is measured alongside for comparison (printed,
  // not asserted).
  WorstErrors worst, eigen;
  const auto starts = random_quats<double>(16, 104);
  std::size_t n = 0;
  for (const auto& [w, where] : precision_samples<double>(105)) {
    const Eigen::Quaterniond q0 = starts[n++ % starts.size()];
    Eigen::Quaterniond q1 = q0 * to_t<double>(ref_quat(w));
    if (n % 2 == 0) q1.coeffs() = -q1.coeffs();  // antipodal input: same rotation
    const QQuat a = to_q(q0), b = to_q(q1);
    QQuat d = qmul(qconj(a), b);
    if (d.w < 0) d = {-d.w, -d.x, -d.y, -d.z};
    const Q s = sqrtq(d.x * d.x + d.y * d.y + d.z * d.z);
    const Q half = atan2q(s, d.w);
    for (double t : {0.1, 0.5, 0.9}) {
      QQuat step{1, 0, 0, 0};
      if (s > 0) {
        const Q k = sinq(Q(t) * half) / s;
        step = {cosq(Q(t) * half), k * d.x, k * d.y, k * d.z};
      }
      const QQuat ref = qmul(a, step);
      worst.add("slerp(q0, q1, t)", quat_angle(to_q(slerp(q0, q1, t)), ref), where);
      eigen.add("Eigen Quaternion::slerp (not asserted)", quat_angle(to_q(q0.slerp(t, q1)), ref), where);
    }
  }
  worst.report_and_check(1e-14, "double");
  eigen.report_and_check(1.0, "double");
}

/// Right Jacobian J_r(w) = I - a K + b K^2 (K = hat(w)) in 113-bit
/// arithmetic, a = (1 - cos t)/t^2 and b = (t - sin t)/t^3 summed as their
/// power series below t = 0.5 (where the closed forms would cancel even in
/// 113 bits) and from the closed forms above.
QMat ref_right_jacobian(const Eigen::Vector3d& w) {
  const Q x = w.x(), y = w.y(), z = w.z();
  const Q t2 = x * x + y * y + z * z;
  Q a = 0, b = 0;
  if (t2 < Q(0.25)) {
    // a = sum (-1)^k t^2k / (2k+2)!,  b = sum (-1)^k t^2k / (2k+3)!
    Q term_a = Q(1) / 2, term_b = Q(1) / 6;
    for (int k = 0; k < 30; ++k) {
      a += term_a;
      b += term_b;
      term_a *= -t2 / Q((2 * k + 3) * (2 * k + 4));
      term_b *= -t2 / Q((2 * k + 4) * (2 * k + 5));
    }
  } else {
    const Q t = sqrtq(t2);
    a = (1 - cosq(t)) / t2;
    b = (t - sinq(t)) / (t2 * t);
  }
  const Q k[3][3] = {{0, -z, y}, {z, 0, -x}, {-y, x, 0}};
  QMat j{};
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < 3; ++c) {
      Q kk = 0;
      for (int l = 0; l < 3; ++l) kk += k[i][l] * k[l][c];
      j.m[i][c] = (i == c ? 1 : 0) - a * k[i][c] + b * kk;
    }
  return j;
}

TEST(Precision, JacobiansAgainstFloat128) {
  // Frobenius errors of J_r and of J_r^-1 (as |J_r^-1 J_r,ref - I|) for angles
  // across [0, pi], including both sides of the series threshold t = 0.1.
  WorstErrors worst;
  for (const auto& [w, where] : precision_samples<double>(106)) {
    const QMat ref = ref_right_jacobian(w);
    const QMat jr = to_q(Eigen::Matrix3d(so3::right_jacobian(w)));
    const QMat jr_inv = to_q(Eigen::Matrix3d(so3::right_jacobian_inverse(w)));
    Q diff = 0, inv_diff = 0;
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) {
        diff += (jr.m[i][c] - ref.m[i][c]) * (jr.m[i][c] - ref.m[i][c]);
        Q prod = 0;
        for (int l = 0; l < 3; ++l) prod += jr_inv.m[i][l] * ref.m[l][c];
        prod -= (i == c ? 1 : 0);
        inv_diff += prod * prod;
      }
    worst.add("right_jacobian (Frobenius)", sqrtq(diff), where);
    worst.add("right_jacobian_inverse (Frobenius)", sqrtq(inv_diff), where);
  }
  worst.report_and_check(2e-15, "double", "Frobenius error");
}

TEST(Precision, ExpLogInFloat) {
  // float: the same measurements, bound 8 float epsilons (9.5e-7 rad; a
  // round trip is two roundings of ~2 eps each, plus the input's).
  WorstErrors worst;
  for (const auto& [w, where] : precision_samples<float>(103)) {
    const QQuat q_ref = ref_quat(w);
    const Eigen::Quaternionf q_f = to_t<float>(q_ref);
    worst.add("exp_quat(w)", quat_angle(to_q(so3::exp_quat(w)), q_ref), where);
    worst.add("exp(w) (matrix)", matrix_angle(to_q(so3::exp(w)), ref_matrix(w)), where);
    worst.add("log_quat(q)", quat_angle(ref_quat(so3::log_quat(q_f)), to_q(q_f)), where);
    worst.add("log(exp(w)) vs w", quat_angle(ref_quat(so3::log(so3::exp(w))), q_ref), where);
  }
  worst.report_and_check(8 * static_cast<double>(epsilon<float>()), "float");
}

}  // namespace
}  // namespace rotkit::test
