#pragma once
// [pipeline.texture]: texture atlas construction (docs/architecture.md §5.4, Lempitsky et al. §3).

#include "headbooth/config/enum_names.h"
#include "headbooth/config/units.h"

namespace headbooth::config {

enum class TextureMethod { Compensate, Multiband, Poisson, None };
inline constexpr EnumTable<TextureMethod, 4> kTextureMethods{
    {{TextureMethod::Compensate, "compensate"},
     {TextureMethod::Multiband, "multiband"},
     {TextureMethod::Poisson, "poisson"},
     {TextureMethod::None, "none"}}};
constexpr std::string_view toString(TextureMethod v) {
    return nameOf(kTextureMethods, v);
}

struct PipelineTextureConfig {
    int size = 2048;  ///< atlas edge in texels (power of two); the largest with sizeFromPhotos
    /// Use the smallest atlas (512 up to `size`) that holds the front photograph's detail on the
    /// face (texture::atlasSizeForView) instead of always `size`.
    bool sizeFromPhotos = true;
    TextureMethod method = TextureMethod::Compensate;
    double lambda = 0.05;             ///< merging-line penalty weight (Lempitsky et al. §3.2)
    double k = 10.0;                  ///< merging-line penalty K (Lempitsky et al. §3.2)
    bool lightingCorrection = true;   ///< Lempitsky et al. §3.5
    bool lodRegions = true;           ///< Lempitsky et al. §3.3 level-of-detail regions
    Rgb8 blankColor{128, 128, 128};   ///< Lempitsky et al. §3.6 default colour
    double normalMapStrength = 0.01;  ///< Kán §3.3
};

}  // namespace headbooth::config
