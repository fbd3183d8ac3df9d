// Fitting a rotation to corresponding points: target = R * source + t with
// noise, by Kabsch (closed form) and Ceres with a Cauchy loss after 30% of
// the targets were replaced by gross outliers. Exits non-zero if a check fails.
#include <cmath>
#include <cstdio>

#include "rotkit/core/distance.h"
#include "rotkit/data/synthetic.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/refine.h"

int main() {
  using namespace rotkit;
  data::PointPairOptions options;
  options.count = 200;
  options.noise_sigma = 0.01;
  options.seed = 3;
  const data::PointPairSet clean = data::generate_point_pairs(options);
  const estimate::FitResult fit = estimate::kabsch(clean.source, clean.target);
  const double deg = kDegreesPerRadian;
  const double clean_error = geodesic_distance(fit.quaternion, clean.rotation) * deg;
  std::printf("kabsch: error %.4f deg, rmse %.4f, 1-sigma from covariance %.4f deg\n", clean_error, fit.rmse,
              std::sqrt(fit.covariance.trace()) * deg);

  options.outlier_fraction = 0.3;
  const data::PointPairSet dirty = data::generate_point_pairs(options);
  const estimate::FitResult naive = estimate::kabsch(dirty.source, dirty.target);
  estimate::RefineOptions refine;
  refine.loss = rotkit::parse_robust_loss("cauchy:0.05");
  const estimate::FitResult robust = estimate::refine_rotation(dirty.source, dirty.target, naive, refine);
  const double naive_error = geodesic_distance(naive.quaternion, dirty.rotation) * deg;
  const double robust_error = geodesic_distance(robust.quaternion, dirty.rotation) * deg;
  std::printf("30%% outliers: kabsch error %.3f deg, ceres + cauchy error %.4f deg\n", naive_error, robust_error);
  const bool ok = clean_error < 0.2 && robust_error < 0.2 && robust_error < naive_error;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
