// Unit tests of the individual texture steps on small synthetic arrays.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "headbooth/pipeline/core/normal_map.h"
#include "headbooth/pipeline/texture/filters.h"
#include "headbooth/pipeline/texture/metrics.h"
#include "headbooth/pipeline/texture/steps.h"

using headbooth::Errc;

using namespace headbooth::pipeline::texture;

TEST(VisualFilter, NormalisesOverValidNeighbours) {
    ImageF c(5, 5, 3, 0.f);
    Plane m(5, 5, 1.f);
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 5; ++x)
            for (int k = 0; k < 3; ++k) c.at(x, y, k) = x < 2 ? 1.f : 0.5f;
    for (int y = 0; y < 5; ++y) m.at(2, y) = 0.f;  // column 2 missing
    ImageF f;
    Plane v;
    visualFilter(c, m, kDefaultVisualFilter, f, v);
    EXPECT_EQ(v.at(2, 2), 0.f);              // invalid centre stays invalid
    EXPECT_NEAR(f.at(1, 2, 0), 1.f, 1e-6);   // only valid (=1) neighbours on its left side
    EXPECT_NEAR(f.at(3, 2, 0), 0.5f, 1e-6);  // not darkened by the gap
    EXPECT_NEAR(f.at(0, 0, 0), 1.f, 1e-6);   // borders normalised too
    float at[3];
    EXPECT_TRUE(visualFilterAt(
        c, [&](int x, int y) { return m.at(x, y) > 0; }, kDefaultVisualFilter, 2, 2, at));
    EXPECT_NEAR(at[0], 0.75f, 1e-6);  // centre excluded, left (1) and right (0.5) equally
}

TEST(VisualFilter, ColumnsIntoReusedBuffersEqualTheFullFilter) {
    // visualFilterColumns into buffers that hold a previous, larger run's values (as prepared
    // buffers reused across runs do) must write every texel: the full filter's values on the
    // columns, 0 where the full filter's texel is invalid.
    const int W = 40, H = 12, x0 = 7, x1 = 23;
    ImageF c(W, H, 3);
    Plane m(W, H, 1.f);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            for (int k = 0; k < 3; ++k) c.at(x, y, k) = 0.01f * ((x * 7 + y * 3 + k * 5) % 50);
            if ((x * 5 + y * 11) % 7 == 0) m.at(x, y) = 0.f;
        }
    ImageF full;
    Plane valid;
    visualFilter(c, m, kDefaultVisualFilter, full, valid);
    ImageF out(x1 - x0, H, 3, 9.f);  // stale values
    FilterScratch scratch;
    prepareColumnFilter(c, x0, x1, out, scratch);
    std::fill(scratch.packed.data.begin(), scratch.packed.data.end(), 7.f);
    std::fill(scratch.filtered.data.begin(), scratch.filtered.data.end(), 7.f);
    visualFilterColumns(c, m, kDefaultVisualFilter, x0, x1, out, scratch, 1);
    ASSERT_EQ(out.width, x1 - x0);
    std::size_t invalid = 0;
    for (int y = 0; y < H; ++y)
        for (int x = x0; x < x1; ++x)
            for (int k = 0; k < 3; ++k) {
                const float want = valid.at(x, y) > 0 ? full.at(x, y, k) : 0.f;
                invalid += valid.at(x, y) == 0 && k == 0;
                ASSERT_EQ(out.at(x - x0, y, k), want) << x << "," << y;
            }
    EXPECT_GT(invalid, 10u);  // the masked texels were exercised
    // The returning variant agrees.
    const ImageF fresh = visualFilterColumns(c, m, kDefaultVisualFilter, x0, x1, 1);
    EXPECT_EQ(fresh.data, out.data);
}
TEST(MergingLines, MinimumPathIsEightConnectedAndOptimal) {
    // Cheap diagonal valley from (0, 0) to (5, 5), then straight down.
    Plane p(8, 10, 5.f);
    for (int y = 0; y < 10; ++y) p.at(std::min(y, 5), y) = 0.f;
    const auto path = minimumPath(p);
    for (int y = 0; y < 10; ++y) EXPECT_EQ(path[y], std::min(y, 5)) << y;
    for (int y = 1; y < 10; ++y) EXPECT_LE(std::abs(path[y] - path[y - 1]), 1);
}

