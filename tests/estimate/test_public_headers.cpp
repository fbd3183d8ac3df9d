// The installed estimate headers include neither Ceres nor OpenGV (both are
// private dependencies of rotkit::estimate, estimate/CMakeLists.txt): this
// file includes every one of them first, then fails to compile if a Ceres or
// OpenGV header came along.
#include "rotkit/estimate/estimate.h"

#if defined(CERES_EXPORT) || defined(CERES_VERSION_MAJOR)
#error "an installed rotkit/estimate header includes Ceres: keep it in estimate/src"
#endif
#if defined(OPENGV_TYPES_HPP_)
#error "an installed rotkit/estimate header includes OpenGV: keep it in estimate/src"
#endif

#include <gtest/gtest.h>

// And what they declare is usable without them: the registry runs a
// Ceres-backed and an OpenGV-backed solver through its entry point.
TEST(PublicHeaders, CeresAndOpenGVSolversRunWithoutTheirHeaders) {
  Eigen::Matrix3Xd source(3, 4);
  source << 1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3Xd target = r * source;
  for (const char* name : {"ceres", "ransac"}) {
    rotkit::estimate::SolverOptions o;
    o.threshold = 1e-9;
    o.estimate_translation = false;
    const rotkit::estimate::FitResult fit = rotkit::estimate::fit_with(name, source, target, o);
    EXPECT_LT((fit.rotation - r).norm(), 1e-9) << name;
  }
}
