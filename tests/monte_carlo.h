// Monte Carlo repetitions of the statistical tests, and their tolerances.
//
// Under AddressSanitizer (scripts/sanitize.sh) rotkit runs 10 to 50 times
// slower, and that build is there for memory errors and undefined behaviour,
// which the first draws reach as surely as the thousandth. So a statistical
// test makes `full` draws in a plain build (the Release suite checks the
// statistics at full strength) and `full / divisor` under the sanitizers,
// where its tolerance widens as a standard error does, by sqrt(full / draws).
#pragma once

#include <algorithm>
#include <cmath>

namespace rotkit_test {

// -DROTKIT_TEST_AS_SANITIZED: a plain build makes the sanitizer build's
// draws, to check quickly that every reduced test still passes.
#if defined(__SANITIZE_ADDRESS__) || defined(ROTKIT_TEST_AS_SANITIZED)
inline constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
#else
inline constexpr bool kSanitized = false;
#endif

/// The number of draws to make: `full`, or `full / divisor` (at least
/// `minimum`) in a sanitizer build.
inline int monte_carlo_draws(int full, int divisor = 10, int minimum = 20) {
  return kSanitized ? std::max(std::min(full, minimum), full / divisor) : full;
}

/// A tolerance set for `full` draws, for the `draws` made: standard errors
/// scale as 1 / sqrt(draws).
inline double monte_carlo_tolerance(double tolerance_at_full, int full, int draws) {
  return tolerance_at_full * std::sqrt(static_cast<double>(full) / static_cast<double>(draws));
}

}  // namespace rotkit_test
