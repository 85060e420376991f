#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "headbooth/pipeline/core/rasterizer.h"

using namespace headbooth::pipeline::core;

namespace {

// A mesh whose UVs are pixel-space points scaled to a W×H raster: rasterizeUv then acts as a
// plain 2D rasterizer with overlap counting. Raster point (x, y) (integer = texel centre) is
// UV ((x + 0.5)/W, 1 − (y + 0.5)/H).
Mesh planar(const std::vector<Eigen::Vector2d>& pts, const std::vector<Triangle>& tris, int w,
            int h) {
    Mesh m;
    for (const auto& p : pts) {
        m.positions.emplace_back(float(p.x()), float(p.y()), 0.0f);
        m.uvs.emplace_back(float((p.x() + 0.5) / w), float(1.0 - (p.y() + 0.5) / h));
    }
    m.triangles = tris;
    return m;
}

std::size_t covered(const CoverageBuffer& b) {
    std::size_t n = 0;
    for (auto t : b.triangle) n += t != kNoTriangle;
    return n;
}

// Unit-radius UV sphere (outward CCW winding) with `rings` latitude bands, `segs` longitudes.
Mesh sphere(float radius, int rings, int segs) {
    Mesh m;
    for (int i = 0; i <= rings; ++i) {
        const double th = std::numbers::pi * i / rings;
        for (int j = 0; j < segs; ++j) {
            const double ph = 2 * std::numbers::pi * j / segs;
            m.positions.emplace_back(float(radius * std::sin(th) * std::sin(ph)),
                                     float(radius * std::cos(th)),
                                     float(radius * std::sin(th) * std::cos(ph)));
        }
    }
    auto id = [&](int i, int j) { return std::int32_t(i * segs + (j % segs)); };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segs; ++j) {
            // Looking from outside, (i, j) → (i+1, j) → (i+1, j+1) runs counter-clockwise.
            if (i > 0) m.triangles.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
            if (i < rings - 1)
                m.triangles.push_back({id(i, j + 1), id(i + 1, j), id(i + 1, j + 1)});
        }
    return m;
}

View frontOrtho(int w, int h, double pxPerMm) {
    return View::orthographic("front", w, h, View::frontRotation(), pxPerMm, {0, 0, 0}, w / 2.0,
                              h / 2.0);
}

}  // namespace

TEST(Rasterizer, FanAroundAPointHasNoCrackAndNoOverlap) {
    // 37 triangles around a centre that sits exactly on a sample, with rim vertices on sample
    // points too, so many samples fall exactly on shared edges.
    const int W = 64, H = 64;
    std::vector<Eigen::Vector2d> pts{{32, 32}};
    std::vector<Triangle> tris;
    const int n = 37;
    for (int k = 0; k < n; ++k) {
        const double a = 2 * std::numbers::pi * k / n;
        pts.emplace_back(std::round(32 + 28 * std::cos(a)), std::round(32 + 28 * std::sin(a)));
    }
    for (int k = 0; k < n; ++k) tris.push_back({0, 1 + k, 1 + (k + 1) % n});
    const Mesh m = planar(pts, tris, W, H);
    const UvBuffer b = rasterizeUv(m, W, H);
    EXPECT_EQ(b.overlaps, 0u);
    // Every sample strictly inside the rim polygon is covered (no cracks): check with an exact
    // point-in-polygon test on samples not on the rim boundary.
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            int winding = 0;
            bool onRim = false;
            for (int k = 0; k < n; ++k) {
                const auto& p = pts[1 + k];
                const auto& q = pts[1 + (k + 1) % n];
                const double cr = (q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x());
                if (cr == 0 && x >= std::min(p.x(), q.x()) && x <= std::max(p.x(), q.x()) &&
                    y >= std::min(p.y(), q.y()) && y <= std::max(p.y(), q.y()))
                    onRim = true;
                if (p.y() <= y && q.y() > y && cr > 0) ++winding;
                if (p.y() > y && q.y() <= y && cr < 0) --winding;
            }
            if (onRim) continue;
            EXPECT_EQ(b.triangleAt(x, y) != kNoTriangle, winding != 0) << x << "," << y;
        }
}

