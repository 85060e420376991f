#pragma once
// Internal to the inverse texture mapping (inverse_mapping.cpp, view_pass.cpp): the per-view
// state of a mapping pass and its preparation.

#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Dense>

#include "headbooth/pipeline/texture/steps.h"

namespace headbooth::pipeline::texture::detail {

// Views mapped in one pass (front + up to two profiles in the stage).
inline constexpr std::size_t kMaxViews = 8;

// Per-view state of the mapping pass: the camera in float, the depth buffer and the edge-check
// tables.
struct ViewPass {
    const core::View* view = nullptr;
    std::vector<const Image8*> images;
    const Image8* foreground = nullptr;  ///< 1 channel, 0 = background; null: none
    Image8 erodedForeground;             ///< the mask eroded by foregroundErodePx
    /// With recordFootprint: per texel the photo pixel index y0·iw + x0 of its bilinear
    /// footprint's top-left pixel, -1 where not sampled.
    std::vector<std::int32_t> sampleAt;
    core::ViewBuffer vb;
    /// Per pixel (x, y) of the window [visX0, visX0 + visW) × [visY0, visY0 + visH): the min /
    /// max depth over the bilinear footprint {x, x+1} × {y, y+1} grown by the edge margin, and
    /// the min over the footprint itself (the visibility test's nearest surface), side by side
    /// so that the visibility and edge checks read one 12-byte entry instead of four depth
    /// buffer pixels on two rows and the entry. The window holds every pixel whose grown
    /// footprint reaches a finite depth; outside it the footprint is all background
    /// (max = +inf): the check fails there without a lookup.
    struct Vis {
        float lo, hi, nearest;
    };
    std::vector<Vis> vis;
    int visX0 = 0, visY0 = 0, visW = 0, visH = 0;
    bool ortho = false;
    Eigen::Matrix3f Rf;
    core::Vec3f tf, dirOrtho, centre;
    float sx = 0, sy = 0, ccx = 0, ccy = 0;
    float pixelMm = 0;  ///< pixel footprint (mm): orthographic 1/scale, pinhole per mm depth 1/fx
    int iw = 0, ih = 0;
    /// The correction warp's offset (px) at each mesh vertex's projection (empty: no warp). A
    /// texel's lookup moves by the offsets of its triangle's vertices, interpolated with its
    /// barycentrics: the warp is smooth (Wendland kernels of radius ≫ a triangle's few pixels),
    /// so the piecewise-linear field follows it closely, and a constant or affine warp exactly.
    std::vector<Eigen::Vector2f> vertexOffset;
    float depthAt(int x, int y) const {
        if (x < 0 || y < 0 || x >= iw || y >= ih) return std::numeric_limits<float>::infinity();
        return vb.depth[static_cast<std::size_t>(y) * iw + x];
    }
};

/// The images of a view are RGB and of the view's size.
Result<void> checkImages(const core::View& view, const std::vector<const Image8*>& images);

/// The view's depth buffer (back faces culled), its camera in float, the depth tables of the
/// visibility and edge checks and the warp's per-vertex offsets (`offset`, may be null).
void prepareViewPass(ViewPass& vp, const core::Mesh& mesh, const InverseMappingOptions& options,
                     const PixelOffset* offset);

}  // namespace headbooth::pipeline::texture::detail
