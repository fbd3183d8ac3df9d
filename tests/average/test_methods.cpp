// The registry of methods.h (every entry callable, names unique, lookup errors,
// traits true to behaviour), the iteration driver's caps, and the validation
// of every Options struct of rotkit::average.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>

#include "average_test_util.h"
#include "rotkit/core/registry.h"

using namespace rotkit_test;
namespace avg = rotkit::average;
using rotkit::LossKind;

namespace {


// 30 readings 3 degrees around `truth` and 6 gross outliers, with weights.
struct Data {
  Eigen::Quaterniond truth;
  Samples samples;
  Weights weights;
};
Data contaminated(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Data d;
  d.truth = rotkit::uniform_rotation(rng);
  d.samples = noisy_samples(d.truth, 30, 3 * kRadiansPerDegree, rng);
  for (int i = 0; i < 6; ++i) d.samples.push_back(d.truth * rotkit::quat_from_rotvec(Eigen::Vector3d(2.0, -1.0, 0.5 * i)));
  for (std::size_t i = 0; i < d.samples.size(); ++i) d.weights.push_back(0.5 + 0.1 * static_cast<double>(i % 7));
  return d;
}


TEST(Methods, NamesAreUniqueAndEveryEntryIsComplete) {
  std::set<std::string> names;
  for (const avg::MeanMethod& m : avg::mean_methods()) {
    ASSERT_NE(m.name, nullptr);
    EXPECT_FALSE(std::string(m.name).empty());
    EXPECT_TRUE(names.insert(m.name).second) << "duplicate name " << m.name;
    ASSERT_NE(m.summary, nullptr) << m.name;
    EXPECT_FALSE(std::string(m.summary).empty()) << m.name;
    EXPECT_NE(m.run, nullptr) << m.name;
    EXPECT_EQ(&avg::lookup_mean_method(m.name), &m);
    EXPECT_EQ(avg::find_mean_method(m.name), &m);
  }
  // Every spelling the command line and the benchmarks used before the registry.
  for (const char* old : {"chordal", "quat-eigen", "karcher", "l1", "nlerp", "huber", "cauchy", "geman-mcclure", "tls",
                          "huber-ceres"}) {
    EXPECT_EQ(names.count(old), 1u) << old;
  }
}

TEST(Methods, EveryRobustLossOfCoreHasAnIrlsAndACeresEntry) {
  for (LossKind kind : rotkit::kAllLossKinds) {
    if (kind == LossKind::none) continue;  // the non-robust entries
    int irls = 0, ceres = 0;
    for (const avg::MeanMethod& m : avg::mean_methods()) {
      if (m.loss != kind) continue;
      (m.uses_ceres ? ceres : irls) += 1;
      // The IRLS entry is called by the loss's own name, the Ceres one NAME-ceres.
      EXPECT_EQ(std::string(m.name), std::string(rotkit::to_string(kind)) + (m.uses_ceres ? "-ceres" : ""));
      EXPECT_TRUE(m.robust() && m.iterative && m.geodesic && !m.streamable()) << m.name;
    }
    EXPECT_EQ(irls, 1) << rotkit::to_string(kind);
    EXPECT_EQ(ceres, 1) << rotkit::to_string(kind);
  }
}

TEST(Methods, UnknownNamesAreRefusedListingEveryName) {
  for (const char* bad : {"", "bogus", "Chordal", "huber ", "ceres-huber", "robust:huber"}) {
    EXPECT_EQ(avg::find_mean_method(bad), nullptr) << bad;
    try {
      avg::lookup_mean_method(bad);
      ADD_FAILURE() << "no error for '" << bad << "'";
    } catch (const rotkit::InvalidInput& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("unknown averaging method"), std::string::npos) << what;
      for (const avg::MeanMethod& m : avg::mean_methods()) {
        EXPECT_NE(what.find(std::string(m.name)), std::string::npos) << what << " lacks " << m.name;
      }
    }
  }
}