TEST(MergingLines, PenaltyMatchesFormula) {
    // One row, stripe of 4 texels; w_p = [0.9, 0.6, 0, 0.2], w_f = [0.1, 0.5, 0.8, 1].
    Plane wf(4, 1), wp(4, 1);
    const float a[4] = {0.9f, 0.6f, 0.f, 0.2f}, b[4] = {0.1f, 0.5f, 0.8f, 1.f};
    ImageF cf(4, 1, 3, 0.5f), cp(4, 1, 3, 0.5f);
    for (int i = 0; i < 4; ++i) wp.at(i, 0) = a[i], wf.at(i, 0) = b[i];
    cp.at(1, 0, 0) = cp.at(1, 0, 1) = cp.at(1, 0, 2) = 0.5f + 6.f / 255.f;  // |d| = 6 at s = 1
    MergingLineOptions o;
    const Plane pen = mergingPenalty(cf, cp, wf, wp, {0, 3}, true, o);
    // s = 1: λ(sr−sl)|d| = 0.05·3·6 = 0.9; profile on 0..1: (1−0.9)+(1−0.6); front on 2..3:
    // (1−0.8)+(1−1).
    EXPECT_NEAR(pen.at(1, 0), 0.9 + 0.1 + 0.4 + 0.2 + 0.0, 1e-4);
    // s = 2: profile blank at 2 costs K = 10.
    EXPECT_NEAR(pen.at(2, 0), 0.1 + 0.4 + 10 + 0.0, 1e-4);
    // Right stripe: front on sl..s−1, profile on s..sr.
    const Plane penR = mergingPenalty(cf, cp, wf, wp, {0, 3}, false, o);
    EXPECT_NEAR(penR.at(3, 0), (1 - 0.1) + (1 - 0.5) + (1 - 0.8) + (1 - 0.2), 1e-4);
}

TEST(MergingLines, StripesComeFromTheWeights) {
    const int W = 64, H = 20;
    Plane wf(W, H), wp(W, H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float u = (x + 0.5f) / W;
            wf.at(x, y) = std::max(0.f, std::cos((u - 0.5f) * 6.2832f));
            wp.at(x, y) = std::abs(std::sin((u - 0.5f) * 6.2832f));
        }
    auto s = findStripes(wf, wp, MergingLineOptions{});
    ASSERT_TRUE(s.ok());
    // Overlap where both ≥ 0.05: |u − 0.5| in (0.008, 0.242).
    EXPECT_NEAR((*s)[0].sl, 16, 1);
    EXPECT_NEAR((*s)[0].sr, 31, 1);
    EXPECT_NEAR((*s)[1].sl, 32, 1);
    EXPECT_NEAR((*s)[1].sr, 47, 1);
    Plane none(W, H, 0.f);
    EXPECT_EQ(findStripes(wf, none, MergingLineOptions{}).error().code, Errc::NoOverlap);
}

// A 40 × 30 atlas, all covered: the front (colour 0.2) seen at 0.8, the profile (0.7) at 0.5
// except a 6 × 10 "side of the nose" at 0.9 inside the front part; merging lines at columns 8
// and 32.
struct MergeScene {
    static constexpr int W = 40, H = 30;
    TexelSurface s;
    ViewTexture f{ImageF(W, H, 3, 0.2f), Plane(W, H, 0.8f)};
    ViewTexture p{ImageF(W, H, 3, 0.7f), Plane(W, H, 0.5f)};
    MergingLines lines;
    MergeScene() {
        s.width = W, s.height = H;
        s.covered.assign(W * H, 1);
        for (int y = 10; y < 20; ++y)
            for (int x = 18; x < 24; ++x) p.weight.at(x, y) = 0.9f;
        lines.left.assign(H, 8);
        lines.right.assign(H, 32);
    }
    /// The merge with `l` and level-of-detail regions from 10 texels.
    MergeResult merge(const MergingLines& l) const {
        MergeOptions o;
        o.minLodRegion = 10;
        return mergeTextures(f, p, s, l, o);
    }
};

