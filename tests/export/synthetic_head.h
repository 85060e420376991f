#pragma once
// Test input for the exporters until/unless a template head is at hand: an ellipsoidal "head"
// (head frame, mm) as a latitude-longitude grid with the docs/architecture.md §3 cylindrical UV
// layout (u = 0.5 + atan2(X, Z) / 2π, v from the bottom pole 0 to the top pole 1), a seam column of
// duplicated vertices at u = 0/1, and procedural base-colour / normal-map atlases.

#include <cmath>
#include <cstdint>
#include <vector>

#include "headbooth/pipeline/core/head_model.h"

namespace headbooth::test {

/// segments × rings grid: 2·segments·(rings − 1) triangles (128 × 128 → 32,512).
inline pipeline::core::Mesh syntheticHeadMesh(int segments = 128, int rings = 128) {
    using pipeline::core::Vec2f;
    using pipeline::core::Vec3f;
    pipeline::core::Mesh m;
    const float kPi = 3.14159265358979f;
    const Vec3f radii(75.0f, 115.0f, 95.0f);  // half width, half height, half depth (mm)
    for (int r = 0; r <= rings; ++r) {
        const float v = static_cast<float>(r) / rings;
        const float theta = kPi * (1.0f - v);  // polar angle from +Y: v = 0 bottom, 1 top
        for (int s = 0; s <= segments; ++s) {
            const float u = static_cast<float>(s) / segments;
            const float phi = (u - 0.5f) * 2.0f * kPi;  // atan2(X, Z)
            const Vec3f dir(std::sin(theta) * std::sin(phi), std::cos(theta),
                            std::sin(theta) * std::cos(phi));
            m.positions.push_back(dir.cwiseProduct(radii) + Vec3f(0, 20, 0));
            m.uvs.emplace_back(u, v);
        }
    }
    const int stride = segments + 1;
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const int a = r * stride + s, b = a + 1, c = a + stride, d = c + 1;
            // Counter-clockwise seen from outside: u grows towards +X at the face, v upwards.
            if (r != 0) m.triangles.emplace_back(a, b, d);          // skip the bottom pole
            if (r != rings - 1) m.triangles.emplace_back(a, d, c);  // skip the top pole
        }
    // Drop the two pole vertices no triangle uses (importers drop them too).
    std::vector<std::int32_t> remap(m.positions.size(), -1);
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) remap[t[k]] = 0;
    pipeline::core::Mesh out;
    for (std::size_t i = 0; i < remap.size(); ++i)
        if (remap[i] == 0) {
            remap[i] = static_cast<std::int32_t>(out.positions.size());
            out.positions.push_back(m.positions[i]);
            out.uvs.push_back(m.uvs[i]);
        }
    for (const auto& t : m.triangles)
        out.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
    out.recomputeNormals();
    return out;
}

/// RGB atlas with detail at several scales (so that UV mistakes show up in renders).
inline pipeline::core::Image8 syntheticTexture(int size) {
    pipeline::core::Image8 img(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const bool check = ((x * 16 / size) + (y * 16 / size)) % 2 == 0;
            img.at(x, y, 0) = static_cast<std::uint8_t>(x * 255 / size);
            img.at(x, y, 1) = static_cast<std::uint8_t>(check ? 200 : 60);
            img.at(x, y, 2) = static_cast<std::uint8_t>(y * 255 / size);
        }
    return img;
}

/// Tangent-space normal map (OpenGL convention) of a smooth bump pattern.
inline pipeline::core::Image8 syntheticNormalMap(int size) {
    pipeline::core::Image8 img(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const float fx = 0.4f * std::sin(x * 0.05f), fy = 0.4f * std::cos(y * 0.05f);
            const float nz = std::sqrt(std::max(0.0f, 1.0f - fx * fx - fy * fy));
            img.at(x, y, 0) = static_cast<std::uint8_t>(std::lround((fx * 0.5f + 0.5f) * 255));
            img.at(x, y, 1) = static_cast<std::uint8_t>(std::lround((fy * 0.5f + 0.5f) * 255));
            img.at(x, y, 2) = static_cast<std::uint8_t>(std::lround((nz * 0.5f + 0.5f) * 255));
        }
    return img;
}

inline pipeline::core::HeadModel syntheticHead(int textureSize = 512) {
    pipeline::core::HeadModel head;
    head.name = "session_test";
    head.mesh = syntheticHeadMesh();
    head.texture = syntheticTexture(textureSize);
    head.normalMap = syntheticNormalMap(textureSize);
    return head;
}

}  // namespace headbooth::test
