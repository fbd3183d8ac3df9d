// The means over quaternions in a caller's buffer of doubles (a numpy (N, 4)
// array), read in place in either component order: no copy of the samples.
//
// x, y, z, w rows are Eigen's storage order: the buffer is a SampleSpan.
// w, x, y, z rows (rotkit's default order) read as Eigen quaternions are
// p_i = (z_i, w_i, x_i, y_i) (Hamilton, scalar first): a fixed cyclic
// permutation of the 4 components. That permutation is an orthogonal map of
// R^4 of determinant -1, hence of the form p = a conj(q) b with unit
// quaternions a = (1, 0, 1, 0) / sqrt 2 and b = (0, 1, 0, 1) / sqrt 2 (every
// isometry of S^3 is q -> a q b or q -> a conj(q) b). Every mean here is
// bi-invariant and commutes with inversion (its cost depends on the samples
// only through the geodesic distances |log(R^T R_i)|, which both maps keep;
// the closed forms are equivariant under any orthogonal map of R^4), so
//   mean(p_i) = a conj(mean(q_i)) b,  i.e.  mean(q_i) = b conj(mean(p_i)) a,
// and the residuals keep their angles while the tangent vectors turn by a
// fixed rotation: log(mean(p)^-1 p_i) = -R(b)^T R(mean(q)) log(mean(q)^-1 q_i),
// so the scatter and the covariance of the mean map back by
// M = R(mean(q))^T R(b): S_q = M S_p M^T. Residual angles, their statistics,
// weights, the eigengap, the uniqueness ball and the robust weights and flags
// are the same numbers. The answers agree with a reordered copy to rounding
// (python/tests/test_memory.py checks it on every mean, both orders).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "rotkit/average/mean.h"
#include "rotkit/average/methods.h"
#include "rotkit/core/quaternion.h"

namespace rotkit {
namespace average {

/// `count` quaternions as consecutive rows of 4 doubles in `order`.
struct QuaternionRows {
  const double* data = nullptr;
  std::size_t count = 0;
  QuatOrder order = QuatOrder::wxyz;
};

namespace detail {
/// The buffer can be read as Eigen::Quaterniond (aligned as Eigen requires).
inline bool readable_in_place(const double* data) {
  return reinterpret_cast<std::uintptr_t>(data) % alignof(Eigen::Quaterniond) == 0;
}
/// The rows as Eigen quaternions (a copy: for a misaligned buffer only).
Samples samples_of_rows(const QuaternionRows& rows);
/// A mean of the permuted rows p_i (w, x, y, z rows read as x, y, z, w) as
/// the mean of the rows themselves (see the top of this file).
MeanResult from_permuted_rows(MeanResult permuted);
}  // namespace detail

/// mean_of(SampleSpan) of the rows, read in place: `mean_of` is one of the
/// means of mean.h bound to its weights and options, e.g.
///   mean_of_rows(rows, [&](SampleSpan s) { return karcher_mean(s, weights, options); }).
/// Errors name samples[i] by row, as for a vector.
/// `span_rotation` (optional): the rotation of mean_of's own result (see
/// residual_angles_of_rows).
template <typename MeanOfSpan>
MeanResult mean_of_rows(const QuaternionRows& rows, MeanOfSpan&& mean_of,
                        Eigen::Quaterniond* span_rotation = nullptr) {
  auto run = [&](SampleSpan s) {
    MeanResult r = mean_of(s);
    if (span_rotation) *span_rotation = r.rotation;
    return r;
  };
  if (!detail::readable_in_place(rows.data)) {
    const Samples copy = detail::samples_of_rows(rows);
    return run(SampleSpan(copy));
  }
  const SampleSpan span(reinterpret_cast<const Eigen::Quaterniond*>(rows.data), rows.count);
  if (rows.order == QuatOrder::xyzw) return run(span);
  return detail::from_permuted_rows(run(span));
}

/// theta_i = |log(R^T R_i)| of every row against `rotation`, in input order:
/// MeanResult::residuals_rad of a mean of these rows computed after the call
/// (a mean run with MeanOptions::keep_residuals false stores none), read in
/// place with the statistics pass's kernel. w, x, y, z rows are read through
/// the permutation above, the rotation mapped to it: equal to the pass's
/// values to rounding (a few 1e-16 rad); bitwise the pass's when
/// `span_rotation` is given: the rotation of the SampleSpan the mean read
/// (mean_of's own result, before the mapping back; mean_of_rows and
/// run_on_rows report it).
std::vector<double> residual_angles_of_rows(const QuaternionRows& rows, const Eigen::Quaterniond& rotation,
                                            const Eigen::Quaterniond* span_rotation = nullptr);

/// The registry's method over rows read in place (method.run for a buffer).
MeanResult run_on_rows(const MeanMethod& method, const QuaternionRows& rows, const Weights& weights,
                       const MeanMethodOptions& options, Eigen::Quaterniond* span_rotation = nullptr);

}  // namespace average
}  // namespace rotkit
