// Private: rotkit matrices to OpenGV's containers (OpenGV stays out of the
// public headers).
#pragma once

#include <string>

#include <Eigen/Core>
#include <opengv/types.hpp>

#include "rotkit/core/error.h"

namespace rotkit {
namespace estimate {
namespace detail {

/// Columns as OpenGV bearing vectors, normalized; throws InvalidInput for a
/// zero or non-finite column, naming `what` and the index.
inline opengv::bearingVectors_t to_bearings(PointsView m, const char* what) {
  opengv::bearingVectors_t out;
  out.reserve(static_cast<std::size_t>(m.cols()));
  for (Eigen::Index i = 0; i < m.cols(); ++i) {
    // Over the largest component first: |v|^2 of a 1e-200 vector underflows.
    const double largest = m.col(i).cwiseAbs().maxCoeff();
    if (!(std::isfinite(largest) && largest > 0.0) || !m.col(i).allFinite()) {
      throw InvalidInput(std::string(what) + " bearing " + std::to_string(i) + " is zero or not finite");
    }
    const Eigen::Vector3d v = m.col(i) / largest;
    out.push_back(v / v.norm());
  }
  return out;
}

inline opengv::points_t to_points(PointsView m) {
  opengv::points_t out;
  out.reserve(static_cast<std::size_t>(m.cols()));
  for (Eigen::Index i = 0; i < m.cols(); ++i) out.push_back(m.col(i));
  return out;
}

}  // namespace detail
}  // namespace estimate
}  // namespace rotkit
