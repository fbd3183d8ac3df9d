// Root causes 2 and 3 of the hardening issue.
// 2: a user tolerance of 10 made is_rotation / checked_rotation accept the
//    zero matrix as the identity and a reflection as a rotation, and
//    checked_unit_quaternion accept a quaternion of norm 1e-300. Tolerances
//    outside [0, 1) are now refused (InvalidInput naming the bound), and
//    det <= 0 is never a rotation whatever the tolerance.
// 3: closest_rotation of the zero matrix returned the identity. A matrix of
//    rank < 2, or with det < 0 and tied smallest singular values, has no
//    unique closest rotation: DegenerateInput. NaN/Inf: InvalidInput.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core_test_util.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/representation.h"

namespace rotkit::test {
namespace {

const double kInf = std::numeric_limits<double>::infinity();
const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Tolerances a caller may pass: the valid ones, and those that would make
/// the test meaningless (>= 1), negative, or not numbers.
const std::vector<double> kValidTolerances = {0.0, 1e-12, 1e-6, 1e-3, 0.1, 0.5, 0.9, 0.999999};
const std::vector<double> kRefusedTolerances = {1.0, 1.5, 10.0, 1e300, kInf, -1e-9, -1.0, kNaN};

/// Matrices that are no rotation under any tolerance: zero, rank 1, rank 2,
/// reflections, at several scales.
std::vector<std::pair<Eigen::Matrix3d, std::string>> never_rotations() {
  std::vector<std::pair<Eigen::Matrix3d, std::string>> out;
  const Eigen::Matrix3d r = matrix_from_quat(random_quats<double>(1, 901)[0]);
  out.push_back({Eigen::Matrix3d::Zero(), "zero"});
  out.push_back({Eigen::Vector3d(1, 0, 0) * Eigen::RowVector3d(0, 1, 0), "rank 1 e_x e_y^T"});
  out.push_back({r.col(0) * r.col(1).transpose(), "rank 1 of unit vectors"});
  out.push_back({Eigen::Vector3d(1, 1, 0).asDiagonal(), "rank 2 diag(1, 1, 0)"});
  out.push_back({Matrix3<double>(r * Eigen::Vector3d(1, 1, 0).asDiagonal()), "rank 2 R diag(1, 1, 0)"});
  out.push_back({Eigen::Vector3d(1, 1, -1).asDiagonal(), "reflection diag(1, 1, -1)"});
  out.push_back({Matrix3<double>(-r), "reflection -R"});
  out.push_back({Matrix3<double>(-Eigen::Matrix3d::Identity()), "reflection -I"});
  out.push_back({Matrix3<double>(1e-300 * r), "1e-300 R"});
  out.push_back({Matrix3<double>(1e300 * r), "1e300 R"});
  return out;
}

TEST(HardeningTolerance, NoToleranceMakesAZeroRankDeficientOrReflectedMatrixARotation) {
  for (const auto& [m, name] : never_rotations()) {
    for (double tol : kValidTolerances) {
      SCOPED_TRACE(name + ", tolerance " + std::to_string(tol));
      EXPECT_FALSE(is_rotation(m, tol));
      EXPECT_THROW(checked_rotation(m, tol), InvalidInput);
    }
  }
}

TEST(HardeningTolerance, MeaninglessTolerancesAreRefusedNamingTheBound) {
  const Eigen::Matrix3d r = matrix_from_quat(random_quats<double>(1, 902)[0]);
  for (double tol : kRefusedTolerances) {
    SCOPED_TRACE("tolerance " + std::to_string(tol));
    // Even for a rotation: the caller's request is wrong, and saying so beats
    // quietly running a different test.
    for (const Eigen::Matrix3d& m : {r, Eigen::Matrix3d(Eigen::Matrix3d::Zero())}) {
      EXPECT_THROW(is_rotation(m, tol), InvalidInput);
      try {
        checked_rotation(m, tol, "row 7");
        ADD_FAILURE() << "no throw";
      } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find("row 7"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("[0, 1)"), std::string::npos) << e.what();
      }
    }
    try {
      checked_unit_quaternion(Eigen::Quaterniond(1, 0, 0, 0), tol, "keyframe 3");
      ADD_FAILURE() << "no throw";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("keyframe 3"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("[0, 1)"), std::string::npos) << e.what();
    }
  }
}

TEST(HardeningTolerance, RotationsPassUnderEveryValidToleranceAboveTheirRounding) {
  for (const auto& q : random_quats<double>(50, 903)) {
    const Eigen::Matrix3d r = matrix_from_quat(q);
    for (double tol : kValidTolerances) {
      if (tol < 1e-12) continue;  // a computed rotation is orthonormal to ~1e-15, not exactly
      EXPECT_TRUE(is_rotation(r, tol));
      // The reorthogonalized matrix moves by rounding only: a few eps of the
      // nine entries (1.2e-15 from clang's build).
      EXPECT_LE((checked_rotation(r, tol) - r).norm(), 16 * std::numeric_limits<double>::epsilon());
    }
  }
  // The widest valid tolerance still accepts a matrix that is really near a
  // rotation (here 0.8 R: ||M^T M - I|| = 0.36 sqrt(3) = 0.62, det 0.512)
  // and projects it; it is a tolerance, not a free pass.
  const Eigen::Matrix3d r = matrix_from_quat(random_quats<double>(1, 904)[0]);
  EXPECT_TRUE(is_rotation(Eigen::Matrix3d(0.8 * r), 0.999));
  EXPECT_LE((checked_rotation(Eigen::Matrix3d(0.8 * r), 0.999) - r).norm(), 1e-15);
  EXPECT_FALSE(is_rotation(Eigen::Matrix3d(0.8 * r), 0.5));
}

TEST(HardeningTolerance, QuaternionsOfNormZeroOrTinyAreNeverUnitQuaternions) {
  for (double tol : kValidTolerances) {
    SCOPED_TRACE("tolerance " + std::to_string(tol));
    for (double n : {0.0, std::numeric_limits<double>::denorm_min(), 1e-300, 1e-20, 1e300, DBL_MAX}) {
      const Eigen::Quaterniond q(n, 0, 0, 0);
      EXPECT_THROW(checked_unit_quaternion(q, tol), InvalidInput) << "norm " << n;
    }
    // The message reports the norm measured without underflow.
    try {
      checked_unit_quaternion(Eigen::Quaterniond(0, 1e-300, 0, 0), tol, "q");
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("norm 1e-300"), std::string::npos) << e.what();
    }
    // A quaternion within the tolerance is normalized.
    const double off = 1 + 0.5 * tol;
    const Eigen::Quaterniond near(0.6 * off, 0, 0.8 * off, 0);
    EXPECT_LE((checked_unit_quaternion(near, tol).coeffs() - Eigen::Vector4d(0, 0.8, 0, 0.6)).norm(), 4e-16);
  }
}

