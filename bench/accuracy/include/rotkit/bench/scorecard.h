// The representation scorecard of the seed lecture notes (3x3 matrices, Euler
// angles, axis-angle, quaternions, exponential coordinates rated on compact,
// ensure a rotation, compose, inverse, transform points, interpolate,
// blend/average, other linear operations, singularities), measured: storage,
// ns per operation, drift after 10^6 compositions without renormalization,
// interpolation angular-rate uniformity, averaging error and behaviour at the
// singularities (gimbal lock, angle pi), with Ceres' rotation.h timed beside
// rotkit's conversions.
#pragma once

#include <string>

namespace rotkit {
namespace bench {

struct Scorecard {
  std::string markdown;  ///< the whole docs/scorecard.md
  std::string json;      ///< the measured numbers
};

/// quick: fewer repetitions and 10^5 instead of 10^6 compositions (for tests).
Scorecard measure_scorecard(bool quick);

}  // namespace bench
}  // namespace rotkit
