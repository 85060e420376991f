// The whole texture stage on a rendered scene with known albedo (texture_scene.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "headbooth/pipeline/texture/texture.h"
#include "texture_scene.h"

using namespace headbooth::pipeline;
using namespace headbooth::pipeline::texture;

namespace {

struct StageFixture : ::testing::Test {
    static void SetUpTestSuite() {
        scene =
            new headbooth::texture_test::Scene(headbooth::texture_test::makeScene(1024, 1, 2.0));
        TextureParams p;
        p.width = p.height = 1024;
        params = new TextureParams(p);
        TextureInput in;
        in.mesh = &scene->mesh;
        in.front = {scene->front, &scene->frontImage, &scene->frontAmbient};
        in.profiles = {{scene->profile, &scene->profileImage, &scene->profileAmbient}};
        in.frontEyeCorners = scene->eyeCorners;
        auto pr = prepareTexture(in, p);
        ASSERT_TRUE(pr.ok()) << pr.error().message;
        prepared = new PreparedTexture(std::move(*pr));
    }
    static void TearDownTestSuite() {
        delete prepared;
        delete params;
        delete scene;
    }
    static TextureResult run(TextureMethod m) {
        auto r = finishTexture(*prepared, m, *params, &scene->truth);
        EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
        if (const char* dir = std::getenv("HEADBOOTH_TEXTURE_DEBUG_DIR")) {
            std::filesystem::create_directories(dir);
            (void)core::writeImage(std::string(dir) + "/texture_" + toString(m) + ".png",
                                   r->texture);
            if (m == TextureMethod::Compensate) {
                core::Image8 err(r->texture.width, r->texture.height, 3);
                const auto& g = r->metrics.groundTruth->gain;
                for (int y = 0; y < err.height; ++y)
                    for (int x = 0; x < err.width; ++x)
                        for (int c = 0; c < 3; ++c) {
                            const int gx = x * scene->truth.width / err.width,
                                      gy = y * scene->truth.height / err.height;
                            const double e =
                                r->colour.at(x, y, c) - g[c] * scene->truth.at(gx, gy, c) / 255.0;
                            err.at(x, y, c) =
                                static_cast<std::uint8_t>(std::clamp(128 + e * 1000, 0.0, 255.0));
                        }
                (void)core::writeImage(std::string(dir) + "/error.png", err);
                (void)core::writeImage(std::string(dir) + "/normal.png", r->normalMap);
                for (const auto& [name, im] : preparedDebugImages(*prepared).images)
                    (void)core::writeImage(std::string(dir) + "/" + name + ".png", im);
            }
        }
        // The test mesh's UV poles (v < 0.06, v > 0.94) are degenerate; leave them out.
        LabelMap mask = groundTruthLabels(*prepared, r->labels);
        for (int y = 0; y < mask.height; ++y)
            if (y < mask.height * 6 / 100 || y > mask.height * 94 / 100)
                for (int x = 0; x < mask.width; ++x) mask.at(x, y) = Label::Blank;
        core::Image8 truth = scene->truth;
        r->metrics.groundTruth = compareToGroundTruth(r->colour, toImageF(truth), mask);
        const auto& mm = r->metrics;
        const auto& t = r->timings;
        std::printf(
            "  timings: surface %.1f map %.1f light %.1f lines %.1f merge %.1f comp %.1f blank "
            "%.1f normal %.1f total %.1f metrics %.1f\n",
            t.surface, t.mapping, t.lighting, t.lines, t.merge, t.compensation, t.blank, t.normal,
            t.total, t.metrics);
        std::printf("  stripes %d-%d %d-%d lighting k %.3f %.3f gain %.3f\n",
                    prepared->lines.stripes[0].sl, prepared->lines.stripes[0].sr,
                    prepared->lines.stripes[1].sl, prepared->lines.stripes[1].sr,
                    prepared->lighting.ratioFront, prepared->lighting.ratioProfile,
                    prepared->lighting.profileGain);
        std::printf(
            "%-10s seam %.2f/255 (%zu pairs)  detail %.3f  blank %.4f  PSNR %.2f  SSIM %.3f\n",
            toString(m), mm.seam.step255, mm.seam.pairs, mm.detailRetention, mm.blankFraction,
            mm.groundTruth->psnr, mm.groundTruth->ssim);
        return std::move(*r);
    }
    static headbooth::texture_test::Scene* scene;
    static TextureParams* params;
    static PreparedTexture* prepared;
};
headbooth::texture_test::Scene* StageFixture::scene = nullptr;
TextureParams* StageFixture::params = nullptr;
PreparedTexture* StageFixture::prepared = nullptr;

}  // namespace

