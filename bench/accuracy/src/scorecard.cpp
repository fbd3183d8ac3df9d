#include "rotkit/bench/scorecard.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <random>
#include <sstream>
#include <vector>

#include <ceres/rotation.h>
#include <Eigen/Dense>

#include "rotkit/average/mean.h"
#include "rotkit/bench/report.h"
#include "rotkit/bench/statistics.h"
#include "rotkit/bench/sweep.h"
#include "rotkit/core/convert.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/random.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace bench {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kInputs = 1024;

// Keeps the compiler from discarding a result (the Google Benchmark idiom).
template <typename T>
inline void escape(const T& value) {
  asm volatile("" : : "g"(&value) : "memory");
}

// Best-of-`repeats` time per call of f(i), i cycling over the inputs.
template <typename F>
double ns_per_call(F&& f, bool quick) {
  const double min_seconds = quick ? 0.002 : 0.03;
  const int repeats = quick ? 2 : 5;
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    long calls = 0;
    const auto t0 = std::chrono::steady_clock::now();
    double elapsed = 0;
    do {
      for (int i = 0; i < kInputs; ++i) f(i);
      calls += kInputs;
      elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    } while (elapsed < min_seconds);
    best = std::min(best, elapsed / static_cast<double>(calls));
  }
  return best * 1e9;
}

std::string f(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}
std::string ns(double v) { return v < 10 ? f("%.1f", v) : f("%.0f", v); }
std::string sci(double v) { return std::isfinite(v) ? f("%.1e", v) : "-"; }

const EulerSequence kZyx = EulerSequence::parse("ZYX");

Eigen::Vector3d euler_of(const Eigen::Quaterniond& q) { return euler_from_quat(q, kZyx).angles; }
Eigen::Quaterniond quat_of_euler(const Eigen::Vector3d& a) { return quat_from_euler(a, kZyx); }

struct AxisAngle4 {
  Eigen::Vector3d axis;
  double angle;
};
AxisAngle4 aa_of(const Eigen::Quaterniond& q) {
  const auto a = axis_angle_from_quat(q);
  return {a.axis, a.angle};
}
Eigen::Quaterniond quat_of_aa(const AxisAngle4& a) { return quat_from_axis_angle(a.axis, a.angle); }

// Rodrigues: v cos + (k x v) sin + k (k . v)(1 - cos).
Eigen::Vector3d rodrigues(const Eigen::Vector3d& k, double angle, const Eigen::Vector3d& v) {
  const double c = std::cos(angle), s = std::sin(angle);
  return v * c + k.cross(v) * s + k * (k.dot(v) * (1 - c));
}

// Long double reference powers of a step rotation.
using QuatL = Eigen::Quaternion<long double>;
double angle_to_reference(const Eigen::Quaterniond& q, const QuatL& ref) {
  const QuatL d = ref.conjugate() * q.cast<long double>().normalized();
  return static_cast<double>(2.0L * std::atan2(d.vec().norm(), std::abs(d.w())));
}

// The random inputs every timing cycles over (seeded: the same every run).
struct Inputs {
  std::vector<Eigen::Quaterniond> qa, qb;
  std::vector<Eigen::Matrix3d> ma, mb;
  std::vector<Eigen::Matrix3d> mperturbed;  ///< ma + 1e-6 noise: to be projected back
  std::vector<Eigen::Vector3d> ea, eb, wa, wb;  ///< Euler angles, rotation vectors of qa, qb
  std::vector<AxisAngle4> aa, ab;
  std::vector<Eigen::Vector3d> pts;
  /// Clustered readings (5 degrees per axis about one rotation), as averaging
  /// is used; spread-out sets cost more to diagnose.
  std::vector<Eigen::Quaterniond> cluster;
  std::vector<Eigen::Matrix3d> cluster_m;
  std::vector<Eigen::Vector3d> cluster_e, cluster_w;
  std::vector<AxisAngle4> cluster_aa;
  std::vector<Eigen::Quaterniond> qunnorm;  ///< qa off unit norm by ~1e-6
};

Inputs make_inputs() {
  Inputs in;
  for (auto* v : {&in.qa, &in.qb, &in.cluster, &in.qunnorm}) v->resize(kInputs);
  for (auto* v : {&in.ma, &in.mb, &in.mperturbed, &in.cluster_m}) v->resize(kInputs);
  for (auto* v : {&in.ea, &in.eb, &in.wa, &in.wb, &in.pts, &in.cluster_e, &in.cluster_w}) v->resize(kInputs);
  for (auto* v : {&in.aa, &in.ab, &in.cluster_aa}) v->resize(kInputs);
  std::mt19937_64 rng(20261212);
  std::normal_distribution<double> normal(0, 1);
  for (int i = 0; i < kInputs; ++i) {
    in.qa[i] = uniform_rotation(rng);
    in.qb[i] = uniform_rotation(rng);
    in.ma[i] = in.qa[i].toRotationMatrix();
    in.mb[i] = in.qb[i].toRotationMatrix();
    Eigen::Matrix3d noise;
    for (int k = 0; k < 9; ++k) noise(k) = 1e-6 * normal(rng);
    in.mperturbed[i] = in.ma[i] + noise;
    in.ea[i] = euler_of(in.qa[i]);
    in.eb[i] = euler_of(in.qb[i]);
    in.wa[i] = rotvec_from_quat(in.qa[i]);
    in.wb[i] = rotvec_from_quat(in.qb[i]);
    in.aa[i] = aa_of(in.qa[i]);
    in.ab[i] = aa_of(in.qb[i]);
    in.pts[i] = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  }
  for (int i = 0; i < kInputs; ++i) {
    in.cluster[i] = perturb_gaussian(in.qa[0], 5 * kDeg, rng);
    in.cluster_m[i] = in.cluster[i].toRotationMatrix();
    in.cluster_e[i] = euler_of(in.cluster[i]);
    in.cluster_w[i] = rotvec_from_quat(in.cluster[i]);
    in.cluster_aa[i] = aa_of(in.cluster[i]);
  }
  for (int i = 0; i < kInputs; ++i) in.qunnorm[i].coeffs() = in.qa[i].coeffs() * (1 + 1e-6 * normal(rng));
  return in;
}

