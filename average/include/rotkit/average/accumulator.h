// Streaming chordal and quaternion-eigen means: add samples one at a time,
// merge accumulators (from threads or file chunks), read the mean at any time.
// O(1) memory: the means depend on the samples only through
//   K = sum w_i q_i q_i^T  (4x4 symmetric, 10 numbers)  and/or  M = sum w_i R_i,
// plus sum w_i and sum w_i^2. The rotation matrix R(q) is quadratic in q, so M
// of quaternion samples is a linear function of K and is never formed per
// sample (R = (w^2 - |v|^2) I + 2 v v^T + 2 w [v]_x).
//
// Scale-free weights: the sums are kept in units of a power of two 2^e with
// 2^e <= (largest weight so far) < 2^(e+1), so that weights of 1e-320 or
// 1e300 neither underflow nor overflow them. A new largest weight rescales the
// sums by a power of two (exact), and so does a merge. Multiplying every
// weight by c > 0 therefore changes no result but total_weight (by c).
//
// Input rules (the same as the batch means in mean.h): every add() checks its
// sample and throws InvalidInput naming it ("sample 12", counted from 0 in the
// order of add() calls on this accumulator) and leaves the accumulator
// unchanged when
//   - the weight is NaN, infinite or negative;
//   - the quaternion has a NaN/Inf component, zero norm, or a norm farther
//     from 1 than unit_norm_tolerance (core's kUnitNormTolerance by default);
//     quaternions within the tolerance count as q / |q|;
//   - the matrix (ChordalAccumulator) is not a rotation to within
//     unit_norm_tolerance (||M^T M - I||_F and |det M - 1|); it is projected.
// result() throws InvalidInput when no positive weight was added.
//
// What a streaming result can and cannot report (the samples are gone):
//   - rotation, eigengap, count, weights, n_eff: exactly as the batch means;
//   - residual statistics: the residual of sample i is taken as the chordal
//     tangent vector c_i = 2 sin(theta_i/2) n_i (n_i the axis of R^T R_i),
//     whose second moments follow exactly from K (or M). |c_i| = theta_i to a
//     relative theta_i^2 / 24, so scatter_covariance = sum w c_i c_i^T / sum w
//     equals the batch (log) scatter up to a relative theta^2 / 12;
//     rms_residual_rad = sqrt(trace(scatter_covariance)). median and max
//     residuals are NaN and residuals_rad is empty;
//   - uniqueness: decided by the eigengap, as for the batch chordal and
//     quaternion-eigen means; the uniqueness ball cannot be tested
//     (enclosing_radius_rad NaN, within_uniqueness_ball false).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/average/mean.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace average {

namespace detail {

/// The unit 2^e in which a running weighted sum is kept: the largest power of
/// two not above the largest weight admitted so far (0 before the first).
class WeightUnit {
 public:
  /// For weight > 0: makes the unit cover `weight` and returns the factor
  /// (a power of two, <= 1; 1 when the unit did not change) by which the sums
  /// kept so far must be multiplied.
  double admit(double weight) {
    if (weight < limit_) return 1.0;
    const double unit = std::ldexp(1.0, std::ilogb(weight));  // exact, subnormals included
    // Ratio of two powers of two: exact (it underflows to 0 only when the old
    // sums are below 2^-1074 of the new largest weight, i.e. negligible).
    const double factor = unit_ > 0 ? unit_ / unit : 0.0;
    set(unit);
    return factor;
  }
  /// weight / unit(), exactly: a multiplication by 1 / 2^e, itself exact
  /// while 2^-e is a double (e >= -1022), rounds the same real number as the
  /// division. A subnormal unit keeps the division.
  double scaled(double weight) const { return inverse_ > 0 ? weight * inverse_ : weight / unit_; }
  /// Weights in (0, fast_limit()) need no admit() and scale by multiplication
  /// (0 before the first weight and for a subnormal unit; below +inf).
  double fast_limit() const { return fast_limit_; }
  double unit() const { return unit_; }
  /// The unit restored from unit() (0, or a power of two: checked by the
  /// callers, the accumulators' from_state).
  static WeightUnit of(double unit) {
    WeightUnit u;
    u.set(unit);
    return u;
  }

