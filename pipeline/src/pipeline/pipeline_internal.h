#pragma once
// Internal to the Pipeline facade (pipeline.cpp): the parts of report.json that report.cpp
// builds from the stages' results.

#include <string>

#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth/pipeline/register/registration.h"
#include "headbooth/pipeline/texture/texture.h"

namespace headbooth::pipeline::detail {

/// report.json "detection" (docs/report.md): the schema's shape, built from the stage's result.
nlohmann::json detectionJson(const detect::DetectionResult& r);

/// A view's camera plus its 2-D correction warp (registration::CorrectionWarp): a program that
/// projects the exported mesh onto the photo applies P, then adds the warp's offset.
nlohmann::json viewJson(const core::View& v, const registration::CorrectionWarp* warp = nullptr);

/// report.json "inputs" entry of one photograph: its path, and its size once decoded.
nlohmann::json inputJson(const std::string& path, const core::Image8* img);

/// Blank-filled texels (covered texels no camera saw, filled from their surroundings) above this
/// share of the head's texture area make the run's report carry a `TextureFilled` warning: the
/// head is built, but part of it shows no photograph (docs/report.md, docs/texture.md). The
/// limit is the real-people target for each head (Lempitsky et al. §3.6 fill only where no view
/// sees the surface; the synthetic people: 8–11 %).
inline constexpr double kBlankFilledWarnFraction = 0.15;

/// The texture stage's figures in report.json "metrics" (seam_step, detail_retention,
/// blank_fraction, texture_method, PSNR/SSIM with a ground truth, texture_cpu_ms,
/// texture_steps_ms), and the
/// `TextureFilled` warning in `warnings` when blank_fraction > kBlankFilledWarnFraction.
void addTextureMetrics(const texture::TextureResult& tex, nlohmann::json& metrics,
                       nlohmann::json& warnings);

}  // namespace headbooth::pipeline::detail
