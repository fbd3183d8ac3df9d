// The JSON object and the warning line of a correlated standard error
// (rotkit/average/effective_sample_size.h), one rendering for `average` and
// `still-segments`.
#pragma once

#include <string>
#include <vector>

#include "cli_common.h"
#include "rotkit/average/effective_sample_size.h"
#include "rotkit/core/types.h"

namespace rotkit {
namespace cli {

inline std::vector<double> degrees3(const Eigen::Vector3d& rad) {
  return {rad[0] * kDegreesPerRadian, rad[1] * kDegreesPerRadian, rad[2] * kDegreesPerRadian};
}

/// {"estimator": ..., "effective_sample_size": [x, y, z], "effective_count",
///  "autocorrelation_time": [..], "lags_used": [..], "standard_error_deg"
///  (correlated, per axis), "independent_standard_error_deg",
///  "batch_means_standard_error_deg", "batches", "batch_size", "covariance"
///  (correlated, 3x3 rad^2, right tangent space of the mean), "ratio",
///  "correlated" (ratio > 2), "warning" when it is}
inline std::string correlated_error_json(const average::CorrelatedError& e) {
  JsonObject o;
  o.add("estimator", "Geyer initial monotone sequence on the tangent residuals, per axis, in input order");
  o.add("effective_sample_size",
        std::vector<double>{e.effective_sample_size[0], e.effective_sample_size[1], e.effective_sample_size[2]});
  o.add("effective_count", e.effective_count);
  o.add("autocorrelation_time",
        std::vector<double>{e.autocorrelation_time[0], e.autocorrelation_time[1], e.autocorrelation_time[2]});
  o.add("lags_used", std::vector<long long>{e.lags_used[0], e.lags_used[1], e.lags_used[2]});
  o.add("standard_error_deg", degrees3(e.correlated_standard_error_rad));
  o.add("independent_standard_error_deg", degrees3(e.independent_standard_error_rad));
  o.add("batch_means_standard_error_deg", degrees3(e.batch_means_standard_error_rad));
  o.add("batches", e.batches).add("batch_size", e.batch_size);
  o.add("covariance", Eigen::MatrixXd(e.correlated_covariance));
  o.add("ratio", e.max_ratio);
  o.add("correlated", e.correlated);
  if (e.correlated) o.add("warning", e.warning);
  return o.str();
}

}  // namespace cli
}  // namespace rotkit
