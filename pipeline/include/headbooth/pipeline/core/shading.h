#pragma once
// Simple Lambertian shading of a rasterised view, for previews, benchmarks and tests. Colours
// are linear albedo × (ambient + diffuse · max(0, n·l)), written as 8-bit sRGB-ish (gamma 2.2).

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/view.h"

namespace headbooth::pipeline::core {

struct LambertParams {
    Eigen::Vector3f albedo{0.78f, 0.62f, 0.52f};      ///< linear RGB of the surface
    Eigen::Vector3f background{0.15f, 0.17f, 0.20f};  ///< linear RGB where nothing is drawn
    /// Light direction in the head frame, towards the light; zero: a headlight at the camera.
    Eigen::Vector3f lightDirection{0, 0, 0};
    float ambient = 0.15f;
    float diffuse = 0.85f;
};

/// Shades `buffer` (from rasterizeView(mesh, view)) with the mesh's vertex normals, which must
/// be present (Mesh::recomputeNormals). Returns an RGB image of the view's size.
Image8 shadeLambert(const Mesh& mesh, const View& view, const ViewBuffer& buffer,
                    const LambertParams& params = {});

}  // namespace headbooth::pipeline::core
