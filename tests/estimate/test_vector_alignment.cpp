// align_vectors (vector_alignment.h) against closed forms, scipy's documented
// definitions and Davenport's q-method (an independent eigen-solve of the same
// Wahba objective for unit vectors).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/core/error.h"
#include "rotkit/core/random.h"
#include "rotkit/estimate/vector_alignment.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace estimate {
namespace {

using Vec = Eigen::Vector3d;
using Mat = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
constexpr double kPi = 3.14159265358979323846;

double angle_between(const Quat& a, const Quat& b) {
  const Quat d = a.conjugate() * b;
  return 2 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

struct Pairs {
  std::vector<double> a, b, w;
  std::size_t n() const { return w.size(); }
  void add(const Vec& ai, const Vec& bi, double wi) {
    a.insert(a.end(), {ai.x(), ai.y(), ai.z()});
    b.insert(b.end(), {bi.x(), bi.y(), bi.z()});
    w.push_back(wi);
  }
};

TEST(AlignVectors, ExactDataIsRecoveredWithZeroRssd) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const Quat c = uniform_rotation(rng);
    Pairs p;
    for (int i = 0; i < 6; ++i) {
      const Vec b = Vec(normal(rng), normal(rng), normal(rng)) * std::exp(normal(rng));
      p.add(c * b, b, 0.1 + std::abs(normal(rng)));
    }
    const VectorAlignment r = align_vectors_svd(p.a.data(), p.b.data(), p.w.data(), p.n());
    EXPECT_LT(angle_between(r.rotation, c), 1e-14);
    EXPECT_LT(r.rssd, 1e-13);
    EXPECT_FALSE(r.poorly_defined);
  }
}

TEST(AlignVectors, NoisyUnitVectorsAgreeWithTheQMethod) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> normal;
  const Quat c = uniform_rotation(rng);
  Pairs p;
  Eigen::Matrix3Xd src(3, 8), dst(3, 8);
  for (int i = 0; i < 8; ++i) {
    const Vec b = Vec(normal(rng), normal(rng), normal(rng)).normalized();
    const Vec a = (c * b + 0.05 * Vec(normal(rng), normal(rng), normal(rng))).normalized();
    p.add(a, b, 1.0);
    src.col(i) = b;
    dst.col(i) = a;
  }
  const VectorAlignment r = align_vectors_svd(p.a.data(), p.b.data(), p.w.data(), p.n());
  const FitResult q = davenport_q_method(src, dst);
  EXPECT_LT(angle_between(r.rotation, q.quaternion), 1e-13);
  // rssd is the residual of the minimizer: sqrt(sum |a - C b|^2), by its definition.
  double ssd = 0;
  for (int i = 0; i < 8; ++i) ssd += (dst.col(i) - r.rotation * Vec(src.col(i))).squaredNorm();
  EXPECT_NEAR(r.rssd, std::sqrt(ssd), 1e-14);
}

TEST(AlignVectors, SensitivityOfThreeOrthonormalPairsIsHalfTheIdentity) {
  // B = I: s = (1, 1, 1), zeta = 8, kappa = 3: mean(w) / zeta (kappa I + B B^T) = I / 2 (scipy's notes).
  Pairs p;
  for (int i = 0; i < 3; ++i) p.add(Vec::Unit(i), Vec::Unit(i), 1.0);
  const VectorAlignment r = align_vectors_svd(p.a.data(), p.b.data(), p.w.data(), p.n());
  EXPECT_LT((r.sensitivity - 0.5 * Mat::Identity()).norm(), 1e-15);
  EXPECT_LT(angle_between(r.rotation, Quat::Identity()), 1e-16);
}

TEST(AlignVectors, QuaternionHasScipysSignNotTheCanonicalOne) {
  // C = 2.5 rad about -x: scipy's from_matrix makes x (the pivot) positive, so w < 0.
  const Quat c(Eigen::AngleAxisd(2.5, -Vec::UnitX()));
  Pairs p;
  for (int i = 0; i < 3; ++i) p.add(c * Vec::Unit(i), Vec::Unit(i), 1.0);
  const VectorAlignment r = align_vectors_svd(p.a.data(), p.b.data(), p.w.data(), p.n());
  EXPECT_NEAR(r.rotation.x(), std::sin(1.25), 1e-15);
  EXPECT_NEAR(r.rotation.w(), -std::cos(1.25), 1e-15);
}

TEST(AlignVectors, ParallelVectorsArePoorlyDefined) {
  Pairs p;
  p.add(Vec(0, 0, 1), Vec(1, 0, 0), 1.0);
  p.add(Vec(0, 0, 2), Vec(3, 0, 0), 2.0);
  const VectorAlignment r = align_vectors_svd(p.a.data(), p.b.data(), p.w.data(), p.n());
  EXPECT_TRUE(r.poorly_defined);
  // Still a rotation taking x to z.
  EXPECT_LT((r.rotation * Vec::UnitX() - Vec::UnitZ()).norm(), 1e-15);
  EXPECT_THROW(align_vectors_svd(p.a.data(), p.b.data(), p.w.data(), 0), InvalidInput);
}