TEST(Rasterizer, GridOfQuadsCoversEverySampleExactlyOnce) {
    // Quads whose corners lie exactly on samples: the grid covers the rectangle and the
    // diagonals and shared sides are each owned once. Both diagonal directions are used.
    const int W = 80, H = 60, step = 5;
    std::vector<Eigen::Vector2d> pts;
    const int nx = 15, ny = 11;  // corners x 4..79, y 4..53.5
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) pts.emplace_back(4 + i * step, 4 + j * step * 0.9);
    std::vector<Triangle> tris;
    auto id = [&](int i, int j) { return std::int32_t(j * (nx + 1) + i); };
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            if ((i + j) % 2) {
                tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
                tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
            } else {
                tris.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
                tris.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
            }
        }
    const UvBuffer b = rasterizeUv(planar(pts, tris, W, H), W, H);
    EXPECT_EQ(b.overlaps, 0u);
    // The union is the rectangle [4, 79] × [4, 53.5]; top-left rule: left and top sides
    // included, right and bottom sides excluded.
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const bool inside = x >= 4 && x < 79 && y >= 4 && y < 53.5;
            EXPECT_EQ(b.triangleAt(x, y) != kNoTriangle, inside) << x << "," << y;
        }
}

TEST(Rasterizer, RandomSharedEdgesPartitionTheSamples) {
    // Random points (many exactly on sample positions) triangulated as a perturbed grid: the
    // triangles tile a polygon, so summed coverage equals union coverage and no sample is
    // claimed twice, for several thread counts.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> jitter(-1.9, 1.9);
    std::bernoulli_distribution onSample(0.5);
    const int W = 128, H = 96, nx = 20, ny = 15;
    std::vector<Eigen::Vector2d> pts;
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            Eigen::Vector2d p(4 + i * 6.0, 4 + j * 6.0);
            if (i > 0 && i < nx && j > 0 && j < ny) {
                p += Eigen::Vector2d(jitter(rng), jitter(rng));
                if (onSample(rng)) p = p.array().round();
            }
            pts.push_back(p);
        }
    std::vector<Triangle> tris;
    auto id = [&](int i, int j) { return std::int32_t(j * (nx + 1) + i); };
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    const Mesh m = planar(pts, tris, W, H);
    const UvBuffer one = rasterizeUv(m, W, H, {.cullBackFaces = false, .threads = 1});
    EXPECT_EQ(one.overlaps, 0u);
    // Union of the tiling = the outer rectangle [4, 124) × [4, 94) (its sides are straight).
    std::size_t expected = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) expected += (x >= 4 && x < 124 && y >= 4 && y < 94);
    EXPECT_EQ(covered(one), expected);
    for (int threads : {2, 5}) {
        const UvBuffer b = rasterizeUv(m, W, H, {.cullBackFaces = false, .threads = threads});
        EXPECT_EQ(b.triangle, one.triangle) << threads;
        EXPECT_EQ(b.overlaps, 0u);
    }
}

TEST(Rasterizer, UvOverlapIsCounted) {
    const int W = 32, H = 32;
    std::vector<Eigen::Vector2d> pts{{2, 2}, {30, 2}, {2, 30}, {10, 10}, {28, 10}, {10, 28}};
    const Mesh m = planar(pts, {{0, 1, 2}, {3, 4, 5}}, W, H);
    const UvBuffer b = rasterizeUv(m, W, H);
    // The second triangle's corner region x ≥ 10, y ≥ 10, x + y < 32 overlaps the first one.
    std::size_t expected = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const bool inFirst = x >= 2 && y >= 2 && x + y < 32;
            const bool inSecond = x >= 10 && y >= 10 && x + y < 38;
            expected += inFirst && inSecond;
        }
    EXPECT_GT(expected, 10u);
    EXPECT_EQ(b.overlaps, expected);
}

TEST(Rasterizer, UvBarycentricsReproduceTheUv) {
    const int W = 256, H = 128;
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.uvs = {{0.1f, 0.2f}, {0.9f, 0.3f}, {0.4f, 0.95f}};
    m.triangles = {{0, 1, 2}};
    const UvBuffer b = rasterizeUv(m, W, H);
    ASSERT_GT(covered(b), 1000u);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (b.triangleAt(x, y) == kNoTriangle) continue;
            const auto& w = b.baryAt(x, y);
            const Vec2f uv = (1 - w.x() - w.y()) * m.uvs[0] + w.x() * m.uvs[1] + w.y() * m.uvs[2];
            // Exact up to the 1/256-texel vertex snapping.
            EXPECT_NEAR(uv.x(), (x + 0.5) / W, 3e-5);
            EXPECT_NEAR(uv.y(), 1 - (y + 0.5) / H, 3e-5);
        }
}

