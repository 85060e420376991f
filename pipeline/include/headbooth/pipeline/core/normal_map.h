#pragma once
// Tangent-space normal map from a colour image (Kán §3.3), the one routine behind the texture
// stage's normal map (texture/steps.h normalMap) and the renderer's map for head models that
// come without one. Grey (Rec. 601 luma, 0..255) is the height; dx, dy are the height
// differences to the +u neighbour (next texel in the row) and to the +v neighbour (the row
// above: image rows go down, v up) times `heightScale`, the last column and the first row using
// their own height; n = normalise(-dx, -dy, 1), stored as RGB (n + 1) · 127.5 rounded.

#include <cstdint>

#include "headbooth/pipeline/core/image.h"

namespace headbooth::pipeline::core {

/// One row of the map: `heights` of the row and `heightsAbove` of its +v neighbour (the row
/// itself for the first row), `width` texels each; writes width × 3 bytes to `rgb`.
void normalMapRow(const float* heights, const float* heightsAbove, int width, float heightScale,
                  std::uint8_t* rgb);

/// The atlas edge (texels) for which a normal-map height scale is given: per-texel height
/// differences grow with the texel's size, so an atlas of edge E uses scale · E / this.
constexpr int kNormalMapReferenceEdge = 2048;
/// The default height scale at that edge (Kán's constant; config `normal_map_strength`).
constexpr float kNormalMapHeightScale = 0.01f;

/// The normal map of an 8-bit image: the grey of its first three channels (or of its one
/// channel) as height. Same size, 3 channels.
Image8 normalMapFromAlbedo(const Image8& albedo, float heightScale = kNormalMapHeightScale);

}  // namespace headbooth::pipeline::core
