// The core under ceres::Jet (automatic differentiation through
// AutoDiffCostFunction, at exactly zero and near zero), and rotkit's
// SO3Manifold against Ceres' manifold invariants and Ceres' own
// EigenQuaternionManifold.
#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>
#include <ceres/manifold.h>
#include <ceres/manifold_test_utils.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "core_test_util.h"
#include "rotkit/core/ceres_manifold.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/so3.h"

namespace rotkit::test {
namespace {

// ---- Jets ----

template <int kIn, int kOut, typename Functor>
Eigen::Matrix<double, kOut, kIn> autodiff_jacobian(const Eigen::Matrix<double, kIn, 1>& x,
                                                   Eigen::Matrix<double, kOut, 1>* value = nullptr) {
  ceres::AutoDiffCostFunction<Functor, kOut, kIn> cost(new Functor);
  Eigen::Matrix<double, kOut, kIn, Eigen::RowMajor> jac;
  Eigen::Matrix<double, kOut, 1> residual;
  const double* params[] = {x.data()};
  double* jacs[] = {jac.data()};
  EXPECT_TRUE(cost.Evaluate(params, residual.data(), jacs));
  if (value) *value = residual;
  return jac;
}

template <int kIn, int kOut, typename Functor>
Eigen::Matrix<double, kOut, kIn> numeric_jacobian(const Eigen::Matrix<double, kIn, 1>& x, double h = 1e-6) {
  Functor f;
  Eigen::Matrix<double, kOut, kIn> jac;
  for (int i = 0; i < kIn; ++i) {
    Eigen::Matrix<double, kIn, 1> plus = x, minus = x;
    plus[i] += h;
    minus[i] -= h;
    Eigen::Matrix<double, kOut, 1> fp, fm;
    f(plus.data(), fp.data());
    f(minus.data(), fm.data());
    jac.col(i) = (fp - fm) / (2 * h);
  }
  return jac;
}

struct ExpQuatFunctor {
  template <typename T>
  bool operator()(const T* w, T* r) const {
    const Quaternion<T> q = so3::exp_quat(Vector3<T>(w[0], w[1], w[2]));
    r[0] = q.w(); r[1] = q.x(); r[2] = q.y(); r[3] = q.z();
    return true;
  }
};
struct LogQuatFunctor {  // q as (w, x, y, z)
  template <typename T>
  bool operator()(const T* q, T* r) const {
    const Vector3<T> w = so3::log_quat(Quaternion<T>(q[0], q[1], q[2], q[3]));
    r[0] = w[0]; r[1] = w[1]; r[2] = w[2];
    return true;
  }
};
struct ExpFunctor {  // row-major 3x3
  template <typename T>
  bool operator()(const T* w, T* r) const {
    const Matrix3<T> m = so3::exp(Vector3<T>(w[0], w[1], w[2]));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r[3 * i + j] = m(i, j);
    return true;
  }
};
struct LogFunctor {  // row-major 3x3
  template <typename T>
  bool operator()(const T* m, T* r) const {
    Matrix3<T> a;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a(i, j) = m[3 * i + j];
    const Vector3<T> w = so3::log(a);
    r[0] = w[0]; r[1] = w[1]; r[2] = w[2];
    return true;
  }
};
struct EulerFunctor {  // intrinsic ZYX and extrinsic xzx, 8 outputs
  template <typename T>
  bool operator()(const T* a, T* r) const {
    const Quaternion<T> q1 = quat_from_euler(Vector3<T>(a[0], a[1], a[2]), EulerSequence::parse("ZYX"));
    const Quaternion<T> q2 = quat_from_euler(Vector3<T>(a[0], a[1], a[2]), EulerSequence::parse("xzx"));
    r[0] = q1.w(); r[1] = q1.x(); r[2] = q1.y(); r[3] = q1.z();
    r[4] = q2.w(); r[5] = q2.x(); r[6] = q2.y(); r[7] = q2.z();
    return true;
  }
};
struct EulerFromQuatFunctor {  // angles of a quaternion (w, x, y, z), sequence YXZ
  template <typename T>
  bool operator()(const T* q, T* r) const {
    const EulerAngles<T> e = euler_from_quat(Quaternion<T>(q[0], q[1], q[2], q[3]), EulerSequence::parse("YXZ"));
    r[0] = e.angles[0]; r[1] = e.angles[1]; r[2] = e.angles[2];
    return true;
  }
};
struct RightJacobianFunctor {  // J_r(w) v and J_r^-1(w) v for a fixed v
  template <typename T>
  bool operator()(const T* w, T* r) const {
    const Vector3<T> wv(w[0], w[1], w[2]);
    const Vector3<T> v(T(0.3), T(-0.7), T(0.2));
    const Vector3<T> a = so3::right_jacobian(wv) * v;
    const Vector3<T> b = so3::right_jacobian_inverse(wv) * v;
    for (int k = 0; k < 3; ++k) { r[k] = a[k]; r[3 + k] = b[k]; }
    return true;
  }
};

std::vector<Eigen::Vector3d> near_zero_points() {
  return {Eigen::Vector3d::Zero(),           Eigen::Vector3d(1e-12, 0, 0),     Eigen::Vector3d(1e-9, -2e-9, 3e-9),
          Eigen::Vector3d(1e-5, 2e-5, -1e-5), Eigen::Vector3d(1.2e-4, 0, 1e-6), Eigen::Vector3d(0.05, 0.02, -0.09),
          Eigen::Vector3d(0.7, -0.2, 1.1),    Eigen::Vector3d(0, 3.0, 0)};
}

TEST(Jets, ExpQuatDerivativeIsExactAtZeroAndMatchesFiniteDifferences) {
  // At w = 0: dq/dw = [0; I/2] (rows w, x, y, z).
  Eigen::Matrix<double, 4, 3> at_zero = Eigen::Matrix<double, 4, 3>::Zero();
  at_zero.bottomRows<3>() = 0.5 * Eigen::Matrix3d::Identity();
  EXPECT_EQ((autodiff_jacobian<3, 4, ExpQuatFunctor>(Eigen::Vector3d::Zero())), at_zero);
  for (const Eigen::Vector3d& w : near_zero_points()) {
    const Eigen::Matrix<double, 4, 3> jet = autodiff_jacobian<3, 4, ExpQuatFunctor>(w);
    EXPECT_TRUE(jet.allFinite());
    EXPECT_LE((jet - numeric_jacobian<3, 4, ExpQuatFunctor>(w)).norm(), 1e-8) << w.transpose();
  }
}

TEST(Jets, LogQuatDerivativeIsExactAtIdentityAndMatchesFiniteDifferences) {
  // At q = 1: dlog/d(w, x, y, z) = [0 | 2 I].
  Eigen::Matrix<double, 3, 4> at_identity = Eigen::Matrix<double, 3, 4>::Zero();
  at_identity.rightCols<3>() = 2 * Eigen::Matrix3d::Identity();
  EXPECT_EQ((autodiff_jacobian<4, 3, LogQuatFunctor>(Eigen::Vector4d(1, 0, 0, 0))), at_identity);
  for (const Eigen::Vector3d& w : near_zero_points()) {
    const Eigen::Quaterniond q = so3::exp_quat(w);
    const Eigen::Vector4d x(q.w(), q.x(), q.y(), q.z());
    const Eigen::Matrix<double, 3, 4> jet = autodiff_jacobian<4, 3, LogQuatFunctor>(x);
    EXPECT_TRUE(jet.allFinite());
    EXPECT_LE((jet - numeric_jacobian<4, 3, LogQuatFunctor>(x)).norm(), 1e-7) << w.transpose();
  }
}

// theta(a, a exp(t)) = |t|: a cone at t = 0. The derivative there is the
// documented 0 (not the NaN of d|v|/dv at v = 0), and on either side of it the
// gradient is the cone's, t / |t| (an independent closed form), down to
// |t| = 1e-9.
TEST(Jets, GeodesicDistanceDerivativeIsZeroAtCoincidentRotationsAndTheConesSlopeBesideThem) {
  using J = ceres::Jet<double, 3>;
  const Eigen::Quaterniond a = Eigen::Quaterniond(0.4, -0.2, 0.7, 0.5).normalized();
  auto distance_at = [&](const Eigen::Vector3d& t) {
    Vector3<J> tj;
    for (int k = 0; k < 3; ++k) tj[k] = J(t[k], k);
    const Quaternion<J> aj = a.cast<J>();
    return geodesic_distance(aj, Quaternion<J>(aj * so3::exp_quat(tj)));
  };
  const J at_zero = distance_at(Eigen::Vector3d::Zero());
  EXPECT_EQ(at_zero.a, 0.0);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(at_zero.v[k], 0.0) << "derivative " << k;
  const Eigen::Vector3d u = Eigen::Vector3d(0.3, -1.1, 0.6).normalized();
  for (double s : {1e-9, 1e-6, 1e-3, 0.3, -1e-9, -1e-3, -0.3}) {
    const J d = distance_at(s * u);
    EXPECT_NEAR(d.a, std::abs(s), 1e-15 + 1e-12 * std::abs(s)) << "s = " << s;
    // The direction of vec(a^-1 (a exp(s u))) carries the rounding of the
    // products, ~1e-16 / |s|.
    const double tol = 1e-9 + 1e-15 / std::abs(s);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(d.v[k], (s > 0 ? 1.0 : -1.0) * u[k], tol) << "s = " << s << ", k = " << k;
  }
}

TEST(Jets, MatrixExpAndLogDerivatives) {
  // d exp(w)/dw_i at 0 is hat(e_i).
  const Eigen::Matrix<double, 9, 3> at_zero = autodiff_jacobian<3, 9, ExpFunctor>(Eigen::Vector3d::Zero());
  for (int i = 0; i < 3; ++i) {
    const Eigen::Matrix3d expected = so3::hat(Eigen::Vector3d(Eigen::Vector3d::Unit(i)));
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(at_zero(3 * r + c, i), expected(r, c));
  }
  // d log(R)/dR at I reads the skew part: d w_x/d R21 = 1/2, d w_x/d R12 = -1/2, ...
  Eigen::Matrix<double, 9, 1> identity;
  identity << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  const Eigen::Matrix<double, 3, 9> log_at_identity = autodiff_jacobian<9, 3, LogFunctor>(identity);
  Eigen::Matrix<double, 3, 9> expected = Eigen::Matrix<double, 3, 9>::Zero();
  expected(0, 7) = 0.5; expected(0, 5) = -0.5;
  expected(1, 2) = 0.5; expected(1, 6) = -0.5;
  expected(2, 3) = 0.5; expected(2, 1) = -0.5;
  EXPECT_LE((log_at_identity - expected).norm(), 1e-15) << log_at_identity;
  for (const Eigen::Vector3d& w : near_zero_points()) {
    EXPECT_LE((autodiff_jacobian<3, 9, ExpFunctor>(w) - numeric_jacobian<3, 9, ExpFunctor>(w)).norm(), 1e-8);
    const Eigen::Matrix3d r = so3::exp(w);
    Eigen::Matrix<double, 9, 1> m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m[3 * i + j] = r(i, j);
    const Eigen::Matrix<double, 3, 9> jet = autodiff_jacobian<9, 3, LogFunctor>(m);
    EXPECT_TRUE(jet.allFinite());
    EXPECT_LE((jet - numeric_jacobian<9, 3, LogFunctor>(m)).norm(), 1e-7) << w.transpose();
  }
}

TEST(Jets, EulerAndJacobianDerivatives) {
  std::mt19937_64 rng(131);
  std::uniform_real_distribution<double> angle(-3, 3);
  std::vector<Eigen::Vector3d> points = {Eigen::Vector3d::Zero(), Eigen::Vector3d(1e-9, 0, -1e-9)};
  for (int k = 0; k < 20; ++k) points.emplace_back(angle(rng), 0.9 * angle(rng) / 2, angle(rng));
  for (const Eigen::Vector3d& a : points) {
    const Eigen::Matrix<double, 8, 3> jet = autodiff_jacobian<3, 8, EulerFunctor>(a);
    EXPECT_LE((jet - numeric_jacobian<3, 8, EulerFunctor>(a)).norm(), 1e-8) << a.transpose();
  }
  // At zero angles, intrinsic ZYX: dq/da = (1/2) (e_z, e_y, e_x) in the vector part.
  const Eigen::Matrix<double, 8, 3> at_zero = autodiff_jacobian<3, 8, EulerFunctor>(Eigen::Vector3d::Zero());
  EXPECT_EQ(at_zero(3, 0), 0.5);
  EXPECT_EQ(at_zero(2, 1), 0.5);
  EXPECT_EQ(at_zero(1, 2), 0.5);
  // Quaternion -> Euler angles, away from the lock.
  for (int k = 0; k < 20; ++k) {
    const Eigen::Quaterniond q = quat_from_euler(Eigen::Vector3d(angle(rng), 0.9 * angle(rng) / 2, angle(rng)),
                                                 EulerSequence::parse("YXZ"));
    const Eigen::Vector4d x(q.w(), q.x(), q.y(), q.z());
    EXPECT_LE((autodiff_jacobian<4, 3, EulerFromQuatFunctor>(x) - numeric_jacobian<4, 3, EulerFromQuatFunctor>(x))
                  .norm(),
              1e-7);
  }
  // J_r(w) v at w = 0: d/dw = hat(v) / 2; J_r^-1(w) v: -hat(v) / 2.
  const Eigen::Vector3d v(0.3, -0.7, 0.2);
  const Eigen::Matrix<double, 6, 3> jr0 = autodiff_jacobian<3, 6, RightJacobianFunctor>(Eigen::Vector3d::Zero());
  EXPECT_LE((jr0.topRows<3>() - 0.5 * so3::hat(v)).norm(), 1e-16);
  EXPECT_LE((jr0.bottomRows<3>() + 0.5 * so3::hat(v)).norm(), 1e-16);
  for (const Eigen::Vector3d& w : near_zero_points()) {
    EXPECT_LE((autodiff_jacobian<3, 6, RightJacobianFunctor>(w) - numeric_jacobian<3, 6, RightJacobianFunctor>(w))
                  .norm(),
              1e-8)
        << w.transpose();
  }
}

// ---- SO3Manifold ----

// Ceres' manifold macro names ceres::Vector and its matchers unqualified.
using ceres::Vector;

Vector xyzw(const Eigen::Quaterniond& q) {
  Vector v(4);
  v << q.x(), q.y(), q.z(), q.w();
  return v;
}

constexpr double kManifoldTolerance = 1e-9;

TEST(SO3Manifold, SatisfiesCeresManifoldInvariants) {
  using namespace ceres;  // the macro's matchers, unqualified
  const SO3Manifold manifold;
  std::mt19937_64 rng(141);
  const auto random = random_quats<double>(8, 142);
  Eigen::Quaterniond negative_w = random[2];
  if (negative_w.w() > 0) negative_w.coeffs() = -negative_w.coeffs();
  const std::vector<std::pair<Eigen::Quaterniond, std::string>> points = {
      {Eigen::Quaterniond::Identity(), "identity"},
      {so3::exp_quat(Eigen::Vector3d(1e-8, -2e-8, 1e-8)), "near identity"},
      {random[0], "random"},
      {random[1], "random"},
      {negative_w, "w < 0"},
      {so3::exp_quat(Eigen::Vector3d(random_unit_vector<double>(rng) * (pi<double>() - 1e-9))), "near pi"},
      {so3::exp_quat(Eigen::Vector3d(0, 0, pi<double>())), "pi about z"}};
  // Ceres compares Minus(Plus(x, delta), x) with delta relative to |delta|,
  // so deltas far below 1 would only measure the rounding of x.
  const std::vector<Eigen::Vector3d> deltas = {Eigen::Vector3d(1e-3, 0, 0), Eigen::Vector3d(0.1, -0.2, 0.3),
                                               random_unit_vector<double>(rng) * 2.0,
                                               random_unit_vector<double>(rng) * 3.1};
  for (const auto& [x_quat, name] : points) {
    for (std::size_t k = 0; k < deltas.size(); ++k) {
      SCOPED_TRACE(::testing::Message() << name << ", delta " << deltas[k].transpose());
      const Vector x = xyzw(x_quat);
      const Vector delta = deltas[k];
      const Vector y = xyzw(random[3 + k]);
      EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, kManifoldTolerance);
    }
  }
}

TEST(SO3Manifold, PlusMinusIdentityHoldsForTheAntipodeToo) {
  // Minus uses the chart of S^3 with angles in [0, 2 pi): for y = -x it must
  // still return a delta with Plus(x, delta) == y (not merely the same rotation).
  const SO3Manifold manifold;
  for (const auto& q : random_quats<double>(20, 143)) {
    const Vector x = xyzw(q);
    const Vector y = -x;
    Vector delta(3), back(4);
    ASSERT_TRUE(manifold.Minus(y.data(), x.data(), delta.data()));
    ASSERT_TRUE(manifold.Plus(x.data(), delta.data(), back.data()));
    EXPECT_LE((back - y).norm(), 1e-12) << "delta " << delta.transpose();
  }
}

TEST(SO3Manifold, RelatesToCeresEigenQuaternionManifoldByTwiceTheTransposedRotation) {
  // Ceres: Plus_c(q, d_c) = [cos|d_c|, sin|d_c| d_c/|d_c|] * q (left, half
  // angle). rotkit: Plus(q, d) = q * Exp(d). Same point when d = 2 R(q)^T d_c.
  const SO3Manifold ours;
  const ceres::EigenQuaternionManifold theirs;
  std::mt19937_64 rng(144);
  for (const auto& q : random_quats<double>(200, 145)) {
    const Eigen::Matrix3d r = q.toRotationMatrix();
    const Vector x = xyzw(q);
    const Eigen::Vector3d d_c = random_unit_vector<double>(rng) * std::uniform_real_distribution<double>(0, 1.5)(rng);
    const Eigen::Vector3d d_r = 2 * r.transpose() * d_c;
    Vector y_c(4), y_r(4);
    theirs.Plus(x.data(), d_c.data(), y_c.data());
    ours.Plus(x.data(), d_r.data(), y_r.data());
    EXPECT_LE((y_c - y_r).norm(), 1e-14);
    // Minus the same way round: d_r = 2 R^T Minus_c (for y near x).
    Eigen::Vector3d m_c, m_r;
    theirs.Minus(y_c.data(), x.data(), m_c.data());
    ours.Minus(y_c.data(), x.data(), m_r.data());
    EXPECT_LE((m_r - 2 * r.transpose() * m_c).norm(), 1e-12);
    // Plus Jacobians: J_c = J_r * 2 R^T.
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> j_c, j_r;
    theirs.PlusJacobian(x.data(), j_c.data());
    ours.PlusJacobian(x.data(), j_r.data());
    EXPECT_LE((j_c - j_r * 2 * r.transpose()).norm(), 1e-14);
  }
}

struct MinusResidual {
  explicit MinusResidual(const Eigen::Quaterniond& target) : target_(target) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Map<const Quaternion<T>> q(x);  // x, y, z, w
    const Vector3<T> e = so3::minus(Quaternion<T>(q), Quaternion<T>(target_.cast<T>()));
    r[0] = e[0]; r[1] = e[1]; r[2] = e[2];
    return true;
  }
  Eigen::Quaterniond target_;
};

TEST(SO3Manifold, SolvesARotationProblemWithAutodiff) {
  const auto qs = random_quats<double>(10, 146);
  for (std::size_t k = 0; k + 1 < qs.size(); k += 2) {
    // Start 2.5 rad away from the target.
    std::mt19937_64 rng(147 + k);
    Eigen::Quaterniond start = qs[k + 1] * so3::exp_quat(Eigen::Vector3d(2.5 * random_unit_vector<double>(rng)));
    double x[4] = {start.x(), start.y(), start.z(), start.w()};
    ceres::Problem problem;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<MinusResidual, 3, 4>(new MinusResidual(qs[k + 1])),
                             nullptr, x);
    problem.SetManifold(x, new SO3Manifold);
    ceres::Solver::Options options;
    options.function_tolerance = 1e-16;
    options.gradient_tolerance = 1e-16;
    options.parameter_tolerance = 1e-16;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    const Eigen::Quaterniond solved(x[3], x[0], x[1], x[2]);
    EXPECT_LE(angle_between(solved, qs[k + 1]), 1e-12) << summary.BriefReport();
    EXPECT_NEAR(solved.norm(), 1.0, 1e-14);
  }
}

}  // namespace
}  // namespace rotkit::test