TEST(Rasterizer, SphereSilhouetteMatchesTheDisc) {
    // Reference render: an orthographic sphere of radius 40 mm at 5 px/mm is a disc of radius
    // 200 px; the inscribed polygon loses a little at the rim (≤ 1 − cos(π/segs)).
    const int W = 640, H = 480;
    const Mesh s = sphere(40, 96, 192);
    const ViewBuffer b = rasterizeView(s, frontOrtho(W, H, 5.0));
    const double n = double(covered(b));
    const double disc = std::numbers::pi * 200.0 * 200.0;
    EXPECT_NEAR(n / disc, 1.0, 0.003);
    // Every covered pixel lies in the disc, every pixel well inside the disc is covered.
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double r = std::hypot(x - W / 2.0, y - H / 2.0);
            const bool c = b.triangleAt(x, y) != kNoTriangle;
            if (r > 200.0) {
                EXPECT_FALSE(c) << x << "," << y;
            }
            if (r < 199.0) {
                EXPECT_TRUE(c) << x << "," << y;
            }
        }
    // Depth on the visible hemisphere: camera 1 m in front of the centre, z = 1000 − √(R² − ρ²).
    for (int y = 40; y < H - 40; y += 17)
        for (int x = 120; x < W - 120; x += 13) {
            const double rho = std::hypot(x - W / 2.0, y - H / 2.0) / 5.0;
            if (rho > 36) continue;
            EXPECT_NEAR(b.depthAt(x, y), 1000 - std::sqrt(1600 - rho * rho), 0.15) << x << "," << y;
        }
    const Image8 mask = silhouette(b);
    std::size_t white = 0;
    for (auto v : mask.data) white += v == 255;
    EXPECT_EQ(white, covered(b));
}

