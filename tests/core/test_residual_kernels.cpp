// core's batched residual kernels (rotkit/core/detail/residual_kernels.h)
// against a 113-bit reference (__float128: theta = 2 atan2q(|v|, |w|) and
// e = sign(w) theta v / |v| of the same double inputs), on both dispatch
// paths (the baseline, and AVX2 + FMA where this build and CPU have it):
// every angle regime (subnormal |v| to w = +-0 at pi), samples of norm
// 1 +- 1e-15, the sign of q, every tail length, NaN lanes, and the fused
// sums. Errors are measured in ulps of the exact value (the spacing of
// doubles there, 2^-1074 for subnormals), so the bound is relative at every
// scale.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "float128_reference.h"
#include "rotkit/core/detail/residual_kernels.h"
#include "rotkit/core/detail/simd_dispatch.h"
#include "rotkit/core/so3.h"

namespace rotkit::test {
namespace {

using detail::residual_angles;
using detail::residual_rotvecs;
using detail::residual_sums;
using Quats = std::vector<Eigen::Quaterniond>;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kPi = 3.14159265358979323846;

std::vector<simd::Path> paths() { return simd::available_paths(); }

/// The spacing of doubles at |x| (at least the smallest subnormal).
double ulp_of(Q x) {
  const double d = std::abs(static_cast<double>(x));
  if (d < std::numeric_limits<double>::min()) return std::numeric_limits<double>::denorm_min();
  return std::ldexp(1.0, std::ilogb(d) - 52);
}

struct Exact {
  Q theta;
  Q e[3];
};

/// The exact residual of the double inputs (113-bit arithmetic, product included).
Exact exact_residual(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond& q) {
  const QQuat a{m_conj.w(), m_conj.x(), m_conj.y(), m_conj.z()};
  const QQuat b{q.w(), q.x(), q.y(), q.z()};
  const QQuat d = qmul(a, b);
  const Q s = sqrtq(d.x * d.x + d.y * d.y + d.z * d.z);
  const Q theta = 2 * atan2q(s, fabsq(d.w));
  const Q k = s == 0 ? Q(0) : (d.w < 0 ? -theta : theta) / s;
  return {theta, {k * d.x, k * d.y, k * d.z}};
}

/// Error in ulps of the exact value: the angle, and the rotation vector
/// normwise (|e - e_exact| over the ulp of |e_exact|).
double angle_ulps(double theta, const Exact& x) { return static_cast<double>(fabsq(Q(theta) - x.theta)) / ulp_of(x.theta); }
double rotvec_ulps(const double* e, const Exact& x) {
  Q diff = 0, norm = 0;
  for (int c = 0; c < 3; ++c) {
    const Q dc = Q(e[c]) - x.e[c];
    diff += dc * dc;
    norm += x.e[c] * x.e[c];
  }
  return static_cast<double>(sqrtq(diff)) / ulp_of(sqrtq(norm));
}

Eigen::Quaterniond axis_angle(double theta, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d n = axis.normalized();
  const double s = std::sin(theta / 2);
  return Eigen::Quaterniond(std::cos(theta / 2), s * n.x(), s * n.y(), s * n.z());
}

Eigen::Vector3d random_axis(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  return Eigen::Vector3d(g(rng), g(rng), g(rng));
}

/// Samples over every regime of the kernel, as residuals of the identity
/// (so the product is exact and the kernel's own error is what is measured):
/// theta from 1e-300 to pi - 1e-15, the three range switches of the atan
/// reduction (|v| / |w| near 0.66 and 1 / 0.66), subnormal and zero |v|,
/// w = +-0 and +-tiny at pi, norms 1 +- 1e-15, both signs of q.
Quats regime_samples() {
  std::mt19937_64 rng(1313);
  Quats out;
  const auto add = [&](const Eigen::Quaterniond& q) {
    out.push_back(q);
    out.push_back(Eigen::Quaterniond(-q.coeffs()));
    out.push_back(Eigen::Quaterniond(q.coeffs() * (1 + 1e-15)));
    out.push_back(Eigen::Quaterniond(q.coeffs() * (1 - 1e-15)));
  };
  for (double e = -300; e <= 0.49; e += 0.25) add(axis_angle(std::pow(10.0, e), random_axis(rng)));
  std::uniform_real_distribution<double> uniform(0.0, kPi);
  for (int i = 0; i < 400; ++i) add(axis_angle(uniform(rng), random_axis(rng)));
  for (double e = -15; e <= -1; e += 0.25) add(axis_angle(kPi - std::pow(10.0, e), random_axis(rng)));
  // |v| / |w| = tan(theta / 2) at the switches 0.66 and 1 / 0.66, and at 1.
  for (double ratio : {0.66, 1.0, 1.0 / 0.66}) {
    for (double rel : {-1e-15, -1e-9, 0.0, 1e-9, 1e-15}) {
      add(axis_angle(2 * std::atan(ratio * (1 + rel)), random_axis(rng)));
    }
  }
  // Tiny and subnormal |v| with w = 1 (theta = 2 |v| to 1 part in 1e-300).
  // (2^-480 and the double below it: the two sides of the kernel's rescaling.)
  for (double v : {0x1p-480, 0x1.fffffffffffffp-481, 1e-150, 1e-160, 3e-200, 1e-300, 2.2250738585072014e-308, 4e-310,
                   5e-324}) {
    add(Eigen::Quaterniond(1, v, -0.5 * v, 0.25 * v));
    add(Eigen::Quaterniond(1, 0, v, 0));
  }
  add(Eigen::Quaterniond(1, 0, 0, 0));
  // theta = pi: w = +-0 and w = +-tiny of either sign.
  for (double w : {0.0, -0.0, 1e-300, -1e-300, 4e-320, -4e-320, 1e-17, -1e-17, 1e-8, -1e-8}) {
    const Eigen::Vector3d n = random_axis(rng).normalized();
    add(Eigen::Quaterniond(w, n.x(), n.y(), n.z()));
  }
  return out;
}

struct Errors {
  double angle = 0, rotvec = 0;
};

/// Max errors (ulps) of residual_angles and residual_rotvecs (and its
/// angles) on the active path.
Errors measure(const Eigen::Quaterniond& m_conj, const Quats& samples) {
  const std::size_t n = samples.size();
  std::vector<double> angles(n), angles2(n), rotvecs(3 * n);
  residual_angles(m_conj, samples.data(), n, angles.data());
  residual_rotvecs(m_conj, samples.data(), n, rotvecs.data(), angles2.data());
  Errors err;
  for (std::size_t i = 0; i < n; ++i) {
    const Exact x = exact_residual(m_conj, samples[i]);
    EXPECT_EQ(angles[i], angles2[i]) << "sample " << i;
    err.angle = std::max(err.angle, angle_ulps(angles[i], x));
    err.rotvec = std::max(err.rotvec, rotvec_ulps(&rotvecs[3 * i], x));
    EXPECT_LE(angles[i], kPi) << "theta above fl(pi) at sample " << i;
  }
  return err;
}

TEST(ResidualKernels, WithinFewUlpsOfTheExactLogAtEveryAngle) {
  const Quats samples = regime_samples();
  // The per-sample code the kernels replace, measured on the same samples
  // for the record: so3::log_quat (its e and |e|) and 2 atan2(|v|, |w|) with
  // Eigen's norm(), whose |v|^2 underflows below 1e-154.
  double log_quat_rotvec = 0, log_quat_angle = 0, atan2_angle = 0;
  for (const auto& q : samples) {
    const Exact x = exact_residual(Eigen::Quaterniond::Identity(), q);
    const Eigen::Vector3d e = so3::log_quat(q);
    log_quat_rotvec = std::max(log_quat_rotvec, rotvec_ulps(e.data(), x));
    log_quat_angle = std::max(log_quat_angle, angle_ulps(e.norm(), x));
    atan2_angle = std::max(atan2_angle, angle_ulps(2.0 * std::atan2(q.vec().norm(), std::abs(q.w())), x));
  }
  std::cout << "[ per-sample code on the same samples ] so3::log_quat: rotation vector " << log_quat_rotvec
            << " ulp, |e| " << log_quat_angle << " ulp; 2 atan2(|v|, |w|): " << atan2_angle << " ulp\n";
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    const Errors err = measure(Eigen::Quaterniond::Identity(), samples);
    EXPECT_LE(err.angle, 2.5) << simd::to_string(path);
    EXPECT_LE(err.rotvec, 3.0) << simd::to_string(path);
    std::cout << "[ residual kernels, " << simd::to_string(path) << ", " << samples.size()
              << " samples over every regime ] max error: angle " << err.angle << " ulp, rotation vector "
              << err.rotvec << " ulp\n";
  }
}

TEST(ResidualKernels, ExactValuesAtTheIdentityAndAtPi) {
  const Eigen::Quaterniond samples[] = {Eigen::Quaterniond(1, 0, 0, 0), Eigen::Quaterniond(-1, 0, 0, 0),
                                        Eigen::Quaterniond(0, 1, 0, 0), Eigen::Quaterniond(-0.0, 0, -1, 0),
                                        Eigen::Quaterniond(1, 5e-324, 0, 0)};
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    double angles[5], rotvecs[15];
    residual_rotvecs(Eigen::Quaterniond::Identity(), samples, 5, rotvecs, angles);
    EXPECT_EQ(angles[0], 0.0);
    EXPECT_EQ(angles[1], 0.0);
    for (int c = 0; c < 6; ++c) EXPECT_EQ(rotvecs[c], 0.0);
    EXPECT_EQ(angles[2], kPi);  // fl(pi), not one ulp above
    EXPECT_EQ(angles[3], kPi);
    EXPECT_EQ(rotvecs[6], kPi);
    EXPECT_EQ(rotvecs[10], -kPi);  // w = -0 counts as w >= 0: e = pi (0, -1, 0)
    // theta = 2 * 2^-1074 exactly (the smallest subnormal rotation).
    EXPECT_EQ(angles[4], 2 * 5e-324);
    EXPECT_EQ(rotvecs[12], 2 * 5e-324);
  }
}

