#pragma once
// [pipeline] and its stage sections [pipeline.detect], [pipeline.fit], [pipeline.texture],
// [pipeline.export] (one header per stage so stage owners add keys independently).

#include <cstdint>
#include <string>

#include "headbooth/config/enum_names.h"
#include "headbooth/config/pipeline_detect.h"
#include "headbooth/config/pipeline_export.h"
#include "headbooth/config/pipeline_fit.h"
#include "headbooth/config/pipeline_texture.h"

namespace headbooth::config {

enum class ProfileSide { Left, Right };
inline constexpr EnumTable<ProfileSide, 2> kProfileSides{
    {{ProfileSide::Left, "left"}, {ProfileSide::Right, "right"}}};
constexpr std::string_view toString(ProfileSide v) {
    return nameOf(kProfileSides, v);
}

struct PipelineConfig {
    std::string templatePath;  ///< empty: the built-in head template
    std::int64_t maxInputPixels = 25'000'000;
    ProfileSide profileSide = ProfileSide::Left;  ///< subject side the profile camera sees
    PipelineDetectConfig detect;
    PipelineFitConfig fit;
    PipelineTextureConfig texture;
    PipelineExportConfig exportFiles;  ///< [pipeline.export] (`export` is a C++ keyword)
};

}  // namespace headbooth::config
