// Robust boundary differences of the profile compensation (RobustBoundary): the wide-footprint
// difference, the median along the boundary and the MAD clamp.
#include <gtest/gtest.h>

#include <cmath>

#include "headbooth/pipeline/texture/compensation.h"
#include "headbooth/pipeline/texture/filters.h"

using namespace headbooth::pipeline::texture;

TEST(RobustBoundary, MedianAlongBoundaryRemovesSpikesAndKeepsSteps) {
    // A vertical boundary x = 10, y = 0..39: d = 0.1 above row 20 and −0.1 from it on (a real
    // change of the lighting difference along the line), with one-texel spikes at rows 5 and 30.
    std::vector<BoundarySample> s;
    for (int y = 0; y < 40; ++y) {
        const float v = y < 20 ? 0.1f : -0.1f;
        s.push_back({10, y, {v, 2 * v, 0.f}});
    }
    s[5].d = {0.9f, 0.9f, 0.9f};
    s[30].d = {-0.8f, -0.8f, -0.8f};
    medianAlongBoundary(s, 3);
    EXPECT_FLOAT_EQ(s[5].d[0], 0.1f);
    EXPECT_FLOAT_EQ(s[5].d[1], 0.2f);
    EXPECT_FLOAT_EQ(s[5].d[2], 0.f);
    EXPECT_FLOAT_EQ(s[30].d[0], -0.1f);
    // The step stays where it is (a median keeps edges): rows 17 and 22 are on either side.
    EXPECT_FLOAT_EQ(s[17].d[0], 0.1f);
    EXPECT_FLOAT_EQ(s[22].d[0], -0.1f);
    // Radius 0 changes nothing.
    std::vector<BoundarySample> t = {{0, 0, {1.f, 2.f, 3.f}}, {1, 0, {4.f, 5.f, 6.f}}};
    medianAlongBoundary(t, 0);
    EXPECT_FLOAT_EQ(t[1].d[2], 6.f);
}

TEST(RobustBoundary, MedianUsesChebyshevNeighboursOnly) {
    // Two samples far apart do not see each other: each keeps its value.
    std::vector<BoundarySample> s = {{0, 0, {1.f, 1.f, 1.f}}, {50, 50, {-1.f, -1.f, -1.f}}};
    medianAlongBoundary(s, 5);
    EXPECT_FLOAT_EQ(s[0].d[0], 1.f);
    EXPECT_FLOAT_EQ(s[1].d[0], -1.f);
    // A diagonal neighbour at distance 1 is inside radius 1: the median of two is their mean.
    std::vector<BoundarySample> d = {{0, 0, {1.f, 0.f, 0.f}}, {1, 1, {3.f, 0.f, 0.f}}};
    medianAlongBoundary(d, 1);
    EXPECT_FLOAT_EQ(d[0].d[0], 2.f);
    EXPECT_FLOAT_EQ(d[1].d[0], 2.f);
}

TEST(RobustBoundary, ClampToMadLimitsOutliersOnly) {
    std::vector<BoundarySample> s;
    for (int i = 0; i < 21; ++i) s.push_back({i, 0, {0.01f * (i % 5) - 0.02f, 0.f, 0.05f}});
    s[7].d[0] = 0.5f;
    s[8].d[0] = -0.5f;
    clampToMad(s, 3.f);
    // Median 0; absolute deviations: 0 ×3, 0.01 ×7, 0.02 ×9, 0.5 ×2 → MAD 0.02, limits
    // ±3·1.4826·0.02 ≈ ±0.089.
    EXPECT_NEAR(s[7].d[0], 3 * 1.4826f * 0.02f, 1e-5);
    EXPECT_NEAR(s[8].d[0], -3 * 1.4826f * 0.02f, 1e-5);
    EXPECT_FLOAT_EQ(s[1].d[0], -0.01f);  // inliers unchanged
    EXPECT_FLOAT_EQ(s[3].d[2], 0.05f);   // a constant channel (MAD 0) stays at its value
    std::vector<BoundarySample> t = s;
    clampToMad(t, 0.f);
    EXPECT_FLOAT_EQ(t[7].d[0], s[7].d[0]);
}

