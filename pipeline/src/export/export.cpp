#include "headbooth/pipeline/export/export.h"

#include <algorithm>
#include <filesystem>
#include <future>

namespace headbooth::pipeline::exporter {

namespace fs = std::filesystem;

namespace {

bool has(const std::vector<Format>& formats, Format f) {
    return std::find(formats.begin(), formats.end(), f) != formats.end();
}

Result<void> checkInput(const core::HeadModel& head) {
    if (auto r = head.mesh.validate(); !r)
        return makeError(r.error().code, "head mesh: " + r.error().message);
    if (head.mesh.uvs.empty())
        return makeError(Errc::NoUvs, "head mesh: no UVs, so the texture cannot be mapped");
    if (head.texture.empty() || head.texture.width <= 0 || head.texture.height <= 0)
        return makeError(Errc::EmptyTexture, "head texture: the texture atlas has no pixels");
    for (std::size_t i = 0; i < head.eyes.size(); ++i)
        if (auto r = head.eyes[i].validate(); !r)
            return makeError(r.error().code,
                             "eye mesh " + std::to_string(i) + ": " + r.error().message);
    return {};
}

bool sameEncoding(const TextureEncoding& a, const TextureEncoding& b) {
    if (a.format != b.format) return false;
    if (a.format == TextureFormat::Png) return a.pngCompression == b.pngCompression;
    return a.jpegQuality == b.jpegQuality && a.chromaSubsampling == b.chromaSubsampling;
}

}  // namespace

ExportOptions exportOptionsFromConfig(const config::PipelineExportConfig& config) {
    ExportOptions o;
    o.formats.clear();
    for (auto f : config.formats)
        o.formats.push_back(f == config::ExportFormat::Glb   ? Format::Glb
                            : f == config::ExportFormat::Dae ? Format::Dae
                                                             : Format::Obj);
    o.texture.jpegQuality = config.jpegQuality;
    TextureEncoding side = o.texture;
    side.format = config.textureFormat == config::TextureFormat::Png ? TextureFormat::Png
                                                                     : TextureFormat::Jpeg;
    o.sideTexture = side;
    return o;
}

Result<ExportResult> exportHead(const core::HeadModel& head, const std::string& directory,
                                const ExportOptions& options, const FileOps& ops) {
    if (options.formats.empty()) return makeError(Errc::BadOption, "export: no format requested");
    if (options.baseName.empty() || options.textureBaseName.empty() ||
        options.baseName.find('/') != std::string::npos ||
        options.textureBaseName.find('/') != std::string::npos)
        return makeError(Errc::BadOption, "export: base names must be plain, non-empty file names");
    std::error_code ec;
    if (!fs::is_directory(directory, ec))
        return makeError(Errc::NotWritable, directory + ": output directory does not exist");
    if (auto r = checkInput(head); !r) return r.error();

    GlbOptions glb;
    glb.baseColor = options.texture;
    glb.normalMap = options.normalMap;
    glb.metresPerUnit = options.metresPerUnit;
    glb.roughness = options.roughness;
    glb.sessionId = options.sessionId;
    glb.parallelEncode = options.parallelEncode;
    const fs::path dir(directory);
    const TextureEncoding sideEncoding = options.sideTexture.value_or(options.texture);
    const std::string ext = fileExtension(sideEncoding.format);
    const std::string textureFile = options.textureBaseName + ext;
    std::vector<std::string> eyeFiles;
    for (std::size_t i = 0; i < head.eyes.size(); ++i) {
        const bool textured = i < head.eyeTextures.size() && !head.eyeTextures[i].empty();
        eyeFiles.push_back(textured ? options.textureBaseName + "_eye_" + std::to_string(i) + ext
                                    : std::string());
    }

    // Collada and OBJ text do not depend on the encoded textures (only on their file names), so
    // Assimp runs on its own threads while the atlases are encoded.
    using Encoded = Result<std::vector<std::pair<std::string, std::string>>>;
    std::vector<std::pair<Format, std::future<Encoded>>> interchangeJobs;
    for (Format f : {Format::Obj, Format::Dae})
        if (has(options.formats, f))
            interchangeJobs.emplace_back(
                f, std::async(options.parallelEncode ? std::launch::async : std::launch::deferred,
                              [&, f] {
                                  return encodeInterchange(head, f, options.baseName, textureFile,
                                                           eyeFiles, options);
                              }));
    // Each atlas is encoded once; the .glb embeds the same bytes as texture.jpg.
    auto textures = encodeTextures(head, glb);
    std::vector<std::pair<Format, Encoded>> interchangeFiles;
    for (auto& [f, job] : interchangeJobs) interchangeFiles.emplace_back(f, job.get());
    if (!textures) return textures.error();

    AtomicFileSet staged(ops);
    ExportResult result;
    auto stage = [&](const std::string& name, const std::uint8_t* data,
                     std::size_t size) -> Result<void> {
        const std::string path = (dir / name).string();
        if (auto r = staged.add(path, data, size); !r) return r;
        result.files.push_back(path);
        return {};
    };
    const bool interchange = has(options.formats, Format::Dae) || has(options.formats, Format::Obj);
    if (interchange) {  // textures first: a reader that sees head.dae finds its texture
        EncodedTextures side;
        const EncodedTextures* files = &textures.value();
        if (!sameEncoding(sideEncoding, options.texture)) {  // encode the side files separately
            core::HeadModel colourOnly;
            colourOnly.name = head.name;
            colourOnly.texture = head.texture;
            colourOnly.eyeTextures = head.eyeTextures;
            colourOnly.eyes.resize(head.eyes.size());
            GlbOptions sideOptions = glb;
            sideOptions.baseColor = sideEncoding;
            auto encoded = encodeTextures(colourOnly, sideOptions);
            if (!encoded) return encoded.error();
            side = std::move(encoded.value());
            files = &side;
        }
        if (auto r = stage(textureFile, files->baseColor.data(), files->baseColor.size()); !r)
            return r.error();
        for (std::size_t i = 0; i < eyeFiles.size(); ++i)
            if (!eyeFiles[i].empty())
                if (auto r = stage(eyeFiles[i], files->eyes[i].data(), files->eyes[i].size()); !r)
                    return r.error();
    }
    for (auto& [f, files] : interchangeFiles) {
        if (!files) return files.error();
        // OBJ: head.mtl sorts before head.obj — the material is in place before the model.
        std::sort(files->begin(), files->end(), [](const auto& a, const auto& b) {
            const bool am =
                a.first.size() > 4 && a.first.compare(a.first.size() - 4, 4, ".mtl") == 0;
            const bool bm =
                b.first.size() > 4 && b.first.compare(b.first.size() - 4, 4, ".mtl") == 0;
            return am != bm ? am : a.first < b.first;
        });
        for (const auto& [name, bytes] : *files)
            if (auto r =
                    stage(name, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
                !r)
                return r.error();
    }
    if (has(options.formats, Format::Glb)) {
        auto bytes = encodeGlb(head, textures.value(), glb);
        if (!bytes) return bytes.error();
        if (auto r = stage(options.baseName + ".glb", bytes->data(), bytes->size()); !r)
            return r.error();
    }
    if (auto r = staged.commit(); !r) return r.error();
    return result;
}

}  // namespace headbooth::pipeline::exporter