TEST(Methods, EveryEntryAveragesAndItsTraitsHold) {
  const Data d = contaminated(71);
  const avg::MeanMethodOptions options = test_method_options();
  const avg::MeanResult l2 = avg::karcher_mean(d.samples, d.weights);
  for (const avg::MeanMethod& m : avg::mean_methods()) {
    SCOPED_TRACE(m.name);
    const avg::MeanResult r = m.run(d.samples, d.weights, options);
    ASSERT_TRUE(r.rotation.coeffs().allFinite());
    EXPECT_EQ(r.count, d.samples.size());
    // The robust means and the L1 median resist the 6 outliers better than
    // the L2 mean; the redescending losses and the median see through them
    // (the convex huber and soft_l1 keep a pull of about c per outlier).
    if (m.robust() || std::string(m.name) == "l1") {
      EXPECT_LT(angle(r.rotation, d.truth), angle(l2.rotation, d.truth));
      if (!rotkit::RobustLoss{m.loss, 1.0}.convex()) {
        EXPECT_LT(angle(r.rotation, d.truth), 2 * kRadiansPerDegree);
      }
    } else {
      EXPECT_LT(angle(r.rotation, d.truth), 60 * kRadiansPerDegree);
    }
    // robust: a loss, robust weights and outlier flags (the 6 outliers, 3 sigma noise << 60 deg).
    if (m.robust()) {
      EXPECT_EQ(r.robust_weights.size(), d.samples.size());
      EXPECT_EQ(r.outlier_flags.size(), d.samples.size());
      EXPECT_EQ(r.outlier_indices.size(), 6u);
    } else {
      EXPECT_TRUE(r.robust_weights.empty());
      EXPECT_TRUE(r.outlier_indices.empty());
    }
    // iterative: reports its updates; the closed forms report none.
    if (m.iterative) {
      EXPECT_GT(r.iterations, 0);
    } else {
      EXPECT_EQ(r.iterations, 0);
      EXPECT_TRUE(r.converged);
    }
    // streamable: the stream gives the batch rotation and weights.
    if (m.streamable()) {
      const auto stream = m.make_stream(options);
      for (std::size_t i = 0; i < d.samples.size(); ++i) stream->add(d.samples[i], d.weights[i]);
      EXPECT_EQ(stream->count(), d.samples.size());
      const avg::MeanResult s = stream->result();
      EXPECT_LT(angle(s.rotation, r.rotation), 1e-13);
      EXPECT_NEAR(stream->total_weight(), r.total_weight, 1e-12 * r.total_weight);
      EXPECT_NEAR(s.effective_count, r.effective_count, 1e-12 * r.effective_count);
      EXPECT_NEAR(s.uniqueness.eigengap, r.uniqueness.eigengap, 1e-12);
    }
    // uses_ceres: the same minimum as the IRLS entry of its loss.
    if (m.uses_ceres) {
      const avg::MeanResult irls = avg::lookup_mean_method(rotkit::to_string(m.loss)).run(d.samples, d.weights, options);
      EXPECT_LT(angle(r.rotation, irls.rotation), 1e-9);
      EXPECT_EQ(r.outlier_indices, irls.outlier_indices);
    }
  }
}

TEST(Methods, RobustEntriesUseTheirOwnLossAndTheCallersScale) {
  const Data d = contaminated(72);
  for (const avg::MeanMethod& m : avg::mean_methods()) {
    if (!m.robust()) continue;
    SCOPED_TRACE(m.name);
    avg::MeanMethodOptions options = test_method_options();
    // The kind in the options is ignored: the entry's is used.
    options.loss.kind = m.loss == LossKind::huber ? LossKind::cauchy : LossKind::huber;
    avg::RobustMeanOptions direct = options;
    direct.loss.kind = m.loss;
    const avg::MeanResult via_registry = m.run(d.samples, d.weights, options);
    const avg::MeanResult expected =
        m.uses_ceres ? avg::robust_mean_ceres(d.samples, d.weights, direct) : avg::robust_mean(d.samples, d.weights, direct);
    EXPECT_EQ(via_registry.rotation.coeffs(), expected.rotation.coeffs());
    EXPECT_EQ(via_registry.robust_weights, expected.robust_weights);
    // The scale is the caller's: 179 degrees flags none of the outliers (< 171 degrees away) ...
    options.loss.scale = 179 * kRadiansPerDegree;
    EXPECT_TRUE(m.run(d.samples, d.weights, options).outlier_indices.empty());
    // ... and a bad scale is refused, naming it.
    options.loss.scale = 0;
    expect_invalid([&] { m.run(d.samples, d.weights, options); }, {"loss.scale"}, m.name);
  }
}

