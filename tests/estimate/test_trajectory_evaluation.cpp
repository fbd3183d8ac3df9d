// Trajectory evaluation against independent computations written from the
// definitions (4x4 homogeneous matrices, Eigen's AngleAxis, the KITTI devkit's
// loops), on synthetic trajectories with known alignment, noise and time offsets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/core/error.h"
#include "rotkit/estimate/trajectory_evaluation.h"
#include "test_util.h"

namespace {

// Three draws in a fixed order (function arguments are evaluated in an
// unspecified order: g++ and clang++ would draw different test data).
template <class Distribution, class Rng>
Eigen::Vector3d gaussian3(Distribution& d, Rng& rng) {
  const double x = d(rng);
  const double y = d(rng);
  const double z = d(rng);
  return {x, y, z};
}

using rotkit::estimate::AlignmentKind;
using rotkit::estimate::DeltaUnit;
using rotkit::estimate::EvaluationOptions;
using rotkit::estimate::EvaluationResult;
using rotkit::estimate::Metric;
using rotkit::estimate::Trajectory;
using Matrix4 = Eigen::Matrix4d;

constexpr double kPi = 3.14159265358979323846;

Matrix4 pose_matrix(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  Matrix4 m = Matrix4::Identity();
  m.topLeftCorner<3, 3>() = q.toRotationMatrix();
  m.topRightCorner<3, 1>() = p;
  return m;
}
Matrix4 pose_matrix(const Trajectory& t, std::size_t i) { return pose_matrix(t.rotations[i], t.positions[i]); }

// The rotation angle of a matrix as the KITTI devkit computes it: acos((tr - 1) / 2), clamped.
double devkit_angle(const Matrix4& e) {
  const double d = 0.5 * (e(0, 0) + e(1, 1) + e(2, 2) - 1.0);
  return std::acos(std::max(-1.0, std::min(1.0, d)));
}
double angle_axis_angle(const Matrix4& e) {
  return Eigen::AngleAxisd(Eigen::Matrix3d(e.topLeftCorner<3, 3>())).angle();
}

// A smooth random trajectory: a wandering path with turning orientation, `n` poses `dt` apart.
Trajectory random_trajectory(std::size_t n, double dt, double speed, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Trajectory t;
  Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
  Eigen::Vector3d p = gaussian3(normal, rng);
  Eigen::Vector3d omega(0.3, -0.2, 0.5), velocity(speed, 0, 0);
  for (std::size_t i = 0; i < n; ++i) {
    t.times_s.push_back(100.0 + dt * static_cast<double>(i));
    t.rotations.push_back(q);
    t.positions.push_back(p);
    omega += 0.05 * gaussian3(normal, rng);
    omega = omega.cwiseMin(1.0).cwiseMax(-1.0);
    q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(omega.norm() * dt, omega.normalized()))).normalized();
    velocity += 0.02 * rotkit_test::draw_xyz(normal, rng).cwiseProduct(Eigen::Vector3d(1.0, 1.0, 0.3));
    p += q * velocity * dt;
  }
  return t;
}

Eigen::Quaterniond small_rotation(double sigma_rad, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, sigma_rad);
  const Eigen::Vector3d w = gaussian3(normal, rng);
  return w.norm() > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())) : Eigen::Quaterniond::Identity();
}

// estimate = S_true * reference * noise, S_true = (scale, rotation, translation) as a 4x4 similarity.
Trajectory transformed(const Trajectory& ref, double scale, const Eigen::Quaterniond& rotation,
                       const Eigen::Vector3d& translation, double sigma_rad, double sigma_m, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, sigma_m);
  Trajectory est = ref;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    est.rotations[i] = (rotation * ref.rotations[i] * small_rotation(sigma_rad, rng)).normalized();
    const Eigen::Vector3d noisy = ref.positions[i] + gaussian3(normal, rng);
    est.positions[i] = scale * (rotation * noisy) + translation;
  }
  return est;
}

