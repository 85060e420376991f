#pragma once
// Texel-space buffers shared by the texture steps (Lempitsky et al. §3). All maps have the atlas
// layout of core/mesh.h: texel (i, j) is column i, row j, row 0 is v = 1. Colours are RGB floats in
// 0..1 (the photographs' 8-bit values / 255, no gamma change), weights are n·v in 0..1.

#include <cstdint>
#include <functional>
#include <vector>

#include "headbooth/parallel.h"
#include "headbooth/pipeline/core/image.h"

namespace headbooth::pipeline::texture {

using core::Image8;
using core::ImageF;

/// A scalar map (weights, masks, distances), row-major width·height.
struct Plane {
    int width = 0;
    int height = 0;
    std::vector<float, core::DefaultInitAllocator<float>> data;

    Plane() = default;
    Plane(int w, int h, float fill = 0.f)
        : width(w), height(h), data(static_cast<std::size_t>(w) * h, fill) {}
    /// Values uninitialised: for planes the caller writes completely.
    Plane(int w, int h, core::Uninitialised)
        : width(w), height(h), data(static_cast<std::size_t>(w) * h) {}
    float& at(int x, int y) { return data[static_cast<std::size_t>(y) * width + x]; }
    float at(int x, int y) const { return data[static_cast<std::size_t>(y) * width + x]; }
    std::size_t size() const { return data.size(); }
};

/// Texture extracted from one view (or the combination of the profile views) by inverse texture
/// mapping (Lempitsky et al. §3.1): colour per texel and its level-of-detail weight w = n·v (0
/// where the view has no data: occluded, back-facing, outside the image, or outside the layout; the
/// colour is 0 there too, which the lighting correction relies on).
struct ViewTexture {
    ImageF colour;  ///< 3 channels, 0..1
    Plane weight;   ///< 0..1
};

/// Source of each texel of a merged texture.
enum class Label : std::uint8_t {
    Outside = 0,  ///< not covered by the UV layout
    Front = 1,
    Profile = 2,
    Blank = 3,  ///< covered, but seen by no camera (filled by §3.6)
};

/// Per-texel labels, row-major.
struct LabelMap {
    int width = 0;
    int height = 0;
    std::vector<Label, core::DefaultInitAllocator<Label>> data;

    LabelMap() = default;
    LabelMap(int w, int h, Label fill = Label::Outside)
        : width(w), height(h), data(static_cast<std::size_t>(w) * h, fill) {}
    /// Labels uninitialised: for maps the caller writes completely.
    LabelMap(int w, int h, core::Uninitialised)
        : width(w), height(h), data(static_cast<std::size_t>(w) * h) {}
    Label& at(int x, int y) { return data[static_cast<std::size_t>(y) * width + x]; }
    Label at(int x, int y) const { return data[static_cast<std::size_t>(y) * width + x]; }
};

// Row-parallel loops: headbooth::parallelFor (headbooth/parallel.h), contiguous chunks.
using headbooth::parallelFor;
using headbooth::threadCount;

/// One float channel value in [0, 1] to 8 bits, rounded half up (NaN and negatives → 0, ≥ 1 →
/// 255). lround without the libm call: the float product is exact in double, so adding 0.5 and
/// truncating rounds like lround for the clamped, non-negative values.
inline std::uint8_t toByte(float value) {
    const float v = value * 255.f;
    const double c = v > 0.f ? (v < 255.f ? double(v) : 255.0) : 0.0;
    return static_cast<std::uint8_t>(c + 0.5);
}
/// 8-bit RGB from a 0..1 float image (rounded, clamped).
Image8 toImage8(const ImageF& image);
/// 0..1 float image from 8-bit.
ImageF toImageF(const Image8& image);

}  // namespace headbooth::pipeline::texture
