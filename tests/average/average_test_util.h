// Shared helpers of the averaging tests: every mean behind one signature,
// seeded sample sets, and sign-agnostic angle measurement.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "rotkit/average/average.h"
#include "rotkit/core/core.h"

namespace rotkit_test {

using rotkit::average::MeanResult;
using rotkit::average::Samples;
using rotkit::average::Weights;

inline constexpr double kDeg = 3.141592653589793 / 180.0;

/// Geodesic angle between two rotations in radians (q and -q equal).
inline double angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return rotkit::geodesic_distance(a, b);
}

struct Method {
  std::string name;
  std::function<MeanResult(const Samples&, const Weights&)> run;
  bool geodesic;  ///< a geodesic mean (Karcher, L1, robust): slerp closed forms apply
};

/// Every mean of rotkit::average with default options.
inline std::vector<Method> all_methods() {
  using namespace rotkit::average;
  auto robust = [](RobustLoss loss) {
    return [loss](const Samples& s, const Weights& w) {
      RobustMeanOptions o;
      o.loss = loss;
      o.scale_rad = 20 * kDeg;
      return robust_mean(s, w, o);
    };
  };
  return {
      {"chordal", [](const Samples& s, const Weights& w) { return chordal_mean(s, w); }, false},
      {"quat-eigen", [](const Samples& s, const Weights& w) { return quaternion_eigen_mean(s, w); }, false},
      {"karcher", [](const Samples& s, const Weights& w) { return karcher_mean(s, w); }, true},
      {"l1", [](const Samples& s, const Weights& w) { return l1_median(s, w); }, true},
      {"nlerp", [](const Samples& s, const Weights& w) { return nlerp_mean(s, w); }, false},
      {"huber", robust(RobustLoss::huber), true},
      {"cauchy", robust(RobustLoss::cauchy), true},
      {"geman-mcclure", robust(RobustLoss::geman_mcclure), true},
      {"tls", robust(RobustLoss::truncated_least_squares), true},
  };
}

/// all_methods() plus the Ceres robust means and both streaming accumulators
/// (fed one sample at a time): every way rotkit::average has to average.
/// `batch` is false for the accumulators (no residuals, no ball).
struct AnyMethod {
  std::string name;
  std::function<MeanResult(const Samples&, const Weights&)> run;
  bool batch;
  bool robust;
};

inline std::vector<AnyMethod> every_method() {
  using namespace rotkit::average;
  std::vector<AnyMethod> out;
  for (const Method& m : all_methods()) {
    const bool robust = m.name == "huber" || m.name == "cauchy" || m.name == "geman-mcclure" || m.name == "tls";
    out.push_back({m.name, m.run, true, robust});
  }
  for (RobustLoss loss : {RobustLoss::huber, RobustLoss::cauchy, RobustLoss::geman_mcclure,
                          RobustLoss::truncated_least_squares}) {
    out.push_back({std::string("ceres-") + to_string(loss),
                   [loss](const Samples& s, const Weights& w) {
                     RobustMeanOptions o;
                     o.loss = loss;
                     o.scale_rad = 20 * kDeg;
                     return robust_mean_ceres(s, w, o);
                   },
                   true, true});
  }
  out.push_back({"stream-quat-eigen",
                 [](const Samples& s, const Weights& w) {
                   QuaternionEigenAccumulator a;
                   for (std::size_t i = 0; i < s.size(); ++i) a.add(s[i], w.empty() ? 1.0 : w[i]);
                   return a.result();
                 },
                 false, false});
  out.push_back({"stream-chordal",
                 [](const Samples& s, const Weights& w) {
                   ChordalAccumulator a;
                   for (std::size_t i = 0; i < s.size(); ++i) a.add(s[i], w.empty() ? 1.0 : w[i]);
                   return a.result();
                 },
                 false, false});
  return out;
}

/// n samples R exp(e), e isotropic Gaussian with per-axis sigma (radians).
inline Samples noisy_samples(const Eigen::Quaterniond& center, int n, double sigma_rad, std::mt19937_64& rng) {
  Samples out;
  for (int i = 0; i < n; ++i) out.push_back(rotkit::perturb_gaussian(center, sigma_rad, rng));
  return out;
}

}  // namespace rotkit_test