// Averaging is timed and its error measured on sets of this size.
constexpr int kAverageN = 100;

// Storage and ns per operation of each representation.
void measure_operations(const Inputs& in, bool quick, ScorecardData& card) {
  const auto &qa = in.qa, &qb = in.qb, &cluster = in.cluster, &qunnorm = in.qunnorm;
  const auto &ma = in.ma, &mb = in.mb, &mperturbed = in.mperturbed, &cluster_m = in.cluster_m;
  const auto &ea = in.ea, &eb = in.eb, &wa = in.wa, &wb = in.wb, &pts = in.pts;
  const auto &cluster_e = in.cluster_e, &cluster_w = in.cluster_w;
  const auto &aa = in.aa, &ab = in.ab, &cluster_aa = in.cluster_aa;
  std::vector<OperationCosts>& rows = card.operations;
  const double t = 0.3;
  const int avg_n = kAverageN;
  card.average_timing_n = avg_n;
  {
    OperationCosts r;
    r.representation = "3x3 matrix";
    r.storage = "9 doubles (72 B)";
    r.ensure_ns = ns_per_call([&](int i) { escape(closest_rotation(mperturbed[i])); }, quick);
    r.ensure = {"SVD projection", "Gram-Schmidt",
                ns_per_call([&](int i) { escape(closest_rotation_gram_schmidt(mperturbed[i])); }, quick), ""};
    r.compose_ns = ns_per_call([&](int i) { escape(Eigen::Matrix3d(ma[i] * mb[i])); }, quick);
    r.inverse_ns = ns_per_call([&](int i) { escape(Eigen::Matrix3d(ma[i].transpose())); }, quick);
    r.transform_ns = ns_per_call([&](int i) { escape(Eigen::Vector3d(ma[i] * pts[i])); }, quick);
    r.interpolate_ns = ns_per_call(
        [&](int i) {
          const Eigen::Matrix3d d = ma[i].transpose() * mb[i];
          escape(Eigen::Matrix3d(ma[i] * so3::exp(Eigen::Vector3d(t * so3::log(d)))));
        },
        quick);
    r.interpolate.method = "R0 exp(t log(R0^T R1))";
    r.average_ns_per_sample = ns_per_call(
                    [&](int i) {
                      Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
                      for (int k = 0; k < avg_n; ++k) sum += cluster_m[(i + k) % kInputs];
                      escape(closest_rotation(sum));
                    },
                    quick) /
                avg_n;
    r.average.method = "chordal: sum, then SVD projection";
    rows.push_back(r);
  }
  {
    OperationCosts r;
    r.representation = "Euler angles (ZYX)";
    r.storage = "3 doubles (24 B)";
    r.ensure_ns = 0;
    r.ensure.method = "none: any 3 numbers are a rotation";
    r.compose_ns = ns_per_call([&](int i) { escape(euler_of(quat_of_euler(ea[i]) * quat_of_euler(eb[i]))); }, quick);
    r.inverse_ns = ns_per_call([&](int i) { escape(euler_of(quat_of_euler(ea[i]).conjugate())); }, quick);
    r.transform_ns = ns_per_call([&](int i) { escape(Eigen::Vector3d(matrix_from_euler(ea[i], kZyx) * pts[i])); }, quick);
    r.interpolate_ns = ns_per_call([&](int i) { escape(Eigen::Vector3d((1 - t) * ea[i] + t * eb[i])); }, quick);
    r.interpolate.method = "linear in the angles (not a geodesic)";
    r.average_ns_per_sample = ns_per_call(
                    [&](int i) {
                      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
                      for (int k = 0; k < avg_n; ++k) sum += cluster_e[(i + k) % kInputs];
                      escape(Eigen::Vector3d(sum / avg_n));
                    },
                    quick) /
                avg_n;
    r.average.method = "arithmetic mean of the angles";
    rows.push_back(r);
  }
  {
    OperationCosts r;
    r.representation = "axis-angle";
    r.storage = "4 doubles (32 B)";
    r.ensure_ns = ns_per_call([&](int i) { escape(Eigen::Vector3d(aa[i].axis.normalized())); }, quick);
    r.ensure.method = "normalize the axis";
    r.compose_ns = ns_per_call([&](int i) { escape(aa_of(quat_of_aa(aa[i]) * quat_of_aa(ab[i]))); }, quick);
    r.inverse_ns = ns_per_call([&](int i) { escape(AxisAngle4{aa[i].axis, -aa[i].angle}); }, quick);
    r.transform_ns = ns_per_call([&](int i) { escape(rodrigues(aa[i].axis, aa[i].angle, pts[i])); }, quick);
    r.interpolate_ns = ns_per_call([&](int i) { escape(aa_of(slerp(quat_of_aa(aa[i]), quat_of_aa(ab[i]), t))); }, quick);
    r.interpolate.method = "via quaternion SLERP";
    r.average_ns_per_sample = ns_per_call(
                    [&](int i) {
                      Eigen::Vector3d axis = Eigen::Vector3d::Zero();
                      double angle = 0;
                      for (int k = 0; k < avg_n; ++k) {
                        axis += cluster_aa[(i + k) % kInputs].axis;
                        angle += cluster_aa[(i + k) % kInputs].angle;
                      }
                      escape(AxisAngle4{axis.normalized(), angle / avg_n});
                    },
                    quick) /
                avg_n;
    r.average.method = "mean axis (normalized) and mean angle";
    rows.push_back(r);
  }
  {
    OperationCosts r;
    r.representation = "unit quaternion";
    r.storage = "4 doubles (32 B)";
    r.ensure_ns = ns_per_call([&](int i) { escape(qunnorm[i].normalized()); }, quick);
    r.ensure.method = "normalize";
    r.compose_ns = ns_per_call([&](int i) { escape(Eigen::Quaterniond(qa[i] * qb[i])); }, quick);
    r.inverse_ns = ns_per_call([&](int i) { escape(qa[i].conjugate()); }, quick);
    r.transform_ns = ns_per_call([&](int i) { escape(rotate(qa[i], pts[i])); }, quick);
    r.interpolate_ns = ns_per_call([&](int i) { escape(slerp(qa[i], qb[i], t)); }, quick);
    r.interpolate = {"SLERP", "NLERP", ns_per_call([&](int i) { escape(nlerp(qa[i], qb[i], t)); }, quick), ""};
    std::vector<Eigen::Quaterniond> set(cluster.begin(), cluster.begin() + avg_n);
    r.average_ns_per_sample = ns_per_call([&](int) { escape(average::quaternion_eigen_mean(set).rotation); }, quick) / avg_n;
    r.average = {"quaternion-eigen mean", "NLERP mean",
                 ns_per_call([&](int) { escape(average::nlerp_mean(set).rotation); }, quick) / avg_n,
                 "includes residual statistics"};
    rows.push_back(r);
  }
  {
    OperationCosts r;
    r.representation = "exponential coordinates (rotation vector)";
    r.storage = "3 doubles (24 B)";
    r.ensure_ns = 0;
    r.ensure.method = "none: any 3 numbers are a rotation";
    r.compose_ns = ns_per_call(
        [&](int i) { escape(so3::log_quat(Eigen::Quaterniond(so3::exp_quat(wa[i]) * so3::exp_quat(wb[i])))); }, quick);
    r.inverse_ns = ns_per_call([&](int i) { escape(Eigen::Vector3d(-wa[i])); }, quick);
    r.transform_ns = ns_per_call([&](int i) { escape(Eigen::Vector3d(matrix_from_rotvec(wa[i]) * pts[i])); }, quick);
    r.interpolate_ns = ns_per_call([&](int i) { escape(Eigen::Vector3d((1 - t) * wa[i] + t * wb[i])); }, quick);
    r.interpolate.method = "linear in w (a geodesic only when one end is the identity)";
    r.average_ns_per_sample = ns_per_call(
                    [&](int i) {
                      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
                      for (int k = 0; k < avg_n; ++k) sum += cluster_w[(i + k) % kInputs];
                      escape(Eigen::Vector3d(sum / avg_n));
                    },
                    quick) /
                avg_n;
    r.average.method = "arithmetic mean of w";
    rows.push_back(r);
  }
}

