// The one run-time dispatch of rotkit's hot loops to an AVX2 + FMA build of
// the same code, with the baseline build ("scalar": what the compiler emits
// for the target without run-time-selected instructions) as the fallback.
//
// Compile time: the AVX2 + FMA variant exists only on x86-64 with GCC or
// Clang (function target attributes, __builtin_cpu_supports). Everywhere
// else (aarch64, MSVC, ROTKIT_SIMD_DISABLE defined) only the baseline is
// compiled and no x86 builtin is named.
// Run time: the AVX2 + FMA variant runs when the CPU has both features and
// the scalar path is not forced. ROTKIT_FORCE_SCALAR=1 in the environment
// (read once, at the first dispatch) or force_scalar(true) force it; tests
// use this to compare the two paths, which differ only by rounding (FMA
// contraction of a * b + c). A kernel may refine the AVX2 + FMA path with
// AVX-512 (use_avx512(): the CPU has AVX-512 F + DQ and neither
// ROTKIT_DISABLE_AVX512=1 nor disable_avx512(true) turned it off); such a
// refinement must give bitwise the AVX2 results, so the paths stay two.
//
// Usage: a kernel is written once as an always-inline body, and one wrapper
// per variant compiles it for that variant's target:
//
//   ROTKIT_SIMD_INLINE void body(...) { ... }
//   ROTKIT_SIMD_TARGET_AVX2_FMA void body_avx2_fma(...) { body(...); }
//   void kernel(...) {
//     if (rotkit::simd::use_avx2_fma()) return body_avx2_fma(...);  // false where not compiled
//     body(...);
//   }
//
// or, with the body as a lambda (the attribute makes it inline into each
// variant, so it is compiled for that variant's target):
//
//   return rotkit::simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE { ... });
//
// An implementation detail of rotkit's modules (detail/), not part of the API.
#pragma once

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <vector>

#if !defined(ROTKIT_SIMD_DISABLE) && defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
/// 1 where the AVX2 + FMA variant is compiled (x86-64, GCC or Clang).
#define ROTKIT_SIMD_HAVE_AVX2_FMA 1
#define ROTKIT_SIMD_TARGET_AVX2_FMA __attribute__((target("avx2,fma")))
/// A refinement of the AVX2 + FMA path for the few kernels that have one:
/// the same operations on 8 lanes with AVX-512 F + DQ, bitwise the same
/// results (use_avx512(); compiled wherever the AVX2 + FMA path is).
#define ROTKIT_SIMD_TARGET_AVX512 __attribute__((target("avx512f,avx512dq,avx2,fma")))
#else
#define ROTKIT_SIMD_HAVE_AVX2_FMA 0
#define ROTKIT_SIMD_TARGET_AVX2_FMA
#define ROTKIT_SIMD_TARGET_AVX512
#endif

#if defined(__GNUC__) || defined(__clang__)
/// A kernel body inlined into each variant's wrapper (a call would run the
/// body with the baseline target, and its accumulators would live in memory).
#define ROTKIT_SIMD_INLINE __attribute__((always_inline)) inline
#define ROTKIT_SIMD_LAMBDA_INLINE __attribute__((always_inline))
#else
#define ROTKIT_SIMD_INLINE inline
#define ROTKIT_SIMD_LAMBDA_INLINE
#endif

