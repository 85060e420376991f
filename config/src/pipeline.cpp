// Field tables of [pipeline] and its stages (headbooth/config/pipeline*.h).
#include "schema.h"

namespace headbooth::config::detail {

void describe(Schema<PipelineConfig>& s) {
    s.field("template", &PipelineConfig::templatePath,
            "Head template: a directory with template.glb + template.json, or a .glb/.gltf file "
            "next to its .json of the same stem; empty = the built-in one.");
    s.field("max_input_pixels", &PipelineConfig::maxInputPixels,
            "Reject input images larger than this many pixels.")
        .range(10'000, 400'000'000);
    s.field("profile_side", &PipelineConfig::profileSide,
            "Side of the subject the profile camera sees.")
        .names(kProfileSides);
    s.section("detect", &PipelineConfig::detect, "Face, landmark and silhouette detection.");
    s.section("fit", &PipelineConfig::fit, "Fitting the template to the two views.");
    s.section("texture", &PipelineConfig::texture, "Building the texture atlas.");
    s.section("export", &PipelineConfig::exportFiles, "Output files.");
}

}  // namespace headbooth::config::detail
