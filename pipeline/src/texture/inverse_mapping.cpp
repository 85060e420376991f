// Seed 1 §3.1: inverse texture mapping with per-texel level-of-detail weights w = n·v.
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include "headbooth/pipeline/texture/steps.h"

namespace headbooth::pipeline::texture {

namespace {

// The last UV rasterisation, keyed by a hash of the layout (UVs, triangles) and the size.
struct UvCacheEntry {
    std::uint64_t key = 0;
    int width = 0, height = 0;
    std::shared_ptr<const core::UvBuffer> uv;
    std::vector<std::uint8_t> covered;
    std::size_t coveredCount = 0;
};
std::mutex uvCacheMutex;
UvCacheEntry uvCache;

std::uint64_t layoutKey(const core::Mesh& mesh) {
    // FNV-1a over the raw bytes of the UVs and triangles.
    std::uint64_t h = 1469598103934665603ull;
    auto mix = [&](const void* data, std::size_t bytes) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t k = 0; k < bytes; ++k) h = (h ^ p[k]) * 1099511628211ull;
    };
    const std::size_t nu = mesh.uvs.size(), nt = mesh.triangles.size();
    mix(&nu, sizeof nu);
    mix(&nt, sizeof nt);
    for (const auto& uv : mesh.uvs) mix(uv.data(), 2 * sizeof(float));
    for (const auto& t : mesh.triangles) mix(t.data(), 3 * sizeof(t[0]));
    return h;
}

}  // namespace

