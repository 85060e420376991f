#include "headbooth/pipeline/core/mesh.h"

#include <cmath>
#include <cstring>
#include <unordered_map>

namespace headbooth::pipeline::core {

namespace {

struct PositionHash {
    std::size_t operator()(const Vec3f& p) const {
        std::size_t h = 0;
        for (int i = 0; i < 3; ++i) {
            float v = p[i] == 0.0f ? 0.0f : p[i];  // -0 and +0 hash alike
            std::uint32_t bits;
            static_assert(sizeof(bits) == sizeof(v));
            std::memcpy(&bits, &v, sizeof(bits));
            h = h * 1000003u ^ bits;
        }
        return h;
    }
};
struct PositionEqual {
    bool operator()(const Vec3f& a, const Vec3f& b) const { return a == b; }
};

bool finite(const Vec3f& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

}  // namespace

std::vector<std::int32_t> Mesh::weldedIds() const {
    std::vector<std::int32_t> ids(positions.size());
    std::unordered_map<Vec3f, std::int32_t, PositionHash, PositionEqual> first;
    first.reserve(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
        auto [it, inserted] = first.try_emplace(positions[i], static_cast<std::int32_t>(i));
        ids[i] = it->second;
    }
    return ids;
}

void Mesh::recomputeNormals() {
    const auto welded = weldedIds();
    std::vector<Vec3f> accum(positions.size(), Vec3f::Zero());
    for (const Triangle& t : triangles) {
        const Vec3f& a = positions[t[0]];
        const Vec3f& b = positions[t[1]];
        const Vec3f& c = positions[t[2]];
        const Vec3f n = (b - a).cross(c - a);  // length = 2·area: area weighting
        for (int k = 0; k < 3; ++k) accum[welded[t[k]]] += n;
    }
    normals.resize(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
        Vec3f n = accum[welded[i]];
        const float len = n.norm();
        normals[i] = len > 0 ? Vec3f(n / len) : Vec3f(0, 0, 1);
    }
}

Result<void> Mesh::validate() const {
    if (positions.empty() || triangles.empty())
        return makeError(Errc::EmptyMesh, "the mesh has no vertices or no triangles");
    const std::size_t n = positions.size();
    for (std::size_t i = 0; i < n; ++i)
        if (!finite(positions[i]))
            return makeError(Errc::NonFinite,
                             "vertex " + std::to_string(i) + " has a NaN or infinite position");
    if (!normals.empty()) {
        if (normals.size() != n)
            return makeError(Errc::BadAttribute, "normals: " + std::to_string(normals.size()) +
                                                     " entries for " + std::to_string(n) +
                                                     " vertices");
        for (std::size_t i = 0; i < n; ++i)
            if (!finite(normals[i]))
                return makeError(Errc::NonFinite,
                                 "vertex " + std::to_string(i) + " has a NaN normal");
    }
    if (!uvs.empty()) {
        if (uvs.size() != n)
            return makeError(Errc::BadAttribute, "uvs: " + std::to_string(uvs.size()) +
                                                     " entries for " + std::to_string(n) +
                                                     " vertices");
        for (std::size_t i = 0; i < n; ++i)
            if (!std::isfinite(uvs[i].x()) || !std::isfinite(uvs[i].y()))
                return makeError(Errc::NonFinite, "vertex " + std::to_string(i) + " has a NaN UV");
    }
    for (const auto& [name, values] : vertexAttributes)
        if (values.size() != n)
            return makeError(Errc::BadAttribute,
                             "attribute '" + name + "' has " + std::to_string(values.size()) +
                                 " entries for " + std::to_string(n) + " vertices");
    for (std::size_t f = 0; f < triangles.size(); ++f) {
        const Triangle& t = triangles[f];
        for (int k = 0; k < 3; ++k)
            if (t[k] < 0 || static_cast<std::size_t>(t[k]) >= n)
                return makeError(Errc::BadIndex, "triangle " + std::to_string(f) +
                                                     " refers to vertex " + std::to_string(t[k]) +
                                                     " of " + std::to_string(n));
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
            return makeError(Errc::DegenerateTriangle,
                             "triangle " + std::to_string(f) + " repeats a vertex");
    }
    return {};
}

Bounds3 bounds(const Mesh& mesh) {
    Bounds3 b;
    if (mesh.positions.empty()) return b;
    b.min = b.max = mesh.positions.front();
    for (const Vec3f& p : mesh.positions) {
        b.min = b.min.cwiseMin(p);
        b.max = b.max.cwiseMax(p);
    }
    return b;
}

}  // namespace headbooth::pipeline::core
