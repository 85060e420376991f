#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "headbooth/pipeline/texture/compensation.h"
#include "headbooth/pipeline/texture/filters.h"

using namespace headbooth::pipeline::texture;

namespace {

// A region shaped like a profile side: columns [0, edge(y)] of an h-row band, whose boundary is a
// wiggly 8-connected "merging line" plus an interior hole boundary (a level-of-detail region).
void makeRegion(int w, int h, unsigned seed, std::vector<TexelPoint>& targets,
                std::vector<BoundarySample>& sources) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(-0.2f, 0.2f);
    int edge = w * 2 / 3;
    for (int y = 0; y < h; ++y) {
        edge = std::clamp(edge + static_cast<int>(rng() % 3) - 1, w / 2, w - 1);
        const float base = 0.1f * std::sin(y * 0.05f);
        for (int x = 0; x <= edge; ++x) {
            const bool hole = (x - w / 4) * (x - w / 4) + (y - h / 2) * (y - h / 2) < 100;
            const bool holeEdge =
                !hole && (x - w / 4) * (x - w / 4) + (y - h / 2) * (y - h / 2) < 160;
            if (hole) continue;
            if (x == edge || holeEdge)
                sources.push_back({x, y, {base + dist(rng), -base + dist(rng), dist(rng)}});
            else
                targets.push_back({x, y});
        }
    }
}

}  // namespace

TEST(InverseSquare, BruteForceMatchesFormulaByHand) {
    // One target, two sources at squared distances 1 and 4: weights 1 and 1/4.
    std::vector<TexelPoint> t = {{0, 0}};
    std::vector<BoundarySample> s = {{1, 0, {1.f, 0.f, 0.f}}, {0, 2, {0.f, 1.f, 0.f}}};
    const auto r = inverseSquareBruteForce(t, s);
    EXPECT_NEAR(r[0][0], 1.0 / 1.25, 1e-6);
    EXPECT_NEAR(r[0][1], 0.25 / 1.25, 1e-6);
    EXPECT_NEAR(r[0][2], 0.0, 1e-6);
}

TEST(InverseSquare, FastEqualsBruteForceOnSmallRegions) {
    for (unsigned seed : {1u, 2u, 3u}) {
        std::vector<TexelPoint> targets;
        std::vector<BoundarySample> sources;
        makeRegion(90 + 30 * seed, 160 + 40 * seed, seed, targets, sources);
        const auto ref = inverseSquareBruteForce(targets, sources);
        const auto fast = inverseSquareFast(targets, sources, {16, 2});
        double maxErr = 0;
        for (std::size_t i = 0; i < ref.size(); ++i)
            for (int c = 0; c < 3; ++c)
                maxErr = std::max(maxErr, double(std::abs(ref[i][c] - fast[i][c])));
        std::printf("max error %.3g\n", maxErr);
        EXPECT_LT(maxErr, 1e-4) << "seed " << seed << ", " << targets.size() << " targets, "
                                << sources.size() << " sources";
    }
}

TEST(InverseSquare, FastEqualsBruteForceWithFarTargets) {
    // Sources on a short line, targets far away in a large, sparse box: deep hierarchy.
    std::vector<TexelPoint> targets;
    std::vector<BoundarySample> sources;
    for (int y = 0; y < 40; ++y) sources.push_back({500, 300 + y, {y / 40.f, 0.1f, -0.1f}});
    for (int y = 0; y < 700; y += 7)
        for (int x = 0; x < 520; x += 5)
            if (!(x == 500 && y >= 300 && y < 340)) targets.push_back({x, y});
    const auto ref = inverseSquareBruteForce(targets, sources);
    const auto fast = inverseSquareFast(targets, sources);
    for (std::size_t i = 0; i < ref.size(); ++i)
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(ref[i][c], fast[i][c], 1e-4) << i;
}

