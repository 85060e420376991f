#pragma once
// Internal to the texture stage's boundary compensation (compensation.cpp, inverse_square.cpp,
// coarse_inverse_square.cpp, membrane.cpp, robust_boundary.cpp): the texel box the sums run
// over and the mask-target forms of the inverse-square sums that compensateRegions uses.

#include <cstdint>
#include <vector>

#include "headbooth/pipeline/texture/compensation.h"

namespace headbooth::pipeline::texture::detail {

// Inclusive texel bounding box [x0, x1] × [y0, y1] of the targets and the sources together.
struct TexelBox {
    int x0, y0, x1, y1;
};

/// The box of the targets and the sources together.
TexelBox boundingBox(const std::vector<TexelPoint>& targets,
                     const std::vector<BoundarySample>& sources);

/// inverseSquareFast with the targets as a mask over `box` (bw × bh, 1 = target), adding the
/// field to the texture in place: no target list, buckets or result vector (the same values as
/// inverseSquareFast on the list).
void inverseSquareOnMask(const TexelBox& box, int bw, int bh,
                         const std::vector<std::uint8_t>& mask,
                         const std::vector<BoundarySample>& sources, int threads,
                         ImageF& texture);

/// coarseInverseSquare (factor f > 1) with the targets as a mask over `box` (bw × bh,
/// 1 = target), adding the interpolated field to the texture in place.
void coarseInverseSquareOnMask(const TexelBox& box, int bw, int bh,
                               const std::vector<std::uint8_t>& mask,
                               const std::vector<BoundarySample>& sources, int f, int threads,
                               ImageF& texture);

}  // namespace headbooth::pipeline::texture::detail
