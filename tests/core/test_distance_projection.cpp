// Distances (geodesic, chordal, quaternion) and projections onto SO(3).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core_test_util.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"

namespace rotkit::test {
namespace {

template <typename T>
class DistanceTyped : public ::testing::Test {};
TYPED_TEST_SUITE(DistanceTyped, ScalarTypes);

TYPED_TEST(DistanceTyped, GeodesicChordalAndQuaternionDistancesAgreeWithTheAngle) {
  using T = TypeParam;
  const auto qs = random_quats<T>(400, 51);
  const double tol = static_cast<double>(eps_tol<T>(64));
  for (const auto& s : rotvec_samples<T>(1000, 52)) {
    SCOPED_TRACE(s.regime);
    for (int n = 0; n < 3; ++n) {
      // B = A exp(w): the distance is |w| whatever A is.
      const Quaternion<T>& a = qs[n];
      const Quaternion<T> b = a * so3::exp_quat(s.w);
      const Matrix3<T> ra = matrix_from_quat(a), rb = matrix_from_quat(b);
      const double theta = s.w.template cast<double>().norm();
      // Relative precision near 0 (the quaternion forms keep it).
      const double rel = std::max(theta, 1e-300);
      EXPECT_NEAR(geodesic_distance(a, b), theta, tol * std::max(rel, 1.0));
      EXPECT_NEAR(geodesic_distance(ra, rb), theta, tol * 4);
      EXPECT_NEAR(chordal_distance(ra, rb), 2 * std::sqrt(2.0) * std::sin(theta / 2), tol * 4);
      EXPECT_NEAR(chordal_distance(a, b), 2 * std::sqrt(2.0) * std::sin(theta / 2), tol * std::max(rel, 1.0));
      EXPECT_NEAR(quaternion_distance(a, b), 2 * std::sin(theta / 4), tol * 2);
      // Antipodal-aware: -b is the same rotation.
      Quaternion<T> neg_b = b;
      neg_b.coeffs() = -neg_b.coeffs();
      EXPECT_EQ(quaternion_distance(a, neg_b), quaternion_distance(a, b));
      EXPECT_EQ(geodesic_distance(a, neg_b), geodesic_distance(a, b));
    }
  }
  // Exact zero for identical inputs, and for q vs -q.
  Quaternion<T> neg = qs[0];
  neg.coeffs() = -neg.coeffs();
  EXPECT_EQ(quaternion_distance(qs[0], neg), T(0));
  EXPECT_EQ(geodesic_distance(qs[0], qs[0]), T(0));
  EXPECT_EQ(geodesic_distance(qs[0], neg), T(0));
}

TYPED_TEST(DistanceTyped, GeodesicDistanceIsAMetricAndBiInvariant) {
  using T = TypeParam;
  const auto qs = random_quats<T>(1200, 53);
  const double tol = static_cast<double>(eps_tol<T>(64));
  for (std::size_t n = 0; n + 4 < qs.size(); n += 4) {
    const Quaternion<T>&a = qs[n], &b = qs[n + 1], &c = qs[n + 2], &g = qs[n + 3];
    const T ab = geodesic_distance(a, b);
    EXPECT_GE(ab, T(0));
    EXPECT_LE(static_cast<double>(ab), pi<double>() + tol);
    EXPECT_NEAR(ab, geodesic_distance(b, a), T(tol));
    EXPECT_LE(ab, geodesic_distance(a, c) + geodesic_distance(c, b) + T(tol));
    EXPECT_NEAR(geodesic_distance(Quaternion<T>(g * a), Quaternion<T>(g * b)), ab, T(tol));  // left invariant
    EXPECT_NEAR(geodesic_distance(Quaternion<T>(a * g), Quaternion<T>(b * g)), ab, T(tol));  // right invariant
    // |log(between(A, B))| is the same number (CONVENTIONS.md).
    EXPECT_NEAR(so3::log_quat(between(a, b)).norm(), ab, T(tol));
  }
}

template <typename T>
class ProjectionTyped : public ::testing::Test {};
TYPED_TEST_SUITE(ProjectionTyped, ScalarTypes);

TYPED_TEST(ProjectionTyped, ClosestRotationOfARotationIsItself) {
  using T = TypeParam;
  for (const auto& q : random_quats<T>(300, 61)) {
    const Matrix3<T> r = matrix_from_quat(q);
    EXPECT_LE((closest_rotation(r) - r).norm(), eps_tol<T>(32));
    EXPECT_LE((closest_rotation_polar(r) - r).norm(), eps_tol<T>(32));
    EXPECT_LE((closest_rotation_gram_schmidt(r) - r).norm(), eps_tol<T>(32));
    EXPECT_TRUE(is_rotation(r));
    EXPECT_LE((checked_rotation(r) - r).norm(), eps_tol<T>(32));
  }
}

TYPED_TEST(ProjectionTyped, SvdAndPolarAgreeForPositiveDeterminantGramSchmidtDiffers) {
  using T = TypeParam;
  std::mt19937_64 rng(62);
  std::normal_distribution<double> normal(0, 1);
  int gram_schmidt_differs = 0;
  for (const auto& q : random_quats<T>(300, 63)) {
    const Matrix3<T> r = matrix_from_quat(q);
    Matrix3<T> noise;
    for (int k = 0; k < 9; ++k) noise.data()[k] = T(0.2 * normal(rng));
    const Matrix3<T> m = r + noise;
    if (!(m.determinant() > T(0.05))) continue;
    const Matrix3<T> svd = closest_rotation(m);
    const Matrix3<T> polar = closest_rotation_polar(m);
    const Matrix3<T> gs = closest_rotation_gram_schmidt(m);
    for (const Matrix3<T>* x : {&svd, &polar, &gs}) {
      EXPECT_LE((x->transpose() * *x - Matrix3<T>::Identity()).norm(), eps_tol<T>(64));
      EXPECT_NEAR(x->determinant(), T(1), eps_tol<T>(64));
    }
    // For det(M) > 0 the orthogonal polar factor is the nearest rotation.
    EXPECT_LE((svd - polar).norm(), eps_tol<T>(512));
    // Gram-Schmidt keeps the first column's direction...
    EXPECT_LE((gs.col(0) - m.col(0).normalized()).norm(), eps_tol<T>(16));
    // ...and is never nearer than the SVD projection (usually strictly farther).
    const T d_svd = (m - svd).norm(), d_gs = (m - gs).norm();
    EXPECT_LE(d_svd, d_gs + eps_tol<T>(64));
    if (d_gs > d_svd + T(1e-3)) ++gram_schmidt_differs;
  }
  EXPECT_GT(gram_schmidt_differs, 100);
}

TYPED_TEST(ProjectionTyped, ClosestRotationIsTheFrobeniusMinimizerAlsoForNegativeDeterminant) {
  using T = TypeParam;
  std::mt19937_64 rng(64);
  std::normal_distribution<double> normal(0, 1);
  const auto perturb = random_quats<T>(200, 65);
  for (int trial = 0; trial < 50; ++trial) {
    Matrix3<T> m;
    for (int k = 0; k < 9; ++k) m.data()[k] = T(normal(rng));
    if (trial % 2 == 0 && m.determinant() > T(0)) m.col(2) = -m.col(2);  // force det < 0 half the time
    const Matrix3<T> r = closest_rotation(m);
    EXPECT_LE((r.transpose() * r - Matrix3<T>::Identity()).norm(), eps_tol<T>(64));
    EXPECT_NEAR(r.determinant(), T(1), eps_tol<T>(64));  // a rotation, not a reflection
    // No nearby rotation is closer to M.
    const T best = (m - r).norm();
    for (const auto& q : perturb) {
      const Matrix3<T> other = r * so3::exp(Vector3<T>(T(0.05) * so3::log_quat(q)));
      EXPECT_GE((m - other).norm(), best - eps_tol<T>(64));
    }
    if (m.determinant() < T(0)) {
      EXPECT_THROW(closest_rotation_polar(m), InvalidInput);
    }
  }
  // A reflection with distinct singular values has one nearest rotation:
  // diag(1, 2, -3) -> diag(-1, 1, -1) (flip the direction of the smallest
  // singular value), at Frobenius distance 3 (of the four diagonal
  // rotations the others are at sqrt(17), sqrt(29), sqrt(13)).
  const Matrix3<T> reflection = Vector3<T>(T(1), T(2), T(-3)).asDiagonal();
  const Matrix3<T> r = closest_rotation(reflection);
  EXPECT_LE((r - Matrix3<T>(Vector3<T>(T(-1), T(1), T(-1)).asDiagonal())).norm(), eps_tol<T>(16));
  EXPECT_NEAR((reflection - r).norm(), T(3), eps_tol<T>(16));
  // diag(1, 1, -1) ties its two smallest singular values: every half turn
  // about an axis in the xy-plane is at distance 2, so there is no answer
  // (tests/core/test_hardening_projection.cpp has the full set).
  EXPECT_THROW(closest_rotation(Matrix3<T>(Vector3<T>(T(1), T(1), T(-1)).asDiagonal())), DegenerateInput);
}

TYPED_TEST(ProjectionTyped, GramSchmidtRejectsRankDeficientInput) {
  using T = TypeParam;
  Matrix3<T> m = Matrix3<T>::Identity();
  m.col(0).setZero();
  EXPECT_THROW(closest_rotation_gram_schmidt(m), InvalidInput);
  m = Matrix3<T>::Identity();
  m.col(1) = T(3) * m.col(0);
  EXPECT_THROW(closest_rotation_gram_schmidt(m), InvalidInput);
  // The SVD projection is defined for every finite matrix, also rank 1.
  const Matrix3<T> r = closest_rotation(m);
  EXPECT_NEAR(r.determinant(), T(1), eps_tol<T>(16));
}

TYPED_TEST(ProjectionTyped, IsRotationAndCheckedRotation) {
  using T = TypeParam;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const Matrix3<T> r = matrix_from_quat(random_quats<T>(1, 66)[0]);
  EXPECT_TRUE(is_rotation(r));
  EXPECT_FALSE(is_rotation(Matrix3<T>(T(1.01) * r)));
  EXPECT_FALSE(is_rotation(Matrix3<T>(-r)));  // det -1
  Matrix3<T> with_nan = r;
  with_nan(1, 2) = nan;
  EXPECT_FALSE(is_rotation(with_nan));
  EXPECT_FALSE(is_rotation(Matrix3<T>(Matrix3<T>::Zero())));
  // Rounding noise within the tolerance passes and is projected away.
  Matrix3<T> noisy = r;
  noisy(0, 1) += T(3e-8);
  EXPECT_TRUE(is_rotation(noisy));
  const Matrix3<T> cleaned = checked_rotation(noisy);
  EXPECT_LE((cleaned.transpose() * cleaned - Matrix3<T>::Identity()).norm(), eps_tol<T>(32));
  EXPECT_LE((cleaned - r).norm(), T(1e-7) + eps_tol<T>(32));
  // Beyond the tolerance; custom tolerance.
  Matrix3<T> off = r;
  off(0, 1) += T(1e-3);
  EXPECT_FALSE(is_rotation(off));
  EXPECT_TRUE(is_rotation(off, 1e-2));
  auto message = [](const Matrix3<T>& m) {
    try {
      checked_rotation(m, kRotationTolerance, "row 4");
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message(Matrix3<T>(-r)).find("row 4 has det -1 < 0"), std::string::npos) << message(-r);
  EXPECT_NE(message(with_nan).find("row 4 has a non-finite entry"), std::string::npos) << message(with_nan);
  EXPECT_NE(message(off).find("row 4 is not orthonormal"), std::string::npos) << message(off);
  EXPECT_NE(message(Matrix3<T>(T(2) * r)).find("not orthonormal"), std::string::npos);
}

}  // namespace
}  // namespace rotkit::test
