#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "headbooth/config/version.h"
#include "headbooth/pipeline/export/gltf.h"
#include "synthetic_head.h"
#include "test_util.h"

using namespace headbooth;
using namespace headbooth::pipeline;
using namespace headbooth::pipeline::exporter;
namespace fs = std::filesystem;

namespace {

const core::HeadModel& testHead() {
    static const core::HeadModel head = test::syntheticHead(512);
    return head;
}

core::HeadModel withEyes(core::HeadModel head) {
    for (float side : {-1.0f, 1.0f}) {
        core::Mesh eye = test::syntheticHeadMesh(16, 8);
        for (auto& p : eye.positions)
            p = (p - core::Vec3f(0, 20, 0)) * 0.12f + core::Vec3f(side * 32, 45, 80);
        eye.recomputeNormals();
        head.eyes.push_back(eye);
        head.eyeTextures.push_back(test::syntheticTexture(64));
    }
    return head;
}

double meanAbsDiff(const core::Image8& a, const core::Image8& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i)
        sum += std::abs(int(a.data[i]) - int(b.data[i]));
    return sum / a.data.size();
}

}  // namespace

TEST(Glb, RoundTripRestoresMeshAndTextures) {
    const auto dir = test::scratchDir("roundtrip");
    const auto path = (dir / "head.glb").string();
    const core::HeadModel& head = testHead();
    ASSERT_GE(head.mesh.triangleCount(), 32000u);
    GlbOptions opt;
    opt.normalMap.format = TextureFormat::Png;
    auto w = writeGlb(path, head, opt);
    ASSERT_TRUE(w.ok()) << w.error().message;

    auto r = readGlb(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const core::HeadModel& back = r.value();
    EXPECT_EQ(back.name, head.name);
    ASSERT_EQ(back.mesh.vertexCount(), head.mesh.vertexCount());
    ASSERT_EQ(back.mesh.triangleCount(), head.mesh.triangleCount());
    for (std::size_t i = 0; i < head.mesh.vertexCount(); ++i) {
        ASSERT_LT((back.mesh.positions[i] - head.mesh.positions[i]).norm(), 1e-4f) << i;
        ASSERT_LT((back.mesh.normals[i] - head.mesh.normals[i]).norm(), 1e-5f) << i;
        ASSERT_LT((back.mesh.uvs[i] - head.mesh.uvs[i]).norm(), 1e-6f) << i;
    }
    for (std::size_t f = 0; f < head.mesh.triangleCount(); ++f)
        ASSERT_EQ(back.mesh.triangles[f], head.mesh.triangles[f]) << f;
    ASSERT_EQ(back.texture.width, head.texture.width);
    ASSERT_EQ(back.texture.height, head.texture.height);
    EXPECT_LT(meanAbsDiff(back.texture, head.texture), 3.0);  // JPEG q90
    ASSERT_EQ(back.normalMap.width, head.normalMap.width);
    EXPECT_EQ(back.normalMap.data, head.normalMap.data);  // PNG: lossless
    EXPECT_TRUE(back.eyes.empty());
}

TEST(Glb, FileFollowsGltfConventions) {
    const auto dir = test::scratchDir("conventions");
    const auto path = (dir / "head.glb").string();
    GlbOptions opt;
    opt.sessionId = "2026-12-12T10-00-00_0007";
    ASSERT_TRUE(writeGlb(path, testHead(), opt).ok());
    const test::Glb g = test::parseGlb(test::readBytes(path));
    ASSERT_FALSE(g.json.is_null());
    const auto& j = g.json;

    EXPECT_EQ(j["asset"]["version"], "2.0");
    EXPECT_NE(j["asset"]["generator"].get<std::string>().find(versionString()), std::string::npos);
    EXPECT_EQ(j["asset"]["extras"]["session_id"], opt.sessionId);
    EXPECT_EQ(j["asset"]["extras"]["pipeline_version"], versionString());

    ASSERT_EQ(j["nodes"].size(), 1u);
    const auto& node = j["nodes"][0];
    EXPECT_EQ(node["name"], "session_test");
    EXPECT_EQ(node["extras"]["session_id"], opt.sessionId);
    for (const char* key : {"matrix", "translation", "rotation", "scale"})
        EXPECT_FALSE(node.contains(key)) << key << ": node transforms must be identity";

    const auto& mat = j["materials"][0];
    EXPECT_EQ(mat["pbrMetallicRoughness"]["metallicFactor"].get<double>(), 0.0);
    EXPECT_NEAR(mat["pbrMetallicRoughness"]["roughnessFactor"].get<double>(), 0.6, 1e-6);
    EXPECT_TRUE(mat["pbrMetallicRoughness"].contains("baseColorTexture"));
    EXPECT_TRUE(mat.contains("normalTexture"));
    ASSERT_EQ(j["images"].size(), 2u);
    EXPECT_EQ(j["images"][0]["mimeType"], "image/jpeg");
    EXPECT_EQ(j["images"][1]["mimeType"], "image/jpeg");
    for (const auto& img : j["images"])
        EXPECT_FALSE(img.contains("uri")) << "textures are embedded";

    const auto& attrs = j["meshes"][0]["primitives"][0]["attributes"];
    const int pos = attrs["POSITION"], uv = attrs["TEXCOORD_0"];
    ASSERT_TRUE(attrs.contains("TANGENT"));
    const auto& mesh = testHead().mesh;
    const auto b = core::bounds(mesh);
    // Metres, +Y up, face (+Z in the head frame) towards +Z: the file holds head frame × 0.001.
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(j["accessors"][pos]["max"][c].get<double>(), b.max[c] * 0.001, 1e-7);
        EXPECT_NEAR(j["accessors"][pos]["min"][c].get<double>(), b.min[c] * 0.001, 1e-7);
    }
    for (std::size_t i : {std::size_t(0), mesh.vertexCount() / 3, mesh.vertexCount() - 1}) {
        EXPECT_NEAR(g.floatAt(pos, i, 2), mesh.positions[i].z() * 0.001f, 1e-7);
        EXPECT_FLOAT_EQ(g.floatAt(uv, i, 0), mesh.uvs[i].x());
        EXPECT_FLOAT_EQ(g.floatAt(uv, i, 1), 1.0f - mesh.uvs[i].y())
            << "glTF UV origin is top-left";
    }
    // Tangents point along +u: at the face centre (u 0.5, front) +u is +X of the head frame.
    const int tan = attrs["TANGENT"];
    std::size_t face = 0;  // the vertex at UV (0.5, 0.5): the front of the synthetic head
    for (std::size_t i = 0; i < mesh.vertexCount(); ++i)
        if ((mesh.uvs[i] - core::Vec2f(0.5f, 0.5f)).norm() <
            (mesh.uvs[face] - core::Vec2f(0.5f, 0.5f)).norm())
            face = i;
    ASSERT_NEAR(mesh.uvs[face].x(), 0.5f, 1e-6);
    ASSERT_GT(mesh.positions[face].z(), 90.0f);
    EXPECT_GT(g.floatAt(tan, face, 0), 0.99f);
    EXPECT_EQ(g.floatAt(tan, face, 3), 1.0f);
}

