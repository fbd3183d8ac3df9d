// SO(3) exp/log, hat/vee, group axioms, between, rotate, Jacobians, adjoint.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core_test_util.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/so3.h"

namespace rotkit::test {
namespace {

template <typename T>
class So3Typed : public ::testing::Test {};
TYPED_TEST_SUITE(So3Typed, ScalarTypes);

/// Rotation vectors a and b are the same rotation vector: equal within tol,
/// or, both at angle pi (within tol), opposite (w and -w are the same
/// rotation at pi, and rounding may pick either).
template <typename T>
::testing::AssertionResult RotvecNear(const Vector3<T>& a, const Vector3<T>& b, double tol) {
  const double direct = (a - b).template cast<double>().norm();
  if (direct <= tol) return ::testing::AssertionSuccess();
  const double p = pi<double>();
  const double na = a.template cast<double>().norm(), nb = b.template cast<double>().norm();
  if (std::abs(na - p) <= tol && std::abs(nb - p) <= tol &&
      (a + b).template cast<double>().norm() <= tol + 2 * std::abs(na - p)) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "rotation vectors (" << a.transpose() << ") and (" << b.transpose()
                                       << ") differ by " << direct << " > " << tol;
}

TYPED_TEST(So3Typed, HatIsCrossProductAndVeeInvertsIt) {
  using T = TypeParam;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int n = 0; n < 1000; ++n) {
    const Vector3<T> w(T(u(rng)), T(u(rng)), T(u(rng)));
    const Vector3<T> v(T(u(rng)), T(u(rng)), T(u(rng)));
    const Matrix3<T> k = so3::hat(w);
    EXPECT_LE((k * v - w.cross(v)).norm(), eps_tol<T>(16) * w.norm() * v.norm());
    EXPECT_EQ(Matrix3<T>(k + k.transpose()), Matrix3<T>::Zero());  // exactly skew
    EXPECT_EQ(so3::vee(k), w);                                      // exact inverse
  }
  // vee reads the skew part: a symmetric addition does not change it.
  Matrix3<T> m = so3::hat(Vector3<T>(T(1), T(2), T(3)));
  m += Matrix3<T>::Identity() * T(5);
  m(0, 1) += T(0.25);
  m(1, 0) += T(0.25);
  EXPECT_LE((so3::vee(m) - Vector3<T>(T(1), T(2), T(3))).norm(), eps_tol<T>(8));
}

TYPED_TEST(So3Typed, ExpIsTheRotationAboutTheAxisByTheAngle) {
  using T = TypeParam;
  for (const auto& s : rotvec_samples<T>(2000, 21)) {
    SCOPED_TRACE(s.regime);
    const Matrix3<T> r = so3::exp(s.w);
    // Frobenius norm over nine entries, each a few roundings (16 eps was the
    // largest one build's code generation gave; clang's reaches 16.5).
    EXPECT_LE((r.transpose() * r - Matrix3<T>::Identity()).norm(), eps_tol<T>(24));
    EXPECT_NEAR(r.determinant(), T(1), eps_tol<T>(16));
    // Rodrigues' formula, evaluated in double: R = I + sin t K + (1 - cos t) K^2.
    const Eigen::Vector3d wd = s.w.template cast<double>();
    const double t = wd.norm();
    Eigen::Matrix3d expected = Eigen::Matrix3d::Identity();
    if (t > 0) {
      const Eigen::Matrix3d k = so3::hat(Eigen::Vector3d(wd / t));
      expected += std::sin(t) * k + (1 - std::cos(t)) * k * k;
    }
    EXPECT_LE((r.template cast<double>() - expected).norm(), static_cast<double>(eps_tol<T>(16)));
    // The axis is fixed.
    EXPECT_LE((r * s.w - s.w).norm(), eps_tol<T>(16) * (T(1) + s.w.norm()));
    // exp_quat agrees with exp and has w >= 0 for angles <= pi.
    const Quaternion<T> q = so3::exp_quat(s.w);
    EXPECT_GE(q.w(), T(0));
    EXPECT_NEAR(q.norm(), T(1), eps_tol<T>(4));
  }
}

TYPED_TEST(So3Typed, LogInvertsExpInEveryRegime) {
  using T = TypeParam;
  // 4 units of eps relative to pi plus the samples' own rounding.
  const double tol = static_cast<double>(eps_tol<T>(32));
  for (const auto& s : rotvec_samples<T>(3000, 22)) {
    SCOPED_TRACE(s.regime);
    const Vector3<T> from_quat = so3::log_quat(so3::exp_quat(s.w));
    const Vector3<T> from_matrix = so3::log(so3::exp(s.w));
    // Relative precision: near identity |w| itself is tiny.
    const double scale = std::max(1e-300, static_cast<double>(s.w.norm()));
    EXPECT_TRUE(RotvecNear(from_quat, s.w, tol * scale));
    EXPECT_TRUE(RotvecNear(from_matrix, s.w, tol * scale));
    EXPECT_LE(static_cast<double>(from_quat.norm()), pi<double>() + tol);
    // log(q) == log(-q).
    Quaternion<T> neg = so3::exp_quat(s.w);
    neg.coeffs() = -neg.coeffs();
    EXPECT_TRUE(RotvecNear(so3::log_quat(neg), from_quat, tol));
  }
}

TYPED_TEST(So3Typed, ExpInvertsLogOnRandomRotations) {
  using T = TypeParam;
  for (const auto& q : random_quats<T>(3000, 23)) {
    const Matrix3<T> r = q.toRotationMatrix();
    const Vector3<T> w = so3::log(r);
    EXPECT_LE(static_cast<double>(w.norm()), pi<double>() * (1 + 1e-6));
    EXPECT_LE(angle_between(so3::exp(w), r), static_cast<double>(eps_tol<T>(16)));
    EXPECT_LE(angle_between(so3::exp_quat(so3::log_quat(q)), q), static_cast<double>(eps_tol<T>(16)));
  }
}

TYPED_TEST(So3Typed, GroupAxioms) {
  using T = TypeParam;
  const auto qs = random_quats<T>(3001, 24);
  const double tol = static_cast<double>(eps_tol<T>(32));
  for (std::size_t n = 0; n + 2 < qs.size(); n += 3) {
    const Quaternion<T>&a = qs[n], &b = qs[n + 1], &c = qs[n + 2];
    const Matrix3<T> ra = matrix_from_quat(a), rb = matrix_from_quat(b), rc = matrix_from_quat(c);
    // Associativity.
    EXPECT_LE(angle_between(compose(compose(a, b), c), compose(a, compose(b, c))), tol);
    EXPECT_LE((compose(compose(ra, rb), rc) - compose(ra, compose(rb, rc))).norm(), T(tol));
    // Inverse and identity.
    EXPECT_LE(angle_between(compose(a, inverse(a)), Quaternion<T>::Identity()), tol);
    EXPECT_LE(angle_between(compose(inverse(a), a), Quaternion<T>::Identity()), tol);
    EXPECT_LE((compose(ra, inverse(ra)) - Matrix3<T>::Identity()).norm(), T(tol));
    EXPECT_EQ(compose(a, Quaternion<T>::Identity()).coeffs(), a.coeffs());
    EXPECT_EQ(compose(Quaternion<T>::Identity(), a).coeffs(), a.coeffs());
    EXPECT_EQ(compose(ra, Matrix3<T>(Matrix3<T>::Identity())), ra);
    // Quaternion and matrix composition are the same group (R(a b) = R(a) R(b)),
    // with the order of CONVENTIONS.md: R_ac = R_ab R_bc.
    EXPECT_LE(angle_between(matrix_from_quat(compose(a, b)), compose(ra, rb)), tol);
    EXPECT_LE(angle_between(matrix_from_quat(inverse(a)), inverse(ra)), tol);
  }
}

TYPED_TEST(So3Typed, BetweenIsTheRelativeRotationInTheFirstFrame) {
  using T = TypeParam;
  const auto qs = random_quats<T>(2000, 25);
  const double tol = static_cast<double>(eps_tol<T>(32));
  for (std::size_t n = 0; n + 1 < qs.size(); n += 2) {
    const Quaternion<T>&a = qs[n], &b = qs[n + 1];
    const Matrix3<T> ra = matrix_from_quat(a), rb = matrix_from_quat(b);
    // A between(A, B) = B.
    EXPECT_LE(angle_between(compose(a, between(a, b)), b), tol);
    EXPECT_LE(angle_between(compose(ra, between(ra, rb)), rb), tol);
    EXPECT_LE(angle_between(matrix_from_quat(between(a, b)), between(ra, rb)), tol);
    EXPECT_LE((between(ra, rb) - Matrix3<T>(ra.transpose() * rb)).norm(), T(tol));
    // between(A, B) = between(B, A)^-1; between(A, A) = I.
    EXPECT_LE(angle_between(between(a, b), inverse(between(b, a))), tol);
    EXPECT_LE(angle_between(between(a, a), Quaternion<T>::Identity()), tol);
  }
}

TYPED_TEST(So3Typed, RotatePointAndBatch) {
  using T = TypeParam;
  const auto qs = random_quats<T>(200, 26);
  std::mt19937_64 rng(27);
  std::normal_distribution<double> normal(0, 10);
  for (const auto& q : qs) {
    const Matrix3<T> r = matrix_from_quat(q);
    Matrix3X<T> points(3, 17);
    for (int c = 0; c < points.cols(); ++c) points.col(c) = Vector3<T>(T(normal(rng)), T(normal(rng)), T(normal(rng)));
    const Matrix3X<T> by_matrix = rotate(r, points);
    const Matrix3X<T> by_quat = rotate(q, points);
    ASSERT_EQ(by_matrix.cols(), points.cols());
    ASSERT_EQ(by_quat.cols(), points.cols());
    for (int c = 0; c < points.cols(); ++c) {
      const Vector3<T> p = points.col(c);
      const T scale = eps_tol<T>(16) * p.norm();
      const Vector3<T> single_q = rotate(q, p);
      const Vector3<T> single_r = rotate(r, p);
      // q p q^-1 written out as a quaternion product.
      const Quaternion<T> sandwich = q * Quaternion<T>(T(0), p.x(), p.y(), p.z()) * q.conjugate();
      EXPECT_LE((single_q - sandwich.vec()).norm(), scale);
      EXPECT_LE((single_q - single_r).norm(), scale);
      EXPECT_LE((by_matrix.col(c) - single_r).norm(), scale);
      EXPECT_LE((by_quat.col(c) - single_q).norm(), scale);
      EXPECT_NEAR(single_q.norm(), p.norm(), scale);  // rotations preserve length
    }
  }
  // An empty batch stays empty.
  const Matrix3X<T> empty(3, 0);
  EXPECT_EQ(rotate(qs[0], empty).cols(), 0);
  EXPECT_EQ(rotate(matrix_from_quat(qs[0]), empty).cols(), 0);
  // Active rotation: +90 deg about z takes x to y.
  const Quaternion<T> z90 = quat_from_rotvec(Vector3<T>(T(0), T(0), T(pi<double>() / 2)));
  EXPECT_LE((rotate(z90, Vector3<T>(Vector3<T>::UnitX())) - Vector3<T>::UnitY()).norm(), eps_tol<T>(4));
}

TYPED_TEST(So3Typed, PlusMinusAreInverse) {
  using T = TypeParam;
  const auto qs = random_quats<T>(1000, 28);
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> angle(0, 3.0);
  for (const auto& q : qs) {
    const Vector3<T> d = random_unit_vector<T>(rng) * T(angle(rng));
    const double tol = static_cast<double>(eps_tol<T>(64));
    EXPECT_LE((so3::minus(so3::plus(q, d), q) - d).template cast<double>().norm(), tol);
    const Matrix3<T> r = matrix_from_quat(q);
    EXPECT_LE((so3::minus(so3::plus(r, d), r) - d).template cast<double>().norm(), tol);
    // Right perturbation: plus(R, d) = R exp(d).
    EXPECT_LE((so3::plus(r, d) - Matrix3<T>(r * so3::exp(d))).norm(), T(tol));
  }
}

TYPED_TEST(So3Typed, QuatFromMatrixTakesEveryShepperdBranch) {
  using T = TypeParam;
  // Rotations whose largest of (trace, R00, R11, R22) is each one in turn,
  // including exactly pi about each axis.
  const T p = largest_not_above_pi<T>();
  const std::vector<Vector3<T>> ws = {
      Vector3<T>(T(0.1), T(0.2), T(0.3)),  Vector3<T>(T(3.0), T(0.1), T(0.2)), Vector3<T>(T(0.1), T(3.0), T(0.2)),
      Vector3<T>(T(0.1), T(0.2), T(3.0)),  Vector3<T>(p, T(0), T(0)),          Vector3<T>(T(0), p, T(0)),
      Vector3<T>(T(0), T(0), p),           Vector3<T>(T(-2.9), T(0.5), T(0.4))};
  for (const auto& w : ws) {
    const Quaternion<T> expected = so3::exp_quat(w);
    const Quaternion<T> got = so3::quat_from_matrix(so3::exp(w));
    EXPECT_TRUE(QuatNearEitherSign(got, expected, static_cast<double>(eps_tol<T>(16))));
    EXPECT_GE(got.w(), T(0));
  }
}

// ---- Jacobians (double: central finite differences need the precision) ----

std::vector<Eigen::Vector3d> jacobian_points() {
  std::vector<Eigen::Vector3d> out = {Eigen::Vector3d::Zero(), Eigen::Vector3d(1e-9, -2e-9, 3e-9),
                                      Eigen::Vector3d(0.05, 0.02, -0.07),  // inside the series branch (t < 0.1)
                                      Eigen::Vector3d(0.0999, 0.001, 0), Eigen::Vector3d(0.1001, 0.001, 0),
                                      Eigen::Vector3d(1.0, -0.5, 0.3), Eigen::Vector3d(0, 0, 3.0),
                                      Eigen::Vector3d(2.0, 2.0, -0.5).normalized() * 3.1};
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> angle(0, 3.1);
  for (int n = 0; n < 300; ++n) out.push_back(random_unit_vector<double>(rng) * angle(rng));
  return out;
}

// Central difference of f: R^3 -> R^3 (tangent of SO(3)), step h.
template <typename F>
Eigen::Matrix3d central_difference(const F& f, double h) {
  Eigen::Matrix3d j;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(i) * h;
    j.col(i) = (f(e) - f(-e)) / (2 * h);
  }
  return j;
}

