// The sweep of the hardening issue: no public conversion or so3 function
// returns NaN (or a non-unit rotation) for finite input. Components take
// every magnitude class (0, subnormal, 1e-300, around the square-overflow
// thresholds 1e-154 / 1e154, 1e200, 1e300, DBL_MAX) with mixed signs; a
// function either returns finite numbers or throws a rotkit InvalidInput
// (only where the input is no rotation at all, e.g. the zero quaternion).
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core_test_util.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/representation.h"
#include "rotkit/core/so3.h"

namespace rotkit::test {
namespace {

const std::vector<double> kMagnitudes = {0.0,    std::numeric_limits<double>::denorm_min(), 1e-310, 1e-300, 1e-200,
                                         1e-155, 1e-154, 1e-20, 0.3, 1.0, 3.5, 1e20, 1e154, 1e155, 1e200,
                                         1e300,  1e308,  DBL_MAX};

/// Random finite vectors whose components are drawn from the magnitude
/// classes with random signs (seeded).
template <int N>
std::vector<Eigen::Matrix<double, N, 1>> sweep_vectors(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, kMagnitudes.size() - 1);
  std::uniform_real_distribution<double> jitter(0.5, 1.0);
  std::vector<Eigen::Matrix<double, N, 1>> out;
  for (std::size_t m = 0; m < kMagnitudes.size(); ++m) {  // every class alone, along each axis
    for (int i = 0; i < N; ++i) {
      Eigen::Matrix<double, N, 1> v = Eigen::Matrix<double, N, 1>::Zero();
      v[i] = kMagnitudes[m];
      out.push_back(v);
      out.push_back(-v);
    }
    out.push_back(Eigen::Matrix<double, N, 1>::Constant(kMagnitudes[m]));
  }
  for (int k = 0; k < count; ++k) {
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) {
      const double mag = kMagnitudes[pick(rng)];
      const double j = mag == DBL_MAX ? 1.0 : jitter(rng);
      v[i] = (rng() % 2 ? -1 : 1) * mag * j;
    }
    out.push_back(v);
  }
  return out;
}

