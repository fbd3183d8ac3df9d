// __float128 (113-bit significand) references shared by the precision and
// hardening tests: quaternions and matrices in quad precision, the
// quaternion of a rotation vector, Rodrigues' matrix, Euler products and
// geodesic angles, all by formulas independent of rotkit's. libquadmath's
// sinq/cosq reduce their argument against pi to full precision for every
// finite double (checked against mpmath at 60 digits for 1e300, 5e299,
// DBL_MAX, 1e155, 1e22), so the references stay exact for huge angles.
#pragma once

#include <quadmath.h>

#include <Eigen/Core>

#include "rotkit/core/euler.h"
#include "rotkit/core/types.h"

namespace rotkit::test {

using Q = __float128;

struct QQuat {
  Q w, x, y, z;
};
struct QMat {
  Q m[3][3];
};

inline QQuat qmul(const QQuat& a, const QQuat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
inline QQuat qconj(const QQuat& a) { return {a.w, -a.x, -a.y, -a.z}; }
template <typename T>
QQuat to_q(const Quaternion<T>& q) {
  QQuat r{Q(q.w()), Q(q.x()), Q(q.y()), Q(q.z())};
  const Q n = sqrtq(r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z);
  return {r.w / n, r.x / n, r.y / n, r.z / n};
}
template <typename T>
QMat to_q(const Matrix3<T>& a) {
  QMat r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = Q(a(i, j));
  return r;
}
template <typename T>
Quaternion<T> to_t(const QQuat& q) {
  return Quaternion<T>(static_cast<T>(q.w), static_cast<T>(q.x), static_cast<T>(q.y), static_cast<T>(q.z));
}
template <typename T>
Matrix3<T> to_t(const QMat& a) {
  Matrix3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = static_cast<T>(a.m[i][j]);
  return r;
}

/// Quaternion of the rotation vector w (exact input, 113-bit arithmetic).
template <typename T>
QQuat ref_quat(const Vector3<T>& w) {
  const Q x = w.x(), y = w.y(), z = w.z();
  const Q theta = sqrtq(x * x + y * y + z * z);  // no overflow: quad reaches 1e4932
  if (theta == 0) return {1, 0, 0, 0};
  const Q s = sinq(theta / 2) / theta;
  return {cosq(theta / 2), s * x, s * y, s * z};
}

/// Rodrigues' formula for the rotation vector w.
template <typename T>
QMat ref_matrix(const Vector3<T>& w) {
  const Q x = w.x(), y = w.y(), z = w.z();
  const Q theta = sqrtq(x * x + y * y + z * z);
  QMat r{};
  for (int i = 0; i < 3; ++i) r.m[i][i] = 1;
  if (theta == 0) return r;
  const Q n[3] = {x / theta, y / theta, z / theta};
  const Q k[3][3] = {{0, -n[2], n[1]}, {n[2], 0, -n[0]}, {-n[1], n[0], 0}};
  const Q s = sinq(theta), c = 1 - cosq(theta);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Q kk = 0;
      for (int l = 0; l < 3; ++l) kk += k[i][l] * k[l][j];
      r.m[i][j] += s * k[i][j] + c * kk;
    }
  return r;
}

/// Quaternion of Euler angles: the product of the three axis quaternions,
/// in 113-bit arithmetic.
inline QQuat ref_quat_from_euler(const Eigen::Vector3d& angles, const EulerSequence& seq) {
  QQuat q[3];
  for (int k = 0; k < 3; ++k) {
    const Q half = Q(angles[k]) / 2;
    Q v[3] = {0, 0, 0};
    v[seq.axes[k]] = sinq(half);
    q[k] = {cosq(half), v[0], v[1], v[2]};
  }
  return seq.intrinsic ? qmul(qmul(q[0], q[1]), q[2]) : qmul(qmul(q[2], q[1]), q[0]);
}

inline Q quat_angle(const QQuat& a, const QQuat& b) {
  const QQuat d = qmul(qconj(a), b);
  return 2 * atan2q(sqrtq(d.x * d.x + d.y * d.y + d.z * d.z), fabsq(d.w));
}

inline Q matrix_angle(const QMat& a, const QMat& b) {
  Q m[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      m[i][j] = 0;
      for (int l = 0; l < 3; ++l) m[i][j] += a.m[l][i] * b.m[l][j];
    }
  const Q sx = m[2][1] - m[1][2], sy = m[0][2] - m[2][0], sz = m[1][0] - m[0][1];
  const Q sin_t = sqrtq(sx * sx + sy * sy + sz * sz) / 2;
  const Q cos_t = (m[0][0] + m[1][1] + m[2][2] - 1) / 2;
  return atan2q(sin_t, cos_t);
}

}  // namespace rotkit::test