/// Residuals of random samples around random references: the product's
/// rounding (a few eps per component of d) comes on top of the kernel's
/// error, as it does for so3::log_quat(m^-1 q), which is measured beside it.
TEST(ResidualKernels, GeneralReferenceAsAccurateAsLogQuat) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  double scalar_abs = 0;
  std::vector<double> kernel_abs(paths().size(), 0.0);
  for (int round = 0; round < 20; ++round) {
    const Eigen::Quaterniond m = axis_angle(kPi * uniform(rng), random_axis(rng));
    Quats samples;
    for (double e = -12; e <= 0.49; e += 0.5) samples.push_back(m * axis_angle(std::pow(10.0, e), random_axis(rng)));
    for (int i = 0; i < 40; ++i) samples.push_back(m * axis_angle(kPi * uniform(rng), random_axis(rng)));
    for (double e = -12; e <= -1; e += 1) samples.push_back(m * axis_angle(kPi - std::pow(10.0, e), random_axis(rng)));
    const Eigen::Quaterniond m_conj = m.conjugate();
    for (const auto& q : samples) {
      const Exact x = exact_residual(m_conj, q);
      scalar_abs = std::max(scalar_abs, static_cast<double>(fabsq(Q(so3::log_quat(m_conj * q).norm()) - x.theta)));
    }
    for (std::size_t p = 0; p < paths().size(); ++p) {
      simd::ScopedPath scoped(paths()[p]);
      std::vector<double> angles(samples.size()), rotvecs(3 * samples.size());
      residual_rotvecs(m_conj, samples.data(), samples.size(), rotvecs.data(), angles.data());
      for (std::size_t i = 0; i < samples.size(); ++i) {
        const Exact x = exact_residual(m_conj, samples[i]);
        const double err = static_cast<double>(fabsq(Q(angles[i]) - x.theta));
        // a few ulps of theta plus the product's few eps (absolute)
        EXPECT_LE(err, 3 * ulp_of(x.theta) + 8 * kEps) << "theta " << static_cast<double>(x.theta);
        Q diff = 0;
        for (int c = 0; c < 3; ++c) diff += (Q(rotvecs[3 * i + c]) - x.e[c]) * (Q(rotvecs[3 * i + c]) - x.e[c]);
        EXPECT_LE(static_cast<double>(sqrtq(diff)), 4 * ulp_of(x.theta) + 16 * kEps);
        kernel_abs[p] = std::max(kernel_abs[p], err);
      }
    }
  }
  for (std::size_t p = 0; p < paths().size(); ++p) {
    std::cout << "[ general m, " << simd::to_string(paths()[p]) << " ] max |theta - exact|: kernel "
              << kernel_abs[p] / kEps << " eps, so3::log_quat " << scalar_abs / kEps << " eps\n";
    // The same accuracy as the scalar log (its max, plus the rounding of the product).
    EXPECT_LE(kernel_abs[p], scalar_abs + 4 * kEps) << simd::to_string(paths()[p]);
  }
}