 private:
  void set(double unit) {
    unit_ = unit;
    limit_ = 2.0 * unit;  // +inf above the largest power of two: never exceeded
    inverse_ = unit >= std::numeric_limits<double>::min() ? 1.0 / unit : 0.0;
    fast_limit_ = inverse_ > 0 ? std::min(limit_, std::numeric_limits<double>::max()) : 0.0;
  }
  double unit_ = 0;
  double limit_ = 0;
  double inverse_ = 0;     ///< 1 / unit_ when that is exact, else 0
  double fast_limit_ = 0;  ///< see fast_limit()
};

/// Squared-norm bounds of a unit quaternion: (1 - tol)^2 <= |q|^2 <= (1 + tol)^2.
struct UnitNormBounds {
  explicit UnitNormBounds(double tolerance);
  double tolerance, low_sq, high_sq;
};

/// The slow paths of add(): throw InvalidInput naming sample `index` of `who`
/// (or, for a quaternion at the very edge of the tolerance, return it normalized).
[[noreturn]] void throw_bad_weight(const char* who, std::size_t index, double weight);
Eigen::Quaterniond checked_sample(const char* who, std::size_t index, const Eigen::Quaterniond& q,
                                  double tolerance);
Eigen::Matrix3d checked_sample(const char* who, std::size_t index, const Eigen::Matrix3d& r, double tolerance);

}  // namespace detail

/// Everything a QuaternionMoments holds, for serialization (Python's pickle,
/// partial sums sent between machines and merged there): from_state(state())
/// behaves bit for bit as the original (the same add, merge and result).
struct QuaternionMomentsState {
  /// Upper triangle of K / weight_unit, row by row, components x, y, z, w.
  std::array<double, 10> k{};
  double weight_sum = 0;     ///< sum w_i / weight_unit
  double weight_sq_sum = 0;  ///< sum (w_i / weight_unit)^2
  std::uint64_t count = 0;   ///< samples added, zero weights included
  double weight_unit = 0;    ///< 0 (no positive weight yet) or a power of two
  double unit_norm_tolerance = kUnitNormTolerance;
};

/// The sufficient statistics shared by both accumulators: the upper triangle of
/// K = sum w q q^T over the quaternion components in Eigen's storage order
/// (x, y, z, w), the weight sums and the count, all in units of weight_unit().
class QuaternionMoments {
 public:
  explicit QuaternionMoments(double unit_norm_tolerance = kUnitNormTolerance, const char* who = "accumulator")
      : bounds_(unit_norm_tolerance), who_(who) {}

  void add(const Eigen::Quaterniond& sample, double weight = 1.0) {
    // The usual sample first, with one test: a positive weight that needs no
    // new unit, and a quaternion of unit norm to rounding (NaN fails it). It
    // is half the instructions of the general path below, which checks and
    // names whatever this test lets through.
    const double x = sample.x(), y = sample.y(), z = sample.z(), w = sample.w();
    const double norm_sq = x * x + y * y + z * z + w * w;
    if (weight > 0 && weight < unit_.fast_limit() && std::abs(norm_sq - 1.0) <= kUnitNormToRounding) {
      ++count_;
      accumulate(x, y, z, w, unit_.scaled(weight));
      return;
    }
    add_generally(sample, weight);
  }
  /// samples[i] with weights[i] (every weight 1 when `weights` is empty), as
  /// add() one by one would, in one loop that keeps the sums in registers
  /// (several times faster per sample than add() in a loop, whose sums live in
  /// the object). The same checks and messages (sample indices counted on
  /// from count()); InvalidInput also when the sizes differ. A bad sample or
  /// weight anywhere throws and adds nothing.
  void add(SampleSpan samples, const Weights& weights = {});
  void merge(const QuaternionMoments& other);

  /// K / weight_unit(), in Eigen's coefficient order (x, y, z, w).
  Eigen::Matrix4d scaled_matrix() const;
  /// sum w_i R(q_i) / weight_unit(), a linear function of K.
  Eigen::Matrix3d scaled_matrix_sum() const;
  /// The power of two in which the sums are kept (0 before a positive weight).
  double weight_unit() const { return unit_.unit(); }
  std::size_t count() const { return count_; }
  /// sum w_i (overflows to +inf only when the true sum exceeds the largest double).
  double total_weight() const { return weight_sum_ * unit_.unit(); }
  double scaled_total_weight() const { return weight_sum_; }
  double scaled_total_weight_squared() const { return weight_sq_sum_; }
  double unit_norm_tolerance() const { return bounds_.tolerance; }