TEST(Merge, LevelOfDetailRegionsTakeTheProfile) {
    MergeScene sc;
    const TexelSurface& s = sc.s;
    ViewTexture &f = sc.f, &p = sc.p;
    p.weight.at(30, 5) = 0.95f;  // a speck smaller than minLodRegion
    const MergingLines& lines = sc.lines;
    const MergeResult m = mergeTextures(f, p, s, lines, MergeOptions{});
    EXPECT_EQ(m.lodRegions, 0);  // 60 texels < 64
    const MergeResult m2 = sc.merge(lines);
    EXPECT_EQ(m2.lodRegions, 1);
    EXPECT_EQ(m2.lodTexels, 60u);
    EXPECT_EQ(m2.labels.at(20, 15), Label::Profile);
    EXPECT_EQ(m2.labels.at(30, 5), Label::Front);
    EXPECT_EQ(m2.labels.at(8, 0), Label::Profile);  // on the left line: profile
    EXPECT_EQ(m2.labels.at(9, 0), Label::Front);
    EXPECT_EQ(m2.labels.at(32, 0), Label::Profile);  // on the right line: profile
    EXPECT_FLOAT_EQ(m2.colour.at(20, 15, 0), 0.7f);
    EXPECT_FLOAT_EQ(m2.colour.at(12, 15, 0), 0.2f);
}

// The band that the front core's minimum weight adds beyond the w_f ≥ w_p core (w_f < w_p,
// but the front sees it at least that well) is no level-of-detail region: it stays front on
// either side, next to the merging line or one column off it; islands inside the core still
// go to the profile.
TEST(Merge, LevelOfDetailRegionsStayInsideTheWeightCore) {
    MergeScene sc;
    const int H = MergeScene::H;
    ViewTexture& p = sc.p;
    for (int y = 0; y < H; ++y) {
        for (int x = 9; x < 14; ++x) p.weight.at(x, y) = 0.9f;   // at the left line
        for (int x = 27; x < 31; ++x) p.weight.at(x, y) = 0.9f;  // one column off the right one
    }
    MergingLines lines = sc.lines;
    lines.lodCore[0].assign(H, 14);  // the w_f ≥ w_p core: columns 14 … 26
    lines.lodCore[1].assign(H, 26);
    lines.lodKeepWeight = 0.5f;  // the front's 0.8 is above it
    const MergeResult m = sc.merge(lines);
    EXPECT_EQ(m.lodRegions, 1);
    EXPECT_EQ(m.lodTexels, 60u);
    EXPECT_EQ(m.labels.at(20, 15), Label::Profile);
    for (int x : {9, 13, 27, 30}) EXPECT_EQ(m.labels.at(x, 15), Label::Front) << x;
    // Without a core, or where the front sees the band less well than the minimum weight,
    // every w_f < w_p component between the lines is a candidate.
    const MergeResult all = sc.merge(sc.lines);
    EXPECT_EQ(all.lodRegions, 3);
    EXPECT_EQ(all.labels.at(9, 15), Label::Profile);
    lines.lodKeepWeight = 0.85f;
    EXPECT_EQ(sc.merge(lines).lodRegions, 3);
}