// APE from evo's definition with the alignment applied as a 4x4 similarity.
struct ReferenceErrors {
  std::vector<double> translation, rotation, full;
};
ReferenceErrors reference_ape(const Trajectory& ref, const Trajectory& est, const Eigen::Matrix3d& r, const Eigen::Vector3d& t,
                              double s) {
  ReferenceErrors out;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    Matrix4 p = pose_matrix(est, i);
    p.topLeftCorner<3, 3>() = r * p.topLeftCorner<3, 3>();
    p.topRightCorner<3, 1>() = s * r * p.topRightCorner<3, 1>() + t;
    const Matrix4 e = pose_matrix(ref, i).inverse() * p;
    out.translation.push_back(e.topRightCorner<3, 1>().norm());
    out.rotation.push_back(angle_axis_angle(e));
    out.full.push_back((e - Matrix4::Identity()).norm());
  }
  return out;
}

double numpy_like_percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * q;
  const std::size_t lo = static_cast<std::size_t>(h);
  if (lo + 1 >= v.size()) return v.back();
  return v[lo] + (h - static_cast<double>(lo)) * (v[lo + 1] - v[lo]);
}

TEST(TrajectoryEvaluation, StatisticsFollowTheDefinitions) {
  const std::vector<double> v = {4, 1, 100, 3, 2};
  const auto s = rotkit::estimate::error_statistics(v);
  EXPECT_EQ(s.count, 5u);
  EXPECT_DOUBLE_EQ(s.sse, 16 + 1 + 10000 + 9 + 4);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(10030.0 / 5));
  EXPECT_DOUBLE_EQ(s.mean, 22.0);
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  // Population std: mean of squared deviations (324 + 441 + 6084 + 361 + 400) / 5.
  EXPECT_NEAR(s.std, std::sqrt(7610.0 / 5), 1e-12);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 100.0);
  // numpy.percentile(v, 95) = 4 + 0.8 * (100 - 4).
  EXPECT_NEAR(s.p95, 80.8, 1e-12);
  const auto even = rotkit::estimate::error_statistics({1, 2, 3, 10});
  EXPECT_DOUBLE_EQ(even.median, 2.5);
  EXPECT_TRUE(std::isnan(rotkit::estimate::error_statistics({}).rmse));
  // Median and p95 against a full sort, for every size from 1 to 60 (ties included).
  std::mt19937_64 rng(0);
  std::uniform_int_distribution<int> value(0, 20);
  for (std::size_t size = 1; size <= 60; ++size) {
    std::vector<double> w(size);
    for (double& x : w) x = value(rng);
    const auto ws = rotkit::estimate::error_statistics(w);
    EXPECT_DOUBLE_EQ(ws.median, numpy_like_percentile(w, 0.5)) << size;
    EXPECT_DOUBLE_EQ(ws.p95, numpy_like_percentile(w, 0.95)) << size;
  }
}

TEST(TrajectoryEvaluation, AssociationFindsTheKnownPairsAfterAnOffset) {
  std::mt19937_64 rng(1);
  const Trajectory ref = random_trajectory(300, 0.01, 1.0, rng);
  // Every second reference pose, its clock 10 s ahead and jittered by up to 2 ms.
  Trajectory est;
  std::uniform_real_distribution<double> jitter(-0.002, 0.002);
  for (std::size_t i = 0; i < ref.size(); i += 2) {
    est.times_s.push_back(ref.times_s[i] + 10.0 + jitter(rng));
    est.rotations.push_back(ref.rotations[i]);
    est.positions.push_back(ref.positions[i]);
  }
  std::reverse(est.times_s.begin(), est.times_s.end());  // unsorted input is accepted
  std::reverse(est.rotations.begin(), est.rotations.end());
  std::reverse(est.positions.begin(), est.positions.end());
  rotkit::estimate::AssociationOptions o;
  o.offset_s = -10.0;
  o.max_difference_s = 0.004;
  const auto a = rotkit::estimate::associate(ref, est, o);
  ASSERT_EQ(a.size(), 150u);
  EXPECT_EQ(a.unmatched_reference, 150u);
  EXPECT_EQ(a.unmatched_estimate, 0u);
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.reference_index[k], 2 * k);
    EXPECT_EQ(a.estimate_index[k], 149 - k);
  }
  EXPECT_LE(a.max_time_difference_s, 0.002 + 1e-9);
  // Without the offset nothing matches, and the message gives both time ranges.
  o.offset_s = 0;
  try {
    rotkit::estimate::associate(ref, est, o);
    FAIL() << "expected no match";
  } catch (const rotkit::InvalidInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no pose matched"), std::string::npos) << m;
    EXPECT_NE(m.find("[100, 102.99] s"), std::string::npos) << m;
  }
}