// Ceres' rotation.h beside rotkit, the same conversions on the same inputs.
void measure_ceres(const Inputs& in, bool quick, ScorecardData& card) {
  const auto &qa = in.qa, &qb = in.qb;
  const auto &wa = in.wa, &pts = in.pts;
  const auto& ma = in.ma;
  std::vector<CeresComparison>& peers = card.ceres;
  {
    std::vector<std::array<double, 4>> cq(kInputs);
    for (int i = 0; i < kInputs; ++i) cq[i] = {qa[i].w(), qa[i].x(), qa[i].y(), qa[i].z()};
    peers.push_back({"rotation vector -> quaternion", ns_per_call([&](int i) { escape(quat_from_rotvec(wa[i])); }, quick),
                     ns_per_call(
                         [&](int i) {
                           double q[4];
                           ceres::AngleAxisToQuaternion(wa[i].data(), q);
                           escape(q);
                         },
                         quick)});
    peers.push_back({"quaternion -> rotation vector", ns_per_call([&](int i) { escape(rotvec_from_quat(qa[i])); }, quick),
                     ns_per_call(
                         [&](int i) {
                           double w[3];
                           ceres::QuaternionToAngleAxis(cq[i].data(), w);
                           escape(w);
                         },
                         quick)});
    peers.push_back({"rotation vector -> matrix", ns_per_call([&](int i) { escape(matrix_from_rotvec(wa[i])); }, quick),
                     ns_per_call(
                         [&](int i) {
                           double m[9];
                           ceres::AngleAxisToRotationMatrix(wa[i].data(), m);
                           escape(m);
                         },
                         quick)});
    peers.push_back({"matrix -> rotation vector", ns_per_call([&](int i) { escape(rotvec_from_matrix(ma[i])); }, quick),
                     ns_per_call(
                         [&](int i) {
                           double w[3];
                           ceres::RotationMatrixToAngleAxis(ma[i].data(), w);  // column-major, as Eigen
                           escape(w);
                         },
                         quick)});
    peers.push_back({"rotate a point by a quaternion", ns_per_call([&](int i) { escape(rotate(qa[i], pts[i])); }, quick),
                     ns_per_call(
                         [&](int i) {
                           double out[3];
                           ceres::UnitQuaternionRotatePoint(cq[i].data(), pts[i].data(), out);
                           escape(out);
                         },
                         quick)});
    peers.push_back({"rotate a point by a rotation vector",
                     ns_per_call([&](int i) { escape(Eigen::Vector3d(matrix_from_rotvec(wa[i]) * pts[i])); }, quick),
                     ns_per_call(
                         [&](int i) {
                           double out[3];
                           ceres::AngleAxisRotatePoint(wa[i].data(), pts[i].data(), out);
                           escape(out);
                         },
                         quick)});
    peers.push_back({"quaternion product", ns_per_call([&](int i) { escape(Eigen::Quaterniond(qa[i] * qb[i])); }, quick),
                     ns_per_call(
                         [&](int i) {
                           const int j = (i + 1) % kInputs;
                           double out[4];
                           ceres::QuaternionProduct(cq[i].data(), cq[j].data(), out);
                           escape(out);
                         },
                         quick)});
  }
}

