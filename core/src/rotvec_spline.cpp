#include "rotkit/core/rotvec_spline.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "rotkit/core/error.h"
#include "rotkit/core/scipy_convention.h"
#include "rotkit/core/so3.h"

namespace rotkit {

namespace {

using Vec = Eigen::Vector3d;
using Mat = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using scipy_convention::quat_from_xyzw;
using scipy_convention::write_xyzw;


// The series' coefficients, built once (j-th: the coefficient of theta^(2j)),
// from those of sin and cos:
//   k1 = sum_{m>=2} (-1)^m (1/(2m-1)! - 2/(2m)!) t^(2m-4),
//   k2 = sum_{n>=2} (-1)^n (3/(2n+1)! - 1/(2n)!) t^(2n-4),
//   k3 = sum_{n>=1} (-1)^(n+1) t^(2n-2) / (2n+1)!.
// 16 terms: at theta = 2 the first omitted term is below 4^16 / 33! ~ 5e-27.
struct SeriesTables {
  double k1[16], k2[16], k3[16];
  SeriesTables() {
    double factorial[40];
    factorial[0] = 1;
    for (int i = 1; i < 40; ++i) factorial[i] = factorial[i - 1] * i;
    for (int j = 0; j < 16; ++j) {
      const double sign = (j % 2 == 0) ? 1.0 : -1.0;
      const int m = j + 2;  // k1, k2: index from 2
      k1[j] = sign * (1 / factorial[2 * m - 1] - 2 / factorial[2 * m]);
      k2[j] = sign * (3 / factorial[2 * m + 1] - 1 / factorial[2 * m]);
      k3[j] = sign / factorial[2 * j + 3];
    }
  }
};

void check_keyframe_count(std::size_t n, const char* what) {
  if (n < 2) throw InvalidInput(std::string(what) + ": at least 2 keyframes are needed");
}

}  // namespace

AccelerationCoefficients rotvec_acceleration_coefficients(double theta) {
  AccelerationCoefficients c{0, 0, 0};
  if (theta < 2) {
    static const SeriesTables tables;
    const double t2 = theta * theta;
    for (int j = 15; j >= 0; --j) {  // Horner in theta^2
      c.k1 = c.k1 * t2 + tables.k1[j];
      c.k2 = c.k2 * t2 + tables.k2[j];
      c.k3 = c.k3 * t2 + tables.k3[j];
    }
  } else {
    const double s = std::sin(theta), co = std::cos(theta);
    c.k1 = (2 * (1 - co) - theta * s) / std::pow(theta, 4);
    c.k2 = (3 * s - theta * co - 2 * theta) / std::pow(theta, 5);
    c.k3 = (theta - s) / std::pow(theta, 3);
  }
  return c;
}

Eigen::Vector3d rotvec_acceleration_term(const Eigen::Vector3d& r, const Eigen::Vector3d& r_dot) {
  const AccelerationCoefficients c = rotvec_acceleration_coefficients(r.norm());
  const double dp = r.dot(r_dot);
  const Vec cp = r.cross(r_dot);
  return dp * (c.k1 * cp + c.k2 * r.cross(cp)) + c.k3 * r_dot.cross(cp);
}

void keyframe_rotvecs(const double* keys, std::size_t n, double* out) {
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Vec r = scipy_convention::rotvec_from_quat_canonical(Quat(quat_from_xyzw(keys + 4 * k).conjugate() *
                                                                    quat_from_xyzw(keys + 4 * (k + 1))));
    Eigen::Map<Vec>(out + 3 * k) = r;
  }
}

void slerp_evaluate(const double* times, const double* keys, const double* rv, std::size_t n, const double* t,
                    std::size_t m, double* out) {
  check_keyframe_count(n, "slerp");
  const std::ptrdiff_t last = static_cast<std::ptrdiff_t>(n) - 2;
  for (std::size_t i = 0; i < m; ++i) {
    // searchsorted(side='left') - 1, with t_0 itself in segment 0
    std::ptrdiff_t k = (std::lower_bound(times, times + n, t[i]) - times) - 1;
    k = std::min(std::max<std::ptrdiff_t>(k, 0), last);
    const double alpha = (t[i] - times[k]) / (times[k + 1] - times[k]);
    const Vec r(rv + 3 * k);
    write_xyzw(out + 4 * i, quat_from_xyzw(keys + 4 * k) * scipy_convention::quat_from_rotvec(Vec(alpha * r)));
  }
}