  QuaternionMomentsState state() const;
  /// The moments of `state`, checked (InvalidInput "WHO state: ..." for a
  /// non-finite value, a negative weight sum or diagonal of K, a unit that is
  /// not 0 or a power of two, sums without a unit, a unit without a sample, a
  /// tolerance that is not finite and >= 0):
  /// a state from another version or a corrupted pickle is refused, not used.
  static QuaternionMoments from_state(const QuaternionMomentsState& state, const char* who = "accumulator");

 private:
  /// add() for any sample and weight: checks both (InvalidInput naming the
  /// sample), counts a zero weight, makes a new unit for a larger weight and
  /// divides by |q|^2 a sample off unit norm within the tolerance.
  void add_generally(const Eigen::Quaterniond& sample, double weight) {
    if (!(weight >= 0 && weight <= std::numeric_limits<double>::max())) {
      detail::throw_bad_weight(who_, count_, weight);
    }
    Eigen::Quaterniond q = sample;
    double norm_sq = q.coeffs().squaredNorm();
    if (!(norm_sq >= bounds_.low_sq && norm_sq <= bounds_.high_sq)) {  // NaN fails too
      q = detail::checked_sample(who_, count_, sample, bounds_.tolerance);
      norm_sq = 1.0;
    }
    ++count_;
    if (weight == 0) return;
    rescale(unit_.admit(weight));
    // w q q^T / |q|^2 = w (q/|q|)(q/|q|)^T: the sample counts as normalized.
    const double scaled = unit_.scaled(weight);
    const double wn = scaled / norm_sq;
    k_[0] += wn * q.x() * q.x(); k_[1] += wn * q.x() * q.y(); k_[2] += wn * q.x() * q.z(); k_[3] += wn * q.x() * q.w();
    k_[4] += wn * q.y() * q.y(); k_[5] += wn * q.y() * q.z(); k_[6] += wn * q.y() * q.w();
    k_[7] += wn * q.z() * q.z(); k_[8] += wn * q.z() * q.w();
    k_[9] += wn * q.w() * q.w();
    weight_sum_ += scaled;
    weight_sq_sum_ += scaled * scaled;
  }
  /// K += s q q^T (upper triangle), the weight sums += s, s^2.
  void accumulate(double x, double y, double z, double w, double s) {
    const double sx = s * x, sy = s * y, sz = s * z, sw = s * w;
    k_[0] += sx * x; k_[1] += sx * y; k_[2] += sx * z; k_[3] += sx * w;
    k_[4] += sy * y; k_[5] += sy * z; k_[6] += sy * w;
    k_[7] += sz * z; k_[8] += sz * w;
    k_[9] += sw * w;
    weight_sum_ += s;
    weight_sq_sum_ += s * s;
  }
  void rescale(double factor) {
    if (factor == 1.0) return;
    for (double& k : k_) k *= factor;
    weight_sum_ *= factor;
    weight_sq_sum_ *= factor * factor;
  }

  double k_[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  double weight_sum_ = 0;
  double weight_sq_sum_ = 0;
  std::size_t count_ = 0;
  detail::WeightUnit unit_;
  detail::UnitNormBounds bounds_;
  const char* who_;
};

/// Streaming quaternion-eigen mean (Markley et al. 2007): result() is the
/// dominant eigenvector of K, by SelfAdjointEigenSolver.
class QuaternionEigenAccumulator {
 public:
  explicit QuaternionEigenAccumulator(double unit_norm_tolerance = kUnitNormTolerance)
      : moments_(unit_norm_tolerance, "QuaternionEigenAccumulator") {}
  void add(const Eigen::Quaterniond& q, double weight = 1.0) { moments_.add(q, weight); }
  /// Many samples at once (see QuaternionMoments::add): the fast way to feed a block of a stream.
  void add(SampleSpan samples, const Weights& weights = {}) { moments_.add(samples, weights); }
  void merge(const QuaternionEigenAccumulator& other) { moments_.merge(other.moments_); }
  std::size_t count() const { return moments_.count(); }
  double total_weight() const { return moments_.total_weight(); }
  MeanResult result() const;
  const QuaternionMoments& moments() const { return moments_; }