// Precision near pi: rotation vector -> matrix -> rotation vector.
void measure_near_pi(const Inputs& in, ScorecardData& card) {
  const auto& pts = in.pts;
  std::vector<NearPiPrecision>& near_pi = card.near_pi;
  card.near_pi_axes = 64;
  for (double delta : {1e-2, 1e-4, 1e-6, 1e-8, 0.0}) {
    double worst_r = 0, worst_c = 0;
    for (int i = 0; i < card.near_pi_axes; ++i) {
      const Eigen::Vector3d axis = pts[i].normalized();
      const Eigen::Vector3d w = axis * (kPi - delta);
      const Eigen::Quaterniond q_true = quat_from_rotvec(w);
      const Eigen::Matrix3d m = q_true.toRotationMatrix();
      const Eigen::Vector3d wr = rotvec_from_matrix(m);
      Eigen::Vector3d wc;
      ceres::RotationMatrixToAngleAxis(m.data(), wc.data());
      worst_r = std::max(worst_r, angle_between(q_true, quat_from_rotvec(wr)));
      worst_c = std::max(worst_c, angle_between(q_true, quat_from_rotvec(wc)));
    }
    near_pi.push_back({delta, worst_r, worst_c});
  }
}

// 10^6 (quick: 10^5) compositions without renormalization.
void measure_drift(bool quick, ScorecardData& card) {
  const long steps = quick ? 100000 : 1000000;
  card.compositions = steps;
  std::vector<CompositionDrift>& drifts = card.drift;
  {
    const Eigen::Quaterniond step = quat_from_rotvec(Eigen::Vector3d(0.011, -0.007, 0.013));  // ~1 degree
    const Eigen::Quaternionf step_f = step.cast<float>();
    QuatL ref = QuatL::Identity(), ref_f = QuatL::Identity();
    const QuatL step_l = step.cast<long double>(), step_fl = step_f.cast<long double>();
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d sm = step.toRotationMatrix();
    Eigen::Matrix3f mf = Eigen::Matrix3f::Identity();
    const Eigen::Matrix3f smf = step_f.toRotationMatrix();
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Eigen::Quaternionf qf = Eigen::Quaternionf::Identity();
    Eigen::Vector3d e = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
    for (long k = 0; k < steps; ++k) {
      ref = ref * step_l;
      ref_f = ref_f * step_fl;
      m = m * sm;
      mf = mf * smf;
      q = q * step;
      qf = qf * step_f;
    }
    // Euler and rotation-vector compositions convert every step (always a rotation).
    const long slow_steps = steps;
    QuatL ref_slow = QuatL::Identity();
    for (long k = 0; k < slow_steps; ++k) {
      e = euler_of(quat_of_euler(e) * step);
      w = so3::log_quat(Eigen::Quaterniond(so3::exp_quat(w) * step));
      ref_slow = ref_slow * step_l;
    }
    auto orth = [](const auto& r) {
      using M = std::decay_t<decltype(r)>;
      return static_cast<double>((r.transpose() * r - M::Identity()).norm());
    };
    drifts.push_back({"3x3 matrix (double)", orth(m),
                      angle_to_reference(Eigen::Quaterniond(so3::quat_from_matrix(closest_rotation(m))), ref),
                      "frobenius(R^T R - I)"});
    const Eigen::Matrix3d mfd = mf.cast<double>();
    drifts.push_back({"3x3 matrix (float)", orth(mf),
                      angle_to_reference(Eigen::Quaterniond(so3::quat_from_matrix(closest_rotation(mfd))), ref_f),
                      "frobenius(R^T R - I)"});
    drifts.push_back({"unit quaternion (double)", std::abs(q.norm() - 1), angle_to_reference(q, ref), "abs(norm(q) - 1)"});
    drifts.push_back({"unit quaternion (float)", std::abs(static_cast<double>(qf.norm()) - 1),
                      angle_to_reference(qf.cast<double>(), ref_f), "abs(norm(q) - 1)"});
    drifts.push_back({"Euler angles ZYX (double, via quaternions)", 0, angle_to_reference(quat_of_euler(e), ref_slow),
                      "none (always a rotation)"});
    drifts.push_back({"rotation vector (double, via exp/log)", 0, angle_to_reference(so3::exp_quat(w), ref_slow),
                      "none (always a rotation)"});
  }
}

