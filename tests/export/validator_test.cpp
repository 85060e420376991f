// The Khronos glTF-Validator reports 0 errors and 0 warnings.
#include <gtest/gtest.h>

#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/model/head_template.h"
#include "synthetic_head.h"
#include "test_util.h"

using namespace headbooth;
using namespace headbooth::pipeline;
using namespace headbooth::pipeline::exporter;
namespace fs = std::filesystem;

namespace {

void expectValid(const std::string& path) {
    const std::string validator = (test::sourceDir() / "tools/gltf-validate.mjs").string();
    ASSERT_TRUE(fs::exists(test::sourceDir() / "tools/node_modules/gltf-validator"))
        << "gltf-validator missing: run scripts/install-deps (npm ci in tools/)";
    const auto res = test::run("node '" + validator + "' --strict '" + path + "'");
    EXPECT_EQ(res.status, 0) << res.output;
    const auto report = nlohmann::json::parse(res.output, nullptr, false);
    ASSERT_FALSE(report.is_discarded()) << res.output;
    EXPECT_EQ(report["issues"]["numErrors"], 0) << res.output;
    EXPECT_EQ(report["issues"]["numWarnings"], 0) << res.output;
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

}  // namespace

TEST(GlbValidator, TemplateHeadWithTexturesIsClean) {
    const auto dir = test::scratchDir("validator_template");
    core::HeadModel head;
    head.name = "session_2026-12-12_0001";
    head.mesh = model::builtinTemplate().mesh;
    head.mesh.vertexAttributes.clear();
    head.texture = test::syntheticTexture(1024);
    head.normalMap = test::syntheticNormalMap(1024);
    GlbOptions opt;
    opt.sessionId = head.name;
    const auto path = (dir / "head.glb").string();
    ASSERT_TRUE(writeGlb(path, head, opt).ok());
    expectValid(path);
}

TEST(GlbValidator, SyntheticHeadJpegAndPngWithEyesAreClean) {
    const auto dir = test::scratchDir("validator");
    const core::HeadModel plain = test::syntheticHead(512);
    const core::HeadModel eyes = withEyes(plain);
    struct Case {
        const char* name;
        const core::HeadModel* head;
        TextureFormat format;
    };
    for (const Case& c : {Case{"head_jpeg.glb", &plain, TextureFormat::Jpeg},
                          Case{"head_png_eyes.glb", &eyes, TextureFormat::Png}}) {
        const auto path = (dir / c.name).string();
        GlbOptions opt;
        opt.baseColor.format = c.format;
        opt.normalMap.format = c.format;
        opt.sessionId = "validator-test";
        ASSERT_TRUE(writeGlb(path, *c.head, opt).ok());
        expectValid(path);
    }
}
