// Fit stage: silhouettes of the mesh and the photo masks at reduced resolution.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "fit_internal.h"

namespace headbooth::pipeline::fit::detail {

namespace {

/// Projected vertices of the mesh in `view`, in the pixel grid of a 1/ds mask (cell centres at
/// integers), and whether each lies in front of a pinhole camera.
struct Projected {
    std::vector<Eigen::Vector2f> q;
    std::vector<char> ok;
};

Projected projectAll(const core::Mesh& mesh, const core::View& view, int ds) {
    Projected pr;
    const std::size_t n = mesh.positions.size();
    pr.q.resize(n);
    pr.ok.assign(n, 1);
    const double o = 0.5 * (ds - 1);
    // The view's projection written out (core::View::project): camera coordinates R·X + t,
    // then the orthographic scale or the pinhole division.
    const Eigen::Matrix3d& R = view.R;
    const Vector3d& t = view.t;
    const bool pin = view.projection == core::Projection::Pinhole;
    for (std::size_t i = 0; i < n; ++i) {
        const Vector3d c = R * mesh.positions[i].cast<double>() + t;
        Vector2d px;
        if (pin) {
            if (c.z() <= 1e-6) pr.ok[i] = 0;
            px = Vector2d(view.fx * c.x() / c.z() + view.cx, view.fy * c.y() / c.z() + view.cy);
        } else {
            px = Vector2d(view.scale * c.x() + view.cx, view.scale * c.y() + view.cy);
        }
        pr.q[i] = ((px - Vector2d(o, o)) / ds).cast<float>();
    }
    return pr;
}

}  // namespace

CellCounts cellCounts(const core::Image8& full, int ds) {
    CellCounts c;
    c.ds = std::clamp(ds, 1, 15);
    if (full.empty()) return c;
    const int w = (full.width + c.ds - 1) / c.ds, h = (full.height + c.ds - 1) / c.ds;
    c.count = core::Image8(w, h, 1, 0);
    c.area = core::Image8(w, h, 1, 0);
    std::vector<std::uint8_t> col(full.width);  // inside pixels per column of the cell row
    const int ch = full.channels;
    for (int y = 0; y < h; ++y) {
        std::fill(col.begin(), col.end(), 0);
        const int yEnd = std::min(full.height, (y + 1) * c.ds);
        for (int fy = y * c.ds; fy < yEnd; ++fy) {
            const std::uint8_t* row = full.row(fy);
            if (ch == 1)
                for (int fx = 0; fx < full.width; ++fx) col[fx] += row[fx] >> 7;  // > 127
            else
                for (int fx = 0; fx < full.width; ++fx) col[fx] += row[fx * ch] >> 7;
        }
        std::uint8_t *out = c.count.row(y), *area = c.area.row(y);
        for (int x = 0; x < w; ++x) {
            int n = 0;
            for (int fx = x * c.ds; fx < std::min(full.width, (x + 1) * c.ds); ++fx) n += col[fx];
            out[x] = static_cast<std::uint8_t>(n);
            area[x] = static_cast<std::uint8_t>((std::min(full.width, (x + 1) * c.ds) - x * c.ds) *
                                                (yEnd - y * c.ds));
        }
    }
    return c;
}

double iou(const Mask& mesh, const CellCounts& photo) {
    std::size_t inter = 0, meshArea = 0, photoArea = 0;
    const int h = std::min(mesh.img.height, photo.count.height),
              w = std::min(mesh.img.width, photo.count.width);
    for (int y = 0; y < h; ++y) {
        const std::uint8_t *m = mesh.img.row(y), *n = photo.count.row(y), *a = photo.area.row(y);
        for (int x = 0; x < w; ++x) {
            const unsigned in = m[x] >> 7;  // 0 or 1
            inter += in * n[x];
            meshArea += in * a[x];
            photoArea += n[x];
        }
    }
    const std::size_t uni = meshArea + photoArea - inter;
    return uni ? static_cast<double>(inter) / uni : 0.0;
}

Mask coverage(const core::Mesh& mesh, const core::View& view, int ds, const Graph& g) {
    Mask m;
    m.ds = std::max(1, ds);
    const int w = (view.width + m.ds - 1) / m.ds, h = (view.height + m.ds - 1) / m.ds;
    m.img = core::Image8(w, h, 1, 0);
    const Projected pr = projectAll(mesh, view, m.ds);
    const auto& q = pr.q;
    // Image y points down, so a triangle wound counter-clockwise seen from outside (mesh.h)
    // has negative signed area here when it faces the camera.
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const auto& t = mesh.triangles[f];
        if (!pr.ok[t[0]] || !pr.ok[t[1]] || !pr.ok[t[2]]) continue;
        Eigen::Vector2f a = q[t[0]], b = q[t[1]], c = q[t[2]];
        const float area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
        if (area > 1e-12f && g.nearOpening[f])
            std::swap(a, b);  // the inside seen through the neck's opening
        else if (!(area < -1e-12f))
            continue;  // back-facing or degenerate
        const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()})))),
                  x1 = std::min(w - 1,
                                static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()})))),
                  y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()})))),
                  y1 = std::min(h - 1,
                                static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
        if (x0 > x1 || y0 > y1) continue;  // covers no cell centre
        std::swap(b, c);  // now positive area: inside where all three edge functions are ≥ 0
        // Edge function of p0 → p1 at (x, y): (p1.x − p0.x)(y − p0.y) − (p1.y − p0.y)(x − p0.x).
        const float ax = b.x() - a.x(), ay = b.y() - a.y();
        const float bx = c.x() - b.x(), by = c.y() - b.y();
        const float cxx = a.x() - c.x(), cy = a.y() - c.y();
        for (int y = y0; y <= y1; ++y) {
            std::uint8_t* row = m.img.row(y);
            const float fy = static_cast<float>(y);
            const float ea = ax * (fy - a.y()), eb = bx * (fy - b.y()), ec = cxx * (fy - c.y());
            for (int x = x0; x <= x1; ++x) {
                const float fx = static_cast<float>(x);
                // Branch-free: the three tests and the write vectorise.
                const bool in = (ea - ay * (fx - a.x()) >= 0) & (eb - by * (fx - b.x()) >= 0) &
                                (ec - cy * (fx - c.x()) >= 0);
                row[x] |= static_cast<std::uint8_t>(-static_cast<int>(in));
            }
        }
    }
    return m;
}

Vector3d imageToHead(const core::View& view, const Vector3d& X, const Vector2d& dpx) {
    double sx = view.scale, sy = view.scale;
    if (view.projection == core::Projection::Pinhole) {
        const double z = std::max(1e-6, view.depth(X));
        sx = view.fx / z;
        sy = view.fy / z;
    }
    return view.R.transpose() * Vector3d(dpx.x() / sx, dpx.y() / sy, 0);
}

}  // namespace headbooth::pipeline::fit::detail
