// Collada 1.4.1 and Wavefront OBJ through Assimp's exporters. Assimp writes into an in-memory
// IOSystem; exportHead then commits the captured files atomically.
#include <cctype>
#include <map>
#include <memory>
#include <string>

#include <assimp/material.h>
#include <assimp/mesh.h>
#include <assimp/metadata.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>

#include "headbooth/config/version.h"
#include "headbooth/pipeline/export/export.h"

namespace headbooth::pipeline::exporter {

namespace {

using Files = std::map<std::string, std::string>;

// Write-only in-memory stream; the bytes land in the IOSystem's map when the stream closes.
class MemoryStream : public Assimp::IOStream {
  public:
    MemoryStream(Files& files, std::string name) : files_(files), name_(std::move(name)) {}
    ~MemoryStream() override { files_[name_] = std::move(data_); }
    size_t Read(void*, size_t, size_t) override { return 0; }
    size_t Write(const void* buffer, size_t size, size_t count) override {
        const std::size_t n = size * count;
        if (pos_ + n > data_.size()) data_.resize(pos_ + n);
        data_.replace(pos_, n, static_cast<const char*>(buffer), n);
        pos_ += n;
        return count;
    }
    aiReturn Seek(size_t offset, aiOrigin origin) override {
        const std::size_t base = origin == aiOrigin_SET   ? 0
                                 : origin == aiOrigin_CUR ? pos_
                                                          : data_.size();
        if (base + offset > data_.size()) return aiReturn_FAILURE;
        pos_ = base + offset;
        return aiReturn_SUCCESS;
    }
    size_t Tell() const override { return pos_; }
    size_t FileSize() const override { return data_.size(); }
    void Flush() override {}

  private:
    Files& files_;
    std::string name_;
    std::string data_;
    std::size_t pos_ = 0;
};

class MemoryIOSystem : public Assimp::IOSystem {
  public:
    explicit MemoryIOSystem(Files& files) : files_(files) {}
    bool Exists(const char* file) const override { return files_.count(file) != 0; }
    char getOsSeparator() const override { return '/'; }
    Assimp::IOStream* Open(const char* file, const char* mode) override {
        if (mode == nullptr || (mode[0] != 'w' && mode[0] != 'a')) return nullptr;  // write-only
        return new MemoryStream(files_, file);
    }
    void Close(Assimp::IOStream* stream) override { delete stream; }