namespace rotkit {
namespace simd {

/// The instruction sets a kernel can run with.
enum class Path { scalar, avx2_fma };

namespace detail {
/// -1: not decided yet; otherwise 1 when forced to the scalar path.
inline std::atomic<int>& forced_scalar_state() {
  static std::atomic<int> state{-1};
  return state;
}

inline bool environment_forces_scalar() {
  const char* value = std::getenv("ROTKIT_FORCE_SCALAR");
  return value != nullptr && *value != '\0' && std::strcmp(value, "0") != 0;
}

/// -1: not decided yet; otherwise 1 when the AVX-512 refinement is disabled.
inline std::atomic<int>& avx512_disabled_state() {
  static std::atomic<int> state{-1};
  return state;
}

inline bool environment_disables_avx512() {
  const char* value = std::getenv("ROTKIT_DISABLE_AVX512");
  return value != nullptr && *value != '\0' && std::strcmp(value, "0") != 0;
}

inline bool cpu_has_avx512() {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  static const bool supported = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  return supported;
#else
  return false;
#endif
}

inline bool cpu_has_avx2_fma() {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  static const bool supported = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return supported;
#else
  return false;
#endif
}
}  // namespace detail

/// True when this build has the AVX2 + FMA variant and this CPU can run it.
inline bool avx2_fma_available() { return detail::cpu_has_avx2_fma(); }

/// Every path this build and CPU can run: the scalar baseline, then AVX2 +
/// FMA where it exists (what a test of a dispatched kernel loops over).
inline std::vector<Path> available_paths() {
  std::vector<Path> paths{Path::scalar};
  if (avx2_fma_available()) paths.push_back(Path::avx2_fma);
  return paths;
}

/// Forces (true) or releases (false) the scalar path for every later
/// dispatch in the process, whatever ROTKIT_FORCE_SCALAR says.
inline void force_scalar(bool forced) { detail::forced_scalar_state().store(forced ? 1 : 0); }

/// Whether the scalar path is forced (ROTKIT_FORCE_SCALAR, or force_scalar).
inline bool scalar_forced() {
  int state = detail::forced_scalar_state().load(std::memory_order_relaxed);
  if (state < 0) {
    int expected = -1;
    const int from_environment = detail::environment_forces_scalar() ? 1 : 0;
    detail::forced_scalar_state().compare_exchange_strong(expected, from_environment);
    state = detail::forced_scalar_state().load();
  }
  return state == 1;
}

/// The path the next dispatched kernel takes.
inline Path active_path() { return avx2_fma_available() && !scalar_forced() ? Path::avx2_fma : Path::scalar; }
inline bool use_avx2_fma() { return active_path() == Path::avx2_fma; }

/// True when the AVX2 + FMA path may use its AVX-512 refinement: this CPU
/// has AVX-512 F + DQ (and AVX2 + FMA) and the refinement is not disabled
/// (ROTKIT_DISABLE_AVX512=1, read once, or disable_avx512(true); tests use
/// this to run the 4-lane AVX2 kernels on a CPU that has AVX-512).
inline bool avx512_available() { return avx2_fma_available() && detail::cpu_has_avx512(); }
inline void disable_avx512(bool disabled) { detail::avx512_disabled_state().store(disabled ? 1 : 0); }
inline bool avx512_disabled() {
  int state = detail::avx512_disabled_state().load(std::memory_order_relaxed);
  if (state < 0) {
    int expected = -1;
    const int from_environment = detail::environment_disables_avx512() ? 1 : 0;
    detail::avx512_disabled_state().compare_exchange_strong(expected, from_environment);
    state = detail::avx512_disabled_state().load();
  }
  return state == 1;
}
/// The next dispatched kernel with an AVX-512 refinement runs it.
inline bool use_avx512() { return use_avx2_fma() && detail::cpu_has_avx512() && !avx512_disabled(); }

/// Restores the AVX-512 state it found (for tests that switch it).
class ScopedAvx512 {
 public:
  explicit ScopedAvx512(bool enabled) : previous_(avx512_disabled()) { disable_avx512(!enabled); }
  ~ScopedAvx512() { disable_avx512(previous_); }
  ScopedAvx512(const ScopedAvx512&) = delete;
  ScopedAvx512& operator=(const ScopedAvx512&) = delete;

 private:
  bool previous_;
};

inline const char* to_string(Path path) { return path == Path::avx2_fma ? "avx2+fma" : "scalar"; }

/// Restores the forced state it found (for tests that switch paths).
class ScopedPath {
 public:
  explicit ScopedPath(Path path) : previous_(scalar_forced()) { force_scalar(path == Path::scalar); }
  ~ScopedPath() { force_scalar(previous_); }
  ScopedPath(const ScopedPath&) = delete;
  ScopedPath& operator=(const ScopedPath&) = delete;

 private:
  bool previous_;
};

#if ROTKIT_SIMD_HAVE_AVX2_FMA
/// The kernel compiled for AVX2 + FMA: an always-inline kernel is inlined
/// here and takes this function's target.
template <typename Kernel>
ROTKIT_SIMD_TARGET_AVX2_FMA auto run_avx2_fma(const Kernel& kernel) {
  return kernel();
}
#endif

/// Runs kernel() on the active path. Declare the kernel lambda with
/// ROTKIT_SIMD_LAMBDA_INLINE after its parameter list so each path compiles it.
template <typename Kernel>
auto dispatch(const Kernel& kernel) {
#if ROTKIT_SIMD_HAVE_AVX2_FMA
  if (use_avx2_fma()) return run_avx2_fma(kernel);
#endif
  return kernel();
}

}  // namespace simd
}  // namespace rotkit
