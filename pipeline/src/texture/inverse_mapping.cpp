// Lempitsky et al. §3.1: inverse texture mapping with per-texel level-of-detail weights w = n·v.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <list>
#include <mutex>

#include "headbooth/pipeline/texture/steps.h"
#include "inverse_mapping_internal.h"
#include "lanes.h"

namespace headbooth::pipeline::texture {

namespace {

// A UV rasterisation with the layout it was made for (a copy of the UVs and triangles,
// compared bytewise: exact, and faster than hashing 1.5 MB per run) and the size.
struct UvCacheEntry {
    std::vector<core::Vec2f> uvs;
    std::vector<core::Triangle> triangles;
    int width = 0, height = 0;
    std::shared_ptr<const core::UvBuffer> uv;
    std::vector<std::uint8_t> covered;
    std::size_t coveredCount = 0;

    bool holds(const core::Mesh& mesh, int w, int h) const {
        return uv && width == w && height == h && sameBytes(uvs, mesh.uvs) &&
               sameBytes(triangles, mesh.triangles);
    }
    template <typename T>
    static bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
        return a.size() == b.size() &&
               (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
    }
};
// The last few rasterisations, most recently used first: one layout at the atlas sizes the
// pipeline chooses between (texture::atlasSizeForView: 512, 1024, 2048 ≈ 70 MB together), so
// that visitors whose photographs pick different sizes do not evict each other's.
constexpr std::size_t kUvCacheEntries = 4;
std::mutex uvCacheMutex;
std::list<UvCacheEntry> uvCache;

}  // namespace

Result<TexelSurface> texelSurface(const core::Mesh& mesh, int width, int height, int threads) {
    if (width < 16 || height < 16 || width > 16384 || height > 16384)
        return makeError(Errc::BadInput, "texture size " + std::to_string(width) + "x" +
                                             std::to_string(height) +
                                             " is outside 16..16384 texels");
    if (mesh.uvs.size() != mesh.positions.size() || mesh.positions.empty())
        return makeError(Errc::InvalidMesh, "mesh has no texture coordinates (uvs) for its " +
                                                std::to_string(mesh.positions.size()) +
                                                " vertices");
    TexelSurface s;
    s.width = width;
    s.height = height;
    {
        std::lock_guard<std::mutex> lock(uvCacheMutex);
        for (auto it = uvCache.begin(); it != uvCache.end(); ++it)
            if (it->holds(mesh, width, height)) {
                uvCache.splice(uvCache.begin(), uvCache, it);
                s.uv = it->uv;
                s.covered = it->covered;
                s.coveredCount = it->coveredCount;
                return s;
            }
    }
    core::RasterOptions ro;
    ro.threads = threads;
    auto uv = std::make_shared<core::UvBuffer>(core::rasterizeUv(mesh, width, height, ro));
    const std::size_t n = static_cast<std::size_t>(width) * height;
    s.covered.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t t = uv->triangle[i];
        s.covered[i] = t != core::kNoTriangle;
        s.coveredCount += s.covered[i];
    }
    s.uv = std::move(uv);
    std::lock_guard<std::mutex> lock(uvCacheMutex);
    uvCache.push_front({mesh.uvs, mesh.triangles, width, height, s.uv, s.covered, s.coveredCount});
    if (uvCache.size() > kUvCacheEntries) uvCache.pop_back();
    return s;
}

