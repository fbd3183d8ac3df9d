#include "rotkit/core/quaternion.h"

namespace rotkit {

QuatOrder parse_quat_order(std::string_view name) {
  if (name == "wxyz") return QuatOrder::wxyz;
  if (name == "xyzw") return QuatOrder::xyzw;
  throw InvalidInput("quaternion order '" + std::string(name) + "' is not wxyz or xyzw");
}

const char* to_string(QuatOrder order) { return order == QuatOrder::wxyz ? "wxyz" : "xyzw"; }

}  // namespace rotkit