// A scale so small that every robust weight is zero (c^2 underflows): the
// cost is flat at the estimate, which every robust entry reports naming its
// loss, with robust weights of 0 (not the tiny floor Ceres puts on rho').
// Huber is the exception: its weight c / theta stays positive at any scale
// (an L1 cost beyond c), so its cost is never flat.
TEST(Methods, RobustEntriesReportAFlatCostNamingTheirLoss) {
  const Samples s = {Eigen::Quaterniond::Identity(), rotkit::quat_from_rotvec(Eigen::Vector3d(M_PI / 2, 0, 0))};
  for (const avg::MeanMethod& m : avg::mean_methods()) {
    if (!m.robust()) continue;
    if (m.loss == LossKind::huber) {
      avg::MeanMethodOptions options;
      options.loss.scale = 1e-300;
      const avg::MeanResult r = m.run(s, {}, options);
      EXPECT_GT(r.robust_weights.at(0), 0.0) << m.name;
      EXPECT_EQ(r.uniqueness.reason.find("no sample has weight"), std::string::npos) << m.name;
      continue;
    }
    SCOPED_TRACE(m.name);
    avg::MeanMethodOptions options;
    options.loss.scale = 1e-300;
    const avg::MeanResult r = m.run(s, {}, options);
    EXPECT_TRUE(r.rotation.coeffs().allFinite());
    EXPECT_FALSE(r.uniqueness.unique);
    EXPECT_NE(r.uniqueness.reason.find(std::string("no sample has weight under the ") + rotkit::to_string(m.loss) +
                                       " loss"),
              std::string::npos)
        << r.uniqueness.reason;
    EXPECT_EQ(r.robust_weights, std::vector<double>(2, 0.0));
    EXPECT_FALSE(r.converged);
  }
}

TEST(Methods, NonRobustEntriesIgnoreTheLossAndClosedFormsTheIterationControls) {
  const Data d = contaminated(73);
  for (const avg::MeanMethod& m : avg::mean_methods()) {
    if (m.robust()) continue;
    SCOPED_TRACE(m.name);
    const avg::MeanResult reference = m.run(d.samples, d.weights, {});
    avg::MeanMethodOptions other;
    other.loss = {LossKind::none, -1.0};  // invalid for a robust mean: not read here
    other.outlier_threshold_rad = 1;
    EXPECT_EQ(m.run(d.samples, d.weights, other).rotation.coeffs(), reference.rotation.coeffs());
    if (!m.iterative) {
      other.max_iterations = 0;
      other.tolerance_rad = 1;
      EXPECT_EQ(m.run(d.samples, d.weights, other).rotation.coeffs(), reference.rotation.coeffs());
    }
  }
}

// The iteration driver: max_iterations caps the updates of every iterative
// entry, and 0 updates return the start (the chordal mean, from which karcher,
// the L1 median and hence the robust means start).
TEST(Methods, IterationCapsAreHonoured) {
  const Data d = contaminated(74);
  const avg::MeanResult chordal = avg::chordal_mean(d.samples, d.weights);
  for (const avg::MeanMethod& m : avg::mean_methods()) {
    if (!m.iterative) continue;
    SCOPED_TRACE(m.name);
    avg::MeanMethodOptions options = test_method_options();
    for (int cap : {0, 1, 3}) {
      options.max_iterations = cap;
      const avg::MeanResult r = m.run(d.samples, d.weights, options);
      // Ceres' iterations plus those of the IRLS polish, each capped.
      EXPECT_LE(r.iterations, m.uses_ceres ? 2 * cap + 1 : cap) << "cap " << cap;
      if (!m.uses_ceres) {
        EXPECT_FALSE(r.converged) << "cap " << cap << ": 6 outliers need more than 3 updates";
        EXPECT_EQ(r.iterations, cap);
      }
      if (cap == 0 && !m.uses_ceres) {
        EXPECT_EQ(r.iterations, 0);
        EXPECT_EQ(r.final_step_rad, 0.0);
        EXPECT_LT(angle(r.rotation, chordal.rotation), 1e-15);
      }
    }
    options.max_iterations = 200;
    const avg::MeanResult full = m.run(d.samples, d.weights, options);
    EXPECT_TRUE(full.converged);
    EXPECT_LT(full.iterations, 200);
    EXPECT_LE(full.final_step_rad, 1e-6);
  }
}