// The overload that makes the name only on failure: the same bits and the
// same message as the string one on every kind of input, and its name is
// never made for an accepted quaternion.
TEST(HardeningTolerance, LazyNameGivesTheSameResultAndMessageAndNamesOnlyOnFailure) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Eigen::Quaterniond> inputs = {
      Eigen::Quaterniond(1, 0, 0, 0),         Eigen::Quaterniond(0.6, 0, 0.8, 0),
      Eigen::Quaterniond(0.6 * (1 + 5e-7), 0, 0.8, 0), Eigen::Quaterniond(2, 0, 0, 0),
      Eigen::Quaterniond(0, 0, 0, 0),         Eigen::Quaterniond(1e-300, 0, 0, 0),
      Eigen::Quaterniond(DBL_MAX, 0, 0, 0),   Eigen::Quaterniond(nan, 0, 0, 1),
      Eigen::Quaterniond(0, inf, 0, 0),       Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5),
      Eigen::Quaterniond(0.5 * (1 - 3e-7), 0.5, -0.5, 0.5)};
  for (double tol : {0.0, 1e-6, 0.5, 1.0, -1.0, nan}) {
    for (const Eigen::Quaterniond& q : inputs) {
      std::string eager_message = "(accepted)", lazy_message = "(accepted)";
      Eigen::Quaterniond eager(0, 0, 0, 0), lazy(0, 0, 0, 0);
      int named = 0;
      try {
        eager = checked_unit_quaternion(q, tol, std::string("row 7"));
      } catch (const InvalidInput& e) {
        eager_message = e.what();
      }
      try {
        lazy = checked_unit_quaternion(q, tol, [&] {
          ++named;
          return std::string("row 7");
        });
      } catch (const InvalidInput& e) {
        lazy_message = e.what();
      }
      SCOPED_TRACE(eager_message);
      EXPECT_EQ(lazy_message, eager_message);
      EXPECT_EQ(named, eager_message == "(accepted)" ? 0 : 1);
      for (int c = 0; c < 4; ++c) EXPECT_EQ(std::memcmp(&lazy.coeffs()[c], &eager.coeffs()[c], sizeof(double)), 0);
    }
  }
}

