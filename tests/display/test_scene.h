#pragma once
// Test scenes for the display tests and bench: a UV sphere in headbooth's UV convention
// (mesh.h, DESIGN.md §3: u = 0.5 + atan2(X, Z) / 2π, v = 0 at the bottom pole, 1 at the top) and
// procedural textures whose colours identify where a texel lies in the atlas.

#include <cmath>

#include "headbooth/pipeline/core/head_model.h"

namespace headbooth::test {

using pipeline::core::Image8;
using pipeline::core::Mesh;

/// UV sphere of `radius` mm centred at `centre`, `segments` around +Y, `rings` pole to pole.
/// The back seam (u = 0/1) and the poles have duplicated vertices.
inline Mesh makeUvSphere(float radius, int segments, int rings,
                         const Eigen::Vector3f& centre = Eigen::Vector3f::Zero()) {
    constexpr double kPi = 3.14159265358979323846;
    Mesh m;
    for (int r = 0; r <= rings; ++r) {
        const double v = double(r) / rings;    // 0 bottom, 1 top
        const double polar = kPi * (1.0 - v);  // from +Y
        for (int s = 0; s <= segments; ++s) {
            const double u = double(s) / segments;
            const double az = (u - 0.5) * 2 * kPi;  // atan2(X, Z)
            const Eigen::Vector3f n(float(std::sin(polar) * std::sin(az)), float(std::cos(polar)),
                                    float(std::sin(polar) * std::cos(az)));
            m.positions.push_back(centre + radius * n);
            m.normals.push_back(n);
            m.uvs.emplace_back(float(u), float(v));
        }
    }
    const int row = segments + 1;
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const int a = r * row + s, b = a + 1, c = a + row, d = c + 1;
            // CCW from outside: v grows upwards, u grows towards +X on the front.
            if (r != rings - 1) m.triangles.emplace_back(a, b, d);
            if (r != 0) m.triangles.emplace_back(a, d, c);
        }
    return m;
}

/// Four quadrants: top-left red, top-right green, bottom-left blue, bottom-right yellow
/// (top = v > 0.5, right = u > 0.5), with thin dark grid lines every 1/16.
inline Image8 quadrantTexture(int size) {
    Image8 img(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const bool top = y < size / 2, right = x >= size / 2;
            std::uint8_t c[3];
            if (top && !right)
                c[0] = 200, c[1] = 40, c[2] = 40;
            else if (top && right)
                c[0] = 40, c[1] = 190, c[2] = 60;
            else if (!right)
                c[0] = 50, c[1] = 70, c[2] = 210;
            else
                c[0] = 220, c[1] = 200, c[2] = 40;
            for (int k = 0; k < 3; ++k) img.at(x, y, k) = c[k];
        }
    return img;
}

/// Skin-coloured albedo with fine freckle-like detail (for tsd: the blur should soften the
/// lighting of fine geometry, not the albedo).
inline Image8 skinTexture(int size) {
    Image8 img(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const double n = std::sin(x * 0.9) * std::sin(y * 1.3) * 0.5 + 0.5;
            img.at(x, y, 0) = std::uint8_t(200 + 20 * n);
            img.at(x, y, 1) = std::uint8_t(150 + 15 * n);
            img.at(x, y, 2) = std::uint8_t(125 + 10 * n);
        }
    return img;
}

/// Flat tangent-space normal map (0, 0, 1).
inline Image8 flatNormalMap(int size) {
    Image8 img(size, size, 3, 128);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) img.at(x, y, 2) = 255;
    return img;
}

/// Bumpy normal map: ridges running along v, so the tsd blur has lighting detail to soften.
inline Image8 bumpyNormalMap(int size) {
    Image8 img(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const double a = std::sin(x * 0.6) * 0.5;
            const double nx = a, nz = std::sqrt(1 - a * a);
            img.at(x, y, 0) = std::uint8_t(std::lround((nx * 0.5 + 0.5) * 255));
            img.at(x, y, 1) = 128;
            img.at(x, y, 2) = std::uint8_t(std::lround((nz * 0.5 + 0.5) * 255));
        }
    return img;
}

inline pipeline::core::HeadModel sphereModel(const Image8& texture, const Image8& normalMap = {},
                                             float radius = 100.0f) {
    pipeline::core::HeadModel h;
    h.name = "sphere";
    h.mesh = makeUvSphere(radius, 96, 48);
    h.texture = texture;
    h.normalMap = normalMap;
    return h;
}

}  // namespace headbooth::test
