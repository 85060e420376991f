// Inverse texture mapping (Lempitsky et al. §3.1) on the test ellipsoid: the silhouette edge check,
// the sparse extra images, and the cached UV rasterisation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/texture/steps.h"
#include "headbooth/pipeline/texture/texture.h"
#include "texture_scene.h"

using headbooth::Errc;

using namespace headbooth::pipeline;
using namespace headbooth::pipeline::texture;

namespace {

struct Mapped {
    core::Mesh mesh = headbooth::texture_test::sceneMesh(96, 72);
    core::View view = core::View::orthographic("front", 400, 300, core::View::frontRotation(), 1.0,
                                               Eigen::Vector3d(0, 20, 0), 200.0, 150.0);
    core::Image8 image{400, 300, 3, 128};
    TexelSurface surface;
    Mapped() {
        auto s = texelSurface(mesh, 256, 256);
        EXPECT_TRUE(s.ok());
        surface = std::move(*s);
    }
};

}  // namespace

TEST(InverseMapping, TexelsAtTheSilhouetteAreUnseenInterioursKept) {
    Mapped m;
    InverseMappingOptions off;
    off.edgeMarginPx = -1;
    auto withEdge = inverseMap(m.mesh, m.surface, m.view, {&m.image});
    auto noEdge = inverseMap(m.mesh, m.surface, m.view, {&m.image}, off);
    ASSERT_TRUE(withEdge.ok() && noEdge.ok());
    const Plane& we = (*withEdge)[0].weight;
    const Plane& wn = (*noEdge)[0].weight;
    const core::ViewBuffer vb = core::rasterizeView(m.mesh, m.view);
    auto background = [&](int x, int y) {
        return x < 0 || y < 0 || x >= vb.width || y >= vb.height || std::isinf(vb.depthAt(x, y));
    };
    std::size_t kept = 0, removed = 0, grazing = 0;
    float maxGrazingW = 0;
    for (std::size_t i = 0; i < we.size(); ++i) {
        if (wn.data[i] <= 0) {
            EXPECT_EQ(we.data[i], 0.f);  // the check only removes texels
            continue;
        }
        const Eigen::Vector2d px = m.view.project(m.surface.point(m.mesh, i).cast<double>());
        const int fx = static_cast<int>(std::floor(px.x())),
                  fy = static_cast<int>(std::floor(px.y()));
        bool touches = false;
        for (int y = fy - 1; y <= fy + 2; ++y)
            for (int x = fx - 1; x <= fx + 2; ++x) touches = touches || background(x, y);
        if (we.data[i] > 0) {
            ++kept;
            EXPECT_EQ(we.data[i], wn.data[i]);
            EXPECT_FALSE(touches) << "texel " << i << " kept next to the backdrop";
        } else {
            ++removed;
            // Only texels seen at a grazing angle lie that close to the outline of a convex head.
            EXPECT_LT(wn.data[i], 0.45f) << "texel " << i << " removed although well seen";
            // A smooth convex surface has no occlusion edges: texels are removed at the outline,
            // or where the surface turns away so fast that the block's depth range exceeds the
            // slope tolerance (grazing texels close to the outline).
            if (!touches) {
                ++grazing;
                maxGrazingW = std::max(maxGrazingW, wn.data[i]);
            }
        }
    }
    std::printf("kept %zu removed %zu (not touching the backdrop %zu, max w %.3f)\n", kept, removed,
                grazing, maxGrazingW);
    EXPECT_GT(removed, 100u);
    EXPECT_GT(kept, removed);
    EXPECT_LT(maxGrazingW, 0.45f);
}

TEST(InverseMapping, DepthOnlyViewRasterisationHasTheSameDepth) {
    // The mapping's visibility uses core::RasterOptions::depthOnly: the depth buffer must be
    // the full rasterisation's, for orthographic and pinhole views.
    Mapped m;
    const core::View pinhole = core::View::pinhole("pin", 400, 300, core::View::frontRotation(),
                                                   500.0, Eigen::Vector3d(0, 20, 0), 600.0);
    for (const core::View& v : {m.view, pinhole}) {
        const core::ViewBuffer full = core::rasterizeView(m.mesh, v);
        core::RasterOptions ro;
        ro.depthOnly = true;
        const core::ViewBuffer depth = core::rasterizeView(m.mesh, v, ro);
        EXPECT_TRUE(depth.triangle.empty());
        EXPECT_TRUE(depth.bary.empty());
        ASSERT_EQ(depth.depth.size(), full.depth.size());
        std::size_t finite = 0;
        for (std::size_t i = 0; i < full.depth.size(); ++i) {
            finite += std::isfinite(full.depth[i]);
            ASSERT_EQ(std::memcmp(&depth.depth[i], &full.depth[i], sizeof(float)), 0) << i;
        }
        EXPECT_GT(finite, 1000u) << v.name;
    }
}

