#pragma once
// glTF 2.0 binary (.glb) writer and reader — the project's only glTF code (docs/architecture.md
// §12.5 "Mesh files"). Built on Debian's tinygltf; its headers stay inside gltf.cpp.
//
// Conventions on write (glTF 2.0 spec §3.4, §3.7.2.1, §3.9.3):
// - Positions: our head frame (docs/architecture.md §3: right-handed, mm, +Y up, +Z out of the
//   face) times `metresPerUnit` (0.001) — glTF's metres, +Y up, the face towards +Z. Node
//   transforms are identity, so the numbers in the file are the head in metres.
// - UVs: glTF's origin is the top-left of the image, ours the bottom-left (core/mesh.h), so
//   v_gltf = 1 − v. The images are stored unflipped (row 0 = top = our v 1 = glTF v 0).
// - Normal map: tangent-space, OpenGL convention (+X = +u, +Y = up in the image = +v ours,
//   +Z = surface normal), which is glTF's convention. TANGENT (xyz = ∂P/∂u, w = handedness so
//   that cross(N, T)·w = ∂P/∂v ours) is written so viewers need not generate a tangent space.
// - Triangles keep their counter-clockwise-from-outside winding (glTF front faces are CCW).
// - One PBR material per mesh: base colour texture, normal texture, metallic 0, roughness 0.6.
// Eye meshes become their own nodes ("<name>_eye_left"/"_eye_right", extras.headbooth_role =
// "eye").
//
// The reader undoes all of this: it returns the head frame in mm with headbooth UVs, applying
// node transforms, so it also reads glTF files written by other tools (a user template).

#include <cstdint>
#include <string>
#include <vector>

#include "headbooth/pipeline/core/head_model.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/export/atomic_file.h"
#include "headbooth/pipeline/export/texture_codec.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::exporter {

struct GlbOptions {
    /// Encoding of base colour (and eye) textures; JPEG q90 by default: 2048² in ~25 ms, ~1 MB.
    TextureEncoding baseColor{TextureFormat::Jpeg, 90, 1};
    /// Encoding of the normal map: JPEG q95 without chroma subsampling (2048² in ~20 ms; PNG
    /// takes 150–300 ms for the same atlas, see docs/export.md). Choose PNG for lossless.
    TextureEncoding normalMap{TextureFormat::Jpeg, 95, 1, false};
    double metresPerUnit = 0.001;  ///< head frame mm → glTF metres
    float metallic = 0.0f;
    float roughness = 0.6f;
    std::string sessionId;       ///< extras.session_id (omitted when empty)
    bool writeTangents = true;   ///< TANGENT attribute when a normal map is embedded
    bool parallelEncode = true;  ///< encode base colour and normal map on two threads
};

/// Encodes `head` (mesh, texture, normalMap, eyes, eyeTextures) as .glb bytes. The node and mesh
/// are named head.name. Requirements: head.mesh.validate() passes; UVs present when a texture is
/// given; textures RGB or grey. Errors: the mesh's own codes ("NonFinite", "BadIndex", ...,
/// prefixed with "head mesh:" / "eye mesh N:"), "NoUvs", "BadNormal", "EmptyTexture",
/// "BadTexture", "BadOption", "EncodeFailed".
Result<std::vector<std::uint8_t>> encodeGlb(const core::HeadModel& head,
                                            const GlbOptions& options = {});

/// Encoded textures of a HeadModel (empty vector: none), in the formats GlbOptions name.
struct EncodedTextures {
    std::vector<std::uint8_t> baseColor;
    std::vector<std::uint8_t> normalMap;
    std::vector<std::vector<std::uint8_t>> eyes;  ///< one per head.eyes entry
};

/// The expensive half of encodeGlb: base colour and normal map on two threads when
/// options.parallelEncode. Same texture errors as encodeGlb.
Result<EncodedTextures> encodeTextures(const core::HeadModel& head, const GlbOptions& options);

/// The cheap half: builds the .glb around already encoded textures (so that exportHead encodes
/// each atlas once for .glb, .dae and .obj). Checks the meshes like encodeGlb.
Result<std::vector<std::uint8_t>> encodeGlb(const core::HeadModel& head,
                                            const EncodedTextures& textures,
                                            const GlbOptions& options);

/// encodeGlb, then writes `path` atomically (atomic_file.h). Additional errors: "NotWritable",
/// "DiskFull", "WriteFailed".
Result<void> writeGlb(const std::string& path, const core::HeadModel& head,
                      const GlbOptions& options = {}, const FileOps& ops = systemFileOps());

/// Convenience for a bare mesh with optional textures (empty image = none); the node is named
/// `name`.
Result<void> writeGlb(const std::string& path, const core::Mesh& mesh,
                      const core::Image8& baseColor = {}, const core::Image8& normalMap = {},
                      const GlbOptions& options = {}, const std::string& name = "head");

struct GlbReadOptions {
    double unitsPerMetre = 1000.0;  ///< glTF metres → head frame mm
    bool decodeTextures = true;     ///< false: leave texture/normalMap empty (faster)
    std::int64_t maxTexturePixels = 64LL * 1024 * 1024;
};

/// Reads a .glb (or .gltf with embedded/relative resources) into a HeadModel: every triangle
/// primitive of the default scene's nodes (world transforms applied) is merged into `mesh`,
/// except nodes marked as eyes, which go to `eyes`. The base colour and normal textures of the
/// first head primitive's material are decoded to RGB. Missing normals are recomputed;
/// repeated-index (zero-area) triangles are dropped. Errors: "NotFound", "CorruptGlb" (the
/// message quotes tinygltf or names the accessor), "Unsupported" (sparse accessors, non-triangle
/// primitives only), "EmptyMesh", "CorruptImage", "TooLarge", and the mesh validation codes.
Result<core::HeadModel> readGlb(const std::string& path, const GlbReadOptions& options = {});
Result<core::HeadModel> decodeGlb(const std::uint8_t* data, std::size_t size,
                                  const std::string& sourceName,
                                  const GlbReadOptions& options = {});

}  // namespace headbooth::pipeline::exporter