// Every Options struct is validated by the library: each bad field gives
// InvalidInput naming the method and the field.
TEST(Options, EveryBadFieldIsRefusedNamingIt) {
  const Samples s = {Eigen::Quaterniond::Identity(), rotkit::quat_from_rotvec(Eigen::Vector3d(0.1, 0, 0))};
  struct Bad {
    std::string field;
    std::function<void(avg::RobustMeanOptions&)> set;
    bool robust_only;
  };
  const std::vector<Bad> bad = {
      {"unit_norm_tolerance", [](auto& o) { o.unit_norm_tolerance = -1e-3; }, false},
      {"unit_norm_tolerance", [](auto& o) { o.unit_norm_tolerance = kNaN; }, false},
      {"unit_norm_tolerance", [](auto& o) { o.unit_norm_tolerance = kInf; }, false},
      {"max_iterations", [](auto& o) { o.max_iterations = -1; }, false},
      {"tolerance_rad", [](auto& o) { o.tolerance_rad = -1e-12; }, false},
      {"tolerance_rad", [](auto& o) { o.tolerance_rad = kNaN; }, false},
      {"tolerance_rad", [](auto& o) { o.tolerance_rad = kInf; }, false},
      {"loss.scale", [](auto& o) { o.loss.scale = 0; }, true},
      {"loss.scale", [](auto& o) { o.loss.scale = -0.1; }, true},
      {"loss.scale", [](auto& o) { o.loss.scale = kNaN; }, true},
      {"loss.scale", [](auto& o) { o.loss.scale = kInf; }, true},
      {"loss must be a robust loss", [](auto& o) { o.loss.kind = LossKind::none; }, true},
      {"outlier_threshold_rad", [](auto& o) { o.outlier_threshold_rad = -1; }, true},
      {"outlier_threshold_rad", [](auto& o) { o.outlier_threshold_rad = kNaN; }, true},
      {"outlier_threshold_rad", [](auto& o) { o.outlier_threshold_rad = kInf; }, true},
  };
  using MeanFn = avg::MeanResult (*)(const Samples&, const Weights&, const avg::MeanOptions&);
  const std::vector<std::pair<std::string, MeanFn>> plain = {
      {"chordal_mean", &avg::chordal_mean}, {"quaternion_eigen_mean", &avg::quaternion_eigen_mean},
      {"karcher_mean", &avg::karcher_mean}, {"l1_median", &avg::l1_median}, {"nlerp_mean", &avg::nlerp_mean}};
  using RobustFn = avg::MeanResult (*)(const Samples&, const Weights&, const avg::RobustMeanOptions&);
  const std::vector<std::pair<std::string, RobustFn>> robust = {{"robust_mean", &avg::robust_mean},
                                                                {"robust_mean_ceres", &avg::robust_mean_ceres}};
  for (const Bad& b : bad) {
    avg::RobustMeanOptions o;
    b.set(o);
    expect_invalid([&] { avg::validate(o, "somewhere"); }, {"somewhere: ", b.field}, b.field);
    for (const auto& entry : robust) {
      expect_invalid([&] { entry.second(s, {}, o); }, {entry.first + ": ", b.field}, entry.first + " " + b.field);
    }
    if (b.robust_only) {
      EXPECT_NO_THROW(avg::validate(static_cast<const avg::MeanOptions&>(o), "somewhere")) << b.field;
      continue;
    }
    expect_invalid([&] { avg::validate(static_cast<const avg::MeanOptions&>(o), "somewhere"); },
                   {"somewhere: ", b.field}, b.field);
    for (const auto& entry : plain) {
      expect_invalid([&] { entry.second(s, {}, o); }, {entry.first + ": ", b.field}, entry.first + " " + b.field);
    }
  }
  // The accumulators take only the tolerance, checked on construction.
  expect_invalid([] { avg::ChordalAccumulator a(-1.0); }, {"unit_norm_tolerance"}, "ChordalAccumulator");
  expect_invalid([] { avg::QuaternionEigenAccumulator a(kNaN); }, {"unit_norm_tolerance"}, "QuaternionEigenAccumulator");
  // Valid edge values are accepted: 0 iterations, tolerances of 0.
  avg::RobustMeanOptions edge;
  edge.max_iterations = 0;
  edge.tolerance_rad = 0;
  edge.unit_norm_tolerance = 0;
  EXPECT_NO_THROW(avg::validate(edge, "edge"));
  EXPECT_NO_THROW(avg::robust_mean(s, {}, edge));
}

TEST(Options, DefaultsAreDocumented) {
  const avg::RobustMeanOptions o;
  EXPECT_EQ(o.loss.kind, LossKind::huber);
  EXPECT_NEAR(o.loss.scale, 5 * rotkit::kRadiansPerDegree, 1e-17);
  EXPECT_EQ(o.outlier_threshold_rad, 0.0);
  EXPECT_EQ(o.max_iterations, 200);
  EXPECT_EQ(o.tolerance_rad, 1e-12);
  EXPECT_EQ(o.unit_norm_tolerance, rotkit::kUnitNormTolerance);
}

}  // namespace
