// Batched kernels behind rotkit.Rotation's mean / reduce / align_vectors and
// rotkit.Slerp / rotkit.RotationSpline (python/rotkit/_rotation_ops.py,
// python/rotkit/_interpolate.py): `_rotkit._rotops_*` functions on (..., 4)
// scalar-LAST quaternion buffers (scipy's storage, Rotation's `_quat`), read in
// place as C-contiguous float64 with the GIL released.
//
// Sign convention: scipy keeps the sign a product gives (q_a * q_b is not made
// canonical), and so do these kernels where scipy's result is a product
// (reduce, Slerp, RotationSpline); Rotation.as_quat() then returns what
// scipy's would. The Python side checks arguments (with scipy's messages);
// the kernels trust their shapes.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "rotkit/average/accumulator.h"
#include "rotkit/core/error.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace python {

namespace {

namespace py = pybind11;
using In = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Vec = Eigen::Vector3d;
using Mat = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// Eigen's Quaterniond stores (x, y, z, w): a scalar-last row maps directly.
Quat quat_at(const double* p) { return Quat(p[3], p[0], p[1], p[2]); }
void put_quat(double* p, const Quat& q) {
  p[0] = q.x();
  p[1] = q.y();
  p[2] = q.z();
  p[3] = q.w();
}

In vector_of(py::ssize_t n) { return In(std::vector<py::ssize_t>{n}); }

// The kernels are private (the Python side shapes their arguments), but a
// wrong call must raise, never read out of bounds: each argument's shape is
// checked, -1 standing for any extent, `at_least` for the first one.
void require_shape(const In& a, std::vector<py::ssize_t> shape, const char* name, py::ssize_t at_least = 0) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size()) && (a.ndim() == 0 || a.shape(0) >= at_least);
  for (std::size_t d = 0; ok && d < shape.size(); ++d) {
    ok = shape[d] < 0 || a.shape(static_cast<py::ssize_t>(d)) == shape[d];
  }
  if (!ok) throw InvalidInput(std::string("rotation kernel: `") + name + "` has the wrong shape");
}

// exp of a rotation vector as scipy's from_rotvec writes it: (sin(theta/2)/theta r,
// cos(theta/2)), NOT made canonical (theta > pi gives w < 0, as scipy).
// sin(h)/theta by its Taylor series 1/2 - theta^2/48 + theta^4/3840 below 1e-3
// (next term theta^6/645120 < 2e-24: full precision).
Quat quat_from_rotvec_scipy(const Vec& r) {
  const double theta = r.norm();
  const double scale = theta < 1e-3 ? 0.5 - theta * theta / 48 + theta * theta * theta * theta / 3840
                                    : std::sin(0.5 * theta) / theta;
  return Quat(std::cos(0.5 * theta), scale * r.x(), scale * r.y(), scale * r.z());
}

// scipy's as_rotvec: canonical sign first (w > 0, or w == 0 and the first
// non-zero of x, y, z positive), then theta n with theta = 2 atan2(|v|, w).
// atan2(s, w) / s has no cancellation for small s, so the quotient needs no series.
Vec rotvec_of_scipy(const Quat& q_in) {
  Quat q = q_in;
  const bool flip = q.w() < 0 || (q.w() == 0 && (q.x() < 0 || (q.x() == 0 && (q.y() < 0 || (q.y() == 0 && q.z() < 0)))));
  if (flip) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s == 0) return Vec::Zero();
  return q.vec() * (2 * std::atan2(s, q.w()) / s);
}

// Shepperd's method as scipy's from_matrix uses it (largest of the diagonal and
// the trace decides which component is computed first, that one positive),
// so that align_vectors' quaternion has scipy's sign.
Quat quat_from_orthogonal_matrix(const Mat& m) {
  const double trace = m.trace();
  const double decision[4] = {m(0, 0), m(1, 1), m(2, 2), trace};
  int choice = 0;
  for (int k = 1; k < 4; ++k) {
    if (decision[k] > decision[choice]) choice = k;
  }
  double x, y, z, w;
  if (choice == 3) {
    x = m(2, 1) - m(1, 2);
    y = m(0, 2) - m(2, 0);
    z = m(1, 0) - m(0, 1);
    w = 1 + trace;
  } else {
    const int i = choice, j = (i + 1) % 3, k = (j + 1) % 3;
    double v[3];
    v[i] = 1 - trace + 2 * m(i, i);
    v[j] = m(j, i) + m(i, j);
    v[k] = m(k, i) + m(i, k);
    x = v[0];
    y = v[1];
    z = v[2];
    w = m(k, j) - m(j, k);
  }
  Quat q(w, x, y, z);
  q.coeffs() /= q.coeffs().norm();
  return q;
}