TEST(ResidualKernels, SignOfSampleAndOfReferenceIsIrrelevant) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(0.0, kPi);
  const Eigen::Quaterniond m_conj = axis_angle(1.0, random_axis(rng)).conjugate();
  Quats samples = regime_samples();
  for (int i = 0; i < 100; ++i) samples.push_back(axis_angle(uniform(rng), random_axis(rng)));
  const std::size_t n = samples.size();
  Quats negated(n);
  for (std::size_t i = 0; i < n; ++i) negated[i] = Eigen::Quaterniond(-samples[i].coeffs());
  const Eigen::Quaterniond neg_m(-m_conj.coeffs());
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    std::vector<double> a(n), b(n), c(n), ra(3 * n), rb(3 * n), rc(3 * n);
    residual_rotvecs(m_conj, samples.data(), n, ra.data(), a.data());
    residual_rotvecs(m_conj, negated.data(), n, rb.data(), b.data());
    residual_rotvecs(neg_m, samples.data(), n, rc.data(), c.data());
    // d -> -d is exact (every product and sum negates), and the kernel folds the sign.
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(a[i], b[i]) << i;
      ASSERT_EQ(a[i], c[i]) << i;
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(ra[3 * i + k], rb[3 * i + k]) << i;
        ASSERT_EQ(ra[3 * i + k], rc[3 * i + k]) << i;
      }
    }
  }
}