TEST(InverseMapping, ExtraImagesAreSampledSparselyWithTheSameVisibility) {
    Mapped m;
    core::Image8 ambient(400, 300, 3, 60);
    InverseMappingOptions o;
    o.extraStride = 3;
    auto r = inverseMap(m.mesh, m.surface, m.view, {&m.image, &ambient}, o);
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r->size(), 2u);
    const ViewTexture &flash = (*r)[0], &amb = (*r)[1];
    std::size_t sparse = 0;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x) {
            const float wf = flash.weight.at(x, y), wa = amb.weight.at(x, y);
            if ((x + y) % 3 == 0) {
                EXPECT_EQ(wa, wf);
                if (wa > 0) {
                    ++sparse;
                    EXPECT_NEAR(amb.colour.at(x, y, 0), 60 / 255.f, 1e-6);
                }
            } else {
                EXPECT_EQ(wa, 0.f);
            }
        }
    EXPECT_GT(sparse, 1000u);
}

TEST(InverseMapping, UvRasterisationIsReusedForTheSameLayout) {
    Mapped m;
    auto again = texelSurface(m.mesh, 256, 256);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->uv.get(), m.surface.uv.get());
    EXPECT_EQ(again->coveredCount, m.surface.coveredCount);
    core::Mesh moved = m.mesh;  // positions do not matter, the layout does
    for (auto& p : moved.positions) p *= 1.1f;
    EXPECT_EQ(texelSurface(moved, 256, 256)->uv.get(), m.surface.uv.get());
    core::Mesh other = m.mesh;
    other.uvs[0].x() += 0.01f;
    EXPECT_NE(texelSurface(other, 256, 256)->uv.get(), m.surface.uv.get());
    EXPECT_NE(texelSurface(m.mesh, 128, 128)->uv.get(), m.surface.uv.get());
    // Several sizes of one layout stay cached side by side (the atlas follows the photographs):
    // a capture at another size does not evict them.
    const auto small = texelSurface(m.mesh, 64, 64)->uv;
    EXPECT_EQ(texelSurface(m.mesh, 256, 256)->uv.get(), m.surface.uv.get());
    EXPECT_EQ(texelSurface(m.mesh, 64, 64)->uv.get(), small.get());
}

TEST(InverseMapping, CorrectionWarpMovesThePhotoLookupOnly) {
    // A photo with a horizontal ramp, and the same photo shifted right by 3 px: sampling the
    // shifted photo at projection + (3, 0) must give the original's samples, with the same
    // visibility (weights) — the warp moves the lookup, not the geometry.
    Mapped m;
    core::Image8 ramp(400, 300, 3), shifted(400, 300, 3);
    for (int y = 0; y < 300; ++y)
        for (int x = 0; x < 400; ++x)
            for (int c = 0; c < 3; ++c) {
                ramp.at(x, y, c) = static_cast<std::uint8_t>((x * 7 + y * 3 + c * 40) % 256);
                const int xs = std::max(0, x - 3);
                shifted.at(x, y, c) = static_cast<std::uint8_t>((xs * 7 + y * 3 + c * 40) % 256);
            }
    const PixelOffset warp = [](const Eigen::Vector2d&) { return Eigen::Vector2d(3.0, 0.0); };
    auto plain = inverseMapViews(m.mesh, m.surface, {ViewImages{&m.view, {&ramp}}});
    auto warped = inverseMapViews(m.mesh, m.surface, {ViewImages{&m.view, {&shifted}, &warp}});
    ASSERT_TRUE(plain.ok() && warped.ok());
    const ViewTexture &a = (*plain)[0].texture, &b = (*warped)[0].texture;
    std::size_t compared = 0, differentFromUnwarped = 0;
    auto unwarped = inverseMapViews(m.mesh, m.surface, {ViewImages{&m.view, {&shifted}}});
    ASSERT_TRUE(unwarped.ok());
    for (std::size_t i = 0; i < a.weight.size(); ++i) {
        if (a.weight.data[i] <= 0 || b.weight.data[i] <= 0) continue;
        EXPECT_EQ(a.weight.data[i], b.weight.data[i]);
        // The ramp wraps every 256/7 px; skip texels whose 2×2 footprint straddles a wrap.
        const float va = a.colour.data[i * 3], vb = b.colour.data[i * 3];
        if (std::abs(va - vb) > 0.5f) continue;
        ++compared;
        EXPECT_NEAR(va, vb, 1e-4f) << "texel " << i;
        differentFromUnwarped +=
            std::abs((*unwarped)[0].texture.colour.data[i * 3] - vb) > 10 / 255.f;
    }
    EXPECT_GT(compared, 5000u);
    EXPECT_GT(differentFromUnwarped, compared / 2);  // the warp did change the lookup
}

