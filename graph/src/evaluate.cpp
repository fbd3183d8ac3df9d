// STUB (to be replaced by its owner).
#include "rotkit/graph/evaluate.h"

#include "rotkit/core/error.h"

namespace rotkit {
namespace graph {

// Defined so that the command line and Python link before the owner's version lands.
GraphErrors compare_to_truth(const GraphResult&, const std::vector<ViewRotation>&) {
  throw Error("compare_to_truth: not implemented yet");
}

}  // namespace graph
}  // namespace rotkit
