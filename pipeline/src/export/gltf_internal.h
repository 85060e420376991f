#pragma once
// Internal to the glTF writer (gltf_write.cpp) and reader (gltf_read.cpp).

namespace headbooth::pipeline::exporter::detail {

/// Node extra naming a mesh's role in the head model ("head" or "eye").
inline constexpr const char* kRoleKey = "headbooth_role";

}  // namespace headbooth::pipeline::exporter::detail
