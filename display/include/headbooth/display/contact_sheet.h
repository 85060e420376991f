#pragma once
// Turntable contact sheets: a grid of a head seen from evenly spaced turntable angles, rendered
// headless. `headbooth render --contact-sheet`, `headbooth process --preview` and the booth's
// session processor (whose preview.png the batch gallery shows) all draw them here.

#include <string>

#include "headbooth/display/renderer.h"
#include "headbooth/display/surface.h"
#include "headbooth/pipeline/core/head_model.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/result.h"

namespace headbooth::display {

struct ContactSheetOptions {
    int views = 8;    ///< turntable angles 360°·i/views, i = 0..views-1
    int columns = 4;  ///< tiles per row (clamped to 1..views)
    int shrink = 2;   ///< each tile is the frame box-filtered down by this integer factor
};

/// Renders the renderer's current model into `surface`'s framebuffer at each angle and tiles
/// the frames, row by row. Errors are the renderer's or the surface's.
Result<pipeline::core::Image8> renderContactSheet(Renderer& renderer, Surface& surface,
                                                  const ContactSheetOptions& options = {});

/// The same on a fresh headless surface of width×height with `renderer` options (tsd shading
/// by default): for callers without a display of their own.
Result<pipeline::core::Image8> renderContactSheet(const pipeline::core::HeadModel& model,
                                                  int width = 640, int height = 480,
                                                  const RendererOptions& renderer = {},
                                                  const ContactSheetOptions& options = {});

}  // namespace headbooth::display
