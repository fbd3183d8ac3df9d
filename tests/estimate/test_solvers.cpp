// The solver registry (solvers.h): every entry runs through its uniform
// entry point, reports its own name, recovers the rotation on data of its
// kind, and its traits say what it does (scale, translation, weights, loss,
// threshold). And the options of every solver are validated in the library.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>

#include "rotkit/core/core.h"
#include "rotkit/core/registry.h"
#include "rotkit/estimate/estimate.h"
#include "test_util.h"

namespace est = rotkit::estimate;
using rotkit_test::angle_between;

namespace {

struct Data {
  Eigen::Matrix3Xd source, target;
};

// Noise-free data of a solver's kind, for a rotation within ~0.3 rad of the
// identity (the eigensolver is local and starts at the identity).
Data data_for(const est::FitSolver& solver, const Eigen::Matrix3d& truth, std::mt19937_64& rng) {
  const int n = 40;
  Data d;
  switch (solver.kind) {
    case est::SolverKind::points: {
      d.source = rotkit_test::random_points(n, 2.0, rng);
      const double c = solver.scale ? 1.7 : 1.0;
      d.target = ((c * truth) * d.source).colwise() + Eigen::Vector3d(0.3, -1.0, 2.0);
      break;
    }
    case est::SolverKind::directions:
      d.source = rotkit_test::random_directions(n, rng);
      d.target = truth * d.source;
      break;
    case est::SolverKind::bearings: {
      // Scene points all around the source camera at depths 4 to 8; a
      // translating target camera for solvers that estimate t.
      Eigen::Matrix3Xd points = rotkit_test::random_directions(n, rng);
      std::uniform_real_distribution<double> depth(4.0, 8.0);
      for (int i = 0; i < n; ++i) points.col(i) *= depth(rng);
      const Eigen::Vector3d t = solver.translation ? Eigen::Vector3d(0.5, -0.2, 0.1) : Eigen::Vector3d::Zero();
      d.target = (truth * points).colwise() + t;
      d.source = points;
      d.source.colwise().normalize();
      d.target.colwise().normalize();
      break;
    }
  }
  return d;
}

est::SolverOptions options_for(const est::FitSolver& solver) {
  est::SolverOptions o;
  if (solver.needs_threshold) o.threshold = 1e-6;
  return o;
}

}  // namespace

TEST(SolverRegistry, NamesAndIdentifiersAreUniqueAndLookedUp) {
  std::set<std::string> names, identifiers;
  for (const est::FitSolver& s : est::fit_solvers()) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    EXPECT_TRUE(identifiers.insert(s.identifier).second) << s.identifier;
    EXPECT_NE(std::string(s.summary), "") << s.name;
    EXPECT_EQ(&est::find_solver(s.name), &s);
    EXPECT_NE(s.fit, nullptr);
    // A robust solver is robust by itself or through its loss.
    if (s.accepts_loss || s.needs_threshold) {
      EXPECT_TRUE(s.robust) << s.name;
    }
  }
  // The spellings of the command line and of Python stay.
  for (const char* name : {"kabsch", "horn", "umeyama", "q-method", "quest", "svd", "flae", "ceres", "ransac"}) {
    EXPECT_NE(rotkit::find_in_registry(est::fit_solvers(), name), nullptr) << name;
  }
  try {
    est::find_solver("kabsh");
    FAIL() << "an unknown solver must throw";
  } catch (const rotkit::InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("kabsh"), std::string::npos) << what;
    EXPECT_NE(what.find("q-method"), std::string::npos) << what;
  }
}

TEST(SolverRegistry, EveryEntryRecoversTheRotationAndReportsItsName) {
  std::mt19937_64 rng(141);
  for (const est::FitSolver& solver : est::fit_solvers()) {
    SCOPED_TRACE(solver.name);
    const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(0.2, -0.1, 0.15));
    const Data d = data_for(solver, truth, rng);
    const est::FitResult r = solver.fit(d.source, d.target, options_for(solver));
    rotkit_test::expect_proper(r);
    EXPECT_EQ(std::string(r.method), solver.name);
    EXPECT_LT(angle_between(r.rotation, truth), 1e-6);
    EXPECT_EQ(r.has_scale, solver.scale);
    if (solver.kind != est::SolverKind::bearings) {
      EXPECT_EQ(r.has_translation, solver.translation);
    }
    if (solver.scale) {
      EXPECT_NEAR(r.scale, 1.7, 1e-9);
    }
    if (!solver.iterative) {
      EXPECT_EQ(r.iterations, 0);
    }
    // The same through the name.
    const est::FitResult by_name = est::fit_with(solver.name, d.source, d.target, options_for(solver));
    EXPECT_EQ(by_name.quaternion.coeffs(), r.quaternion.coeffs());
  }
}

TEST(SolverRegistry, TraitsSayWhatIsRefused) {
  std::mt19937_64 rng(142);
  const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(0.1, 0.05, -0.2));
  for (const est::FitSolver& solver : est::fit_solvers()) {
    SCOPED_TRACE(solver.name);
    const Data d = data_for(solver, truth, rng);
    est::SolverOptions weighted = options_for(solver);
    weighted.weights.values.assign(static_cast<std::size_t>(d.source.cols()), 2.0);
    if (solver.weighted) {
      EXPECT_LT(angle_between(solver.fit(d.source, d.target, weighted).rotation, truth), 1e-6);
    } else {
      EXPECT_THROW(solver.fit(d.source, d.target, weighted), rotkit::InvalidInput);
    }
    est::SolverOptions with_loss = options_for(solver);
    with_loss.loss = rotkit::parse_robust_loss("huber:0.5");
    if (solver.accepts_loss) {
      EXPECT_LT(angle_between(solver.fit(d.source, d.target, with_loss).rotation, truth), 1e-6);
    } else {
      EXPECT_THROW(solver.fit(d.source, d.target, with_loss), rotkit::InvalidInput);
    }
    if (solver.needs_threshold) {
      EXPECT_THROW(solver.fit(d.source, d.target, est::SolverOptions{}), rotkit::InvalidInput);
    }
  }
}