TEST(TrajectoryEvaluation, AssociationIsOneToOne) {
  Trajectory ref, est;
  for (double t : {0.0, 1.0, 2.0}) {
    ref.times_s.push_back(t);
    ref.rotations.push_back(Eigen::Quaterniond::Identity());
  }
  // Two estimates near reference time 1: the nearer one (1.002) takes it; 0.996 may not take it again.
  for (double t : {0.996, 1.002, 5.0}) {
    est.times_s.push_back(t);
    est.rotations.push_back(Eigen::Quaterniond::Identity());
  }
  const auto a = rotkit::estimate::associate(ref, est, {});
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a.reference_index[0], 1u);
  EXPECT_EQ(a.estimate_index[0], 1u);
  EXPECT_EQ(a.unmatched_reference, 2u);
  EXPECT_EQ(a.unmatched_estimate, 2u);
  // With a wider window the second estimate takes the next free reference pose (0.996 -> 0 is 0.996 away).
  rotkit::estimate::AssociationOptions wide;
  wide.max_difference_s = 1.0;
  const auto b = rotkit::estimate::associate(ref, est, wide);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b.reference_index[0], 0u);
  EXPECT_EQ(b.estimate_index[0], 0u);
}

TEST(TrajectoryEvaluation, Se3AlignmentRecoversTheKnownTransformAndApeMatchesTheDefinition) {
  std::mt19937_64 rng(2);
  const Trajectory ref = random_trajectory(400, 0.05, 1.5, rng);
  const Eigen::Quaterniond s_rot(Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, -2, 0.5).normalized()));
  const Eigen::Vector3d s_t(10, -4, 3);
  const Trajectory est = transformed(ref, 1.0, s_rot, s_t, 0.01, 0.02, rng);
  EvaluationOptions o;
  o.alignment.kind = AlignmentKind::se3;
  const EvaluationResult r = rotkit::estimate::evaluate_trajectory(ref, est, o);
  ASSERT_EQ(r.association.size(), 400u);
  // The alignment maps the estimate back: R_a ~ s_rot^-1, t_a ~ -R_a s_t (to the noise level).
  const Eigen::Matrix3d expected_r = s_rot.conjugate().toRotationMatrix();
  EXPECT_LT(Eigen::AngleAxisd(r.alignment.rotation.transpose() * expected_r).angle(), 2e-3);
  EXPECT_LT((r.alignment.translation + expected_r * s_t).norm(), 0.05);
  EXPECT_GT(r.alignment.conditioning, 0.01);
  const ReferenceErrors ref_errors =
      reference_ape(ref, est, r.alignment.rotation, r.alignment.translation, r.alignment.scale);
  ASSERT_EQ(r.errors.size(), 400u);
  for (std::size_t i = 0; i < 400; ++i) {
    EXPECT_NEAR(r.errors.translation_m[i], ref_errors.translation[i], 1e-9);
    EXPECT_NEAR(r.errors.rotation_rad[i], ref_errors.rotation[i], 1e-9);
    EXPECT_NEAR(r.errors.full[i], ref_errors.full[i], 1e-9);
  }
  double sse = 0;
  for (double e : ref_errors.translation) sse += e * e;
  EXPECT_NEAR(r.translation.rmse, std::sqrt(sse / 400), 1e-9);
  EXPECT_NEAR(r.translation.p95, numpy_like_percentile(ref_errors.translation, 0.95), 1e-9);
  // The APE translation RMSE is about the noise: sqrt(3) * 0.02 m.
  EXPECT_NEAR(r.translation.rmse, std::sqrt(3.0) * 0.02, 0.01);
  // And the rotation error about sqrt(3) * 0.01 rad (the Maxwell mean angle of that noise).
  EXPECT_NEAR(r.rotation.rmse, std::sqrt(3.0) * 0.01, 0.004);
}

