#pragma once
// Test scenes for the display tests and bench: a UV sphere in headbooth's UV convention
// (mesh.h, docs/architecture.md §3: u = 0.5 + atan2(X, Z) / 2π, v = 0 at the bottom pole, 1 at the
// top) and procedural textures whose colours identify where a texel lies in the atlas.

#include <algorithm>
#include <cmath>
#include <vector>

#include "headbooth/pipeline/core/head_model.h"
#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/model/head_template.h"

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

namespace detail {
inline bool insidePolygon(const std::vector<Eigen::Vector2f>& poly, const Eigen::Vector2f& p) {
    bool in = false;
    for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
        if ((poly[i].y() > p.y()) != (poly[j].y() > p.y()) &&
            p.x() <
                (poly[j].x() - poly[i].x()) * (p.y() - poly[i].y()) / (poly[j].y() - poly[i].y()) +
                    poly[i].x())
            in = !in;
    return in;
}
inline float segmentDistance(const Eigen::Vector2f& p, const Eigen::Vector2f& a,
                             const Eigen::Vector2f& b) {
    const Eigen::Vector2f ab = b - a;
    const float t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-9f), 0.0f, 1.0f);
    return (a + t * ab - p).norm();
}
}  // namespace detail

/// The template helper's generic head (pipeline/model) with a procedurally painted albedo:
/// skin with soft variation, hair on the crown and back, brows, eyes (sclera + iris) and lips
/// placed from the template's landmark vertices. Each texel is painted from its 3D point on the
/// template (UV-space rasterisation), like the synth painter, so features land on the mesh.
inline pipeline::core::HeadModel templateHead(int size) {
    const auto& tmpl = pipeline::model::builtinTemplate();
    const Mesh& mesh = tmpl.mesh;
    auto lm = [&](int i) {
        const auto v = tmpl.front[std::size_t(i)].vertex;
        return v >= 0 ? mesh.positions[std::size_t(v)] : Eigen::Vector3f(0, 0, 0);
    };
    auto poly = [&](int from, int to) {
        std::vector<Eigen::Vector2f> out;
        for (int i = from; i <= to; ++i) out.push_back(lm(i).head<2>());
        return out;
    };
    const auto rightEye = poly(36, 41), leftEye = poly(42, 47), lips = poly(48, 59);
    const float browY = 0.5f * (lm(19).y() + lm(24).y());
    const Eigen::Vector3f rightPupil = 0.25f * (lm(37) + lm(38) + lm(40) + lm(41));
    const Eigen::Vector3f leftPupil = 0.25f * (lm(43) + lm(44) + lm(46) + lm(47));
    const float eyeFrontZ = std::min(lm(36).z(), lm(45).z()) - 8.0f;
    const auto uv = pipeline::core::rasterizeUv(mesh, size, size);
    Image8 img(size, size, 3);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            Eigen::Vector3f p(0, 0, -100);
            const auto t = uv.triangleAt(x, y);
            if (t >= 0) {
                const auto& tri = mesh.triangles[std::size_t(t)];
                const auto b = uv.baryAt(x, y);
                p = (1 - b.x() - b.y()) * mesh.positions[tri[0]] + b.x() * mesh.positions[tri[1]] +
                    b.y() * mesh.positions[tri[2]];
            }
            const Eigen::Vector2f q = p.head<2>();
            // Soft blotches: incommensurate sines, small amplitude.
            const float n = 0.5f + 0.25f * float(std::sin(p.x() * 0.13 + p.y() * 0.07) +
                                                 std::sin(p.y() * 0.11 - p.z() * 0.09));
            Eigen::Vector3f c(212 - 10 * n, 166 - 9 * n, 140 - 8 * n);
            // Cheeks a little rosier.
            const float cheek = std::exp(
                -((std::abs(p.x()) - 38) * (std::abs(p.x()) - 38) + (p.y() + 28) * (p.y() + 28)) /
                300.0f);
            c += cheek * Eigen::Vector3f(8, -12, -10) * float(p.z() > 0);
            const bool front = p.z() > eyeFrontZ;
            const float hairline = browY + 38 - 0.004f * p.x() * p.x();
            const bool hair = p.y() > hairline + std::max(0.0f, -p.z()) * -0.9f ||
                              (p.z() < -25 && p.y() > browY - 40) ||
                              (p.z() < 5 && p.y() > browY + 5 && std::abs(p.x()) > 55);
            if (hair) c = Eigen::Vector3f(70, 46, 32) * (0.8f + 0.4f * n);
            if (front) {
                for (int k = 17; k < 26; ++k) {
                    if (k == 21) continue;  // the two brows are separate polylines
                    if (detail::segmentDistance(q, lm(k).head<2>(), lm(k + 1).head<2>()) < 2.8f &&
                        p.y() > lm(k).y() - 6)
                        c = Eigen::Vector3f(80, 55, 40);
                }
                if (detail::insidePolygon(lips, q)) c = Eigen::Vector3f(178, 92, 92);
                for (const auto* eye : {&rightEye, &leftEye}) {
                    if (!detail::insidePolygon(*eye, q)) continue;
                    const Eigen::Vector3f& pupil = eye == &rightEye ? rightPupil : leftPupil;
                    const float r = (q - pupil.head<2>()).norm();
                    c = r < 2.2f   ? Eigen::Vector3f(20, 15, 12)
                        : r < 5.5f ? Eigen::Vector3f(90, 70, 45)
                                   : Eigen::Vector3f(235, 232, 228);
                }
            }
            for (int k = 0; k < 3; ++k)
                img.at(x, y, k) = std::uint8_t(std::clamp(c[k], 0.0f, 255.0f));
        }
    pipeline::core::HeadModel h;
    h.name = "template";
    h.mesh = mesh;
    h.texture = std::move(img);
    return h;
}

}  // namespace headbooth::test
