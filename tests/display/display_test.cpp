// Render tests on Mesa llvmpipe (headless EGL): coverage against an analytic sphere and the CPU
// rasterizer, texture binding and UV orientation, tsd vs phong, turntable rotation, goldens,
// kms behaviour without a DRM device.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>

#include "gl_util.h"
#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth_test/paths.h"
#include "render_fixture.h"
#include "test_scene.h"

using namespace headbooth;
using namespace headbooth::display;
using headbooth::pipeline::core::Image8;
namespace fs = std::filesystem;

namespace {

constexpr int kW = 320, kH = 240;

RendererOptions testOptions(Shading s) {
    RendererOptions o;
    o.shading = s;
    o.turntable.tiltDegrees = 0;
    o.turntable.fill = 0.7;
    o.background = {0, 0, 0};
    o.antialias = Antialias::Msaa;  // the goldens sphere_<mode>.png are 4x MSAA
    return o;
}

bool isBackground(const Image8& img, int x, int y) {
    return img.at(x, y, 0) == 0 && img.at(x, y, 1) == 0 && img.at(x, y, 2) == 0;
}

std::size_t coverage(const Image8& img) {
    std::size_t n = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) n += !isBackground(img, x, y);
    return n;
}

Image8 render(test::Gl& gl, Shading s, double angle) {
    gl.renderer->setShading(s);
    auto r = gl.renderer->renderHead(test::targetOf(*gl.surface), angle);
    EXPECT_TRUE(r.ok()) << r.error().message;
    auto img = gl.surface->readFrame();
    EXPECT_TRUE(img.ok());
    // HEADBOOTH_DUMP_DIR=DIR keeps every rendered frame for looking at (docs/display.md).
    if (const char* dump = std::getenv("HEADBOOTH_DUMP_DIR"); dump && img.ok()) {
        static int counter = 0;
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        const std::string name = std::string(dump) + "/" + info->name() + "_" +
                                 std::to_string(counter++) + "_" + std::string(toString(s)) +
                                 ".png";
        (void)pipeline::core::writeImage(name, *img);
    }
    return img.ok() ? std::move(*img) : Image8();
}

/// Mean colour over a small window.
Eigen::Vector3f meanAt(const Image8& img, int cx, int cy, int r = 3) {
    Eigen::Vector3f m = Eigen::Vector3f::Zero();
    int n = 0;
    for (int y = cy - r; y <= cy + r; ++y)
        for (int x = cx - r; x <= cx + r; ++x, ++n)
            for (int k = 0; k < 3; ++k) m[k] += img.at(x, y, k);
    return m / float(n);
}

class Render : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        gl_ = new test::Gl(test::makeGl(kW, kH, testOptions(Shading::Phong)));
    }
    static void TearDownTestSuite() {
        delete gl_;
        gl_ = nullptr;
    }
    void SetUp() override { ASSERT_TRUE(gl_ && gl_->renderer) << "no headless GL"; }
    static test::Gl* gl_;
};
test::Gl* Render::gl_ = nullptr;

}  // namespace

TEST(Surface, HeadlessRunsOnMesa) {
    auto gl = test::makeGl(64, 48);
    ASSERT_TRUE(gl.surface);
    EXPECT_EQ(gl.surface->width(), 64);
    EXPECT_EQ(gl.surface->height(), 48);
    EXPECT_FALSE(gl.surface->glRenderer().empty());
    auto frame = gl.surface->readFrame();
    ASSERT_TRUE(frame.ok());
    EXPECT_EQ(frame->width, 64);
    EXPECT_EQ(frame->channels, 3);
}

TEST(Surface, UnknownNameAndBadSizeAreClearErrors) {
    auto s = createSurface("x11-please", {});
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, Errc::UnknownSurface);
    EXPECT_NE(s.error().message.find("headless"), std::string::npos);
    SurfaceOptions o;
    o.width = 0;
    auto b = createSurface("headless", o);
    ASSERT_FALSE(b.ok());
    EXPECT_EQ(b.error().code, Errc::BadSize);
}