// Interpolation: angular-rate uniformity and path length; the linear blend midpoint.
void measure_interpolation(bool quick, ScorecardData& card) {
  std::vector<InterpolationUniformity>& interps = card.interpolation;
  const int pairs = quick ? 20 : 200, samples = 200;
  card.interpolation_pairs = pairs;
  card.interpolation_steps = samples;
  card.interpolation_angles_deg = {90.0, 170.0};
  using Interpolator = std::function<Eigen::Quaterniond(const Eigen::Quaterniond&, const Eigen::Quaterniond&, double)>;
  const std::vector<std::pair<std::string, Interpolator>> interpolators = {
      {"quaternion SLERP", [](const auto& a, const auto& b, double s) { return slerp(a, b, s); }},
      {"quaternion NLERP", [](const auto& a, const auto& b, double s) { return nlerp(a, b, s); }},
      {"matrix lerp + SVD projection",
       [](const auto& a, const auto& b, double s) {
         const Eigen::Matrix3d m = (1 - s) * a.toRotationMatrix() + s * b.toRotationMatrix();
         return Eigen::Quaterniond(so3::quat_from_matrix(closest_rotation(m)));
       }},
      {"Euler ZYX lerp",
       [](const auto& a, const auto& b, double s) {
         return quat_of_euler(Eigen::Vector3d((1 - s) * euler_of(a) + s * euler_of(b)));
       }},
      {"rotation vector lerp",
       [](const auto& a, const auto& b, double s) {
         return so3::exp_quat(Eigen::Vector3d((1 - s) * rotvec_from_quat(a) + s * rotvec_from_quat(b)));
       }},
  };
  for (const auto& named : interpolators) card.interpolation_methods.push_back(named.first);
  for (double angle_deg : card.interpolation_angles_deg) {
    std::mt19937_64 prng(7 + static_cast<std::uint64_t>(angle_deg));
    std::vector<std::pair<Eigen::Quaterniond, Eigen::Quaterniond>> ends;
    for (int k = 0; k < pairs; ++k) {
      const Eigen::Quaterniond a = uniform_rotation(prng);
      const Eigen::Vector3d axis = gaussian_tangent(1.0, prng).normalized();
      ends.emplace_back(a, canonical(Eigen::Quaterniond(a * quat_from_rotvec(Eigen::Vector3d(axis * angle_deg * kDeg)))));
    }
    for (const auto& [name, interp] : interpolators) {
      double rate_sum = 0, path_sum = 0;
      for (const auto& [a, b] : ends) {
        double vmin = 1e300, vmax = 0, length = 0;
        Eigen::Quaterniond prev = interp(a, b, 0);
        for (int k = 1; k <= samples; ++k) {
          const Eigen::Quaterniond cur = interp(a, b, static_cast<double>(k) / samples);
          const double step = angle_between(prev, cur);
          vmin = std::min(vmin, step);
          vmax = std::max(vmax, step);
          length += step;
          prev = cur;
        }
        rate_sum += vmin > 0 ? vmax / vmin : std::nan("");
        path_sum += length / angle_between(a, b);
      }
      interps.push_back({name, angle_deg, rate_sum / pairs, path_sum / pairs});
    }
  }

  // Linear blend midpoint of two rotations 90 degrees apart: off the manifold?
  double& matrix_mid_off = card.matrix_blend_off_manifold;
  double& quat_mid_norm = card.quaternion_blend_norm;
  {
    std::mt19937_64 prng(99);
    for (int k = 0; k < pairs; ++k) {
      const Eigen::Quaterniond a = uniform_rotation(prng);
      const Eigen::Vector3d axis = gaussian_tangent(1.0, prng).normalized();
      const Eigen::Quaterniond b = a * quat_from_rotvec(Eigen::Vector3d(axis * 90 * kDeg));
      const Eigen::Matrix3d m = 0.5 * (a.toRotationMatrix() + b.toRotationMatrix());
      matrix_mid_off += (m.transpose() * m - Eigen::Matrix3d::Identity()).norm() / pairs;
      quat_mid_norm += (0.5 * (a.coeffs() + (a.coeffs().dot(b.coeffs()) < 0 ? -1.0 : 1.0) * b.coeffs())).norm() / pairs;
    }
  }
}

