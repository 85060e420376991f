#pragma once
// JSON form of a View, used by fixture.json, fit.json and report.json:
//   {"name": "front", "width": 1600, "height": 1200, "projection": "orthographic"|"pinhole",
//    "R": [[...],[...],[...]], "t": [x, y, z], "scale": s, "fx": .., "fy": .., "cx": .., "cy": ..,
//    "P": [[4 numbers] × 3]}        (P is derived, written for other programs, ignored on read)

#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/view.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::core {

nlohmann::json toJson(const View& view);
Result<View> viewFromJson(const nlohmann::json& json);

}  // namespace headbooth::pipeline::core