// The front core reaches as far out as the front sees at frontCoreMinWeight, even where the
// profile sees better; with 0 it ends where the profile's weight overtakes the front's.
TEST(MergingLines, FrontCoreReachesWhereTheFrontStillSeesWell) {
    const int W = 64, H = 4;
    Plane wf(W, H, 0.f), wp(W, H, 0.f);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double a = std::abs(x + 0.5 - W / 2.0) / (W / 2.0) * 1.5;  // 0 … 1.5 rad
            wf.at(x, y) = static_cast<float>(std::max(0.0, std::cos(a)));
            wp.at(x, y) = static_cast<float>(std::max(0.0, std::sin(a)));
        }
    const auto plain = frontCore(wf, wp, 1.f / 20);
    const auto wide = frontCore(wf, wp, 1.f / 20, 0.5f);
    for (int y = 0; y < H; ++y) {
        // w_f ≥ w_p up to 45° (a = π/4), w_f ≥ 0.5 up to 60° (a = π/3).
        EXPECT_GE(wf.at(wide[1][y], y), 0.5f);
        EXPECT_LT(wf.at(wide[1][y] + 1, y), 0.5f);
        EXPECT_GE(wf.at(plain[1][y], y), wp.at(plain[1][y], y));
        EXPECT_LT(wf.at(plain[1][y] + 1, y), wp.at(plain[1][y] + 1, y));
        EXPECT_GT(wide[1][y], plain[1][y]);
        EXPECT_LT(wide[0][y], plain[0][y]);
    }
}

TEST(Mirror, FillsTheUnseenSideFromTheMirroredTexel) {
    ViewTexture p{ImageF(8, 2, 3, 0.f), Plane(8, 2, 0.f)};
    p.weight.at(6, 0) = 0.7f;  // mirror of column 1
    p.colour.at(6, 0, 0) = 0.4f;
    p.weight.at(2, 1) = 0.3f;  // seen on both sides: the better one wins on both
    p.weight.at(5, 1) = 0.6f;
    p.colour.at(5, 1, 1) = 0.9f;
    mirrorFill(p);
    EXPECT_FLOAT_EQ(p.weight.at(1, 0), 0.7f);
    EXPECT_FLOAT_EQ(p.colour.at(1, 0, 0), 0.4f);
    EXPECT_FLOAT_EQ(p.weight.at(2, 1), 0.6f);
    EXPECT_FLOAT_EQ(p.colour.at(2, 1, 1), 0.9f);
    EXPECT_FLOAT_EQ(p.weight.at(0, 0), 0.f);
}

TEST(Lighting, RecoversConsistentIntensityWithoutAmbient) {
    // Albedo a; front c_f = a(w_f k + 1), profile c_p = a(w_p k + 1), with k = I_d/I_a = 2.
    const int W = 50, H = 40;
    ViewTexture f{ImageF(W, H, 3), Plane(W, H)}, p{ImageF(W, H, 3), Plane(W, H)};
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float a = 0.2f + 0.3f * ((x * 7 + y * 3) % 11) / 10.f;
            const float wf = 0.4f + 0.5f * x / W, wp = 0.9f - 0.5f * x / W;
            f.weight.at(x, y) = wf;
            p.weight.at(x, y) = wp;
            for (int c = 0; c < 3; ++c) {
                f.colour.at(x, y, c) = a * (wf * 2 + 1) / 3.f;
                p.colour.at(x, y, c) = a * (wp * 2 + 1) / 3.f;
            }
        }
    LightingOptions o;
    const LightingEstimate e =
        correctLighting(f, p, static_cast<const ViewTexture*>(nullptr), nullptr, o);
    EXPECT_TRUE(e.applied);
    EXPECT_NEAR(e.ratioFront, 2.0, 0.02);
    for (int y = 0; y < H; y += 7)
        for (int x = 0; x < W; x += 7)
            EXPECT_NEAR(f.colour.at(x, y, 0), p.colour.at(x, y, 0), 2e-3);
}