// Averaging error of each representation's natural mean against the limit.
void measure_averaging(bool quick, ScorecardData& card) {
  std::vector<AveragingError>& avg_rows = card.averaging;
  card.averaging_sigma_deg = 5;
  const double avg_sigma = card.averaging_sigma_deg * kDeg;
  const int avg_trials = quick ? 20 : 200;
  const int avg_n = kAverageN;
  card.averaging_n = avg_n;
  card.averaging_trials = avg_trials;
  {
    std::vector<std::vector<double>> errors(6);
    for (int trial = 0; trial < avg_trials; ++trial) {
      std::mt19937_64 trng(1000 + static_cast<std::uint64_t>(trial));
      const Eigen::Quaterniond truth = uniform_rotation(trng);
      std::vector<Eigen::Quaterniond> s(avg_n);
      for (auto& q : s) q = perturb_gaussian(truth, avg_sigma, trng);
      Eigen::Matrix3d msum = Eigen::Matrix3d::Zero();
      Eigen::Vector3d esum = Eigen::Vector3d::Zero(), wsum = Eigen::Vector3d::Zero(), axsum = Eigen::Vector3d::Zero();
      double angsum = 0;
      for (const auto& q : s) {
        msum += q.toRotationMatrix();
        esum += euler_of(q);
        wsum += rotvec_from_quat(q);
        const AxisAngle4 x = aa_of(q);
        axsum += x.axis;
        angsum += x.angle;
      }
      errors[0].push_back(angle_between(truth, Eigen::Quaterniond(so3::quat_from_matrix(closest_rotation(msum)))));
      errors[1].push_back(angle_between(truth, quat_of_euler(Eigen::Vector3d(esum / avg_n))));
      errors[2].push_back(angle_between(truth, quat_of_aa({axsum.normalized(), angsum / avg_n})));
      errors[3].push_back(angle_between(truth, average::quaternion_eigen_mean(s).rotation));
      errors[4].push_back(angle_between(truth, average::nlerp_mean(s).rotation));
      errors[5].push_back(angle_between(truth, so3::exp_quat(Eigen::Vector3d(wsum / avg_n))));
    }
    const char* names[6] = {"3x3 matrix: chordal mean (sum, SVD projection)", "Euler ZYX: arithmetic mean of the angles",
                            "axis-angle: mean axis, mean angle", "quaternion: eigen mean (Markley)",
                            "quaternion: NLERP mean (sign-aligned sum)", "rotation vector: arithmetic mean"};
    for (int k = 0; k < 6; ++k) avg_rows.push_back({names[k], summarize_errors(errors[k]).rms / kDeg});
  }
  card.averaging_limit_deg = averaging_gaussian_limit_rad(avg_sigma, avg_n) / kDeg;
}

// Gimbal lock (Euler ZYX) and angle pi (rotation vectors, quaternions).
void measure_singularities(ScorecardData& card) {
  // Euler ZYX near gimbal lock: how much the angles move for a tiny rotation.
  std::vector<GimbalLockAmplification>& locks = card.gimbal_lock;
  for (double distance_deg : {10.0, 1.0, 1e-2, 1e-4}) {
    const double eps = 1e-9;
    double worst = 0;
    std::mt19937_64 lrng(5);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d angles(0.3, (90 - distance_deg) * kDeg, -0.2);
      const Eigen::Quaterniond q = quat_of_euler(angles);
      const Eigen::Vector3d axis = gaussian_tangent(1.0, lrng).normalized();
      const Eigen::Vector3d moved = euler_of(Eigen::Quaterniond(q * quat_from_rotvec(Eigen::Vector3d(axis * eps))));
      Eigen::Vector3d d = moved - euler_of(q);
      for (int c = 0; c < 3; ++c) d[c] = std::remainder(d[c], 2 * kPi);
      worst = std::max(worst, d.norm() / eps);
    }
    locks.push_back({distance_deg, worst});
  }
  // At the lock exactly: the round trip still reproduces the rotation.
  double& lock_roundtrip = card.gimbal_lock_roundtrip_rad;
  {
    for (double yaw : {0.3, -1.2, 2.9}) {
      const Eigen::Quaterniond q = quat_of_euler(Eigen::Vector3d(yaw, kPi / 2, 0.7));
      const EulerAngles<double> back = euler_from_quat(q, kZyx);
      lock_roundtrip = std::max(lock_roundtrip, angle_between(q, quat_of_euler(back.angles)));
    }
  }
  // Rotation vector across angle pi: two rotations 2d apart, vectors ~2 pi apart.
  const double d_pi = 1e-6;
  const Eigen::Vector3d axis_pi = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Quaterniond before_pi = quat_from_rotvec(Eigen::Vector3d(axis_pi * (kPi - d_pi)));
  const Eigen::Quaterniond after_pi = quat_from_rotvec(Eigen::Vector3d(axis_pi * (kPi + d_pi)));
  card.angle_pi_rotvec_jump = (rotvec_from_quat(before_pi) - rotvec_from_quat(after_pi)).norm();
  card.angle_pi_quaternion_jump = (canonical(before_pi).coeffs() - canonical(after_pi).coeffs()).norm();
  card.angle_pi_rotation_change_rad = angle_between(before_pi, after_pi);
  card.angle_pi_euler_jump = (euler_of(before_pi) - euler_of(after_pi)).norm();
}

}  // namespace

ScorecardData measure_scorecard(bool quick) {
  ScorecardData card;
  card.inputs = kInputs;
  const Inputs inputs = make_inputs();
  measure_operations(inputs, quick, card);
  measure_ceres(inputs, quick, card);
  measure_near_pi(inputs, card);
  measure_drift(quick, card);
  measure_interpolation(quick, card);
  measure_averaging(quick, card);
  measure_singularities(card);
  card.machine = machine_info();
  return card;
}

// ---- rendering -----------------------------------------------------------------------

namespace {

// "SVD projection (Gram-Schmidt: 12 ns)", "quaternion-eigen mean (NLERP mean:
// 3.1 ns per sample); includes residual statistics".
std::string technique_text(const Technique& t, const char* unit) {
  std::string text = t.method;
  if (!t.alternative.empty()) text += " (" + t.alternative + ": " + ns(t.alternative_ns) + unit + ")";
  if (!t.note.empty()) text += "; " + t.note;
  return text;
}

}  // namespace

