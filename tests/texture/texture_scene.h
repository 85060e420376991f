#pragma once
// A self-contained textured head for texture tests and benchmarks (until/besides the synth
// fixtures): an ellipsoid (head frame, mm) with a nose bump, the docs/architecture.md §3
// cylindrical UV layout, a ground-truth atlas with fine detail, and front/profile renders under a
// flash at the camera plus ambient light that differ per view (Lempitsky et al. §3.5's model), with
// sensor noise.

#include <cmath>
#include <cstdint>
#include <random>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/view.h"

namespace headbooth::texture_test {

using namespace headbooth::pipeline;

inline core::Mesh sceneMesh(int segments = 256, int rings = 192) {
    core::Mesh m;
    const float kPi = 3.14159265358979f;
    const core::Vec3f radii(75.0f, 112.0f, 95.0f);
    for (int r = 0; r <= rings; ++r) {
        const float v = static_cast<float>(r) / rings;
        const float theta = kPi * (1.0f - v);
        for (int s = 0; s <= segments; ++s) {
            const float u = static_cast<float>(s) / segments;
            const float phi = (u - 0.5f) * 2.0f * kPi;
            const core::Vec3f dir(std::sin(theta) * std::sin(phi), std::cos(theta),
                                  std::sin(theta) * std::cos(phi));
            core::Vec3f p = dir.cwiseProduct(radii);
            // Nose: a ridge bump on the front below the middle (pushes +Z), so that its sides
            // are better seen by the profile camera (Lempitsky et al. Fig. 8).
            const float dphi = phi / 0.16f, dth = (theta - 1.75f) / 0.22f;
            p.z() += 24.f * std::exp(-dphi * dphi - dth * dth);
            m.positions.push_back(p + core::Vec3f(0, 20, 0));
            m.uvs.emplace_back(u, v);
        }
    }
    const int stride = segments + 1;
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const int a = r * stride + s, b = a + 1, c = a + stride, d = c + 1;
            if (r != 0) m.triangles.emplace_back(a, b, d);
            if (r != rings - 1) m.triangles.emplace_back(a, d, c);
        }
    m.recomputeNormals();
    return m;
}

inline std::uint32_t hash2(int x, int y) {
    std::uint32_t h =
        static_cast<std::uint32_t>(x) * 374761393u + static_cast<std::uint32_t>(y) * 668265263u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return h ^ (h >> 16);
}

/// Ground-truth albedo atlas: skin with blotches, hair on top, eyes/mouth marks, and fine
/// texel-scale detail (pores) so that blur shows in the detail-retention metric.
inline core::Image8 sceneTexture(int size) {
    core::Image8 img(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const float u = (x + 0.5f) / size, v = 1.f - (y + 0.5f) / size;
            float r = 0.78f, g = 0.60f, b = 0.50f;
            const float blotch = 0.05f * std::sin(u * 40.f) * std::sin(v * 33.f) +
                                 0.03f * std::sin(u * 97.f + v * 61.f);
            r += blotch, g += blotch * 0.8f, b += blotch * 0.6f;
            if (v > 0.78f) r = 0.30f, g = 0.22f, b = 0.16f;  // hair
            const float du = (u - 0.5f), ex = std::abs(du) - 0.055f, ey = v - 0.58f;
            if (ex * ex / 0.0004f + ey * ey / 0.0001f < 1.f) r = 0.25f, g = 0.2f, b = 0.2f;
            const float my = v - 0.38f;
            if (du * du / 0.003f + my * my / 0.00008f < 1.f) r = 0.65f, g = 0.3f, b = 0.3f;
            // Fine detail: ±0.04 at ~4-texel scale (per 2048² texel).
            const int cell = std::max(1, size / 512);
            const float n = ((hash2(x / cell, y / cell) & 1023) / 1023.f - 0.5f) * 0.08f;
            auto q = [](float c) {
                return static_cast<std::uint8_t>(std::clamp(std::lround(c * 255.f), 0L, 255L));
            };
            img.at(x, y, 0) = q(r + n);
            img.at(x, y, 1) = q(g + n);
            img.at(x, y, 2) = q(b + n);
        }
    return img;
}

struct Lighting {
    float flash = 0.7f;
    float ambient = 0.3f;
    std::array<float, 3> tint{1.f, 1.f, 1.f};  ///< camera white balance
};