TEST(Rasterizer, CubeHasExactCoverageAndCulling) {
    // Axis-aligned cube of side 20 mm at 4 px/mm: its front face is exactly an 80×80 px square
    // (top-left rule: pixel centres on the left/top sides in, right/bottom out).
    Mesh cube;
    for (int i = 0; i < 8; ++i)
        cube.positions.emplace_back(i & 1 ? 10.f : -10.f, i & 2 ? 10.f : -10.f,
                                    i & 4 ? 10.f : -10.f);
    cube.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                      {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
    const ViewBuffer b = rasterizeView(cube, frontOrtho(200, 200, 4.0));
    EXPECT_EQ(covered(b), 80u * 80u);
    for (int y = 0; y < 200; ++y)
        for (int x = 0; x < 200; ++x) {
            const std::int32_t t = b.triangleAt(x, y);
            if (t == kNoTriangle) continue;
            EXPECT_TRUE(t == 2 || t == 3) << "only the +Z face is visible, got " << t;
            EXPECT_FLOAT_EQ(b.depthAt(x, y), 990.f);
        }
    // Without culling the depth test still keeps the near face.
    const ViewBuffer nc = rasterizeView(cube, frontOrtho(200, 200, 4.0), {.cullBackFaces = false});
    EXPECT_EQ(nc.triangle, b.triangle);
    // Reversed winding (inside out): the near face is culled and the far face's inside shows.
    Mesh inside = cube;
    for (auto& t : inside.triangles) std::swap(t[1], t[2]);
    const ViewBuffer in = rasterizeView(inside, frontOrtho(200, 200, 4.0));
    EXPECT_EQ(covered(in), 80u * 80u);
    for (std::size_t i = 0; i < in.triangle.size(); ++i)
        if (in.triangle[i] != kNoTriangle) {
            EXPECT_TRUE(in.triangle[i] == 0 || in.triangle[i] == 1);
            EXPECT_FLOAT_EQ(in.depth[i], 1010.f);
        }
}

TEST(Rasterizer, DepthTestKeepsTheNearestSurface) {
    // Two crossing front-facing quads: the one with larger Z is nearer to the front camera.
    Mesh m;
    m.positions = {{-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0},
                   {-5, -5, -5},  {15, -5, 5},  {15, 15, 5}, {-5, 15, -5}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
    const View v = frontOrtho(200, 200, 4.0);
    const ViewBuffer b = rasterizeView(m, v);
    for (int y = 0; y < 200; ++y)
        for (int x = 0; x < 200; ++x) {
            const std::int32_t t = b.triangleAt(x, y);
            if (t == kNoTriangle) continue;
            const double X = (x - 100) / 4.0, Y = -(y - 100) / 4.0;
            // Strictly inside both (pixels on a quad's border may go to either by the fill rule).
            const bool inA = X > -10 && X < 10 && Y > -10 && Y < 10;
            const bool inB = X > -5 && X < 15 && Y > -5 && Y < 15;
            const double zB = X * 0.5 - 2.5;  // plane of the second quad
            if (inA && inB && std::abs(zB) > 0.1) {
                EXPECT_EQ(t >= 2, zB > 0) << x << "," << y;
            }
            if (t >= 2) {
                EXPECT_NEAR(b.depthAt(x, y), 1000 - zB, 1e-3);
            }
        }
}

TEST(Rasterizer, PinholeBarycentricsArePerspectiveCorrect) {
    // A slanted quad seen by a pinhole camera: the interpolated 3D point (from perspective-
    // correct barycentrics) must lie on the camera ray through the pixel centre, and the depth
    // must be that point's camera depth. Affine interpolation would miss by millimetres.
    Mesh m;
    m.positions = {{-60, -60, -80}, {60, -60, 80}, {60, 60, 80}, {-60, 60, -80}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    const View v = View::pinhole("front", 320, 240, View::frontRotation(), 400.0, {0, 0, 0}, 300.0);
    const ViewBuffer b = rasterizeView(m, v);
    std::size_t n = 0;
    double depthSpread = 0;
    for (int y = 0; y < 240; y += 3)
        for (int x = 0; x < 320; x += 3) {
            const std::int32_t t = b.triangleAt(x, y);
            if (t == kNoTriangle) continue;
            ++n;
            const Triangle& tri = m.triangles[t];
            const auto& w = b.baryAt(x, y);
            const Eigen::Vector3d P = ((1 - w.x() - w.y()) * m.positions[tri[0]] +
                                       w.x() * m.positions[tri[1]] + w.y() * m.positions[tri[2]])
                                          .cast<double>();
            const Eigen::Vector2d px = v.project(P);
            // Vertices snap to 1/256 px, so the reconstruction is exact to a few thousandths.
            EXPECT_NEAR(px.x(), x, 5e-3);
            EXPECT_NEAR(px.y(), y, 5e-3);
            EXPECT_NEAR(b.depthAt(x, y), v.depth(P), 1e-2);
            depthSpread = std::max(depthSpread, std::abs(v.depth(P) - 300.0));
        }
    EXPECT_GT(n, 2000u);
    EXPECT_GT(depthSpread, 40.0);  // the quad really is slanted in depth
}

TEST(Rasterizer, ThreadCountDoesNotChangeTheResult) {
    const Mesh s = sphere(40, 40, 80);
    const View v = View::pinhole("front", 300, 200, View::frontRotation(), 500.0, {3, 2, 0}, 400.0);
    const ViewBuffer a = rasterizeView(s, v, {.cullBackFaces = true, .threads = 1});
    const ViewBuffer b = rasterizeView(s, v, {.cullBackFaces = true, .threads = 3});
    EXPECT_EQ(a.triangle, b.triangle);
    EXPECT_EQ(a.depth, b.depth);
    EXPECT_GT(covered(a), 5000u);
}

TEST(Rasterizer, EmptyInputsGiveEmptyBuffers) {
    Mesh none;
    const ViewBuffer b = rasterizeView(none, frontOrtho(10, 10, 1.0));
    EXPECT_EQ(covered(b), 0u);
    const UvBuffer u = rasterizeUv(none, 8, 8);
    EXPECT_EQ(u.triangle.size(), 64u);
    EXPECT_EQ(covered(u), 0u);
}
