// Stand-in for graph::cramer_rao_bound while graph/src/cramer_rao.cpp is a
// stub that defines nothing (bench/graph/CMakeLists.txt compiles this file
// only then): it throws, and the suite reports the bound as failed.
#include "rotkit/core/error.h"
#include "rotkit/graph/cramer_rao.h"

namespace rotkit {
namespace graph {

CramerRaoBound cramer_rao_bound(const ViewGraph&, double) { throw Error("cramer_rao_bound: not implemented yet"); }

}  // namespace graph
}  // namespace rotkit