/// The AVX-512 refinement of the AVX2 path (8 lanes, simd::use_avx512())
/// runs the AVX2 block's operations: every sample's theta and e are bitwise
/// the 4-lane kernel's, at every n (full blocks of 8 and every padded tail)
/// and over every regime and a general reference; nothing outside [0, n) is
/// written; and both are within the 113-bit bounds on their own.
TEST(ResidualKernels, Avx512RefinementGivesTheAvx2ResultsBitwise) {
  if (!simd::avx512_available()) GTEST_SKIP() << "no AVX-512 F + DQ on this build/CPU";
  simd::ScopedPath avx2(simd::Path::avx2_fma);
  std::mt19937_64 rng(512);
  std::uniform_real_distribution<double> uniform(0.0, kPi);
  const Eigen::Quaterniond m = axis_angle(2.7, random_axis(rng));
  Quats all = regime_samples();
  for (int i = 0; i < 300; ++i) all.push_back(m * axis_angle(uniform(rng), random_axis(rng)));
  constexpr double kSentinel = -12345.0;
  for (const Eigen::Quaterniond& m_conj : {Eigen::Quaterniond::Identity(), m.conjugate()}) {
    for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{3}, std::size_t{7}, std::size_t{8}, std::size_t{9},
                          std::size_t{15}, std::size_t{16}, std::size_t{17}, all.size()}) {
      std::vector<double> angles[2], angles2[2], rotvecs[2];
      for (int wide = 0; wide < 2; ++wide) {
        simd::ScopedAvx512 avx512(wide == 1);
        ASSERT_EQ(simd::use_avx512(), wide == 1);
        angles[wide].assign(n + 8, kSentinel);
        angles2[wide].assign(n + 8, kSentinel);
        rotvecs[wide].assign(3 * n + 8, kSentinel);
        residual_angles(m_conj, all.data(), n, angles[wide].data() + 4);
        residual_rotvecs(m_conj, all.data(), n, rotvecs[wide].data() + 4, angles2[wide].data() + 4);
      }
      for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(angles[1][k], kSentinel);
        EXPECT_EQ(angles[1][n + 4 + k], kSentinel) << "n = " << n;
        EXPECT_EQ(angles2[1][n + 4 + k], kSentinel) << "n = " << n;
        EXPECT_EQ(rotvecs[1][3 * n + 4 + k], kSentinel) << "n = " << n;
      }
      for (std::size_t i = 0; i < n + 8; ++i) {
        ASSERT_EQ(angles[1][i], angles[0][i]) << "n = " << n << " i = " << i;
        ASSERT_EQ(angles2[1][i], angles2[0][i]) << "n = " << n << " i = " << i;
        ASSERT_EQ(std::signbit(angles2[1][i]), std::signbit(angles2[0][i])) << i;
      }
      for (std::size_t i = 0; i < 3 * n + 8; ++i) {
        ASSERT_EQ(rotvecs[1][i], rotvecs[0][i]) << "n = " << n << " i = " << i;
        ASSERT_EQ(std::signbit(rotvecs[1][i]), std::signbit(rotvecs[0][i])) << "n = " << n << " i = " << i;
      }
    }
  }
  const Quats regimes = regime_samples();
  for (int wide = 0; wide < 2; ++wide) {
    simd::ScopedAvx512 avx512(wide == 1);
    const Errors err = measure(Eigen::Quaterniond::Identity(), regimes);
    EXPECT_LE(err.angle, 2.5) << (wide ? "avx512" : "avx2");
    EXPECT_LE(err.rotvec, 3.0) << (wide ? "avx512" : "avx2");
  }
  // A NaN lane stays in its lane on 8 lanes too.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Quats with_nan(all.begin(), all.begin() + 16);
  with_nan[5] = Eigen::Quaterniond(nan, 0, 0, 0);
  with_nan[11] = Eigen::Quaterniond(0, 0, 0, 0);
  simd::ScopedAvx512 avx512(true);
  double theta[16], e[48];
  residual_rotvecs(Eigen::Quaterniond::Identity(), with_nan.data(), 16, e, theta);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(std::isnan(theta[i]), i == 5 || i == 11) << i;
}

