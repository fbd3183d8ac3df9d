// The shared robust losses: agreement with Ceres' own loss functions (an
// independent implementation), the closed forms of robust_loss.h, rho' and
// rho'' against central differences, limits at s = 0 and s = inf, and the
// NAME[:SCALE] parser's round trip and refusals.
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <ceres/loss_function.h>
#include <gtest/gtest.h>

#include "rotkit/core/ceres_loss.h"
#include "rotkit/core/error.h"
#include "rotkit/core/robust_loss.h"

namespace {

using rotkit::LossKind;
using rotkit::RobustLoss;

const double kSquaredNorms[] = {0.0, 1e-300, 1e-12, 1e-4, 0.01, 0.2, 0.99, 1.0, 1.01, 2.0, 17.0, 1e6, 1e150};

std::unique_ptr<ceres::LossFunction> ceres_builtin(LossKind kind, double c) {
  switch (kind) {
    case LossKind::huber: return std::make_unique<ceres::HuberLoss>(c);
    case LossKind::cauchy: return std::make_unique<ceres::CauchyLoss>(c);
    case LossKind::tukey: return std::make_unique<ceres::TukeyLoss>(c);
    case LossKind::soft_l1: return std::make_unique<ceres::SoftLOneLoss>(c);
    case LossKind::arctan: return std::make_unique<ceres::ArctanLoss>(c * c);
    default: return nullptr;
  }
}

TEST(RobustLoss, MatchesCeresBuiltinLosses) {
  for (LossKind kind : {LossKind::huber, LossKind::cauchy, LossKind::tukey, LossKind::soft_l1, LossKind::arctan}) {
    for (double c : {1e-3, 0.0872665, 1.0, 250.0}) {
      const auto reference = ceres_builtin(kind, c);
      const RobustLoss loss{kind, c};
      for (double base : kSquaredNorms) {
        const double s = base * c * c;
        double want[3], got[3];
        reference->Evaluate(s, want);
        loss.evaluate(s, got);
        for (int k = 0; k < 3; ++k) {
          // Ceres' rho of cauchy, tukey and soft_l1 cancels for s << c^2
          // (c^2 log(1 + s/c^2), c^2 (1 - v^3)): it is good to ~eps c^2 only.
          const double unit = k == 0 ? std::max(std::abs(want[0]), 1e-2 * c * c) : std::max(1.0, std::abs(want[k]));
          EXPECT_NEAR(got[k], want[k], 1e-13 * unit)
              << rotkit::to_string(loss) << " s=" << s << " k=" << k;
        }
      }
    }
  }
}

// rho(s) from the per-residual costs of robust_loss.h's table: cost(r) = rho(r^2)/2.
double closed_form_cost(LossKind kind, double c, double r) {
  const double x = r * r / (c * c);
  switch (kind) {
    case LossKind::none: return r * r / 2;
    case LossKind::huber: return r <= c ? r * r / 2 : c * r - c * c / 2;
    case LossKind::soft_l1: return c * c * (std::sqrt(1 + x) - 1);
    case LossKind::cauchy: return c * c / 2 * std::log(1 + x);
    case LossKind::arctan: return c * c / 2 * std::atan(x);
    case LossKind::geman_mcclure: return r * r / 2 * c * c / (c * c + r * r);
    case LossKind::tukey: return r <= c ? c * c / 6 * (1 - std::pow(1 - x, 3)) : c * c / 6;
    case LossKind::truncated_least_squares: return std::min(r * r, c * c) / 2;
  }
  return NAN;
}

TEST(RobustLoss, EqualsTheDocumentedCostsAndTheirDerivatives) {
  for (LossKind kind : rotkit::kAllLossKinds) {
    for (double c : {0.01, 1.0, 30.0}) {
      const RobustLoss loss{kind, c};
      for (double rel : {0.0, 0.05, 0.3, 0.8, 1.3, 2.5, 10.0, 1e3}) {
        const double r = rel * c;
        const double s = r * r;
        EXPECT_NEAR(loss.rho(s) / 2, closed_form_cost(kind, c, r), 1e-12 * std::max(c * c, s))
            << rotkit::to_string(loss) << " r=" << r;
        // rho' and rho'' against central differences of rho (away from the
        // kinks of huber, tukey and tls at s = c^2).
        if (s == 0 || std::abs(rel - 1.0) < 0.1) continue;
        const double h = 1e-5 * s;
        const double d1 = (loss.rho(s + h) - loss.rho(s - h)) / (2 * h);
        const double d2 = (loss.weight(s + h) - loss.weight(s - h)) / (2 * h);
        double e[3];
        loss.evaluate(s, e);
        EXPECT_NEAR(e[1], d1, 1e-6 * std::max(1.0, std::abs(d1))) << rotkit::to_string(loss) << " s=" << s;
        EXPECT_NEAR(e[2], d2, 1e-5 * std::max(1.0 / (c * c), std::abs(d2))) << rotkit::to_string(loss) << " s=" << s;
      }
    }
  }
}

TEST(RobustLoss, QuadraticNearZeroAndFiniteWeightsAtInfinity) {
  const double inf = std::numeric_limits<double>::infinity();
  for (LossKind kind : rotkit::kAllLossKinds) {
    const RobustLoss loss{kind, 0.5};
    double e[3];
    loss.evaluate(0.0, e);
    EXPECT_EQ(e[0], 0.0) << rotkit::to_string(kind);
    EXPECT_EQ(e[1], 1.0) << rotkit::to_string(kind);
    EXPECT_NEAR(loss.rho(1e-10), 1e-10, 1e-18) << rotkit::to_string(kind);
    loss.evaluate(inf, e);
    EXPECT_FALSE(std::isnan(e[0]) || std::isnan(e[1]) || std::isnan(e[2])) << rotkit::to_string(kind);
    EXPECT_GE(e[1], 0.0) << rotkit::to_string(kind);
    EXPECT_LE(e[1], 1.0) << rotkit::to_string(kind);
    if (kind != LossKind::none) {
      EXPECT_LT(e[1], 1e-100) << rotkit::to_string(kind);
    }
    // Weights never increase with the residual.
    double previous = 1.0;
    for (double s : kSquaredNorms) {
      const double w = loss.weight(s);
      EXPECT_LE(w, previous) << rotkit::to_string(kind) << " s=" << s;
      previous = w;
    }
  }
}

TEST(RobustLoss, RedescendingLossesBoundTheCost) {
  for (LossKind kind : {LossKind::geman_mcclure, LossKind::tukey, LossKind::truncated_least_squares,
                        LossKind::arctan}) {
    const RobustLoss loss{kind, 2.0};
    EXPECT_LE(loss.rho(1e300), 4.0 * 1.6) << rotkit::to_string(kind);
    EXPECT_FALSE(loss.convex());
  }
  EXPECT_TRUE((RobustLoss{LossKind::huber, 1.0}).convex());
  EXPECT_TRUE((RobustLoss{LossKind::soft_l1, 1.0}).convex());
  EXPECT_FALSE((RobustLoss{LossKind::cauchy, 1.0}).convex());
}

TEST(RobustLoss, CeresAdapterIsTheSameFunction) {
  EXPECT_EQ(rotkit::make_ceres_loss(RobustLoss{}), nullptr);
  for (LossKind kind : rotkit::kAllLossKinds) {
    if (kind == LossKind::none) continue;
    const RobustLoss loss{kind, 0.3};
    const auto ceres_loss = rotkit::make_ceres_loss(loss);
    ASSERT_NE(ceres_loss, nullptr);
    for (double s : kSquaredNorms) {
      double a[3], b[3];
      ceres_loss->Evaluate(s, a);
      loss.evaluate(s, b);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(a[k], b[k]);
    }
  }
  EXPECT_THROW(rotkit::make_ceres_loss(RobustLoss{LossKind::cauchy, 0.0}), rotkit::InvalidInput);
}

TEST(RobustLossParser, RoundTripsEveryKindAndScale) {
  for (LossKind kind : rotkit::kAllLossKinds) {
    for (double c : {1e-300, 0.1, 0.08726646259971647, 3.0, 1e300}) {
      const RobustLoss loss{kind, c};
      const RobustLoss back = rotkit::parse_robust_loss(rotkit::to_string(loss));
      EXPECT_EQ(back.kind, kind);
      if (kind != LossKind::none) {
        EXPECT_EQ(back.scale, c) << rotkit::to_string(loss);
      }
    }
  }
}

TEST(RobustLossParser, NamesAliasesAndDefaultScale) {
  EXPECT_EQ(rotkit::parse_loss_kind("geman_mcclure"), LossKind::geman_mcclure);
  EXPECT_EQ(rotkit::parse_loss_kind("geman-mcclure"), LossKind::geman_mcclure);
  EXPECT_EQ(rotkit::parse_loss_kind("gm"), LossKind::geman_mcclure);
  EXPECT_EQ(rotkit::parse_loss_kind("soft-l1"), LossKind::soft_l1);
  EXPECT_EQ(rotkit::parse_loss_kind("truncated_least_squares"), LossKind::truncated_least_squares);
  EXPECT_EQ(rotkit::parse_loss_kind("tls"), LossKind::truncated_least_squares);
  const RobustLoss d = rotkit::parse_robust_loss("cauchy", 0.25);
  EXPECT_EQ(d.kind, LossKind::cauchy);
  EXPECT_EQ(d.scale, 0.25);
  EXPECT_EQ(rotkit::parse_robust_loss("huber:2", 0.25).scale, 2.0);
  EXPECT_EQ(rotkit::parse_robust_loss("none").kind, LossKind::none);
  EXPECT_THROW(rotkit::parse_robust_loss("cauchy"), rotkit::InvalidInput);  // no default: the scale is needed
}

TEST(RobustLossParser, RefusesBadText) {
  for (const char* bad : {"", "Huber:1", "huber:", "huber:0", "huber:-1", "huber:nan", "huber:inf", "huber:1e999",
                          "huber:1x", "huber: 1", "huber:+1", "huber:1:2", "none:1", "l2", "huber :1", "tls\n"}) {
    EXPECT_THROW(rotkit::parse_robust_loss(bad, 1.0), rotkit::InvalidInput) << bad;
  }
  EXPECT_THROW(rotkit::parse_robust_loss("cauchy", 0.0), rotkit::InvalidInput);
  EXPECT_THROW(rotkit::parse_robust_loss("cauchy", NAN), rotkit::InvalidInput);
  try {
    rotkit::parse_robust_loss("welsch:1");
    FAIL();
  } catch (const rotkit::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("'welsch'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("geman-mcclure"), std::string::npos) << e.what();
  }
}

}  // namespace

// ---- registry lookup (rotkit/core/registry.h), shared by every module's table
#include <vector>

#include "rotkit/core/registry.h"

namespace {

struct Entry {
  const char* name;
  int value;
};

TEST(Registry, FindsByExactNameAndNamesEveryEntryWhenUnknown) {
  const std::vector<Entry> table = {{"chordal", 1}, {"quat-eigen", 2}, {"l1", 3}};
  EXPECT_EQ(rotkit::lookup_in_registry(table, "l1", "method").value, 3);
  EXPECT_EQ(rotkit::find_in_registry(table, "L1"), nullptr);
  EXPECT_EQ(rotkit::find_in_registry(table, "quat"), nullptr);
  EXPECT_EQ(rotkit::registry_names(table), "chordal, quat-eigen, l1");
  try {
    rotkit::lookup_in_registry(table, std::string("kar\0cher", 8), "method");
    FAIL();
  } catch (const rotkit::InvalidInput& e) {
    EXPECT_STREQ(e.what(), "unknown method 'kar\\x00cher' (expected chordal, quat-eigen, l1)");
  }
  const Entry fixed[] = {{"only", 7}};
  EXPECT_EQ(rotkit::lookup_in_registry(fixed, "only", "format").value, 7);
}

}  // namespace
