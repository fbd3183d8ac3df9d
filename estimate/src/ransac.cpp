// RANSAC through OpenGV's sample-consensus problems, then Kabsch / q-method
// on the inliers.
#include "rotkit/estimate/ransac.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include <opengv/point_cloud/PointCloudAdapter.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac/SampleConsensusProblem.hpp>
#include <opengv/sac_problems/point_cloud/PointCloudSacProblem.hpp>
#include <opengv/sac_problems/relative_pose/RotationOnlySacProblem.hpp>

#include "fit_detail.h"
#include "opengv_adapters.h"
#include "rotkit/core/error.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/wahba.h"

namespace rotkit {
namespace estimate {

namespace {

// OpenGV seeds its generator from the clock (or a fixed 12345); rotkit
// reseeds it so that every run is repeatable with the caller's seed.
template <typename Problem>
class Seeded : public Problem {
 public:
  template <typename... Args>
  Seeded(unsigned seed, Args&&... args) : Problem(std::forward<Args>(args)..., false) {
    this->rng_alg_.seed(seed);
    this->rng_gen_.reset(new std::function<int()>(std::bind(*this->rng_dist_, this->rng_alg_)));
  }
};

// Rotation about the origin from 2-vector samples, |t - R s| as the score:
// point clouds without translation on OpenGV's machinery.
class OriginRotationProblem : public opengv::sac::SampleConsensusProblem<opengv::rotation_t> {
 public:
  using model_t = opengv::rotation_t;
  OriginRotationProblem(PointsView source, PointsView target, unsigned seed)
      : opengv::sac::SampleConsensusProblem<model_t>(false), source_(source), target_(target) {
    rng_alg_.seed(seed);
    rng_gen_.reset(new std::function<int()>(std::bind(*rng_dist_, rng_alg_)));
    setUniformIndices(static_cast<int>(source.cols()));
  }
  int getSampleSize() const override { return 2; }
  bool computeModelCoefficients(const std::vector<int>& indices, model_t& model) const override {
    return fit(indices, &model);
  }
  void optimizeModelCoefficients(const std::vector<int>& inliers, const model_t& model, model_t& out) override {
    if (!fit(inliers, &out)) out = model;
  }
  void getSelectedDistancesToModel(const model_t& model, const std::vector<int>& indices,
                                   std::vector<double>& scores) const override {
    for (int i : indices) scores.push_back((target_.col(i) - model * source_.col(i)).norm());
  }

