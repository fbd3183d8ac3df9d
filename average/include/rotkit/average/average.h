// Everything in rotkit::average: single rotation averaging.
#pragma once

#include "rotkit/average/accumulator.h"
#include "rotkit/average/mean.h"
#include "rotkit/average/methods.h"
