// Cumulative cubic B-spline on SO(3) through keyframes (Kim, Kim, Shin,
// SIGGRAPH 1995), with its body angular velocity (Sommer, Usenko, Schubert,
// Demmel, Cremers, CVPR 2020, Eq. 8-9).
//
// On the unit segment s in [0, 1) after knot i the spline is
//   R(s) = c_{i-1} Exp(B1(s) d_1) Exp(B2(s) d_2) Exp(B3(s) d_3),
//   d_j = Log(c_{i+j-2}^-1 c_{i+j-1}),
// with the cumulative uniform cubic basis
//   B1 = (5 + 3s - 3s^2 + s^3)/6,  B2 = (1 + 3s + 3s^2 - 2s^3)/6,  B3 = s^3/6.
// A B-spline passes near, not through, its control points; fit_through()
// solves for control points so that the spline passes through every keyframe
// (relaxed fixed-point iteration on the manifold, the tangent-space analogue
// of solving the tridiagonal (1, 4, 1)/6 interpolation system), with the
// natural end condition c_{-1} = c_0 Exp(-Log(c_0^-1 c_1)) (zero second
// difference). Reach: the interpolating control points overshoot the
// keyframes, and once two of them are pi apart the Log-based segments jump;
// measured on random walks (200 per step size, 2 to 13 keyframes), every fit
// converged with steps of up to 1 rad between keyframes, 3 in 200 failed at
// 1.2 rad and 70 at 1.5 rad. A Levenberg-Marquardt solve of the same
// equations (numerical Jacobian, 40 walks per step) failed on exactly the
// same walks, so the limit is the Log-based formulation, not this iteration.
// A failed fit says so (FitReport::converged is false) and returns the
// control points of its smallest mismatch.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/so3.h"

namespace rotkit {

template <typename T>
class CubicBSplineSO3 {
 public:
  struct FitOptions {
    int max_iterations = 500;
    /// Stop when every keyframe is matched within this angle (radians).
    /// Default 64 epsilon of T: 1.4e-14 for double, 7.6e-6 for float (the
    /// fixed point stalls at the scalar's rounding, so a fixed 1e-14 would
    /// never converge in float).
    double tolerance_rad = 64.0 * static_cast<double>(epsilon<T>());
  };
  struct FitReport {
    int iterations = 0;
    double max_error_rad = 0;  ///< largest keyframe mismatch at the end
    bool converged = false;
  };

  /// A spline whose keyframe k sits at times[k]; times strictly increasing.
  /// Between keyframes the knot parameter is linear in time, so for
  /// non-uniform times the angular velocity jumps at the keyframes (it is
  /// continuous for uniform times). Throws InvalidInput for fewer than one
  /// keyframe, mismatched sizes or non-increasing times.
  static CubicBSplineSO3 fit_through(const std::vector<T>& times,
                                     const std::vector<Quaternion<T>>& keyframes,
                                     const FitOptions& options, FitReport* report = nullptr) {
    if (keyframes.empty()) throw InvalidInput("spline: no keyframes");
    if (times.size() != keyframes.size()) throw InvalidInput("spline: times and keyframes differ in size");
    check_keyframe_times(times, "spline");
    std::vector<Quaternion<T>> unit_keyframes(keyframes.size());
    for (std::size_t k = 0; k < keyframes.size(); ++k) {
      unit_keyframes[k] = normalize_quaternion(keyframes[k], "spline: keyframe " + std::to_string(k));
    }
    CubicBSplineSO3 spline;
    spline.times_ = times;
    const std::size_t n = keyframes.size();
    spline.ctrl_.resize(n + 2);
    for (std::size_t k = 0; k < n; ++k) spline.ctrl_[k + 1] = unit_keyframes[k];
    spline.update_ends();
    // Relaxed fixed-point iteration c_k <- c_k Exp(omega e_k), e_k the
    // mismatch at keyframe k. omega = 1.5 is the optimal Jacobi weight of the
    // linearized system (eigenvalues in [1/3, 1]); far from linear (large
    // rotations between keyframes) it can overshoot and diverge, so a step
    // that does not reduce the largest mismatch is undone and retried with
    // half the weight, and each successful step lets the weight grow back.
    FitReport rep;
    const T max_relaxation = T(1.5);
    T relaxation = max_relaxation;
    std::vector<Vector3<T>> corrections(n), best_corrections;
    std::vector<Quaternion<T>> best_ctrl;
    double best_err = std::numeric_limits<double>::infinity();
    for (rep.iterations = 0;; ++rep.iterations) {
      double err = 0;
      for (std::size_t k = 0; k < n; ++k) {
        corrections[k] = so3::minus(unit_keyframes[k], spline.value_at_knot(k));
        err = std::max(err, static_cast<double>(scalar_value(corrections[k].norm())));
      }
      if (err < best_err) {
        if (best_err < std::numeric_limits<double>::infinity()) {
          relaxation = std::min(max_relaxation, T(1.25) * relaxation);
        }
        best_err = err;
        best_ctrl = spline.ctrl_;
        best_corrections = corrections;
      } else {
        spline.ctrl_ = best_ctrl;  // undo the step (the ends included)
        corrections = best_corrections;
        relaxation = T(0.5) * relaxation;
      }
      if (best_err <= options.tolerance_rad) {
        rep.converged = true;
        break;
      }
      if (rep.iterations >= options.max_iterations || relaxation < T(1e-3)) break;
      for (std::size_t k = 0; k < n; ++k) {
        spline.ctrl_[k + 1] = so3::plus(spline.ctrl_[k + 1], Vector3<T>(relaxation * corrections[k]));
      }
      spline.update_ends();
    }
    spline.ctrl_ = best_ctrl;
    rep.max_error_rad = best_err;
    if (report) *report = rep;
    return spline;
  }

