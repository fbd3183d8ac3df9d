// Everything in rotkit::estimate.
#pragma once

#include "rotkit/estimate/bearing.h"
#include "rotkit/estimate/fit_result.h"
#include "rotkit/estimate/point_set.h"
#include "rotkit/estimate/ransac.h"
#include "rotkit/estimate/refine.h"
#include "rotkit/estimate/residuals.h"
#include "rotkit/estimate/solvers.h"
#include "rotkit/estimate/vector_alignment.h"
#include "rotkit/estimate/vector_attitude.h"
#include "rotkit/estimate/wahba.h"