// The rates at the interior knots solve the C2 conditions: row j (knot j + 1)
// has L_j = 2 J_r(r_j) / dt_j, D_j = 4 (1/dt_j + 1/dt_{j+1}) I and
// U_j = 2 J_r^-1(r_{j+1}) / dt_{j+1}; the system is block diagonally dominant
// (4 (1/dt_k + 1/dt_{k+1}) against 2 |J| / dt with |J| <= pi/2), so block
// Thomas elimination with 3x3 LU blocks needs no pivoting across blocks.
void rotvec_spline_fit(const double* times, const double* keys, std::size_t n, double* o) {
  check_keyframe_count(n, "rotation spline");
  const std::size_t s = n - 1;
  std::vector<Vec> rv(s), rate(s), rv_dot(s);
  std::vector<double> dt(s);
  keyframe_rotvecs(keys, n, rv[0].data());
  for (std::size_t k = 0; k < s; ++k) {
    dt[k] = times[k + 1] - times[k];
    rate[k] = rv[k] / dt[k];
  }
  if (s == 1) {
    rv_dot[0] = rate[0];
  } else {
    std::vector<Mat> to_rv_dot(s), to_rate(s);  // J_r^-1(r_k) and J_r(r_k)
    for (std::size_t k = 0; k < s; ++k) {
      to_rv_dot[k] = so3::right_jacobian_inverse(rv[k]);
      to_rate[k] = so3::right_jacobian(rv[k]);
    }
    const std::size_t m = s - 1;  // unknowns: rates at knots 1 .. n-2
    const Vec rate_first = rate[0], rate_last = rate[s - 1];
    std::vector<Vec> b0(m);
    for (std::size_t j = 0; j < m; ++j) {
      b0[j] = 6 * (rv[j] / (dt[j] * dt[j]) + rv[j + 1] / (dt[j + 1] * dt[j + 1]));
    }
    b0[0] -= 2 / dt[0] * (to_rate[0] * rate_first);
    b0[m - 1] -= 2 / dt[s - 1] * (to_rv_dot[s - 1] * rate_last);
    // r_cur[k], k < m: rate at knot k + 1; r_cur[s - 1] = rate_last (fixed).
    std::vector<Vec> r_cur(rate);
    std::vector<Mat> c_prime(m);
    std::vector<Vec> d_prime(m), b(m), x(m);
    for (int iteration = 0; iteration < 10; ++iteration) {
      for (std::size_t j = 0; j < m; ++j) b[j] = b0[j] - rotvec_acceleration_term(rv[j], to_rv_dot[j] * r_cur[j]);
      for (std::size_t j = 0; j < m; ++j) {
        Mat diag = 4 * (1 / dt[j] + 1 / dt[j + 1]) * Mat::Identity();
        Vec rhs = b[j];
        if (j > 0) {
          const Mat lower = 2 * to_rate[j] / dt[j];
          diag -= lower * c_prime[j - 1];
          rhs -= lower * d_prime[j - 1];
        }
        const Eigen::PartialPivLU<Mat> lu(diag);
        if (j + 1 < m) c_prime[j] = lu.solve(Mat(2 * to_rv_dot[j + 1] / dt[j + 1]));
        d_prime[j] = lu.solve(rhs);
      }
      x[m - 1] = d_prime[m - 1];
      for (std::size_t j = m - 1; j-- > 0;) x[j] = d_prime[j] - c_prime[j] * x[j + 1];
      bool converged = true;
      for (std::size_t j = 0; j < m; ++j) {
        const Vec delta = (x[j] - r_cur[j]).cwiseAbs();
        if (!(delta.array() < 1e-9 * (1 + x[j].array().abs())).all()) converged = false;
        r_cur[j] = x[j];
      }
      if (converged) break;
    }
    for (std::size_t k = 0; k < s; ++k) rv_dot[k] = to_rv_dot[k] * r_cur[k];
    rate[0] = rate_first;
    for (std::size_t k = 1; k < s; ++k) rate[k] = r_cur[k - 1];
  }
  // The cubic Hermite segment with r(0) = 0, r'(0) = rate_k, r(h) = r_k, r'(h) = rv_dot_k.
  for (std::size_t k = 0; k < s; ++k) {
    const double h = dt[k];
    Eigen::Map<Vec>(o + 9 * k) = (-2 * rv[k] + h * rate[k] + h * rv_dot[k]) / (h * h * h);
    Eigen::Map<Vec>(o + 9 * k + 3) = (3 * rv[k] - 2 * h * rate[k] - h * rv_dot[k]) / (h * h);
    Eigen::Map<Vec>(o + 9 * k + 6) = rate[k];
  }
}

void rotvec_spline_evaluate(const double* times, const double* keys, const double* coeff, std::size_t n,
                            const double* t, std::size_t m, int order, double* o) {
  check_keyframe_count(n, "rotation spline");
  if (order < 0 || order > 2) throw InvalidInput("rotation spline: the derivative order must be 0, 1 or 2");
  const std::ptrdiff_t last = static_cast<std::ptrdiff_t>(n) - 2;
  for (std::size_t i = 0; i < m; ++i) {
    std::ptrdiff_t k = (std::upper_bound(times, times + n, t[i]) - times) - 1;
    k = std::min(std::max<std::ptrdiff_t>(k, 0), last);
    const double tau = t[i] - times[k];
    const Vec c3(coeff + 9 * k), c2(coeff + 9 * k + 3), c1(coeff + 9 * k + 6);
    const Vec r = ((c3 * tau + c2) * tau + c1) * tau;
    if (order == 0) {
      write_xyzw(o + 4 * i, quat_from_xyzw(keys + 4 * k) * scipy_convention::quat_from_rotvec(r));
      continue;
    }
    const Vec r_dot = (3 * c3 * tau + 2 * c2) * tau + c1;
    Vec value;
    if (order == 1) {
      value = so3::right_jacobian(r) * r_dot;
    } else {
      const Vec r_ddot = 6 * c3 * tau + 2 * c2;
      value = so3::right_jacobian(r) * r_ddot + rotvec_acceleration_term(r, r_dot);
    }
    Eigen::Map<Vec>(o + 3 * i) = value;
  }
}

}  // namespace rotkit
