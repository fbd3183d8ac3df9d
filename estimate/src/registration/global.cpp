// The global method's coarse stage (registration.h): FPFH matches and their
// robust fit. (Skeleton: the helper owning issue 16's global part replaces it.)
#include "detail.h"

#include <stdexcept>

namespace rotkit {
namespace estimate {
namespace registration {

CoarseAlignment global_coarse_alignment(const PointCloud&, const PointCloud&, const RegistrationOptions&) {
  throw std::logic_error("registration: global_coarse_alignment is not implemented yet");
}

}  // namespace registration

Eigen::Matrix<double, 33, Eigen::Dynamic> fpfh_features(const PointCloud&, double, int) {
  throw std::logic_error("registration: fpfh_features is not implemented yet");
}

}  // namespace estimate
}  // namespace rotkit