TEST(InverseMapping, ForegroundMaskZeroesTexelsOverBackgroundPixels) {
    // Mask out the photo's left half (x < 200) and a small square; without erosion, texels
    // whose bilinear 2×2 footprint touches a masked pixel get weight 0, all others keep their
    // weight and colour exactly.
    Mapped m;
    core::Image8 ramp(400, 300, 3);
    for (int y = 0; y < 300; ++y)
        for (int x = 0; x < 400; ++x)
            for (int c = 0; c < 3; ++c)
                ramp.at(x, y, c) = static_cast<std::uint8_t>((x + 2 * y + 50 * c) % 256);
    core::Image8 mask(400, 300, 1, 255);
    for (int y = 0; y < 300; ++y)
        for (int x = 0; x < 400; ++x)
            if (x < 200 || (x >= 250 && x < 270 && y >= 140 && y < 160)) mask.at(x, y, 0) = 0;
    auto plain = inverseMapViews(m.mesh, m.surface, {ViewImages{&m.view, {&ramp}}});
    ViewImages masked{&m.view, {&ramp}};
    masked.foreground = &mask;
    InverseMappingOptions noErosion;
    noErosion.foregroundErodePx = 0;
    auto withMask = inverseMapViews(m.mesh, m.surface, {masked}, noErosion);
    ASSERT_TRUE(plain.ok() && withMask.ok());
    const ViewTexture &a = (*plain)[0].texture, &b = (*withMask)[0].texture;
    std::size_t zeroed = 0, kept = 0;
    for (std::size_t i = 0; i < a.weight.size(); ++i) {
        if (a.weight.data[i] <= 0) {
            EXPECT_EQ(b.weight.data[i], 0.f);
            continue;
        }
        const Eigen::Vector2d px = m.view.project(m.surface.point(m.mesh, i).cast<double>());
        const int fx = static_cast<int>(std::floor(px.x())),
                  fy = static_cast<int>(std::floor(px.y()));
        // Float vs double projection: skip texels within 0.01 px of a pixel boundary.
        const double ex = std::abs(px.x() - std::round(px.x())),
                     ey = std::abs(px.y() - std::round(px.y()));
        if (ex < 0.01 || ey < 0.01) continue;
        const bool touchesMasked = !mask.at(fx, fy, 0) || !mask.at(fx + 1, fy, 0) ||
                                   !mask.at(fx, fy + 1, 0) || !mask.at(fx + 1, fy + 1, 0);
        if (touchesMasked) {
            ++zeroed;
            EXPECT_EQ(b.weight.data[i], 0.f) << "texel " << i << " over a masked pixel";
        } else {
            ++kept;
            EXPECT_EQ(b.weight.data[i], a.weight.data[i]);
            for (int c = 0; c < 3; ++c)
                EXPECT_EQ(b.colour.data[i * 3 + c], a.colour.data[i * 3 + c]);
        }
    }
    EXPECT_GT(zeroed, 3000u);
    EXPECT_GT(kept, 3000u);

    // A null mask is today's behaviour; a mask of the wrong size or channels is an error that
    // names the view.
    ViewImages none{&m.view, {&ramp}};
    none.foreground = nullptr;
    auto same = inverseMapViews(m.mesh, m.surface, {none}, noErosion);
    ASSERT_TRUE(same.ok());
    EXPECT_EQ((*same)[0].texture.weight.data, a.weight.data);
    EXPECT_EQ((*same)[0].texture.colour.data, a.colour.data);
    core::Image8 small(200, 150, 1, 255), rgb(400, 300, 3, 255);
    for (const core::Image8* bad : {&small, &rgb}) {
        ViewImages vi{&m.view, {&ramp}};
        vi.foreground = bad;
        auto r = inverseMapViews(m.mesh, m.surface, {vi}, noErosion);
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().code, Errc::BadInput);
        EXPECT_NE(r.error().message.find("foreground mask for view 'front'"), std::string::npos)
            << r.error().message;
    }
}

