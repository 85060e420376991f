#pragma once
// What the pipeline hands to export and display: the fitted mesh with its texture atlas.

#include <optional>
#include <string>
#include <vector>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"

namespace headbooth::pipeline::core {

struct HeadModel {
    std::string name = "head";  ///< node/session name for exports
    Mesh mesh;                  ///< head frame (mm), UVs in headbooth's convention (mesh.h)
    Image8 texture;             ///< RGB albedo atlas, row 0 = v 1
    Image8 normalMap;           ///< RGB tangent-space normal map, same layout; may be empty
    std::vector<Mesh> eyes;     ///< separate eye meshes, if the template has them
    std::vector<Image8> eyeTextures;
};

}  // namespace headbooth::pipeline::core
