#pragma once
// Small texel-space filters used by several texture steps.

#include <array>

#include "headbooth/pipeline/texture/texture_maps.h"

namespace headbooth::pipeline::texture {

/// Default v_ij of seed 1 §3.2 (the paper leaves them "empirical"): the 3×3 binomial kernel
/// [1 2 1; 2 4 2; 1 2 1] / 16, a small Gaussian blur standing in for the eye's filtering.
inline constexpr std::array<float, 9> kDefaultVisualFilter = {
    1 / 16.f, 2 / 16.f, 1 / 16.f, 2 / 16.f, 4 / 16.f, 2 / 16.f, 1 / 16.f, 2 / 16.f, 1 / 16.f};

/// ĉ_st = Σ v_ij c_(s+i)(t+j) of seed 1 §3.2, over the texels where `mask` > 0 only: the sum is
/// normalised by the kernel weight of the valid neighbours, so texels next to missing data are
/// not darkened. `valid` is 1 where at least one neighbour was valid (and the centre is valid).
void visualFilter(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                  ImageF& filtered, Plane& valid, int threads = 0);

}  // namespace headbooth::pipeline::texture
