// STUB (to be replaced by its owner).
#include "rotkit/graph/cramer_rao.h"
