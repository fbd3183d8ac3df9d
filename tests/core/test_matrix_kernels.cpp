// core's batched matrix -> quaternion kernel (rotkit/core/detail/matrix_kernels.h)
// on both dispatch paths (the baseline, and AVX2 + FMA where this build and
// CPU have it), against 113-bit references:
//   - the quaternion of the rotation vector the matrix was made from
//     (ref_quat; the matrix is Rodrigues' in __float128, rounded to double),
//     beside today's scalar so3::quat_from_matrix on the same matrices;
//   - the exact q / |q| of the double entries (Shepperd's c = 4 q_p q for the
//     pivot p, in __float128), which also covers non-rotations (huge entries
//     after the documented rescaling, subnormal perturbations);
//   - the determinant and Gram matrix in __float128 for the status bits.
// Regimes: random rotations, angles near 0 and near pi, each of the four
// pivots and the ties between them (half turns about diagonals, 2 pi / 3
// turns about (+-1, +-1, +-1) where all four decisions tie), entries near the
// rescaling threshold 2^340 and the largest doubles, subnormal entries,
// NaN/Inf, both layouts, both signs, every tail length.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "float128_reference.h"
#include "rotkit/core/detail/matrix_kernels.h"
#include "rotkit/core/detail/simd_dispatch.h"
#include "rotkit/core/random.h"
#include "rotkit/core/so3.h"

namespace rotkit::test {
namespace matrix_kernels_test {  // named: the core tests build as one unit

using detail::GramTolerance;
using detail::MatrixLayout;
using detail::QuatSign;
using detail::quats_from_matrices;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kPi = 3.14159265358979323846;

std::vector<simd::Path> paths() { return simd::available_paths(); }

struct Sample {
  Eigen::Matrix3d r;
  QQuat truth;  // quaternion of the rotation r was rounded from (w = 0 truth for non-rotations)
  bool rotation;
  std::string where;
};

Eigen::Vector3d axis(double x, double y, double z) { return Eigen::Vector3d(x, y, z).normalized(); }

/// Rotations over every regime, each rounded from its 113-bit Rodrigues matrix.
std::vector<Sample> rotation_samples() {
  std::vector<Sample> out;
  const auto add = [&](const Eigen::Vector3d& w, const std::string& where) {
    out.push_back({to_t<double>(ref_matrix(w)), ref_quat(w), true, where});
  };
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, kPi);
  for (int i = 0; i < 1500; ++i) {
    const Eigen::Vector3d n = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    add(n * u(rng), "random " + std::to_string(i));
  }
  std::vector<Eigen::Vector3d> axes = {axis(1, 0, 0), axis(0, 1, 0), axis(0, 0, 1), axis(1, 1, 0), axis(1, 0, 1),
                                       axis(0, 1, 1), axis(1, -1, 0), axis(1, 1, 1), axis(-1, 1, 1), axis(1, -1, 1),
                                       axis(1, 1, -1)};
  for (int k = 0; k < 8; ++k) axes.push_back(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
  const double below_pi = std::nextafter(kPi, 0.0);
  for (std::size_t a = 0; a < axes.size(); ++a) {
    for (double t : {0.0, 1e-300, 1e-200, 1e-20, 1e-12, 1e-8, 1e-4, 0.1, 1.0, 2.0, 2 * kPi / 3, kPi / 2,
                     kPi - 1e-4, kPi - 1e-8, kPi - 1e-12, kPi - 1e-15, below_pi}) {
      add(axes[a] * t, "axis " + std::to_string(a) + " angle " + std::to_string(t));
    }
  }
  // Exact ties of the pivot decisions (R00, R11, R22, trace): signed
  // permutation matrices (2 pi / 3 turns about (+-1, +-1, +-1): all four tie
  // at 0) and exact half turns (two diagonal entries tie).
  const int perms[2][3] = {{1, 2, 0}, {2, 0, 1}};
  for (const auto& p : perms) {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
      for (int i = 0; i < 3; ++i) r(i, p[i]) = (signs >> i) & 1 ? -1.0 : 1.0;
      if (r.determinant() < 0) r.col(0) = -r.col(0);
      if (r.determinant() > 0 && std::abs((r * r.transpose() - Eigen::Matrix3d::Identity()).maxCoeff()) == 0) {
        const Eigen::Quaterniond q(r);  // exact here: entries 0 and +-1, components +-1/2
        out.push_back({r, QQuat{q.w(), q.x(), q.y(), q.z()}, true, "signed permutation"});
      }
    }
  }
  for (const Eigen::Vector3d& diagonal : {Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, 1, -1),
                                          Eigen::Vector3d(-1, -1, 1), Eigen::Vector3d(1, 1, 1)}) {
    const Eigen::Matrix3d r = diagonal.asDiagonal();
    const Eigen::Quaterniond q(r);
    out.push_back({r, QQuat{q.w(), std::abs(q.x()), std::abs(q.y()), std::abs(q.z())}, true, "diagonal"});
  }
  Eigen::Matrix3d half_xy;  // pi about (1, 1, 0) / sqrt 2: R00 = R11 = 0 tie, R22 = -1
  half_xy << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  out.push_back({half_xy, QQuat{0, Q(1) / sqrtq(2), Q(1) / sqrtq(2), 0}, true, "half turn about (1, 1, 0)"});
  return out;
}