TEST(Lighting, UsesAmbientFramesPerView) {
    // Different flash/ambient ratios per view (front 1.5, profile 3); ambient frames = a·I_a.
    const int W = 60, H = 40;
    ViewTexture f{ImageF(W, H, 3), Plane(W, H)}, p = f, fa = f, pa = f;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float a = 0.3f + 0.4f * ((x * 5 + y * 11) % 13) / 12.f;
            const float wf = 0.3f + 0.6f * x / W, wp = 0.95f - 0.6f * x / W;
            f.weight.at(x, y) = fa.weight.at(x, y) = wf;
            p.weight.at(x, y) = pa.weight.at(x, y) = wp;
            for (int c = 0; c < 3; ++c) {
                fa.colour.at(x, y, c) = a * 0.25f;
                f.colour.at(x, y, c) = a * 0.25f * (1.5f * wf + 1);
                pa.colour.at(x, y, c) = a * 0.2f;
                p.colour.at(x, y, c) = a * 0.2f * (3.f * wp + 1);
            }
        }
    const LightingEstimate e = correctLighting(f, p, &fa, &pa, LightingOptions{});
    EXPECT_TRUE(e.fromAmbient);
    EXPECT_NEAR(e.ratioFront, 1.5, 0.02);
    EXPECT_NEAR(e.ratioProfile, 3.0, 0.03);
    for (int y = 0; y < H; y += 5)
        for (int x = 0; x < W; x += 5)
            EXPECT_NEAR(f.colour.at(x, y, 1), p.colour.at(x, y, 1), 3e-3);
}

TEST(BlankFill, TakesTheSurroundingColours) {
    const int W = 30, H = 20;
    ImageF c(W, H, 3);
    LabelMap l(W, H, Label::Front);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            for (int k = 0; k < 3; ++k) c.at(x, y, k) = 0.2f + 0.02f * x;
            if (x >= 10 && x < 20 && y >= 5 && y < 15) l.at(x, y) = Label::Blank;
        }
    l.at(0, 0) = Label::Outside;
    BlankFillOptions o;
    o.backSeamBand = 0;  // a ramp, not a head's wrapped layout (BackSeam.* tests that step)
    const BlankFillStats st = fillBlanks(c, l, o, kDefaultVisualFilter);
    EXPECT_EQ(st.blankTexels, 100u);
    EXPECT_EQ(st.regions, 1);
    // Inside the hole the fill lies between the left (0.4) and right (0.6) edge colours and
    // grows left to right.
    for (int x = 11; x < 19; ++x) {
        EXPECT_GT(c.at(x, 10, 0), 0.38f);
        EXPECT_LT(c.at(x, 10, 0), 0.62f);
        EXPECT_GE(c.at(x + 1, 10, 0), c.at(x, 10, 0) - 1e-5f);
    }
    EXPECT_NEAR(c.at(0, 0, 0), 0.2f, 0.03f);  // outside texel got a neighbour-like fill
}

TEST(NormalMap, FlatIsUpAndRampTilts) {
    ImageF flat(8, 8, 3, 0.5f);
    const auto n = normalMap(flat);
    EXPECT_EQ(n.at(3, 3, 0), 128);
    EXPECT_EQ(n.at(3, 3, 1), 128);
    EXPECT_EQ(n.at(3, 3, 2), 255);
    // Grey rises by 10/255 per texel in x: dx = 10·0.01 = 0.1, n = (−0.1, 0, 1)/|.|.
    ImageF ramp(8, 8, 3);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
            for (int c = 0; c < 3; ++c) ramp.at(x, y, c) = x * 10.f / 255.f;
    const auto r = normalMap(ramp);
    const double nx = -0.1 / std::sqrt(1.01);
    EXPECT_NEAR(r.at(3, 3, 0), (nx + 1) * 127.5, 1.0);
    EXPECT_EQ(r.at(3, 3, 1), 128);
}