template <typename Derived>
::testing::AssertionResult Finite(const Eigen::MatrixBase<Derived>& x, const std::string& what) {
  if (x.allFinite()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << what << " is not finite: " << x.transpose();
}
::testing::AssertionResult UnitRotation(const Eigen::Quaterniond& q, const std::string& what) {
  if (!q.coeffs().allFinite() || std::abs(q.norm() - 1) > 1e-14) {
    return ::testing::AssertionFailure() << what << " is not a unit quaternion: " << q.coeffs().transpose();
  }
  return ::testing::AssertionSuccess();
}

TEST(HardeningSweep, RotationVectorsAndMrpsOfEveryMagnitude) {
  for (const Eigen::Vector3d& w : sweep_vectors<3>(3000, 1201)) {
    SCOPED_TRACE(::testing::Message() << "input " << w.transpose());
    EXPECT_TRUE(UnitRotation(so3::exp_quat(w), "exp_quat"));
    EXPECT_TRUE(UnitRotation(quat_from_rotvec(w), "quat_from_rotvec"));
    EXPECT_TRUE(Finite(so3::exp(w), "exp"));
    EXPECT_TRUE(Finite(matrix_from_rotvec(w), "matrix_from_rotvec"));
    EXPECT_TRUE(UnitRotation(quat_from_mrp(w), "quat_from_mrp"));
    const AxisAngle<double> aa = axis_angle_from_rotvec(w);
    EXPECT_TRUE(Finite(aa.axis, "axis_angle_from_rotvec axis"));
    EXPECT_TRUE(std::isfinite(aa.angle));
    EXPECT_NEAR(aa.axis.norm(), 1.0, 1e-15);
    EXPECT_TRUE(Finite(so3::right_jacobian(w), "right_jacobian"));
    EXPECT_TRUE(Finite(so3::left_jacobian(w), "left_jacobian"));
    for (const auto& inverse : {&so3::right_jacobian_inverse<double>, &so3::left_jacobian_inverse<double>}) {
      try {
        EXPECT_TRUE(Finite((*inverse)(w), "jacobian inverse"));
      } catch (const InvalidInput&) {
        // only at a pole theta = 2 pi k, where J_r is singular
        EXPECT_GT(norm_scale_free(w), 6.0);
      }
    }
    // Axis-angle with the vector as axis and each magnitude as angle.
    if (w.cwiseAbs().maxCoeff() > 0) {
      for (double angle : {0.0, 1e-300, 2.0, -1e17, 1e300, DBL_MAX, -DBL_MAX}) {
        EXPECT_TRUE(UnitRotation(quat_from_axis_angle(w, angle), "quat_from_axis_angle"));
        const Eigen::Vector3d v = rotvec_from_axis_angle(w, angle);
        EXPECT_TRUE(Finite(v, "rotvec_from_axis_angle"));
        EXPECT_LE(v.norm(), pi<double>() * (1 + 1e-15));
      }
    } else {
      EXPECT_THROW(quat_from_axis_angle(w, 1.0), InvalidInput);
    }
    // Euler angles, all 24 sequences, radians and degrees.
    for (const EulerSequence& seq : EulerSequence::all()) {
      EXPECT_TRUE(UnitRotation(quat_from_euler(w, seq), "quat_from_euler " + seq.name()));
      EXPECT_TRUE(UnitRotation(quat_from_euler(w, seq, AngleUnit::degrees), "quat_from_euler deg " + seq.name()));
    }
  }
}

TEST(HardeningSweep, QuaternionsOfEveryMagnitude) {
  const Eigen::Quaterniond other = random_quats<double>(1, 1202)[0];
  for (const Eigen::Vector4d& c : sweep_vectors<4>(3000, 1203)) {
    SCOPED_TRACE(::testing::Message() << "input wxyz " << c.transpose());
    const Eigen::Quaterniond q(c[0], c[1], c[2], c[3]);
    if (c.cwiseAbs().maxCoeff() == 0) {
      EXPECT_THROW(normalize_quaternion(q), InvalidInput);
      EXPECT_THROW(rotvec_from_quat(q), InvalidInput);
      EXPECT_THROW(euler_from_quat(q, EulerSequence::parse("zyx")), InvalidInput);
      EXPECT_THROW(geodesic_distance(q, other), InvalidInput);
      continue;
    }
    const Eigen::Quaterniond unit = normalize_quaternion(q);
    EXPECT_TRUE(UnitRotation(unit, "normalize_quaternion"));
    const Eigen::Vector3d w = rotvec_from_quat(q);
    EXPECT_TRUE(Finite(w, "rotvec_from_quat"));
    EXPECT_LE(w.norm(), pi<double>() * (1 + 1e-15));
    // rotvec_from_quat is scale invariant: the same as for the unit quaternion.
    EXPECT_LE(angle_between(quat_from_rotvec(w), unit), 1e-14);
    EXPECT_TRUE(Finite(axis_angle_from_quat(q).axis, "axis_angle_from_quat"));
    EXPECT_TRUE(Finite(mrp_from_quat(unit), "mrp_from_quat"));
    EXPECT_TRUE(Finite(matrix_from_quat(unit), "matrix_from_quat"));
    const double d = geodesic_distance(q, other);
    EXPECT_TRUE(std::isfinite(d));
    EXPECT_NEAR(d, geodesic_distance(unit, other), 1e-14);
    EXPECT_TRUE(std::isfinite(chordal_distance(q, other)));
    EXPECT_TRUE(std::isfinite(quaternion_distance(unit, other)));
    for (const EulerSequence& seq : EulerSequence::all()) {
      const EulerAngles<double> e = euler_from_quat(q, seq);
      EXPECT_TRUE(Finite(e.angles, "euler_from_quat " + seq.name()));
      EXPECT_LE(angle_between(quat_from_euler(e.angles, seq), unit), 1e-13) << seq.name();
    }
    // Interpolation between the normalized input and another rotation.
    for (double t : {0.0, 0.5, 1.0, -3.0, 1e300, -DBL_MAX}) {
      EXPECT_TRUE(UnitRotation(slerp(unit, other, t), "slerp"));
      EXPECT_TRUE(UnitRotation(nlerp(unit, other, t), "nlerp"));
      EXPECT_TRUE(UnitRotation(squad(unit, other, other, unit, t), "squad"));
    }
  }
}

TEST(HardeningSweep, MatricesOfEveryMagnitude) {
  const auto entries = sweep_vectors<9>(2000, 1204);
  for (const auto& e : entries) {
    Eigen::Matrix3d m;
    for (int k = 0; k < 9; ++k) m.data()[k] = e[k];
    SCOPED_TRACE(::testing::Message() << "matrix (column-major) " << e.transpose());
    // Conversions with a rotation as precondition still give finite numbers.
    EXPECT_TRUE(Finite(so3::quat_from_matrix(m).coeffs(), "quat_from_matrix"));
    EXPECT_TRUE(Finite(rotvec_from_matrix(m), "rotvec_from_matrix"));
    EXPECT_TRUE(Finite(euler_from_matrix(m, EulerSequence::parse("XYZ")).angles, "euler_from_matrix"));
    EXPECT_TRUE(std::isfinite(geodesic_distance(m, Eigen::Matrix3d(Eigen::Matrix3d::Identity()))));
    // The checks: a bool or a clear error, never a pass for a non-rotation.
    const bool rotation = is_rotation(m);
    try {
      const Eigen::Matrix3d r = checked_rotation(m);
      EXPECT_TRUE(rotation);
      EXPECT_TRUE(is_rotation(r, 1e-14));
    } catch (const InvalidInput&) {
      EXPECT_FALSE(rotation);
    }
    // Projections: a rotation or a clear error.
    using Projection = Eigen::Matrix3d (*)(const Eigen::Matrix3d&);
    const std::pair<Projection, const char*> projections[] = {
        {+[](const Eigen::Matrix3d& x) { return closest_rotation(x); }, "svd"},
        {+[](const Eigen::Matrix3d& x) { return closest_rotation_polar(x); }, "polar"},
        {+[](const Eigen::Matrix3d& x) { return closest_rotation_gram_schmidt(x); }, "gram-schmidt"}};
    for (const auto& [project, name] : projections) {
      try {
        const Eigen::Matrix3d r = project(m);
        EXPECT_TRUE(Finite(r, name));
        EXPECT_TRUE(is_rotation(r, 1e-12)) << name << "\n" << r;
      } catch (const InvalidInput&) {
      }
    }
  }
}

TEST(HardeningSweep, RepresentationRowsOfEveryMagnitude) {
  // rotation_from_values (the path of `rotkit convert`) for every
  // representation: a unit quaternion or InvalidInput, never NaN.
  const std::vector<std::string> names = {"quat", "matrix", "rotvec", "axis-angle", "mrp", "euler:ZYX", "euler:xzx"};
  const auto rows = sweep_vectors<9>(1500, 1205);
  for (const std::string& name : names) {
    const Representation rep = Representation::parse(name);
    for (AngleUnit unit : {AngleUnit::radians, AngleUnit::degrees}) {
      RepresentationOptions options;
      options.unit = unit;
      for (const auto& row : rows) {
        SCOPED_TRACE(::testing::Message() << name << " " << row.head(rep.size()).transpose());
        try {
          const Eigen::Quaterniond q = rotation_from_values(row.data(), rep, options);
          EXPECT_TRUE(UnitRotation(q, name));
          EXPECT_GE(q.w(), 0.0);
          double out[9];
          values_from_rotation(q, rep, options, out);
          for (int k = 0; k < rep.size(); ++k) EXPECT_TRUE(std::isfinite(out[k])) << k;
        } catch (const InvalidInput&) {
          // quat / matrix / axis-angle rows that are not unit / orthonormal
          EXPECT_TRUE(name == "quat" || name == "matrix" || name == "axis-angle") << name;
        }
      }
    }
  }
}

}  // namespace
}  // namespace rotkit::test