/// Every n (the full blocks of 4 and the padded tail): sample i gets the
/// same result as alone, and nothing outside [0, n) is written.
TEST(ResidualKernels, EveryLengthAndTailGivesThePerSampleResult) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> uniform(0.0, kPi);
  const Eigen::Quaterniond m_conj = axis_angle(2.0, random_axis(rng)).conjugate();
  Quats all;
  for (int i = 0; i < 1000; ++i) all.push_back(axis_angle(uniform(rng), random_axis(rng)));
  constexpr double kSentinel = -12345.0;
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    std::vector<double> alone(all.size()), alone_vec(3 * all.size());
    for (std::size_t i = 0; i < all.size(); ++i) residual_rotvecs(m_conj, &all[i], 1, &alone_vec[3 * i], &alone[i]);
    residual_angles(m_conj, nullptr, 0, nullptr);
    residual_rotvecs(m_conj, nullptr, 0, nullptr, nullptr);
    EXPECT_EQ(residual_sums(m_conj, nullptr, 0, nullptr).angle_sq_sum, 0.0);
    for (std::size_t n : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 1000}) {
      // Outputs with 4 sentinels either side.
      std::vector<double> angles(n + 8, kSentinel), angles2(n + 8, kSentinel), rotvecs(3 * n + 8, kSentinel);
      residual_angles(m_conj, all.data(), n, angles.data() + 4);
      residual_rotvecs(m_conj, all.data(), n, rotvecs.data() + 4, angles2.data() + 4);
      for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(angles[k], kSentinel);
        EXPECT_EQ(angles[n + 4 + k], kSentinel) << "n = " << n;
        EXPECT_EQ(angles2[n + 4 + k], kSentinel) << "n = " << n;
        EXPECT_EQ(rotvecs[3 * n + 4 + k], kSentinel) << "n = " << n;
      }
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(angles[4 + i], alone[i]) << simd::to_string(path) << " n = " << n << " i = " << i;
        ASSERT_EQ(angles2[4 + i], alone[i]) << simd::to_string(path) << " n = " << n << " i = " << i;
        for (int c = 0; c < 3; ++c) ASSERT_EQ(rotvecs[4 + 3 * i + c], alone_vec[3 * i + c]) << "n = " << n;
      }
      // The per-sample result is itself right (position 0 of a block or a tail lane alike).
      for (std::size_t i = 0; i < n; ++i) {
        const Exact x = exact_residual(m_conj, all[i]);
        ASSERT_LE(static_cast<double>(fabsq(Q(angles[4 + i]) - x.theta)), 3 * ulp_of(x.theta) + 8 * kEps) << i;
      }
    }
  }
}