TEST(NormalMap, TheRenderersMapOfAnAlbedoIsTheStagesMap) {
    // core::normalMapFromAlbedo (models without a normal map, display) and the stage's
    // normalMap share their rows (core::normalMapRow); only the grey differs in rounding (bytes
    // versus bytes / 255 times 255), so a texel may differ by one step.
    Image8 albedo(23, 11, 3);
    for (std::size_t i = 0; i < albedo.data.size(); ++i)
        albedo.data[i] = static_cast<std::uint8_t>((i * 7919) % 251);
    ImageF colour(23, 11, 3);
    for (std::size_t i = 0; i < albedo.data.size(); ++i) colour.data[i] = albedo.data[i] / 255.f;
    const Image8 a = headbooth::pipeline::core::normalMapFromAlbedo(albedo);
    const Image8 b = normalMap(colour, 0.01f, 1);
    ASSERT_EQ(a.data.size(), b.data.size());
    int differing = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i) {
        EXPECT_LE(std::abs(int(a.data[i]) - int(b.data[i])), 1) << i;
        differing += a.data[i] != b.data[i];
    }
    EXPECT_LT(differing, static_cast<int>(a.data.size() / 20));
}

TEST(NormalMap, OnePassEqualsClampThenNormalMapForAnyThreadCount) {
    // Colours outside 0..1 (compensation can overshoot) on an odd-sized image.
    ImageF c(37, 29, 3);
    for (std::size_t i = 0; i < c.data.size(); ++i)
        c.data[i] = static_cast<float>((i * 7919) % 1000) / 800.f - 0.1f;
    ImageF clamped = c;
    for (float& v : clamped.data) v = std::clamp(v, 0.f, 1.f);
    const Image8 expectedNormals = normalMap(clamped, 0.02f, 1);
    const Image8 expectedTexture = toImage8(clamped);
    for (int threads : {1, 2, 3, 8}) {
        ImageF work = c;
        const auto [texture, normals] = clampedTextureAndNormals(work, 0.02f, threads);
        EXPECT_EQ(work.data, clamped.data) << threads << " threads";
        EXPECT_EQ(texture.data, expectedTexture.data) << threads << " threads";
        EXPECT_EQ(normals.data, expectedNormals.data) << threads << " threads";
    }
}

TEST(NormalMap, FourLaneRowsEqualTheScalarFormula) {
    // Rows of 4k + 1 .. 4k + 4 texels (lane loop + scalar tail), steep and flat height steps,
    // colours outside 0..1 and a NaN: texture bytes and normals as the per-texel formulas.
    for (int W : {5, 6, 7, 8, 13}) {
        const int H = 4;
        ImageF c(W, H, 3);
        for (std::size_t i = 0; i < c.data.size(); ++i)
            c.data[i] = static_cast<float>((i * 104729) % 1201) / 1000.f - 0.1f;
        c.data[4] = std::numeric_limits<float>::quiet_NaN();
        const float scale = 0.05f;
        ImageF work = c;
        const auto [texture, normals] = clampedTextureAndNormals(work, scale, 1);
        auto height = [&](int x, int y) {
            const float* p = &work.at(x, y, 0);
            return 255.f * (0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]);
        };
        for (std::size_t i = 0; i < c.data.size(); ++i) {
            const float v = std::clamp(c.data[i], 0.f, 1.f);
            ASSERT_EQ(texture.data[i], toByte(v)) << "W " << W << " value " << i;
            if (!std::isnan(v)) {
                ASSERT_EQ(work.data[i], v);
            }
        }
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const float h = height(x, y);
                const float dx = ((x + 1 < W ? height(x + 1, y) : h) - h) * scale;
                const float dy = ((y > 0 ? height(x, y - 1) : h) - h) * scale;
                const float inv = 1.f / std::sqrt(dx * dx + dy * dy + 1.f);
                const float n[3] = {-dx * inv, -dy * inv, inv};
                if (std::isnan(h) || std::isnan(dx) || std::isnan(dy)) continue;
                for (int ch = 0; ch < 3; ++ch)
                    ASSERT_EQ(normals.at(x, y, ch),
                              static_cast<std::uint8_t>((n[ch] + 1.f) * 127.5f + 0.5f))
                        << "W " << W << " texel " << x << "," << y << " channel " << ch;
            }
    }
}

