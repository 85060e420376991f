#pragma once
// Internal to the Pipeline facade (pipeline.cpp): the parts of report.json that report.cpp
// builds from the stages' results.

#include <string>

#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth/pipeline/register/registration.h"

namespace headbooth::pipeline::detail {

/// report.json "detection" (docs/report.md): the schema's shape, built from the stage's result.
nlohmann::json detectionJson(const detect::DetectionResult& r);

/// A view's camera plus its 2-D correction warp (registration::CorrectionWarp): a program that
/// projects the exported mesh onto the photo applies P, then adds the warp's offset.
nlohmann::json viewJson(const core::View& v, const registration::CorrectionWarp* warp = nullptr);

/// report.json "inputs" entry of one photograph: its path, and its size once decoded.
nlohmann::json inputJson(const std::string& path, const core::Image8* img);

}  // namespace headbooth::pipeline::detail
