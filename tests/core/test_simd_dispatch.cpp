// core's SIMD dispatch helper (rotkit/core/detail/simd_dispatch.h): the path
// follows the CPU and the forcing switches, and a dispatched kernel computes
// the same on both paths. The module kernels are compared in
// simd/test_kernels_agree.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "rotkit/core/detail/simd_dispatch.h"

namespace rotkit::test {
namespace {

using simd::Path;

// sum a_i b_i, dispatched: on the AVX2 + FMA path the products may be fused.
double dispatched_dot(const std::vector<double>& a, const std::vector<double>& b) {
  return simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
    double sum = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sum += a[i] * b[i];
    return sum;
  });
}

TEST(SimdDispatch, ForcingSelectsTheScalarPathAndScopesRestore) {
  const bool before = simd::scalar_forced();
  {
    simd::ScopedPath scalar(Path::scalar);
    EXPECT_TRUE(simd::scalar_forced());
    EXPECT_EQ(simd::active_path(), Path::scalar);
    EXPECT_FALSE(simd::use_avx2_fma());
    {
      simd::ScopedPath vector(Path::avx2_fma);
      EXPECT_FALSE(simd::scalar_forced());
      // The vector path only where it exists: never selected without the CPU feature.
      EXPECT_EQ(simd::active_path(), simd::avx2_fma_available() ? Path::avx2_fma : Path::scalar);
    }
    EXPECT_EQ(simd::active_path(), Path::scalar);
  }
  EXPECT_EQ(simd::scalar_forced(), before);
}

TEST(SimdDispatch, CompiledOnlyWhereTheTargetHasIt) {
#if !defined(__x86_64__)
  EXPECT_EQ(ROTKIT_SIMD_HAVE_AVX2_FMA, 0);
  EXPECT_FALSE(simd::avx2_fma_available());
#else
  if (ROTKIT_SIMD_HAVE_AVX2_FMA) {
    EXPECT_EQ(simd::avx2_fma_available(), __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"));
  }
#endif
  EXPECT_STREQ(simd::to_string(Path::scalar), "scalar");
  EXPECT_STREQ(simd::to_string(Path::avx2_fma), "avx2+fma");
}

TEST(SimdDispatch, EnvironmentVariableForcesScalar) {
  // The variable is read once per process (at the first dispatch); its
  // parsing is checked directly.
  const char* saved = std::getenv("ROTKIT_FORCE_SCALAR");
  const std::string saved_value = saved ? saved : "";
  ::setenv("ROTKIT_FORCE_SCALAR", "1", 1);
  EXPECT_TRUE(simd::detail::environment_forces_scalar());
  ::setenv("ROTKIT_FORCE_SCALAR", "0", 1);
  EXPECT_FALSE(simd::detail::environment_forces_scalar());
  ::setenv("ROTKIT_FORCE_SCALAR", "", 1);
  EXPECT_FALSE(simd::detail::environment_forces_scalar());
  ::unsetenv("ROTKIT_FORCE_SCALAR");
  EXPECT_FALSE(simd::detail::environment_forces_scalar());
  if (saved) ::setenv("ROTKIT_FORCE_SCALAR", saved_value.c_str(), 1);
}

TEST(SimdDispatch, DispatchedKernelAgreesOnBothPathsToRounding) {
  std::vector<double> a, b;
  double exact = 0;  // integers: every partial sum is exact on both paths
  for (int i = 0; i < 257; ++i) {
    a.push_back(i % 17 - 8);
    b.push_back(i % 5 + 1);
    exact += a.back() * b.back();
  }
  double scalar = 0, vector = 0;
  {
    simd::ScopedPath path(Path::scalar);
    scalar = dispatched_dot(a, b);
  }
  {
    simd::ScopedPath path(Path::avx2_fma);
    vector = dispatched_dot(a, b);
  }
  EXPECT_EQ(scalar, exact);
  EXPECT_EQ(vector, exact);
  // Non-integers: the fused products round differently, by a few ulps of the sum.
  double magnitude = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = std::sin(0.37 * static_cast<double>(i));
    b[i] = std::cos(1.3 * static_cast<double>(i));
    magnitude += std::abs(a[i] * b[i]);
  }
  {
    simd::ScopedPath path(Path::scalar);
    scalar = dispatched_dot(a, b);
  }
  {
    simd::ScopedPath path(Path::avx2_fma);
    vector = dispatched_dot(a, b);
  }
  EXPECT_NEAR(scalar, vector, 1e-15 * magnitude * static_cast<double>(a.size()));
}

/// The AVX-512 refinement runs only on the AVX2 path of a CPU that has it,
/// and its scope restores the state it found.
TEST(SimdDispatch, Avx512RefinementOnlyOnTheAvx2PathAndScopesRestore) {
  const bool before = simd::avx512_disabled();
  {
    simd::ScopedPath scalar(simd::Path::scalar);
    simd::ScopedAvx512 on(true);
    EXPECT_FALSE(simd::use_avx512());  // forced scalar wins
  }
  {
    simd::ScopedAvx512 off(false);
    EXPECT_FALSE(simd::use_avx512());
    {
      simd::ScopedAvx512 on(true);
      EXPECT_EQ(simd::use_avx512(), simd::avx512_available() && simd::use_avx2_fma());
    }
    EXPECT_TRUE(simd::avx512_disabled());
  }
  EXPECT_EQ(simd::avx512_disabled(), before);
  if (!simd::avx2_fma_available()) {
    EXPECT_FALSE(simd::avx512_available());
  }
}

}  // namespace
}  // namespace rotkit::test