/// The array layout gives residual_rotvecs' values bitwise, on every path
/// (AVX-512 on and off) and every length, and writes nothing past n.
TEST(ResidualKernels, ArrayLayoutGivesTheInterleavedValuesBitwise) {
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> uniform(0.0, kPi);
  const Eigen::Quaterniond m_conj = axis_angle(1.1, random_axis(rng)).conjugate();
  Quats all = regime_samples();
  while (all.size() < 300) {
    const double angle = uniform(rng);
    all.push_back(axis_angle(angle, random_axis(rng)));
  }
  constexpr double kSentinel = -4321.0;
  for (const simd::Path path : paths()) {
    for (int wide = 0; wide < (path == simd::Path::avx2_fma && simd::avx512_available() ? 2 : 1); ++wide) {
      simd::ScopedPath scoped(path);
      simd::ScopedAvx512 avx512(wide == 1);
      for (std::size_t n : {0, 1, 3, 4, 5, 7, 8, 9, 15, 16, 17, 300}) {
        std::vector<double> rotvecs(3 * n), angles(n);
        residual_rotvecs(m_conj, all.data(), n, rotvecs.data(), angles.data());
        std::vector<double> soa[4];
        for (auto& v : soa) v.assign(n + 8, kSentinel);
        detail::residual_rotvecs_soa(m_conj, all.data(), n, soa[0].data(), soa[1].data(), soa[2].data(), soa[3].data());
        for (std::size_t i = 0; i < n; ++i) {
          for (int c = 0; c < 3; ++c) {
            ASSERT_EQ(soa[c][i], rotvecs[3 * i + c]) << simd::to_string(path) << wide << " n = " << n << " i = " << i;
            ASSERT_EQ(std::signbit(soa[c][i]), std::signbit(rotvecs[3 * i + c]));
          }
          ASSERT_EQ(soa[3][i], angles[i]) << simd::to_string(path) << wide << " n = " << n << " i = " << i;
        }
        for (const auto& v : soa) {
          for (std::size_t k = n; k < n + 8; ++k) ASSERT_EQ(v[k], kSentinel) << "n = " << n;
        }
      }
    }
  }
}

/// (theta/2) cot(theta/2) of the exact d (113 bits; 1 at |v| = 0).
Q exact_half_cot(const Eigen::Quaterniond& m_conj, const Eigen::Quaterniond& q) {
  const QQuat d = qmul(QQuat{m_conj.w(), m_conj.x(), m_conj.y(), m_conj.z()}, QQuat{q.w(), q.x(), q.y(), q.z()});
  const Q s = sqrtq(d.x * d.x + d.y * d.y + d.z * d.z);
  if (s == 0) return 1;
  return atan2q(s, fabsq(d.w)) * fabsq(d.w) / s;
}