TEST(InverseSquare, ConstantDifferenceGivesConstantCorrection) {
    std::vector<TexelPoint> targets;
    std::vector<BoundarySample> sources;
    makeRegion(80, 120, 9, targets, sources);
    for (auto& s : sources) s.d = {0.05f, -0.02f, 0.1f};
    const auto fast = inverseSquareFast(targets, sources);
    for (const auto& v : fast) {
        EXPECT_NEAR(v[0], 0.05f, 1e-5);
        EXPECT_NEAR(v[1], -0.02f, 1e-5);
        EXPECT_NEAR(v[2], 0.1f, 1e-5);
    }
}

TEST(InverseSquare, CoarseFieldFollowsTheExactFormulaAwayFromTheBoundary) {
    // Smooth differences along a straight boundary column plus a slowly varying second edge.
    std::vector<TexelPoint> targets;
    std::vector<BoundarySample> sources;
    const int W = 160, H = 200;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (x == 0 || y == 0)
                sources.push_back({x,
                                   y,
                                   {0.1f * std::sin(y * 0.03f + x * 0.02f), 0.05f,
                                    -0.08f * std::cos(y * 0.02f)}});
            else
                targets.push_back({x, y});
        }
    const auto exact = inverseSquareBruteForce(targets, sources);
    for (int f : {2, 4}) {
        const auto coarse = coarseInverseSquare(targets, sources, f, 2);
        ASSERT_EQ(coarse.size(), exact.size());
        double maxFar = 0, maxAll = 0;
        for (std::size_t i = 0; i < exact.size(); ++i)
            for (int c = 0; c < 3; ++c) {
                const double d = std::abs(coarse[i][c] - exact[i][c]);
                maxAll = std::max(maxAll, d);
                if (std::min(targets[i].x, targets[i].y) >= 4 * f) maxFar = std::max(maxFar, d);
            }
        std::printf(
            "cells %d: max |coarse - exact| %.5f (>= %d texels from the boundary), %.5f "
            "(all)\n",
            f, maxFar, 4 * f, maxAll);
        // Differences span ±0.1; the cell average may differ near the boundary, but stays a
        // weighted mean of the boundary values.
        EXPECT_LT(maxFar, 3e-3);
        EXPECT_LT(maxAll, 0.05);
    }
    // A constant difference stays exactly constant.
    for (auto& s : sources) s.d = {0.05f, -0.02f, 0.1f};
    for (const auto& v : coarseInverseSquare(targets, sources, 4, 2)) {
        EXPECT_NEAR(v[0], 0.05f, 1e-5);
        EXPECT_NEAR(v[1], -0.02f, 1e-5);
        EXPECT_NEAR(v[2], 0.1f, 1e-5);
    }
}

TEST(Membrane, ReproducesLinearFieldBetweenTwoEdges) {
    // Harmonic interpolation between d = 0 at x = 0 and d = 1 at x = 40 is linear in x.
    std::vector<TexelPoint> targets;
    std::vector<BoundarySample> sources;
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x <= 40; ++x) {
            if (x == 0 || x == 40)
                sources.push_back({x, y, {x / 40.f, 0, 0}});
            else
                targets.push_back({x, y});
        }
    const auto r = membraneInterpolate(targets, sources, 400);
    for (std::size_t i = 0; i < targets.size(); ++i)
        EXPECT_NEAR(r[i][0], targets[i].x / 40.f, 0.01) << targets[i].x;
}

