// Field table of [pipeline.texture] (headbooth/config/pipeline_texture.h).
#include "schema.h"

namespace headbooth::config::detail {

void describe(Schema<PipelineTextureConfig>& s) {
    s.field("size", &PipelineTextureConfig::size,
            "Texture atlas edge length (the largest, with size_from_photos).")
        .oneOf({256, 512, 1024, 2048, 4096, 8192})
        .unit("texels");
    s.field("size_from_photos", &PipelineTextureConfig::sizeFromPhotos,
            "Use the smallest atlas from 512 texels up to `size` that holds the front "
            "photograph's detail on the face (1.4 texels per photo pixel); off: always `size`.");
    s.field(
         "method", &PipelineTextureConfig::method,
         "Seam treatment: boundary compensation (Lempitsky et al. §3.4), multiband, Poisson, none.")
        .names(kTextureMethods);
    s.field("lambda", &PipelineTextureConfig::lambda,
            "Merging-line penalty λ (Lempitsky et al. §3.2).")
        .range(0.0, 100.0);
    s.field("k", &PipelineTextureConfig::k, "Merging-line penalty K (Lempitsky et al. §3.2).")
        .range(0.0, 1000.0);
    s.field("lighting_correction", &PipelineTextureConfig::lightingCorrection,
            "Flash/ambient lighting correction (Lempitsky et al. §3.5).");
    s.field(
        "lod_regions", &PipelineTextureConfig::lodRegions,
        "Level-of-detail regions from the profile inside the front part (Lempitsky et al. §3.3).");
    s.field("blank_color", &PipelineTextureConfig::blankColor,
            "Colour of texels no camera saw, before blank filling (Lempitsky et al. §3.6).");
    s.field("normal_map_strength", &PipelineTextureConfig::normalMapStrength,
            "Height-difference scale of the normal map for a 2048-texel atlas, scaled with the "
            "atlas edge so that the relief does not depend on it (Kán §3.3).")
        .range(0.0, 1.0);
}

}  // namespace headbooth::config::detail