// Exercises the kms surface against whatever DRM device exists; skipped when there is none
// (this container), after checking that the failure is the clear "no DRM device" one.
TEST(Surface, KmsOnRealDeviceOrClearError) {
    bool anyCard = false;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/dev/dri", ec))
        anyCard |= e.path().filename().string().rfind("card", 0) == 0;
    auto s = createSurface("kms", {});
#ifndef HEADBOOTH_WITH_KMS
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, Errc::NotBuilt);
    GTEST_SKIP() << "built without HEADBOOTH_WITH_KMS";
#endif
    if (!anyCard) {
        ASSERT_FALSE(s.ok());
        EXPECT_EQ(s.error().code, Errc::NoDevice);
        EXPECT_NE(s.error().message.find("no DRM device"), std::string::npos) << s.error().message;
        GTEST_SKIP() << "no DRM device: " << s.error().message;
    }
    if (!s.ok() && (s.error().code == Errc::NoDisplay || s.error().code == Errc::DrmError))
        GTEST_SKIP() << s.error().code << ": " << s.error().message;
    ASSERT_TRUE(s.ok()) << s.error().code << ": " << s.error().message;
    auto r = Renderer::create({});
    ASSERT_TRUE(r.ok()) << r.error().message;
    for (int i = 0; i < 3; ++i) {
        Screen sc;
        sc.kind = ScreenKind::Countdown;
        sc.countdown = 3 - i;
        ASSERT_TRUE((*r)->renderScreen(test::targetOf(**s), sc, 0).ok());
        auto p = (*s)->present();
        ASSERT_TRUE(p.ok()) << p.error().message;
    }
}

TEST(Shading, NamesRoundTripAndBadNameIsAnError) {
    for (Shading s : {Shading::Unlit, Shading::Phong, Shading::Normalmap, Shading::Tsd})
        EXPECT_EQ(*parseShading(toString(s)), s);
    auto bad = parseShading("raytraced");
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("raytraced"), std::string::npos);
}

TEST(ShaderBuild, CompileErrorCarriesTheInfoLog) {
    auto gl = test::makeGl(8, 8);
    ASSERT_TRUE(gl.surface);
    auto p =
        detail::buildProgram("broken", "#version 300 es\nvoid main() { gl_Position = vec4(0.0); }",
                             "#version 300 es\nprecision highp float;\nout vec4 o;\n"
                             "void main() { o = undefinedThing; }");
    ASSERT_FALSE(p.ok());
    EXPECT_EQ(p.error().code, Errc::ShaderError);
    EXPECT_NE(p.error().message.find("broken"), std::string::npos);
    EXPECT_NE(p.error().message.find("undefinedThing"), std::string::npos) << p.error().message;
}

TEST_F(Render, NoModelIsAnError) {
    gl_->renderer->clearModel();
    auto r = gl_->renderer->renderHead(test::targetOf(*gl_->surface), 0);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::ModelMissing);
}

TEST_F(Render, ModelWithoutUvsIsRejected) {
    auto m = test::sphereModel(test::quadrantTexture(64));
    m.mesh.uvs.clear();
    auto r = gl_->renderer->setModel(m);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::BadModel);
    EXPECT_NE(r.error().message.find("UV"), std::string::npos);
}

// Every shading mode covers the sphere's analytic silhouette: a sphere of radius r at distance d
// is seen under the half-angle asin(r/d), a circle of radius f·r/sqrt(d² − r²) pixels.
TEST_F(Render, EveryModeCoversTheAnalyticSphereArea) {
    ASSERT_TRUE(gl_->renderer->setModel(test::sphereModel(test::skinTexture(256))).ok());
    const auto v = gl_->renderer->headView(kW, kH, 0);
    const double d = v.t.z(), r = 100.0;
    const double rho = v.fy * r / std::sqrt(d * d - r * r);
    const double expected = 3.14159265358979 * rho * rho;
    for (Shading s : {Shading::Unlit, Shading::Phong, Shading::Normalmap, Shading::Tsd}) {
        const Image8 img = render(*gl_, s, 0);
        const double got = double(coverage(img));
        EXPECT_NEAR(got / expected, 1.0, 0.05) << toString(s) << ": " << got << " vs " << expected;
    }
}