/// The array layout's (theta/2) cot(theta/2): within a few ulps of the
/// exact value of the kernel's own d at every angle (1 at the identity, 0 at
/// pi), on every path and with AVX-512 on and off, bitwise the same on the
/// two vector widths; asking for it changes no other output, and nothing
/// past n is written.
TEST(ResidualKernels, HalfCotangentWithinFewUlpsOfTheExactValue) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> uniform(0.0, kPi);
  const Eigen::Quaterniond m = axis_angle(2.2, random_axis(rng));
  Quats all = regime_samples();
  const std::size_t regimes = all.size();
  for (int i = 0; i < 400; ++i) {
    const double angle = uniform(rng);
    all.push_back(m * axis_angle(angle, random_axis(rng)));
  }
  constexpr double kSentinel = -777.0;
  std::vector<double> vector_widths[2];
  for (const simd::Path path : paths()) {
    for (int wide = 0; wide < (path == simd::Path::avx2_fma && simd::avx512_available() ? 2 : 1); ++wide) {
      simd::ScopedPath scoped(path);
      simd::ScopedAvx512 avx512(wide == 1);
      const std::string what = std::string(simd::to_string(path)) + (wide ? " avx512" : "");
      for (const Eigen::Quaterniond& m_conj : {Eigen::Quaterniond::Identity(), m.conjugate()}) {
        const bool identity = m_conj.w() == 1;
        for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{5}, std::size_t{9}, all.size()}) {
          std::vector<double> plain[4], with[5];
          for (auto& v : plain) v.assign(n + 8, kSentinel);
          for (auto& v : with) v.assign(n + 8, kSentinel);
          detail::residual_rotvecs_soa(m_conj, all.data(), n, plain[0].data(), plain[1].data(), plain[2].data(),
                                       plain[3].data());
          detail::residual_rotvecs_soa(m_conj, all.data(), n, with[0].data(), with[1].data(), with[2].data(),
                                       with[3].data(), with[4].data());
          for (int c = 0; c < 4; ++c) {
            for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(with[c][i], plain[c][i]) << what << " i = " << i;
          }
          for (const auto& v : with) {
            for (std::size_t k = n; k < n + 8; ++k) ASSERT_EQ(v[k], kSentinel) << what << " n = " << n;
          }
          double worst = 0;
          for (std::size_t i = 0; i < n; ++i) {
            const Q exact = exact_half_cot(m_conj, all[i]);
            const double err = static_cast<double>(fabsq(Q(with[4][i]) - exact));
            if (identity || i >= regimes) {
              // Exact products (the identity) or well-scaled samples: a few ulps.
              const double bound = identity ? 4 * ulp_of(exact) : 4 * ulp_of(exact) + 8 * kEps;
              ASSERT_LE(err, bound) << what << " sample " << i << " exact " << static_cast<double>(exact);
              if (identity) worst = std::max(worst, err / ulp_of(exact));
            }
            ASSERT_GE(with[4][i], 0.0) << what << " sample " << i;
            ASSERT_LE(with[4][i], 1.0) << what << " sample " << i;
          }
          if (identity && n == all.size()) {
            std::cout << "[ half cotangent, " << what << " ] max error " << worst << " ulp over " << regimes
                      << " samples of every regime\n";
          }
          if (path == simd::Path::avx2_fma && !identity && n == all.size()) vector_widths[wide] = with[4];
        }
      }
    }
  }
  if (!vector_widths[1].empty()) {
    for (std::size_t i = 0; i < all.size(); ++i) ASSERT_EQ(vector_widths[1][i], vector_widths[0][i]) << i;
  }
  // The exact values: 1 at the identity, 0 at pi (w = +-0).
  const Quats ends = {Eigen::Quaterniond(1, 0, 0, 0), Eigen::Quaterniond(-1, 0, 0, 0), Eigen::Quaterniond(0, 1, 0, 0),
                      Eigen::Quaterniond(-0.0, 0, 0.6, 0.8)};
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    double ex[4], ey[4], ez[4], angles[4], half_cot[4];
    detail::residual_rotvecs_soa(Eigen::Quaterniond::Identity(), ends.data(), 4, ex, ey, ez, angles, half_cot);
    EXPECT_EQ(half_cot[0], 1.0) << simd::to_string(path);
    EXPECT_EQ(half_cot[1], 1.0) << simd::to_string(path);
    EXPECT_EQ(half_cot[2], 0.0) << simd::to_string(path);
    EXPECT_EQ(half_cot[3], 0.0) << simd::to_string(path);
  }
}

