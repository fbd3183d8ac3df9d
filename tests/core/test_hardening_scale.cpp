// Root cause 1 of the hardening issue: squared norms overflowing (or
// underflowing) inside finite input. Every conversion and so3 function is
// measured at extreme scales (subnormal, 1e-300, 1e150 .. DBL_MAX) against
// __float128 references (float128_reference.h: quad's exponent reaches
// 1e4932, so its sums of squares never overflow, and sinq / cosq reduce huge
// angles exactly). Inputs whose norm is exactly representable (3 * 2^k,
// 4 * 2^k; axis-aligned) make the reference the exact rotation; for the
// others (1e155, 1e155, 0) only what is well defined is asserted: a unit
// rotation about the right axis.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core_test_util.h"
#include "float128_reference.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/so3.h"

namespace rotkit::test {
namespace {

constexpr double kDenormMin = std::numeric_limits<double>::denorm_min();

bool all_finite(const Eigen::Quaterniond& q) { return q.coeffs().allFinite(); }

::testing::AssertionResult IsUnitQuaternion(const Eigen::Quaterniond& q) {
  if (!all_finite(q)) return ::testing::AssertionFailure() << "non-finite quaternion " << q.coeffs().transpose();
  if (std::abs(q.norm() - 1) > 1e-15) return ::testing::AssertionFailure() << "norm " << q.norm();
  return ::testing::AssertionSuccess();
}

/// Rotation vectors with exactly representable norms from 2^-1074 to near
/// DBL_MAX: axis-aligned and (3, 4, 0) / 5 scaled by powers of two.
std::vector<Eigen::Vector3d> exact_norm_rotvecs() {
  std::vector<Eigen::Vector3d> out;
  for (int e : {-1074, -1060, -1022, -1000, -600, -520, -300, 0, 100, 400, 520, 600, 900, 1000, 1020}) {
    const double s = std::ldexp(1.0, e);
    out.push_back({s, 0, 0});
    out.push_back({0, -s, 0});
    if (e > -1070) out.push_back({3 * s / 4, 0, s});  // norm 5/4 s: (0.75, 0, 1) has norm 1.25
    if (e < 1020) out.push_back({3 * s, -4 * s, 0});
  }
  for (double big : {1e300, -1e300, 1e155, 1e200, DBL_MAX, -DBL_MAX}) out.push_back({0, 0, big});
  return out;
}

TEST(HardeningScale, ExpOfHugeAndTinyRotationVectorsIsTheExactRotation) {
  for (const Eigen::Vector3d& w : exact_norm_rotvecs()) {
    SCOPED_TRACE(::testing::Message() << "w = " << w.transpose());
    const QQuat ref = ref_quat(w);  // (cos(theta/2), sin(theta/2) n) in quad, exact reduction
    const Eigen::Quaterniond q = so3::exp_quat(w);
    ASSERT_TRUE(IsUnitQuaternion(q));
    EXPECT_LE(static_cast<double>(quat_angle(to_q(q), ref)), 4e-16);
    EXPECT_LE(static_cast<double>(quat_angle(to_q(quat_from_rotvec(w)), ref)), 4e-16);
    const Eigen::Matrix3d r = matrix_from_rotvec(w);
    ASSERT_TRUE(r.allFinite());
    EXPECT_LE(static_cast<double>(matrix_angle(to_q(r), ref_matrix(w))), 1e-15);
    // The log of the result is the reduced rotation vector, |.| <= pi, and
    // the same rotation.
    const Eigen::Vector3d back = rotvec_from_quat(quat_from_rotvec(w));
    ASSERT_TRUE(back.allFinite());
    EXPECT_LE(back.norm(), pi<double>() * (1 + 1e-15));
    EXPECT_LE(static_cast<double>(quat_angle(ref_quat(back), ref)), 1e-15);
  }
}

TEST(HardeningScale, TheHostileExamplesGiveUnitRotationsAboutTheirAxes) {
  // (1e155, 1e155, 0): |w|^2 = 2e310 overflowed to inf and exp gave NaN. Its
  // norm is not representable, so its angle modulo 2 pi is not defined by the
  // double input; the axis is.
  for (const Eigen::Vector3d& w : {Eigen::Vector3d(1e155, 1e155, 0), Eigen::Vector3d(-1e200, 3e199, 7e198),
                                   Eigen::Vector3d(DBL_MAX, DBL_MAX, DBL_MAX)}) {
    SCOPED_TRACE(::testing::Message() << "w = " << w.transpose());
    const Eigen::Quaterniond q = quat_from_rotvec(w);
    ASSERT_TRUE(IsUnitQuaternion(q));
    if (q.vec().norm() > 1e-3) {
      EXPECT_LE(q.vec().normalized().cross(w.normalized()).norm(), 1e-15);
    }
    const Eigen::Matrix3d r = matrix_from_rotvec(w);
    EXPECT_TRUE(is_rotation(r, 1e-14));
    EXPECT_LE(angle_between(Eigen::Quaterniond(quat_from_matrix(r)), q), 1e-15);
  }
}

TEST(HardeningScale, LogOfQuaternionsOfAnyMagnitudeIsTheLogOfTheUnitQuaternion) {
  // q scaled by 2^e is the same rotation; e down to the subnormal range (the
  // components 0.5, 0.25 and 0.125 times 2^-1070 are still exact) and up to
  // 2^1020. Before: |v|^2 overflowed (NaN) or underflowed (0/0 = NaN).
  const std::vector<Eigen::Vector4d> unit_wxyz = {{1, 0, 0, 0},       {0.5, 0.5, 0.5, 0.5},     {0, 0, 0, 1},
                                                  {0.5, -0.5, 0.5, -0.5}, {0.96, 0.28, 0, 0},   {0.28, 0, 0.96, 0}};
  for (const Eigen::Vector4d& u : unit_wxyz) {
    const Eigen::Quaterniond unit(u[0], u[1], u[2], u[3]);
    for (int e : {-1070, -1050, -1000, -700, -510, -300, 300, 510, 700, 1000, 1020}) {
      SCOPED_TRACE(::testing::Message() << "q = " << u.transpose() << " * 2^" << e);
      const Eigen::Vector4d c = std::ldexp(1.0, e) * u;
      const Eigen::Quaterniond q(c[0], c[1], c[2], c[3]);
      // The reference is the input as stored (subnormal components have
      // lost bits), normalized in quad.
      const QQuat ref = to_q(q);
      const Eigen::Quaterniond ref_d = to_t<double>(ref);
      const Eigen::Vector3d w = rotvec_from_quat(q);
      ASSERT_TRUE(w.allFinite());
      EXPECT_LE(static_cast<double>(quat_angle(ref_quat(w), ref)), 1e-15);
      const Eigen::Quaterniond n = normalize_quaternion(q);
      EXPECT_LE((n.coeffs() - ref_d.coeffs()).norm(), 3e-16);
      EXPECT_NEAR(geodesic_distance(q, ref_d), 0.0, 1e-15);
      const EulerAngles<double> angles = euler_from_quat(q, EulerSequence::parse("ZYX"));
      ASSERT_TRUE(angles.angles.allFinite());
      EXPECT_LE(angle_between(quat_from_euler(angles.angles, EulerSequence::parse("ZYX")), ref_d), 1e-15);
    }
  }
  EXPECT_THROW(rotvec_from_quat(Eigen::Quaterniond(0, 0, 0, 0)), InvalidInput);
}

TEST(HardeningScale, NormalizationOfTinyHugeAndSubnormalQuaternions) {
  // (1e-300, 0, 0, 0) and (denorm_min, 0, 0, 0) are the identity; a
  // quaternion whose squares fall partly into the subnormal range keeps full
  // relative precision (quad reference).
  EXPECT_EQ(normalize_quaternion(Eigen::Quaterniond(1e-300, 0, 0, 0)).coeffs(), Eigen::Vector4d(0, 0, 0, 1));
  EXPECT_EQ(normalize_quaternion(Eigen::Quaterniond(kDenormMin, 0, 0, 0)).coeffs(), Eigen::Vector4d(0, 0, 0, 1));
  EXPECT_EQ(normalize_quaternion(Eigen::Quaterniond(0, 0, -DBL_MAX, 0)).coeffs(), Eigen::Vector4d(0, -1, 0, 0));
  for (const Eigen::Vector4d& c : {Eigen::Vector4d(1e-160, 3e-161, -2e-162, 7e-160), Eigen::Vector4d(1e300, -1e300, 1e300, 1e299),
                                   Eigen::Vector4d(DBL_MAX, DBL_MAX, -DBL_MAX, DBL_MAX), Eigen::Vector4d(3e-320, 4e-320, 0, 0)}) {
    SCOPED_TRACE(::testing::Message() << "q = " << c.transpose());
    const Eigen::Quaterniond q(c[0], c[1], c[2], c[3]);
    const QQuat ref = to_q(q);  // normalized in quad
    const Eigen::Quaterniond n = normalize_quaternion(q);
    EXPECT_NEAR(n.w(), static_cast<double>(ref.w), 4e-16);
    EXPECT_NEAR(n.x(), static_cast<double>(ref.x), 4e-16);
    EXPECT_NEAR(n.y(), static_cast<double>(ref.y), 4e-16);
    EXPECT_NEAR(n.z(), static_cast<double>(ref.z), 4e-16);
    EXPECT_NEAR(n.norm(), 1.0, 4e-16);
  }
  // nlerp normalizes too: between unit inputs any t works (also huge, below).
  EXPECT_THROW(normalize_quaternion(Eigen::Quaterniond(0, 0, 0, 0)), InvalidInput);
}

TEST(HardeningScale, AxisAngleWithHugeAnglesAndAxesOfAnyLength) {
  // angle 1e300 about z: the rotation by 1e300 rad is (cos 5e299, sin 5e299 z),
  // reduced against the true pi (quad reference). Before: NaN.
  for (double angle : {1e300, -1e300, 1e22, 4.0, -7.5, DBL_MAX, 1e17 + 64}) {
    for (double scale : {1.0, 1e-300, kDenormMin * 8, 1e300, DBL_MAX}) {
      SCOPED_TRACE(::testing::Message() << "angle " << angle << " axis scale " << scale);
      const Eigen::Vector3d axis(0, 0, scale);
      const QQuat ref = ref_quat(Eigen::Vector3d(0, 0, angle));
      const Eigen::Quaterniond q = quat_from_axis_angle(axis, angle);
      ASSERT_TRUE(IsUnitQuaternion(q));
      EXPECT_LE(static_cast<double>(quat_angle(to_q(q), ref)), 4e-16);
      const Eigen::Vector3d w = rotvec_from_axis_angle(axis, angle);
      ASSERT_TRUE(w.allFinite());
      EXPECT_LE(w.norm(), pi<double>());
      EXPECT_LE(static_cast<double>(quat_angle(ref_quat(w), ref)), 1e-15);
    }
  }
  // A non-axis-aligned unit direction given at scale 1e-300 and 1e300.
  const Eigen::Vector3d direction(0.36, 0.48, 0.8);  // exactly unit up to rounding of the decimals
  for (double scale : {1e-300, 1e300}) {
    const Eigen::Quaterniond q = quat_from_axis_angle(Eigen::Vector3d(scale * direction), 1.0);
    EXPECT_LE(angle_between(q, quat_from_axis_angle(direction, 1.0)), 4e-16);
  }
  // Axis and angle of huge and tiny rotation vectors.
  const AxisAngle<double> big = axis_angle_from_rotvec(Eigen::Vector3d(3e300, 0, -4e300));
  EXPECT_NEAR(big.angle, 5e300, 5e300 * 4e-16);
  EXPECT_LE((big.axis - Eigen::Vector3d(0.6, 0, -0.8)).norm(), 4e-16);
  const AxisAngle<double> tiny = axis_angle_from_rotvec(Eigen::Vector3d(3 * kDenormMin, 4 * kDenormMin, 0));
  EXPECT_EQ(tiny.angle, 5 * kDenormMin);
  EXPECT_NEAR(tiny.axis.norm(), 1.0, 4e-16);
  EXPECT_THROW(rotvec_from_axis_angle(Eigen::Vector3d(0, 0, 0), 1.0), InvalidInput);
  EXPECT_THROW(quat_from_axis_angle(Eigen::Vector3d(1, 0, 0), std::numeric_limits<double>::infinity()), InvalidInput);
}

/// q of MRP p by the textbook formula in quad (p^2 = 1e400 is finite there).
QQuat ref_quat_from_mrp(const Eigen::Vector3d& p) {
  const Q x = p.x(), y = p.y(), z = p.z();
  const Q n2 = x * x + y * y + z * z;
  const Q d = 1 + n2;
  return {(1 - n2) / d, 2 * x / d, 2 * y / d, 2 * z / d};
}

TEST(HardeningScale, MrpOfAnyMagnitude) {
  // |p| -> infinity is the rotation by 2 pi about p: (-1, ~0); before, NaN.
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(1e200, 0, 0), Eigen::Vector3d(-3e160, 4e160, 1e159), Eigen::Vector3d(DBL_MAX, -DBL_MAX, DBL_MAX),
        Eigen::Vector3d(1e16, 2e16, 0), Eigen::Vector3d(1e-300, 0, -2e-300), Eigen::Vector3d(kDenormMin, 0, 0),
        Eigen::Vector3d(3, -4, 12), Eigen::Vector3d(1e8, 1e7, 0)}) {
    SCOPED_TRACE(::testing::Message() << "p = " << p.transpose());
    const Eigen::Quaterniond q = quat_from_mrp(p);
    ASSERT_TRUE(IsUnitQuaternion(q));
    const QQuat ref = ref_quat_from_mrp(p);
    EXPECT_LE(static_cast<double>(quat_angle(to_q(q), ref)), 1e-15);
    // The vector part keeps its relative precision, not only its absolute one.
    const QQuat qc = to_q(canonical(q));
    const Q vec_norm = sqrtq(ref.x * ref.x + ref.y * ref.y + ref.z * ref.z);
    if (vec_norm > 0) {
      const Q sign = ref.w < 0 ? -1 : 1;
      const Q dx = qc.x - sign * ref.x, dy = qc.y - sign * ref.y, dz = qc.z - sign * ref.z;
      EXPECT_LE(static_cast<double>(sqrtq(dx * dx + dy * dy + dz * dz) / vec_norm), 1e-15);
    }
    EXPECT_LE(angle_between(quat_from_mrp(mrp_from_quat(q)), q), 1e-15);
  }
}

