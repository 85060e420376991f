// Collada / OBJ checks with the tools people use: xmllint for the XML, Assimp (the library
// behind Blender's and many engines' importers) for re-import.
#include <gtest/gtest.h>

#include <sys/mount.h>

#include <cerrno>
#include <cstring>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "headbooth/pipeline/export/export.h"
#include "headbooth/pipeline/model/head_template.h"
#include "synthetic_head.h"
#include "test_util.h"

using namespace headbooth;
using namespace headbooth::pipeline;
using namespace headbooth::pipeline::exporter;
namespace fs = std::filesystem;

namespace {

// The template head (pipeline/model) with a synthetic atlas.
const core::HeadModel& testHead() {
    static const core::HeadModel head = [] {
        core::HeadModel h;
        h.name = "interchange_test";
        h.mesh = model::builtinTemplate().mesh;
        h.mesh.vertexAttributes.clear();
        h.texture = test::syntheticTexture(256);
        h.normalMap = test::syntheticNormalMap(256);
        return h;
    }();
    return head;
}

// Re-imports `file` and compares it with `mesh` (positions in metres = mm × 0.001, UVs
// unchanged: both formats and headbooth put the UV origin at the bottom-left).
void expectReimportMatches(const fs::path& file, const core::Mesh& mesh) {
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(file.string(), aiProcess_JoinIdenticalVertices);
    ASSERT_NE(scene, nullptr) << file << ": " << importer.GetErrorString();
    ASSERT_EQ(scene->mNumMeshes, 1u);
    const aiMesh* m = scene->mMeshes[0];
    EXPECT_EQ(m->mNumVertices, mesh.vertexCount()) << file;
    ASSERT_EQ(m->mNumFaces, mesh.triangleCount()) << file;
    ASSERT_TRUE(m->HasTextureCoords(0)) << file;
    ASSERT_TRUE(m->HasNormals()) << file;
    double maxUv = 0, maxPos = 0;
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
        ASSERT_EQ(m->mFaces[f].mNumIndices, 3u);
        for (int k = 0; k < 3; ++k) {
            const unsigned i = m->mFaces[f].mIndices[k];
            const int ours = mesh.triangles[f][k];
            const aiVector3D& uv = m->mTextureCoords[0][i];
            maxUv = std::max<double>(maxUv, (core::Vec2f(uv.x, uv.y) - mesh.uvs[ours]).norm());
            const aiVector3D& p = m->mVertices[i];
            maxPos = std::max<double>(
                maxPos, (core::Vec3f(p.x, p.y, p.z) * 1000.0f - mesh.positions[ours]).norm());
        }
    }
    EXPECT_LT(maxUv, 1e-5) << file;
    EXPECT_LT(maxPos, 1e-3) << file << " (mm)";
    // The diffuse texture reference resolves to a file next to the model.
    const aiMaterial* mat = scene->mMaterials[m->mMaterialIndex];
    aiString tex;
    ASSERT_EQ(mat->GetTexture(aiTextureType_DIFFUSE, 0, &tex), aiReturn_SUCCESS) << file;
    const fs::path texPath = file.parent_path() / tex.C_Str();
    EXPECT_TRUE(fs::is_regular_file(texPath)) << file << " references " << tex.C_Str();
    EXPECT_TRUE(fs::path(tex.C_Str()).is_relative()) << tex.C_Str();
}

}  // namespace

TEST(Interchange, ColladaAndObjReimportWithAssimp) {
    const auto dir = test::scratchDir("interchange");
    auto r = exportHead(testHead(), dir.string());
    ASSERT_TRUE(r.ok()) << r.error().message;
    for (const char* f : {"head.glb", "head.dae", "head.obj", "head.mtl", "texture.jpg"})
        EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
    expectReimportMatches(dir / "head.dae", testHead().mesh);
    expectReimportMatches(dir / "head.obj", testHead().mesh);
}

TEST(Interchange, XmllintAcceptsCollada) {
    const auto dir = test::scratchDir("xmllint");
    ExportOptions opt;
    opt.formats = {Format::Dae};
    ASSERT_TRUE(exportHead(testHead(), dir.string(), opt).ok());
    const auto res = test::run("xmllint --noout '" + (dir / "head.dae").string() + "'");
    EXPECT_EQ(res.status, 0) << res.output;
    EXPECT_TRUE(res.output.empty()) << res.output;
    // Collada 1.4.1, Y up, metres, relative texture path.
    const auto bytes = test::readBytes(dir / "head.dae");
    const std::string xml(bytes.begin(), bytes.end());
    EXPECT_NE(xml.find("version=\"1.4.1\""), std::string::npos);
    EXPECT_NE(xml.find("<up_axis>Y_UP</up_axis>"), std::string::npos);
    EXPECT_NE(xml.find("meter=\"1\""), std::string::npos);
    EXPECT_NE(xml.find("<init_from>texture.jpg</init_from>"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir / "head.obj"));
    EXPECT_FALSE(fs::exists(dir / "head.glb"));
}