namespace {

// Front (left half) and profile (right half) of a light ramp with fine detail; the profile is
// 0.1 brighter (lighting) and a dark horizontal band (an eyebrow, a hairline) crosses the
// boundary: rows [20, 24) in the front, rows [22, 26) in the profile — the surface slid by two
// texels under one photograph.
struct SlidScene {
    static constexpr int W = 96, H = 64;
    ImageF tex{W, H, 3}, front{W, H, 3};
    LabelMap labels{W, H, Label::Front};
    Plane frontValid{W, H, 1.f};
    static float base(int x, int y) { return 0.4f + ((x * 7 + y * 13) % 5) * 0.01f; }
    static bool band(int y, int y0) { return y >= y0 && y < y0 + 4; }
    SlidScene() {
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                for (int c = 0; c < 3; ++c) {
                    front.at(x, y, c) = band(y, 20) ? 0.1f : base(x, y);
                    const float prof = (band(y, 22) ? 0.1f : base(x, y)) + 0.1f;
                    tex.at(x, y, c) = x < W / 2 ? front.at(x, y, c) : prof;
                }
                if (x >= W / 2) labels.at(x, y) = Label::Profile;
            }
    }
    CompensationPass pass() const {
        CompensationPass p;
        p.reference = &front;
        p.referenceMask = &frontValid;
        p.visualFilter = kDefaultVisualFilter;
        return p;
    }
    // Largest |error| against the profile's own colours without the lighting difference, over
    // the profile texels at least `margin` columns from the boundary.
    double interiorError(const ImageF& t, int margin) const {
        double worst = 0;
        for (int y = 0; y < H; ++y)
            for (int x = W / 2 + margin; x < W; ++x) {
                const double want = band(y, 22) ? 0.1 : base(x, y);
                worst = std::max(worst, std::abs(double(t.at(x, y, 0)) - want));
            }
        return worst;
    }
};

}  // namespace

TEST(RobustBoundary, SlidFeatureIsNotSpreadOverTheRegion) {
    SlidScene plain;
    compensateRegions(plain.tex, plain.labels, plain.pass());
    SlidScene robust;
    CompensationPass p = robust.pass();
    p.robust = {4, 4, 0.f};
    const auto stats = compensateRegions(robust.tex, robust.labels, p);
    EXPECT_EQ(stats.boundaryTexels, std::size_t(SlidScene::H));
    // §3.2's 3×3 differences carry the band's misregistration (±0.2–0.4) into the profile
    // side next to the boundary (measured: 0.125 off one texel in, 0.029 four texels in); the
    // robust differences see the lighting step only (0.027 and 0.011).
    EXPECT_GT(plain.interiorError(plain.tex, 1), 0.08);
    EXPECT_LT(robust.interiorError(robust.tex, 1), 0.04);
    EXPECT_LT(robust.interiorError(robust.tex, 4), 0.5 * plain.interiorError(plain.tex, 4));
    // The lighting step is gone in both away from the band, and the front is untouched.
    for (int y : {4, 40, 60}) {
        EXPECT_NEAR(robust.tex.at(SlidScene::W - 2, y, 1), SlidScene::base(SlidScene::W - 2, y),
                    0.025);
        for (int x = 0; x < SlidScene::W / 2; ++x)
            EXPECT_EQ(robust.tex.at(x, y, 0), robust.front.at(x, y, 0));
    }
}

TEST(RobustBoundary, FootprintFallsBackWhereTheViewsShareNoTexel) {
    // The front has no data on the profile side: the wide footprint finds no shared texel and
    // the §3.2 visual filters give d_k, as without the option.
    SlidScene a;
    for (int y = 0; y < SlidScene::H; ++y)
        for (int x = SlidScene::W / 2; x < SlidScene::W; ++x) a.frontValid.at(x, y) = 0.f;
    SlidScene b = a;
    CompensationPass pa = a.pass();
    compensateRegions(a.tex, a.labels, pa);
    CompensationPass pb = b.pass();
    pb.robust.footprint = 4;
    compensateRegions(b.tex, b.labels, pb);
    for (std::size_t i = 0; i < a.tex.data.size(); ++i) ASSERT_EQ(a.tex.data[i], b.tex.data[i]);
}