/// Right Jacobian in quad: J_r = I - a K + b K^2 with a = (1 - cos t)/t^2,
/// b = (t - sin t)/t^3 (t >= 1 here, no cancellation), K = hat(w).
QMat ref_right_jacobian_large(const Eigen::Vector3d& w) {
  const Q x = w.x(), y = w.y(), z = w.z();
  const Q t2 = x * x + y * y + z * z, t = sqrtq(t2);
  const Q a = (1 - cosq(t)) / t2, b = (t - sinq(t)) / (t2 * t);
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

/// J_r^-1 = I + K / 2 + c K^2, c = 1/t^2 - (1 + cos t) / (2 t sin t), in quad.
QMat ref_right_jacobian_inverse_large(const Eigen::Vector3d& w) {
  const Q x = w.x(), y = w.y(), z = w.z();
  const Q t2 = x * x + y * y + z * z, t = sqrtq(t2);
  const Q c = 1 / t2 - (1 + cosq(t)) / (2 * t * sinq(t));
  const Q k[3][3] = {{0, -z, y}, {z, 0, -x}, {-y, x, 0}};
  QMat j{};
  for (int i = 0; i < 3; ++i)
    for (int col = 0; col < 3; ++col) {
      Q kk = 0;
      for (int l = 0; l < 3; ++l) kk += k[i][l] * k[l][col];
      j.m[i][col] = (i == col ? 1 : 0) + k[i][col] / 2 + c * kk;
    }
  return j;
}

TEST(HardeningScale, JacobiansOfHugeRotationVectors) {
  // b = (t - sin t)/t^3 underflowed against K^2 overflowing (t > 1e102 lost
  // the K^2 term, t > 1e154 gave NaN). Reference in quad.
  // Norms exactly representable (axis-aligned, or (3, 4) 2^k), so that the
  // quad reference sees the same angle (the inverse's cot(t/2) depends on
  // t modulo 2 pi).
  for (const Eigen::Vector3d& w :
       {Eigen::Vector3d(1e120, 0, 0), Eigen::Vector3d(0, std::ldexp(3.0, 660), std::ldexp(-4.0, 660)),
        Eigen::Vector3d(0, 0, -1e300), Eigen::Vector3d(7, 0, 0), Eigen::Vector3d(std::ldexp(3.0, 300), std::ldexp(4.0, 300), 0),
        Eigen::Vector3d(DBL_MAX, 0, 0), Eigen::Vector3d(0, 1e80, 0)}) {
    SCOPED_TRACE(::testing::Message() << "w = " << w.transpose());
    const QMat ref = ref_right_jacobian_large(w);
    const Eigen::Matrix3d jr = so3::right_jacobian(w), jl = so3::left_jacobian(w);
    ASSERT_TRUE(jr.allFinite());
    ASSERT_TRUE(jl.allFinite());
    Q err = 0;
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) {
        err = fmaxq(err, fabsq(Q(jr(i, c)) - ref.m[i][c]));
        err = fmaxq(err, fabsq(Q(jl(c, i)) - ref.m[i][c]));  // J_l = J_r^T
      }
    EXPECT_LE(static_cast<double>(err), 4e-15);
    // The inverse against its closed form in quad, relative to its size
    // (it grows like theta / 2).
    const QMat ref_inv = ref_right_jacobian_inverse_large(w);
    const Eigen::Matrix3d jr_inv = so3::right_jacobian_inverse(w), jl_inv = so3::left_jacobian_inverse(w);
    ASSERT_TRUE(jr_inv.allFinite());
    ASSERT_TRUE(jl_inv.allFinite());
    Q inv_err = 0, inv_size = 0;
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) {
        inv_err = fmaxq(inv_err, fabsq(Q(jr_inv(i, c)) - ref_inv.m[i][c]));
        inv_err = fmaxq(inv_err, fabsq(Q(jl_inv(c, i)) - ref_inv.m[i][c]));
        inv_size = fmaxq(inv_size, fabsq(ref_inv.m[i][c]));
      }
    EXPECT_LE(static_cast<double>(inv_err / inv_size), 1e-14);
    if (w.norm() < 100) {
      EXPECT_LE((jr_inv * jr - Eigen::Matrix3d::Identity()).norm(), 1e-13);
    }
  }
}