TEST(InverseMapping, ErodedMaskKeepsEverySampleAwayFromTheOutline) {
    // A disc-shaped head mask smaller than the mesh's projection: with the default erosion
    // (foregroundErodePx = 2) the recorded footprint lies inside the mask and keeps 2 px from
    // its outline; every pixel it holds was read by an accepted sample.
    Mapped m;
    core::Image8 mask(400, 300, 1, 0);
    cv::Mat mm(300, 400, CV_8UC1, mask.data.data());
    cv::circle(mm, cv::Point(200, 150), 60, cv::Scalar(255), cv::FILLED);
    ViewImages vi{&m.view, {&m.image}};
    vi.foreground = &mask;
    InverseMappingOptions o;
    o.recordFootprint = true;
    auto r = inverseMapViews(m.mesh, m.surface, {vi}, o);
    ASSERT_TRUE(r.ok());
    const core::Image8& fp = (*r)[0].footprint;
    ASSERT_EQ(fp.width, 400);
    ASSERT_EQ(fp.height, 300);
    std::size_t read = 0, nearOutline = 0, outside = 0;
    for (int y = 0; y < 300; ++y)
        for (int x = 0; x < 400; ++x) {
            if (!fp.at(x, y, 0)) continue;
            ++read;
            const double r2 = std::hypot(x - 200.0, y - 150.0);
            outside += !mask.at(x, y, 0);
            nearOutline += r2 > 60.0 - 1.0;
        }
    EXPECT_GT(read, 5000u);
    EXPECT_EQ(outside, 0u);
    EXPECT_EQ(nearOutline, 0u);
    // Without a record the footprint stays empty.
    auto plain = inverseMapViews(m.mesh, m.surface, {vi});
    ASSERT_TRUE(plain.ok());
    EXPECT_TRUE((*plain)[0].footprint.empty());
}

TEST(InverseMapping, MirrorInsideThePassEqualsMirrorFillAfterIt) {
    // A profile camera sees one side; mirroring each row inside the mapping pass must give
    // exactly what mirrorFill gives on the finished texture, with the same `direct` flags.
    Mapped m;
    const core::View profile = core::View::orthographic(
        "profile", 400, 300, core::View::profileRotation(core::ProfileSide::Left), 1.0,
        Eigen::Vector3d(0, 20, 0), 200.0, 150.0);
    core::Image8 photo(400, 300, 3);
    for (int y = 0; y < 300; ++y)
        for (int x = 0; x < 400; ++x)
            for (int c = 0; c < 3; ++c)
                photo.at(x, y, c) = static_cast<std::uint8_t>((x * 3 + y * 5 + c * 40) % 256);
    const std::vector<ViewImages> views{ViewImages{&m.view, {&m.image}},
                                        ViewImages{&profile, {&photo}}};
    auto plain = inverseMapViews(m.mesh, m.surface, views);
    InverseMappingOptions o;
    o.mirrorView = 1;
    auto inside = inverseMapViews(m.mesh, m.surface, views, o);
    ASSERT_TRUE(plain.ok() && inside.ok());
    ViewTexture after = (*plain)[1].texture;
    std::vector<std::uint8_t> direct;
    mirrorFill(after, &direct, 2);
    const ViewTexture& got = (*inside)[1].texture;
    EXPECT_EQ(got.weight.data, after.weight.data);
    EXPECT_EQ(got.colour.data, after.colour.data);
    EXPECT_EQ((*inside)[1].direct, direct);
    EXPECT_TRUE((*plain)[1].direct.empty());
    // The front is not mirrored; the fill did something (unseen texels took the mirror's).
    EXPECT_EQ((*inside)[0].texture.weight.data, (*plain)[0].texture.weight.data);
    EXPECT_NE(after.weight.data, (*plain)[1].texture.weight.data);
}

