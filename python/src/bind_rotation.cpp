// Batched kernels behind rotkit.Rotation (python/rotkit/_rotation.py):
// `_rotkit._rot_*` functions on (..., 4) scalar-last quaternion buffers,
// read in place (float64 C-contiguous) with the GIL released.
#include "arrays.h"
#include "bindings.h"

namespace rotkit {
namespace python {

void bind_rotation(py::module_& m) {
  (void)m;  // SKELETON: the kernels are added here.
}

}  // namespace python
}  // namespace rotkit