/// A NaN lane gives NaN in its own lane only; the zero quaternion gives NaN.
TEST(ResidualKernels, NanAndZeroSamplesGiveNanInTheirLaneOnly) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Quaterniond ok = axis_angle(0.5, Eigen::Vector3d(1, 2, 3));
  const Quats samples = {ok, Eigen::Quaterniond(nan, 0, 0, 0), ok, Eigen::Quaterniond(0, 0, 0, 0),
                         ok, Eigen::Quaterniond(1, nan, 0, 0)};
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    double angles[6], rotvecs[18];
    residual_rotvecs(Eigen::Quaterniond::Identity(), samples.data(), 6, rotvecs, angles);
    for (int i : {0, 2, 4}) EXPECT_NEAR(angles[i], 0.5, 4 * kEps) << simd::to_string(path);
    for (int i : {1, 3, 5}) {
      EXPECT_TRUE(std::isnan(angles[i])) << simd::to_string(path) << " sample " << i;
      EXPECT_TRUE(std::isnan(rotvecs[3 * i]) || std::isnan(rotvecs[3 * i + 1])) << simd::to_string(path) << " " << i;
    }
  }
}

/// The fused sums against the 113-bit sums of the exact residuals.
TEST(ResidualKernels, FusedSumsMatchTheExactSums) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Eigen::Quaterniond m = axis_angle(2.5, random_axis(rng));
  const Eigen::Quaterniond m_conj = m.conjugate();
  for (std::size_t n : {1, 3, 4, 5, 7, 8, 1001}) {
    Quats samples;
    std::vector<double> weights;
    for (std::size_t i = 0; i < n; ++i) {
      samples.push_back(m * axis_angle(kPi * uniform(rng), random_axis(rng)));
      weights.push_back(i % 5 == 2 ? 0.0 : 3 * uniform(rng));
    }
    Q sum[3] = {0, 0, 0}, sq = 0, wsum[3] = {0, 0, 0}, wsq = 0, abs_sum = 0;
    Q max_all = 0, max_weighted = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Exact x = exact_residual(m_conj, samples[i]);
      for (int c = 0; c < 3; ++c) {
        sum[c] += x.e[c];
        wsum[c] += weights[i] * x.e[c];
      }
      sq += x.theta * x.theta;
      wsq += weights[i] * x.theta * x.theta;
      abs_sum += 3 * x.theta;
      max_all = std::max(max_all, x.theta);
      if (weights[i] > 0) max_weighted = std::max(max_weighted, x.theta);
    }
    // Each term within ~16 eps (product and kernel), the sum's rounding n eps.
    const double tol = static_cast<double>(abs_sum) * (16 + n) * kEps;
    for (const simd::Path path : paths()) {
      simd::ScopedPath scoped(path);
      const detail::ResidualSums plain = residual_sums(m_conj, samples.data(), n, nullptr);
      const detail::ResidualSums weighted = residual_sums(m_conj, samples.data(), n, weights.data());
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(plain.rotvec_sum[c], static_cast<double>(sum[c]), tol) << simd::to_string(path) << " n=" << n;
        EXPECT_NEAR(weighted.rotvec_sum[c], static_cast<double>(wsum[c]), 3 * tol) << simd::to_string(path);
      }
      EXPECT_NEAR(plain.angle_sq_sum, static_cast<double>(sq), kPi * tol);
      EXPECT_NEAR(weighted.angle_sq_sum, static_cast<double>(wsq), 3 * kPi * tol);
      EXPECT_NEAR(plain.max_angle, static_cast<double>(max_all), 16 * kEps);
      EXPECT_NEAR(weighted.max_angle, static_cast<double>(max_weighted), 16 * kEps);
    }
  }
}

}  // namespace
}  // namespace rotkit::test