TEST(InverseMapping, ATexelsSampleDoesNotDependOnItsNeighbours) {
    // Texels are mapped in groups of four lanes: clearing the coverage of some texels must
    // leave every other texel's weight and colour exactly as they were, also in the last,
    // partial group of a row (254 columns).
    core::Mesh mesh = headbooth::texture_test::sceneMesh(96, 72);
    const core::View view = core::View::orthographic("front", 400, 300, core::View::frontRotation(),
                                                     1.0, Eigen::Vector3d(0, 20, 0), 200.0, 150.0);
    core::Image8 photo(400, 300, 3);
    for (int y = 0; y < 300; ++y)
        for (int x = 0; x < 400; ++x)
            for (int c = 0; c < 3; ++c)
                photo.at(x, y, c) = static_cast<std::uint8_t>((x * 7 + y * 3 + c * 50) % 256);
    auto full = texelSurface(mesh, 254, 254);
    ASSERT_TRUE(full.ok());
    TexelSurface sparse = *full;
    for (std::size_t i = 0; i < sparse.covered.size(); ++i)
        if (i % 3 == 1 || i % 7 == 0) sparse.covered[i] = 0;
    auto a = inverseMap(mesh, *full, view, {&photo});
    auto b = inverseMap(mesh, sparse, view, {&photo});
    ASSERT_TRUE(a.ok() && b.ok());
    const ViewTexture &ta = (*a)[0], &tb = (*b)[0];
    std::size_t kept = 0, seen = 0;
    for (std::size_t i = 0; i < sparse.covered.size(); ++i) {
        if (!sparse.covered[i]) {
            EXPECT_EQ(tb.weight.data[i], 0.f);
            continue;
        }
        ++kept;
        seen += ta.weight.data[i] > 0;
        ASSERT_EQ(tb.weight.data[i], ta.weight.data[i]) << "texel " << i;
        for (int c = 0; c < 3; ++c) ASSERT_EQ(tb.colour.data[i * 3 + c], ta.colour.data[i * 3 + c]);
    }
    EXPECT_GT(kept, 10000u);
    EXPECT_GT(seen, 5000u);
}

TEST(InverseMapping, TexelsFacingTheCameraOutsideItsFrameAreFlagged) {
    // The same camera with its photograph cut below row 170 of 300: a texel is flagged beyond
    // the frame exactly when its surface faces the camera and projects below the last row;
    // flagged texels have no sample, the uncut photograph flags none. Orthographic, and a
    // pinhole camera 700 mm away (the direction to the camera varies over the head).
    Mapped m;
    const core::View* ortho = &m.view;
    const core::View pinhole = core::View::pinhole("front", 400, 300, core::View::frontRotation(),
                                                   400.0, Eigen::Vector3d(0, 20, 0), 700.0);
    for (const core::View* full : {ortho, &pinhole}) {
        SCOPED_TRACE(full == ortho ? "orthographic" : "pinhole");
        core::View cut = *full;
        cut.height = 170;
        core::Image8 top(400, 170, 3, 128);
        auto whole = inverseMapViews(m.mesh, m.surface, {ViewImages{full, {&m.image}}});
        auto cropped = inverseMapViews(m.mesh, m.surface, {ViewImages{&cut, {&top}}});
        ASSERT_TRUE(whole.ok() && cropped.ok());
        const MappedView& w = (*whole)[0];
        const MappedView& c = (*cropped)[0];
        EXPECT_EQ(std::count(w.beyondFrame.begin(), w.beyondFrame.end(), 1), 0);
        std::size_t flagged = 0, inFrame = 0;
        for (std::size_t i = 0; i < c.beyondFrame.size(); ++i) {
            if (!m.surface.covered[i]) {
                EXPECT_EQ(c.beyondFrame[i], 0);
                continue;
            }
            const Eigen::Vector3d p = m.surface.point(m.mesh, i).cast<double>();
            const double facing = m.surface.normal(m.mesh, i).cast<double>().normalized().dot(
                cut.directionToCamera(p));
            const double y = cut.project(p).y();
            if (std::abs(facing) < 1e-3 || std::abs(y - 169.0) < 0.01) continue;  // float vs double
            const bool expected = facing > 0 && y > 169.0;
            EXPECT_EQ(c.beyondFrame[i], expected ? 1 : 0) << "texel " << i << " y " << y;
            if (expected) {
                ++flagged;
                EXPECT_EQ(c.texture.weight.data[i], 0.f);
            } else if (facing > 0) {
                ++inFrame;
            }
        }
        EXPECT_GT(flagged, 1000u);
        EXPECT_GT(inFrame, 1000u);
    }
}

