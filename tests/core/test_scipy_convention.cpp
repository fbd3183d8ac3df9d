// scipy's sign rules (scipy_convention.h), reduce_by_groups (rotation_group.h)
// and the keyframe interpolation of Slerp / RotationSpline (rotvec_spline.h),
// against closed forms and scipy's documented definitions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/core/error.h"
#include "rotkit/core/random.h"
#include "rotkit/core/rotation_group.h"
#include "rotkit/core/rotvec_spline.h"
#include "rotkit/core/scipy_convention.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace {

using Vec = Eigen::Vector3d;
using Mat = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
constexpr double kPi = 3.14159265358979323846;

double angle_between(const Quat& a, const Quat& b) {
  const Quat d = a.conjugate() * b;
  return 2 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

std::vector<double> xyzw_rows(const std::vector<Quat>& qs) {
  std::vector<double> out;
  for (const Quat& q : qs) out.insert(out.end(), {q.x(), q.y(), q.z(), q.w()});
  return out;
}
Quat row_quat(const double* p) { return Quat(p[3], p[0], p[1], p[2]); }

// ---- signs ------------------------------------------------------------------

TEST(ScipyConvention, FromRotvecIsNotFoldedPastPi) {
  // scipy: q = (sin(theta/2) n, cos(theta/2)); theta = 3 pi / 2 about z has w < 0.
  const Quat q = scipy_convention::quat_from_rotvec(Vec(0, 0, 1.5 * kPi));
  EXPECT_NEAR(q.w(), std::cos(0.75 * kPi), 1e-15);
  EXPECT_NEAR(q.z(), std::sin(0.75 * kPi), 1e-15);
  EXPECT_LT(q.w(), 0);
  // Near 0: w = 1 - theta^2/8, v = r/2 (1 - theta^2/24).
  const Quat s = scipy_convention::quat_from_rotvec(Vec(1e-9, -2e-9, 0));
  EXPECT_EQ(s.w(), 1.0);
  EXPECT_DOUBLE_EQ(s.x(), 0.5e-9);
  EXPECT_DOUBLE_EQ(s.y(), -1e-9);
}

TEST(ScipyConvention, CanonicalRotvecIgnoresTheStoredSign) {
  const Quat q(std::cos(1.2), 0, std::sin(1.2) * 0.6, std::sin(1.2) * 0.8);  // angle 2.4 about (0, .6, .8)
  const Vec expected(0, 2.4 * 0.6, 2.4 * 0.8);
  EXPECT_LT((scipy_convention::rotvec_from_quat_canonical(q) - expected).norm(), 1e-15);
  EXPECT_LT((scipy_convention::rotvec_from_quat_canonical(Quat(-q.coeffs())) - expected).norm(), 1e-15);
  // At exactly pi (w == 0) the first non-zero of x, y, z is made positive.
  EXPECT_EQ(scipy_convention::rotvec_from_quat_canonical(Quat(0, 0, -1, 0)), Vec(0, kPi, 0));
  EXPECT_EQ(scipy_convention::rotvec_from_quat_canonical(Quat(0, 0, 0, 1)), Vec(0, 0, kPi));
  EXPECT_EQ(scipy_convention::rotvec_from_quat_canonical(Quat(0, 0, 0, -1)), Vec(0, 0, kPi));
  // Just below pi: theta = pi - 1e-8 exactly recovered (2 atan2, no acos).
  const double h = 0.5 * (kPi - 1e-8);
  const Vec near_pi = scipy_convention::rotvec_from_quat_canonical(Quat(-std::cos(h), -std::sin(h), 0, 0));
  EXPECT_NEAR(near_pi.x(), kPi - 1e-8, 4e-16);
}

TEST(ScipyConvention, MrpSignsFollowScipysFormulas) {
  // from_mrp: q = ((1 - |p|^2) / (1 + |p|^2), 2 p / (1 + |p|^2)); |p| = 2 along x: (-3/5, 4/5 x).
  const Quat shadow = scipy_convention::quat_from_mrp(Vec(2, 0, 0));
  EXPECT_NEAR(shadow.w(), -0.6, 1e-15);
  EXPECT_NEAR(shadow.x(), 0.8, 1e-15);
  const Quat inner = scipy_convention::quat_from_mrp(Vec(0, 0.5, 0));  // (3/5, 4/5 y)
  EXPECT_NEAR(inner.w(), 0.6, 1e-15);
  EXPECT_NEAR(inner.y(), 0.8, 1e-15);
  // as_mrp: the angle <= pi one, v / (1 + w) of the canonical cover: (-0.6, 0.8 x) -> -0.5 x.
  EXPECT_LT((scipy_convention::mrp_from_quat(Quat(-0.6, 0.8, 0, 0)) - Vec(-0.5, 0, 0)).norm(), 1e-15);
  // At pi both signs have |p| = 1; scipy keeps the stored one.
  EXPECT_EQ(scipy_convention::mrp_from_quat(Quat(0, 0, 0, -1)), Vec(0, 0, -1));
  EXPECT_EQ(scipy_convention::mrp_from_quat(Quat(0, 0, 0, 1)), Vec(0, 0, 1));
  EXPECT_EQ(scipy_convention::mrp_from_quat(Quat(-0.0, 0, -1, 0)), Vec(0, -1, 0));  // w = -0.0 is w == 0
  // Off pi: core's canonical v / (1 + w) exactly, whichever sign is stored.
  std::mt19937_64 rng(8);
  for (int i = 0; i < 200; ++i) {
    Quat q = uniform_rotation(rng);
    if (i % 2) q.coeffs() = -q.coeffs();
    EXPECT_EQ(scipy_convention::mrp_from_quat(q), mrp_from_quat(q)) << i;
  }
}

TEST(ScipyConvention, MatrixQuaternionHasThePivotPositive) {
  // pi/2.5 turn about -x: R00 = 1 is the largest of (R00, R11, R22, tr R = 1 + 2 cos 2.5 < 0),
  // so scipy makes x positive, w = -cos(1.25) < 0: the opposite of the canonical cover.
  const Mat r = Eigen::AngleAxisd(2.5, -Vec::UnitX()).toRotationMatrix();
  const Quat q = scipy_convention::quat_from_rotation_matrix(r);
  EXPECT_NEAR(q.x(), std::sin(1.25), 1e-15);
  EXPECT_NEAR(q.w(), -std::cos(1.25), 1e-15);
  // Small angle: the trace is the largest, w > 0.
  const Quat s = scipy_convention::quat_from_rotation_matrix(Eigen::AngleAxisd(1e-3, -Vec::UnitY()).toRotationMatrix());
  EXPECT_GT(s.w(), 0);
  EXPECT_NEAR(s.y(), -std::sin(0.5e-3), 1e-18);
  // pi about (1, 1, 0)/sqrt 2: diagonal (0, 0, -1), trace -1: R00 and R11 tie, the first wins.
  const Vec n = Vec(1, 1, 0).normalized();
  const Quat t = scipy_convention::quat_from_rotation_matrix(Mat(2 * n * n.transpose() - Mat::Identity()));
  EXPECT_NEAR(t.x(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(t.y(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(t.w(), 0, 1e-16);
}

TEST(ScipyConvention, QuatsToRowsCanonicalizesAndReordersAsScipysAsQuat) {
  // scipy's canonical rule on the edge rows (w == 0, then x == 0, -0.0, NaN),
  // written out by hand, and random rows of both signs against q or -q.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> in = {0.6, -0.8, 0, -0.0,  // w = -0.0: x decides (> 0, kept)
                            0, -0.6, 0.8, 0,     // w = 0, x = 0: y < 0 flips
                            -0.0, 0, -1, 0,      // only z: z < 0 flips
                            0.5, 0.5, 0.5, -0.5,  // w < 0 flips
                            nan, 0, 0, 1};        // w > 0 decides, NaN kept
  const std::vector<double> canonical_xyzw = {0.6, -0.8, 0, -0.0, -0.0, 0.6, -0.8, -0.0, 0.0, -0.0, 1, -0.0,
                                              -0.5, -0.5, -0.5, 0.5, nan, 0, 0, 1};
  std::mt19937_64 rng(3);
  for (int i = 0; i < 64; ++i) {
    Quat q = uniform_rotation(rng);
    if (i % 2) q.coeffs() = -q.coeffs();
    in.insert(in.end(), {q.x(), q.y(), q.z(), q.w()});
  }
  const std::size_t n = in.size() / 4;
  for (const bool canonical_sign : {false, true}) {
    for (const bool scalar_first : {false, true}) {
      std::vector<double> out(in.size());
      scipy_convention::quats_to_rows(in.data(), n, out.data(), canonical_sign, scalar_first);
      std::vector<double> in_place = in;
      scipy_convention::quats_to_rows(in_place.data(), n, in_place.data(), canonical_sign, scalar_first);
      for (std::size_t i = 0; i < n; ++i) {
        const double* src = in.data() + 4 * i;
        const double* o = out.data() + 4 * i;
        const double xyzw[4] = {scalar_first ? o[1] : o[0], scalar_first ? o[2] : o[1], scalar_first ? o[3] : o[2],
                                scalar_first ? o[0] : o[3]};
        for (int k = 0; k < 4; ++k) {
          ASSERT_EQ(std::memcmp(o + k, in_place.data() + 4 * i + k, sizeof(double)), 0) << "row " << i;
          if (i < 5 && canonical_sign) {
            const double expected = canonical_xyzw[4 * i + static_cast<std::size_t>(k)];
            if (std::isnan(expected)) {
              EXPECT_TRUE(std::isnan(xyzw[k])) << "row " << i;
            } else {
              EXPECT_EQ(xyzw[k], expected) << "row " << i << " component " << k;
              EXPECT_EQ(std::signbit(xyzw[k]), std::signbit(expected)) << "row " << i << " component " << k;
            }
          } else if (!canonical_sign) {
            EXPECT_EQ(std::memcmp(xyzw + k, src + k, sizeof(double)), 0) << "row " << i;
          }
        }
        if (i >= 5 && canonical_sign) {
          // the stored row or its negation, with w > 0
          EXPECT_GT(xyzw[3], 0) << "row " << i;
          const double sign = src[3] < 0 ? -1 : 1;
          for (int k = 0; k < 4; ++k) EXPECT_EQ(xyzw[k], sign * src[k]) << "row " << i;
        }
      }
    }
  }
}

TEST(ScipyConvention, QuatsFromEulerIsTheProductOfElementaryRotations) {
  // Against the matrices: intrinsic R0 R1 R2, extrinsic R2 R1 R0, with the
  // elementary rotation about axis j by its closed form; degrees by `scale`.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> angle(-4, 4);
  auto elementary = [](int axis, double t) {
    Mat m = Mat::Identity();
    const int j = (axis + 1) % 3, k = (axis + 2) % 3;
    m(j, j) = std::cos(t);
    m(j, k) = -std::sin(t);
    m(k, j) = std::sin(t);
    m(k, k) = std::cos(t);
    return m;
  };
  const std::vector<std::vector<int>> sequences = {{0}, {2}, {1, 0}, {2, 1, 0}, {0, 1, 0}, {1, 2, 0}};
  for (const auto& axes : sequences) {
    const int k = static_cast<int>(axes.size());
    for (const bool intrinsic : {false, true}) {
      for (const double scale : {1.0, kPi / 180}) {
        const std::size_t n = 20;
        std::vector<double> angles(n * axes.size()), xyzw(4 * n);
        for (double& a : angles) a = angle(rng) / scale;  // radians or degrees
        scipy_convention::quats_from_euler(angles.data(), n, axes.data(), k, intrinsic, scale, xyzw.data());
        for (std::size_t i = 0; i < n; ++i) {
          Mat expected = Mat::Identity();
          for (int j = 0; j < k; ++j) {
            const Mat e = elementary(axes[static_cast<std::size_t>(j)], angles[i * axes.size() + j] * scale);
            expected = intrinsic ? Mat(expected * e) : Mat(e * expected);
          }
          const Quat q = row_quat(xyzw.data() + 4 * i);
          EXPECT_NEAR(q.norm(), 1, 1e-15);
          EXPECT_LT((q.toRotationMatrix() - expected).norm(), 1e-14) << k << intrinsic << i;
        }
      }
    }
  }
  double out[4];
  const double a[4] = {0, 0, 0, 0};
  const int four[4] = {0, 1, 2, 0};
  EXPECT_THROW(scipy_convention::quats_from_euler(a, 1, four, 4, true, 1.0, out), InvalidInput);
}

TEST(ScipyConvention, BatchFromMatrixChecksProjectsAndReports) {
  const Mat r0 = Eigen::AngleAxisd(0.7, Vec(1, 2, 3).normalized()).toRotationMatrix();
  const Mat r1 = Eigen::AngleAxisd(3.0, Vec(-1, 0, 2).normalized()).toRotationMatrix();
  std::vector<double> rows(9 * 4);
  Eigen::Map<RowMat>(rows.data()) = r0;
  Eigen::Map<RowMat>(rows.data() + 9) = 1.01 * r1;  // not orthogonal: its closest rotation is r1
  Eigen::Map<RowMat>(rows.data() + 18) = r0;
  rows[18] = std::numeric_limits<double>::quiet_NaN();
  Eigen::Map<RowMat>(rows.data() + 27) = r1;
  std::vector<double> q(16);
  ASSERT_EQ(scipy_convention::quats_from_matrices(rows.data(), 4, q.data(), false), -1);
  EXPECT_LT(angle_between(row_quat(q.data()), Quat(r0)), 1e-15);
  EXPECT_LT(angle_between(row_quat(q.data() + 4), Quat(r1)), 1e-15);
  for (int k = 8; k < 12; ++k) EXPECT_TRUE(std::isnan(q[static_cast<std::size_t>(k)]));
  // Same sign rule for the projected and the exact matrix.
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(q[static_cast<std::size_t>(4 + k)], q[static_cast<std::size_t>(12 + k)], 1e-15);
  // A reflection (det -1) at index 2 is reported; assume_valid skips the tests.
  Eigen::Map<RowMat>(rows.data() + 18) = -r0;
  EXPECT_EQ(scipy_convention::quats_from_matrices(rows.data(), 4, q.data(), false), 2);
  EXPECT_EQ(scipy_convention::quats_from_matrices(rows.data(), 4, q.data(), true), -1);
  EXPECT_EQ(scipy_convention::quats_from_matrices(rows.data(), 0, q.data(), false), -1);
}

// ---- reduce -------------------------------------------------------------------

TEST(ReduceByGroups, FindsTheSmallestAngleInTheCoset) {
  // C4 about z on the left: rot_z(100 deg) reduces to rot_z(10 deg), through l = rot_z(-90 deg).
  std::vector<Quat> c4;
  for (int k = 0; k < 4; ++k) c4.emplace_back(Eigen::AngleAxisd(k * kPi / 2, Vec::UnitZ()));
  const std::vector<Quat> identity{Quat::Identity()};
  const double deg = kPi / 180;
  const std::vector<Quat> ps{Quat(Eigen::AngleAxisd(100 * deg, Vec::UnitZ())), Quat::Identity()};
  const auto p = xyzw_rows(ps), l = xyzw_rows(c4), r = xyzw_rows(identity);
  std::vector<double> out(8);
  std::vector<std::int64_t> li(2), ri(2);
  reduce_by_groups(p.data(), 2, l.data(), 4, r.data(), 1, out.data(), li.data(), ri.data());
  EXPECT_EQ(li[0], 3);  // 270 deg = -90 deg
  EXPECT_EQ(ri[0], 0);
  EXPECT_NEAR(angle_between(row_quat(out.data()), Quat(Eigen::AngleAxisd(10 * deg, Vec::UnitZ()))), 0, 1e-15);
  // The identity is already smallest; the tie among l = id and nothing else keeps index 0.
  EXPECT_EQ(li[1], 0);
  EXPECT_NEAR(std::abs(out[7]), 1, 1e-16);
  // Groups on both sides: l p r matches the product for the indices returned.
  reduce_by_groups(p.data(), 2, l.data(), 4, l.data(), 4, out.data(), li.data(), ri.data());
  const Quat expected = c4[static_cast<std::size_t>(li[0])] * ps[0] * c4[static_cast<std::size_t>(ri[0])];
  EXPECT_LT(angle_between(row_quat(out.data()), expected), 1e-15);
  EXPECT_NEAR(angle_between(row_quat(out.data()), Quat::Identity()), 10 * deg, 1e-14);
  EXPECT_THROW(reduce_by_groups(p.data(), 2, l.data(), 0, r.data(), 1, out.data(), li.data(), ri.data()), InvalidInput);
}

// ---- groups -------------------------------------------------------------------

// Index of q among the rows up to sign (-1 if absent).
int find_rotation(const std::vector<double>& rows, const Quat& q) {
  for (std::size_t i = 0; i < rows.size() / 4; ++i) {
    if (angle_between(row_quat(rows.data() + 4 * i), q) < 1e-12) return static_cast<int>(i);
  }
  return -1;
}

TEST(RotationGroup, GroupsAreClosedUnitAndDistinct) {
  struct Case {
    char symbol;
    int order, axis;
    std::size_t size;
  };
  for (const Case& c : {Case{'T', 1, 2, 12}, Case{'O', 1, 2, 24}, Case{'I', 1, 2, 60}, Case{'C', 5, 0, 5},
                        Case{'C', 1, 1, 1}, Case{'D', 3, 1, 6}, Case{'D', 8, 2, 16}, Case{'D', 1, 0, 2}}) {
    const std::vector<double> g = rotation_group_quats(c.symbol, c.order, c.axis);
    ASSERT_EQ(g.size(), 4 * c.size) << c.symbol << c.order;
    for (std::size_t i = 0; i < c.size; ++i) {
      EXPECT_NEAR(Eigen::Map<const Eigen::Vector4d>(g.data() + 4 * i).norm(), 1, 1e-15);
      EXPECT_EQ(find_rotation(g, row_quat(g.data() + 4 * i)), static_cast<int>(i)) << "duplicate " << c.symbol;
      for (std::size_t j = 0; j < c.size; ++j) {
        EXPECT_GE(find_rotation(g, row_quat(g.data() + 4 * i) * row_quat(g.data() + 4 * j)), 0)
            << c.symbol << c.order << " not closed";
      }
    }
  }
}

TEST(RotationGroup, CyclicAndDihedralFollowScipysDefinition) {
  // C_n: 2 pi k / n about the axis, w = cos(pi k / n) (negative past pi).
  const std::vector<double> c = rotation_group_quats('C', 3, 1);
  EXPECT_NEAR(c[4 * 2 + 1], std::sin(2 * kPi / 3), 1e-15);
  EXPECT_NEAR(c[4 * 2 + 3], std::cos(2 * kPi / 3), 1e-15);
  EXPECT_LT(c[4 * 2 + 3], 0);
  // D_n: C_n with w >= 0, then half turns about axes perpendicular to the axis, pi k / n from the next one.
  const std::vector<double> d = rotation_group_quats('D', 4, 2);
  for (int k = 0; k < 4; ++k) EXPECT_GE(d[static_cast<std::size_t>(4 * k + 3)], 0);
  for (int k = 0; k < 4; ++k) {
    const Quat flip = row_quat(d.data() + 4 * (4 + k));
    EXPECT_NEAR(angle_between(flip, Quat::Identity()), kPi, 1e-15);
    EXPECT_NEAR(flip.z(), 0, 1e-16);
    EXPECT_NEAR(std::atan2(flip.y(), flip.x()), k * kPi / 4, 1e-15);
  }
  // T starts with the Klein group in scipy's order: pi about x, y, z, then the identity.
  const std::vector<double> t = rotation_group_quats('T');
  for (int k = 0; k < 4; ++k) EXPECT_EQ(t[static_cast<std::size_t>(5 * k)], 1.0);
  EXPECT_THROW(rotation_group_quats('C', 0), InvalidInput);
  EXPECT_THROW(rotation_group_quats('X'), InvalidInput);
  EXPECT_THROW(rotation_group_quats('D', 2, 3), InvalidInput);
}

// ---- Slerp and RotationSpline ----------------------------------------------------

TEST(RotvecSpline, AccelerationCoefficientsMatchTheirClosedForms) {
  // Closed forms in long double where they do not cancel badly, leading terms near 0
  // (k1 -> 1/12 - t^2/180, k2 -> -1/60 + t^2/1260, k3 -> 1/6 - t^2/120).
  for (long double t : {0.3L, 0.9L, 1.5L, 1.999L, 2.0L, 2.5L, 3.1L}) {
    const long double s = std::sin(t), c = std::cos(t);
    const long double k1 = (2 * (1 - c) - t * s) / std::pow(t, 4);
    const long double k2 = (3 * s - t * c - 2 * t) / std::pow(t, 5);
    const long double k3 = (t - s) / std::pow(t, 3);
    const AccelerationCoefficients got = rotvec_acceleration_coefficients(static_cast<double>(t));
    EXPECT_NEAR(got.k1, static_cast<double>(k1), 1e-15 * std::abs(static_cast<double>(k1)) + 1e-17) << t;
    EXPECT_NEAR(got.k2, static_cast<double>(k2), 1e-13 * std::abs(static_cast<double>(k2)) + 1e-17) << t;
    EXPECT_NEAR(got.k3, static_cast<double>(k3), 1e-15 * std::abs(static_cast<double>(k3)) + 1e-17) << t;
  }
  for (double t : {0.0, 1e-8, 1e-4}) {
    const AccelerationCoefficients got = rotvec_acceleration_coefficients(t);
    EXPECT_NEAR(got.k1, 1.0 / 12 - t * t / 180, 1e-17);
    EXPECT_NEAR(got.k2, -1.0 / 60 + t * t / 1260, 1e-17);
    EXPECT_NEAR(got.k3, 1.0 / 6 - t * t / 120, 1e-17);
  }
}

TEST(RotvecSpline, AccelerationTermIsTheDerivativeOfTheJacobian) {
  // d/dt J_r(r + t r') r' at t = 0, by central differences of core's right_jacobian.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  for (double scale : {1e-3, 0.5, 2.0, 2.9}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Vec r = Vec(normal(rng), normal(rng), normal(rng)).normalized() * scale;
      const Vec rd(normal(rng), normal(rng), normal(rng));
      const double h = 1e-5;
      const Vec fd = (so3::right_jacobian(Vec(r + h * rd)) - so3::right_jacobian(Vec(r - h * rd))) * rd / (2 * h);
      EXPECT_LT((rotvec_acceleration_term(r, rd) - fd).norm(), 1e-8 * (1 + rd.squaredNorm())) << scale;
    }
  }
}

TEST(RotvecSpline, KeyframeRotvecsAndSlerpReachTheKeys) {
  std::mt19937_64 rng(5);
  std::vector<Quat> keys;
  for (int k = 0; k < 5; ++k) {
    Quat q = uniform_rotation(rng);
    if (k % 2) q.coeffs() = -q.coeffs();  // stored signs do not matter
    keys.push_back(q);
  }
  keys.push_back(Quat(-keys[4].coeffs()));  // antipodal copy: r = 0
  const auto rows = xyzw_rows(keys);
  const std::vector<double> times{0, 0.5, 2, 2.1, 3, 4};
  std::vector<double> rv(15);
  keyframe_rotvecs(rows.data(), 6, rv.data());
  for (std::size_t k = 0; k < 5; ++k) {
    const Vec r(rv.data() + 3 * k);
    EXPECT_LE(r.norm(), kPi);
    EXPECT_LT(angle_between(keys[k] * so3::exp_quat(r), keys[k + 1]), 1e-14);
  }
  EXPECT_EQ(Vec(rv.data() + 12), Vec::Zero());
  std::vector<double> out(4 * 6);
  slerp_evaluate(times.data(), rows.data(), rv.data(), 6, times.data(), 6, out.data());
  for (std::size_t k = 0; k < 6; ++k) EXPECT_LT(angle_between(row_quat(out.data() + 4 * k), keys[k]), 1e-14);
  // Midway between rot_z(0) and rot_z(2.8): rot_z(1.4); at t_0 the first key with its stored sign.
  const std::vector<Quat> two{Quat(-1, 0, 0, 0), Quat(Eigen::AngleAxisd(2.8, Vec::UnitZ()))};
  const auto two_rows = xyzw_rows(two);
  const std::vector<double> t2{1, 3}, ask{1, 2};
  keyframe_rotvecs(two_rows.data(), 2, rv.data());
  slerp_evaluate(t2.data(), two_rows.data(), rv.data(), 2, ask.data(), 2, out.data());
  EXPECT_EQ(out[3], -1.0);
  EXPECT_LT(angle_between(row_quat(out.data() + 4), Quat(Eigen::AngleAxisd(1.4, Vec::UnitZ()))), 1e-15);
  EXPECT_THROW(slerp_evaluate(t2.data(), two_rows.data(), rv.data(), 1, ask.data(), 2, out.data()), InvalidInput);
}

TEST(RotvecSpline, ConstantRateRotationIsReproducedExactly) {
  // q(t) = exp(t w) about a fixed axis: the spline's cubic is r = w tau on every
  // segment (it meets the C2 conditions), rate w and acceleration 0 everywhere.
  const Vec w = Vec(1, -2, 0.5).normalized() * 1.3;
  const std::vector<double> times{0, 0.4, 1.5, 1.9, 3.0};
  std::vector<Quat> keys;
  for (double t : times) keys.push_back(so3::exp_quat(Vec(t * w)));
  const auto rows = xyzw_rows(keys);
  std::vector<double> coeff(9 * 4);
  rotvec_spline_fit(times.data(), rows.data(), 5, coeff.data());
  const std::vector<double> ask{0, 0.2, 0.4, 1.0, 2.5, 3.0};
  std::vector<double> q(4 * 6), rate(3 * 6), accel(3 * 6);
  rotvec_spline_evaluate(times.data(), rows.data(), coeff.data(), 5, ask.data(), 6, 0, q.data());
  rotvec_spline_evaluate(times.data(), rows.data(), coeff.data(), 5, ask.data(), 6, 1, rate.data());
  rotvec_spline_evaluate(times.data(), rows.data(), coeff.data(), 5, ask.data(), 6, 2, accel.data());
  for (std::size_t i = 0; i < ask.size(); ++i) {
    EXPECT_LT(angle_between(row_quat(q.data() + 4 * i), so3::exp_quat(Vec(ask[i] * w))), 1e-12) << ask[i];
    EXPECT_LT((Vec(rate.data() + 3 * i) - w).norm(), 1e-9) << ask[i];
    EXPECT_LT(Vec(accel.data() + 3 * i).norm(), 1e-8) << ask[i];
  }
  EXPECT_THROW(rotvec_spline_fit(times.data(), rows.data(), 1, coeff.data()), InvalidInput);
  EXPECT_THROW(rotvec_spline_evaluate(times.data(), rows.data(), coeff.data(), 5, ask.data(), 6, 3, q.data()),
               InvalidInput);
}

TEST(RotvecSpline, RandomKeyframesAreInterpolatedWithContinuousRateAndAcceleration) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  std::vector<Quat> keys{Quat::Identity()};
  std::vector<double> times{0};
  for (int k = 1; k < 7; ++k) {
    keys.push_back(keys.back() * so3::exp_quat(Vec(0.6 * Vec(normal(rng), normal(rng), normal(rng)).normalized())));
    times.push_back(times.back() + 0.5 + 0.1 * k);
  }
  keys[3].coeffs() = -keys[3].coeffs();
  const auto rows = xyzw_rows(keys);
  std::vector<double> coeff(9 * 6);
  rotvec_spline_fit(times.data(), rows.data(), 7, coeff.data());
  std::vector<double> q(4 * 7);
  rotvec_spline_evaluate(times.data(), rows.data(), coeff.data(), 7, times.data(), 7, 0, q.data());
  for (std::size_t k = 0; k < 7; ++k) EXPECT_LT(angle_between(row_quat(q.data() + 4 * k), keys[k]), 1e-12);
  // At each interior knot: the end of segment k - 1 (just before) against the start of k.
  for (std::size_t k = 1; k < 6; ++k) {
    const double h = 1e-7;
    const std::vector<double> ask{times[k] - h, times[k]};
    std::vector<double> rate(6), accel(6);
    rotvec_spline_evaluate(times.data(), rows.data(), coeff.data(), 7, ask.data(), 2, 1, rate.data());
    rotvec_spline_evaluate(times.data(), rows.data(), coeff.data(), 7, ask.data(), 2, 2, accel.data());
    EXPECT_LT((Vec(rate.data()) - Vec(rate.data() + 3)).norm(), 1e-5) << k;
    EXPECT_LT((Vec(accel.data()) - Vec(accel.data() + 3)).norm(), 1e-4) << k;
  }
}

}  // namespace
}  // namespace rotkit
