// Closed-form means: chordal (SVD of sum w R), quaternion-eigen (Markley et
// al. 2007), NLERP, and the streaming accumulators behind the first two.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/SVD>

#include "mean_internal.h"
#include "rotkit/average/accumulator.h"
#include "rotkit/core/error.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/detail/simd_dispatch.h"

namespace rotkit {
namespace average {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The chordal / quaternion-eigen rule: unique iff the relative eigengap of
// sum w q q^T is above rounding level (mean.h).
void decide_by_eigengap(double gap, UniquenessDiagnosis* u) {
  if (gap > detail::kMinRelativeEigengap) return;
  u->unique = false;
  if (!u->reason.empty()) u->reason += "; ";
  u->reason +=
      "the two largest eigenvalues of sum w q q^T are equal (relative gap " + format_number(gap) +
      "): a whole circle of rotations is an equally good mean (e.g. two samples 180 degrees apart, or samples "
      "spread evenly over a great circle)";
}

// sum w R(q) from K = sum w q q^T (Eigen order x, y, z, w): R(q) is quadratic
// in q, R = (w^2 - |v|^2) I + 2 v v^T + 2 w [v]_x.
Eigen::Matrix3d matrix_sum_from_moments(const Eigen::Matrix4d& k) {
  const double xx = k(0, 0), xy = k(0, 1), xz = k(0, 2), xw = k(0, 3), yy = k(1, 1), yz = k(1, 2), yw = k(1, 3),
               zz = k(2, 2), zw = k(2, 3), ww = k(3, 3);
  Eigen::Matrix3d m;
  m << ww + xx - yy - zz, 2 * (xy - zw), 2 * (xz + yw),
       2 * (xy + zw), ww - xx + yy - zz, 2 * (yz - xw),
       2 * (xz - yw), 2 * (yz + xw), ww - xx - yy + zz;
  return m;
}

// The result of a streaming mean from its sufficient statistics. `chordal`
// is the scatter of the chordal tangent residuals 2 sin(theta_i/2) n_i (see
// accumulator.h); the weight sums are in one power-of-two unit near the
// largest weight, so n_eff neither under- nor overflows.
MeanResult streaming_result(const Eigen::Quaterniond& rotation, const Eigen::Matrix3d& chordal_scatter,
                            double total_weight, double scaled_weight_sum, double scaled_weight_sq_sum,
                            std::size_t count, double gap) {
  MeanResult out;
  out.rotation = canonical(rotation);
  out.count = count;
  out.total_weight = total_weight;
  out.effective_count = scaled_weight_sum * scaled_weight_sum / scaled_weight_sq_sum;
  out.scatter_covariance = chordal_scatter;
  out.rms_residual_rad = std::sqrt(std::max(0.0, chordal_scatter.trace()));
  out.median_residual_rad = kNaN;
  out.max_residual_rad = kNaN;
  out.mean_covariance = out.effective_count > 1 ? Eigen::Matrix3d(chordal_scatter / (out.effective_count - 1.0))
                                                : Eigen::Matrix3d::Constant(kNaN);
  out.uniqueness.eigengap = gap;
  out.uniqueness.enclosing_radius_rad = kNaN;
  out.uniqueness.within_uniqueness_ball = false;
  decide_by_eigengap(gap, &out.uniqueness);
  return out;
}

// Eigen's coefficient order (x, y, z, w) of the product p * q as a matrix on q.
Eigen::Matrix4d left_product_matrix(const Eigen::Quaterniond& p) {
  Eigen::Matrix4d l;
  for (int j = 0; j < 4; ++j) {
    Eigen::Quaterniond e;
    e.coeffs() = Eigen::Vector4d::Unit(j);
    l.col(j) = (p * e).coeffs();
  }
  return l;
}

// Rotation nearest to M (SVD with the determinant fix) and the relative
// eigengap (s_2 + d s_3) / (2 sum w), which equals (lambda_1 - lambda_2) / sum w
// of the quaternion matrix K when M = sum w R(q).
Eigen::Matrix3d project_with_gap(const Eigen::Matrix3d& m, double weight_sum, double* gap) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU(), v = svd.matrixV();
  const double d = (u * v.transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Vector3d s = svd.singularValues();
  *gap = std::max(0.0, (s[1] + d * s[2]) / (2.0 * weight_sum));
  return u * Eigen::Vector3d(1, 1, d).asDiagonal() * v.transpose();
}

// Chordal residual scatter from M: with S = sym(R^T M) / sum w - I,
// sum w c c^T / sum w = 2 S - trace(S) I, because sym(R^T R_i) =
// I + (1 - cos theta)(n n^T - I) (Rodrigues).
Eigen::Matrix3d chordal_scatter_from_matrix_sum(const Eigen::Matrix3d& r, const Eigen::Matrix3d& m, double weight_sum) {
  const Eigen::Matrix3d rtm = r.transpose() * m / weight_sum;
  const Eigen::Matrix3d s = 0.5 * (rtm + rtm.transpose()) - Eigen::Matrix3d::Identity();
  return 2.0 * s - s.trace() * Eigen::Matrix3d::Identity();
}

}  // namespace

namespace detail {

UnitNormBounds::UnitNormBounds(double tol) : tolerance(tol) {
  if (!(tol >= 0) || !std::isfinite(tol)) {
    throw InvalidInput("accumulator: unit_norm_tolerance must be finite and >= 0, not " + format_number(tol));
  }
  // The zero quaternion always fails the lower bound.
  const double t = tol + kNormRoundingSlack;
  low_sq = t < 1 ? (1 - t) * (1 - t) : std::numeric_limits<double>::min();
  // Capped so that an overflowed |q|^2 (components beyond 1e154) is never "in range".
  high_sq = std::min((1 + t) * (1 + t), std::numeric_limits<double>::max());
}

void throw_bad_weight(const char* who, std::size_t index, double weight) {
  throw InvalidInput(std::string(who) + ": sample " + std::to_string(index) + " has weight " + format_number(weight) +
                     ": weights must be finite and >= 0");
}

Eigen::Quaterniond checked_sample(const char* who, std::size_t index, const Eigen::Quaterniond& q, double tolerance) {
  return checked_unit_sample(q, tolerance, std::string(who) + ": sample " + std::to_string(index));
}

Eigen::Matrix3d checked_sample(const char* who, std::size_t index, const Eigen::Matrix3d& r, double tolerance) {
  return checked_rotation(r, tolerance, std::string(who) + ": sample " + std::to_string(index));
}

}  // namespace detail

void QuaternionMoments::add(SampleSpan samples, const Weights& weights) {
  if (!weights.empty() && weights.size() != samples.size()) {
    throw InvalidInput(std::string(who_) + ": " + std::to_string(weights.size()) + " weights for " +
                       std::to_string(samples.size()) + " samples");
  }
  // Added to a copy (about 200 bytes), kept only when every sample passed.
  QuaternionMoments updated = *this;
  // The weights first: checked, and the unit made for the largest, so that
  // the loop below only multiplies by the unit's exact inverse (a unit
  // raised once for the block gives the same sums as one raised sample by
  // sample: both rescale by powers of two).
  double largest = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    const double w = weights[i];
    if (!(w >= 0 && w <= std::numeric_limits<double>::max())) detail::throw_bad_weight(who_, count_ + i, w);
    largest = std::max(largest, w);
  }
  if (weights.empty() && !samples.empty()) largest = 1.0;
  if (largest > 0) updated.rescale(updated.unit_.admit(largest));
  const double inverse = updated.unit_.unit() > 0 ? updated.unit_.scaled(1.0) : 0.0;
  const Eigen::Quaterniond* data = samples.data();
  const double* w = weights.empty() ? nullptr : weights.data();
  const std::size_t n = samples.size();
  // A subnormal unit (all weights below 2^-1022) has no exact inverse: the general path, sample by sample.
  const bool exact_inverse = inverse > 0 && inverse * updated.unit_.unit() == 1.0 && std::isfinite(inverse);
  Eigen::Matrix4d k = Eigen::Matrix4d::Zero();
  double weight_sum = 0, weight_sq_sum = 0;
  std::size_t i = 0;
  while (i < n) {
    if (exact_inverse) {
      // The run of samples of unit norm to rounding: K as 4x4 outer products,
      // which Eigen vectorizes column by column, in registers (no call in the
      // loop; a sample that needs one ends the run).
      simd::dispatch([&]() ROTKIT_SIMD_LAMBDA_INLINE {
        Eigen::Matrix4d run = Eigen::Matrix4d::Zero();
        double run_sum = 0, run_sq_sum = 0;
        if (w || inverse != 1.0) {
          for (; i < n; ++i) {
            const Eigen::Vector4d q = data[i].coeffs();
            if (!(std::abs(q.squaredNorm() - 1.0) <= kUnitNormToRounding)) break;  // NaN breaks too
            const double s = (w ? w[i] : 1.0) * inverse;
            run.noalias() += (s * q) * q.transpose();
            run_sum += s;
            run_sq_sum += s * s;
          }
        } else {  // unit weights in unit 1: the products alone (s = 1 is exact)
          const std::size_t first = i;
          for (; i < n; ++i) {
            const Eigen::Vector4d q = data[i].coeffs();
            if (!(std::abs(q.squaredNorm() - 1.0) <= kUnitNormToRounding)) break;  // NaN breaks too
            run.noalias() += q * q.transpose();
          }
          run_sum = run_sq_sum = static_cast<double>(i - first);
        }
        k += run;
        weight_sum += run_sum;
        weight_sq_sum += run_sq_sum;
      });
    }
    if (i < n) {
      // Checked, named and normalized by the general path, on the copy.
      updated.count_ = count_ + i;
      updated.add_generally(data[i], w ? w[i] : 1.0);
      ++i;
    }
  }
  updated.count_ = count_ + n;
  const int upper[10][2] = {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {1, 1}, {1, 2}, {1, 3}, {2, 2}, {2, 3}, {3, 3}};
  for (int j = 0; j < 10; ++j) updated.k_[j] += k(upper[j][0], upper[j][1]);
  updated.weight_sum_ += weight_sum;
  updated.weight_sq_sum_ += weight_sq_sum;
  *this = updated;
}