TEST(AtlasSize, FollowsThePhotographsDetailOnTheFace) {
    // The ellipsoid's face (radii 75 × 112 mm) spans about 470 × 350 mm per unit of UV: at
    // k px/mm it needs about √2 · 400 · k ≈ 570 · k texels of edge. Scales well inside the
    // power-of-two steps give the next power of two, clamped to [minSize, maxSize].
    const core::Mesh mesh = headbooth::texture_test::sceneMesh(96, 72);
    auto sizeAt = [&](double pxPerMm, int maxSize) {
        const core::View v = core::View::orthographic("front", 1600, 1200,
                                                      core::View::frontRotation(), pxPerMm,
                                                      Eigen::Vector3d(0, 20, 0), 800.0, 600.0);
        return atlasSizeForView(mesh, v, maxSize);
    };
    EXPECT_EQ(sizeAt(0.6, 8192), 512);
    EXPECT_EQ(sizeAt(1.4, 8192), 1024);
    EXPECT_EQ(sizeAt(2.8, 8192), 2048);
    EXPECT_EQ(sizeAt(5.6, 8192), 4096);
    EXPECT_EQ(sizeAt(5.6, 2048), 2048);  // never above the configured size
    EXPECT_EQ(sizeAt(0.2, 8192), 512);   // never below the minimum
    // A pinhole camera 1 m from the head's centre with f = 1200 px sees the face (≈ 0.9 m
    // away) at ≈ 1.35 px/mm.
    const core::View persp = core::View::pinhole("front", 1600, 1200, core::View::frontRotation(),
                                                 1200.0, Eigen::Vector3d(0, 20, 0), 1000.0);
    EXPECT_EQ(atlasSizeForView(mesh, persp, 8192), 1024);
    // No texture layout: the configured size.
    core::Mesh bare = mesh;
    bare.uvs.clear();
    EXPECT_EQ(atlasSizeForView(bare, persp, 2048), 2048);
}

TEST(AtlasSize, SizeDependentParametersFollowTheEdge) {
    TextureParams p;
    const float height = p.normalHeightScale;
    const int lod = p.merge.minLodRegion;
    setAtlasSize(p, 1024);
    EXPECT_EQ(p.width, 1024);
    EXPECT_EQ(p.height, 1024);
    EXPECT_FLOAT_EQ(p.normalHeightScale, height / 2);  // a texel step spans twice the surface
    EXPECT_EQ(p.merge.minLodRegion, lod / 4);          // the same area in texels
    setAtlasSize(p, 2048);
    EXPECT_FLOAT_EQ(p.normalHeightScale, height);
    EXPECT_EQ(p.merge.minLodRegion, lod);
    setAtlasSize(p, 4096);
    EXPECT_FLOAT_EQ(p.normalHeightScale, 2 * height);
    EXPECT_EQ(p.merge.minLodRegion, 4 * lod);
    setAtlasSize(p, 256);
    EXPECT_EQ(p.merge.minLodRegion, 16);  // the floor: a region of a few texels is noise
}

TEST(AtlasSize, CandidatesAreWhatTheChoiceCanReturn) {
    EXPECT_EQ(atlasSizeCandidates(2048), (std::vector<int>{2048, 1024, 512}));
    EXPECT_EQ(atlasSizeCandidates(256), (std::vector<int>{256}));  // below the minimum: as set
    EXPECT_EQ(atlasSizeCandidates(8192, 1024), (std::vector<int>{8192, 4096, 2048, 1024}));
}