Result<TexelSurface> texelSurface(const core::Mesh& mesh, int width, int height, int threads) {
    if (width < 16 || height < 16 || width > 16384 || height > 16384)
        return makeError("InvalidArgument", "texture size " + std::to_string(width) + "x" +
                                                std::to_string(height) +
                                                " is outside 16..16384 texels");
    if (mesh.uvs.size() != mesh.positions.size() || mesh.positions.empty())
        return makeError("InvalidMesh", "mesh has no texture coordinates (uvs) for its " +
                                            std::to_string(mesh.positions.size()) + " vertices");
    const std::uint64_t key = layoutKey(mesh);
    TexelSurface s;
    s.width = width;
    s.height = height;
    {
        std::lock_guard<std::mutex> lock(uvCacheMutex);
        if (uvCache.uv && uvCache.key == key && uvCache.width == width &&
            uvCache.height == height) {
            s.uv = uvCache.uv;
            s.covered = uvCache.covered;
            s.coveredCount = uvCache.coveredCount;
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
    uvCache = {key, width, height, s.uv, s.covered, s.coveredCount};
    return s;
}

Result<std::vector<ViewTexture>> inverseMap(const core::Mesh& mesh, const TexelSurface& surface,
                                            const core::View& view,
                                            const std::vector<const Image8*>& images,
                                            const InverseMappingOptions& options) {
    if (images.empty()) return makeError("InvalidArgument", "inverseMap: no image given");
    for (const Image8* im : images) {
        if (!im || im->empty() || im->channels != 3)
            return makeError("InvalidArgument",
                             "inverseMap: image for view '" + view.name + "' is empty or not RGB");
        if (im->width != view.width || im->height != view.height)
            return makeError("InvalidArgument",
                             "image for view '" + view.name + "' is " + std::to_string(im->width) +
                                 "x" + std::to_string(im->height) + " but the view is " +
                                 std::to_string(view.width) + "x" + std::to_string(view.height));
    }
    core::RasterOptions ro;
    ro.threads = options.threads;
    ro.cullBackFaces = true;
    const core::ViewBuffer vb = core::rasterizeView(mesh, view, ro);
    const int W = surface.width, H = surface.height;
    std::vector<ViewTexture> out(images.size());
    for (auto& t : out) {
        t.colour = ImageF(W, H, 3);
        t.weight = Plane(W, H, 0.f);
    }
    const int iw = view.width, ih = view.height;
    const bool ortho = view.projection == core::Projection::Orthographic;
    const bool haveNormals = mesh.normals.size() == mesh.positions.size();
    const int stride = std::max(1, options.stride);
    const int extraStride = std::max(1, options.extraStride);
    const int margin = options.edgeMarginPx;
    const Eigen::Matrix3f Rf = view.R.cast<float>();
    const core::Vec3f tf = view.t.cast<float>();
    const core::Vec3f dirOrtho = (-view.R.transpose().col(2)).cast<float>();
    const core::Vec3f centre = view.centre().cast<float>();
    const float sx = static_cast<float>(ortho ? view.scale : view.fx);
    const float sy = static_cast<float>(ortho ? view.scale : view.fy);
    const float ccx = static_cast<float>(view.cx), ccy = static_cast<float>(view.cy);
    auto depthAt = [&](int x, int y) {
        if (x < 0 || y < 0 || x >= iw || y >= ih) return std::numeric_limits<float>::infinity();
        return vb.depth[static_cast<std::size_t>(y) * iw + x];
    };
    // Edge check tables: min and max depth over the pixel block [x − m, x + 1 + m] ×
    // [y − m, y + 1 + m] (pixels outside the image count as +inf), by separable min/max filters.
    // "Every pixel of the block is within ±tol of the texel's depth" is then
    // max − depth ≤ tol and depth − min ≤ tol: two lookups instead of (2 + 2m)² per texel.
    std::vector<float> blockMin, blockMax;
    if (margin >= 0) {
        const std::size_t np = static_cast<std::size_t>(iw) * ih;
        std::vector<float> rowMin(np), rowMax(np);
        blockMin.resize(np);
        blockMax.resize(np);
        const int k = 2 + 2 * margin;
        parallelRows(ih, options.threads, [&](int r0, int r1) {
            for (int y = r0; y < r1; ++y)
                for (int x = 0; x < iw; ++x) {
                    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
                    for (int d = 0; d < k; ++d) {
                        const float z = depthAt(x - margin + d, y);
                        lo = std::min(lo, z);
                        hi = std::max(hi, z);
                    }
                    rowMin[static_cast<std::size_t>(y) * iw + x] = lo;
                    rowMax[static_cast<std::size_t>(y) * iw + x] = hi;
                }
        });
        parallelRows(ih, options.threads, [&](int r0, int r1) {
            for (int y = r0; y < r1; ++y)
                for (int x = 0; x < iw; ++x) {
                    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
                    for (int d = 0; d < k; ++d) {
                        const int yy = y - margin + d;
                        if (yy < 0 || yy >= ih) {
                            hi = std::numeric_limits<float>::infinity();
                            continue;
                        }
                        const std::size_t j = static_cast<std::size_t>(yy) * iw + x;
                        lo = std::min(lo, rowMin[j]);
                        hi = std::max(hi, rowMax[j]);
                    }
                    blockMin[static_cast<std::size_t>(y) * iw + x] = lo;
                    blockMax[static_cast<std::size_t>(y) * iw + x] = hi;
                }
        });
    }
    parallelRows(H, options.threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t i = static_cast<std::size_t>(y) * W + x;
                if (!surface.covered[i]) continue;
                if (stride > 1 && (x + y) % stride != 0) continue;
                // Camera coordinates in float (the view's R, t; same maths as View::project).
                // TexelSurface::point / normal, written out so that the triangle is fetched
                // once for both.
                const core::Triangle& tri = mesh.triangles[surface.uv->triangle[i]];
                const Eigen::Vector2f bc = surface.uv->bary[i];
                const float b0 = 1.f - bc.x() - bc.y();
                const core::Vec3f P = b0 * mesh.positions[tri[0]] +
                                      bc.x() * mesh.positions[tri[1]] +
                                      bc.y() * mesh.positions[tri[2]];
                core::Vec3f N;
                if (haveNormals) {
                    N = b0 * mesh.normals[tri[0]] + bc.x() * mesh.normals[tri[1]] +
                        bc.y() * mesh.normals[tri[2]];
                } else {
                    const core::Vec3f& pa = mesh.positions[tri[0]];
                    N = (mesh.positions[tri[1]] - pa).cross(mesh.positions[tri[2]] - pa);
                }
                core::Vec3f toCam = ortho ? dirOrtho : core::Vec3f(centre - P);
                if (!ortho) toCam.normalize();
                // Clearly back-facing (cosine below −10⁻⁴ before normalising N; rounding of
                // the normalisation is ~10⁻⁷): w ≤ 0 anyway, skip the square root and divisions.
                const float rawDot = N.dot(toCam);
                if (rawDot < 0 && rawDot * rawDot > 1e-8f * N.squaredNorm()) continue;
                const float nlen = N.norm();
                if (nlen > 0) N /= nlen;
                const core::Vec3f c = Rf * P + tf;
                const float w = N.dot(toCam);
                if (w <= 0) continue;
                const float depth = c.z();
                if (!ortho && depth <= 0) continue;
                const Eigen::Vector2f px =
                    ortho ? Eigen::Vector2f(sx * c.x() + ccx, sy * c.y() + ccy)
                          : Eigen::Vector2f(sx * c.x() / depth + ccx, sy * c.y() / depth + ccy);
                if (!(px.x() >= 0 && px.y() >= 0 && px.x() <= iw - 1 && px.y() <= ih - 1)) continue;
                // Pixel footprint in mm at this depth.
                const double pixelMm = ortho ? 1.0 / view.scale : depth / view.fx;
                const int fx = static_cast<int>(std::floor(px.x())),
                          fy = static_cast<int>(std::floor(px.y()));
                float zmin = std::numeric_limits<float>::infinity();
                for (int dy = 0; dy <= 1; ++dy)
                    for (int dx = 0; dx <= 1; ++dx)
                        zmin = std::min(zmin, depthAt(fx + dx, fy + dy));
                const double tol = options.depthToleranceMm +
                                   options.slopeTolerance * pixelMm / std::max(double(w), 0.05);
                if (!(depth <= zmin + tol)) continue;
                if (margin >= 0) {
                    // Every pixel of the footprint grown by `margin` must show this surface:
                    // background (+inf) or another surface (depth step) there means the
                    // bilinear sample mixes in colours that are not this texel's.
                    const double edgeTol =
                        options.depthToleranceMm +
                        (options.slopeTolerance + margin) * pixelMm / std::max(double(w), 0.05);
                    const std::size_t b = static_cast<std::size_t>(fy) * iw + fx;
                    if (!(blockMax[b] - depth <= edgeTol) || !(depth - blockMin[b] <= edgeTol))
                        continue;
                }
                // Bilinear sample.
                const int x0 = std::min(fx, iw - 2), y0i = std::min(fy, ih - 2);
                const float ax = static_cast<float>(px.x() - x0),
                            ay = static_cast<float>(px.y() - y0i);
                const std::size_t sampled =
                    (extraStride > 1 && (x + y) % extraStride != 0) ? 1 : images.size();
                for (std::size_t k = 0; k < sampled; ++k) {
                    const Image8& im = *images[k];
                    const std::uint8_t* r0 = im.row(y0i) + x0 * 3;
                    const std::uint8_t* r1 = im.row(y0i + 1) + x0 * 3;
                    float* dst = &out[k].colour.at(x, y, 0);
                    for (int c = 0; c < 3; ++c) {
                        const float top = r0[c] + ax * (r0[3 + c] - r0[c]);
                        const float bot = r1[c] + ax * (r1[3 + c] - r1[c]);
                        dst[c] = (top + ay * (bot - top)) * (1.f / 255.f);
                    }
                    out[k].weight.at(x, y) = w;
                }
            }
    });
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