/// |R|_F in 113 bits (no overflow).
double frobenius(const Eigen::Matrix3d& r) {
  Q sum = 0;
  for (int k = 0; k < 9; ++k) sum += Q(r.data()[k]) * r.data()[k];
  return static_cast<double>(sqrtq(sum));
}

/// The pivot of the first maximum of (R00, R11, R22, trace) in double, as
/// scipy takes it: 0, 1, 2 for x, y, z, 3 for w.
int scipy_pivot(const Eigen::Matrix3d& r) {
  const double decision[4] = {r(0, 0), r(1, 1), r(2, 2), (r(0, 0) + r(1, 1)) + r(2, 2)};
  int p = 0;
  for (int k = 1; k < 4; ++k) {
    if (decision[k] > decision[p]) p = k;
  }
  return p;
}

/// q / |q| of Shepperd's branch `pivot` on the exact entries (113 bits), as (x, y, z, w).
std::array<Q, 4> exact_branch(const Eigen::Matrix3d& rd, int pivot) {
  Q r[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = rd(i, j);
  Q c[4];  // x, y, z, w
  if (pivot == 3) {
    c[3] = 1 + r[0][0] + r[1][1] + r[2][2];
    c[0] = r[2][1] - r[1][2];
    c[1] = r[0][2] - r[2][0];
    c[2] = r[1][0] - r[0][1];
  } else {
    const int i = pivot, j = (i + 1) % 3, k = (j + 1) % 3;
    c[i] = 1 + r[i][i] - r[j][j] - r[k][k];
    c[j] = r[i][j] + r[j][i];
    c[k] = r[i][k] + r[k][i];
    c[3] = r[k][j] - r[j][k];
  }
  const Q n = sqrtq(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
  return {c[0] / n, c[1] / n, c[2] / n, c[3] / n};
}

/// Largest |a_k - s b_k| over the components, s = +-1 aligning the signs.
double component_error(const double* q_xyzw, const std::array<Q, 4>& ref) {
  Q plus = 0, minus = 0;
  for (int k = 0; k < 4; ++k) {
    plus = fmaxq(plus, fabsq(Q(q_xyzw[k]) - ref[k]));
    minus = fmaxq(minus, fabsq(Q(q_xyzw[k]) + ref[k]));
  }
  return static_cast<double>(fminq(plus, minus));
}

std::vector<double> run(const std::vector<Eigen::Matrix3d>& ms, QuatSign sign) {
  std::vector<double> q(4 * ms.size());
  quats_from_matrices(ms.empty() ? nullptr : ms[0].data(), ms.size(), MatrixLayout::column_major, sign, q.data());
  return q;
}

TEST(MatrixKernels, RotationsAgainstFloat128OnBothPaths) {
  const std::vector<Sample> samples = rotation_samples();
  std::vector<Eigen::Matrix3d> ms;
  for (const Sample& s : samples) ms.push_back(s.r);
  // Today's scalar code on the same matrices, for the printed comparison.
  double scalar_worst = 0;
  for (const Sample& s : samples) {
    const Eigen::Quaterniond q = so3::quat_from_matrix(s.r);
    scalar_worst = std::max(scalar_worst, component_error(q.coeffs().data(), {s.truth.x, s.truth.y, s.truth.z, s.truth.w}));
  }
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    for (const QuatSign sign : {QuatSign::w_nonnegative, QuatSign::pivot_positive}) {
      const std::vector<double> q = run(ms, sign);
      double worst_truth = 0, worst_exact = 0, worst_norm = 0;
      for (std::size_t i = 0; i < samples.size(); ++i) {
        const Sample& s = samples[i];
        const double* qi = &q[4 * i];
        worst_truth = std::max(worst_truth, component_error(qi, {s.truth.x, s.truth.y, s.truth.z, s.truth.w}));
        worst_exact = std::max(worst_exact, component_error(qi, exact_branch(s.r, scipy_pivot(s.r))));
        const Q norm = sqrtq(Q(qi[0]) * qi[0] + Q(qi[1]) * qi[1] + Q(qi[2]) * qi[2] + Q(qi[3]) * qi[3]);
        worst_norm = std::max(worst_norm, static_cast<double>(fabsq(norm - 1)));
        if (sign == QuatSign::w_nonnegative) {
          EXPECT_FALSE(qi[3] < 0) << s.where;
        } else {
          EXPECT_GT(qi[scipy_pivot(s.r)], 0) << s.where;  // scipy's sign: the pivot component positive
        }
      }
      std::printf("%s %s: worst |q - q_true| %.2f eps (scalar so3::quat_from_matrix %.2f eps), |q - exact q(R)| "
                  "%.2f eps, ||q| - 1| %.2f eps\n",
                  simd::to_string(path), sign == QuatSign::w_nonnegative ? "w >= 0" : "pivot > 0",
                  worst_truth / kEps, scalar_worst / kEps, worst_exact / kEps, worst_norm / kEps);
      // The matrix's own rounding (half an ulp per entry) is in worst_truth.
      EXPECT_LE(worst_truth, 2.0 * kEps);
      EXPECT_LE(worst_truth, std::max(scalar_worst, 1.5 * kEps));
      EXPECT_LE(worst_exact, 1.5 * kEps);
      EXPECT_LE(worst_norm, 1.5 * kEps);
    }
  }
}

TEST(MatrixKernels, LayoutsAndScipyTieSigns) {
  // Row-major storage of R is column-major storage of R^T: the same buffer
  // read both ways gives q(R) and q(R^T) = conj(q(R)) (up to sign).
  std::mt19937_64 rng(5);
  std::vector<Eigen::Matrix3d> ms;
  for (int i = 0; i < 37; ++i) ms.push_back(Eigen::Matrix3d(uniform_rotation<double>(rng)));
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    std::vector<double> col(4 * ms.size()), row(4 * ms.size());
    quats_from_matrices(ms[0].data(), ms.size(), MatrixLayout::column_major, QuatSign::w_nonnegative, col.data());
    quats_from_matrices(ms[0].data(), ms.size(), MatrixLayout::row_major, QuatSign::w_nonnegative, row.data());
    for (std::size_t i = 0; i < ms.size(); ++i) {
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(row[4 * i + k], -col[4 * i + k], 2 * kEps);
      EXPECT_NEAR(row[4 * i + 3], col[4 * i + 3], 2 * kEps);
    }
  }
  // scipy's first-maximum rule on exact ties (the expected values are scipy
  // 1.10's from_matrix): 2 pi / 3 turns about (+-1, +-1, +-1) are signed
  // permutations whose four decisions all tie at 0, so the x branch is taken
  // and x > 0, whatever the sign of w: about (1, 1, 1) scipy gives
  // (x, y, z, w) = (0.5, 0.5, 0.5, 0.5), about (-1, 1, 1) (0.5, -0.5, -0.5, -0.5).
  Eigen::Matrix3d p1, p2;
  p1 << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  p2 << 0, -1, 0, 0, 0, 1, -1, 0, 0;
  const Eigen::Matrix3d half_xy = (Eigen::Matrix3d() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    const std::vector<double> q = run({p1, p2, half_xy}, QuatSign::pivot_positive);
    EXPECT_EQ(std::vector<double>(q.begin(), q.begin() + 4), (std::vector<double>{0.5, 0.5, 0.5, 0.5}));
    EXPECT_EQ(std::vector<double>(q.begin() + 4, q.begin() + 8), (std::vector<double>{0.5, -0.5, -0.5, -0.5}));
    const std::vector<double> folded = run({p2}, QuatSign::w_nonnegative);
    EXPECT_EQ(folded, (std::vector<double>{-0.5, 0.5, 0.5, 0.5}));
    // pi about (1, 1, 0): R00 = R11 = 0 tie, x first: (1/sqrt2, 1/sqrt2, 0, 0), x > 0.
    EXPECT_NEAR(q[8], std::sqrt(0.5), kEps);
    EXPECT_NEAR(q[9], std::sqrt(0.5), kEps);
    EXPECT_EQ(q[10], 0.0);
    EXPECT_EQ(q[11], 0.0);
  }
}