  /// The sufficient statistics, exactly (see QuaternionMomentsState).
  QuaternionMomentsState state() const { return moments_.state(); }
  static QuaternionEigenAccumulator from_state(const QuaternionMomentsState& state);

 private:
  QuaternionMoments moments_;
};

/// Everything a ChordalAccumulator holds (its quaternion moments and its
/// matrix sum), for serialization as QuaternionMomentsState.
struct ChordalAccumulatorState {
  QuaternionMomentsState quaternions;
  std::array<double, 9> matrix_sum{};  ///< sum w_i R_i / matrix_unit, row-major
  double matrix_weight_sum = 0;
  double matrix_weight_sq_sum = 0;
  std::uint64_t matrix_count = 0;
  double matrix_unit = 0;  ///< 0 or a power of two
};

/// Streaming chordal mean: result() projects M = sum w_i R_i onto SO(3) by SVD.
/// Quaternion samples go into K (10 multiply-adds, no matrix per sample),
/// matrix samples straight into M; both kinds may be mixed.
class ChordalAccumulator {
 public:
  explicit ChordalAccumulator(double unit_norm_tolerance = kUnitNormTolerance)
      : moments_(unit_norm_tolerance, "ChordalAccumulator") {}
  void add(const Eigen::Quaterniond& q, double weight = 1.0) { moments_.add(q, weight); }
  /// Many quaternion samples at once (see QuaternionMoments::add).
  void add(SampleSpan samples, const Weights& weights = {}) { moments_.add(samples, weights); }
  void add(const Eigen::Matrix3d& r, double weight = 1.0) {
    if (!(weight >= 0 && weight <= std::numeric_limits<double>::max())) {
      detail::throw_bad_weight("ChordalAccumulator", count(), weight);
    }
    // Orthonormal to rounding (the usual input) is added as it is; anything
    // else is checked against the tolerance (and projected) or refused.
    const double drift_sq = (r.transpose() * r - Eigen::Matrix3d::Identity()).squaredNorm();
    const bool clean = drift_sq <= 1e-24 && r.determinant() > 0;  // NaN fails too
    const Eigen::Matrix3d rotation =
        clean ? r : detail::checked_sample("ChordalAccumulator", count(), r, moments_.unit_norm_tolerance());
    ++matrix_count_;
    if (weight == 0) return;
    const double factor = matrix_unit_.admit(weight);
    if (factor != 1.0) {
      matrix_sum_ *= factor;
      matrix_weight_sum_ *= factor;
      matrix_weight_sq_sum_ *= factor * factor;
    }
    const double scaled = weight / matrix_unit_.unit();
    matrix_sum_.noalias() += scaled * rotation;
    matrix_weight_sum_ += scaled;
    matrix_weight_sq_sum_ += scaled * scaled;
  }
  void merge(const ChordalAccumulator& other);
  std::size_t count() const { return moments_.count() + matrix_count_; }
  double total_weight() const {
    return moments_.total_weight() + matrix_weight_sum_ * matrix_unit_.unit();
  }
  /// sum w_i R_i over every sample added, divided by *unit (a power of two
  /// near the largest weight, returned through `unit` when not null).
  Eigen::Matrix3d scaled_matrix_sum(double* unit = nullptr) const;
  MeanResult result() const;

  /// The sufficient statistics, exactly (see ChordalAccumulatorState).
  ChordalAccumulatorState state() const;
  static ChordalAccumulator from_state(const ChordalAccumulatorState& state);

 private:
  QuaternionMoments moments_;
  Eigen::Matrix3d matrix_sum_ = Eigen::Matrix3d::Zero();
  double matrix_weight_sum_ = 0;
  double matrix_weight_sq_sum_ = 0;
  std::size_t matrix_count_ = 0;
  detail::WeightUnit matrix_unit_;
};

}  // namespace average
}  // namespace rotkit