TEST(TrajectoryEvaluation, Sim3RecoversTheScaleAndOriginMakesTheFirstPosesCoincide) {
  std::mt19937_64 rng(3);
  const Trajectory ref = random_trajectory(200, 0.05, 1.0, rng);
  const Eigen::Quaterniond s_rot(Eigen::AngleAxisd(-0.7, Eigen::Vector3d(0.2, 0.3, 1).normalized()));
  const Trajectory est = transformed(ref, 0.25, s_rot, Eigen::Vector3d(1, 2, 3), 0.0, 0.0, rng);
  EvaluationOptions o;
  o.alignment.kind = AlignmentKind::sim3;
  const EvaluationResult r = rotkit::estimate::evaluate_trajectory(ref, est, o);
  EXPECT_NEAR(r.alignment.scale, 4.0, 1e-9);
  EXPECT_LT(r.translation.max, 1e-9);
  EXPECT_LT(r.rotation.max, 1e-9);

  o.alignment.kind = AlignmentKind::origin;
  const Trajectory est_rigid = transformed(ref, 1.0, s_rot, Eigen::Vector3d(1, 2, 3), 0.01, 0.01, rng);
  const EvaluationResult origin = rotkit::estimate::evaluate_trajectory(ref, est_rigid, o);
  EXPECT_LT(origin.errors.translation_m[0], 1e-12);
  EXPECT_LT(origin.errors.rotation_rad[0], 1e-12);
  // The expected transform: P_ref,0 P_est,0^-1.
  const Matrix4 expected = pose_matrix(ref, 0) * pose_matrix(est_rigid, 0).inverse();
  const Eigen::Matrix3d expected_r = expected.topLeftCorner<3, 3>();
  const Eigen::Vector3d expected_t = expected.topRightCorner<3, 1>();
  EXPECT_LT((origin.alignment.rotation - expected_r).norm(), 1e-12);
  EXPECT_LT((origin.alignment.translation - expected_t).norm(), 1e-9);
}

