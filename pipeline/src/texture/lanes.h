#pragma once
// The texture stage's name for core's four-lane vectors (headbooth/pipeline/core/lanes.h).

#include "headbooth/pipeline/core/lanes.h"

namespace headbooth::pipeline::texture {
namespace lanes = core::lanes;
}  // namespace headbooth::pipeline::texture