void QuaternionMoments::merge(const QuaternionMoments& other) {
  count_ += other.count_;
  if (other.unit_.unit() == 0) return;  // nothing of positive weight
  rescale(unit_.admit(other.unit_.unit()));
  // Both units are powers of two and ours is now the larger: exact.
  const double f = other.unit_.unit() / unit_.unit();
  for (int i = 0; i < 10; ++i) k_[i] += f * other.k_[i];
  weight_sum_ += f * other.weight_sum_;
  weight_sq_sum_ += f * f * other.weight_sq_sum_;
}

Eigen::Matrix4d QuaternionMoments::scaled_matrix() const {
  Eigen::Matrix4d k;
  k << k_[0], k_[1], k_[2], k_[3],
       k_[1], k_[4], k_[5], k_[6],
       k_[2], k_[5], k_[7], k_[8],
       k_[3], k_[6], k_[8], k_[9];
  return k;
}

Eigen::Matrix3d QuaternionMoments::scaled_matrix_sum() const {
  const double xx = k_[0], xy = k_[1], xz = k_[2], xw = k_[3], yy = k_[4], yz = k_[5], yw = k_[6], zz = k_[7],
               zw = k_[8], ww = k_[9];
  Eigen::Matrix3d m;
  m << ww + xx - yy - zz, 2 * (xy - zw), 2 * (xz + yw),
       2 * (xy + zw), ww - xx + yy - zz, 2 * (yz - xw),
       2 * (xz - yw), 2 * (yz + xw), ww - xx - yy + zz;
  return m;
}