TEST(MatrixKernels, HugeSubnormalAndNonFiniteEntries) {
  std::mt19937_64 rng(9);
  const double big = std::numeric_limits<double>::max();
  const double tiny = std::numeric_limits<double>::denorm_min();
  std::vector<Eigen::Matrix3d> ms;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Matrix3d r(uniform_rotation<double>(rng));
    // |R|_F = 2^340 is the rescaling threshold: sqrt(3) |R_ij|_max-scaled rotations on both sides of it.
    const double at_threshold = 0x1p340 / std::sqrt(3.0);
    for (double s : {at_threshold * (1 - 1e-15), at_threshold, at_threshold * (1 + 1e-15), 0x1p340, 0x1p341, 1e300,
                     big / 2, big}) {
      ms.push_back(r * s);
    }
    Eigen::Matrix3d m = r;
    m(0, 0) = big;  // one huge entry, the others of order 1
    ms.push_back(m);
    m = r;
    m(i % 3, (i + 1) % 3) += tiny;  // a subnormal perturbation: no visible change
    ms.push_back(m);
    ms.push_back(r * 1e-310);  // subnormal entries: d = 1 + ... still >= 1
  }
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    const std::vector<double> q = run(ms, QuatSign::pivot_positive);
    double worst = 0;
    for (std::size_t i = 0; i < ms.size(); ++i) {
      const double largest = ms[i].cwiseAbs().maxCoeff();
      // Documented: for |R|_F above 2^340 the quaternion of R * 2^-e, 2^e <= largest.
      const Eigen::Matrix3d used = frobenius(ms[i]) > 0x1p340 ? Eigen::Matrix3d(ms[i] * std::ldexp(1.0, -std::ilogb(largest))) : ms[i];
      for (int k = 0; k < 4; ++k) ASSERT_TRUE(std::isfinite(q[4 * i + k])) << i;
      worst = std::max(worst, component_error(&q[4 * i], exact_branch(used, scipy_pivot(used))));
      EXPECT_GT(q[4 * i + scipy_pivot(used)], 0) << i;
    }
    std::printf("%s: huge/subnormal entries, worst |q - exact| %.2f eps\n", simd::to_string(path), worst / kEps);
    EXPECT_LE(worst, 2.0 * kEps);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Matrix3d> bad;
  for (double v : {nan, inf, -inf}) {
    for (int k = 0; k < 9; k += 4) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
      m.data()[k] = v;
      bad.push_back(m);
      m.data()[(k + 1) % 9] = v;
      bad.push_back(m);
    }
  }
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    const std::vector<double> q = run(bad, QuatSign::w_nonnegative);
    for (double c : q) EXPECT_TRUE(std::isnan(c));
  }
}

