#include "headbooth/pipeline/core/rasterizer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "headbooth/parallel.h"

namespace headbooth::pipeline::core {

namespace {

// Vertex positions are snapped to a fixed-point grid of 1/256 px before any edge function is
// evaluated. Edge functions are then exact int64 values: two triangles sharing an edge see
// exactly negated values on it, and the top-left rule (below) gives each sample on the edge to
// exactly one of them — no cracks, no double coverage.
constexpr int kSubBits = 8;
constexpr std::int64_t kSub = std::int64_t{1} << kSubBits;
// |coordinate| limit (px) that keeps edge-function products inside int64 (2·(2^29)² < 2^63).
constexpr double kMaxCoord = double(std::int64_t{1} << (29 - kSubBits));
// Rows per work unit: small enough to balance threads, large enough to amortise binning.
constexpr int kBandRows = 16;

struct ScreenVertex {
    std::int64_t x = 0, y = 0;  ///< fixed point, 1/256 px; sample (i, j) sits at (i·256, j·256)
    float z = 0;                ///< camera depth (mm) for views, 0 for UV space
    bool valid = false;         ///< inside the coordinate range (and in front of a pinhole)
};

std::int64_t snap(double v) {
    return std::llround(v * double(kSub));
}

enum class Mode { View, Uv };

struct Setup {
    Mode mode = Mode::View;
    bool perspective = false;
    bool cullBackFaces = false;
};

// One triangle after setup: vertices reordered so that the signed area is positive in the
// y-down raster frame, with `order` mapping the reordered vertices back to the mesh triangle.
struct PreparedTriangle {
    std::int64_t x[3], y[3];
    float z[3];
    int order[3];
    std::int64_t area2;  ///< twice the signed area, > 0, fixed² units
    int minX, maxX, minY, maxY;
};

// Twice the signed area of (a, b, c) with E_ab(c) = (b - a) × (c - a) in the y-down frame.
std::int64_t edge(std::int64_t ax, std::int64_t ay, std::int64_t bx, std::int64_t by,
                  std::int64_t px, std::int64_t py) {
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

// Top-left rule for a positively oriented triangle (area > 0 with edge() above): an edge a→b
// owns the samples exactly on it when it is a "top" edge (horizontal, dx > 0) or a "left" edge
// (dy < 0). The reversed edge of the neighbour then never owns them.
bool ownsEdge(std::int64_t dx, std::int64_t dy) {
    return dy < 0 || (dy == 0 && dx > 0);
}

std::int64_t ceilDiv(std::int64_t a, std::int64_t b) {  // b > 0
    return a >= 0 ? (a + b - 1) / b : -((-a) / b);
}
std::int64_t floorDiv(std::int64_t a, std::int64_t b) {  // b > 0
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

bool prepare(const ScreenVertex* v[3], const Triangle& tri, const Setup& setup, int width,
             int height, PreparedTriangle& out) {
    if (!v[0]->valid || !v[1]->valid || !v[2]->valid) return false;
    std::int64_t area2 = edge(v[0]->x, v[0]->y, v[1]->x, v[1]->y, v[2]->x, v[2]->y);
    if (area2 == 0) return false;
    // Front-facing triangles (CCW from outside, mesh.h) have negative area in the y-down image
    // frame of a right-handed camera (x right, y down, z forward).
    if (setup.cullBackFaces && area2 > 0) return false;
    int order[3] = {0, 1, 2};
    if (area2 < 0) {
        std::swap(order[1], order[2]);
        area2 = -area2;
    }
    (void)tri;
    std::int64_t minx = std::numeric_limits<std::int64_t>::max(), miny = minx;
    std::int64_t maxx = std::numeric_limits<std::int64_t>::min(), maxy = maxx;
    for (int k = 0; k < 3; ++k) {
        const ScreenVertex& s = *v[order[k]];
        out.x[k] = s.x;
        out.y[k] = s.y;
        out.z[k] = s.z;
        out.order[k] = order[k];
        minx = std::min(minx, s.x);
        maxx = std::max(maxx, s.x);
        miny = std::min(miny, s.y);
        maxy = std::max(maxy, s.y);
    }
    out.area2 = area2;
    const std::int64_t x0 = std::max<std::int64_t>(0, ceilDiv(minx, kSub));
    const std::int64_t x1 = std::min<std::int64_t>(width - 1, floorDiv(maxx, kSub));
    const std::int64_t y0 = std::max<std::int64_t>(0, ceilDiv(miny, kSub));
    const std::int64_t y1 = std::min<std::int64_t>(height - 1, floorDiv(maxy, kSub));
    if (x0 > x1 || y0 > y1) return false;
    out.minX = int(x0);
    out.maxX = int(x1);
    out.minY = int(y0);
    out.maxY = int(y1);
    return true;
}

struct Target {
    int width = 0;
    std::int32_t* triangle = nullptr;
    Eigen::Vector2f* bary = nullptr;
    float* depth = nullptr;  ///< null in UV mode
};

// Rasterises rows [rowBegin, rowEnd] of one prepared triangle. Returns the number of samples
// that were already claimed by an earlier triangle (UV mode only).
std::size_t drawRows(const PreparedTriangle& t, std::int32_t id, const Setup& setup,
                     const Target& target, int rowBegin, int rowEnd) {
    const int y0 = std::max(t.minY, rowBegin);
    const int y1 = std::min(t.maxY, rowEnd);
    if (y0 > y1) return 0;
    // Edge k is opposite vertex k: E0 = edge(v1→v2), E1 = edge(v2→v0), E2 = edge(v0→v1), so
    // that Ek / area is the barycentric weight of vertex k.
    std::int64_t bias[3], stepX[3];
    const int a[3] = {1, 2, 0}, b[3] = {2, 0, 1};
    for (int k = 0; k < 3; ++k) {
        const std::int64_t dx = t.x[b[k]] - t.x[a[k]];
        const std::int64_t dy = t.y[b[k]] - t.y[a[k]];
        bias[k] = ownsEdge(dx, dy) ? 0 : -1;
        stepX[k] = -dy * kSub;  // E(p + (1 px, 0)) - E(p)
    }
    const double invArea = 1.0 / double(t.area2);
    std::size_t overlaps = 0;
    // Map reordered vertices back to the mesh triangle's (a, b, c) slots.
    int slot[3];
    for (int k = 0; k < 3; ++k) slot[t.order[k]] = k;  // slot[meshVertex] = reordered index
    const bool persp = setup.perspective;
    const float iz0 = persp ? 1.0f / t.z[0] : 0, iz1 = persp ? 1.0f / t.z[1] : 0,
                iz2 = persp ? 1.0f / t.z[2] : 0;
    for (int y = y0; y <= y1; ++y) {
        const std::int64_t py = std::int64_t(y) * kSub;
        const std::int64_t px0 = std::int64_t(t.minX) * kSub;
        std::int64_t e[3];
        for (int k = 0; k < 3; ++k)
            e[k] = edge(t.x[a[k]], t.y[a[k]], t.x[b[k]], t.y[b[k]], px0, py);
        float* depthRow = target.depth ? target.depth + std::size_t(y) * target.width : nullptr;
        if (!target.triangle) {
            // Depth only (view mode): the same depth values, no triangle ids or barycentrics.
            for (int x = t.minX; x <= t.maxX;
                 ++x, e[0] += stepX[0], e[1] += stepX[1], e[2] += stepX[2]) {
                if (e[0] + bias[0] < 0 || e[1] + bias[1] < 0 || e[2] + bias[2] < 0) continue;
                const double w[3] = {double(e[0]) * invArea, double(e[1]) * invArea,
                                     double(e[2]) * invArea};
                const float z = persp ? float(1.0 / (w[0] * iz0 + w[1] * iz1 + w[2] * iz2))
                                      : float(w[0] * t.z[0] + w[1] * t.z[1] + w[2] * t.z[2]);
                if (z < depthRow[x]) depthRow[x] = z;
            }
            continue;
        }
        std::int32_t* triRow = target.triangle + std::size_t(y) * target.width;
        Eigen::Vector2f* baryRow = target.bary + std::size_t(y) * target.width;
        for (int x = t.minX; x <= t.maxX;
             ++x, e[0] += stepX[0], e[1] += stepX[1], e[2] += stepX[2]) {
            if (e[0] + bias[0] < 0 || e[1] + bias[1] < 0 || e[2] + bias[2] < 0) continue;
            double w[3] = {double(e[0]) * invArea, double(e[1]) * invArea, double(e[2]) * invArea};
            if (depthRow) {
                float z;
                if (persp) {
                    const double s = w[0] * iz0 + w[1] * iz1 + w[2] * iz2;
                    z = float(1.0 / s);
                    // Perspective-correct weights: screen weights divided by depth, renormalised.
                    w[0] = w[0] * iz0 / s;
                    w[1] = w[1] * iz1 / s;
                    w[2] = w[2] * iz2 / s;
                } else {
                    z = float(w[0] * t.z[0] + w[1] * t.z[1] + w[2] * t.z[2]);
                }
                // Strict test: on equal depth the lower triangle index (drawn first) stays.
                if (!(z < depthRow[x])) continue;
                depthRow[x] = z;
            } else if (triRow[x] != kNoTriangle) {
                ++overlaps;
                continue;
            }
            triRow[x] = id;
            baryRow[x] = Eigen::Vector2f(float(w[slot[1]]), float(w[slot[2]]));
        }
    }
    return overlaps;
}

// Shared driver: prepares triangles, bins them into bands of rows and rasterises the bands in
// parallel. Each band is written by one thread only, and within a band triangles are drawn in
// index order, so the result does not depend on the thread count.
std::size_t rasterize(const Mesh& mesh, const std::vector<ScreenVertex>& verts, const Setup& setup,
                      int width, int height, const RasterOptions& options, const Target& target) {
    const std::size_t nt = mesh.triangles.size();
    std::vector<PreparedTriangle> prepared(nt);
    std::vector<char> live(nt, 0);
    for (std::size_t f = 0; f < nt; ++f) {
        const Triangle& tri = mesh.triangles[f];
        bool inRange = true;
        for (int k = 0; k < 3; ++k)
            if (tri[k] < 0 || std::size_t(tri[k]) >= verts.size()) inRange = false;
        if (!inRange) continue;
        const ScreenVertex* v[3] = {&verts[tri[0]], &verts[tri[1]], &verts[tri[2]]};
        live[f] = prepare(v, tri, setup, width, height, prepared[f]) ? 1 : 0;
    }
    const int bands = (height + kBandRows - 1) / kBandRows;
    std::vector<std::vector<std::int32_t>> bins(bands);
    for (std::size_t f = 0; f < nt; ++f) {
        if (!live[f]) continue;
        for (int b = prepared[f].minY / kBandRows; b <= prepared[f].maxY / kBandRows; ++b)
            bins[b].push_back(std::int32_t(f));
    }
    std::atomic<std::size_t> overlaps{0};
    parallelFor(
        bands, options.threads,
        [&](int b0, int b1) {
            std::size_t local = 0;
            for (int b = b0; b < b1; ++b) {
                const int r0 = b * kBandRows, r1 = std::min(height - 1, r0 + kBandRows - 1);
                for (std::int32_t f : bins[b])
                    local += drawRows(prepared[f], f, setup, target, r0, r1);
            }
            overlaps += local;
        },
        1);
    return overlaps;
}

template <typename Buffer>
void allocate(Buffer& buf, int width, int height) {
    buf.width = std::max(0, width);
    buf.height = std::max(0, height);
    const std::size_t n = std::size_t(buf.width) * buf.height;
    buf.triangle.assign(n, kNoTriangle);
    buf.bary.assign(n, Eigen::Vector2f::Zero());
}

}  // namespace

ViewBuffer rasterizeView(const Mesh& mesh, const View& view, const RasterOptions& options) {
    ViewBuffer buf;
    if (options.depthOnly) {
        buf.width = std::max(0, view.width);
        buf.height = std::max(0, view.height);
    } else {
        allocate(buf, view.width, view.height);
    }
    buf.depth.assign(std::size_t(buf.width) * buf.height, std::numeric_limits<float>::infinity());
    if (buf.depth.empty()) return buf;

    Setup setup;
    setup.mode = Mode::View;
    setup.perspective = view.projection == Projection::Pinhole;
    setup.cullBackFaces = options.cullBackFaces;
    std::vector<ScreenVertex> verts(mesh.positions.size());
    for (std::size_t i = 0; i < verts.size(); ++i) {
        const Eigen::Vector3d X = mesh.positions[i].cast<double>();
        const Eigen::Vector3d c = view.toCamera(X);
        ScreenVertex& s = verts[i];
        // Pinhole: triangles touching the region behind a 1 mm near plane are dropped rather
        // than clipped (booth cameras are ~1 m away; nothing legitimate gets that close).
        if (setup.perspective && !(c.z() > 1.0)) continue;
        const Eigen::Vector2d p = view.project(X);
        if (!(std::abs(p.x()) < kMaxCoord && std::abs(p.y()) < kMaxCoord)) continue;
        s.x = snap(p.x());
        s.y = snap(p.y());
        s.z = float(c.z());
        s.valid = std::isfinite(s.z);
    }
    Target target{buf.width, options.depthOnly ? nullptr : buf.triangle.data(),
                  options.depthOnly ? nullptr : buf.bary.data(), buf.depth.data()};
    rasterize(mesh, verts, setup, buf.width, buf.height, options, target);
    return buf;
}

UvBuffer rasterizeUv(const Mesh& mesh, int width, int height, const RasterOptions& options) {
    UvBuffer buf;
    allocate(buf, width, height);
    if (buf.triangle.empty() || mesh.uvs.size() != mesh.positions.size()) return buf;
    Setup setup;
    setup.mode = Mode::Uv;
    std::vector<ScreenVertex> verts(mesh.uvs.size());
    for (std::size_t i = 0; i < verts.size(); ++i) {
        // Texel (i, j) is centred at u = (i + 0.5)/W, v = 1 - (j + 0.5)/H (mesh.h), i.e. at the
        // integer raster coordinates x = u·W − 0.5, y = (1 − v)·H − 0.5.
        const double x = double(mesh.uvs[i].x()) * width - 0.5;
        const double y = (1.0 - double(mesh.uvs[i].y())) * height - 0.5;
        if (!(std::abs(x) < kMaxCoord && std::abs(y) < kMaxCoord)) continue;
        verts[i].x = snap(x);
        verts[i].y = snap(y);
        verts[i].valid = true;
    }
    Target target{buf.width, buf.triangle.data(), buf.bary.data(), nullptr};
    buf.overlaps = rasterize(mesh, verts, setup, buf.width, buf.height, options, target);
    return buf;
}

Image8 silhouette(const ViewBuffer& buffer) {
    Image8 mask(buffer.width, buffer.height, 1, 0);
    for (std::size_t i = 0; i < buffer.triangle.size(); ++i)
        if (buffer.triangle[i] != kNoTriangle) mask.data[i] = 255;
    return mask;
}

}  // namespace headbooth::pipeline::core