// Same camera on the CPU rasterizer (core/rasterizer.h): the GL silhouette matches it.
TEST_F(Render, SilhouetteMatchesTheCpuRasterizer) {
    const auto model = test::sphereModel(test::skinTexture(256));
    ASSERT_TRUE(gl_->renderer->setModel(model).ok());
    for (double angle : {0.0, 40.0}) {
        const auto view = gl_->renderer->headView(kW, kH, angle);
        const auto buffer = pipeline::core::rasterizeView(model.mesh, view);
        const Image8 cpu = pipeline::core::silhouette(buffer);
        const Image8 img = render(*gl_, Shading::Phong, angle);
        std::size_t both = 0, either = 0;
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x) {
                const bool a = cpu.at(x, y) > 0, b = !isBackground(img, x, y);
                both += a && b;
                either += a || b;
            }
        ASSERT_GT(either, 0u);
        EXPECT_GT(double(both) / double(either), 0.98) << "angle " << angle;
    }
}

// Colours come from the texture, in the right place: top of the atlas (v > 0.5) at the top of
// the head, u > 0.5 (+X, the subject's left) on the right of the image. Fails if the texture is
// not bound or the rows are uploaded the wrong way up.
TEST_F(Render, UnlitColoursMatchTheTextureAndItsOrientation) {
    ASSERT_TRUE(gl_->renderer->setModel(test::sphereModel(test::quadrantTexture(256))).ok());
    const Image8 img = render(*gl_, Shading::Unlit, 0);
    const int cx = kW / 2, cy = kH / 2, o = 30;
    const Eigen::Vector3f tl = meanAt(img, cx - o, cy - o), tr = meanAt(img, cx + o, cy - o);
    const Eigen::Vector3f bl = meanAt(img, cx - o, cy + o), br = meanAt(img, cx + o, cy + o);
    EXPECT_LT((tl - Eigen::Vector3f(200, 40, 40)).norm(), 12) << tl.transpose();
    EXPECT_LT((tr - Eigen::Vector3f(40, 190, 60)).norm(), 12) << tr.transpose();
    EXPECT_LT((bl - Eigen::Vector3f(50, 70, 210)).norm(), 12) << bl.transpose();
    EXPECT_LT((br - Eigen::Vector3f(220, 200, 40)).norm(), 12) << br.transpose();
}

TEST_F(Render, LitModesKeepTheTextureHue) {
    ASSERT_TRUE(
        gl_->renderer
            ->setModel(test::sphereModel(test::quadrantTexture(256), test::flatNormalMap(256)))
            .ok());
    for (Shading s : {Shading::Phong, Shading::Normalmap, Shading::Tsd}) {
        const Image8 img = render(*gl_, s, 0);
        const Eigen::Vector3f tl = meanAt(img, kW / 2 - 30, kH / 2 - 30);
        const Eigen::Vector3f br = meanAt(img, kW / 2 + 30, kH / 2 + 30);
        EXPECT_GT(tl[0], 1.8f * tl[1]) << toString(s) << " red quadrant " << tl.transpose();
        EXPECT_GT(br[1], 1.8f * br[2]) << toString(s) << " yellow quadrant " << br.transpose();
        EXPECT_GT(tl[0], 60) << toString(s) << " lit, not black";
    }
}

