#pragma once
// Internal: the built-in head's sampling grid (see head_generator.cpp).

#include <vector>

#include <Eigen/Core>

#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/model/head_template.h"

namespace headbooth::pipeline::model::detail {

struct GridMesh {
    int columns = 0;            ///< n; n + 1 vertices per ring (back seam duplicated)
    int rings = 0;              ///< ring 0 = neck cut, ring rings−1 = the ring below the pole
    int neckRows = 0;           ///< rings 0..neckRows are the per-column neck rings
    std::vector<double> theta;  ///< n + 1 azimuths, −π..π
    std::vector<Eigen::Vector3d> positions;  ///< ring-major, rings·(n + 1)
    Eigen::Vector3d pole{0, 0, 0};
    std::int32_t vertex(int ring, int column) const { return ring * (columns + 1) + column; }
    std::int32_t poleVertex(int column) const { return rings * (columns + 1) + column; }
};

GridMesh generateGrid(const TemplateParams& params);
/// Mesh with UVs, CCW triangles and normals; vertex ids as GridMesh::vertex / poleVertex.
core::Mesh gridToMesh(const GridMesh& grid);
/// Front-most surface point at (x, y) seen along −Z.
Eigen::Vector3d castFront(double x, double y);

}  // namespace headbooth::pipeline::model::detail