// ---- Rotation.mean: Markley's quaternion-eigen mean per group ----
// quat (G, M, 4), weights (G, M) or None -> (G, 4) canonical. The dominant
// eigenvector of sum w q q^T minimizes sum w ||R_i - M||_F^2 (the chordal L2
// mean scipy documents: ||R_i - M||_F^2 = 8 sin^2(theta_i / 2) = 8 (1 - (q_i . m)^2)),
// through average's streaming accumulator (scale-free weights; InvalidInput
// for a group without positive weight or a NaN/Inf/negative weight).
In quat_mean_groups(const In& quat, const py::object& weights_in) {
  require_shape(quat, {-1, -1, 4}, "quat");
  const py::ssize_t groups = quat.shape(0), members = quat.shape(1);
  In weights;
  const bool weighted = !weights_in.is_none();
  if (weighted) {
    weights = weights_in.cast<In>();
    require_shape(weights, {groups, members}, "weights");
  }
  In out(std::vector<py::ssize_t>{groups, 4});
  const double* q = quat.data();
  const double* w = weighted ? weights.data() : nullptr;
  double* o = out.mutable_data();
  {
    py::gil_scoped_release released;
    for (py::ssize_t g = 0; g < groups; ++g) {
      // Rotation's quaternions are unit (from_quat normalizes): the norm check cannot fire.
      average::QuaternionEigenAccumulator accumulator(0.5);
      for (py::ssize_t i = 0; i < members; ++i) {
        const py::ssize_t k = g * members + i;
        accumulator.add(quat_at(q + 4 * k), w ? w[k] : 1.0);
      }
      put_quat(o + 4 * g, accumulator.result().rotation);
    }
  }
  return out;
}

// ---- Rotation.reduce ----
// For each p (N, 4): the l in left (L, 4), r in right (R, 4) maximizing
// |scalar(l p r)| (the smallest angle of l p r), first maximum in l-major
// order (scipy's argmax over the flattened (l, r) table). Brute force: O(N L R).
py::tuple reduce_kernel(const In& p_in, const In& l_in, const In& r_in) {
  require_shape(p_in, {-1, 4}, "p");
  require_shape(l_in, {-1, 4}, "left", 1);
  require_shape(r_in, {-1, 4}, "right", 1);
  const py::ssize_t n = p_in.shape(0), nl = l_in.shape(0), nr = r_in.shape(0);
  In out(std::vector<py::ssize_t>{n, 4});
  py::array_t<std::int64_t> li(n), ri(n);
  const double *p = p_in.data(), *l = l_in.data(), *r = r_in.data();
  double* o = out.mutable_data();
  std::int64_t *lo = li.mutable_data(), *ro = ri.mutable_data();
  {
    py::gil_scoped_release released;
    std::vector<Quat> lefts(static_cast<std::size_t>(nl)), rights(static_cast<std::size_t>(nr));
    for (py::ssize_t j = 0; j < nl; ++j) lefts[static_cast<std::size_t>(j)] = quat_at(l + 4 * j);
    for (py::ssize_t k = 0; k < nr; ++k) rights[static_cast<std::size_t>(k)] = quat_at(r + 4 * k);
    for (py::ssize_t i = 0; i < n; ++i) {
      const Quat pi = quat_at(p + 4 * i);
      double best = -1;
      py::ssize_t best_l = 0, best_r = 0;
      for (py::ssize_t j = 0; j < nl; ++j) {
        const Quat lp = lefts[static_cast<std::size_t>(j)] * pi;
        for (py::ssize_t k = 0; k < nr; ++k) {
          const Quat& rk = rights[static_cast<std::size_t>(k)];
          // scalar part of (l p) r
          const double s = std::abs(lp.w() * rk.w() - lp.vec().dot(rk.vec()));
          if (s > best) {
            best = s;
            best_l = j;
            best_r = k;
          }
        }
      }
      put_quat(o + 4 * i, lefts[static_cast<std::size_t>(best_l)] * (pi * rights[static_cast<std::size_t>(best_r)]));
      lo[i] = best_l;
      ro[i] = best_r;
    }
  }
  return py::make_tuple(out, li, ri);
}

