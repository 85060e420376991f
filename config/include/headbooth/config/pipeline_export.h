#pragma once
// [pipeline.export]: output files (docs/architecture.md §5.5).

#include <vector>

#include "headbooth/config/enum_names.h"

namespace headbooth::config {

enum class ExportFormat { Glb, Dae, Obj };
inline constexpr EnumTable<ExportFormat, 3> kExportFormats{
    {{ExportFormat::Glb, "glb"}, {ExportFormat::Dae, "dae"}, {ExportFormat::Obj, "obj"}}};
constexpr std::string_view toString(ExportFormat v) {
    return nameOf(kExportFormats, v);
}

enum class TextureFormat { Png, Jpeg };
inline constexpr EnumTable<TextureFormat, 2> kTextureFormats{
    {{TextureFormat::Png, "png"}, {TextureFormat::Jpeg, "jpeg"}}};
constexpr std::string_view toString(TextureFormat v) {
    return nameOf(kTextureFormats, v);
}

struct PipelineExportConfig {
    std::vector<ExportFormat> formats{ExportFormat::Glb};
    TextureFormat textureFormat = TextureFormat::Png;
    int jpegQuality = 90;
};

}  // namespace headbooth::config