TEST(TrajectoryEvaluation, AlignFirstNUsesOnlyThosePoses) {
  std::mt19937_64 rng(4);
  const Trajectory ref = random_trajectory(300, 0.05, 1.0, rng);
  const Eigen::Quaterniond s_rot(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  Trajectory est = transformed(ref, 1.0, s_rot, Eigen::Vector3d(0, 1, 0), 0, 0, rng);
  // Past pose 50 the estimate drifts away: an alignment on the first 50 is exact for them.
  for (std::size_t i = 50; i < est.size(); ++i) est.positions[i] += Eigen::Vector3d(0.01 * static_cast<double>(i - 50), 0, 0);
  EvaluationOptions o;
  o.alignment.kind = AlignmentKind::se3;
  o.alignment.first_poses = 50;
  const EvaluationResult r = rotkit::estimate::evaluate_trajectory(ref, est, o);
  EXPECT_EQ(r.alignment.poses_used, 50u);
  for (std::size_t i = 0; i < 50; ++i) EXPECT_LT(r.errors.translation_m[i], 1e-9);
  EXPECT_NEAR(r.errors.translation_m[299], 0.01 * 249, 1e-6);
}

TEST(TrajectoryEvaluation, DegenerateAlignmentIsRefused) {
  Trajectory ref, est;
  for (int i = 0; i < 20; ++i) {
    ref.times_s.push_back(i);
    ref.rotations.push_back(Eigen::Quaterniond::Identity());
    ref.positions.emplace_back(i, 0, 0);  // a straight line: the rotation about it is free
  }
  est = ref;
  EvaluationOptions o;
  o.alignment.kind = AlignmentKind::se3;
  EXPECT_THROW(rotkit::estimate::evaluate_trajectory(ref, est, o), rotkit::DegenerateInput);
  o.alignment.kind = AlignmentKind::sim3;
  EXPECT_THROW(rotkit::estimate::evaluate_trajectory(ref, est, o), rotkit::DegenerateInput);
  // Rotation-only trajectories cannot be aligned by positions.
  Trajectory rot_only = ref;
  rot_only.positions.clear();
  EXPECT_THROW(rotkit::estimate::evaluate_trajectory(rot_only, rot_only, o), rotkit::InvalidInput);
}

TEST(TrajectoryEvaluation, BodyToSensorRotationIsRemoved) {
  std::mt19937_64 rng(5);
  const Trajectory ref = random_trajectory(500, 0.02, 1.0, rng);
  const Eigen::Quaterniond a(Eigen::AngleAxisd(1.0, Eigen::Vector3d(0, 1, 1).normalized()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 0, 0)));
  // R_est = A^-1 R_ref B^-1 (so R_ref = A R_est B), rotation only.
  Trajectory est;
  est.times_s = ref.times_s;
  for (const auto& q : ref.rotations) est.rotations.push_back((a.conjugate() * q * b.conjugate() * small_rotation(0.002, rng)).normalized());
  Trajectory ref_rot = ref;
  ref_rot.positions.clear();
  EvaluationOptions o;
  o.alignment.kind = AlignmentKind::rotation;
  o.remove_rotation_offset = true;
  const EvaluationResult r = rotkit::estimate::evaluate_trajectory(ref_rot, est, o);
  EXPECT_FALSE(r.has_positions);
  EXPECT_TRUE(r.errors.translation_m.empty());
  EXPECT_LT(Eigen::AngleAxisd(r.alignment.rotation.transpose() * a.toRotationMatrix()).angle(), 1e-3);
  EXPECT_LT(Eigen::AngleAxisd(r.offset.rotation.transpose() * b.toRotationMatrix()).angle(), 1e-3);
  EXPECT_NEAR(r.offset.angle_rad, 0.3, 1e-3);
  EXPECT_NEAR(r.rotation.rmse, std::sqrt(3.0) * 0.002, 0.001);
  // Without removing the offset the error is about the offset's angle.
  o.remove_rotation_offset = false;
  const EvaluationResult kept = rotkit::estimate::evaluate_trajectory(ref_rot, est, o);
  EXPECT_GT(kept.rotation.median, 0.1);
}