// ---- Rotation.align_vectors (scipy's definition; C maps b to a) ----
// Kabsch / SVD of B = sum w_i a_i b_i^T; rssd = sqrt(sum w |a_i - C b_i|^2)
// with s' the determinant-corrected singular values; sensitivity as scipy's
// notes (Markley's covariance up to the noise variance):
// mean(w) / zeta (kappa I + B B^T), zeta = (s0+s1)(s1+s2)(s2+s0), kappa = s0 s1 + s1 s2 + s2 s0.
// Returns (quat xyzw, rssd, sensitivity (3, 3), poorly_defined).
// GCC 12 reports m_singularValues[2] of a fixed-size JacobiSVD as maybe
// uninitialized after compute() (a false positive of its inliner: compute()
// writes all three); silenced for this function only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
py::tuple align_svd(const In& a_in, const In& b_in, const In& w_in) {
  require_shape(a_in, {-1, 3}, "a", 1);
  const py::ssize_t n = a_in.shape(0);
  require_shape(b_in, {n, 3}, "b");
  require_shape(w_in, {n}, "weights");
  const double *a = a_in.data(), *b = b_in.data(), *w = w_in.data();
  Mat big_b = Mat::Zero();
  double weight_sum = 0;
  Quat q;
  double rssd;
  Mat sensitivity;
  bool poorly_defined;
  {
    py::gil_scoped_release released;
    for (py::ssize_t i = 0; i < n; ++i) {
      const Vec ai(a + 3 * i), bi(b + 3 * i);
      big_b.noalias() += (w[i] * ai) * bi.transpose();
      weight_sum += w[i];
    }
    const Eigen::JacobiSVD<Mat> svd(big_b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat u = svd.matrixU();
    const Mat v = svd.matrixV();
    Vec s = svd.singularValues();
    if ((u * v.transpose()).determinant() < 0) {
      s[2] = -s[2];
      u.col(2) = -u.col(2);
    }
    Mat c = u * v.transpose();
    poorly_defined = s[1] + s[2] < 1e-16 * s[0];
    // One Newton step on SO(3) polishes the SVD's rotation: at the optimum
    // S = C^T B is symmetric; C exp(d) with ((tr S) I - sym S) d = vee(S - S^T)
    // cancels skew(S) to first order (d/dd skew(exp(-d) S) = -[((tr S) I - S) d]_x / 2
    // for symmetric S). The SVD's singular vectors carry an error ~ eps s0 / (s1 - s2)
    // when the weights span many orders of magnitude (an almost infinite weight:
    // 2e-9 rad from Eigen's Jacobi SVD at 1e10 : 1), while S's skew part is exact
    // to rounding in those directions; (tr S) I - S has eigenvalues s_i + s_j >= s1 + s2,
    // so the step is taken only when that is well away from 0 and the step is a
    // correction (|d| < 1e-6 rad), never a jump.
    if (!poorly_defined) {
      const Mat sm = c.transpose() * big_b;
      const Vec skew_part(sm(2, 1) - sm(1, 2), sm(0, 2) - sm(2, 0), sm(1, 0) - sm(0, 1));
      const Mat hessian = sm.trace() * Mat::Identity() - 0.5 * (sm + sm.transpose());
      const Vec d = hessian.partialPivLu().solve(skew_part);
      if (d.allFinite() && d.norm() < 1e-6) c = c * so3::exp(d);
    }
    // rssd from the residuals themselves, a second pass: scipy's
    // sum w (|a|^2 + |b|^2) - 2 sum s cancels to ~sqrt(eps) |a| for data that
    // fit exactly (3e-8 instead of 0), the formula's rounding, not the data's.
    double ssd = 0;
    for (py::ssize_t i = 0; i < n; ++i) {
      ssd += w[i] * (Vec(a + 3 * i) - c * Vec(b + 3 * i)).squaredNorm();
    }
    rssd = std::sqrt(ssd);
    const double zeta = (s[0] + s[1]) * (s[1] + s[2]) * (s[2] + s[0]);
    const double kappa = s[0] * s[1] + s[1] * s[2] + s[2] * s[0];
    sensitivity = (weight_sum / static_cast<double>(n)) / zeta * (kappa * Mat::Identity() + big_b * big_b.transpose());
    q = quat_from_orthogonal_matrix(c);
  }
  In quat = vector_of(4);
  put_quat(quat.mutable_data(), q);
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> sens_rows = sensitivity;
  In sens(std::vector<py::ssize_t>{3, 3});
  std::copy(sens_rows.data(), sens_rows.data() + 9, sens.mutable_data());
  return py::make_tuple(quat, rssd, sens, poorly_defined);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

// The infinite-weight (align-constrain) case: pair `primary` aligned exactly by
// the shortest rotation, then the rotation about a_primary best aligning the
// other pairs (a 2-D Wahba problem, closed form by atan2), as scipy documents.
// `zero_primary_in_rssd`: the primary's term is dropped from rssd (an infinite
// weight; a lone finite-weight pair keeps its weight).
py::tuple align_primary(const In& a_in, const In& b_in, const In& w_in, py::ssize_t primary, bool zero_primary_in_rssd) {
  require_shape(a_in, {-1, 3}, "a", 1);
  const py::ssize_t n = a_in.shape(0);
  require_shape(b_in, {n, 3}, "b");
  require_shape(w_in, {n}, "weights");
  if (primary < 0 || primary >= n) throw InvalidInput("rotation kernel: `primary` is out of range");
  const double *a = a_in.data(), *b = b_in.data(), *w = w_in.data();
  Vec a_pri(a + 3 * primary), b_pri(b + 3 * primary);
  const double a_norm = a_pri.norm(), b_norm = b_pri.norm();
  if (a_norm == 0 || b_norm == 0) throw InvalidInput("Cannot align zero length primary vectors");
  a_pri /= a_norm;
  b_pri /= b_norm;
  Quat q_opt;
  double rssd = 0;
  {
    py::gil_scoped_release released;
    // The shortest rotation from b_pri to a_pri: angle theta = atan2(|b x a|, b . a)
    // about n = (b x a) / |b x a|; half-angle trig of the atan2 angle keeps full
    // precision at 0 and pi. Antiparallel pairs have no unique axis: scipy's
    // choice, orthogonal to a_pri from its smallest component.
    const Vec cross = b_pri.cross(a_pri);
    const double cross_norm = cross.norm();
    const double theta = std::atan2(cross_norm, a_pri.dot(b_pri));
    Vec axis;
    if (cross_norm == 0 && theta > 1) {
      int i = 0;
      for (int k = 1; k < 3; ++k) {
        if (std::abs(a_pri[k]) < std::abs(a_pri[i])) i = k;
      }
      axis = Vec::Zero();
      axis[(i + 2) % 3] = a_pri[(i + 1) % 3];
      axis[(i + 1) % 3] = -a_pri[(i + 2) % 3];
      axis.normalize();
    } else if (cross_norm == 0) {
      axis = Vec::UnitX();  // theta == 0: any axis, sin(theta/2) = 0
    } else {
      axis = cross / cross_norm;
    }
    const Quat q_pri(std::cos(0.5 * theta), std::sin(0.5 * theta) * axis.x(), std::sin(0.5 * theta) * axis.y(),
                     std::sin(0.5 * theta) * axis.z());
    q_opt = q_pri;
    if (n > 1) {
      const Mat r_pri = q_pri.toRotationMatrix();
      double sin_sum = 0, cos_sum = 0;
      for (py::ssize_t i = 0; i < n; ++i) {
        if (i == primary) continue;
        const Vec ai(a + 3 * i);
        const Vec ci = r_pri * Vec(b + 3 * i);
        sin_sum += w[i] * ci.cross(ai).dot(a_pri);
        cos_sum += w[i] * (ci.dot(ai) - ci.dot(a_pri) * ai.dot(a_pri));
      }
      const double phi = std::atan2(sin_sum, cos_sum);
      q_opt = quat_from_rotvec_scipy(phi * a_pri) * q_pri;
    }
    const Mat r_opt = q_opt.toRotationMatrix();
    double ssd = 0;
    for (py::ssize_t i = 0; i < n; ++i) {
      if (i == primary && zero_primary_in_rssd) continue;
      ssd += w[i] * (Vec(a + 3 * i) - r_opt * Vec(b + 3 * i)).squaredNorm();
    }
    rssd = std::sqrt(ssd);
  }
  In quat = vector_of(4);
  put_quat(quat.mutable_data(), q_opt);
  return py::make_tuple(quat, rssd);
}

// ---- Slerp ----
// rotvec of q_k^-1 q_{k+1} for consecutive rows (scipy's as_rotvec: |r| <= pi).
In relative_rotvecs(const In& quat) {
  require_shape(quat, {-1, 4}, "quat");
  const py::ssize_t n = quat.shape(0);
  const py::ssize_t m = n > 0 ? n - 1 : 0;
  In out(std::vector<py::ssize_t>{m, 3});
  const double* q = quat.data();
  double* o = out.mutable_data();
  {
    py::gil_scoped_release released;
    for (py::ssize_t k = 0; k < m; ++k) {
      const Vec r = rotvec_of_scipy(quat_at(q + 4 * k).conjugate() * quat_at(q + 4 * (k + 1)));
      o[3 * k] = r.x();
      o[3 * k + 1] = r.y();
      o[3 * k + 2] = r.z();
    }
  }
  return out;
}

// q_k exp(alpha r_k), k the segment of t (t_k <= t <= t_{k+1}; t_0 in segment
// 0, as scipy's searchsorted), alpha = (t - t_k) / (t_{k+1} - t_k). The Python
// side has checked every t to lie in [t_0, t_n].
In slerp_eval(const In& times_in, const In& keys_in, const In& rotvecs_in, const In& t_in) {
  require_shape(times_in, {-1}, "times", 2);
  const py::ssize_t n = times_in.shape(0);
  require_shape(keys_in, {n, 4}, "keys");
  require_shape(rotvecs_in, {n - 1, 3}, "rotvecs");
  require_shape(t_in, {-1}, "t");
  const py::ssize_t m = t_in.shape(0);
  In out(std::vector<py::ssize_t>{m, 4});
  const double *times = times_in.data(), *keys = keys_in.data(), *rv = rotvecs_in.data(), *t = t_in.data();
  double* o = out.mutable_data();
  {
    py::gil_scoped_release released;
    for (py::ssize_t i = 0; i < m; ++i) {
      // searchsorted(side='left') - 1, with t_0 itself in segment 0
      py::ssize_t k = static_cast<py::ssize_t>(std::lower_bound(times, times + n, t[i]) - times) - 1;
      k = std::min(std::max<py::ssize_t>(k, 0), n - 2);
      const double alpha = (t[i] - times[k]) / (times[k + 1] - times[k]);
      const Vec r(rv + 3 * k);
      put_quat(o + 4 * i, quat_at(keys + 4 * k) * quat_from_rotvec_scipy(alpha * r));
    }
  }
  return out;
}

// ---- RotationSpline (scipy's algorithm: cubic rotation vectors per segment,
// C2 angular rate; "Smooth Attitude Interpolation", N. Mayorov, scipy #10029) ----

// The coefficients of the quadratic term of the angular acceleration,
// d/dt (J_r(r)) r' = (r . r') (k1 (r x r') + k2 r x (r x r')) + k3 r' x (r x r'),
//   k1 = (2 (1 - cos t) - t sin t) / t^4,  k2 = (3 sin t - t cos t - 2 t) / t^5,
//   k3 = (t - sin t) / t^3,
// each by its Taylor series below theta = 2 (the closed forms cancel as theta
// -> 0: k2 loses all digits near 1e-4, where scipy switches to a two-term series).
// Series from sin and cos: k1 = sum_{m>=2} (-1)^m (1/(2m-1)! - 2/(2m)!) t^(2m-4),
// k2 = sum_{n>=2} (-1)^n (3/(2n+1)! - 1/(2n)!) t^(2n-4),
// k3 = sum_{n>=1} (-1)^(n+1) t^(2n-2) / (2n+1)!. 16 terms: at theta = 2 the
// first omitted term is below 4^16 / 33! ~ 5e-27.
struct NonlinearCoefficients {
  double k1, k2, k3;
};
// The series' coefficients, built once (j-th: the coefficient of theta^(2j)).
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

NonlinearCoefficients nonlinear_coefficients(double theta) {
  NonlinearCoefficients c{};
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

Vec nonlinear_term(const Vec& r, const Vec& r_dot) {
  const NonlinearCoefficients c = nonlinear_coefficients(r.norm());
  const double dp = r.dot(r_dot);
  const Vec cp = r.cross(r_dot);
  return dp * (c.k1 * cp + c.k2 * r.cross(cp)) + c.k3 * r_dot.cross(cp);
}

// Fits the spline: returns coefficients (N-1, 3, 3) (c3 t^3 + c2 t^2 + c1 t in
// local time t - t_k, rows c3, c2, c1) as scipy's PPoly holds them. The angular
// rates at the interior knots solve the C2 conditions, a block-tridiagonal
// system linear but for the acceleration's quadratic term, which is iterated
// (scipy: at most 10 times, to |delta| < 1e-9 (1 + |rate|)); each solve by block
// Thomas elimination with 3x3 LU blocks (the system is block diagonally
// dominant: diagonal 4 (1/dt_k + 1/dt_{k+1}) against 2 |J| / dt with |J| <= pi/2).
In spline_fit(const In& times_in, const In& keys_in) {
  require_shape(times_in, {-1}, "times", 2);
  const py::ssize_t n = times_in.shape(0);
  require_shape(keys_in, {n, 4}, "keys");
  const py::ssize_t segments = n - 1;
  const double *times = times_in.data(), *keys = keys_in.data();
  In out(std::vector<py::ssize_t>{segments, 3, 3});
  double* o = out.mutable_data();
  {
    py::gil_scoped_release released;
    const auto s = static_cast<std::size_t>(segments);
    std::vector<Vec> rv(s), rate(s), rv_dot(s);
    std::vector<double> dt(s);
    for (std::size_t k = 0; k < s; ++k) {
      rv[k] = rotvec_of_scipy(quat_at(keys + 4 * k).conjugate() * quat_at(keys + 4 * (k + 1)));
      dt[k] = times[k + 1] - times[k];
      rate[k] = rv[k] / dt[k];
    }
    if (segments == 1) {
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
      // R[k], k < m: rate at knot k + 1; R[s - 1] = rate_last (fixed).
      std::vector<Vec> r_cur(s);
      for (std::size_t k = 0; k < s; ++k) r_cur[k] = rate[k];
      std::vector<Mat> c_prime(m);
      std::vector<Vec> d_prime(m), b(m), x(m);
      for (int iteration = 0; iteration < 10; ++iteration) {
        for (std::size_t j = 0; j < m; ++j) b[j] = b0[j] - nonlinear_term(rv[j], to_rv_dot[j] * r_cur[j]);
        // block Thomas: row j has L_j = 2 J_r(r_j)/dt_j (j >= 1), D_j = 4 (1/dt_j + 1/dt_{j+1}) I,
        // U_j = 2 J_r^-1(r_{j+1})/dt_{j+1} (j < m - 1).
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
    for (std::size_t k = 0; k < s; ++k) {
      const double h = dt[k];
      const Vec c3 = (-2 * rv[k] + h * rate[k] + h * rv_dot[k]) / (h * h * h);
      const Vec c2 = (3 * rv[k] - 2 * h * rate[k] - h * rv_dot[k]) / (h * h);
      const Vec c1 = rate[k];
      for (int d = 0; d < 3; ++d) {
        o[9 * k + d] = c3[d];
        o[9 * k + 3 + d] = c2[d];
        o[9 * k + 6 + d] = c1[d];
      }
    }
  }
  return out;
}

// Evaluates the spline at t (M,): order 0 -> quaternions (M, 4) q_k exp(r(t)),
// 1 -> angular rate J_r(r) r', 2 -> angular acceleration J_r(r) r'' + the
// quadratic term (rad/s, rad/s^2, in the body frame of the interpolated
// rotation, as scipy). Segment k: t_k <= t < t_{k+1} (searchsorted side='right'),
// clamped to the first / last segment outside [t_0, t_n] (the cubic extrapolates, as PPoly).
In spline_eval(const In& times_in, const In& keys_in, const In& coeff_in, const In& t_in, int order) {
  require_shape(times_in, {-1}, "times", 2);
  const py::ssize_t n = times_in.shape(0);
  require_shape(keys_in, {n, 4}, "keys");
  require_shape(coeff_in, {n - 1, 3, 3}, "coefficients");
  require_shape(t_in, {-1}, "t");
  if (order < 0 || order > 2) throw InvalidInput("rotation kernel: `order` must be 0, 1 or 2");
  const py::ssize_t m = t_in.shape(0);
  In out(std::vector<py::ssize_t>{m, order == 0 ? 4 : 3});
  const double *times = times_in.data(), *keys = keys_in.data(), *coeff = coeff_in.data(), *t = t_in.data();
  double* o = out.mutable_data();
  {
    py::gil_scoped_release released;
    for (py::ssize_t i = 0; i < m; ++i) {
      py::ssize_t k = static_cast<py::ssize_t>(std::upper_bound(times, times + n, t[i]) - times) - 1;
      k = std::min(std::max<py::ssize_t>(k, 0), n - 2);
      const double tau = t[i] - times[k];
      const Vec c3(coeff + 9 * k), c2(coeff + 9 * k + 3), c1(coeff + 9 * k + 6);
      const Vec r = ((c3 * tau + c2) * tau + c1) * tau;
      if (order == 0) {
        put_quat(o + 4 * i, quat_at(keys + 4 * k) * quat_from_rotvec_scipy(r));
        continue;
      }
      const Vec r_dot = (3 * c3 * tau + 2 * c2) * tau + c1;
      Vec value;
      if (order == 1) {
        value = so3::right_jacobian(r) * r_dot;
      } else {
        const Vec r_ddot = 6 * c3 * tau + 2 * c2;
        value = so3::right_jacobian(r) * r_ddot + nonlinear_term(r, r_dot);
      }
      o[3 * i] = value.x();
      o[3 * i + 1] = value.y();
      o[3 * i + 2] = value.z();
    }
  }
  return out;
}

}  // namespace

void bind_rotation_ops(py::module_& m) {
  m.def("_rotops_quat_mean", &quat_mean_groups, py::arg("quat"), py::arg("weights"),
        "(G, M, 4) xyzw, (G, M) weights or None -> (G, 4): Markley's mean of each group (canonical).");
  m.def("_rotops_reduce", &reduce_kernel, py::arg("p"), py::arg("left"), py::arg("right"),
        "(N, 4), (L, 4), (R, 4) xyzw -> (l p r (N, 4), l index (N,), r index (N,)) of the smallest angle.");
  m.def("_rotops_align_svd", &align_svd, py::arg("a"), py::arg("b"), py::arg("weights"),
        "scipy's align_vectors by SVD: (quat xyzw, rssd, sensitivity, poorly_defined).");
  m.def("_rotops_align_primary", &align_primary, py::arg("a"), py::arg("b"), py::arg("weights"), py::arg("primary"),
        py::arg("zero_primary_in_rssd"), "scipy's align_vectors with a primary pair: (quat xyzw, rssd).");
  m.def("_rotops_relative_rotvecs", &relative_rotvecs, py::arg("quat"),
        "(N, 4) xyzw -> (N-1, 3): rotation vectors of q_k^-1 q_{k+1} (|r| <= pi).");
  m.def("_rotops_slerp_eval", &slerp_eval, py::arg("times"), py::arg("keys"), py::arg("rotvecs"), py::arg("t"),
        "Slerp at t (checked to lie within times) -> (M, 4) xyzw.");
  m.def("_rotops_spline_fit", &spline_fit, py::arg("times"), py::arg("keys"),
        "RotationSpline coefficients (N-1, 3, 3) for keyframes (N, 4) xyzw at strictly increasing times.");
  m.def("_rotops_spline_eval", &spline_eval, py::arg("times"), py::arg("keys"), py::arg("coefficients"), py::arg("t"),
        py::arg("order"), "RotationSpline at t: order 0 quaternions (M, 4), 1 rates (M, 3), 2 accelerations (M, 3).");
}

}  // namespace python
}  // namespace rotkit