TEST(AlignVectors, LargeWeightRatioErrorIsBounded) {
  // Two exact pairs (B of rank 2) weighted up to 1e6 : 1: the rotation is off by at most
  // ~eps s0 / s1 ~ 1e-13 ratio (measured: 2.8e-14, 2.0e-13, 2.6e-10 rad; scipy's align_vectors
  // 1.7e-10 rad at 1e6 : 1), never more.
  const Quat c(Eigen::AngleAxisd(1.1, Vec(1, -1, 2).normalized()));
  for (double ratio : {1e2, 1e4, 1e6}) {
    Pairs p;
    p.add(c * Vec(1, 2, 3), Vec(1, 2, 3), ratio);
    p.add(c * Vec(-1, 0.5, 0), Vec(-1, 0.5, 0), 1.0);
    const VectorAlignment r = align_vectors_svd(p.a.data(), p.b.data(), p.w.data(), p.n());
    EXPECT_LT(angle_between(r.rotation, c), 1e-13 * ratio) << ratio;
  }
}

TEST(AlignVectorsPrimary, PrimaryIsExactAndTheSecondaryAngleIsTheClosedForm) {
  // Primary z -> z (weight infinite); secondary a = x, b = rot_z(0.3) x: C = rot_z(-0.3).
  Pairs p;
  p.add(Vec(0, 0, 2), Vec(0, 0, 5), 1.0);
  p.add(Vec::UnitX(), Vec(std::cos(0.3), std::sin(0.3), 0), 1.0);
  const VectorAlignment r = align_vectors_primary(p.a.data(), p.b.data(), p.w.data(), p.n(), 0, true);
  EXPECT_LT(angle_between(r.rotation, Quat(Eigen::AngleAxisd(-0.3, Vec::UnitZ()))), 1e-15);
  EXPECT_NEAR(r.rssd, 0, 1e-15);
  // A secondary pair that cannot be matched: rssd = sqrt(w) |a - C b| with the primary's term dropped.
  p.add(Vec(0, 1, 0), Vec(0, 0, 1), 4.0);  // b along the primary axis: |a - C b| = sqrt 2 for every C
  const VectorAlignment s = align_vectors_primary(p.a.data(), p.b.data(), p.w.data(), p.n(), 0, true);
  EXPECT_LT((s.rotation * Vec::UnitZ() - Vec::UnitZ()).norm(), 1e-15);
  EXPECT_NEAR(s.rssd, std::sqrt(4.0 * 2.0), 1e-14);
}

TEST(AlignVectorsPrimary, SinglePairIsTheShortestRotation) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 10; ++trial) {
    const Vec a(normal(rng), normal(rng), normal(rng)), b(normal(rng), normal(rng), normal(rng));
    Pairs p;
    p.add(a, b, 1.0);
    const VectorAlignment r = align_vectors_primary(p.a.data(), p.b.data(), p.w.data(), 1, 0, false);
    EXPECT_LT((r.rotation * b.normalized() - a.normalized()).norm(), 1e-15);
    // Shortest: the angle between the vectors, about an axis orthogonal to both.
    const double expected = std::atan2(a.cross(b).norm(), a.dot(b));
    EXPECT_NEAR(angle_between(r.rotation, Quat::Identity()), expected, 1e-14);
    // Finite weight kept in rssd: |a - C b|^2 = (|a| - |b|)^2 for the exact direction match.
    EXPECT_NEAR(r.rssd, std::abs(a.norm() - b.norm()), 1e-14);
  }
}

TEST(AlignVectorsPrimary, AntiparallelPrimaryTurnsByPi) {
  Pairs p;
  p.add(Vec(0.3, -0.2, 1).normalized(), -Vec(0.3, -0.2, 1).normalized(), 1.0);
  const VectorAlignment r = align_vectors_primary(p.a.data(), p.b.data(), p.w.data(), 1, 0, true);
  EXPECT_NEAR(angle_between(r.rotation, Quat::Identity()), kPi, 1e-15);
  EXPECT_LT((r.rotation * Vec(p.b.data()) - Vec(p.a.data())).norm(), 1e-15);
  // Nearly antiparallel (1e-9 rad off): still exact, no cancellation.
  const Vec a = Vec::UnitZ(), b = -Vec(std::sin(1e-9), 0, std::cos(1e-9));
  Pairs q;
  q.add(a, b, 1.0);
  const VectorAlignment s = align_vectors_primary(q.a.data(), q.b.data(), q.w.data(), 1, 0, true);
  EXPECT_LT((s.rotation * b - a).norm(), 1e-15);
  EXPECT_NEAR(angle_between(s.rotation, Quat::Identity()), kPi - 1e-9, 1e-15);
}

TEST(AlignVectorsPrimary, BadInputIsRefused) {
  Pairs p;
  p.add(Vec::Zero(), Vec::UnitX(), 1.0);
  p.add(Vec::UnitX(), Vec::UnitY(), 1.0);
  EXPECT_THROW(align_vectors_primary(p.a.data(), p.b.data(), p.w.data(), 2, 0, true), InvalidInput);
  EXPECT_THROW(align_vectors_primary(p.a.data(), p.b.data(), p.w.data(), 2, 2, true), InvalidInput);
}

}  // namespace
}  // namespace estimate
}  // namespace rotkit