// RPE from the definition: E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), pairs found by the test's own loops.
TEST(TrajectoryEvaluation, RpeMatchesTheDefinitionInFramesMetresAndSeconds) {
  std::mt19937_64 rng(6);
  const Trajectory ref = random_trajectory(300, 0.1, 2.0, rng);
  const Trajectory est = transformed(ref, 1.0, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.01, 0.05, rng);
  for (DeltaUnit unit : {DeltaUnit::frames, DeltaUnit::metres, DeltaUnit::seconds}) {
    for (bool all_pairs : {true, false}) {
      const double delta = unit == DeltaUnit::frames ? 7 : unit == DeltaUnit::metres ? 3.0 : 1.25;
      // The pairs by the definition.
      std::vector<std::pair<std::size_t, std::size_t>> pairs;
      std::vector<double> dist(ref.size(), 0.0);
      for (std::size_t i = 1; i < ref.size(); ++i) dist[i] = dist[i - 1] + (ref.positions[i] - ref.positions[i - 1]).norm();
      for (std::size_t i = 0; i < ref.size();) {
        std::size_t j = i + 1;
        if (unit == DeltaUnit::frames) j = i + 7;
        if (unit == DeltaUnit::metres) while (j < ref.size() && dist[j] - dist[i] < delta) ++j;
        if (unit == DeltaUnit::seconds) while (j < ref.size() && ref.times_s[j] - ref.times_s[i] < delta) ++j;
        if (j >= ref.size()) break;
        pairs.emplace_back(i, j);
        i = all_pairs ? i + 1 : j;
      }
      EvaluationOptions o;
      o.metric = Metric::rpe;
      o.rpe.delta = delta;
      o.rpe.unit = unit;
      o.rpe.all_pairs = all_pairs;
      const EvaluationResult r = rotkit::estimate::evaluate_trajectory(ref, est, o);
      ASSERT_EQ(r.errors.size(), pairs.size()) << to_string(unit) << all_pairs;
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        const auto [i, j] = pairs[k];
        ASSERT_EQ(r.errors.reference_first[k], i);
        ASSERT_EQ(r.errors.reference_second[k], j);
        const Matrix4 e = (pose_matrix(ref, i).inverse() * pose_matrix(ref, j)).inverse() *
                          (pose_matrix(est, i).inverse() * pose_matrix(est, j));
        const double t_norm = e.topRightCorner<3, 1>().norm();
        EXPECT_NEAR(r.errors.translation_m[k], t_norm, 1e-9);
        EXPECT_NEAR(r.errors.rotation_rad[k], angle_axis_angle(e), 1e-9);
        EXPECT_NEAR(r.errors.full[k], (e - Matrix4::Identity()).norm(), 1e-9);
      }
    }
  }
}

TEST(TrajectoryEvaluation, RpeIgnoresARigidTransformOfTheEstimate) {
  std::mt19937_64 rng(7);
  const Trajectory ref = random_trajectory(200, 0.1, 1.0, rng);
  const Trajectory est = transformed(ref, 1.0, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.01, 0.02, rng);
  std::mt19937_64 rng2(8);
  const Trajectory moved = transformed(est, 1.0, Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d::UnitY())),
                                       Eigen::Vector3d(5, 5, 5), 0, 0, rng2);
  EvaluationOptions o;
  o.metric = Metric::rpe;
  const auto a = rotkit::estimate::evaluate_trajectory(ref, est, o);
  const auto b = rotkit::estimate::evaluate_trajectory(ref, moved, o);
  EXPECT_NEAR(a.translation.rmse, b.translation.rmse, 1e-9);
  EXPECT_NEAR(a.rotation.rmse, b.rotation.rmse, 1e-9);
}