namespace {

using detail::checkImages;
using detail::kMaxViews;
using detail::prepareViewPass;
using detail::ViewPass;

// The RGB of the pixel at p and of its right neighbour as lanes 0–2 (lane 3: unused), from
// two 4-byte loads inside the pair's 6 bytes.
inline std::pair<lanes::V4f, lanes::V4f> pixelPair(const std::uint8_t* p) {
    lanes::V4b a, b;
    std::memcpy(&a, p, sizeof a);      // R G B of p, R of the neighbour
    std::memcpy(&b, p + 2, sizeof b);  // B of p, R G B of the neighbour
    return {__builtin_convertvector(a, lanes::V4f),
            __builtin_convertvector(__builtin_shufflevector(b, b, 1, 2, 3, 0), lanes::V4f)};
}

// Bilinear RGB at (x0 + ax, y0 + ay), 0..1: per channel top = c00 + ax·(c01 − c00), likewise
// bottom, then top + ay·(bottom − top), over 255 — the channels as lanes.
inline void bilinearRgb(const Image8& im, int x0, int y0, float ax, float ay, float* dst) {
    const auto [c00, c01] = pixelPair(im.row(y0) + x0 * 3);
    const auto [c10, c11] = pixelPair(im.row(y0 + 1) + x0 * 3);
    const lanes::V4f top = c00 + ax * (c01 - c00);
    const lanes::V4f bot = c10 + ax * (c11 - c10);
    const lanes::V4f v = (top + ay * (bot - top)) * (1.f / 255.f);
    std::memcpy(dst, &v, 3 * sizeof(float));
}

// mirrorFill of row y: each texel keeps whichever of its own sample and its mirror's (column
// W−1−x) has the larger weight; `direct` (if given, the whole map's flags) is set to 1 where
// the texel kept its own sample with weight > 0.
void mirrorRow(ViewTexture& profile, std::uint8_t* direct, int y) {
    const int W = profile.weight.width;
    float* w = &profile.weight.data[static_cast<std::size_t>(y) * W];
    float* c = &profile.colour.data[static_cast<std::size_t>(y) * W * 3];
    std::uint8_t* d = direct ? direct + static_cast<std::size_t>(y) * W : nullptr;
    for (int x = 0; x < (W + 1) / 2; ++x) {
        const int m = W - 1 - x;
        const float wa = w[x], wb = w[m];
        if (wa == wb) {
            if (d) d[x] = d[m] = wa > 0;
            continue;
        }
        // Copy the better-seen side onto the other one.
        const int from = wa > wb ? x : m, to = wa > wb ? m : x;
        w[to] = w[from];
        for (int k = 0; k < 3; ++k) c[to * 3 + k] = c[from * 3 + k];
        if (d) {
            d[from] = 1;
            d[to] = 0;
        }
    }
}

// What mapRow needs besides the row: the views' passes and outputs, the options' tolerances.
struct RowContext {
    const core::Mesh& mesh;
    const TexelSurface& surface;
    std::vector<ViewPass>& passes;
    std::vector<MappedView>& out;
    bool haveNormals;
    int stride, extraStride, margin;
    float depthTol, slopeTol;
};

// The vertex the lanes of unmapped texels read: zero geometry never faces a view.
const core::Vec3f kZeroVertex = core::Vec3f::Zero();
// The triangle those lanes read the warp's vertex offsets from (vertex 0: any valid index).
const core::Triangle kVertexZeroTriangle = core::Triangle::Zero();

// Lanes where the comparison holds (GCC vector comparisons give −1 for true, 0 for false).
inline bool lane(lanes::V4i mask, int l) {
    return mask[l] != 0;
}

// Maps row y, four consecutive texels per step: the surface point and normal, the weights
// w = n·v, the projections and the visibility tolerances of the four texels as lanes (the
// same float operations per lane for every texel, so the result does not depend on a texel's
// position in its group of four), then per texel that faces a view inside its image the depth
// table checks, the photo lookup and the writes. `sink` collects the extra images' samples.
void mapRow(const RowContext& cx, int y, std::vector<std::vector<std::vector<ExtraSample>>>& sink) {
    using lanes::V4f;
    using lanes::V4i;
    const core::Mesh& mesh = cx.mesh;
    const int W = cx.surface.width;
    const std::size_t V = cx.passes.size();
    const std::size_t rowStart = static_cast<std::size_t>(y) * W;
    for (int xb = 0; xb < W; xb += 4) {
        // The group's covered texels; the others get zero geometry (never facing a view).
        int live = 0;
        for (int l = 0; l < 4; ++l) {
            const int x = xb + l;
            if (x < W && cx.surface.covered[rowStart + x] &&
                (cx.stride == 1 || (x + y) % cx.stride == 0))
                live |= 1 << l;
        }
        if (!live) continue;
        // TexelSurface::point / normal per lane, gathered into lanes: P = b0·p0 + b1·p1 + b2·p2.
        // Vertex pointers per lane (a zero vertex for the texels not mapped), then each
        // coordinate of the four texels' vertices built as one vector from its four scalars.
        const core::Vec3f* pos[3][4];
        const core::Vec3f* nor[3][4];
        const core::Triangle* tris[4];  // for the correction warps' vertex offsets
        V4f b1{}, b2{};
        for (int l = 0; l < 4; ++l) {
            if (!(live >> l & 1)) {
                for (int k = 0; k < 3; ++k) pos[k][l] = nor[k][l] = &kZeroVertex;
                tris[l] = &kVertexZeroTriangle;
                continue;
            }
            const std::size_t i = rowStart + xb + l;
            const core::Triangle& tri = mesh.triangles[cx.surface.uv->triangle[i]];
            tris[l] = &tri;
            const Eigen::Vector2f bc = cx.surface.uv->bary[i];
            b1[l] = bc.x();
            b2[l] = bc.y();
            for (int k = 0; k < 3; ++k) {
                pos[k][l] = &mesh.positions[tri[k]];
                nor[k][l] = cx.haveNormals ? &mesh.normals[tri[k]] : &kZeroVertex;
            }
        }
        const auto gather = [](const core::Vec3f* const(&q)[4], int c) {
            return V4f{(*q[0])[c], (*q[1])[c], (*q[2])[c], (*q[3])[c]};
        };
        const V4f b0 = 1.f - b1 - b2;
        V4f P[3], N[3];
        for (int c = 0; c < 3; ++c)
            P[c] = b0 * gather(pos[0], c) + b1 * gather(pos[1], c) + b2 * gather(pos[2], c);
        if (cx.haveNormals) {
            for (int c = 0; c < 3; ++c)
                N[c] = b0 * gather(nor[0], c) + b1 * gather(nor[1], c) + b2 * gather(nor[2], c);
        } else {
            // The face normal (p1 − p0) × (p2 − p0).
            V4f e1[3], e2[3];
            for (int c = 0; c < 3; ++c) {
                e1[c] = gather(pos[1], c) - gather(pos[0], c);
                e2[c] = gather(pos[2], c) - gather(pos[0], c);
            }
            N[0] = e1[1] * e2[2] - e1[2] * e2[1];
            N[1] = e1[2] * e2[0] - e1[0] * e2[2];
            N[2] = e1[0] * e2[1] - e1[1] * e2[0];
        }
        const V4f nn = N[0] * N[0] + N[1] * N[1] + N[2] * N[2];
        // n·v unnormalised per view first: the square roots and divisions only for groups
        // that face some view (the sign of w is that of N·v).
        V4f dots[kMaxViews];
        V4i facing{};
        for (std::size_t v = 0; v < V; ++v) {
            const ViewPass& vp = cx.passes[v];
            V4f t[3];
            if (vp.ortho) {
                for (int c = 0; c < 3; ++c) t[c] = lanes::splat(vp.dirOrtho[c]);
            } else {
                for (int c = 0; c < 3; ++c) t[c] = vp.centre[c] - P[c];
                const V4f len2 = t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
                const V4f len = lanes::sqrt(len2);
                for (int c = 0; c < 3; ++c) t[c] = len2 > 0.f ? t[c] / len : t[c];
            }
            dots[v] = N[0] * t[0] + N[1] * t[1] + N[2] * t[2];
            facing |= dots[v] > 0.f;
        }
        if (!(facing[0] | facing[1] | facing[2] | facing[3])) continue;
        const V4i hasLength = nn > 0.f;
        const V4f invLen = hasLength ? lanes::invSqrt(nn) : lanes::splat(0.f);
        for (std::size_t v = 0; v < V; ++v) {
            ViewPass& vp = cx.passes[v];
            const V4f w = hasLength ? dots[v] * invLen : dots[v];
            V4i ok = w > 0.f;
            if (!(ok[0] | ok[1] | ok[2] | ok[3])) continue;
            // Camera coordinates (the view's R, t; View::project's maths) and the projection.
            V4f cam[3];
            for (int r = 0; r < 3; ++r)
                cam[r] = vp.Rf(r, 0) * P[0] + vp.Rf(r, 1) * P[1] + vp.Rf(r, 2) * P[2] + vp.tf[r];
            const V4f depth = cam[2];
            V4f u, vv;
            if (vp.ortho) {
                u = vp.sx * cam[0] + vp.ccx;
                vv = vp.sy * cam[1] + vp.ccy;
            } else {
                ok &= depth > 0.f;
                u = vp.sx * cam[0] / depth + vp.ccx;
                vv = vp.sy * cam[1] / depth + vp.ccy;
            }
            const float xMax = static_cast<float>(vp.iw - 1), yMax = static_cast<float>(vp.ih - 1);
            const V4i facingView = ok;
            ok &= (u >= 0.f) & (vv >= 0.f) & (u <= xMax) & (vv <= yMax);
            const V4i cropped = facingView & ~ok;
            for (int l = 0; l < 4; ++l)
                if (lane(cropped, l)) cx.out[v].beyondFrame[rowStart + xb + l] = 1;
            if (!(ok[0] | ok[1] | ok[2] | ok[3])) continue;
            // Pixel footprint in mm at this depth; the visibility tolerances grow with it over
            // n·v (grazing surfaces change depth quickly within a pixel).
            const V4f pixelMm = vp.ortho ? lanes::splat(vp.pixelMm) : depth * vp.pixelMm;
            const V4f slope = pixelMm / (w < 0.05f ? lanes::splat(0.05f) : w);
            const V4f tol = cx.depthTol + cx.slopeTol * slope;
            const V4f edgeTol = cx.depthTol + (cx.slopeTol + cx.margin) * slope;
            // Where the photo is sampled: the projection moved by the view's correction warp,
            // the vertex offsets interpolated like the point (visibility below is the mesh's
            // own projection, the depth buffer's).
            V4f qu = u, qv = vv;
            const bool warped = !vp.vertexOffset.empty();
            if (warped) {
                V4f o[3][2];
                for (int k = 0; k < 3; ++k)
                    for (int l = 0; l < 4; ++l) {
                        const Eigen::Vector2f& d = vp.vertexOffset[(*tris[l])[k]];
                        o[k][0][l] = d.x();
                        o[k][1][l] = d.y();
                    }
                qu += b0 * o[0][0] + b1 * o[1][0] + b2 * o[2][0];
                qv += b0 * o[0][1] + b1 * o[1][1] + b2 * o[2][1];
            }
            for (int l = 0; l < 4; ++l) {
                if (!lane(ok, l)) continue;
                const std::size_t i = rowStart + xb + l;
                const float d = depth[l];
                // u, vv ≥ 0 here: truncation is floor.
                const int fx = static_cast<int>(u[l]), fy = static_cast<int>(vv[l]);
                // Visible: the depth is at most the nearest surface over the bilinear
                // footprint (min over the 2×2 pixels) plus the tolerance.
                if (cx.margin >= 0) {
                    const unsigned wx = static_cast<unsigned>(fx - vp.visX0),
                                   wy = static_cast<unsigned>(fy - vp.visY0);
                    // Outside the window the footprint is all background: the edge check
                    // below fails there.
                    if (wx >= static_cast<unsigned>(vp.visW) ||
                        wy >= static_cast<unsigned>(vp.visH))
                        continue;
                    const ViewPass::Vis vis = vp.vis[static_cast<std::size_t>(wy) * vp.visW + wx];
                    if (!(d <= vis.nearest + tol[l])) continue;
                    // Every pixel of the footprint grown by `margin` must show this surface:
                    // background (+inf) or another surface (depth step) there means the
                    // bilinear sample mixes in colours that are not this texel's.
                    if (!(vis.hi - d <= edgeTol[l]) || !(d - vis.lo <= edgeTol[l])) continue;
                } else {
                    float zmin = std::numeric_limits<float>::infinity();
                    for (int dy = 0; dy <= 1; ++dy)
                        for (int dx = 0; dx <= 1; ++dx)
                            zmin = std::min(zmin, vp.depthAt(fx + dx, fy + dy));
                    if (!(d <= zmin + tol[l])) continue;
                }
                // Bilinear sample at the (warped) projection.
                const int iw = vp.iw, ih = vp.ih;
                const Eigen::Vector2f q(qu[l], qv[l]);
                if (warped && !(q.x() >= 0 && q.y() >= 0 && q.x() <= iw - 1 && q.y() <= ih - 1))
                    continue;
                const int x0 = std::min(static_cast<int>(q.x()), iw - 2),
                          y0 = std::min(static_cast<int>(q.y()), ih - 2);
                // Foreground mask (eroded): every pixel the bilinear sample reads must be head.
                if (vp.foreground) {
                    const std::uint8_t* m0 =
                        &vp.foreground->data[static_cast<std::size_t>(y0) * iw + x0];
                    if (!(m0[0] && m0[1] && m0[iw] && m0[iw + 1])) continue;
                }
                if (!vp.sampleAt.empty()) vp.sampleAt[i] = y0 * iw + x0;
                const float ax = q.x() - x0, ay = q.y() - y0;
                ViewTexture& t = cx.out[v].texture;
                float* dst = &t.colour.data[i * 3];
                bilinearRgb(*vp.images[0], x0, y0, ax, ay, dst);
                t.weight.data[i] = w[l];
                if (vp.images.size() > 1 && (xb + l + y) % cx.extraStride == 0)
                    for (std::size_t k = 1; k < vp.images.size(); ++k) {
                        ExtraSample s;
                        s.texel = static_cast<std::uint32_t>(i);
                        s.weight = w[l];
                        s.flash = {dst[0], dst[1], dst[2]};
                        bilinearRgb(*vp.images[k], x0, y0, ax, ay, s.extra.data());
                        sink[v][k - 1].push_back(s);
                    }
            }
        }
    }
}

}  // namespace

