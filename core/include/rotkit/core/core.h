// Everything in rotkit::core.
#pragma once

#include "rotkit/core/convert.h"
#include "rotkit/core/distance.h"
#include "rotkit/core/error.h"
#include "rotkit/core/euler.h"
#include "rotkit/core/interpolation.h"
#include "rotkit/core/projection.h"
#include "rotkit/core/quaternion.h"
#include "rotkit/core/random.h"
#include "rotkit/core/representation.h"
#include "rotkit/core/robust_loss.h"
#include "rotkit/core/rotation_group.h"
#include "rotkit/core/rotvec_spline.h"
#include "rotkit/core/scipy_convention.h"
#include "rotkit/core/so3.h"
#include "rotkit/core/spline.h"
#include "rotkit/core/types.h"
