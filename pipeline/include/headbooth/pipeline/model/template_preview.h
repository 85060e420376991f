#pragma once
// Lambert-shaded preview renders of a template (front, left profile, three-quarter), for
// looking at a template and for `headbooth template preview`.

#include <string>
#include <utility>
#include <vector>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"

namespace headbooth::pipeline::model {

struct PreviewOptions {
    int width = 800;
    int height = 1000;
    bool markLandmarks = false;  ///< draw the template's landmark vertices (needs `landmarks`)
    /// Vertices to mark in red (e.g. the 68 front landmarks), when markLandmarks.
    std::vector<std::int32_t> landmarks;
};

/// Returns {"front", image}, {"profile", image}, {"three_quarter", image}, {"back", image}:
/// orthographic views framing the whole mesh, lit by a light near each camera.
std::vector<std::pair<std::string, core::Image8>> renderPreviews(
    const core::Mesh& mesh, const PreviewOptions& options = {});

}  // namespace headbooth::pipeline::model