Result<std::vector<MappedView>> inverseMapViews(const core::Mesh& mesh, const TexelSurface& surface,
                                                const std::vector<ViewImages>& views,
                                                const InverseMappingOptions& options) {
    if (views.empty()) return makeError(Errc::BadInput, "inverseMap: no view given");
    if (views.size() > kMaxViews)
        return makeError(Errc::BadInput, "inverseMap: at most " + std::to_string(kMaxViews) +
                                             " views in one pass, got " +
                                             std::to_string(views.size()));
    std::vector<ViewPass> passes(views.size());
    for (std::size_t v = 0; v < views.size(); ++v) {
        if (!views[v].view) return makeError(Errc::BadInput, "inverseMap: null view");
        auto ok = checkImages(*views[v].view, views[v].images);
        if (!ok) return ok.error();
        passes[v].view = views[v].view;
        passes[v].images = views[v].images;
        if (const Image8* fg = views[v].foreground) {
            const core::View& view = *views[v].view;
            if (fg->empty() || fg->channels != 1 || fg->width != view.width ||
                fg->height != view.height)
                return makeError(Errc::BadInput,
                                 "foreground mask for view '" + view.name + "' is " +
                                     std::to_string(fg->width) + "x" + std::to_string(fg->height) +
                                     "x" + std::to_string(fg->channels) + " but must be " +
                                     std::to_string(view.width) + "x" +
                                     std::to_string(view.height) + " with 1 channel");
            passes[v].foreground = fg;
        }
        if (options.recordFootprint)
            passes[v].sampleAt.assign(static_cast<std::size_t>(surface.width) * surface.height, -1);
    }
    // The views' depth buffers and tables, one view per thread (each view's own work then on
    // one thread: its serial parts — vertex projection, triangle set-up, the drawn box — overlap
    // instead of adding up; the same values for any split).
    {
        const int workers = std::min(threadCount(options.threads), static_cast<int>(views.size()));
        InverseMappingOptions perView = options;
        if (workers > 1) perView.threads = 1;
        parallelFor(static_cast<int>(views.size()), workers, [&](int v0, int v1) {
            for (int v = v0; v < v1; ++v)
                prepareViewPass(passes[v], mesh, perView, views[v].pixelOffset);
        });
    }
    const int W = surface.width, H = surface.height;
    const std::size_t V = views.size();
    std::vector<MappedView> out(V);
    // The views' full-size outputs (64 MB each at 2048²). Allocated by this thread: a worker
    // thread would take them from its own malloc arena, whose heaps glibc maps and unmaps per
    // run (fresh pages, page faults on every run). Not zero-filled here: the workers zero each
    // row just before mapping it (in parallel, and the row is then in cache for the writes).
    for (std::size_t v = 0; v < V; ++v) {
        out[v].texture.colour = ImageF(W, H, 3, core::Uninitialised{});
        out[v].texture.weight = Plane(W, H, core::Uninitialised{});
        out[v].beyondFrame.resize(static_cast<std::size_t>(W) * H);  // zeroed per row below
    }
    const int stride = std::max(1, options.stride);
    const int extraStride = std::max(1, options.extraStride);
    // The rows in one contiguous band per thread. Sparse extra samples are collected per band
    // and view into vectors reserved here for the band's maximum count (no reallocation and
    // copying while the loop pushes, no allocation in the workers), then concatenated in band
    // order: row-major order as a serial loop.
    const int bands = std::min(threadCount(options.threads), H);
    const int bandRows = (H + bands - 1) / bands;
    const std::size_t perRow = static_cast<std::size_t>((W + extraStride - 1) / extraStride);
    std::vector<std::vector<std::vector<std::vector<ExtraSample>>>> extraBands(V);
    for (std::size_t v = 0; v < V; ++v) {
        out[v].extra.resize(passes[v].images.size() - 1);
        extraBands[v].resize(out[v].extra.size(), std::vector<std::vector<ExtraSample>>(bands));
        for (auto& perBand : extraBands[v])
            for (int b = 0; b < bands; ++b)
                // Band 0 becomes the view's list: room for all bands' samples.
                perBand[b].reserve(perRow * static_cast<std::size_t>(b == 0 ? H : bandRows));
    }
    const bool mirror = options.mirrorView >= 0 && static_cast<std::size_t>(options.mirrorView) < V;
    const std::size_t mirrorView = mirror ? static_cast<std::size_t>(options.mirrorView) : 0;
    if (mirror) out[mirrorView].direct.assign(static_cast<std::size_t>(W) * H, 0);
    const RowContext rc{mesh,
                        surface,
                        passes,
                        out,
                        mesh.normals.size() == mesh.positions.size(),
                        stride,
                        extraStride,
                        options.edgeMarginPx,
                        static_cast<float>(options.depthToleranceMm),
                        static_cast<float>(options.slopeTolerance)};
    parallelFor(bands, options.threads, [&](int band0, int band1) {
        for (int band = band0; band < band1; ++band) {
            // The band's sample lists are moved here for the loop and back after it: the
            // bands' vector headers sit side by side in memory, and pushing to them in place
            // from two threads would write one cache line from both on every sample.
            std::vector<std::vector<std::vector<ExtraSample>>> sink(V);
            for (std::size_t v = 0; v < V; ++v)
                for (auto& perBand : extraBands[v]) sink[v].push_back(std::move(perBand[band]));
            for (int y = band * bandRows; y < std::min(H, (band + 1) * bandRows); ++y) {
                for (std::size_t v = 0; v < V; ++v) {
                    ViewTexture& t = out[v].texture;
                    std::fill_n(t.colour.row(y), static_cast<std::size_t>(W) * 3, 0.f);
                    std::fill_n(&t.weight.data[static_cast<std::size_t>(y) * W], W, 0.f);
                    std::fill_n(&out[v].beyondFrame[static_cast<std::size_t>(y) * W], W, 0);
                }
                mapRow(rc, y, sink);
                if (mirror) mirrorRow(out[mirrorView].texture, out[mirrorView].direct.data(), y);
            }
            for (std::size_t v = 0; v < V; ++v)
                for (std::size_t k = 0; k < sink[v].size(); ++k)
                    extraBands[v][k][band] = std::move(sink[v][k]);
        }
    });
    if (options.recordFootprint)
        for (std::size_t v = 0; v < V; ++v) {
            const ViewPass& vp = passes[v];
            Image8& fp = out[v].footprint;
            fp = Image8(vp.iw, vp.ih, 1, 0);
            for (const std::int32_t p : vp.sampleAt)
                if (p >= 0)
                    for (const int o : {0, 1, vp.iw, vp.iw + 1}) fp.data[p + o] = 255;
        }
    for (std::size_t v = 0; v < V; ++v)
        for (std::size_t k = 0; k < out[v].extra.size(); ++k) {
            auto& perBand = extraBands[v][k];
            out[v].extra[k] = std::move(perBand[0]);
            for (int b = 1; b < bands; ++b)
                out[v].extra[k].insert(out[v].extra[k].end(), perBand[b].begin(), perBand[b].end());
        }
    return out;
}

