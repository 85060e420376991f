// The template head (painted procedurally) on every shading mode: it covers the area the CPU
// rasterizer predicts (± 5 %), its colours come from its texture, and `headbooth render` writes
// frames, a contact sheet and render.json for it.
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth_test/paths.h"
#include "render_fixture.h"
#include "test_scene.h"

using namespace headbooth;
using namespace headbooth::display;
using headbooth::pipeline::core::Image8;
namespace fs = std::filesystem;

namespace {

constexpr int kW = 320, kH = 240;

class Head : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        RendererOptions o;
        o.background = {0, 0, 0};
        gl_ = new test::Gl(test::makeGl(kW, kH, o));
        head_ = new pipeline::core::HeadModel(test::templateHead(512));
    }
    static void TearDownTestSuite() {
        delete gl_;
        delete head_;
        gl_ = nullptr;
        head_ = nullptr;
    }
    void SetUp() override {
        ASSERT_TRUE(gl_ && gl_->renderer);
        ASSERT_TRUE(head_) << "synthetic head not available";
    }
    Image8 render(Shading s, double angle) {
        gl_->renderer->setShading(s);
        EXPECT_TRUE(gl_->renderer->renderHead(test::targetOf(*gl_->surface), angle).ok());
        auto img = gl_->surface->readFrame();
        if (const char* dump = std::getenv("HEADBOOTH_DUMP_DIR"); dump && img.ok())
            (void)pipeline::core::writeImage(std::string(dump) + "/head_" +
                                                 std::string(toString(s)) + "_" +
                                                 std::to_string(int(angle)) + ".png",
                                             *img);
        return img.ok() ? std::move(*img) : Image8();
    }
    static test::Gl* gl_;
    static pipeline::core::HeadModel* head_;
};
test::Gl* Head::gl_ = nullptr;
pipeline::core::HeadModel* Head::head_ = nullptr;

bool drawn(const Image8& img, int x, int y) {
    return img.at(x, y, 0) | img.at(x, y, 1) | img.at(x, y, 2);
}

}  // namespace

TEST_F(Head, EveryModeCoversTheRasterizedArea) {
    ASSERT_TRUE(gl_->renderer->setModel(*head_).ok());
    for (double angle : {0.0, 90.0}) {
        const auto view = gl_->renderer->headView(kW, kH, angle);
        const Image8 cpu =
            pipeline::core::silhouette(pipeline::core::rasterizeView(head_->mesh, view));
        std::size_t expected = 0;
        for (auto v : cpu.data) expected += v > 0;
        ASSERT_GT(expected, std::size_t(kW * kH / 10));
        for (Shading s : {Shading::Unlit, Shading::Phong, Shading::Normalmap, Shading::Tsd}) {
            const Image8 img = render(s, angle);
            std::size_t got = 0;
            for (int y = 0; y < kH; ++y)
                for (int x = 0; x < kW; ++x) got += drawn(img, x, y);
            EXPECT_NEAR(double(got) / double(expected), 1.0, 0.05)
                << toString(s) << " at " << angle << "°";
        }
    }
}

namespace {
/// Mean |rendered − texture| over interior pixels, the texture sampled at the UV the CPU
/// rasterizer finds for each pixel (a wrongly bound or flipped texture, or a broken depth test,
/// fails it).
double unlitTextureError(const pipeline::core::HeadModel& head, const pipeline::core::View& view,
                         const Image8& img) {
    const auto buf = pipeline::core::rasterizeView(head.mesh, view);
    const Image8& tex = head.texture;
    double err = 0;
    int n = 0;
    for (int y = 2; y < kH - 2; y += 3)
        for (int x = 2; x < kW - 2; x += 3) {
            bool interior = true;
            for (int d = -2; d <= 2; ++d)
                interior &= buf.triangleAt(x + d, y) >= 0 && buf.triangleAt(x, y + d) >= 0;
            if (!interior) continue;
            const auto& t = head.mesh.triangles[buf.triangleAt(x, y)];
            const auto b = buf.baryAt(x, y);
            const Eigen::Vector2f uv = (1 - b.x() - b.y()) * head.mesh.uvs[t[0]] +
                                       b.x() * head.mesh.uvs[t[1]] + b.y() * head.mesh.uvs[t[2]];
            const int tx = std::clamp(int(uv.x() * tex.width), 0, tex.width - 1);
            const int ty = std::clamp(int((1 - uv.y()) * tex.height), 0, tex.height - 1);
            for (int k = 0; k < 3; ++k)
                err += std::abs(int(img.at(x, y, k)) - int(tex.at(tx, ty, k)));
            n += 3;
        }
    EXPECT_GT(n, 3000);
    return n ? err / n : 1e9;
}
}  // namespace

