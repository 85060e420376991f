#pragma once
// Small texel-space filters used by several texture steps.

#include <array>

#include "headbooth/pipeline/texture/texture_maps.h"

namespace headbooth::pipeline::texture {

/// Default v_ij of Lempitsky et al. §3.2 (the paper leaves them "empirical"): the 3×3 binomial
/// kernel [1 2 1; 2 4 2; 1 2 1] / 16, a small Gaussian blur standing in for the eye's filtering.
inline constexpr std::array<float, 9> kDefaultVisualFilter = {
    1 / 16.f, 2 / 16.f, 1 / 16.f, 2 / 16.f, 4 / 16.f, 2 / 16.f, 1 / 16.f, 2 / 16.f, 1 / 16.f};

/// ĉ_st = Σ v_ij c_(s+i)(t+j) of Lempitsky et al. §3.2, over the texels where `mask` > 0 only: the
/// sum is normalised by the kernel weight of the valid neighbours, so texels next to missing data
/// are not darkened. `valid` is 1 where at least one neighbour was valid (and the centre is valid).
/// Only columns [x0, x1) are computed (x1 < 0: to the right edge); others stay 0 / invalid, or
/// keep what `filtered`/`valid` held if they already had the right size.
void visualFilter(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                  ImageF& filtered, Plane& valid, int threads = 0, int x0 = 0, int x1 = -1);

/// visualFilter on the columns [x0, x1) only, into an image of width x1 − x0 (texture column x
/// at column x − x0): no full-size output where only a stripe is needed. Texels whose centre is
/// invalid (or that have no valid neighbour weight) are 0.
ImageF visualFilterColumns(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                           int x0, int x1, int threads = 0);

/// The column filter's working images (the masked colour packed with its mask, and its
/// convolution: four channels over the columns plus a one-texel apron).
struct FilterScratch {
    ImageF packed, filtered;
};

/// Sizes `out` and `scratch` for visualFilterColumns on `colour`'s columns [x0, x1), leaving
/// them uninitialised; does nothing to those already of that size. For callers that filter on
/// short-lived worker threads: allocated here, on the caller's thread, the memory comes from
/// that thread's malloc arena and is reused by the next run, whereas a worker's arena gives
/// its heaps back to the kernel when the thread ends (fresh pages then cost a page fault per
/// 4 KiB on every run).
void prepareColumnFilter(const ImageF& colour, int x0, int x1, ImageF& out, FilterScratch& scratch);

/// visualFilterColumns into `out` with the working images of `scratch` (both sized by
/// prepareColumnFilter if they are not yet); every texel of `out` is written.
void visualFilterColumns(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                         int x0, int x1, ImageF& out, FilterScratch& scratch, int threads = 0);

/// ĉ at one texel over the neighbours for which valid(x, y) holds (the centre need not be
/// valid); false when no neighbour is. Used where ĉ is needed at a few texels only (boundaries).
template <typename Valid>
bool visualFilterAt(const ImageF& colour, Valid&& valid, const std::array<float, 9>& v, int x,
                    int y, float out[3]) {
    float acc[3] = {0, 0, 0}, ws = 0;
    for (int j = -1; j <= 1; ++j) {
        const int yy = y + j;
        if (yy < 0 || yy >= colour.height) continue;
        for (int i = -1; i <= 1; ++i) {
            const int xx = x + i;
            if (xx < 0 || xx >= colour.width || !valid(xx, yy)) continue;
            const float k = v[(j + 1) * 3 + (i + 1)];
            ws += k;
            const float* p = &colour.at(xx, yy, 0);
            for (int c = 0; c < 3; ++c) acc[c] += k * p[c];
        }
    }
    if (ws <= 0) return false;
    for (int c = 0; c < 3; ++c) out[c] = acc[c] / ws;
    return true;
}

}  // namespace headbooth::pipeline::texture