TEST(HardeningScale, EulerWithHugeAnglesInRadiansAndDegrees) {
  // Radians: reference product of axis quaternions in quad (exact reduction).
  // Degrees: the angle modulo 360 (fmodq, exact) converted in quad.
  const std::vector<Eigen::Vector3d> angle_sets = {{1e300, -2e300, 3e299}, {DBL_MAX, 1e22, -DBL_MAX},
                                                   {1e17, 4e16, -1e155}, {540, -900, 1e6}};
  for (const EulerSequence& seq : EulerSequence::all()) {
    for (const Eigen::Vector3d& a : angle_sets) {
      SCOPED_TRACE(::testing::Message() << seq.name() << " angles " << a.transpose());
      const Eigen::Quaterniond q = quat_from_euler(a, seq);
      ASSERT_TRUE(IsUnitQuaternion(q));
      EXPECT_LE(static_cast<double>(quat_angle(to_q(q), ref_quat_from_euler(a, seq))), 1e-15);
      const Eigen::Quaterniond qd = quat_from_euler(a, seq, AngleUnit::degrees);
      ASSERT_TRUE(IsUnitQuaternion(qd));
      QQuat parts[3];
      for (int k = 0; k < 3; ++k) {
        const Q half = fmodq(Q(a[k]), 360) * (acosq(Q(-1)) / 180) / 2;
        Q v[3] = {0, 0, 0};
        v[seq.axes[k]] = sinq(half);
        parts[k] = {cosq(half), v[0], v[1], v[2]};
      }
      const QQuat ref_deg = seq.intrinsic ? qmul(qmul(parts[0], parts[1]), parts[2])
                                          : qmul(qmul(parts[2], parts[1]), parts[0]);
      EXPECT_LE(static_cast<double>(quat_angle(to_q(qd), ref_deg)), 1e-15);
      // And back: finite angles in range that reproduce the rotation.
      const EulerAngles<double> e = euler_from_quat(q, seq);
      ASSERT_TRUE(e.angles.allFinite());
      EXPECT_LE(e.angles.cwiseAbs().maxCoeff(), pi<double>());
      EXPECT_LE(angle_between(quat_from_euler(e.angles, seq), q), 1e-14);
    }
  }
}