/// Renders albedo × (flash·(n·v) + ambient) · tint through the view, background grey, with
/// Gaussian sensor noise σ (in 1/255).
inline core::Image8 renderView(const core::Mesh& mesh, const core::Image8& albedo,
                               const core::View& viewOut, const Lighting& light, float noise255,
                               unsigned seed) {
    // Render at 2× and average 2×2 blocks: a sensor integrates over its pixel, so oblique
    // surfaces come out blurred rather than aliased.
    core::View view = viewOut;
    view.width *= 2;
    view.height *= 2;
    view.scale *= 2;
    view.cx = viewOut.cx * 2 + 0.5;
    view.cy = viewOut.cy * 2 + 0.5;
    const core::ViewBuffer vb = core::rasterizeView(mesh, view);
    std::vector<float> acc(static_cast<std::size_t>(view.width) * view.height * 3, 90.f);
    std::mt19937 rng(seed);
    std::normal_distribution<float> nd(0.f, noise255);
    const int S = albedo.width;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const int t = vb.triangleAt(x, y);
            if (t == core::kNoTriangle) continue;
            const auto& tri = mesh.triangles[t];
            const Eigen::Vector2f bc = vb.baryAt(x, y);
            const float b0 = 1 - bc.x() - bc.y();
            const core::Vec2f uv =
                b0 * mesh.uvs[tri[0]] + bc.x() * mesh.uvs[tri[1]] + bc.y() * mesh.uvs[tri[2]];
            core::Vec3f n = b0 * mesh.normals[tri[0]] + bc.x() * mesh.normals[tri[1]] +
                            bc.y() * mesh.normals[tri[2]];
            const core::Vec3f p = b0 * mesh.positions[tri[0]] + bc.x() * mesh.positions[tri[1]] +
                                  bc.y() * mesh.positions[tri[2]];
            n.normalize();
            const float ndv = std::max(
                0.f,
                static_cast<float>(n.cast<double>().dot(view.directionToCamera(p.cast<double>()))));
            // Bilinear albedo lookup, texel centres at (i + 0.5) / S, row 0 = v 1.
            const float fx = uv.x() * S - 0.5f, fy = (1.f - uv.y()) * S - 0.5f;
            const int x0 = std::clamp(static_cast<int>(std::floor(fx)), 0, S - 2);
            const int y0 = std::clamp(static_cast<int>(std::floor(fy)), 0, S - 2);
            const float ax = std::clamp(fx - x0, 0.f, 1.f), ay = std::clamp(fy - y0, 0.f, 1.f);
            const float shade = light.flash * ndv + light.ambient;
            for (int c = 0; c < 3; ++c) {
                const float a =
                    (1 - ay) * ((1 - ax) * albedo.at(x0, y0, c) + ax * albedo.at(x0 + 1, y0, c)) +
                    ay * ((1 - ax) * albedo.at(x0, y0 + 1, c) + ax * albedo.at(x0 + 1, y0 + 1, c));
                acc[(static_cast<std::size_t>(y) * view.width + x) * 3 + c] =
                    a * shade * light.tint[c];
            }
        }
    core::Image8 img(viewOut.width, viewOut.height, 3);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (int c = 0; c < 3; ++c) {
                float v = 0;
                for (int j = 0; j < 2; ++j)
                    for (int i = 0; i < 2; ++i)
                        v +=
                            acc[(static_cast<std::size_t>(2 * y + j) * view.width + 2 * x + i) * 3 +
                                c];
                img.at(x, y, c) =
                    static_cast<std::uint8_t>(std::clamp(std::lround(v / 4 + nd(rng)), 0L, 255L));
            }
    return img;
}

struct Scene {
    core::Mesh mesh;
    core::Image8 truth;
    core::View front, profile;
    core::Image8 frontImage, profileImage, frontAmbient, profileAmbient;
    std::array<Eigen::Vector2d, 2> eyeCorners;
};

/// Front + left profile, orthographic 400·pxPerMm × 300·pxPerMm (1600×1200 at 4 px/mm); the profile
/// camera's flash is stronger and its white balance warmer than the front's. Ambient frames: flash
/// off.
inline Scene makeScene(int truthSize = 1024, unsigned seed = 1, double pxPerMm = 4.0) {
    Scene s;
    s.mesh = sceneMesh();
    s.truth = sceneTexture(truthSize);
    const Eigen::Vector3d look(0, 20, 0);
    const int w = static_cast<int>(400 * pxPerMm), h = static_cast<int>(300 * pxPerMm);
    s.front = core::View::orthographic("front", w, h, core::View::frontRotation(), pxPerMm, look,
                                       w / 2.0, h / 2.0);
    s.profile = core::View::orthographic("profile", w, h,
                                         core::View::profileRotation(core::ProfileSide::Left),
                                         pxPerMm, look, w / 2.0, h / 2.0);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> j(-0.08f, 0.08f);
    Lighting lf{0.65f + j(rng), 0.35f + j(rng), {1.f, 1.f, 1.f}};
    Lighting lp{0.8f + j(rng), 0.3f + j(rng), {1.06f + j(rng) * 0.5f, 1.f, 0.93f + j(rng) * 0.5f}};
    s.frontImage = renderView(s.mesh, s.truth, s.front, lf, 1.5f, seed * 10 + 1);
    s.profileImage = renderView(s.mesh, s.truth, s.profile, lp, 1.5f, seed * 10 + 2);
    Lighting af = lf, ap = lp;
    af.flash = ap.flash = 0;
    s.frontAmbient = renderView(s.mesh, s.truth, s.front, af, 1.5f, seed * 10 + 3);
    s.profileAmbient = renderView(s.mesh, s.truth, s.profile, ap, 1.5f, seed * 10 + 4);
    // Eye outer corners of the atlas' eye marks (u = 0.5 ± 0.075, v = 0.58) seen from the front.
    for (int k = 0; k < 2; ++k) {
        const double phi = (k ? 0.075 : -0.075) * 2 * M_PI, theta = M_PI * (1 - 0.58);
        const Eigen::Vector3d p(75 * std::sin(theta) * std::sin(phi), 112 * std::cos(theta) + 20,
                                95 * std::sin(theta) * std::cos(phi));
        s.eyeCorners[k] = s.front.project(p);
    }
    return s;
}

}  // namespace headbooth::texture_test