TEST_F(StageFixture, PreparedStepsLookRight) {
    const auto& pr = *prepared;
    EXPECT_GT(pr.surface.coveredCount, std::size_t(1024 * 1024 * 9 / 10));
    EXPECT_TRUE(pr.lighting.applied);
    EXPECT_TRUE(pr.lighting.fromAmbient);
    // Lines lie in their stripes, left of the centre and right of it.
    for (int y = 0; y < 1024; ++y) {
        EXPECT_GE(pr.lines.left[y], pr.lines.stripes[0].sl);
        EXPECT_LE(pr.lines.left[y], pr.lines.stripes[0].sr);
        EXPECT_LT(pr.lines.left[y], 512);
        EXPECT_GE(pr.lines.right[y], 512);
    }
    // The nose sides are level-of-detail regions taken from the profile.
    EXPECT_GE(pr.merge.lodRegions, 2);
    ASSERT_TRUE(pr.seed2Joints.has_value());
    EXPECT_LT((*pr.seed2Joints)[0], 512);
    EXPECT_GT((*pr.seed2Joints)[1], 512);
}

TEST_F(StageFixture, CompensateMeetsTargetsAndBeatsBaselines) {
    const TextureResult comp = run(TextureMethod::Compensate);
    const TextureResult none = run(TextureMethod::None);
    const TextureResult multi = run(TextureMethod::Multiband);
    const TextureResult seed2 = run(TextureMethod::Seed2);
    const TextureResult weighted = run(TextureMethod::Weighted);
    const TextureResult poisson = run(TextureMethod::Poisson);
    const auto& c = comp.metrics;
    EXPECT_LE(c.seam.step255, 2.0);
    EXPECT_GE(c.detailRetention, 0.95);
    // This scene renders at 2 px/mm, about one pixel per texel, so the texel-scale detail of the
    // truth is at the cameras' sampling limit; PSNR is bounded by that, not by the merge.
    EXPECT_GE(c.groundTruth->psnr, 27.5);
    EXPECT_GT(c.groundTruth->psnr, seed2.metrics.groundTruth->psnr);
    EXPECT_GT(c.groundTruth->psnr, weighted.metrics.groundTruth->psnr);
    EXPECT_LT(c.seam.step255, none.metrics.seam.step255);
    EXPECT_LT(c.seam.step255, seed2.metrics.seam.step255);
    EXPECT_LT(c.seam.step255, weighted.metrics.seam.step255);
    EXPECT_GT(c.detailRetention, seed2.metrics.detailRetention);
    EXPECT_GT(c.detailRetention, weighted.metrics.detailRetention);
    EXPECT_GT(c.detailRetention, multi.metrics.detailRetention);
    EXPECT_LE(poisson.metrics.seam.step255, 2.0);
    // Front texels are the front texture, untouched by compensation.
    std::size_t same = 0, front = 0;
    for (std::size_t i = 0; i < comp.labels.data.size(); ++i)
        if (comp.labels.data[i] == Label::Front) {
            ++front;
            same += comp.texture.data[i * 3] == none.texture.data[i * 3];
        }
    EXPECT_EQ(same, front);
}

TEST_F(StageFixture, FrontForegroundMaskIsPassedToTheMapping) {
    // TextureViewInput::foreground: front photo pixels in a 200×120 px rectangle left of the
    // nose marked background. Texels seen there by the front get front weight 0, every other
    // texel keeps the fixture's front weight (lighting does not change weights). Texels whose
    // projection lies within the mask's erosion plus the bilinear footprint of the rectangle's
    // border go either way and are not counted.
    const core::View& fv = scene->front;
    core::Image8 mask(fv.width, fv.height, 1, 255);
    const int rx0 = fv.width / 2 - 260, ry0 = fv.height / 2 - 60;
    for (int y = ry0; y < ry0 + 120; ++y)
        for (int x = rx0; x < rx0 + 200; ++x) mask.at(x, y, 0) = 0;
    TextureInput in;
    in.mesh = &scene->mesh;
    in.front = {fv, &scene->frontImage, &scene->frontAmbient};
    in.front.foreground = &mask;
    in.profiles = {{scene->profile, &scene->profileImage, &scene->profileAmbient}};
    auto pr = prepareTexture(in, *params);
    ASSERT_TRUE(pr.ok()) << pr.error().message;
    const double margin = params->mapping.foregroundErodePx + 1.5;
    std::size_t zeroed = 0, kept = 0;
    for (std::size_t i = 0; i < pr->front.weight.size(); ++i) {
        const float before = prepared->front.weight.data[i], after = pr->front.weight.data[i];
        if (before <= 0) {
            EXPECT_EQ(after, 0.f);
            continue;
        }
        const Eigen::Vector2d px = fv.project(pr->surface.point(scene->mesh, i).cast<double>());
        // Distance outside (> 0) or inside (< 0) the rectangle's border, in pixels.
        const double outX = std::max(rx0 - 0.5 - px.x(), px.x() - (rx0 + 199.5)),
                     outY = std::max(ry0 - 0.5 - px.y(), px.y() - (ry0 + 119.5));
        const double outside = std::max(outX, outY);
        const double signedDist =
            outside > 0 ? std::hypot(std::max(outX, 0.0), std::max(outY, 0.0)) : outside;
        if (std::abs(signedDist) < margin) continue;
        const int nx = static_cast<int>(std::lround(px.x())),
                  ny = static_cast<int>(std::lround(px.y()));
        if (mask.at(nx, ny, 0) == 0) {
            ++zeroed;
            EXPECT_EQ(after, 0.f);
        } else {
            ++kept;
            EXPECT_EQ(after, before);
        }
    }
    EXPECT_GT(zeroed, 5000u);
    EXPECT_GT(kept, 100000u);
}