 private:
  bool fit(const std::vector<int>& indices, model_t* model) const {
    Eigen::Matrix3Xd s(3, indices.size()), t(3, indices.size());
    for (std::size_t k = 0; k < indices.size(); ++k) {
      s.col(static_cast<Eigen::Index>(k)) = source_.col(indices[k]);
      t.col(static_cast<Eigen::Index>(k)) = target_.col(indices[k]);
    }
    FitOptions o;
    o.estimate_translation = false;
    try {
      *model = kabsch(s, t, o).rotation;
    } catch (const DegenerateInput&) {
      return false;  // a parallel sample: OpenGV draws another
    }
    return true;
  }
  PointsView source_;
  PointsView target_;
};

Eigen::Matrix3Xd select(PointsView m, const std::vector<int>& indices) {
  Eigen::Matrix3Xd out(3, indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = m.col(indices[k]);
  return out;
}

void check_ransac_options(const RansacOptions& o, const char* method) {
  const std::string m = std::string(method) + ": ";
  if (!(std::isfinite(o.threshold) && o.threshold > 0.0)) throw InvalidInput(m + "threshold must be finite and > 0");
  if (o.max_iterations < 1) throw InvalidInput(m + "max_iterations must be >= 1");
  if (!(o.probability > 0.0 && o.probability < 1.0)) throw InvalidInput(m + "probability must be in (0, 1)");
  if (!(std::isfinite(o.degeneracy_tolerance) && o.degeneracy_tolerance >= 0.0)) {
    throw InvalidInput(m + "degeneracy_tolerance must be finite and >= 0");
  }
  if (!o.weights.values.empty()) throw InvalidInput(m + "weights are not accepted (RANSAC is unweighted)");
}

// Inliers of a model under a residual function.
template <typename Residual>
std::vector<int> inliers_of(Eigen::Index n, double threshold, Residual residual) {
  std::vector<int> out;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (residual(i) <= threshold) out.push_back(static_cast<int>(i));
  }
  return out;
}

}  // namespace

FitResult ransac_point_cloud(PointsView source, PointsView target,
                             const RansacOptions& options) {
  detail::check_inputs(source, target, FitWeights{}, "ransac");
  check_ransac_options(options, "ransac");
  const int sample = options.estimate_translation ? 3 : 2;
  if (source.cols() < sample) {
    throw DegenerateInput(std::string("ransac: needs at least ") + std::to_string(sample) + " correspondences");
  }
  // Also the input check: throws naming a non-finite point.
  const detail::Moments moments = detail::accumulate(source, target, FitWeights{}, options.estimate_translation);

  // OpenGV's arun and the inlier scores square coordinates: at 1e-200 they
  // underflow, at 1e200 they overflow. The consensus runs on centered data
  // over a power of two k near the larger RMS spread (exact), with the
  // threshold over k; the final fits are Kabsch on the original data (which
  // is scale-free). The same rotation at every scale.
  const Eigen::Vector3d center_s = options.estimate_translation ? moments.mean_source : Eigen::Vector3d::Zero();
  const Eigen::Vector3d center_t = options.estimate_translation ? moments.mean_target : Eigen::Vector3d::Zero();
  const double k = std::max(moments.source_scale, moments.target_scale);
  const Eigen::Matrix3Xd source_n = (source.colwise() - center_s) / k;
  const Eigen::Matrix3Xd target_n = (target.colwise() - center_t) / k;
  const double threshold_n = options.threshold / k;

  std::vector<int> inliers;
  int iterations = 0;
  bool converged = false;
  const opengv::points_t p1 = detail::to_points(target_n), p2 = detail::to_points(source_n);
  opengv::point_cloud::PointCloudAdapter adapter(p1, p2);
  if (options.estimate_translation) {
    using Problem = opengv::sac_problems::point_cloud::PointCloudSacProblem;
    opengv::sac::Ransac<Problem> ransac(options.max_iterations, threshold_n, options.probability);
    ransac.sac_model_ = std::make_shared<Seeded<Problem>>(options.seed, adapter);
    if (ransac.computeModel()) inliers = ransac.inliers_;
    iterations = ransac.iterations_;
    converged = iterations <= options.max_iterations;
  } else {
    opengv::sac::Ransac<OriginRotationProblem> ransac(options.max_iterations, threshold_n, options.probability);
    ransac.sac_model_ = std::make_shared<OriginRotationProblem>(source_n, target_n, options.seed);
    if (ransac.computeModel()) inliers = ransac.inliers_;
    iterations = ransac.iterations_;
    converged = iterations <= options.max_iterations;
  }
  if (static_cast<int>(inliers.size()) < sample) {
    throw DegenerateInput("ransac: no consensus: fewer than " + std::to_string(sample) +
                          " correspondences within the threshold of any sampled model");
  }
  const FitOptions fit_options = options;  // unweighted (checked)
  FitResult result = kabsch(select(source, inliers), select(target, inliers), fit_options);
  for (int round = 0; options.refine && round < 10; ++round) {
    // The model in normalized units: t_n = (t - c_t + R c_s) / k.
    const Eigen::Vector3d t_n = ((result.translation - center_t) + result.rotation * center_s) / k;
    std::vector<int> next = inliers_of(source.cols(), threshold_n, [&](Eigen::Index i) {
      return (target_n.col(i) - result.rotation * source_n.col(i) - t_n).norm();
    });
    if (next == inliers || static_cast<int>(next.size()) < sample) break;
    inliers = next;
    result = kabsch(select(source, inliers), select(target, inliers), fit_options);
  }
  result.inliers = inliers;
  result.iterations = iterations;
  result.converged = converged;
  result.method = "ransac";
  return result;
}

FitResult ransac_rotation_only(PointsView source_bearings, PointsView target_bearings,
                               const RansacOptions& options) {
  detail::check_inputs(source_bearings, target_bearings, FitWeights{}, "ransac");
  check_ransac_options(options, "ransac");
  if (source_bearings.cols() < 2) throw DegenerateInput("ransac: needs at least 2 bearing vectors");
  const opengv::bearingVectors_t f1 = detail::to_bearings(target_bearings, "target");
  const opengv::bearingVectors_t f2 = detail::to_bearings(source_bearings, "source");
  opengv::relative_pose::CentralRelativeAdapter adapter(f1, f2);
  using Problem = opengv::sac_problems::relative_pose::RotationOnlySacProblem;
  // OpenGV scores 1 - cos(angle).
  const double score_threshold = 1.0 - std::cos(options.threshold);
  opengv::sac::Ransac<Problem> ransac(options.max_iterations, score_threshold, options.probability);
  ransac.sac_model_ = std::make_shared<Seeded<Problem>>(options.seed, adapter);
  std::vector<int> inliers;
  if (ransac.computeModel()) inliers = ransac.inliers_;
  if (inliers.size() < 2) {
    throw DegenerateInput("ransac: no consensus: fewer than 2 bearing vectors within the threshold");
  }
  Eigen::Matrix3Xd s(3, f2.size()), t(3, f1.size());
  for (std::size_t i = 0; i < f1.size(); ++i) {
    s.col(static_cast<Eigen::Index>(i)) = f2[i];
    t.col(static_cast<Eigen::Index>(i)) = f1[i];
  }
  FitOptions fit_options;
  fit_options.degeneracy_tolerance = options.degeneracy_tolerance;
  FitResult result = davenport_q_method(select(s, inliers), select(t, inliers), fit_options);
  for (int round = 0; options.refine && round < 10; ++round) {
    std::vector<int> next = inliers_of(s.cols(), options.threshold, [&](Eigen::Index i) {
      const Eigen::Vector3d p = result.rotation * s.col(i);
      return std::atan2(p.cross(t.col(i)).norm(), p.dot(t.col(i)));
    });
    if (next == inliers || next.size() < 2) break;
    inliers = next;
    result = davenport_q_method(select(s, inliers), select(t, inliers), fit_options);
  }
  result.inliers = inliers;
  result.iterations = ransac.iterations_;
  result.converged = ransac.iterations_ <= options.max_iterations;
  result.method = "ransac-rotation-only";
  return result;
}

}  // namespace estimate
}  // namespace rotkit