TEST(HardeningScale, MatricesWithHugeEntriesAreNotRotationsAndConvertToFiniteNumbers) {
  // 1e200 R: M^T M overflowed to inf - inf = NaN and the NaN comparisons let
  // checked_rotation pass it (returning R). Now a clear error.
  const Eigen::Matrix3d r = matrix_from_quat(Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5));
  for (double scale : {1e200, 1e300, DBL_MAX / 2, 1e-200, 1e-300}) {
    SCOPED_TRACE(::testing::Message() << "scale " << scale);
    const Eigen::Matrix3d m = scale * r;
    EXPECT_FALSE(is_rotation(m));
    EXPECT_THROW(checked_rotation(m), InvalidInput);
    // The projection is scale free: the nearest rotation of c R is R.
    EXPECT_LE((closest_rotation(m) - r).norm(), 1e-15);
    EXPECT_LE((closest_rotation_polar(m) - r).norm(), 1e-15);
    EXPECT_LE((closest_rotation_gram_schmidt(m) - r).norm(), 1e-15);
  }
  // Matrix -> quaternion of entries near DBL_MAX (no rotation; preconditions
  // broken) still gives finite numbers, not NaN.
  Eigen::Matrix3d huge;
  huge << DBL_MAX, -DBL_MAX, DBL_MAX, DBL_MAX, DBL_MAX, -DBL_MAX, -DBL_MAX, DBL_MAX, DBL_MAX;
  EXPECT_TRUE(so3::quat_from_matrix(huge).coeffs().allFinite());
  EXPECT_TRUE(rotvec_from_matrix(huge).allFinite());
  // Distances of huge inputs: ||A - B|| = 2 |c| sqrt(3) for A = c R, B = -c R
  // (the difference 2 c R overflowed for c near DBL_MAX / 2).
  EXPECT_NEAR(chordal_distance(Eigen::Matrix3d(1e300 * r), Eigen::Matrix3d(-1e300 * r)), 2e300 * std::sqrt(3.0),
              2e300 * 1e-15);
  const double c = DBL_MAX / 4;
  EXPECT_NEAR(chordal_distance(Eigen::Matrix3d(c * r), Eigen::Matrix3d(-c * r)) / c, 2 * std::sqrt(3.0), 1e-15);
  // The geodesic distance of quaternions is that of their rotations, at any
  // magnitude of either.
  const Eigen::Quaterniond a(0.96, 0.28, 0, 0), b(0.28, 0, 0.96, 0);
  const double ab = 2 * std::atan2(std::sqrt(1 - 0.2688 * 0.2688), 0.2688);  // |a . b| = 0.96 * 0.28
  for (double scale : {1e-300, 1e-307, 1e300, DBL_MAX / 2}) {  // normal: subnormals would round 0.96
    Eigen::Quaterniond sa = a, sb = b;
    sa.coeffs() *= scale;
    sb.coeffs() *= 1e150;
    EXPECT_NEAR(geodesic_distance(sa, sb), ab, 1e-15) << scale;
    EXPECT_NEAR(chordal_distance(sa, sb), 2 * std::sqrt(2.0) * std::sin(ab / 2), 1e-15) << scale;
  }
  // min(|a - b|, |a + b|) of the 4-vectors as given, for components near
  // DBL_MAX / 2 (the squares overflowed): DBL_MAX / 2 * min(|a - b|, |a + b|).
  Eigen::Quaterniond big_a = a, big_b = b;
  big_a.coeffs() *= DBL_MAX / 2;
  big_b.coeffs() *= -DBL_MAX / 2;
  const double d = quaternion_distance(big_a, big_b);
  const double expected = std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
  EXPECT_NEAR(d / (DBL_MAX / 2), expected, 1e-15);
  EXPECT_THROW(geodesic_distance(Eigen::Quaterniond(0, 0, 0, 0), a), InvalidInput);
}

}  // namespace
}  // namespace rotkit::test