TEST_F(StageFixture, BlankCroppedByTheFramesIsCountedApart) {
    // Both photographs cut below row 400 of 600 (the head's lower third, y < −30 mm): the texels
    // there that a camera faced are flagged as beyond its frame, and the extra blank they make
    // is counted as blank beyond the frames. The uncropped fixture frames the whole head.
    auto crop = [](const core::View& v, const core::Image8* im, core::View& cv, core::Image8& ci) {
        cv = v;
        cv.height = 400;
        ci = core::Image8(im->width, cv.height, 3);
        std::copy_n(im->data.begin(), ci.data.size(), ci.data.begin());
    };
    core::View fv, pv;
    core::Image8 fi, fa, pi, pa;
    crop(scene->front, &scene->frontImage, fv, fi);
    crop(scene->front, &scene->frontAmbient, fv, fa);
    crop(scene->profile, &scene->profileImage, pv, pi);
    crop(scene->profile, &scene->profileAmbient, pv, pa);
    TextureInput in;
    in.mesh = &scene->mesh;
    in.front = {fv, &fi, &fa};
    in.profiles = {{pv, &pi, &pa}};
    auto cropped = prepareTexture(in, *params);
    ASSERT_TRUE(cropped.ok()) << cropped.error().message;
    auto whole = finishTexture(*prepared, TextureMethod::Compensate, *params);
    auto cut = finishTexture(*cropped, TextureMethod::Compensate, *params);
    ASSERT_TRUE(whole.ok() && cut.ok());
    EXPECT_EQ(whole->metrics.blankBeyondFrameTexels, 0u);
    const std::size_t extra = cut->metrics.blankTexels - whole->metrics.blankTexels;
    std::printf("blank %.3f -> %.3f, beyond the frames %.3f\n", whole->metrics.blankFraction,
                cut->metrics.blankFraction, cut->metrics.blankBeyondFrameFraction);
    EXPECT_GT(cut->metrics.blankFraction, whole->metrics.blankFraction + 0.1);
    // Nearly all of the extra blank is the crop's; a few texels that were blank anyway (under
    // the chin) lie beyond the frames too.
    EXPECT_GE(cut->metrics.blankBeyondFrameTexels, extra * 95 / 100);
    EXPECT_LE(cut->metrics.blankBeyondFrameTexels, cut->metrics.blankTexels);
    // Flags are where they should be: a flagged texel's point (or, for the mirrored profile, its
    // mirror's) lies below the frames' last row (facing: InverseMapping.TexelsFacingTheCamera…).
    const TexelSurface& s = cropped->surface;
    std::size_t flagged = 0;
    for (std::size_t i = 0; i < cropped->beyondFrame.size(); ++i) {
        if (!cropped->beyondFrame[i]) continue;
        ++flagged;
        const Eigen::Vector3d p = s.point(scene->mesh, i).cast<double>();
        const Eigen::Vector3d mirrored(-p.x(), p.y(), p.z());
        const double below = std::max({fv.project(p).y(), pv.project(p).y(),
                                       pv.project(mirrored).y()});
        EXPECT_GT(below, 399.0) << "texel " << i << " flagged inside the frames";
    }
    EXPECT_GT(flagged, cut->metrics.blankBeyondFrameTexels);  // seen texels are flagged too
}