  private:
    Files& files_;
};

aiMesh* toAiMesh(const core::Mesh& mesh, const std::string& name, unsigned material, float scale) {
    auto* m = new aiMesh();
    m->mName = aiString(name);
    m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    m->mMaterialIndex = material;
    const unsigned n = static_cast<unsigned>(mesh.positions.size());
    m->mNumVertices = n;
    m->mVertices = new aiVector3D[n];
    m->mNormals = new aiVector3D[n];
    core::Mesh withNormals;
    const std::vector<core::Vec3f>* normals = &mesh.normals;
    if (mesh.normals.empty()) {
        withNormals.positions = mesh.positions;
        withNormals.triangles = mesh.triangles;
        withNormals.recomputeNormals();
        normals = &withNormals.normals;
    }
    for (unsigned i = 0; i < n; ++i) {
        const auto& p = mesh.positions[i];
        m->mVertices[i] = aiVector3D(p.x() * scale, p.y() * scale, p.z() * scale);
        const core::Vec3f nn = (*normals)[i].normalized();
        m->mNormals[i] = aiVector3D(nn.x(), nn.y(), nn.z());
    }
    if (!mesh.uvs.empty()) {
        // Collada and OBJ put the UV origin at the bottom-left, like headbooth: no flip.
        m->mTextureCoords[0] = new aiVector3D[n];
        m->mNumUVComponents[0] = 2;
        for (unsigned i = 0; i < n; ++i)
            m->mTextureCoords[0][i] = aiVector3D(mesh.uvs[i].x(), mesh.uvs[i].y(), 0);
    }
    const unsigned f = static_cast<unsigned>(mesh.triangles.size());
    m->mNumFaces = f;
    m->mFaces = new aiFace[f];
    for (unsigned i = 0; i < f; ++i) {
        m->mFaces[i].mNumIndices = 3;
        m->mFaces[i].mIndices = new unsigned[3];
        for (int k = 0; k < 3; ++k)
            m->mFaces[i].mIndices[k] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    return m;
}

aiMaterial* makeMaterial(const std::string& name, const std::string& texture, float roughness) {
    auto* mat = new aiMaterial();
    const aiString n(name);
    mat->AddProperty(&n, AI_MATKEY_NAME);
    const aiColor3D white(1, 1, 1), black(0, 0, 0);
    mat->AddProperty(&white, 1, AI_MATKEY_COLOR_DIFFUSE);
    mat->AddProperty(&black, 1, AI_MATKEY_COLOR_SPECULAR);
    // Phong-style exponent for the PBR roughness (Blinn–Phong ≈ 2/α² − 2, α = roughness²).
    const float alpha = std::max(roughness * roughness, 0.05f);
    const float shininess = 2.0f / (alpha * alpha) - 2.0f;
    mat->AddProperty(&shininess, 1, AI_MATKEY_SHININESS);
    if (!texture.empty()) {
        const aiString t(texture);
        mat->AddProperty(&t, AI_MATKEY_TEXTURE_DIFFUSE(0));
    }
    return mat;
}

// Collada ids/XML names: keep them to [A-Za-z0-9_-] so no escaping questions arise.
std::string safeName(const std::string& s) {
    std::string out;
    for (char c : s)
        out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
    if (out.empty() || std::isdigit(static_cast<unsigned char>(out[0]))) out = "n_" + out;
    return out;
}

}  // namespace

Result<Format> parseFormat(const std::string& name) {
    std::string n;
    for (char c : name) n += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (n == "glb" || n == "gltf") return Format::Glb;
    if (n == "dae" || n == "collada") return Format::Dae;
    if (n == "obj") return Format::Obj;
    return makeError(Errc::BadOption,
                     "export format '" + name + "': use \"glb\", \"dae\" or \"obj\"");
}

const char* formatName(Format format) {
    switch (format) {
        case Format::Glb:
            return "glb";
        case Format::Dae:
            return "dae";
        case Format::Obj:
            return "obj";
    }
    return "?";
}

Result<std::vector<std::pair<std::string, std::string>>> encodeInterchange(
    const core::HeadModel& head, Format format, const std::string& baseName,
    const std::string& textureFile, const std::vector<std::string>& eyeTextureFiles,
    const ExportOptions& options) {
    if (format == Format::Glb)
        return makeError(Errc::BadOption, "encodeInterchange: dae or obj only");
    const std::string name = safeName(head.name.empty() ? "head" : head.name);
    const float scale = static_cast<float>(options.metresPerUnit);

    auto scene = std::make_unique<aiScene>();
    const unsigned meshCount = 1 + static_cast<unsigned>(head.eyes.size());
    scene->mNumMeshes = meshCount;
    scene->mMeshes = new aiMesh*[meshCount];
    scene->mNumMaterials = meshCount;
    scene->mMaterials = new aiMaterial*[meshCount];
    scene->mMeshes[0] = toAiMesh(head.mesh, name, 0, scale);
    scene->mMaterials[0] = makeMaterial(name + "_material", textureFile, options.roughness);
    for (unsigned i = 1; i < meshCount; ++i) {
        const std::string eye = name + "_eye_" + std::to_string(i - 1);
        scene->mMeshes[i] = toAiMesh(head.eyes[i - 1], eye, i, scale);
        const std::string tex = i - 1 < eyeTextureFiles.size() ? eyeTextureFiles[i - 1] : "";
        scene->mMaterials[i] = makeMaterial(eye + "_material", tex, options.roughness);
    }
    // One node per mesh under the root, identity transforms.
    scene->mRootNode = new aiNode("root");
    scene->mRootNode->mNumChildren = meshCount;
    scene->mRootNode->mChildren = new aiNode*[meshCount];
    for (unsigned i = 0; i < meshCount; ++i) {
        auto* node = new aiNode(scene->mMeshes[i]->mName.C_Str());
        node->mParent = scene->mRootNode;
        node->mNumMeshes = 1;
        node->mMeshes = new unsigned[1]{i};
        scene->mRootNode->mChildren[i] = node;
    }
    scene->mMetaData = aiMetadata::Alloc(2);
    scene->mMetaData->Set(0, "SourceAsset_Generator",
                          aiString(std::string("headbooth ") + versionString()));
    scene->mMetaData->Set(1, "UnitScaleFactor", 1.0);  // we already wrote metres

    Files files;
    Assimp::Exporter exporter;
    exporter.SetIOHandler(new MemoryIOSystem(files));  // Assimp takes ownership
    const std::string main = baseName + (format == Format::Dae ? ".dae" : ".obj");
    const char* id = format == Format::Dae ? "collada" : "obj";
    if (exporter.Export(scene.get(), id, main, 0) != aiReturn_SUCCESS)
        return makeError(Errc::EncodeFailed,
                         main + ": Assimp export failed: " + exporter.GetErrorString());
    if (files.count(main) == 0)
        return makeError(Errc::EncodeFailed, main + ": Assimp produced no " + main);
    std::vector<std::pair<std::string, std::string>> out;
    for (auto& [file, bytes] : files) out.emplace_back(file, std::move(bytes));
    return out;
}

}  // namespace headbooth::pipeline::exporter