TEST(So3Jacobians, RightAndLeftJacobiansMatchFiniteDifferences) {
  const double h = 1e-6;
  for (const Eigen::Vector3d& w : jacobian_points()) {
    SCOPED_TRACE(::testing::Message() << "w = " << w.transpose());
    const Eigen::Matrix3d r = so3::exp(w);
    // exp(w + d) = exp(w) exp(J_r d)  =>  J_r = d/dd log(exp(w)^T exp(w + d)).
    const Eigen::Matrix3d jr_fd = central_difference(
        [&](const Eigen::Vector3d& d) { return so3::log(Eigen::Matrix3d(r.transpose() * so3::exp(Eigen::Vector3d(w + d)))); }, h);
    const Eigen::Matrix3d jl_fd = central_difference(
        [&](const Eigen::Vector3d& d) { return so3::log(Eigen::Matrix3d(so3::exp(Eigen::Vector3d(w + d)) * r.transpose())); }, h);
    const Eigen::Matrix3d jr = so3::right_jacobian(w);
    const Eigen::Matrix3d jl = so3::left_jacobian(w);
    EXPECT_LE((jr - jr_fd).norm(), 1e-8);
    EXPECT_LE((jl - jl_fd).norm(), 1e-8);
    // Identities: J_l = J_r^T = R J_r, and the inverses.
    EXPECT_LE((jl - jr.transpose()).norm(), 1e-15);
    EXPECT_LE((jl - r * jr).norm(), 1e-14);
    EXPECT_LE((so3::right_jacobian_inverse(w) * jr - Eigen::Matrix3d::Identity()).norm(), 1e-13);
    EXPECT_LE((so3::left_jacobian_inverse(w) * jl - Eigen::Matrix3d::Identity()).norm(), 1e-13);
    // The inverse right Jacobian is the derivative of log: log(R exp(d)) ~ w + J_r^-1 d.
    const Eigen::Matrix3d jr_inv_fd = central_difference(
        [&](const Eigen::Vector3d& d) { return Eigen::Vector3d(so3::log(Eigen::Matrix3d(r * so3::exp(d))) - w); }, h);
    if (w.norm() < 3.0) {  // near pi, log's branch cut is within h of w
      EXPECT_LE((so3::right_jacobian_inverse(w) - jr_inv_fd).norm(), 1e-7);
    }
  }
}