TEST(HardeningTolerance, RepresentationReadingRefusesAMeaninglessTolerance) {
  // The path of `rotkit convert --tolerance 10`: quat, matrix and axis-angle
  // rows are checked with options.tolerance.
  RepresentationOptions options;
  options.tolerance = 10;
  const double zero_matrix[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  const double reflection[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  const double tiny_quat[4] = {1e-300, 0, 0, 0};
  const double tiny_axis[4] = {1e-300, 0, 0, 1.0};
  EXPECT_THROW(rotation_from_values(zero_matrix, Representation::parse("matrix"), options), InvalidInput);
  EXPECT_THROW(rotation_from_values(reflection, Representation::parse("matrix"), options), InvalidInput);
  EXPECT_THROW(rotation_from_values(tiny_quat, Representation::parse("quat"), options), InvalidInput);
  EXPECT_THROW(rotation_from_values(tiny_axis, Representation::parse("axis-angle"), options), InvalidInput);
  options.tolerance = 0.5;
  EXPECT_THROW(rotation_from_values(zero_matrix, Representation::parse("matrix"), options), InvalidInput);
  EXPECT_THROW(rotation_from_values(reflection, Representation::parse("matrix"), options), InvalidInput);
  EXPECT_THROW(rotation_from_values(tiny_quat, Representation::parse("quat"), options), InvalidInput);
  EXPECT_THROW(rotation_from_values(tiny_axis, Representation::parse("axis-angle"), options), InvalidInput);
}

// ---- closest_rotation: non-unique answers --------------------------------

/// R1 diag(s) R2 for random rotations R1, R2: the singular values are |s_i|
/// and det has the sign of s1 s2 s3.
Eigen::Matrix3d with_singular_values(const Eigen::Vector3d& s, std::uint64_t seed) {
  const auto qs = random_quats<double>(2, seed);
  return matrix_from_quat(qs[0]) * s.asDiagonal() * matrix_from_quat(qs[1]);
}

TEST(HardeningProjection, ClosestRotationRefusesNonUniqueAnswers) {
  std::vector<std::pair<Eigen::Matrix3d, std::string>> degenerate = {
      {Eigen::Matrix3d::Zero(), "zero"},
      {Eigen::Vector3d(1, 2, 3) * Eigen::RowVector3d(-1, 0.5, 2), "rank 1"},
      {Eigen::Vector3d(1, 1, -1).asDiagonal(), "diag(1, 1, -1)"},
      {Matrix3<double>(-Eigen::Matrix3d::Identity()), "-I"},
  };
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    for (double scale : {1.0, 1e-300, 1e300}) {
      degenerate.push_back({scale * with_singular_values({1, 0, 0}, 910 + seed), "rank 1 rotated"});
      degenerate.push_back({scale * with_singular_values({3, 1e-17, 0}, 920 + seed), "rank 1 up to rounding"});
      degenerate.push_back({scale * with_singular_values({2, 0.5, -0.5}, 930 + seed), "det < 0, s2 == s3"});
      degenerate.push_back({scale * with_singular_values({1, 1, -1}, 940 + seed), "rotated reflection"});
    }
  }
  for (const auto& [m, name] : degenerate) {
    SCOPED_TRACE(name);
    EXPECT_THROW(closest_rotation(m), DegenerateInput);
  }
  EXPECT_THROW(closest_rotation_gram_schmidt(Eigen::Matrix3d(Eigen::Matrix3d::Zero())), DegenerateInput);
  EXPECT_THROW(closest_rotation_polar(Eigen::Matrix3d(Eigen::Matrix3d::Zero())), InvalidInput);
}

TEST(HardeningProjection, ClosestRotationOfNonFiniteMatricesThrows) {
  for (double bad : {kNaN, kInf, -kInf}) {
    for (int k = 0; k < 9; ++k) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
      m.data()[k] = bad;
      EXPECT_THROW(closest_rotation(m), InvalidInput);
      EXPECT_THROW(closest_rotation_polar(m), InvalidInput);
      EXPECT_THROW(closest_rotation_gram_schmidt(m), InvalidInput);
      EXPECT_FALSE(is_rotation(m));
      EXPECT_THROW(checked_rotation(m), InvalidInput);
    }
  }
}

TEST(HardeningProjection, UniqueAnswersNextToTheDegenerateOnesAreKept) {
  // rank 2 is unique: the nearest rotation of R1 diag(2, 1, 0) R2 is R1 R2
  // (the third direction follows from det = +1); det < 0 with s2 > s3 is
  // unique: for R1 diag(-3, 2, 1) R2 it is R1 diag(-1, 1, -1) R2 (of the
  // diagonal rotations, the one maximizing -3 d1 + 2 d2 + d3). Closed forms
  // (Umeyama 1991), at several scales.
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const auto qs = random_quats<double>(2, 950 + seed);
    const Eigen::Matrix3d r1 = matrix_from_quat(qs[0]), r2 = matrix_from_quat(qs[1]);
    for (double scale : {1.0, 1e-300, 1e300, 1e-150, 1e150}) {
      const Eigen::Matrix3d rank2 = scale * (r1 * Eigen::Vector3d(2, 1, 0).asDiagonal() * r2);
      EXPECT_LE((closest_rotation(rank2) - r1 * r2).norm(), 1e-14);
      const Eigen::Matrix3d negative = scale * (r1 * Eigen::Vector3d(-3, 2, 1).asDiagonal() * r2);
      EXPECT_LE((closest_rotation(negative) - r1 * Eigen::Vector3d(-1, 1, -1).asDiagonal() * r2).norm(), 1e-14);
      const Eigen::Matrix3d positive = scale * (r1 * Eigen::Vector3d(1, 1, 1e-3).asDiagonal() * r2);
      EXPECT_LE((closest_rotation(positive) - r1 * r2).norm(), 1e-14);
    }
  }
}

}  // namespace
}  // namespace rotkit::test
