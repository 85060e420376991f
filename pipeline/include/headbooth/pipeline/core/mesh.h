#pragma once
// Triangle mesh in the head frame (docs/architecture.md §3): right-handed, millimetres, +Y up, +Z
// out of the face, +X towards the subject's left. Triangles wind counter-clockwise seen from
// outside, so (b - a) x (c - a) points outwards.
//
// UVs are per vertex in headbooth's UV convention: origin at the bottom-left of the atlas, u to
// the right, v up (v = 0 at the neck, v = 1 at the crown). Texel (i, j) of a W×H image covers
// u in [i/W, (i+1)/W) and v in [1 - (j+1)/H, 1 - j/H): row 0 of an image is v = 1. Exporters
// convert to each format's own origin. Vertices on a UV seam are duplicated (same position,
// different UV); weldedIds() maps every vertex to one canonical vertex per position.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "headbooth/result.h"

namespace headbooth::pipeline::core {

using Vec2f = Eigen::Vector2f;
using Vec3f = Eigen::Vector3f;
using Triangle = Eigen::Matrix<std::int32_t, 3, 1>;

struct Mesh {
    std::vector<Vec3f> positions;  ///< head frame, mm
    std::vector<Vec3f> normals;    ///< unit, outward; empty until computed
    std::vector<Vec2f> uvs;        ///< per vertex, empty if the mesh has no texture layout
    std::vector<Triangle> triangles;
    /// Named per-vertex scalar attributes (e.g. feature weights "weight.nose"), each of size
    /// vertexCount().
    std::map<std::string, std::vector<float>> vertexAttributes;

    std::size_t vertexCount() const { return positions.size(); }
    std::size_t triangleCount() const { return triangles.size(); }

    /// Area-weighted vertex normals from the triangles; seam duplicates get the same normal.
    void recomputeNormals();

    /// For each vertex the smallest index of a vertex at exactly the same position.
    std::vector<std::int32_t> weldedIds() const;

    /// Structural checks: non-empty, finite positions/normals/UVs, attribute sizes, indices in
    /// range, no degenerate (repeated-index) triangles. The error names the first problem found.
    Result<void> validate() const;
};

/// Axis-aligned bounds of the positions.
struct Bounds3 {
    Vec3f min{0, 0, 0};
    Vec3f max{0, 0, 0};
    Vec3f size() const { return max - min; }
    Vec3f centre() const { return (min + max) * 0.5f; }
};
Bounds3 bounds(const Mesh& mesh);

}  // namespace headbooth::pipeline::core
