// Lempitsky et al. §3.1, inverse texture mapping: the per-view pass state (depth buffer, visibility
// and edge-check tables, warp offsets) prepared before the texels are mapped.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/texture/steps.h"
#include "inverse_mapping_internal.h"
#include "lanes.h"

namespace headbooth::pipeline::texture::detail {

Result<void> checkImages(const core::View& view, const std::vector<const Image8*>& images) {
    if (images.empty())
        return makeError(Errc::BadInput, "inverseMap: no image given for view '" + view.name + "'");
    for (const Image8* im : images) {
        if (!im || im->empty() || im->channels != 3)
            return makeError(Errc::BadInput,
                             "inverseMap: image for view '" + view.name + "' is empty or not RGB");
        if (im->width != view.width || im->height != view.height)
            return makeError(Errc::BadInput,
                             "image for view '" + view.name + "' is " + std::to_string(im->width) +
                                 "x" + std::to_string(im->height) + " but the view is " +
                                 std::to_string(view.width) + "x" + std::to_string(view.height));
    }
    return {};
}

void prepareViewPass(ViewPass& vp, const core::Mesh& mesh, const InverseMappingOptions& options,
                     const PixelOffset* offset) {
    const core::View& view = *vp.view;
    if (vp.foreground && options.foregroundErodePx > 0) {
        // The mask shrunk by a disc: samples keep that distance from the outline.
        const int r = options.foregroundErodePx;
        vp.erodedForeground = Image8(vp.foreground->width, vp.foreground->height, 1);
        cv::Mat dst = core::wrap(vp.erodedForeground);
        // wrap() takes a mutable image; erode only reads its source.
        cv::erode(core::wrap(const_cast<Image8&>(*vp.foreground)), dst,
                  cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)),
                  cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
        vp.foreground = &vp.erodedForeground;
    }
    core::RasterOptions ro;
    ro.threads = options.threads;
    ro.cullBackFaces = true;
    ro.depthOnly = true;  // visibility reads the depth buffer only
    vp.vb = core::rasterizeView(mesh, view, ro);
    vp.iw = view.width;
    vp.ih = view.height;
    vp.ortho = view.projection == core::Projection::Orthographic;
    vp.Rf = view.R.cast<float>();
    vp.tf = view.t.cast<float>();
    vp.dirOrtho = (-view.R.transpose().col(2)).cast<float>();
    vp.centre = view.centre().cast<float>();
    vp.sx = static_cast<float>(vp.ortho ? view.scale : view.fx);
    vp.sy = static_cast<float>(vp.ortho ? view.scale : view.fy);
    vp.ccx = static_cast<float>(view.cx);
    vp.ccy = static_cast<float>(view.cy);
    vp.pixelMm = static_cast<float>(vp.ortho ? 1.0 / view.scale : 1.0 / view.fx);
    const int margin = options.edgeMarginPx;
    const int iw = vp.iw, ih = vp.ih;
    const float inf = std::numeric_limits<float>::infinity();
    if (offset && *offset) {
        vp.vertexOffset.resize(mesh.positions.size());
        parallelFor(static_cast<int>(mesh.positions.size()), options.threads, [&](int v0, int v1) {
            for (int v = v0; v < v1; ++v)
                vp.vertexOffset[v] =
                    (*offset)(view.project(mesh.positions[v].cast<double>())).cast<float>();
        });
    }
    if (margin < 0) return;
    // Bounding box of the finite depths; a pixel's grown footprint [x − m, x + 1 + m] reaches
    // it only for x in [bx0 − 1 − m, bx1 + m] (likewise y): the tables cover that window.
    int bx0 = iw, bx1 = -1, by0 = ih, by1 = -1;
    for (int y = 0; y < ih; ++y) {
        const float* row = &vp.vb.depth[static_cast<std::size_t>(y) * iw];
        int x0 = 0;
        while (x0 < iw && row[x0] == inf) ++x0;
        if (x0 == iw) continue;
        int x1 = iw - 1;
        while (row[x1] == inf) --x1;
        bx0 = std::min(bx0, x0);
        bx1 = std::max(bx1, x1);
        by0 = std::min(by0, y);
        by1 = y;
    }
    if (bx1 < 0) return;  // nothing drawn: every edge check fails (visW = 0)
    vp.visX0 = std::max(0, bx0 - 1 - margin);
    vp.visY0 = std::max(0, by0 - 1 - margin);
    vp.visW = std::min(iw - 1, bx1 + margin) - vp.visX0 + 1;
    vp.visH = std::min(ih - 1, by1 + margin) - vp.visY0 + 1;
    // Projections p with floor(p) in the window: p < visX0 + visW (likewise y).
    const int ww = vp.visW, wh = vp.visH, wx0 = vp.visX0, wy0 = vp.visY0;
    const std::size_t np = static_cast<std::size_t>(ww) * wh;
    vp.vis.resize(np);
    // Edge check tables: min and max depth over the pixel block [x − m, x + 1 + m] ×
    // [y − m, y + 1 + m] (pixels outside the image count as +inf), by separable min/max filters.
    // "Every pixel of the block is within ±tol of the texel's depth" is then
    // max − depth ≤ tol and depth − min ≤ tol: two lookups instead of (2 + 2m)² per texel.
    // Pixels outside the image count as +inf in both passes: rows are padded with +inf and
    // rows outside the image are +inf rows, so the inner loops are plain (vectorisable) min/max.
    // The row pass covers the window's rows grown by the block (the column pass reads them).
    const int ry0 = std::max(0, wy0 - margin), ry1 = std::min(ih - 1, wy0 + wh + margin);
    std::vector<float> rowMin(static_cast<std::size_t>(ry1 - ry0 + 1) * ww), rowMax(rowMin.size());
    const int k = 2 + 2 * margin;
    parallelFor(ry1 - ry0 + 1, options.threads, [&](int r0, int r1) {
        std::vector<float> pad(static_cast<std::size_t>(ww) + k, inf);
        for (int r = r0; r < r1; ++r) {
            const int y = ry0 + r;
            // pad[j] is pixel wx0 − margin + j (+inf outside the image).
            const float* src = &vp.vb.depth[static_cast<std::size_t>(y) * iw];
            for (int j = 0; j < ww + k; ++j) {
                const int x = wx0 - margin + j;
                pad[j] = x >= 0 && x < iw ? src[x] : inf;
            }
            float* lo = &rowMin[static_cast<std::size_t>(r) * ww];
            float* hi = &rowMax[static_cast<std::size_t>(r) * ww];
            // pad[x + d] is pixel wx0 + x − margin + d. Four pixels per step as lanes
            // (std::min / std::max per lane), the rest scalar.
            int x = 0;
            for (; x + 4 <= ww; x += 4) {
                lanes::V4f a = lanes::load(&pad[x]), b = a;
                for (int d = 1; d < k; ++d) {
                    const lanes::V4f v = lanes::load(&pad[x + d]);
                    a = v < a ? v : a;
                    b = b < v ? v : b;
                }
                lanes::store(lo + x, a);
                lanes::store(hi + x, b);
            }
            for (; x < ww; ++x) {
                float a = pad[x], b = pad[x];
                for (int d = 1; d < k; ++d) {
                    a = std::min(a, pad[x + d]);
                    b = std::max(b, pad[x + d]);
                }
                lo[x] = a;
                hi[x] = b;
            }
        }
    });
    parallelFor(wh, options.threads, [&](int r0, int r1) {
        std::vector<float> lo(ww), hi(ww);
        for (int r = r0; r < r1; ++r) {
            const int y = wy0 + r;
            std::fill(lo.begin(), lo.end(), inf);
            std::fill(hi.begin(), hi.end(), -inf);
            for (int d = 0; d < k; ++d) {
                const int yy = y - margin + d;
                if (yy < 0 || yy >= ih) {
                    std::fill(hi.begin(), hi.end(), inf);  // a +inf row: max +inf, min unchanged
                    continue;
                }
                const float* a = &rowMin[static_cast<std::size_t>(yy - ry0) * ww];
                const float* b = &rowMax[static_cast<std::size_t>(yy - ry0) * ww];
                int x = 0;
                for (; x + 4 <= ww; x += 4) {
                    const lanes::V4f l = lanes::load(&lo[x]), va = lanes::load(a + x);
                    const lanes::V4f h = lanes::load(&hi[x]), vb = lanes::load(b + x);
                    lanes::store(&lo[x], va < l ? va : l);
                    lanes::store(&hi[x], h < vb ? vb : h);
                }
                for (; x < ww; ++x) {
                    lo[x] = std::min(lo[x], a[x]);
                    hi[x] = std::max(hi[x], b[x]);
                }
            }
            ViewPass::Vis* out = &vp.vis[static_cast<std::size_t>(r) * ww];
            // The nearest depth of the 2×2 footprint, four pixels per step where the
            // footprints lie inside the image columns (the window's pixels do; their right
            // neighbours up to the last column), the rest by depthAt (+inf outside).
            const float* d0 = &vp.vb.depth[static_cast<std::size_t>(y) * iw];
            const float* d1 = y + 1 < ih ? d0 + iw : nullptr;
            int x = 0;
            for (; x + 4 <= ww && wx0 + x + 4 < iw; x += 4) {
                const int px = wx0 + x;
                const lanes::V4f a = lanes::load(d0 + px), b = lanes::load(d0 + px + 1);
                const lanes::V4f c = d1 ? lanes::load(d1 + px) : lanes::splat(inf);
                const lanes::V4f d = d1 ? lanes::load(d1 + px + 1) : lanes::splat(inf);
                const lanes::V4f top = b < a ? b : a, bottom = d < c ? d : c;
                const lanes::V4f nearest = bottom < top ? bottom : top;
                for (int q = 0; q < 4; ++q) out[x + q] = {lo[x + q], hi[x + q], nearest[q]};
            }
            for (; x < ww; ++x) {
                const int px = wx0 + x;
                out[x] = {lo[x], hi[x],
                          std::min(std::min(vp.depthAt(px, y), vp.depthAt(px + 1, y)),
                                   std::min(vp.depthAt(px, y + 1), vp.depthAt(px + 1, y + 1)))};
            }
        }
    });
}

}  // namespace headbooth::pipeline::texture::detail
