// STUB (to be replaced by its owner).
#include "rotkit/graph/evaluate.h"