void ChordalAccumulator::merge(const ChordalAccumulator& other) {
  moments_.merge(other.moments_);
  matrix_count_ += other.matrix_count_;
  if (other.matrix_unit_.unit() == 0) return;
  const double factor = matrix_unit_.admit(other.matrix_unit_.unit());
  if (factor != 1.0) {
    matrix_sum_ *= factor;
    matrix_weight_sum_ *= factor;
    matrix_weight_sq_sum_ *= factor * factor;
  }
  const double f = other.matrix_unit_.unit() / matrix_unit_.unit();
  matrix_sum_ += f * other.matrix_sum_;
  matrix_weight_sum_ += f * other.matrix_weight_sum_;
  matrix_weight_sq_sum_ += f * f * other.matrix_weight_sq_sum_;
}

Eigen::Matrix3d ChordalAccumulator::scaled_matrix_sum(double* unit) const {
  const double uq = moments_.weight_unit(), um = matrix_unit_.unit();
  const double u = std::max(uq, um);
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  if (uq > 0) m += (uq / u) * moments_.scaled_matrix_sum();
  if (um > 0) m += (um / u) * matrix_sum_;
  if (unit) *unit = u;
  return m;
}

MeanResult QuaternionEigenAccumulator::result() const {
  if (!(moments_.weight_unit() > 0)) {
    throw InvalidInput("QuaternionEigenAccumulator: no sample with positive weight was added");
  }
  const Eigen::Matrix4d k = moments_.scaled_matrix();
  const double w = moments_.scaled_total_weight();
  double gap = 0;
  const Eigen::Quaterniond mean = detail::dominant_eigenvector(k, w, &gap);
  // d_i = mean^-1 q_i = L q_i, so sum w d d^T = L K L^T; its vector block
  // times 4 is the scatter of c_i = 2 vec(d_i) = 2 sin(theta_i/2) n_i.
  const Eigen::Matrix4d l = left_product_matrix(mean.conjugate());
  const Eigen::Matrix4d d = l * k * l.transpose() / w;
  return streaming_result(mean, 4.0 * d.topLeftCorner<3, 3>(), moments_.total_weight(), w,
                          moments_.scaled_total_weight_squared(), moments_.count(), gap);
}

