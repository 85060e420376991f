// template.glb + template.json on disk (docs/template.md).
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "headbooth/pipeline/export/atomic_file.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/model/head_template.h"

namespace headbooth::pipeline::model {

Result<HeadTemplate> loadTemplate(const std::string& glbPath, const std::string& jsonPath) {
    exporter::GlbReadOptions ro;
    ro.decodeTextures = false;
    auto model = exporter::readGlb(glbPath, ro);
    if (!model) return makeError(model.error().code, glbPath + ": " + model.error().message);
    core::Mesh mesh = std::move(model->mesh);
    if (mesh.uvs.empty())
        return makeError(Errc::NoUvs,
                         glbPath + ": the template mesh has no UV coordinates (TEXCOORD_0)");
    std::ifstream in(jsonPath);
    if (!in) return makeError(Errc::NotFound, jsonPath + ": cannot open the template annotations");
    nlohmann::json j;
    try {
        in >> j;
    } catch (const nlohmann::json::exception& e) {
        return makeError(Errc::BadAnnotations, jsonPath + ": not valid JSON: " + e.what());
    }
    auto t = templateFromJson(std::move(mesh), j);
    if (!t) return makeError(t.error().code, jsonPath + " + " + glbPath + ": " + t.error().message);
    return t;
}

Result<std::shared_ptr<const HeadTemplate>> selectTemplate(const std::string& path) {
    if (path.empty())  // the built-in head lives for the whole process: a non-owning pointer
        return std::shared_ptr<const HeadTemplate>(&builtinTemplate(), [](const HeadTemplate*) {});
    namespace fs = std::filesystem;
    fs::path glb, json;
    std::error_code ec;
    if (!fs::exists(path, ec))
        return makeError(Errc::NotFound,
                         "pipeline.template = '" + path + "': no such file or directory");
    if (fs::is_directory(path, ec)) {
        glb = fs::path(path) / "template.glb";
        json = fs::path(path) / "template.json";
    } else {
        std::string ext = fs::path(path).extension().string();
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (ext != ".glb" && ext != ".gltf")
            return makeError(Errc::Unsupported,
                             "pipeline.template = '" + path +
                                 "': give a directory with template.glb + "
                                 "template.json, or a .glb/.gltf file next to its .json");
        glb = path;
        json = fs::path(path).replace_extension(".json");
    }
    auto t = loadTemplate(glb.string(), json.string());
    if (!t) return makeError(t.error().code, "pipeline.template: " + t.error().message);
    return std::shared_ptr<const HeadTemplate>(std::make_shared<HeadTemplate>(std::move(*t)));
}

Result<void> exportTemplate(const HeadTemplate& tmpl, const std::string& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec)
        return makeError(Errc::NotWritable, dir + ": cannot create the directory: " + ec.message());
    const std::filesystem::path d(dir);
    // The glTF carries geometry and UVs only; feature weights live in template.json.
    core::Mesh mesh = tmpl.mesh;
    mesh.vertexAttributes.clear();
    if (auto r =
            exporter::writeGlb((d / "template.glb").string(), mesh, {}, {}, {}, "head_template");
        !r)
        return makeError(r.error().code, (d / "template.glb").string() + ": " + r.error().message);
    const std::string json = annotationsToJson(tmpl).dump() + "\n";
    auto w = exporter::writeFileAtomically((d / "template.json").string(), json);
    if (!w)
        return makeError(w.error().code, (d / "template.json").string() + ": " + w.error().message);
    return {};
}

}  // namespace headbooth::pipeline::model
