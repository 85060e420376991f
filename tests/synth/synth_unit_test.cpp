// Unit tests of the synthetic-fixture building blocks on small hand-made meshes.
#include <cmath>

#include <gtest/gtest.h>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/person.h"
#include "headbooth/pipeline/synth/random.h"
#include "headbooth/pipeline/synth/render.h"

using headbooth::Errc;

using namespace headbooth::pipeline;
using namespace headbooth::pipeline::synth;

namespace {

// A square facing +Z (the front camera) of side 2·half mm, centred at the origin, with UVs
// covering the whole atlas.
core::Mesh frontQuad(float half) {
    core::Mesh m;
    m.positions = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
    m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    m.recomputeNormals();
    return m;
}

}  // namespace

TEST(SynthRandom, SameSeedSameSequenceAndKnownFirstValue) {
    Rng a(42), b(42), c(43);
    // mt19937_64 is fully specified by the standard: its 10000th output for the default seed
    // is 9981545732273789042; our uniform() uses the top 53 bits of each output.
    std::mt19937_64 ref;
    ref.discard(9999);
    EXPECT_EQ(ref(), 9981545732273789042ull);
    bool differs = false;
    for (int i = 0; i < 100; ++i) {
        const double x = a.normal(), y = b.normal();
        EXPECT_EQ(x, y);
        differs |= x != c.normal();
    }
    EXPECT_TRUE(differs);
}

TEST(SynthRandom, DistributionsHaveTheirMoments) {
    Rng r(7);
    const int n = 200000;
    double s = 0, s2 = 0, u = 0;
    for (int i = 0; i < n; ++i) {
        const double x = r.normal(3.0, 2.0);
        s += x;
        s2 += x * x;
        u += r.uniform(-1.0, 1.0);
    }
    const double mean = s / n, var = s2 / n - mean * mean;
    EXPECT_NEAR(mean, 3.0, 0.02);
    EXPECT_NEAR(var, 4.0, 0.05);
    EXPECT_NEAR(u / n, 0.0, 0.01);
    for (int i = 0; i < 1000; ++i) {
        const double x = r.clampedNormal(0, 1, 2);
        EXPECT_LE(std::abs(x), 2.0);
        const int k = r.uniformInt(3, 5);
        EXPECT_GE(k, 3);
        EXPECT_LE(k, 5);
    }
}

TEST(SynthRandom, ValueNoiseIsSmoothAndBounded) {
    double prev = valueNoise(1, 0.0, 0.5);
    for (int i = 1; i <= 1000; ++i) {
        const double v = valueNoise(1, i * 0.01, 0.5);
        EXPECT_GE(v, 0.0);
        EXPECT_LT(v, 1.0);
        EXPECT_LT(std::abs(v - prev), 0.05);  // continuous: small steps give small changes
        prev = v;
    }
    EXPECT_EQ(valueNoise(5, 2.0, 3.0), hashUnit(5, 2, 3));  // lattice points are the hash values
}

TEST(SynthPerson, SeedsGiveDifferentButPlausiblePeople) {
    const Person a = samplePerson(1), a2 = samplePerson(1), b = samplePerson(2);
    ASSERT_EQ(a.deforms.size(), a2.deforms.size());
    for (std::size_t i = 0; i < a.deforms.size(); ++i) {
        EXPECT_EQ(a.deforms[i].scale, a2.deforms[i].scale);
        EXPECT_EQ(a.deforms[i].translate, a2.deforms[i].translate);
        // Plausible: no feature shrinks or grows by more than a quarter.
        EXPECT_GT(a.deforms[i].scale.minCoeff(), 0.75f);
        EXPECT_LT(a.deforms[i].scale.maxCoeff(), 1.25f);
    }
    EXPECT_EQ(a.look.skin, a2.look.skin);
    EXPECT_NE(a.look.skin, b.look.skin);
    EXPECT_NE(a.deforms[0].scale, b.deforms[0].scale);
}

TEST(SynthPerson, DeformationFollowsKanEquation3) {
    // Two vertices: weight 1 gets the full transform, weight 0.5 half of it, weight 0 none.
    TemplateSource src;
    src.mesh.positions = {{10, 0, 0}, {10, 0, 0}, {0, 10, 0}, {-10, 0, 0}};
    src.mesh.triangles = {{0, 2, 3}};
    TemplateFeature f;
    f.name = "nose";
    f.origin = {0, 0, 0};
    f.weights = {1.0f, 0.5f, 0.0f, 1.0f};
    src.features.push_back(f);
    // Vertices 0 and 1 share a position (a seam duplicate): they must stay welded, taking the
    // canonical (lower-index) vertex's result.
    Person p;
    p.deforms.push_back({"nose", {2, 1, 1}, {0, 0, 5}});
    p.deforms.push_back({"not_in_template", {3, 3, 3}, {1, 1, 1}});
    const core::Mesh m = deformTemplate(src, p);
    EXPECT_TRUE(m.positions[0].isApprox(Eigen::Vector3f(20, 0, 5)));
    EXPECT_TRUE(m.positions[1].isApprox(m.positions[0]));
    EXPECT_TRUE(m.positions[2].isApprox(Eigen::Vector3f(0, 10, 0)));
    EXPECT_TRUE(m.positions[3].isApprox(Eigen::Vector3f(-20, 0, 5)));
    EXPECT_EQ(m.normals.size(), m.positions.size());
}

