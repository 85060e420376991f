#pragma once
// CPU triangle rasterizer (deferred): it records, per pixel or texel, which triangle covers it
// and where (barycentrics), plus depth for view rasterisation. Shading, texture sampling,
// silhouettes and visibility are computed by callers from these buffers.
//
// Sampling: a pixel/texel is covered when its centre (x + 0.5, y + 0.5 in continuous image
// coordinates, i.e. integer coordinates of View::project) lies inside the triangle, with the
// top-left fill rule for centres exactly on an edge, so triangles sharing an edge never leave a
// crack and never both cover a sample. Multi-threaded over rows.
//
// Exactness: vertices are snapped to 1/256 px and edge functions evaluated in int64, so shared
// edges are decided identically by both triangles. Vertices more than 2^21 px from the origin
// (and, for pinhole views, vertices less than 1 mm in front of the camera) are not drawable:
// their triangles are skipped rather than clipped. Results do not depend on the thread count:
// each band of rows is written by one thread, triangles in index order, and on equal depth the
// lower triangle index wins.

#include <cstdint>
#include <vector>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/core/view.h"

namespace headbooth::pipeline::core {

inline constexpr std::int32_t kNoTriangle = -1;

/// Per-sample coverage. `triangle` is kNoTriangle where nothing was drawn. For a covered sample,
/// the attribute of the triangle's vertices (a, b, c) interpolates as
/// (1 - b1 - b2)·a + b1·b + b2·c with (b1, b2) = `bary`.
struct CoverageBuffer {
    int width = 0;
    int height = 0;
    std::vector<std::int32_t> triangle;  ///< row-major, width·height
    std::vector<Eigen::Vector2f> bary;   ///< row-major, width·height

    std::int32_t triangleAt(int x, int y) const { return triangle[std::size_t(y) * width + x]; }
    const Eigen::Vector2f& baryAt(int x, int y) const { return bary[std::size_t(y) * width + x]; }
};

/// Rasterisation of a mesh seen by a View: nearest surface per pixel (depth test), with
/// perspective-correct barycentrics for pinhole views. `depth` is View::depth (mm), +inf where
/// empty. Back-facing triangles are culled when `cullBackFaces`.
struct ViewBuffer : CoverageBuffer {
    std::vector<float> depth;
    float depthAt(int x, int y) const { return depth[std::size_t(y) * width + x]; }
};

struct RasterOptions {
    bool cullBackFaces = true;
    int threads = 0;  ///< 0: hardware concurrency
    /// rasterizeView only: resolve the depth buffer alone and leave `triangle` and `bary` empty
    /// (depth values identical to a full rasterisation). For callers that only test visibility.
    bool depthOnly = false;
};

ViewBuffer rasterizeView(const Mesh& mesh, const View& view, const RasterOptions& options = {});

/// Rasterisation in UV space into a width×height atlas (texel (i, j) ↔ UV as documented in
/// mesh.h: row 0 is v = 1). Requires mesh.uvs. With a biunique layout each texel is covered by at
/// most one triangle; `overlaps` counts texels that a second triangle also claimed.
struct UvBuffer : CoverageBuffer {
    std::size_t overlaps = 0;
};

UvBuffer rasterizeUv(const Mesh& mesh, int width, int height, const RasterOptions& options = {});

/// Binary mask (255 inside) of the mesh's silhouette in the view.
Image8 silhouette(const ViewBuffer& buffer);

}  // namespace headbooth::pipeline::core