  /// Rotation at time t (clamped to [first, last] keyframe time: no
  /// extrapolation). Any finite keyframe times work, up to +-1.8e308 (the
  /// segment fraction is overflow free, see time_fraction); a NaN t throws
  /// InvalidInput.
  Quaternion<T> value(const T& t) const {
    Segment seg = locate(t);
    Vector3<T> d[3];
    deltas(seg.index, d);
    T b[3], db[3];
    basis(seg.s, b, db);
    Quaternion<T> r = ctrl_[seg.index];
    for (int j = 0; j < 3; ++j) r = r * so3::exp_quat(Vector3<T>(b[j] * d[j]));
    return canonical(Quaternion<T>(r.normalized()));
  }

  /// Body-frame angular velocity w with dR/dt = R hat(w), in radians per unit
  /// of time: w = A3^T A2^T (B1' d1) + A3^T (B2' d2) + B3' d3, A_j = Exp(B_j d_j),
  /// times ds/dt.
  Vector3<T> angular_velocity(const T& t) const {
    Segment seg = locate(t);
    Vector3<T> d[3];
    deltas(seg.index, d);
    T b[3], db[3];
    basis(seg.s, b, db);
    Vector3<T> w = Vector3<T>::Zero();
    for (int j = 0; j < 3; ++j) {
      const Matrix3<T> a = so3::exp(Vector3<T>(b[j] * d[j]));
      w = a.transpose() * w + db[j] * d[j];
    }
    // dt = time_unit * (halved ? 2 : 1); divide rather than multiply by
    // 1 / dt, so that a tiny dt gives inf only where the velocity overflows
    // (never 0 * inf).
    return seg.halved ? Vector3<T>((T(0.5) * w) / seg.time_unit) : Vector3<T>(w / seg.time_unit);
  }

  /// World-frame angular velocity R w_body.
  Vector3<T> angular_velocity_world(const T& t) const { return value(t) * angular_velocity(t); }

  const std::vector<Quaternion<T>>& control_points() const { return ctrl_; }
  const std::vector<T>& times() const { return times_; }

 private:
  struct Segment {
    std::size_t index;  // first control point of the segment
    T s;                // position in the segment, [0, 1]
    T time_unit;        // the segment's duration, or half of it when halved
    bool halved;        // (the duration itself overflows)
  };

  Segment locate(const T& t) const {
    const std::size_t n = times_.size();
    if (std::isnan(scalar_value(t))) throw InvalidInput("spline: the query time is NaN");
    if (n == 1) return {0, T(0), T(1), false};
    const KeyframeSegment<T> seg = locate_keyframe_segment(times_, t);
    const TimeDifference<T> dt = time_difference(times_[seg.index], times_[seg.index + 1]);
    return {seg.index, seg.fraction, dt.halved_or_plain, dt.halved};
  }

  Quaternion<T> value_at_knot(std::size_t k) const {
    const std::size_t n = times_.size();
    if (n == 1) return ctrl_[1];
    if (k + 1 < n) return value_in(k, T(0));
    return value_in(n - 2, T(1));
  }

  Quaternion<T> value_in(std::size_t index, const T& s) const {
    Vector3<T> d[3];
    deltas(index, d);
    T b[3], db[3];
    basis(s, b, db);
    Quaternion<T> r = ctrl_[index];
    for (int j = 0; j < 3; ++j) r = r * so3::exp_quat(Vector3<T>(b[j] * d[j]));
    return r.normalized();
  }

  void deltas(std::size_t index, Vector3<T> d[3]) const {
    if (times_.size() == 1) {
      d[0] = d[1] = d[2] = Vector3<T>::Zero();
      return;
    }
    for (int j = 0; j < 3; ++j) d[j] = so3::minus(ctrl_[index + j + 1], ctrl_[index + j]);
  }

  static void basis(const T& s, T b[3], T db[3]) {
    const T s2 = s * s, s3 = s2 * s;
    b[0] = (T(5) + T(3) * s - T(3) * s2 + s3) / T(6);
    b[1] = (T(1) + T(3) * s + T(3) * s2 - T(2) * s3) / T(6);
    b[2] = s3 / T(6);
    db[0] = (T(3) - T(6) * s + T(3) * s2) / T(6);
    db[1] = (T(3) + T(6) * s - T(6) * s2) / T(6);
    db[2] = (T(3) * s2) / T(6);
  }

  void update_ends() {
    const std::size_t n = times_.size();
    if (n == 1) {
      ctrl_[0] = ctrl_[2] = ctrl_[1];
      return;
    }
    ctrl_[0] = so3::plus(ctrl_[1], Vector3<T>(-so3::minus(ctrl_[2], ctrl_[1])));
    ctrl_[n + 1] = so3::plus(ctrl_[n], so3::minus(ctrl_[n], ctrl_[n - 1]));
  }

  std::vector<T> times_;
  std::vector<Quaternion<T>> ctrl_;  // c_{-1} .. c_N
};

}  // namespace rotkit