std::string scorecard_markdown(const ScorecardData& card) {
  std::ostringstream md;
  md << "# Rotation representations: the scorecard, measured\n\n"
     << "Generated by `rotkit bench scorecard`; do not edit by hand. " << machine_markdown(card.machine) << "\n"
     << "The seed lecture notes rate 3x3 matrices, Euler angles, axis-angle, quaternions and exponential coordinates "
        "with adjectives (compact, ensure a rotation, compose, inverse, transform, interpolate, blend/average, linear "
        "operations, singularities). Here are the measured facts behind each rating: time per operation is the best of "
        "several runs over "
     << card.inputs
     << " random inputs (double, rotkit's functions, one core), so it includes the conversions "
        "a representation needs for the operation.\n\n";
  md << "## Storage and cost per operation (ns)\n\n"
        "Averaging is timed on clustered readings (5 degrees per axis about one rotation).\n\n"
        "| representation | storage | ensure a rotation | compose | inverse | transform a point | interpolate (one "
        "point) | average (per sample, N = "
     << card.average_timing_n << ") |\n|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const OperationCosts& r : card.operations) {
    md << "| " << r.representation << " | " << r.storage << " | " << ns(r.ensure_ns) << " | " << ns(r.compose_ns)
       << " | " << ns(r.inverse_ns) << " | " << ns(r.transform_ns) << " | " << ns(r.interpolate_ns) << " | "
       << ns(r.average_ns_per_sample) << " |\n";
  }
  md << "\nHow each was done:\n\n";
  for (const OperationCosts& r : card.operations) {
    md << "- **" << r.representation << "**: ensure = " << technique_text(r.ensure, " ns")
       << "; interpolate = " << technique_text(r.interpolate, " ns")
       << "; average = " << technique_text(r.average, " ns per sample") << ".\n";
  }
  md << "- Euler compose/inverse go through quaternions (composing angles directly has no closed form); "
        "axis-angle and rotation-vector composition likewise.\n";

  md << "\n## Error after " << card.compositions << " compositions without renormalization\n\n"
     << "R <- R * S with S a fixed rotation of about 1 degree, against the same power of S computed in long double. "
        "Angle error after projecting back to the nearest rotation.\n\n"
        "| representation | distance from a rotation | measure | angle error (rad) |\n|---|---:|---|---:|\n";
  for (const CompositionDrift& d : card.drift) {
    md << "| " << d.representation << " | " << sci(d.off_manifold) << " | " << d.off_manifold_measure << " | "
       << sci(d.angle_error_rad) << " |\n";
  }

  md << "\n## Interpolation: angular-rate uniformity\n\n"
     << "Mean over " << card.interpolation_pairs << " random pairs of rotations the given angle apart, "
     << card.interpolation_steps
     << " steps in t. Rate ratio = max/min angular speed along the path (1 = constant speed); path ratio = path "
        "length / geodesic angle (1 = the shortest path).\n\n"
        "| method |";
  for (double angle_deg : card.interpolation_angles_deg) {
    md << ' ' << f("%g", angle_deg) << " deg: rate ratio | " << f("%g", angle_deg) << " deg: path ratio |";
  }
  md << "\n|---|";
  for (std::size_t i = 0; i < card.interpolation_angles_deg.size(); ++i) md << "---:|---:|";
  md << "\n";
  for (const std::string& name : card.interpolation_methods) {
    md << "| " << name << " |";
    for (double angle_deg : card.interpolation_angles_deg) {
      for (const InterpolationUniformity& i : card.interpolation) {
        if (i.method == name && i.angle_deg == angle_deg) {
          md << ' ' << f("%.4f", i.rate_ratio) << " | " << f("%.4f", i.path_ratio) << " |";
        }
      }
    }
    md << '\n';
  }
  md << "\nOther linear operations: the midpoint of a linear blend of two rotations 90 degrees apart is off the "
        "manifold: for matrices ||M^T M - I||_F = "
     << f("%.3f", card.matrix_blend_off_manifold) << " (mean), for quaternions |q| = "
     << f("%.4f", card.quaternion_blend_norm) << " (cos 22.5 deg = " << f("%.4f", std::cos(22.5 * kDeg))
     << "); both need a projection (SVD / normalization) to become a rotation again. Euler angles and rotation vectors "
        "stay rotations under any linear operation but follow the wrong path (table above).\n";

  md << "\n## Averaging error\n\n"
     << "N = " << card.averaging_n << " readings R exp(e), e ~ N(0, sigma^2 I), sigma = "
     << f("%g", card.averaging_sigma_deg) << " deg per axis, uniformly random truth, " << card.averaging_trials
     << " seeded trials. The statistical limit sqrt(3) sigma / sqrt(N) = " << f("%.4f", card.averaging_limit_deg)
     << " deg (computed).\n\n| representation: method | RMS error (deg) | error / limit |\n|---|---:|---:|\n";
  for (const AveragingError& a : card.averaging) {
    md << "| " << a.method << " | " << f("%.4f", a.rms_deg) << " | " << f("%.3f", a.rms_deg / card.averaging_limit_deg)
       << " |\n";
  }

  md << "\n## Singularities\n\n"
     << "**Gimbal lock (Euler ZYX, pitch near 90 deg).** Largest change of the three angles per radian of rotation "
        "(perturbations of 1e-9 rad about random axes; matrices and quaternions change by O(1) per radian "
        "everywhere):\n\n| distance from the lock (deg) | angle change / rotation change |\n|---:|---:|\n";
  for (const GimbalLockAmplification& l : card.gimbal_lock) {
    md << "| " << f("%g", l.distance_deg) << " | " << f("%.3g", l.amplification) << " |\n";
  }
  md << "\nAt the lock exactly, rotkit sets the third angle to 0 and the rotation is still reproduced to "
     << sci(card.gimbal_lock_roundtrip_rad)
     << " rad; the angles themselves are not unique (only yaw - roll is determined).\n\n"
     << "**Angle pi.** Two rotations " << sci(card.angle_pi_rotation_change_rad)
     << " rad apart on either side of angle pi: their "
     << "rotation vectors differ by " << f("%.4f", card.angle_pi_rotvec_jump)
     << " (2 pi - 2 d), their canonical (w >= 0) quaternions "
     << "by " << f("%.4f", card.angle_pi_quaternion_jump)
     << " (the antipode; without canonicalization a quaternion path can stay "
     << "continuous), their Euler angles by " << f("%.3g", card.angle_pi_euler_jump)
     << " rad; matrices change by O(d).\n\n"
     << "Precision of matrix -> rotation vector near pi (worst of " << card.near_pi_axes
     << " axes, angle pi - d, round trip through the matrix, "
        "rad):\n\n| d | rotkit rotvec_from_matrix | Ceres RotationMatrixToAngleAxis |\n|---:|---:|---:|\n";
  for (const NearPiPrecision& p : card.near_pi) {
    md << "| " << f("%g", p.delta) << " | " << sci(p.rotkit_error_rad) << " | " << sci(p.ceres_error_rad) << " |\n";
  }

  md << "\n## Peer: Ceres rotation.h beside rotkit (ns per call)\n\n| operation | rotkit | Ceres | Ceres / rotkit |\n"
        "|---|---:|---:|---:|\n";
  for (const CeresComparison& p : card.ceres) {
    md << "| " << p.operation << " | " << ns(p.rotkit_ns) << " | " << ns(p.ceres_ns) << " | "
       << f("%.2f", p.ceres_ns / p.rotkit_ns) << " |\n";
  }
  md << "\nThe lecture notes' verdict holds with numbers: quaternions are compact, cheap to renormalize, compose and "
        "interpolate (SLERP at constant speed; NLERP nearly so for small angles), and average well; matrices transform "
        "points fastest but drift off SO(3) and need an SVD to come back; Euler angles and rotation vectors are always "
        "valid but everything except storage costs conversions, they interpolate and average along the wrong path, and "
        "they are singular at gimbal lock and at angle pi respectively.\n";
  return md.str();
}

