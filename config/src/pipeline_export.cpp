// Field table of [pipeline.export] (headbooth/config/pipeline_export.h).
#include "schema.h"

namespace headbooth::config::detail {

void describe(Schema<PipelineExportConfig>& s) {
    s.field("formats", &PipelineExportConfig::formats,
            "Mesh files written per session: glTF binary, Collada 1.4.1, Wavefront OBJ.")
        .names(kExportFormats);
    s.field("texture_format", &PipelineExportConfig::textureFormat,
            "Image format of separate texture files (dae, obj).")
        .names(kTextureFormats);
    s.field("jpeg_quality", &PipelineExportConfig::jpegQuality, "JPEG quality of textures.")
        .range(1, 100);
    s.validate([](const PipelineExportConfig& c, Checker& check) {
        if (c.formats.empty()) check.fail("formats", "must list at least one format");
    });
}

}  // namespace headbooth::config::detail