TEST(So3Jacobians, FloatJacobiansAgreeWithDouble) {
  for (const Eigen::Vector3d& w : jacobian_points()) {
    const Eigen::Vector3f wf = w.cast<float>();
    const Eigen::Vector3d wr = wf.cast<double>();  // the float input, exactly
    EXPECT_LE((so3::right_jacobian(wf).cast<double>() - so3::right_jacobian(wr)).norm(), 1e-6);
    EXPECT_LE((so3::right_jacobian_inverse(wf).cast<double>() - so3::right_jacobian_inverse(wr)).norm(), 2e-6);
    EXPECT_LE((so3::left_jacobian_inverse(wf).cast<double>() - so3::left_jacobian_inverse(wr)).norm(), 2e-6);
  }
}

TEST(So3Jacobians, AdjointMovesATangentVectorAcrossTheRotation) {
  const auto qs = random_quats<double>(500, 32);
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> angle(0, 3.0);
  for (const auto& q : qs) {
    const Eigen::Matrix3d r = q.toRotationMatrix();
    const Eigen::Vector3d d = random_unit_vector<double>(rng) * angle(rng);
    // R exp(d) = exp(Ad_R d) R.
    const Eigen::Matrix3d lhs = r * so3::exp(d);
    const Eigen::Matrix3d rhs = so3::exp(Eigen::Vector3d(so3::adjoint(r) * d)) * r;
    EXPECT_LE((lhs - rhs).norm(), 1e-14);
    // Ad_R hat(d) form: R hat(d) R^T = hat(R d).
    EXPECT_LE((r * so3::hat(d) * r.transpose() - so3::hat(Eigen::Vector3d(so3::adjoint(r) * d))).norm(), 1e-14);
  }
}

}  // namespace
}  // namespace rotkit::test
