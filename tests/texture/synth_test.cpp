// The texture stage on synthetic people (pipeline/synth, the same scenes `headbooth fixtures
// synth` writes) with their ground-truth mesh and cameras, at 1024² and 800×600 photographs to
// stay quick. The full 10-seed table at 2048² is made with the CLI (docs/texture.md).
#include <gtest/gtest.h>

#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"
#include "headbooth/pipeline/texture/texture.h"

using namespace headbooth::pipeline;
using namespace headbooth::pipeline::texture;

namespace {

struct SynthResults {
    TextureResult compensate, multiband, seed2, weighted;
};

SynthResults runSeed(std::uint64_t seed) {
    static auto source = synth::builtinTemplateSource();
    EXPECT_TRUE(source.ok());
    synth::FixtureOptions o;
    o.seed = seed;
    o.width = 800;
    o.height = 600;
    o.textureSize = 1024;
    const synth::Scene scene = synth::makeScene(*source, o);
    std::vector<core::Image8> flash, ambient;
    for (std::size_t v = 0; v < 2; ++v) {
        const auto rendered = synth::renderView(scene, v);
        flash.push_back(synth::exposeFrame(scene, v, rendered, synth::kFlashFrame));
        ambient.push_back(synth::exposeFrame(scene, v, rendered, synth::kFlashFrame - 1));
    }
    TextureInput in;
    in.mesh = &scene.mesh;
    in.front = {scene.views[0].view, &flash[0], &ambient[0]};
    in.profiles = {{scene.views[1].view, &flash[1], &ambient[1]}};
    const auto lm = synth::frontLandmarks(*source, scene.mesh, scene.views[0].view);
    in.frontEyeCorners = std::array<Eigen::Vector2d, 2>{lm[36], lm[45]};
    TextureParams p;
    p.width = p.height = 1024;
    auto pr = prepareTexture(in, p);
    EXPECT_TRUE(pr.ok()) << (pr.ok() ? "" : pr.error().message);
    SynthResults r;
    auto run = [&](TextureMethod m) {
        auto res = finishTexture(*pr, m, p, &scene.texture);
        EXPECT_TRUE(res.ok()) << (res.ok() ? "" : res.error().message);
        const auto& mm = res->metrics;
        std::printf("seed %llu %-10s seam %.2f  detail %.3f  blank %.4f  PSNR %.2f  SSIM %.3f\n",
                    static_cast<unsigned long long>(seed), toString(m), mm.seam.step255,
                    mm.detailRetention, mm.blankFraction, mm.groundTruth->psnr,
                    mm.groundTruth->ssim);
        return std::move(*res);
    };
    r.compensate = run(TextureMethod::Compensate);
    r.multiband = run(TextureMethod::Multiband);
    r.seed2 = run(TextureMethod::Seed2);
    r.weighted = run(TextureMethod::Weighted);
    return r;
}

}  // namespace

TEST(TextureOnSynth, CompensateBeatsBaselinesOnTwoSeeds) {
    for (std::uint64_t seed : {1u, 2u}) {
        const SynthResults r = runSeed(seed);
        const auto& c = r.compensate.metrics;
        EXPECT_LE(c.seam.step255, 2.0) << seed;
        EXPECT_GE(c.detailRetention, 0.95) << seed;
        // 800×600 photographs put the 1024² atlas' texel detail at the cameras' sampling limit,
        // which caps PSNR a little below the 30 dB that the 1600×1200 / 2048² fixtures reach
        // (docs/texture.md table); here it must stay within 1.5 dB of that and beat the
        // baselines.
        EXPECT_GE(c.groundTruth->psnr, 28.5) << seed;
        EXPECT_GT(c.groundTruth->psnr, r.seed2.metrics.groundTruth->psnr) << seed;
        EXPECT_LT(c.seam.step255, r.seed2.metrics.seam.step255) << seed;
        EXPECT_LT(c.seam.step255, r.weighted.metrics.seam.step255) << seed;
        EXPECT_GT(c.detailRetention, r.seed2.metrics.detailRetention) << seed;
        EXPECT_GT(c.detailRetention, r.weighted.metrics.detailRetention) << seed;
        EXPECT_GT(c.detailRetention, r.multiband.metrics.detailRetention) << seed;
    }
}

TEST(TextureOnSynth, AnOversizedFitSamplesNothingOutsideTheSilhouette) {
    // A fitted head is never exact: where its surface projects past the person's outline the
    // photo shows the backdrop (on the real photographs a dark curtain, a grey panel, a
    // collar). The scene's mesh grown by 4 % about its centre stands for such a fit: without
    // silhouettes the texture reads backdrop pixels, with them (eroded by 2 px) it reads none.
    static auto source = synth::builtinTemplateSource();
    ASSERT_TRUE(source.ok());
    synth::FixtureOptions o;
    o.seed = 3;
    o.width = 800;
    o.height = 600;
    o.textureSize = 1024;
    o.darkBackdrop = true;
    o.curtainFolds = true;
    const synth::Scene scene = synth::makeScene(*source, o);
    core::Mesh grown = scene.mesh;
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (const auto& p : grown.positions) c += p;
    c /= static_cast<float>(grown.positions.size());
    for (auto& p : grown.positions) p = c + 1.04f * (p - c);
    std::vector<core::Image8> flash, silhouette;
    for (std::size_t v = 0; v < 2; ++v) {
        const auto rendered = synth::renderView(scene, v);
        flash.push_back(synth::exposeFrame(scene, v, rendered, synth::kFlashFrame));
        core::Image8 s(o.width, o.height, 1, 0);
        for (std::size_t i = 0; i < rendered.layers.coverage.size(); ++i)
            s.data[i] = rendered.layers.coverage[i] >= 0.5f ? 255 : 0;
        silhouette.push_back(std::move(s));
    }
    TextureParams p;
    p.width = p.height = 1024;
    p.debugImages = true;  // records the sampled pixels
    auto outsideCount = [&](bool masks) {
        TextureInput in;
        in.mesh = &grown;
        in.front = {scene.views[0].view, &flash[0]};
        in.profiles = {{scene.views[1].view, &flash[1]}};
        if (masks) {
            in.front.foreground = &silhouette[0];
            in.profiles[0].foreground = &silhouette[1];
        }
        auto pr = prepareTexture(in, p);
        EXPECT_TRUE(pr.ok()) << (pr.ok() ? "" : pr.error().message);
        EXPECT_EQ(pr->footprints.size(), 2u);
        std::array<std::size_t, 2> n{0, 0};
        for (std::size_t v = 0; v < 2 && v < pr->footprints.size(); ++v)
            for (std::size_t i = 0; i < pr->footprints[v].data.size(); ++i)
                n[v] += pr->footprints[v].data[i] && !silhouette[v].data[i];
        return n;
    };
    const auto without = outsideCount(false);
    const auto with = outsideCount(true);
    std::printf("backdrop pixels read: without silhouettes front %zu profile %zu, with %zu %zu\n",
                without[0], without[1], with[0], with[1]);
    EXPECT_GT(without[0], 500u);  // the failure mode is there
    EXPECT_GT(without[1], 500u);
    EXPECT_EQ(with[0], 0u);
    EXPECT_EQ(with[1], 0u);
}
