// Conversions among quaternion, matrix, rotation vector, axis-angle and MRP;
// the canonical sign; checked normalization; buffer orders.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core_test_util.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/quaternion.h"

namespace rotkit::test {
namespace {

template <typename T>
class ConvertTyped : public ::testing::Test {};
TYPED_TEST_SUITE(ConvertTyped, ScalarTypes);

template <typename T>
bool is_canonical(const Quaternion<T>& q) {
  if (q.w() != T(0)) return q.w() > T(0);
  if (q.x() != T(0)) return q.x() > T(0);
  if (q.y() != T(0)) return q.y() > T(0);
  return q.z() > T(0);
}

TYPED_TEST(ConvertTyped, EveryRoundTripReproducesTheRotation) {
  using T = TypeParam;
  const double tol = static_cast<double>(eps_tol<T>(32));
  for (const auto& s : rotvec_samples<T>(3000, 41)) {
    SCOPED_TRACE(::testing::Message() << s.regime << " w = " << s.w.transpose());
    const Quaternion<T> q = quat_from_rotvec(s.w);
    EXPECT_TRUE(is_canonical(q));
    // quat -> matrix -> quat.
    const Matrix3<T> r = matrix_from_quat(q);
    const Quaternion<T> q_from_r = quat_from_matrix(r);
    EXPECT_TRUE(is_canonical(q_from_r));
    EXPECT_LE(angle_between(q_from_r, q), tol);
    EXPECT_NEAR(q_from_r.norm(), T(1), eps_tol<T>(4));
    // matrix -> quat -> matrix.
    EXPECT_LE((matrix_from_quat(q_from_r) - r).norm(), T(tol));
    // rotvec <-> matrix.
    EXPECT_LE(angle_between(matrix_from_rotvec(s.w), r), tol);
    EXPECT_LE(angle_between(matrix_from_rotvec(rotvec_from_matrix(r)), r), tol);
    // rotvec <-> quat.
    EXPECT_LE(angle_between(quat_from_rotvec(rotvec_from_quat(q)), q), tol);
    // axis-angle: unit axis, angle in [0, pi].
    const AxisAngle<T> aa = axis_angle_from_quat(q);
    EXPECT_NEAR(aa.axis.norm(), T(1), eps_tol<T>(4));
    EXPECT_GE(aa.angle, T(0));
    EXPECT_LE(aa.angle, T(pi<double>()));  // T's pi: for float slightly above pi
    EXPECT_LE(angle_between(quat_from_axis_angle(aa.axis, aa.angle), q), tol);
    // MRP: |p| <= 1 for the canonical quaternion; round trip.
    const Vector3<T> p = mrp_from_quat(q);
    EXPECT_LE(p.norm(), T(1) + eps_tol<T>(4));
    const Quaternion<T> q_from_p = quat_from_mrp(p);
    EXPECT_TRUE(is_canonical(q_from_p));
    EXPECT_LE(angle_between(q_from_p, q), tol);
    // MRP against its definition n tan(theta/4), computed in double.
    const double theta = s.w.template cast<double>().norm();
    if (theta > 0) {
      const Eigen::Vector3d expected = s.w.template cast<double>() / theta * std::tan(theta / 4);
      EXPECT_LE((p.template cast<double>() - expected).norm(), tol);
    }
    // The MRP shadow -p / |p|^2 is the same rotation.
    if (p.norm() > T(0.1)) {
      const Vector3<T> shadow = -p / p.squaredNorm();
      EXPECT_LE(angle_between(quat_from_mrp(shadow), q), tol);
    }
  }
}

TYPED_TEST(ConvertTyped, AxisAngleConventions) {
  using T = TypeParam;
  // Identity: axis x by convention, angle 0.
  const AxisAngle<T> id = axis_angle_from_rotvec(Vector3<T>(Vector3<T>::Zero()));
  EXPECT_EQ(id.axis, Vector3<T>(Vector3<T>::UnitX()));
  EXPECT_EQ(id.angle, T(0));
  // A non-unit axis is normalized.
  const Vector3<T> w = rotvec_from_axis_angle(Vector3<T>(T(0), T(0), T(2)), T(0.5));
  EXPECT_LE((w - Vector3<T>(T(0), T(0), T(0.5))).norm(), eps_tol<T>(2));
  // Zero, NaN and Inf axes or angles are rejected.
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  EXPECT_THROW(rotvec_from_axis_angle(Vector3<T>(Vector3<T>::Zero()), T(1)), InvalidInput);
  EXPECT_THROW(rotvec_from_axis_angle(Vector3<T>(nan, T(0), T(0)), T(1)), InvalidInput);
  EXPECT_THROW(rotvec_from_axis_angle(Vector3<T>(inf, T(0), T(0)), T(1)), InvalidInput);
  EXPECT_THROW(rotvec_from_axis_angle(Vector3<T>(Vector3<T>::UnitX()), nan), InvalidInput);
  EXPECT_THROW(quat_from_axis_angle(Vector3<T>(Vector3<T>::Zero()), T(1)), InvalidInput);
}

TYPED_TEST(ConvertTyped, CanonicalSignRule) {
  using T = TypeParam;
  auto quat = [](double w, double x, double y, double z) { return Quaternion<T>(T(w), T(x), T(y), T(z)); };
  auto expect_coeffs = [](const Quaternion<T>& q, double w, double x, double y, double z) {
    EXPECT_EQ(q.w(), T(w));
    EXPECT_EQ(q.x(), T(x));
    EXPECT_EQ(q.y(), T(y));
    EXPECT_EQ(q.z(), T(z));
  };
  expect_coeffs(canonical(quat(-0.5, 0.5, -0.5, 0.5)), 0.5, -0.5, 0.5, -0.5);
  expect_coeffs(canonical(quat(0.5, -0.5, -0.5, 0.5)), 0.5, -0.5, -0.5, 0.5);
  // w == 0: the first non-zero of x, y, z decides.
  expect_coeffs(canonical(quat(0, -1, 0, 0)), 0, 1, 0, 0);
  expect_coeffs(canonical(quat(0, 0, -0.6, 0.8)), 0, 0, 0.6, -0.8);
  expect_coeffs(canonical(quat(0, 0, 0.6, -0.8)), 0, 0, 0.6, -0.8);
  expect_coeffs(canonical(quat(0, 0, 0, -1)), 0, 0, 0, 1);
  expect_coeffs(canonical(quat(-0.0, -0.6, 0.8, 0)), 0, 0.6, -0.8, 0);  // -0 counts as 0
  // Outputs at exactly pi, where the tie is real: matrices that are exact
  // half turns (R = 2 n n^T - I) give w == 0 exactly.
  const T s = T(1) / std::sqrt(T(2));
  const std::vector<std::pair<Matrix3<T>, Quaternion<T>>> half_turns = {
      {Vector3<T>(T(1), T(-1), T(-1)).asDiagonal(), quat(0, 1, 0, 0)},
      {Vector3<T>(T(-1), T(1), T(-1)).asDiagonal(), quat(0, 0, 1, 0)},
      {Vector3<T>(T(-1), T(-1), T(1)).asDiagonal(), quat(0, 0, 0, 1)},
      {(Matrix3<T>() << T(0), T(-1), T(0), T(-1), T(0), T(0), T(0), T(0), T(-1)).finished(),
       Quaternion<T>(T(0), s, -s, T(0))},
      {(Matrix3<T>() << T(-1), T(0), T(0), T(0), T(0), T(-1), T(0), T(-1), T(0)).finished(),
       Quaternion<T>(T(0), T(0), s, -s)},
  };
  for (const auto& [r, expected] : half_turns) {
    const Quaternion<T> q = quat_from_matrix(r);
    EXPECT_TRUE(is_canonical(q)) << q.coeffs().transpose();
    EXPECT_LE((q.coeffs() - expected.coeffs()).norm(), eps_tol<T>(4)) << q.coeffs().transpose();
  }
  // Every converter's output is canonical, also for inputs given with w < 0.
  for (const auto& q0 : random_quats<T>(500, 42)) {
    Quaternion<T> neg = q0;
    neg.coeffs() = -neg.coeffs();
    EXPECT_TRUE(is_canonical(quat_from_matrix(matrix_from_quat(neg))));
    EXPECT_TRUE(is_canonical(quat_from_rotvec(rotvec_from_quat(neg))));
    EXPECT_TRUE(is_canonical(quat_from_mrp(mrp_from_quat(neg))));
    EXPECT_LE((mrp_from_quat(neg) - mrp_from_quat(q0)).norm(), eps_tol<T>(4));
  }
}

TYPED_TEST(ConvertTyped, NormalizeAndCheckedUnitQuaternion) {
  using T = TypeParam;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  const Quaternion<T> q = normalize_quaternion(Quaternion<T>(T(2), T(0), T(0), T(0)));
  EXPECT_EQ(q.coeffs(), Quaternion<T>::Identity().coeffs());
  const Quaternion<T> r = normalize_quaternion(Quaternion<T>(T(1), T(2), T(-2), T(4)));
  EXPECT_NEAR(r.norm(), T(1), eps_tol<T>(2));
  EXPECT_NEAR(r.z(), T(0.8), eps_tol<T>(2));
  // Tiny but non-zero norms are fine (no underflow to zero in the norm).
  const Quaternion<T> tiny = normalize_quaternion(Quaternion<T>(T(0), T(1e-30), T(0), T(0)));
  EXPECT_NEAR(tiny.x(), T(1), eps_tol<T>(2));
  const T big = std::numeric_limits<T>::max() / T(4);  // squares overflow
  const Quaternion<T> huge = normalize_quaternion(Quaternion<T>(big, T(0), big, T(0)));
  EXPECT_NEAR(huge.w(), std::sqrt(T(0.5)), eps_tol<T>(2));
  EXPECT_NEAR(huge.y(), std::sqrt(T(0.5)), eps_tol<T>(2));
  for (const Quaternion<T>& bad : {Quaternion<T>(T(0), T(0), T(0), T(0)), Quaternion<T>(nan, T(0), T(0), T(1)),
                                   Quaternion<T>(T(1), T(0), inf, T(0)), Quaternion<T>(T(1), T(0), T(0), -inf)}) {
    EXPECT_THROW(normalize_quaternion(bad), InvalidInput);
    EXPECT_THROW(checked_unit_quaternion(bad), InvalidInput);
  }
  // The message names the input.
  try {
    normalize_quaternion(Quaternion<T>(T(0), T(0), T(0), T(0)), "keyframe 3");
    ADD_FAILURE() << "no throw";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("keyframe 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("zero"), std::string::npos) << e.what();
  }
  // checked: within the tolerance of unit norm passes (and is normalized), beyond it throws.
  const Quaternion<T> near_unit = checked_unit_quaternion(Quaternion<T>(T(1 + 5e-7), T(0), T(0), T(0)));
  EXPECT_NEAR(near_unit.w(), T(1), eps_tol<T>(1));
  EXPECT_THROW(checked_unit_quaternion(Quaternion<T>(T(1.1), T(0), T(0), T(0))), InvalidInput);
  EXPECT_THROW(checked_unit_quaternion(Quaternion<T>(T(0.5), T(0), T(0), T(0))), InvalidInput);
  EXPECT_NO_THROW(checked_unit_quaternion(Quaternion<T>(T(1.1), T(0), T(0), T(0)), 0.2));
  try {
    checked_unit_quaternion(Quaternion<T>(T(2), T(0), T(0), T(0)), 1e-6, "row 7");
    ADD_FAILURE() << "no throw";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("row 7 has norm 2"), std::string::npos) << e.what();
  }
}

TYPED_TEST(ConvertTyped, BufferOrdersAreExplicit) {
  using T = TypeParam;
  const T wxyz[4] = {T(0.1), T(0.2), T(0.3), T(0.4)};
  const Quaternion<T> a = quat_from_buffer(wxyz, QuatOrder::wxyz);
  EXPECT_EQ(a.w(), T(0.1));
  EXPECT_EQ(a.x(), T(0.2));
  EXPECT_EQ(a.z(), T(0.4));
  const Quaternion<T> b = quat_from_buffer(wxyz, QuatOrder::xyzw);
  EXPECT_EQ(b.w(), T(0.4));
  EXPECT_EQ(b.x(), T(0.1));
  T out[4];
  quat_to_buffer(b, out, QuatOrder::xyzw);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(out[k], wxyz[k]);
  quat_to_buffer(a, out, QuatOrder::wxyz);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(out[k], wxyz[k]);
  EXPECT_EQ(to_wxyz(a), Vector4<T>(T(0.1), T(0.2), T(0.3), T(0.4)));
  EXPECT_EQ(to_xyzw(a), Vector4<T>(T(0.2), T(0.3), T(0.4), T(0.1)));
  EXPECT_EQ(from_wxyz(to_wxyz(a)).coeffs(), a.coeffs());
  EXPECT_EQ(from_xyzw(to_xyzw(a)).coeffs(), a.coeffs());
}

TEST(QuatOrder, ParseAndName) {
  EXPECT_EQ(parse_quat_order("wxyz"), QuatOrder::wxyz);
  EXPECT_EQ(parse_quat_order("xyzw"), QuatOrder::xyzw);
  EXPECT_STREQ(to_string(QuatOrder::xyzw), "xyzw");
  EXPECT_STREQ(to_string(QuatOrder::wxyz), "wxyz");
  EXPECT_THROW(parse_quat_order("WXYZ"), InvalidInput);
  EXPECT_THROW(parse_quat_order(""), InvalidInput);
  try {
    parse_quat_order("xywz");
    ADD_FAILURE();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("xywz"), std::string::npos);
  }
}

TEST(ErrorTypes, ParseErrorFormatsFileAndLine) {
  const ParseError e("poses.csv", 12, "quaternion has zero norm");
  EXPECT_STREQ(e.what(), "poses.csv:12: quaternion has zero norm");
  EXPECT_EQ(e.file(), "poses.csv");
  EXPECT_EQ(e.line(), 12u);
  EXPECT_EQ(e.reason(), "quaternion has zero norm");
  EXPECT_EQ(format_number(1e-6), "1e-06");
  EXPECT_EQ(format_number(2.0), "2");
}

}  // namespace
}  // namespace rotkit::test