MeanResult ChordalAccumulator::result() const {
  double unit = 0;
  const Eigen::Matrix3d m = scaled_matrix_sum(&unit);
  if (!(unit > 0)) throw InvalidInput("ChordalAccumulator: no sample with positive weight was added");
  const double uq = moments_.weight_unit(), um = matrix_unit_.unit();
  const double fq = uq / unit, fm = um / unit;  // powers of two, one of them 1
  const double w = fq * moments_.scaled_total_weight() + fm * matrix_weight_sum_;
  const double w2 = fq * fq * moments_.scaled_total_weight_squared() + fm * fm * matrix_weight_sq_sum_;
  double gap = 0;
  const Eigen::Matrix3d r = project_with_gap(m, w, &gap);
  const Eigen::Quaterniond q = quat_from_matrix(r);
  return streaming_result(q, chordal_scatter_from_matrix_sum(r, m, w), total_weight(), w, w2, count(), gap);
}

namespace {
// The batch closed-form means: the rotation and the eigengap from K, formed
// in prepare()'s one pass over the samples (chordal: the SVD of M = sum w R,
// a linear function of K); then ONE statistics pass (residuals, RMS, median,
// max, scatter, standard error) and, only when the mean's farthest sample is
// beyond 90 degrees, ONE ball pass.
MeanResult batch_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options, const char* name,
                      bool chordal) {
  const detail::Prepared in = detail::prepare(samples, weights, name, options);
  double gap = 0;
  Eigen::Quaterniond rotation;
  if (chordal) {
    const Eigen::Matrix3d r = project_with_gap(matrix_sum_from_moments(in.k), in.weight_sum, &gap);
    rotation = quat_from_matrix(r);
  } else {
    rotation = detail::quaternion_mean(in, &gap);
  }
  MeanResult out;
  if (options.rotation_only) {
    detail::fill_rotation_only(in, rotation, false, &out);
    out.uniqueness.unique = true;
    out.uniqueness.reason.clear();
    out.uniqueness.eigengap = gap;
    decide_by_eigengap(gap, &out.uniqueness);
    return out;
  }
  detail::PassSummary summary;
  detail::fill_statistics(in, rotation, &out, &summary);
  out.uniqueness.eigengap = gap;
  decide_by_eigengap(gap, &out.uniqueness);
  detail::decide_ball(in, out, summary, &out.uniqueness, false);
  return out;
}
}  // namespace