// Every Options struct is validated by the library, and the error names the
// field (the Python bindings no longer check these themselves).
TEST(SolverOptionsValidation, BadFieldsThrowNamingTheField) {
  std::mt19937_64 rng(143);
  const Eigen::Matrix3Xd s = rotkit_test::random_points(20, 1.0, rng);
  const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(0.3, 0.2, 0.1));
  const Eigen::Matrix3Xd t = truth * s;
  const auto expect_field = [](const auto& call, const std::string& field) {
    try {
      call();
      ADD_FAILURE() << field << ": no error";
    } catch (const rotkit::InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    est::FitOptions o;
    o.degeneracy_tolerance = nan;
    expect_field([&] { est::kabsch(s, t, o); }, "degeneracy_tolerance");
    expect_field([&] { est::flae(s, t, o); }, "degeneracy_tolerance");
    o.degeneracy_tolerance = -1.0;
    expect_field([&] { est::davenport_q_method(s, t, o); }, "degeneracy_tolerance");
  }
  {
    est::QuestOptions o;
    o.max_newton_iterations = 0;
    expect_field([&] { est::quest(s, t, o); }, "max_newton_iterations");
  }
  {
    est::RefineOptions o;
    o.max_iterations = 0;
    expect_field([&] { est::ceres_fit(s, t, o); }, "max_iterations");
    o = {};
    o.function_tolerance = nan;
    expect_field([&] { est::ceres_fit(s, t, o); }, "function_tolerance");
    o = {};
    o.gradient_tolerance = -1.0;
    expect_field([&] { est::ceres_fit(s, t, o); }, "gradient_tolerance");
    o = {};
    o.parameter_tolerance = HUGE_VAL;
    expect_field([&] { est::ceres_fit(s, t, o); }, "parameter_tolerance");
    o = {};
    o.inlier_threshold = -0.5;
    expect_field([&] { est::ceres_fit(s, t, o); }, "inlier_threshold");
    o = {};
    o.loss = {rotkit::LossKind::cauchy, 0.0};
    expect_field([&] { est::ceres_fit(s, t, o); }, "scale");
    o = {};
    o.degeneracy_tolerance = nan;
    expect_field([&] { est::ceres_fit(s, t, o); }, "degeneracy_tolerance");
  }
  {
    est::RansacOptions o;
    o.threshold = 0.0;
    expect_field([&] { est::ransac_point_cloud(s, t, o); }, "threshold");
    o = {};
    o.threshold = nan;
    expect_field([&] { est::ransac_rotation_only(s, t, o); }, "threshold");
    o = {};
    o.probability = 1.0;
    expect_field([&] { est::ransac_point_cloud(s, t, o); }, "probability");
    o = {};
    o.max_iterations = 0;
    expect_field([&] { est::ransac_point_cloud(s, t, o); }, "max_iterations");
    o = {};
    o.weights.values.assign(20, 1.0);
    expect_field([&] { est::ransac_point_cloud(s, t, o); }, "weights");
  }
  {
    Eigen::Matrix3Xd bearings = s;
    bearings.colwise().normalize();
    est::EigensolverOptions o;
    o.restarts = 7;
    expect_field([&] { est::bearing_eigensolver(bearings, bearings, o); }, "restarts");
    o = {};
    o.restart_radius_rad = 0.0;
    expect_field([&] { est::bearing_eigensolver(bearings, bearings, o); }, "restart_radius_rad");
  }
}

// Every robust loss of core is accepted by the Ceres refinement: on points
// with 20% gross outliers each recovers the rotation far better than least
// squares, and its inliers are within the default threshold (3 x scale, the
// scale itself for the losses that give zero weight beyond it).
TEST(SolverRegistry, CeresTakesEveryCoreLoss) {
  std::mt19937_64 rng(144);
  const Eigen::Matrix3d truth = rotkit::so3::exp(Eigen::Vector3d(-0.4, 0.3, 0.2));
  const Eigen::Matrix3Xd s = rotkit_test::random_points(60, 1.0, rng);
  Eigen::Matrix3Xd t = rotkit_test::add_noise(truth * s, 1e-3, rng);
  for (int i = 0; i < 60; i += 5) t.col(i) += Eigen::Vector3d(1.0, -2.0, 1.5);
  const double least_squares_error = angle_between(est::kabsch(s, t).rotation, truth);
  for (rotkit::LossKind kind : rotkit::kAllLossKinds) {
    if (kind == rotkit::LossKind::none) continue;
    SCOPED_TRACE(rotkit::to_string(kind));
    est::RefineOptions o;
    o.loss = {kind, 0.01};
    // Redescending losses are local: start from the outlier-free Kabsch
    // rotation's neighbourhood as RANSAC would give it.
    est::RansacOptions ransac;
    ransac.threshold = 0.01;
    const est::FitResult start = est::ransac_point_cloud(s, t, ransac);
    const est::FitResult r = est::refine_rotation(s, t, start, o);
    EXPECT_LT(angle_between(r.rotation, truth), 0.05 * least_squares_error);
    EXPECT_EQ(r.inliers.size(), 48u);
    const bool hard_cutoff = kind == rotkit::LossKind::tukey || kind == rotkit::LossKind::truncated_least_squares;
    for (int i : r.inliers) {
      EXPECT_LE((t.col(i) - r.rotation * s.col(i) - r.translation).norm(), (hard_cutoff ? 1.0 : 3.0) * 0.01) << i;
    }
  }
}