/// Status bits from a 113-bit determinant and Gram matrix.
std::uint8_t exact_status(const Eigen::Matrix3d& rd, const GramTolerance& tol) {
  Q r[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = rd(i, j);
  const Q det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
  bool orthogonal = true;
  for (int a = 0; a < 3; ++a) {
    for (int b = a; b < 3; ++b) {
      const Q g = r[a][0] * r[b][0] + r[a][1] * r[b][1] + r[a][2] * r[b][2] - (a == b ? 1 : 0);
      orthogonal = orthogonal && fabsq(g) <= (a == b ? tol.diagonal : tol.off_diagonal);
    }
  }
  return static_cast<std::uint8_t>((orthogonal ? 0 : detail::kNotOrthogonal) |
                                   (det <= 0 ? detail::kNonPositiveDeterminant : 0));
}

TEST(MatrixKernels, StatusBitsAndFirstFlaggedIndex) {
  const GramTolerance tol{1e-6, 1e-9};
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  std::vector<Eigen::Matrix3d> ms;
  for (int i = 0; i < 40; ++i) {
    const Eigen::Matrix3d r(uniform_rotation<double>(rng));
    ms.push_back(r);
    ms.push_back(r * (1 + 1e-7));    // G_aa - 1 = 2e-7: within the diagonal tolerance
    ms.push_back(r * (1 + 1e-5));    // 2e-5: not
    Eigen::Matrix3d skew = r;
    skew.row(1) += 1e-8 * r.row(0);  // G_01 = 1e-8: above the off-diagonal tolerance
    ms.push_back(skew);
    skew = r;
    skew.row(2) += 1e-11 * r.row(1);  // 1e-11: within
    ms.push_back(skew);
    Eigen::Matrix3d reflection = r;
    reflection.col(i % 3) *= -1;       // det -1, orthogonal
    ms.push_back(reflection);
    ms.push_back(r * (1 + 0.1 * g(rng)));
  }
  ms.push_back(Eigen::Matrix3d::Zero());  // det 0, not orthogonal
  ms.push_back(Eigen::Matrix3d::Identity() * 1e300);  // huge: not orthogonal, det > 0 after rescaling
  ms.push_back(-Eigen::Matrix3d::Identity() * 1e300);  // huge, det < 0
  for (const simd::Path path : paths()) {
    simd::ScopedPath scoped(path);
    for (std::size_t start : {std::size_t{0}, std::size_t{5}}) {
      std::vector<double> q(4 * ms.size());
      std::vector<std::uint8_t> status(ms.size(), 0xFF);
      const std::size_t n = ms.size() - start;
      const std::size_t first = quats_from_matrices(ms[start].data(), n, MatrixLayout::column_major,
                                                    QuatSign::w_nonnegative, q.data(), &tol, status.data());
      std::size_t want_first = n;
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Matrix3d& m = ms[start + i];
        const bool huge = frobenius(m) > 0x1p340;
        const std::uint8_t want = huge ? static_cast<std::uint8_t>(detail::kNotOrthogonal |
                                                                   (m(0, 0) < 0 ? detail::kNonPositiveDeterminant : 0))
                                       : exact_status(m, tol);
        EXPECT_EQ(int(status[i]), int(want)) << "matrix " << start + i << " on " << simd::to_string(path);
        if (want != 0 && want_first == n) want_first = i;
      }
      EXPECT_EQ(first, want_first);
    }
    // No flags: returns n; every tail length gives each matrix the result it has alone.
    std::vector<Eigen::Matrix3d> good;
    for (int i = 0; i < 11; ++i) good.push_back(Eigen::Matrix3d(uniform_rotation<double>(rng)));
    const std::vector<double> all = run(good, QuatSign::pivot_positive);
    for (std::size_t len = 0; len <= good.size(); ++len) {
      std::vector<double> q(4 * len + 1, -7.0);
      std::vector<std::uint8_t> status(len + 1, 0xEE);
      const std::size_t first = quats_from_matrices(len ? good[0].data() : nullptr, len, MatrixLayout::column_major,
                                                    QuatSign::pivot_positive, q.data(), &tol, status.data());
      EXPECT_EQ(first, len);
      for (std::size_t i = 0; i < 4 * len; ++i) EXPECT_EQ(q[i], all[i]);
      EXPECT_EQ(q[4 * len], -7.0) << "wrote past the end, n = " << len;
      EXPECT_EQ(status[len], 0xEE) << "wrote past the end, n = " << len;
      for (std::size_t i = 0; i < len; ++i) EXPECT_EQ(status[i], 0);
    }
  }
}

TEST(MatrixKernels, PathsAgree) {
  if (!simd::avx2_fma_available()) GTEST_SKIP() << "no AVX2 + FMA path on this build/CPU";
  std::vector<Eigen::Matrix3d> ms;
  for (const Sample& s : rotation_samples()) ms.push_back(s.r);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  for (int i = 0; i < 200; ++i) {
    Eigen::Matrix3d m;
    for (int k = 0; k < 9; ++k) m.data()[k] = g(rng);  // general matrices: any branch, any norm
    ms.push_back(m);
  }
  std::vector<double> scalar, vector;
  {
    simd::ScopedPath scoped(simd::Path::scalar);
    scalar = run(ms, QuatSign::pivot_positive);
  }
  {
    simd::ScopedPath scoped(simd::Path::avx2_fma);
    vector = run(ms, QuatSign::pivot_positive);
  }
  // FMA contraction of |c|^2 only: a relative ulp or two on the scale.
  for (std::size_t i = 0; i < scalar.size(); ++i) EXPECT_NEAR(scalar[i], vector[i], 2 * kEps) << i / 4;
}

}  // namespace matrix_kernels_test
}  // namespace rotkit::test
