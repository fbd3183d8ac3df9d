// Shared helpers of the averaging tests: every mean behind one signature,
// seeded sample sets, and sign-agnostic angle measurement.
#pragma once

#include <limits>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "rotkit/average/average.h"
#include "rotkit/core/core.h"

namespace rotkit_test {

inline constexpr double kPi = 3.141592653589793;
inline const double kNaN = std::numeric_limits<double>::quiet_NaN();
inline const double kInf = std::numeric_limits<double>::infinity();

using rotkit::average::MeanResult;
using rotkit::average::Samples;
using rotkit::average::Weights;

using rotkit::kRadiansPerDegree;

/// Geodesic angle between two rotations in radians (q and -q equal).
inline double angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return rotkit::geodesic_distance(a, b);
}

/// The options the typed tests run every registry entry with: the defaults,
/// and a robust scale of 20 degrees.
inline rotkit::average::MeanMethodOptions test_method_options() {
  rotkit::average::MeanMethodOptions o;
  o.loss.scale = 20 * kRadiansPerDegree;
  return o;
}

struct Method {
  std::string name;
  std::function<MeanResult(const Samples&, const Weights&)> run;
  bool geodesic;  ///< a geodesic mean (Karcher, L1, robust): slerp closed forms apply
};

/// Every batch mean of the registry (rotkit::average::mean_methods()) solved
/// without Ceres, with test_method_options().
inline std::vector<Method> all_methods() {
  std::vector<Method> out;
  for (const rotkit::average::MeanMethod& m : rotkit::average::mean_methods()) {
    if (m.uses_ceres) continue;
    const auto run = m.run;
    out.push_back({m.name, [run](const Samples& s, const Weights& w) { return run(s, w, test_method_options()); },
                   m.geodesic});
  }
  return out;
}

/// Every entry of the registry (the Ceres ones too), plus a stream of every
/// streamable entry fed one sample at a time ("stream-NAME"): every way
/// rotkit::average has to average. `batch` is false for the streams (no
/// residuals, no ball).
struct AnyMethod {
  std::string name;
  std::function<MeanResult(const Samples&, const Weights&)> run;
  bool batch;
  bool robust;
};

inline std::vector<AnyMethod> every_method() {
  std::vector<AnyMethod> out;
  for (const rotkit::average::MeanMethod& m : rotkit::average::mean_methods()) {
    const auto run = m.run;
    out.push_back({m.name, [run](const Samples& s, const Weights& w) { return run(s, w, test_method_options()); },
                   true, m.robust()});
  }
  for (const rotkit::average::MeanMethod& m : rotkit::average::mean_methods()) {
    if (!m.streamable()) continue;
    const auto make_stream = m.make_stream;
    out.push_back({std::string("stream-") + m.name,
                   [make_stream](const Samples& s, const Weights& w) {
                     const auto stream = make_stream(test_method_options());
                     for (std::size_t i = 0; i < s.size(); ++i) stream->add(s[i], w.empty() ? 1.0 : w[i]);
                     return stream->result();
                   },
                   false, false});
  }
  return out;
}

/// n samples R exp(e), e isotropic Gaussian with per-axis sigma (radians).
inline Samples noisy_samples(const Eigen::Quaterniond& center, int n, double sigma_rad, std::mt19937_64& rng) {
  Samples out;
  for (int i = 0; i < n; ++i) out.push_back(rotkit::perturb_gaussian(center, sigma_rad, rng));
  return out;
}

// Runs f and expects InvalidInput whose message contains every one of `parts`
// (`what` names the case in failure messages).
template <typename F>
void expect_invalid(F&& f, const std::vector<std::string>& parts, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << what << ": no error";
  } catch (const rotkit::InvalidInput& e) {
    for (const auto& p : parts) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << what << ": '" << e.what() << "' lacks '" << p << "'";
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": wrong exception type: " << e.what();
  }
}

}  // namespace rotkit_test
