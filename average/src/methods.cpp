// The table of methods.h: one entry per mean.
#include "rotkit/average/methods.h"

#include "rotkit/average/accumulator.h"
#include "rotkit/core/registry.h"

namespace rotkit {
namespace average {

namespace {

// An accumulator of accumulator.h as a MeanStream.
template <typename Accumulator>
class AccumulatorStream final : public MeanStream {
 public:
  explicit AccumulatorStream(double unit_norm_tolerance) : accumulator_(unit_norm_tolerance) {}
  void add(const Eigen::Quaterniond& sample, double weight) override { accumulator_.add(sample, weight); }
  std::size_t count() const override { return accumulator_.count(); }
  double total_weight() const override { return accumulator_.total_weight(); }
  MeanResult result() const override { return accumulator_.result(); }

 private:
  Accumulator accumulator_;
};

template <typename Accumulator>
std::unique_ptr<MeanStream> stream_of(const MeanMethodOptions& options) {
  return std::make_unique<AccumulatorStream<Accumulator>>(options.unit_norm_tolerance);
}

MeanResult run_chordal(const Samples& s, const Weights& w, const MeanMethodOptions& o) { return chordal_mean(s, w, o); }
MeanResult run_quat_eigen(const Samples& s, const Weights& w, const MeanMethodOptions& o) {
  return quaternion_eigen_mean(s, w, o);
}
MeanResult run_karcher(const Samples& s, const Weights& w, const MeanMethodOptions& o) { return karcher_mean(s, w, o); }
MeanResult run_l1(const Samples& s, const Weights& w, const MeanMethodOptions& o) { return l1_median(s, w, o); }
MeanResult run_nlerp(const Samples& s, const Weights& w, const MeanMethodOptions& o) { return nlerp_mean(s, w, o); }

// The robust entries: the caller's options with the entry's loss kind.
template <LossKind kKind>
MeanResult run_robust(const Samples& s, const Weights& w, const MeanMethodOptions& o) {
  RobustMeanOptions options = o;
  options.loss.kind = kKind;
  return robust_mean(s, w, options);
}
template <LossKind kKind>
MeanResult run_robust_ceres(const Samples& s, const Weights& w, const MeanMethodOptions& o) {
  RobustMeanOptions options = o;
  options.loss.kind = kKind;
  return robust_mean_ceres(s, w, options);
}

template <LossKind kKind>
MeanMethod robust_entry(const char* name, const char* summary) {
  return {name, summary, &run_robust<kKind>, nullptr, kKind, /*iterative=*/true, /*uses_ceres=*/false,
          /*geodesic=*/true};
}
template <LossKind kKind>
MeanMethod ceres_entry(const char* name, const char* summary) {
  return {name, summary, &run_robust_ceres<kKind>, nullptr, kKind, /*iterative=*/true, /*uses_ceres=*/true,
          /*geodesic=*/true};
}

}  // namespace

const std::vector<MeanMethod>& mean_methods() {
  using K = LossKind;
  static const std::vector<MeanMethod> table = {
      {"chordal", "rotation nearest sum w R (SVD); streamed, constant memory", &run_chordal,
       &stream_of<ChordalAccumulator>, K::none, false, false, false},
      {"quat-eigen", "dominant eigenvector of sum w q q^T (Markley 2007); streamed, constant memory",
       &run_quat_eigen, &stream_of<QuaternionEigenAccumulator>, K::none, false, false, false},
      {"karcher", "geodesic L2 mean (Gauss-Newton from the chordal mean)", &run_karcher, nullptr, K::none, true,
       false, true},
      {"l1", "geodesic L1 median (Weiszfeld, Hartley et al. 2011), robust to 50% outliers", &run_l1, nullptr,
       K::none, true, false, true},
      {"nlerp", "normalized sum of hemisphere-aligned quaternions", &run_nlerp, nullptr, K::none, false, false,
       false},
      robust_entry<K::huber>("huber", "robust M-estimate, Huber loss (convex), IRLS from the L1 median"),
      robust_entry<K::soft_l1>("soft_l1", "robust M-estimate, soft L1 loss (convex), IRLS from the L1 median"),
      robust_entry<K::cauchy>("cauchy", "robust M-estimate, Cauchy loss, IRLS from the L1 median"),
      robust_entry<K::arctan>("arctan", "robust M-estimate, arctan loss, IRLS from the L1 median"),
      robust_entry<K::geman_mcclure>("geman-mcclure", "robust M-estimate, Geman-McClure loss, IRLS from the L1 median"),
      robust_entry<K::tukey>("tukey", "robust M-estimate, Tukey's biweight, IRLS from the L1 median"),
      robust_entry<K::truncated_least_squares>("tls",
                                               "robust M-estimate, truncated least squares, IRLS from the L1 median"),
      ceres_entry<K::huber>("huber-ceres", "the huber mean solved by Ceres on SO(3), IRLS polish"),
      ceres_entry<K::soft_l1>("soft_l1-ceres", "the soft_l1 mean solved by Ceres on SO(3), IRLS polish"),
      ceres_entry<K::cauchy>("cauchy-ceres", "the cauchy mean solved by Ceres on SO(3), IRLS polish"),
      ceres_entry<K::arctan>("arctan-ceres", "the arctan mean solved by Ceres on SO(3), IRLS polish"),
      ceres_entry<K::geman_mcclure>("geman-mcclure-ceres",
                                    "the geman-mcclure mean solved by Ceres on SO(3), IRLS polish"),
      ceres_entry<K::tukey>("tukey-ceres", "the tukey mean solved by Ceres on SO(3), IRLS polish"),
      ceres_entry<K::truncated_least_squares>("tls-ceres", "the tls mean solved by Ceres on SO(3), IRLS polish"),
  };
  return table;
}

const MeanMethod& lookup_mean_method(std::string_view name) {
  return lookup_in_registry(mean_methods(), name, "averaging method");
}

const MeanMethod* find_mean_method(std::string_view name) { return find_in_registry(mean_methods(), name); }

}  // namespace average
}  // namespace rotkit