TEST(Glb, EyesAreSeparateNodesAndReadBack) {
    const auto dir = test::scratchDir("eyes");
    const auto path = (dir / "head.glb").string();
    const core::HeadModel head = withEyes(testHead());
    ASSERT_TRUE(writeGlb(path, head).ok());
    const test::Glb g = test::parseGlb(test::readBytes(path));
    ASSERT_EQ(g.json["nodes"].size(), 3u);
    EXPECT_EQ(g.json["nodes"][1]["name"], "session_test_eye_right");  // -X: subject's right
    EXPECT_EQ(g.json["nodes"][2]["name"], "session_test_eye_left");
    auto r = readGlb(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->mesh.vertexCount(), head.mesh.vertexCount());
    ASSERT_EQ(r->eyes.size(), 2u);
    EXPECT_EQ(r->eyes[1].vertexCount(), head.eyes[1].vertexCount());
    EXPECT_NEAR((r->eyes[1].positions[5] - head.eyes[1].positions[5]).norm(), 0, 1e-4);
    EXPECT_EQ(r->eyeTextures[0].width, 64);
}

TEST(Glb, BareMeshWithoutTexturesIsValid) {
    const auto dir = test::scratchDir("bare");
    const auto path = (dir / "mesh.glb").string();
    core::Mesh m = testHead().mesh;
    m.uvs.clear();
    m.normals.clear();
    ASSERT_TRUE(writeGlb(path, m).ok());
    auto r = readGlb(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_TRUE(r->mesh.uvs.empty());
    EXPECT_TRUE(r->texture.empty());
    EXPECT_EQ(r->mesh.normals.size(), m.vertexCount());
}

TEST(Glb, BadMeshesGetTypedErrorsAndNoFile) {
    const auto dir = test::scratchDir("badmesh");
    const auto path = (dir / "head.glb").string();
    auto expectError = [&](const core::HeadModel& h, Errc code) {
        auto r = writeGlb(path, h);
        ASSERT_FALSE(r.ok()) << code;
        EXPECT_EQ(r.error().code, code) << r.error().message;
        EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
        EXPECT_FALSE(fs::exists(path));
        EXPECT_TRUE(fs::is_empty(dir)) << "temporary left behind";
    };
    core::HeadModel h = testHead();
    h.mesh.positions[10].x() = std::numeric_limits<float>::quiet_NaN();
    expectError(h, Errc::NonFinite);
    h = testHead();
    h.mesh.triangles[3][1] = static_cast<int>(h.mesh.vertexCount());
    expectError(h, Errc::BadIndex);
    h = testHead();
    h.mesh.uvs.clear();
    expectError(h, Errc::NoUvs);
    h = testHead();
    h.texture.channels = 4;  // data size no longer matches
    expectError(h, Errc::BadTexture);
    h = testHead();
    h.texture.data.clear();  // claims 512x512 but has no pixels: an empty texture
    expectError(h, Errc::EmptyTexture);
    h = testHead();
    h.normalMap.width = 7;  // buffer no longer matches the size
    expectError(h, Errc::BadTexture);
    h = core::HeadModel{};
    expectError(h, Errc::EmptyMesh);
    GlbOptions opt;
    opt.baseColor.jpegQuality = 0;
    auto r = writeGlb(path, testHead(), opt);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::BadOption);
}