TEST(CompensateRegions, RemovesStepAndKeepsFrontAndDetail) {
    // Front (left half) and profile (right half) of a textured ramp; the profile is 0.1 brighter.
    const int W = 64, H = 48;
    ImageF tex(W, H, 3);
    LabelMap labels(W, H, Label::Front);
    ImageF front(W, H, 3);
    Plane frontValid(W, H, 1.f);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float detail = ((x * 7 + y * 13) % 5) * 0.01f;
            for (int c = 0; c < 3; ++c) {
                front.at(x, y, c) = 0.4f + detail;
                tex.at(x, y, c) = x < W / 2 ? front.at(x, y, c) : 0.5f + detail;
            }
            if (x >= W / 2) labels.at(x, y) = Label::Profile;
        }
    const ImageF before = tex;
    CompensationPass pass;
    pass.reference = &front;
    pass.referenceMask = &frontValid;
    pass.visualFilter = kDefaultVisualFilter;
    const auto stats = compensateRegions(tex, labels, pass);
    EXPECT_EQ(stats.regions, 1);
    EXPECT_EQ(stats.boundaryTexels, std::size_t(H));
    EXPECT_NEAR(stats.meanAbsBoundaryDiff, 0.1, 0.01);
    for (int y = 1; y < H - 1; ++y) {
        for (int x = 0; x < W / 2; ++x) EXPECT_EQ(tex.at(x, y, 0), before.at(x, y, 0));
        // The step is gone: profile texels now sit at the front's level ±detail.
        for (int x = W / 2; x < W; ++x) EXPECT_NEAR(tex.at(x, y, 1), front.at(x, y, 1), 0.02);
        // High frequencies survive: horizontal differences inside the profile are unchanged
        // (the correction there is constant because d is constant).
        for (int x = W / 2 + 1; x < W - 1; ++x)
            EXPECT_NEAR(tex.at(x + 1, y, 0) - tex.at(x, y, 0),
                        before.at(x + 1, y, 0) - before.at(x, y, 0), 0.012);
    }
}

TEST(CompensateRegions, BoundaryTexelsAreTheRegionTexelsBesideAnAdjacentLabel) {
    // Random label maps: the boundary samples are exactly the region texels with a 4-neighbour
    // of an adjacent label (the reference is valid everywhere, so every such texel has a
    // difference), and every region texel is counted once.
    for (unsigned seed = 1; seed <= 4; ++seed) {
        const int W = 77, H = 53;
        std::mt19937 rng(seed);
        LabelMap labels(W, H, Label::Outside);
        ImageF tex(W, H, 3), ref(W, H, 3);
        // Blocks of random labels (runs of several texels, so the scan meets long runs too).
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W;) {
                const int len = 1 + static_cast<int>(rng() % 19);
                const Label l = static_cast<Label>(rng() % 4);
                for (int k = 0; k < len && x < W; ++k, ++x) labels.at(x, y) = l;
            }
        for (std::size_t i = 0; i < tex.data.size(); ++i) {
            tex.data[i] = 0.25f + 0.5f * static_cast<float>(rng() % 100) / 100.f;
            ref.data[i] = 0.5f;
        }
        for (const auto& adjacent :
             {std::vector<Label>{Label::Front}, std::vector<Label>{Label::Front, Label::Blank}}) {
            Plane valid(W, H, 1.f);
            CompensationPass pass;
            pass.region = Label::Profile;
            pass.adjacent = adjacent;
            pass.reference = &ref;
            pass.referenceMask = &valid;
            pass.visualFilter = kDefaultVisualFilter;
            std::size_t region = 0, boundary = 0;
            const auto isAdjacent = [&](int x, int y) {
                if (x < 0 || y < 0 || x >= W || y >= H) return false;
                return std::find(adjacent.begin(), adjacent.end(), labels.at(x, y)) !=
                       adjacent.end();
            };
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    if (labels.at(x, y) != Label::Profile) continue;
                    ++region;
                    boundary += isAdjacent(x - 1, y) || isAdjacent(x + 1, y) ||
                                isAdjacent(x, y - 1) || isAdjacent(x, y + 1);
                }
            ImageF t = tex;
            const auto stats = compensateRegions(t, labels, pass);
            EXPECT_EQ(stats.regionTexels, region) << "seed " << seed;
            EXPECT_EQ(stats.boundaryTexels, boundary) << "seed " << seed;
            EXPECT_GT(boundary, 100u);
        }
    }
}