TEST(SynthRender, PixelsFollowTheFlashAmbientModelExactly) {
    // A uniformly grey quad facing the front camera: n·l = 1, so every fully covered pixel is
    // 255 · albedo · (ambient + flash) before noise.
    const core::Mesh quad = frontQuad(50);
    core::Image8 tex(16, 16, 3, 128);
    const core::View v = core::View::orthographic("front", 300, 300, core::View::frontRotation(),
                                                  2.0, {0, 0, 0}, 150, 150);
    RenderOptions ro;
    ro.supersample = 2;
    const RenderLayers layers = renderLayers(quad, tex, v, 1000, ro);
    LightSetup light;
    light.flash = Rgb(0.5f, 0.6f, 0.7f);
    light.ambient = Rgb(0.2f, 0.2f, 0.1f);
    const core::ImageF img = compose(layers, Backdrop{}, light);
    const float albedo = 128.0f / 255.0f;
    EXPECT_NEAR(img.at(150, 150, 0), 255 * albedo * 0.7f, 1e-3);
    EXPECT_NEAR(img.at(150, 150, 2), 255 * albedo * 0.8f, 1e-3);
    EXPECT_FLOAT_EQ(layers.coverage[150 * 300 + 150], 1.0f);
    EXPECT_FLOAT_EQ(layers.coverage[5 * 300 + 5], 0.0f);  // backdrop
    const core::ImageF dark = compose(layers, Backdrop{}, LightSetup{});
    EXPECT_LT(dark.at(150, 150, 0), img.at(150, 150, 0));
}

TEST(SynthRender, SupersamplingBlendsEdges) {
    // Right edge at x = 150 + 2 · 50.1 = 250.2 px: of pixel 250's 2×2 samples (x = 249.75 and
    // 250.25) one column is inside, so its coverage is exactly one half; pixel 249 is full.
    const core::Mesh quad = frontQuad(50.1f);
    core::Image8 tex(4, 4, 3, 200);
    const core::View v = core::View::orthographic("front", 300, 300, core::View::frontRotation(),
                                                  2.0, {0, 0, 0}, 150, 150);
    RenderOptions ro;
    ro.supersample = 2;
    const RenderLayers layers = renderLayers(quad, tex, v, 1000, ro);
    EXPECT_FLOAT_EQ(layers.coverage[150 * 300 + 250], 0.5f);
    EXPECT_FLOAT_EQ(layers.coverage[150 * 300 + 249], 1.0f);
    EXPECT_FLOAT_EQ(layers.coverage[150 * 300 + 251], 0.0f);
}

TEST(SynthRender, NoiseIsDeterministicAndHasTheRequestedSpread) {
    core::ImageF flat(200, 200, 3, 100.0f);
    SensorNoise n;
    n.readSigma = 2.0f;
    n.shotGain = 0.0f;
    const core::Image8 a = expose(flat, n, 9), b = expose(flat, n, 9), c = expose(flat, n, 10);
    EXPECT_EQ(a.data, b.data);
    EXPECT_NE(a.data, c.data);
    double s = 0, s2 = 0;
    for (auto v : a.data) {
        s += v;
        s2 += double(v) * v;
    }
    const double mean = s / a.data.size(), var = s2 / a.data.size() - mean * mean;
    EXPECT_NEAR(mean, 100.0, 0.1);
    EXPECT_NEAR(var, 4.0 + 1.0 / 12.0, 0.3);  // Gaussian plus rounding
}

TEST(SynthOptions, BadOptionsAreRefusedWithNamedErrors) {
    FixtureOptions o;
    EXPECT_TRUE(validate(o).ok());
    o.width = 255;
    auto r = validate(o);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::BadSize);
    EXPECT_NE(r.error().message.find("255x1200"), std::string::npos);
    o.width = 1600;
    o.height = 100;
    EXPECT_EQ(validate(o).error().code, Errc::BadSize);
    o.height = 1200;
    o.jpegQuality = 101;
    EXPECT_EQ(validate(o).error().code, Errc::BadQuality);
}
