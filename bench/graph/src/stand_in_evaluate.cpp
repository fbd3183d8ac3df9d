// Stand-in for graph::compare_to_truth while graph/src/evaluate.cpp is a stub
// that defines nothing (bench/graph/CMakeLists.txt compiles this file only
// then): it throws, and the suite reports the errors as failed.
#include "rotkit/core/error.h"
#include "rotkit/graph/evaluate.h"

namespace rotkit {
namespace graph {

GraphErrors compare_to_truth(const GraphResult&, const std::vector<ViewRotation>&) {
  throw Error("compare_to_truth: not implemented yet");
}

}  // namespace graph
}  // namespace rotkit