// tsd blurs the irradiance with red widest: against phong (same lights, flat normal map) the
// difference is largest in red and smooth (no edges of its own).
TEST_F(Render, TsdDiffersFromPhongMostlyInRedAndSmoothly) {
    ASSERT_TRUE(
        gl_->renderer->setModel(test::sphereModel(test::skinTexture(256), test::flatNormalMap(256)))
            .ok());
    const Image8 p = render(*gl_, Shading::Phong, 0);
    const Image8 t = render(*gl_, Shading::Tsd, 0);
    Eigen::Vector3d diff = Eigen::Vector3d::Zero();
    std::vector<double> laplacians;
    std::size_t n = 0;
    for (int y = 2; y < kH - 2; ++y)
        for (int x = 2; x < kW - 2; ++x) {
            bool inside = true;
            for (int dy = -2; dy <= 2; ++dy)
                for (int dx = -2; dx <= 2; ++dx) inside &= !isBackground(p, x + dx, y + dy);
            if (!inside) continue;
            ++n;
            for (int k = 0; k < 3; ++k)
                diff[k] += std::abs(int(t.at(x, y, k)) - int(p.at(x, y, k)));
            auto dr = [&](int xx, int yy) { return double(t.at(xx, yy, 0)) - p.at(xx, yy, 0); };
            const double lap =
                std::abs(dr(x - 2, y) + dr(x + 2, y) + dr(x, y - 2) + dr(x, y + 2) - 4 * dr(x, y));
            laplacians.push_back(lap);
        }
    ASSERT_GT(n, 1000u);
    diff /= double(n);
    EXPECT_GT(diff[0], 1.3 * diff[1]) << diff.transpose();
    EXPECT_GT(diff[1], diff[2]) << diff.transpose();
    // Smooth: the red difference has no edges of its own — its Laplacian stays at the level of
    // 8-bit rounding nearly everywhere.
    std::sort(laplacians.begin(), laplacians.end());
    const double p99 = laplacians[laplacians.size() * 99 / 100];
    double meanLap = 0;
    for (double l : laplacians) meanLap += l;
    meanLap /= double(laplacians.size());
    std::cout << "mean |tsd - phong| per channel " << diff.transpose() << "; |laplacian| mean "
              << meanLap << ", p99 " << p99 << "\n";
    EXPECT_GT(diff[0], 0.1) << "tsd should change red visibly";
    EXPECT_LT(p99, 6.0) << "difference must be smooth";
    EXPECT_LT(meanLap, 1.5) << "difference must be smooth";
}

// With a bumpy normal map, tsd softens the bumps' shading — red the most.
TEST_F(Render, TsdSoftensNormalMapDetailRedMost) {
    ASSERT_TRUE(gl_->renderer
                    ->setModel(test::sphereModel(test::skinTexture(256), test::bumpyNormalMap(256)))
                    .ok());
    const Image8 nm = render(*gl_, Shading::Normalmap, 0);
    const Image8 t = render(*gl_, Shading::Tsd, 0);
    auto detail = [&](const Image8& img, int k) {
        double e = 0;
        for (int y = kH / 2 - 40; y < kH / 2 + 40; ++y)
            for (int x = kW / 2 - 40; x < kW / 2 + 40; ++x)
                e += std::abs(double(img.at(x + 1, y, k)) - img.at(x, y, k));
        return e;
    };
    const double redRatio = detail(t, 0) / detail(nm, 0);
    const double blueRatio = detail(t, 2) / detail(nm, 2);
    EXPECT_LT(redRatio, 0.7) << "red bumps not softened";
    EXPECT_LT(redRatio, blueRatio) << redRatio << " vs " << blueRatio;
}

// tsd keeps its UV-space irradiance while the head turns less than reuseDegrees (1.5° default):
// a 1° step reuses the atlas (close to, but not exactly, a fresh one), a 30° step recomputes it
// (the same pixels whatever was rendered before).
TEST_F(Render, TsdReusesItsAtlasOnlyForSmallTurns) {
    ASSERT_TRUE(gl_->renderer
                    ->setModel(test::sphereModel(test::skinTexture(256), test::bumpyNormalMap(256)))
                    .ok());
    render(*gl_, Shading::Tsd, 0);
    const Image8 reused = render(*gl_, Shading::Tsd, 1);  // lit as at 0°
    render(*gl_, Shading::Tsd, 30);
    const Image8 fresh = render(*gl_, Shading::Tsd, 1);  // 29° away: recomputed at 1°
    double sum = 0;
    int maxDiff = 0;
    for (std::size_t i = 0; i < fresh.data.size(); ++i) {
        const int d = std::abs(int(fresh.data[i]) - int(reused.data[i]));
        sum += d;
        maxDiff = std::max(maxDiff, d);
    }
    EXPECT_GT(maxDiff, 0) << "a 1° turn should have reused the 0° atlas";
    EXPECT_LT(sum / double(fresh.data.size()), 0.5) << "1° of lighting lag must be invisible";

    render(*gl_, Shading::Tsd, 0);
    const Image8 a = render(*gl_, Shading::Tsd, 30);
    render(*gl_, Shading::Tsd, 60);
    const Image8 b = render(*gl_, Shading::Tsd, 30);
    EXPECT_EQ(a.data, b.data) << "large turns must recompute the atlas";
}