std::string scorecard_json(const ScorecardData& card) {
  std::ostringstream js;
  js << "{\"machine\": " << machine_json(card.machine) << ", \"operations_ns\": [";
  for (std::size_t i = 0; i < card.operations.size(); ++i) {
    const OperationCosts& r = card.operations[i];
    js << (i ? ", " : "") << "{\"representation\": " << json_string(r.representation)
       << ", \"storage\": " << json_string(r.storage) << ", \"ensure\": " << json_number(r.ensure_ns)
       << ", \"compose\": " << json_number(r.compose_ns) << ", \"inverse\": " << json_number(r.inverse_ns)
       << ", \"transform\": " << json_number(r.transform_ns) << ", \"interpolate\": " << json_number(r.interpolate_ns)
       << ", \"average_per_sample\": " << json_number(r.average_ns_per_sample) << "}";
  }
  js << "], \"compositions\": " << card.compositions << ", \"drift\": [";
  for (std::size_t i = 0; i < card.drift.size(); ++i) {
    js << (i ? ", " : "") << "{\"representation\": " << json_string(card.drift[i].representation)
       << ", \"off_manifold\": " << json_number(card.drift[i].off_manifold)
       << ", \"angle_error_rad\": " << json_number(card.drift[i].angle_error_rad) << "}";
  }
  js << "], \"interpolation\": [";
  for (std::size_t i = 0; i < card.interpolation.size(); ++i) {
    const InterpolationUniformity& u = card.interpolation[i];
    js << (i ? ", " : "") << "{\"method\": " << json_string(u.method) << ", \"angle_deg\": " << u.angle_deg
       << ", \"rate_ratio\": " << json_number(u.rate_ratio) << ", \"path_ratio\": " << json_number(u.path_ratio) << "}";
  }
  js << "], \"averaging\": {\"limit_deg\": " << json_number(card.averaging_limit_deg) << ", \"methods\": [";
  for (std::size_t i = 0; i < card.averaging.size(); ++i) {
    js << (i ? ", " : "") << "{\"method\": " << json_string(card.averaging[i].method)
       << ", \"rms_deg\": " << json_number(card.averaging[i].rms_deg) << "}";
  }
  js << "]}, \"gimbal_lock\": [";
  for (std::size_t i = 0; i < card.gimbal_lock.size(); ++i) {
    js << (i ? ", " : "") << "{\"distance_deg\": " << json_number(card.gimbal_lock[i].distance_deg)
       << ", \"amplification\": " << json_number(card.gimbal_lock[i].amplification) << "}";
  }
  js << "], \"angle_pi\": {\"rotation_change_rad\": " << json_number(card.angle_pi_rotation_change_rad)
     << ", \"rotvec_jump\": " << json_number(card.angle_pi_rotvec_jump)
     << ", \"quaternion_jump\": " << json_number(card.angle_pi_quaternion_jump) << "}, \"ceres\": [";
  for (std::size_t i = 0; i < card.ceres.size(); ++i) {
    js << (i ? ", " : "") << "{\"operation\": " << json_string(card.ceres[i].operation)
       << ", \"rotkit_ns\": " << json_number(card.ceres[i].rotkit_ns)
       << ", \"ceres_ns\": " << json_number(card.ceres[i].ceres_ns) << "}";
  }
  js << "]}\n";
  return js.str();
}

}  // namespace bench
}  // namespace rotkit