// Unlit pixels equal the texture sampled where the CPU rasterizer says each pixel lands.
TEST_F(Head, UnlitPixelsAreTheTexture) {
    ASSERT_TRUE(gl_->renderer->setModel(*head_).ok());
    const Image8 img = render(Shading::Unlit, 20);
    EXPECT_LT(unlitTextureError(*head_, gl_->renderer->headView(kW, kH, 20), img), 12.0)
        << "mean |rendered - texture|";
}

TEST_F(Head, CliWritesFramesContactSheetAndRenderJson) {
    // HEADBOOTH_CLI from CTest's environment, else the build tree's binary.
    const char* env = std::getenv("HEADBOOTH_CLI");
    const std::string cliPath =
        env ? env : (headbooth::test::binaryDir() / "bin/headbooth").string();
    if (!fs::exists(cliPath)) GTEST_SKIP() << cliPath << " not built";
    const char* cli = cliPath.c_str();
    const fs::path dir =
        fs::temp_directory_path() / ("headbooth-render-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    ASSERT_TRUE(pipeline::exporter::writeGlb((dir / "head.glb").string(), *head_).ok());
    const std::string cmd = std::string(cli) + " render --model " + (dir / "head.glb").string() +
                            " --out " + (dir / "out").string() +
                            " --frames 4 --size 320x240 --shading tsd --contact-sheet > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    for (const char* f : {"frame_000.png", "frame_003.png", "contact_sheet.png", "render.json"})
        EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
    std::ifstream in(dir / "out" / "render.json");
    const auto j = nlohmann::json::parse(in);
    EXPECT_EQ(j["format"], "headbooth-render/1");
    EXPECT_EQ(j["frames"].size(), 4u);
    EXPECT_GT(j["fps"].get<double>(), 0.0);
    auto sheet = pipeline::core::readImage((dir / "out" / "contact_sheet.png").string());
    ASSERT_TRUE(sheet.ok());
    EXPECT_EQ(sheet->width, 4 * 160);
    EXPECT_EQ(sheet->height, 2 * 120);
    const std::string bad = std::string(cli) + " render --model " + (dir / "missing.glb").string() +
                            " --out " + (dir / "x").string() + " 2> /dev/null";
    EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
    fs::remove_all(dir);
}

// Without anti-aliasing (antialias = off) the renderer draws straight into the surface's
// framebuffer (its own depth buffer, no copy): same silhouette, same texture, depth test intact,
// tsd lit. Its own suite and context, created and destroyed here, after the shared fixture's
// tests.
TEST(HeadDirect, WithoutMsaaDrawsIntoTheSurfaceCorrectly) {
    RendererOptions o;
    o.background = {0, 0, 0};
    o.antialias = Antialias::Off;
    test::Gl gl = test::makeGl(kW, kH, o);
    ASSERT_TRUE(gl.renderer);
    ASSERT_EQ(gl.renderer->msaaSamples(), 0);
    ASSERT_EQ(gl.renderer->antialias(), Antialias::Off);
    const pipeline::core::HeadModel head = test::templateHead(512);
    ASSERT_TRUE(gl.renderer->setModel(head).ok());
    auto frame = [&](Shading s, double angle) {
        gl.renderer->setShading(s);
        EXPECT_TRUE(gl.renderer->renderHead(test::targetOf(*gl.surface), angle).ok());
        auto img = gl.surface->readFrame();
        EXPECT_TRUE(img.ok());
        return img.ok() ? std::move(*img) : Image8();
    };
    EXPECT_LT(unlitTextureError(head, gl.renderer->headView(kW, kH, 20), frame(Shading::Unlit, 20)),
              12.0);
    for (double angle : {0.0, 90.0}) {
        const Image8 cpu = pipeline::core::silhouette(
            pipeline::core::rasterizeView(head.mesh, gl.renderer->headView(kW, kH, angle)));
        const Image8 img = frame(Shading::Tsd, angle);
        std::size_t expected = 0, got = 0, both = 0;
        double red = 0;
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x) {
                const bool a = cpu.at(x, y) > 0, b = drawn(img, x, y);
                expected += a;
                got += b;
                both += a && b;
                if (a && b) red += img.at(x, y, 0);
            }
        ASSERT_GT(expected, std::size_t(kW * kH / 10));
        EXPECT_NEAR(double(got) / double(expected), 1.0, 0.02) << angle << "°";
        EXPECT_GT(double(both) / double(expected), 0.98) << angle << "°";
        EXPECT_GT(red / double(both), 80.0) << "tsd lit, not black, at " << angle << "°";
    }
}