MeanResult chordal_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options) {
  return batch_mean(samples, weights, options, "chordal_mean", true);
}
MeanResult chordal_mean(const Samples& samples, const Weights& weights, const MeanOptions& options) {
  return chordal_mean(SampleSpan(samples), weights, options);
}
MeanResult chordal_mean(const Samples& samples, const Weights& weights) {
  return chordal_mean(samples, weights, MeanOptions{});
}

MeanResult quaternion_eigen_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options) {
  return batch_mean(samples, weights, options, "quaternion_eigen_mean", false);
}
MeanResult quaternion_eigen_mean(const Samples& samples, const Weights& weights, const MeanOptions& options) {
  return quaternion_eigen_mean(SampleSpan(samples), weights, options);
}
MeanResult quaternion_eigen_mean(const Samples& samples, const Weights& weights) {
  return quaternion_eigen_mean(samples, weights, MeanOptions{});
}

MeanResult nlerp_mean(const Samples& samples, const Weights& weights) { return nlerp_mean(samples, weights, MeanOptions{}); }

MeanResult nlerp_mean(const Samples& samples, const Weights& weights, const MeanOptions& options) {
  return nlerp_mean(SampleSpan(samples), weights, options);
}

MeanResult nlerp_mean(SampleSpan samples, const Weights& weights, const MeanOptions& options) {
  const detail::Prepared in = detail::prepare(samples, weights, "nlerp_mean", options);
  // Two passes: align to the first positive-weight sample, then to that sum.
  std::size_t first = 0;
  while (in.weight(first) == 0) ++first;
  Eigen::Vector4d reference = in.samples()[first].coeffs();
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    sum.setZero();
    for (std::size_t i = 0; i < in.samples().size(); ++i) {
      const Eigen::Vector4d q = in.samples()[i].coeffs();
      sum += (q.dot(reference) < 0 ? -in.weight(i) : in.weight(i)) * q;
    }
    reference = sum;
  }
  MeanResult out;
  const double norm = sum.norm();
  Eigen::Quaterniond mean = Eigen::Quaterniond::Identity();
  const bool degenerate = !(norm > 1e-12 * in.weight_sum);
  if (!degenerate) mean.coeffs() = sum / norm;
  if (options.rotation_only) {
    detail::fill_rotation_only(in, mean, false, &out);
  } else {
    detail::PassSummary summary;
    detail::fill_statistics(in, mean, &out, &summary);
    out.uniqueness.eigengap = detail::relative_eigengap(in);
    detail::decide_ball(in, out, summary, &out.uniqueness, true);
  }
  if (degenerate) {
    out.uniqueness.unique = false;
    out.uniqueness.reason = "the hemisphere-aligned quaternions sum to zero: there is no NLERP mean (identity returned)";
  }
  return out;
}

}  // namespace average
}  // namespace rotkit