TEST(Interchange, PngTextureOption) {
    const auto dir = test::scratchDir("pngtex");
    ExportOptions opt;
    opt.formats = {Format::Obj};
    opt.texture.format = TextureFormat::Png;
    ASSERT_TRUE(exportHead(testHead(), dir.string(), opt).ok());
    EXPECT_TRUE(fs::is_regular_file(dir / "texture.png"));
    const auto mtl = test::readBytes(dir / "head.mtl");
    EXPECT_NE(std::string(mtl.begin(), mtl.end()).find("map_Kd texture.png"), std::string::npos);
    auto img = core::readImage((dir / "texture.png").string());
    ASSERT_TRUE(img.ok());
    EXPECT_EQ(img->data, testHead().texture.data);  // lossless, unflipped
}

TEST(Interchange, BadInputLeavesNoFiles) {
    const auto dir = test::scratchDir("interchange_bad");
    auto expectError = [&](const core::HeadModel& h, Errc code) {
        auto r = exportHead(h, dir.string());
        ASSERT_FALSE(r.ok()) << code;
        EXPECT_EQ(r.error().code, code) << r.error().message;
        EXPECT_TRUE(fs::is_empty(dir)) << code;
    };
    core::HeadModel h = testHead();
    h.mesh.uvs.clear();
    expectError(h, Errc::NoUvs);
    h = testHead();
    h.texture = {};
    expectError(h, Errc::EmptyTexture);
    h = testHead();
    h.mesh.normals[4].z() = std::numeric_limits<float>::infinity();
    expectError(h, Errc::NonFinite);
    h = testHead();
    h.mesh.triangles.back()[2] = -1;
    expectError(h, Errc::BadIndex);

    auto r = exportHead(testHead(), (dir / "missing").string());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::NotWritable);
    ExportOptions opt;
    opt.formats.clear();
    EXPECT_EQ(exportHead(testHead(), dir.string(), opt).error().code, Errc::BadOption);
    EXPECT_EQ(parseFormat("fbx").error().code, Errc::BadOption);
    EXPECT_EQ(parseTextureFormat("webp").error().code, Errc::BadOption);
}

TEST(Interchange, DiskFullMidExportLeavesNoFinalFiles) {
    const auto dir = test::scratchDir("interchange_full");
    // Room for the texture and part of the models only.
    FileOps ops = systemFileOps();
    auto left = std::make_shared<long>(600000);
    ops.write = [left, real = ops.write](int fd, const void* data, std::size_t size) -> long {
        if (*left <= 0) {
            errno = ENOSPC;
            return -1;
        }
        const long w = real(fd, data, std::min<std::size_t>(size, static_cast<std::size_t>(*left)));
        if (w > 0) *left -= w;
        return w;
    };
    auto r = exportHead(testHead(), dir.string(), {}, ops);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::DiskFull) << r.error().message;
    EXPECT_TRUE(fs::is_empty(dir)) << "neither final files nor temporaries may remain";
}

// The real thing when the test may mount a file system (root in a container/VM): a 2 MiB tmpfs
// fills up during the export. Skips elsewhere; the injected-ENOSPC test above always runs.
TEST(Interchange, FullTmpfsGivesDiskFullAndNoFiles) {
    const auto dir = test::scratchDir("tmpfs");
    if (::mount("tmpfs", dir.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, "size=2m") != 0)
        GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno) << ")";
    auto r = exportHead(testHead(), dir.string());
    const bool empty = fs::is_empty(dir);
    ::umount2(dir.c_str(), MNT_DETACH);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::DiskFull) << r.error().message;
    EXPECT_TRUE(empty) << "neither final files nor temporaries may remain";
}

TEST(Interchange, ConfigSectionMapsOntoOptions) {
    config::PipelineExportConfig cfg;  // defaults: ["glb"], png side files, quality 90
    cfg.formats = {config::ExportFormat::Glb, config::ExportFormat::Obj};
    cfg.jpegQuality = 85;
    const ExportOptions opt = exportOptionsFromConfig(cfg);
    ASSERT_EQ(opt.formats.size(), 2u);
    EXPECT_EQ(opt.formats[1], Format::Obj);
    EXPECT_EQ(opt.texture.format, TextureFormat::Jpeg);
    EXPECT_EQ(opt.texture.jpegQuality, 85);
    ASSERT_TRUE(opt.sideTexture.has_value());
    EXPECT_EQ(opt.sideTexture->format, TextureFormat::Png);

    const auto dir = test::scratchDir("config_map");
    ASSERT_TRUE(exportHead(testHead(), dir.string(), opt).ok());
    // The side file is a lossless PNG while the .glb embeds JPEG.
    auto img = core::readImage((dir / "texture.png").string());
    ASSERT_TRUE(img.ok());
    EXPECT_EQ(img->data, testHead().texture.data);
    const test::Glb g = test::parseGlb(test::readBytes(dir / "head.glb"));
    EXPECT_EQ(g.json["images"][0]["mimeType"], "image/jpeg");
    EXPECT_FALSE(fs::exists(dir / "head.dae"));
    expectReimportMatches(dir / "head.obj", testHead().mesh);
}
