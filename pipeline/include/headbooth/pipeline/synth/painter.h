#pragma once
// Ground-truth albedo texture of a synthetic person, painted in the template's UV layout
// (docs/architecture.md §3: cylindrical about +Y, row 0 = v 1). Every texel learns its 3D point on
// the neutral template from a UV-space rasterisation; features are painted where the template's
// landmark vertices put them (eye, lip and brow outlines are the landmark polylines themselves,
// in the frontal (X, Y) plane), so the painted face agrees with the ground-truth landmarks by
// construction, and the texture follows the mesh through every deformation.

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/synth/person.h"

namespace headbooth::pipeline::synth {

struct PainterOptions {
    int size = 2048;  ///< atlas width and height (texels)
    int threads = 0;  ///< 0: hardware concurrency
};

/// Paints the person's albedo (RGB, 8-bit, linear: value = 255 · albedo). Texels no triangle
/// covers are filled from their covered neighbours, so bilinear sampling never bleeds black.
core::Image8 paintTexture(const TemplateSource& source, const Person& person,
                          const PainterOptions& options = {});

}  // namespace headbooth::pipeline::synth