Result<std::vector<ViewTexture>> inverseMap(const core::Mesh& mesh, const TexelSurface& surface,
                                            const core::View& view,
                                            const std::vector<const Image8*>& images,
                                            const InverseMappingOptions& options) {
    auto mapped = inverseMapViews(mesh, surface, {ViewImages{&view, images}}, options);
    if (!mapped) return mapped.error();
    MappedView& m = (*mapped)[0];
    std::vector<ViewTexture> out;
    out.push_back(std::move(m.texture));
    const int W = surface.width, H = surface.height;
    for (const auto& samples : m.extra) {
        ViewTexture t{ImageF(W, H, 3), Plane(W, H, 0.f)};
        for (const ExtraSample& s : samples) {
            t.weight.data[s.texel] = s.weight;
            for (int c = 0; c < 3; ++c) t.colour.data[s.texel * 3 + c] = s.extra[c];
        }
        out.push_back(std::move(t));
    }
    return out;
}

void mirrorFill(ViewTexture& profile, std::vector<ViewTexture*> extra) {
    const int W = profile.weight.width, H = profile.weight.height;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W / 2; ++x) {
            const int m = W - 1 - x;
            const float wa = profile.weight.at(x, y), wb = profile.weight.at(m, y);
            if (wa == wb) continue;
            // Copy the better-seen side onto the other one.
            const int from = wa > wb ? x : m, to = wa > wb ? m : x;
            profile.weight.at(to, y) = profile.weight.at(from, y);
            for (int c = 0; c < 3; ++c) profile.colour.at(to, y, c) = profile.colour.at(from, y, c);
            for (ViewTexture* e : extra) {
                e->weight.at(to, y) = e->weight.at(from, y);
                for (int c = 0; c < 3; ++c) e->colour.at(to, y, c) = e->colour.at(from, y, c);
            }
        }
}

void mirrorFill(ViewTexture& profile, std::vector<std::uint8_t>* direct, int threads) {
    const int H = profile.weight.height;
    if (direct) direct->assign(profile.weight.size(), 0);
    // Each row is its own mirror image (column x ↔ W−1−x): rows are independent.
    parallelFor(H, threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) mirrorRow(profile, direct ? direct->data() : nullptr, y);
    });
}

ViewTexture combineByWeight(const ViewTexture& a, const ViewTexture& b) {
    ViewTexture out = a;
    for (std::size_t i = 0; i < out.weight.size(); ++i)
        if (b.weight.data[i] > a.weight.data[i]) {
            out.weight.data[i] = b.weight.data[i];
            for (int c = 0; c < 3; ++c) out.colour.data[i * 3 + c] = b.colour.data[i * 3 + c];
        }
    return out;
}

}  // namespace headbooth::pipeline::texture