// Successive turntable frames rotate: the red quadrant (u < 0.5, the subject's right) moves
// right (towards +X on screen) as the face turns towards +X, and shrinks as it turns away.
TEST_F(Render, SuccessiveFramesRotate) {
    ASSERT_TRUE(gl_->renderer->setModel(test::sphereModel(test::quadrantTexture(256))).ok());
    double lastX = -1;
    for (double angle : {-30.0, 0.0, 30.0}) {
        const Image8 img = render(*gl_, Shading::Unlit, angle);
        double sx = 0, n = 0;
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x)
                if (img.at(x, y, 0) > 150 && img.at(x, y, 1) < 80) {
                    sx += x;
                    n += 1;
                }
        ASSERT_GT(n, 50) << "angle " << angle;
        const double mx = sx / n;
        if (lastX >= 0) {
            EXPECT_GT(mx, lastX + 5) << "angle " << angle;
        }
        lastX = mx;
    }
    EXPECT_NEAR(gl_->renderer->angleAt(2.0), 60.0, 1e-9);  // 30°/s default
}

// Golden images, one per mode; regenerate deliberately with HEADBOOTH_UPDATE_GOLDENS=1.
TEST_F(Render, MatchesGoldens) {
    ASSERT_TRUE(
        gl_->renderer
            ->setModel(test::sphereModel(test::quadrantTexture(128), test::bumpyNormalMap(128)))
            .ok());
    const fs::path dir = headbooth::test::sourceDir() / "tests/display/golden";
    const bool update = std::getenv("HEADBOOTH_UPDATE_GOLDENS") != nullptr;
    for (Shading s : {Shading::Unlit, Shading::Phong, Shading::Normalmap, Shading::Tsd}) {
        const Image8 img = render(*gl_, s, 30);
        const std::string path = (dir / ("sphere_" + std::string(toString(s)) + ".png")).string();
        if (update) {
            ASSERT_TRUE(pipeline::core::writeImage(path, img).ok());
            continue;
        }
        auto golden = pipeline::core::readImage(path);
        ASSERT_TRUE(golden.ok()) << path << ": " << golden.error().message
                                 << " (HEADBOOTH_UPDATE_GOLDENS=1 to create)";
        ASSERT_EQ(golden->width, img.width);
        ASSERT_EQ(golden->height, img.height);
        double sum = 0;
        std::size_t bad = 0;
        for (std::size_t i = 0; i < img.data.size(); ++i) {
            const int d = std::abs(int(img.data[i]) - int(golden->data[i]));
            sum += d;
            bad += d > 24;
        }
        EXPECT_LT(sum / double(img.data.size()), 1.5) << toString(s);
        EXPECT_LT(double(bad) / double(img.data.size()), 0.005) << toString(s);
    }
}

namespace {

// ------------------------------------------------------------------------- anti-aliasing

/// A flat-coloured sphere on black, unlit: without anti-aliasing every pixel is exactly the
/// background or exactly the colour, so any third value is an edge blend.
struct AaFrame {
    Image8 img;
    Antialias resolved = Antialias::Auto;
    std::string describe;
};

AaFrame renderFlatSphere(Antialias aa, Shading s = Shading::Unlit, bool flat = true) {
    RendererOptions o = testOptions(s);
    o.antialias = aa;
    test::Gl gl = test::makeGl(kW, kH, o);
    if (!gl.renderer) return {};
    const Image8 tex = flat ? Image8(64, 64, 3, 180) : test::quadrantTexture(128);
    EXPECT_TRUE(
        gl.renderer->setModel(test::sphereModel(tex, flat ? Image8() : test::bumpyNormalMap(128)))
            .ok());
    AaFrame f;
    f.img = render(gl, s, 30);
    f.resolved = gl.renderer->antialias();
    f.describe = gl.renderer->describe();
    return f;
}

bool isColour(const Image8& img, int x, int y, int v) {
    for (int k = 0; k < 3; ++k)
        if (std::abs(int(img.at(x, y, k)) - v) > 2) return false;
    return true;
}

}  // namespace

TEST(Antialias, NamesRoundTripAndBadNameIsAnError) {
    for (Antialias a : {Antialias::Auto, Antialias::Msaa, Antialias::Fxaa, Antialias::Off}) {
        auto p = parseAntialias(toString(a));
        ASSERT_TRUE(p.ok());
        EXPECT_EQ(*p, a);
    }
    auto bad = parseAntialias("ssaa");
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, Errc::BadOption);
    EXPECT_NE(bad.error().message.find("'ssaa'"), std::string::npos);
}