TEST(Metrics, SeamStepMeasuresSystematicSteps) {
    const int W = 64, H = 64;
    ImageF c(W, H, 3);
    LabelMap l(W, H, Label::Front);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float detail = ((x * 37 + y * 91) % 17 - 8) / 255.f;  // zero-mean-ish detail
            for (int k = 0; k < 3; ++k) c.at(x, y, k) = 0.5f + detail + (x >= 32 ? 6 / 255.f : 0);
            if (x >= 32) l.at(x, y) = Label::Profile;
        }
    const SeamStep s = seamStep(c, l);
    EXPECT_EQ(s.pairs, std::size_t(H));
    EXPECT_NEAR(s.step255, 6.0, 1.0);
    for (int y = 0; y < H; ++y)
        for (int x = 32; x < W; ++x)
            for (int k = 0; k < 3; ++k) c.at(x, y, k) -= 6 / 255.f;
    EXPECT_LT(seamStep(c, l).step255, 1.0);
}

TEST(Metrics, DetailRetentionAndGroundTruth) {
    const int W = 32, H = 32;
    ViewTexture f{ImageF(W, H, 3), Plane(W, H, 0.9f)}, p{ImageF(W, H, 3), Plane(W, H, 0.1f)};
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int k = 0; k < 3; ++k) f.colour.at(x, y, k) = ((x + y) % 2) ? 0.6f : 0.4f;
    LabelMap l(W, H, Label::Front);
    EXPECT_NEAR(detailRetention(f.colour, l, f, p), 1.0, 1e-9);
    ImageF half = f.colour;
    for (auto& v : half.data) v = 0.5f + (v - 0.5f) * 0.5f;  // half the contrast
    EXPECT_NEAR(detailRetention(half, l, f, p), 0.5, 1e-6);
    // Ground truth at another exposure: the per-channel gain removes the scale.
    ImageF truth = f.colour;
    for (auto& v : truth.data) v *= 0.8f;
    const auto g = compareToGroundTruth(f.colour, truth, l);
    EXPECT_GT(g.psnr, 60.0);
    EXPECT_NEAR(g.gain[0], 1.25, 1e-4);
    EXPECT_NEAR(g.ssim, 1.0, 1e-4);
}

TEST(BackSeam, BothEdgesMeetAtTheirMeanAndNothingBeyondTheBandMoves) {
    // The left half of the atlas dark, the right half bright (the two sides of the head
    // compensated differently): after closeBackSeam the edge columns (the same line at the back
    // of the head) agree, the change fades to 0 at the band's end, outside texels are untouched.
    const int W = 256, H = 64, band = 32;
    ImageF c(W, H, 3);
    LabelMap labels(W, H, Label::Profile);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int k = 0; k < 3; ++k) c.at(x, y, k) = x < W / 2 ? 0.2f : 0.5f + 0.1f * k;
    for (int y = 0; y < 8; ++y)
        labels.data[static_cast<std::size_t>(y) * W + W - 1] = Label::Outside;
    const ImageF before = c;
    closeBackSeam(c, labels, band);
    for (int y = 8; y < H; ++y)
        for (int k = 0; k < 3; ++k) {
            EXPECT_NEAR(c.at(0, y, k), c.at(W - 1, y, k), 1e-6f) << y;
            EXPECT_NEAR(c.at(0, y, k), 0.5f * (0.2f + 0.5f + 0.1f * k), 1e-6f);
            for (int x = band; x < W - band; ++x) EXPECT_EQ(c.at(x, y, k), before.at(x, y, k));
            // Monotone towards the edge on each side.
            for (int x = 1; x < band; ++x) {
                EXPECT_GE(c.at(x - 1, y, k), c.at(x, y, k));
                EXPECT_LE(c.at(W - x, y, k), c.at(W - 1 - x, y, k));
            }
        }
    // Rows whose edge is outside the layout are left alone.
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < W; ++x) EXPECT_EQ(c.at(x, y, 0), before.at(x, y, 0));
}
