#pragma once
// The export stage (docs/architecture.md §5.5): writes a HeadModel as glTF 2.0 binary (head.glb,
// textures embedded), Collada 1.4.1 (head.dae + texture.jpg, Kán §4) and/or Wavefront OBJ
// (head.obj + head.mtl + texture.jpg) into one directory.
//
// Collada and OBJ are written with Assimp. Their conventions: metres (head frame × 0.001), +Y up
// (Collada <up_axis>Y_UP</up_axis>), the face towards +Z, UV origin bottom-left — the same as
// headbooth's (core/mesh.h), so UVs are written unchanged; texture paths are relative file names
// next to the model. They carry the base colour only; the normal map travels in the .glb.
//
// All files of one call are staged to temporaries and renamed into place only when every file
// was written (atomic_file.h): a failed export leaves no new file under a final name.

#include <optional>
#include <string>
#include <vector>

#include "headbooth/config/pipeline_export.h"

#include "headbooth/pipeline/core/head_model.h"
#include "headbooth/pipeline/export/atomic_file.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/export/texture_codec.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::exporter {

enum class Format { Glb, Dae, Obj };

/// Parses "glb", "dae" (or "collada"), "obj". Error "BadOption".
Result<Format> parseFormat(const std::string& name);
const char* formatName(Format format);

/// Maps onto config `export.formats`, `export.texture_format`, `export.jpeg_quality`.
struct ExportOptions {
    std::vector<Format> formats{Format::Glb, Format::Dae, Format::Obj};
    /// Base colour encoding: the .glb's embedded texture and the dae/obj side file
    /// (texture.jpg or texture.png).
    TextureEncoding texture{TextureFormat::Jpeg, 90, 1};
    /// Encoding of the dae/obj side file when it should differ from `texture` (config
    /// `texture_format` / `jpeg_quality`); unset: the side file holds the .glb's bytes.
    std::optional<TextureEncoding> sideTexture;
    /// Normal map encoding inside the .glb.
    TextureEncoding normalMap{TextureFormat::Jpeg, 95, 1, false};
    std::string baseName = "head";  ///< head.glb, head.dae, head.obj, head.mtl
    std::string textureBaseName = "texture";
    std::string sessionId;         ///< .glb extras (asset and head node)
    double metresPerUnit = 0.001;  ///< head frame mm → metres, all formats
    float roughness = 0.6f;
    bool parallelEncode = true;
};

/// ExportOptions from the `[pipeline.export]` config section: `formats`; `texture_format` and
/// `jpeg_quality` set the dae/obj side file (`sideTexture`) and the JPEG quality of the .glb base
/// colour, which stays JPEG (PNG atlases cost 150–300 ms each, docs/export.md).
ExportOptions exportOptionsFromConfig(const config::PipelineExportConfig& config);

/// The files one export wrote (absolute or as given, in commit order).
struct ExportResult {
    std::vector<std::string> files;
};

/// Writes the requested formats of `head` into `directory` (which must exist). Requirements:
/// head.mesh valid, with UVs and a non-empty RGB texture (dae/obj always reference one).
/// Errors: "BadOption", mesh validation codes ("NonFinite", "BadIndex", ...), "NoUvs",
/// "EmptyTexture", "BadTexture", "BadNormal", "EncodeFailed", "NotWritable", "DiskFull",
/// "WriteFailed". Messages name the file or input.
Result<ExportResult> exportHead(const core::HeadModel& head, const std::string& directory,
                                const ExportOptions& options = {},
                                const FileOps& ops = systemFileOps());

/// The Collada or OBJ files for `head` as (relative file name → bytes), textures excluded:
/// {"head.dae"} or {"head.obj", "head.mtl"}. `textureFile` is the relative texture reference.
Result<std::vector<std::pair<std::string, std::string>>> encodeInterchange(
    const core::HeadModel& head, Format format, const std::string& baseName,
    const std::string& textureFile, const std::vector<std::string>& eyeTextureFiles,
    const ExportOptions& options);

}  // namespace headbooth::pipeline::exporter
