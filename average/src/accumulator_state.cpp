// The accumulators' state as plain numbers and back (serialization: Python's
// pickle, partial sums merged on another machine). Restoring checks every
// field, so that a corrupted or foreign state is refused rather than used.
#include <cmath>
#include <string>

#include "rotkit/average/accumulator.h"
#include "rotkit/core/error.h"

namespace rotkit {
namespace average {

namespace {

[[noreturn]] void bad_state(const char* who, const std::string& what) {
  throw InvalidInput(std::string(who) + " state: " + what);
}

bool power_of_two(double u) { return u > 0 && std::isfinite(u) && std::ldexp(1.0, std::ilogb(u)) == u; }

// A unit with its weight sums, as WeightUnit and the accumulators keep them.
void check_sums(const char* who, const char* what, double unit, double weight_sum, double weight_sq_sum,
                std::uint64_t count) {
  const std::string w(what);
  if (!std::isfinite(weight_sum) || !(weight_sum >= 0) || !std::isfinite(weight_sq_sum) || !(weight_sq_sum >= 0)) {
    bad_state(who, w + " weight sums must be finite and >= 0, not " + format_number(weight_sum) + " and " +
                       format_number(weight_sq_sum));
  }
  if (unit == 0) {
    if (weight_sum != 0 || weight_sq_sum != 0) bad_state(who, w + " weight sums without a weight unit");
    return;
  }
  if (!power_of_two(unit)) bad_state(who, w + " weight unit must be 0 or a power of two, not " + format_number(unit));
  if (count == 0) bad_state(who, w + " weight unit " + format_number(unit) + " without a sample");
}

}  // namespace

QuaternionMomentsState QuaternionMoments::state() const {
  QuaternionMomentsState s;
  for (int i = 0; i < 10; ++i) s.k[static_cast<std::size_t>(i)] = k_[i];
  s.weight_sum = weight_sum_;
  s.weight_sq_sum = weight_sq_sum_;
  s.count = count_;
  s.weight_unit = unit_.unit();
  s.unit_norm_tolerance = bounds_.tolerance;
  return s;
}

QuaternionMoments QuaternionMoments::from_state(const QuaternionMomentsState& s, const char* who) {
  if (!std::isfinite(s.unit_norm_tolerance) || !(s.unit_norm_tolerance >= 0)) {
    bad_state(who, "unit_norm_tolerance must be finite and >= 0, not " + format_number(s.unit_norm_tolerance));
  }
  check_sums(who, "quaternion", s.weight_unit, s.weight_sum, s.weight_sq_sum, s.count);
  for (std::size_t i = 0; i < s.k.size(); ++i) {
    if (!std::isfinite(s.k[i])) bad_state(who, "K[" + std::to_string(i) + "] is " + format_number(s.k[i]));
    if (s.weight_unit == 0 && s.k[i] != 0) bad_state(who, "K without a weight unit");
  }
  // Diagonal of K (x x, y y, z z, w w in the packed upper triangle): sums of squares.
  for (std::size_t i : {0u, 4u, 7u, 9u}) {
    if (s.k[i] < 0) bad_state(who, "diagonal entry K[" + std::to_string(i) + "] is negative");
  }
  QuaternionMoments m(s.unit_norm_tolerance, who);
  for (int i = 0; i < 10; ++i) m.k_[i] = s.k[static_cast<std::size_t>(i)];
  m.weight_sum_ = s.weight_sum;
  m.weight_sq_sum_ = s.weight_sq_sum;
  m.count_ = static_cast<std::size_t>(s.count);
  m.unit_ = detail::WeightUnit::of(s.weight_unit);
  return m;
}

QuaternionEigenAccumulator QuaternionEigenAccumulator::from_state(const QuaternionMomentsState& state) {
  QuaternionEigenAccumulator a(state.unit_norm_tolerance);
  a.moments_ = QuaternionMoments::from_state(state, "QuaternionEigenAccumulator");
  return a;
}

ChordalAccumulatorState ChordalAccumulator::state() const {
  ChordalAccumulatorState s;
  s.quaternions = moments_.state();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s.matrix_sum[static_cast<std::size_t>(3 * r + c)] = matrix_sum_(r, c);
  }
  s.matrix_weight_sum = matrix_weight_sum_;
  s.matrix_weight_sq_sum = matrix_weight_sq_sum_;
  s.matrix_count = matrix_count_;
  s.matrix_unit = matrix_unit_.unit();
  return s;
}

ChordalAccumulator ChordalAccumulator::from_state(const ChordalAccumulatorState& s) {
  const char* who = "ChordalAccumulator";
  ChordalAccumulator a(s.quaternions.unit_norm_tolerance);
  a.moments_ = QuaternionMoments::from_state(s.quaternions, who);
  check_sums(who, "matrix", s.matrix_unit, s.matrix_weight_sum, s.matrix_weight_sq_sum, s.matrix_count);
  for (std::size_t i = 0; i < s.matrix_sum.size(); ++i) {
    if (!std::isfinite(s.matrix_sum[i])) {
      bad_state(who, "matrix_sum[" + std::to_string(i) + "] is " + format_number(s.matrix_sum[i]));
    }
    if (s.matrix_unit == 0 && s.matrix_sum[i] != 0) bad_state(who, "matrix sum without a weight unit");
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a.matrix_sum_(r, c) = s.matrix_sum[static_cast<std::size_t>(3 * r + c)];
  }
  a.matrix_weight_sum_ = s.matrix_weight_sum;
  a.matrix_weight_sq_sum_ = s.matrix_weight_sq_sum;
  a.matrix_count_ = static_cast<std::size_t>(s.matrix_count);
  a.matrix_unit_ = detail::WeightUnit::of(s.matrix_unit);
  return a;
}

}  // namespace average
}  // namespace rotkit