TEST(Antialias, AutoIsFxaaOnSoftwareRasterisersAndMsaaOnGpus) {
    const char* llvmpipe = "llvmpipe (LLVM 15.0.6, 256 bits)";
    EXPECT_TRUE(isSoftwareRenderer(llvmpipe));
    EXPECT_TRUE(isSoftwareRenderer("softpipe"));
    EXPECT_FALSE(isSoftwareRenderer("Mali-G52 (Panfrost)"));
    EXPECT_FALSE(isSoftwareRenderer("V3D 4.2"));
    EXPECT_EQ(resolveAntialias(Antialias::Auto, llvmpipe, 4, 8), Antialias::Fxaa);
    EXPECT_EQ(resolveAntialias(Antialias::Auto, "V3D 4.2", 4, 4), Antialias::Msaa);
    EXPECT_EQ(resolveAntialias(Antialias::Auto, "V3D 4.2", 0, 4), Antialias::Fxaa);
    EXPECT_EQ(resolveAntialias(Antialias::Auto, "V3D 4.2", 4, 1), Antialias::Fxaa);
    EXPECT_EQ(resolveAntialias(Antialias::Msaa, llvmpipe, 4, 8), Antialias::Msaa);
    EXPECT_EQ(resolveAntialias(Antialias::Msaa, "V3D 4.2", 4, 0), Antialias::Fxaa);
    EXPECT_EQ(resolveAntialias(Antialias::Fxaa, "V3D 4.2", 4, 4), Antialias::Fxaa);
    EXPECT_EQ(resolveAntialias(Antialias::Off, llvmpipe, 4, 8), Antialias::Off);
}