TEST(Glb, ReaderRejectsCorruptFiles) {
    const auto dir = test::scratchDir("corrupt");
    EXPECT_EQ(readGlb((dir / "missing.glb").string()).error().code, Errc::NotFound);
    auto bytes = encodeGlb(testHead());
    ASSERT_TRUE(bytes.ok());
    // Truncated: the BIN chunk is cut.
    auto r = decodeGlb(bytes->data(), bytes->size() / 2, "half.glb");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::CorruptGlb) << r.error().message;
    // Garbage.
    std::vector<std::uint8_t> junk(1000, 0x5a);
    EXPECT_EQ(decodeGlb(junk.data(), junk.size(), "junk.glb").error().code, Errc::CorruptGlb);
    // Re-encode the JSON with a huge accessor count (overflow bait); the reader must refuse it.
    {
        test::Glb g0 = test::parseGlb(*bytes);
        g0.json["accessors"][0]["count"] = 4611686018427387904ULL;  // 2^62
        std::string js = g0.json.dump();
        while (js.size() % 4) js += ' ';
        std::vector<std::uint8_t> glb(12);
        auto put32 = [&](std::vector<std::uint8_t>& v, std::uint32_t x) {
            for (int k = 0; k < 4; ++k) v.push_back(static_cast<std::uint8_t>(x >> (8 * k)));
        };
        std::memcpy(glb.data(), "glTF", 4);
        glb[4] = 2;
        put32(glb, static_cast<std::uint32_t>(js.size()));
        put32(glb, 0x4E4F534A);
        glb.insert(glb.end(), js.begin(), js.end());
        put32(glb, static_cast<std::uint32_t>(g0.bin.size()));
        put32(glb, 0x004E4942);
        glb.insert(glb.end(), g0.bin.begin(), g0.bin.end());
        const auto total = static_cast<std::uint32_t>(glb.size());
        std::memcpy(glb.data() + 8, &total, 4);
        auto huge = decodeGlb(glb.data(), glb.size(), "huge.glb");
        ASSERT_FALSE(huge.ok());
        EXPECT_EQ(huge.error().code, Errc::CorruptGlb) << huge.error().message;
    }
    // An index pointing past the vertices: patch the first index in the BIN chunk.
    test::Glb g = test::parseGlb(*bytes);
    const int idxAcc = g.json["meshes"][0]["primitives"][0]["indices"];
    const int view = g.json["accessors"][idxAcc]["bufferView"];
    const std::size_t jsonLen =
        bytes->at(12) | (bytes->at(13) << 8) | (bytes->at(14) << 16) | (bytes->at(15) << 24);
    const std::size_t at = 20 + jsonLen + 8 + g.json["bufferViews"][view].value("byteOffset", 0);
    const std::uint32_t bad = 0x7fffffff;
    std::memcpy(bytes->data() + at, &bad, 4);
    r = decodeGlb(bytes->data(), bytes->size(), "badindex.glb");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::CorruptGlb);
    EXPECT_NE(r.error().message.find("out of range"), std::string::npos) << r.error().message;
}

TEST(Glb, DefaultNormalMapIsFullChromaJpeg) {
    const core::HeadModel& head = testHead();
    auto bytes = encodeGlb(head);
    ASSERT_TRUE(bytes.ok()) << bytes.error().message;
    const test::Glb g = test::parseGlb(*bytes);
    const int tex = g.json["materials"][0]["normalTexture"]["index"];
    const int img = g.json["textures"][tex]["source"];
    ASSERT_EQ(g.json["images"][img]["mimeType"], "image/jpeg");
    const auto& view = g.json["bufferViews"][g.json["images"][img]["bufferView"].get<int>()];
    const std::uint8_t* jpg = g.bin.data() + view.value("byteOffset", 0);
    const std::size_t len = view["byteLength"];
    // Find the SOF0 header and check every component is sampled 1×1 (4:4:4).
    std::size_t at = 2;
    bool found = false;
    while (at + 4 < len && jpg[at] == 0xFF) {
        const int marker = jpg[at + 1];
        const std::size_t seg = (jpg[at + 2] << 8) | jpg[at + 3];
        if (marker == 0xC0) {
            const int comps = jpg[at + 9];
            ASSERT_EQ(comps, 3);
            for (int c = 0; c < comps; ++c)
                EXPECT_EQ(jpg[at + 11 + 3 * c], 0x11) << "component " << c;
            found = true;
            break;
        }
        at += 2 + seg;
    }
    EXPECT_TRUE(found) << "no baseline SOF0 marker";
    auto back = decodeGlb(bytes->data(), bytes->size(), "mem.glb");
    ASSERT_TRUE(back.ok());
    EXPECT_LT(meanAbsDiff(back->normalMap, head.normalMap), 1.5);
    EXPECT_LT(meanAbsDiff(back->texture, head.texture), 3.0);
}