// The KITTI devkit's evaluate_odometry.cpp loops, written again here.
TEST(TrajectoryEvaluation, KittiDriftMatchesTheDevkitDefinition) {
  std::mt19937_64 rng(9);
  const Trajectory ref = random_trajectory(1500, 0.1, 10.0, rng);  // ~1.5 km
  // An estimate with a heading drift of 0.01 deg per frame and a 1 % scale error.
  Trajectory est = ref;
  Eigen::Quaterniond drift = Eigen::Quaterniond::Identity();
  for (std::size_t i = 1; i < ref.size(); ++i) {
    const Matrix4 step = pose_matrix(ref, i - 1).inverse() * pose_matrix(ref, i);
    drift = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * kPi / 180, Eigen::Vector3d::UnitZ()));
    Matrix4 step_est = step;
    step_est.topLeftCorner<3, 3>() = drift.toRotationMatrix() * step.topLeftCorner<3, 3>();
    step_est.topRightCorner<3, 1>() *= 1.01;
    const Matrix4 p = pose_matrix(est, i - 1) * step_est;
    est.rotations[i] = Eigen::Quaterniond(Eigen::Matrix3d(p.topLeftCorner<3, 3>())).normalized();
    est.positions[i] = p.topRightCorner<3, 1>();
  }
  std::vector<double> dist(ref.size(), 0.0);
  for (std::size_t i = 1; i < ref.size(); ++i) dist[i] = dist[i - 1] + (ref.positions[i] - ref.positions[i - 1]).norm();
  const double lengths[] = {100, 200, 300, 400, 500, 600, 700, 800};
  double t_sum = 0, r_sum = 0;
  std::size_t count = 0;
  for (std::size_t first = 0; first < ref.size(); first += 10) {
    for (double len : lengths) {
      long last = -1;
      for (std::size_t i = first; i < dist.size(); ++i) {
        if (dist[i] > dist[first] + len) {
          last = static_cast<long>(i);
          break;
        }
      }
      if (last == -1) continue;
      const Matrix4 delta_gt = pose_matrix(ref, first).inverse() * pose_matrix(ref, static_cast<std::size_t>(last));
      const Matrix4 delta_result = pose_matrix(est, first).inverse() * pose_matrix(est, static_cast<std::size_t>(last));
      const Matrix4 pose_error = delta_result.inverse() * delta_gt;
      r_sum += devkit_angle(pose_error) / len;
      t_sum += pose_error.topRightCorner<3, 1>().norm() / len;
      ++count;
    }
  }
  ASSERT_GT(count, 100u);
  EvaluationOptions o;
  o.metric = Metric::kitti;
  o.association.max_difference_s = 0.001;
  const EvaluationResult r = rotkit::estimate::evaluate_trajectory(ref, est, o);
  EXPECT_EQ(r.kitti.segments, count);
  EXPECT_NEAR(r.kitti.translation_drift, t_sum / static_cast<double>(count), 1e-9);
  // The devkit's acos loses precision near 0 (~1e-8 rad): compare to that.
  EXPECT_NEAR(r.kitti.rotation_drift_rad_per_m, r_sum / static_cast<double>(count), 1e-9);
  EXPECT_GT(r.kitti.translation_drift, 0.001);  // the scale and heading errors show
  EXPECT_EQ(r.translation.count, count);
  EXPECT_NEAR(r.translation.mean, r.kitti.translation_drift, 1e-12);
}

TEST(TrajectoryEvaluation, IndexAssociationAndBadInput) {
  std::mt19937_64 rng(10);
  Trajectory ref = random_trajectory(50, 0.1, 1.0, rng);
  ref.times_s.clear();
  Trajectory est = ref;
  const auto r = rotkit::estimate::evaluate_trajectory(ref, est, {});
  EXPECT_TRUE(r.association.by_index);
  EXPECT_LT(r.translation.max, 1e-12);
  est.rotations.pop_back();
  est.positions.pop_back();
  EXPECT_THROW(rotkit::estimate::evaluate_trajectory(ref, est, {}), rotkit::InvalidInput);
  Trajectory bad = ref;
  bad.positions[3].x() = std::nan("");
  EXPECT_THROW(rotkit::estimate::evaluate_trajectory(ref, bad, {}), rotkit::InvalidInput);
  bad = ref;
  bad.rotations[2].coeffs() *= 2.0;
  EXPECT_THROW(rotkit::estimate::evaluate_trajectory(ref, bad, {}), rotkit::InvalidInput);
  EXPECT_THROW(rotkit::estimate::parse_alignment_kind("se4"), rotkit::InvalidInput);
  EXPECT_EQ(rotkit::estimate::parse_delta_unit("m"), DeltaUnit::metres);
  EvaluationOptions o;
  o.metric = Metric::rpe;
  o.rpe.delta = 1000;
  EXPECT_THROW(rotkit::estimate::evaluate_trajectory(ref, ref, o), rotkit::InvalidInput);
}

}  // namespace
