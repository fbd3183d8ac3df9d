// The registry of rotkit::average: every single-rotation mean behind one
// signature, with its name (the command line's --method spelling), a one-line
// summary and its traits. The command line (rotkit average, still-segments),
// the Python bindings, the benchmark sweeps and the typed tests iterate over
// mean_methods() instead of keeping lists of their own: adding a mean is one
// entry in average/src/methods.cpp plus its tests.
//
// Lookup by name follows core's rule (rotkit/core/registry.h): an exact,
// case-sensitive match; an unknown name throws InvalidInput listing every
// accepted name.
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/average/mean.h"
#include "rotkit/core/robust_loss.h"

namespace rotkit {
namespace average {

/// The options every entry takes: RobustMeanOptions (MeanOptions' input rule
/// and iteration controls, the robust loss, the outlier threshold). Each entry
/// reads what applies to it: the closed forms unit_norm_tolerance only; karcher
/// and l1 also max_iterations and tolerance_rad; a robust entry ("huber",
/// "cauchy-ceres", ...) everything, with the loss KIND fixed by the entry:
/// options.loss.kind is ignored and options.loss.scale is the scale c. Every
/// entry honours rotation_only (mean.h: the rotation, weights, eigengap and
/// iteration report, no residual statistics, no ball); the streams ignore it
/// (they never keep residuals). The options an entry reads are validated by
/// the mean it runs (validate()).
using MeanMethodOptions = RobustMeanOptions;

/// A mean computed from a stream of samples in constant memory (the
/// accumulators of accumulator.h behind one interface): same rotation, weights
/// and eigengap as the entry's batch call; the residual statistics are the
/// stream's (accumulator.h).
class MeanStream {
 public:
  virtual ~MeanStream() = default;
  /// Throws InvalidInput naming the sample for a bad quaternion or weight.
  virtual void add(const Eigen::Quaterniond& sample, double weight) = 0;
  virtual std::size_t count() const = 0;
  virtual double total_weight() const = 0;
  /// Throws InvalidInput when no sample of positive weight was added.
  virtual MeanResult result() const = 0;
};

/// One mean of the registry.
struct MeanMethod {
  /// The spelling of the command line and Python (unique in the registry).
  const char* name;
  /// One line for help texts.
  const char* summary;
  /// The mean of `samples` with `weights` (empty: all 1).
  MeanResult (*run)(const Samples& samples, const Weights& weights, const MeanMethodOptions& options);
  /// Streamable methods only (nullptr otherwise): a new, empty stream with the
  /// options' unit_norm_tolerance.
  std::unique_ptr<MeanStream> (*make_stream)(const MeanMethodOptions& options);
  /// The robust loss of a robust entry (its kind; the scale is the caller's
  /// options.loss.scale); LossKind::none for the others.
  LossKind loss;
  /// Reads max_iterations and tolerance_rad and reports iterations.
  bool iterative;
  /// Solved with Ceres (a cross-check of the IRLS entry of the same loss).
  bool uses_ceres;
  /// Minimizes a function of the geodesic angles theta_i (karcher, l1, the
  /// robust means); false for the chordal, quaternion and NLERP closed forms.
  bool geodesic;

  bool streamable() const { return make_stream != nullptr; }
  /// Takes a loss (options.loss.scale, outlier_threshold_rad) and reports
  /// robust_weights and outliers.
  bool robust() const { return loss != LossKind::none; }
};

/// Every mean, in the order of help texts: chordal, quat-eigen, karcher, l1,
/// nlerp, then the IRLS robust means by loss name (huber, soft_l1, cauchy,
/// arctan, geman-mcclure, tukey, tls), then the same losses solved by Ceres
/// ("huber-ceres", ...).
const std::vector<MeanMethod>& mean_methods();

/// The entry called `name`; throws InvalidInput "unknown averaging method
/// 'NAME' (expected chordal, quat-eigen, ...)" otherwise.
const MeanMethod& lookup_mean_method(std::string_view name);

/// The entry called `name`, or nullptr.
const MeanMethod* find_mean_method(std::string_view name);

}  // namespace average
}  // namespace rotkit