// Off: two values only. FXAA and MSAA: the silhouette gets intermediate values and loses its
// staircase, the inside keeps the texture's colour exactly, nothing outside the silhouette's
// neighbourhood changes, and the area stays the sphere's.
TEST(Antialias, EdgesAreBlendedAndTheInsideStaysExact) {
    const AaFrame off = renderFlatSphere(Antialias::Off);
    const AaFrame fx = renderFlatSphere(Antialias::Fxaa);
    const AaFrame ms = renderFlatSphere(Antialias::Msaa);
    const AaFrame au = renderFlatSphere(Antialias::Auto);
    ASSERT_FALSE(off.img.empty());
    ASSERT_FALSE(fx.img.empty());
    ASSERT_FALSE(ms.img.empty());
    EXPECT_EQ(off.resolved, Antialias::Off);
    EXPECT_EQ(fx.resolved, Antialias::Fxaa);
    EXPECT_NE(fx.describe.find("FXAA"), std::string::npos) << fx.describe;
    if (isSoftwareRenderer(au.describe)) {
        EXPECT_EQ(au.resolved, Antialias::Fxaa) << au.describe;
        EXPECT_NE(au.describe.find("FXAA (auto)"), std::string::npos) << au.describe;
    }
    const int fg = off.img.at(kW / 2, kH / 2, 0);
    ASSERT_GT(fg, 100);
    // Edge pixels of the un-aliased frame: the colour with a background 4-neighbour, and the
    // background with a coloured one.
    std::vector<std::pair<int, int>> edge, inside, far;
    std::size_t offThird = 0;
    for (int y = 1; y < kH - 1; ++y)
        for (int x = 1; x < kW - 1; ++x) {
            const bool c = !isBackground(off.img, x, y);
            if (c && !isColour(off.img, x, y, fg)) ++offThird;
            int differ = 0, near = 0;
            for (int dy = -4; dy <= 4; ++dy)
                for (int dx = -4; dx <= 4; ++dx) {
                    const int xx = std::clamp(x + dx, 0, kW - 1),
                              yy = std::clamp(y + dy, 0, kH - 1);
                    const bool cc = !isBackground(off.img, xx, yy);
                    if (cc != c) {
                        near += std::abs(dx) + std::abs(dy) == 1;
                        ++differ;
                    }
                }
            if (near > 0)
                edge.emplace_back(x, y);
            else if (differ == 0 && c)
                inside.emplace_back(x, y);
            else if (differ == 0)
                far.emplace_back(x, y);
        }
    ASSERT_GT(edge.size(), 300u);
    EXPECT_EQ(offThird, 0u) << "off has only the background and the texture colour";
    auto thirdValues = [&](const Image8& img) {
        std::size_t n = 0;
        for (auto [x, y] : edge) n += !isBackground(img, x, y) && !isColour(img, x, y, fg);
        return double(n) / double(edge.size());
    };
    EXPECT_GT(thirdValues(fx.img), 0.25) << "FXAA blends the silhouette";
    EXPECT_GT(thirdValues(ms.img), 0.25) << "MSAA blends the silhouette";
    // Jaggedness: the silhouette's sub-pixel position per row (right half: the sum of the
    // row's coverage, value / colour) and per column (lower half), and the mean |second
    // difference| of that position along the edge where it is steeper than 45°. A staircase
    // jumps by whole pixels, a smooth edge follows the circle.
    auto jaggedness = [&](const Image8& img) {
        auto profile = [&](bool rows) {
            std::vector<double> e;
            const int n = rows ? kH : kW;
            for (int i = 0; i < n; ++i) {
                double sum = 0;
                if (rows)
                    for (int x = kW / 2; x < kW; ++x) sum += img.at(x, i, 1) / double(fg);
                else
                    for (int y = kH / 2; y < kH; ++y) sum += img.at(i, y, 1) / double(fg);
                e.push_back(sum);
            }
            return e;
        };
        double j = 0;
        int n = 0;
        for (bool rows : {true, false}) {
            const std::vector<double> e = profile(rows);
            for (std::size_t i = 1; i + 1 < e.size(); ++i)
                if (e[i - 1] > 3 && e[i] > 3 && e[i + 1] > 3 && std::abs(e[i + 1] - e[i - 1]) < 2) {
                    j += std::abs(e[i + 1] - 2 * e[i] + e[i - 1]);
                    ++n;
                }
        }
        return n ? j / n : 0.0;
    };
    const double jOff = jaggedness(off.img), jFx = jaggedness(fx.img), jMs = jaggedness(ms.img);
    std::printf("jaggedness: off %.3f, FXAA %.3f, MSAA %.3f px\n", jOff, jFx, jMs);
    EXPECT_LT(jMs, 0.5 * jOff) << "MSAA: " << jMs << " vs " << jOff;
    EXPECT_LT(jFx, 0.5 * jOff) << "FXAA smooths the staircase: " << jFx << " vs " << jOff;
    for (auto [x, y] : inside) ASSERT_TRUE(isColour(fx.img, x, y, fg)) << x << "," << y;
    for (auto [x, y] : far) ASSERT_TRUE(isBackground(fx.img, x, y)) << x << "," << y;
    EXPECT_NEAR(double(coverage(fx.img)) / double(coverage(off.img)), 1.0, 0.05);
}

// FXAA is also the booth default on llvmpipe: its own golden (tsd, textured, normal-mapped).
TEST(Antialias, FxaaTsdMatchesItsGolden) {
    const AaFrame f = renderFlatSphere(Antialias::Fxaa, Shading::Tsd, false);
    ASSERT_FALSE(f.img.empty());
    const std::string path =
        (headbooth::test::sourceDir() / "tests/display/golden/sphere_tsd_fxaa.png").string();
    if (std::getenv("HEADBOOTH_UPDATE_GOLDENS") != nullptr) {
        ASSERT_TRUE(pipeline::core::writeImage(path, f.img).ok());
        return;
    }
    auto golden = pipeline::core::readImage(path);
    ASSERT_TRUE(golden.ok()) << path << ": " << golden.error().message
                             << " (HEADBOOTH_UPDATE_GOLDENS=1 to create)";
    ASSERT_EQ(golden->width, f.img.width);
    ASSERT_EQ(golden->height, f.img.height);
    double sum = 0;
    std::size_t bad = 0;
    for (std::size_t i = 0; i < f.img.data.size(); ++i) {
        const int d = std::abs(int(f.img.data[i]) - int(golden->data[i]));
        sum += d;
        bad += d > 24;
    }
    EXPECT_LT(sum / double(f.img.data.size()), 1.5);
    EXPECT_LT(double(bad) / double(f.img.data.size()), 0.005);
}
