#include "headbooth/pipeline/fit/fit.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <queue>
#include <thread>
#include <tuple>

#include <Eigen/Dense>

#include "headbooth/pipeline/core/rasterizer.h"

namespace headbooth::pipeline::fit {

namespace {

using Clock = std::chrono::steady_clock;
using Eigen::Vector2d;
using Eigen::Vector3d;
using registration::Observations;
using registration::Registration;
using Vec3 = core::Vec3f;

/// A 3-D target for one template vertex; only the flagged axes are constrained.
struct Target {
    std::string name;
    std::int32_t vertex = -1;
    Vector3d position = Vector3d::Zero();
    Eigen::Vector3i axes = Eigen::Vector3i::Zero();  ///< 1 where constrained
    /// Weight of each constrained axis where targets on one vertex are averaged (controlPoints):
    /// (px per mm)² / (landmark count) of the view the axis comes from, so the compromise
    /// minimises the sum of the views' squared landmark RMS (see buildTargets).
    Vector3d weight = Vector3d::Zero();
};

const std::map<std::string, int>& profileToFront() {
    static const std::map<std::string, int> m = {
        {"nasion", 27},  {"pronasale", 30},        {"subnasale", 33}, {"labrale_superius", 51},
        {"stomion", 62}, {"labrale_inferius", 57}, {"menton", 8},
    };
    return m;
}

bool isMidlineProfilePoint(const std::string& n) {
    return n != "tragus_left" && n != "tragus_right";
}

Vector3d pos(const core::Mesh& m, std::int32_t v) {
    return m.positions[v].cast<double>();
}

/// Image scale (px per mm) at the head: the orthographic scale, or fx over the depth of the
/// head-frame origin for a pinhole view.
double pxPerMm(const core::View& v) {
    return v.projection == core::Projection::Pinhole
               ? v.fx / std::max(1.0, v.depth(Vector3d::Zero()))
               : v.scale;
}

/// Keeps the heights of the mid-line targets in the template's order: two neighbouring mid-line
/// vertices (template heights y_i > y_j) whose targets come closer than a tenth of their
/// template spacing are pushed apart to that spacing, each by the share of the other's weight
/// (the weighted least-squares move onto the constraint). Only an inversion is repaired: asking
/// half the template spacing (tried) moved the front's 33 by 6 px on pinhole seed 3 and raised
/// the front RMS there from 0.95 to 1.49 px. The front's nose bottom (33) and the
/// profile's subnasale are 2.4 mm apart on the template, and where the two views disagree on
/// the nose's height by more than that (pinhole seed 3: 33 above the subnasale) interpolating
/// both folds the nose base and the un-flip pass then pulls both off their targets.
void orderMidline(std::vector<Target>& targets, const core::Mesh& tmplMesh) {
    constexpr double kMinSpacing = 0.1;  // of the template spacing
    std::vector<Target*> mid;
    for (Target& t : targets)
        if (t.axes.y() && std::abs(tmplMesh.positions[t.vertex].x()) < 0.5f &&
            tmplMesh.positions[t.vertex].z() > 0)
            mid.push_back(&t);
    std::sort(mid.begin(), mid.end(), [&](const Target* a, const Target* b) {
        return tmplMesh.positions[a->vertex].y() > tmplMesh.positions[b->vertex].y();
    });
    for (int pass = 0; pass < 4; ++pass) {
        bool moved = false;
        for (std::size_t k = 0; k + 1 < mid.size(); ++k) {
            Target& hi = *mid[k];
            Target& lo = *mid[k + 1];
            const double spacing = kMinSpacing * (tmplMesh.positions[hi.vertex].y() -
                                                  tmplMesh.positions[lo.vertex].y());
            const double gap = hi.position.y() - lo.position.y();
            if (spacing <= 0 || gap >= spacing - 1e-9) continue;
            const double wh = std::max(hi.weight.y(), 1e-9), wl = std::max(lo.weight.y(), 1e-9);
            const double need = spacing - gap;
            hi.position.y() += need * wl / (wh + wl);
            lo.position.y() -= need * wh / (wh + wl);
            moved = true;
        }
        if (!moved) break;
    }
}

/// Targets in the registered head frame from both views (seed 1 §2.1: x and z from their own
/// projections, y from both where a point is seen twice).
///
/// Where the two views constrain the same coordinate (the height of a mid-line point), the
/// target is their weighted mean with weight (px/mm)² / N per view, N = the view's landmark count
/// (front 17–67, profile named points): that compromise minimises RMS_front² + RMS_profile², the
/// landmark RMS being per view. An even split (the first version) charged the profile, with a
/// fifth of the front's landmarks, the same share of each height disagreement, and its RMS went
/// over 2 px on the stomion / pronasale heights alone (`FitParams::balanceViews`).
///
/// Pinhole views (calibrated rig): a pixel fixes a ray, not a point on the image plane, so each
/// front landmark is taken where its ray meets the plane Z = (the landmark vertex's depth in
/// `mesh`), and each profile point where its ray meets X = 0 (mid-line) or X = the vertex's x
/// (tragi). Orthographic views ignore the depths.
std::vector<Target> buildTargets(const Observations& obs, const model::HeadTemplate& tmpl,
                                 const Registration& reg, const core::Mesh& mesh,
                                 const FitParams& params) {
    std::map<int, std::string> frontToProfile;
    for (const auto& [name, idx] : profileToFront())
        if (obs.profile.count(name)) frontToProfile[idx] = name;
    int nFront = 0, nProfile = 0;
    for (int i = 17; i < 68; ++i) nFront += tmpl.front[i].vertex >= 0;
    for (const auto& [name, px] : obs.profile) nProfile += tmpl.landmarkVertex(name) >= 0;
    double wf = 1, wp = 1;
    if (params.balanceViews && nFront > 0 && nProfile > 0) {
        wf = std::pow(pxPerMm(reg.front), 2) / nFront;
        wp = std::pow(pxPerMm(reg.profile), 2) / nProfile;
        const double sum = wf + wp;
        wf /= sum;
        wp /= sum;
    }
    std::vector<Target> out;
    for (int i = 17; i < 68; ++i) {
        Target t;
        t.name = std::to_string(i);
        t.vertex = tmpl.front[i].vertex;
        if (t.vertex < 0) continue;
        const Vector2d xy =
            registration::frontPixelToXY(reg.front, obs.front[i], pos(mesh, t.vertex).z());
        t.position = Vector3d(xy.x(), xy.y(), 0);
        t.axes = Eigen::Vector3i(1, 1, 0);
        t.weight = Vector3d(wf, wf, 0);
        if (auto it = frontToProfile.find(i);
            it != frontToProfile.end() && tmpl.landmarkVertex(it->second) == t.vertex) {
            // The same vertex is seen by both views: one 3-D point, y from both.
            const Vector2d yz =
                registration::profilePixelToYZ(reg.profile, obs.profile.at(it->second));
            if (reg.front.projection == core::Projection::Pinhole)
                t.position.y() = registration::frontPixelToXY(reg.front, obs.front[i], yz.y()).y();
            t.position.y() = (wf * t.position.y() + wp * yz.x()) / (wf + wp);
            t.position.z() = yz.y();
            t.position.x() = 0;  // mid-line
            t.axes.z() = 1;
            t.weight = Vector3d(wf, wf + wp, wp);
        }
        out.push_back(t);
    }
    for (const auto& [name, px] : obs.profile) {
        const std::int32_t v = tmpl.landmarkVertex(name);
        if (v < 0) continue;
        if (auto it = profileToFront().find(name);
            it != profileToFront().end() && tmpl.front[it->second].vertex == v && it->second >= 17)
            continue;  // merged into the front landmark above
        Target t;
        t.name = name;
        t.vertex = v;
        const Vector2d yz = registration::profilePixelToYZ(
            reg.profile, px, isMidlineProfilePoint(name) ? 0.0 : pos(mesh, v).x());
        t.position = Vector3d(0, yz.x(), yz.y());
        t.axes = Eigen::Vector3i(isMidlineProfilePoint(name) ? 1 : 0, 1, 1);
        t.weight = Vector3d(isMidlineProfilePoint(name) ? wp : 0, wp, wp);
        out.push_back(t);
    }
    if (params.midlineOrder) orderMidline(out, tmpl.mesh);
    return out;
}

template <typename F>
void parallelFor(int n, int threads, F&& fn) {
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    threads = std::min(threads, std::max(1, n / 2048));
    if (threads <= 1) {
        for (int i = 0; i < n; ++i) fn(i);
        return;
    }
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            for (int i = t; i < n; i += threads) fn(i);
        });
    for (auto& th : pool) th.join();
}

/// Runs f and g, on two threads when more than one is allowed (FitParams::threads, 0 = the
/// hardware's) and the machine has two cores: the front and the profile view are independent.
template <typename F, typename G>
void bothViews(int threads, F&& f, G&& g) {
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    if (threads <= 1) {
        f();
        g();
        return;
    }
    std::thread t(std::forward<G>(g));
    f();
    t.join();
}

// ---------- template graph ----------

/// Edge graph of the template (topology only; edge lengths are taken from the current mesh when
/// the graph is used). Welded vertices (UV seams) collapse onto their canonical vertex. Compact
/// (CSR) adjacency: the neighbours of canonical vertex v are nbr[start[v] .. start[v+1]).
struct Graph {
    std::vector<std::int32_t> welded;
    std::vector<std::int32_t> start, nbr;
    std::vector<std::int32_t> canonical;  ///< list of canonical vertices
    /// Per triangle: within kOpeningBandMm of the mesh's open boundary (the neck's cut), where a
    /// camera may see the inside of the surface through the opening (coverage rasterises these
    /// triangles whichever way they face).
    std::vector<char> nearOpening;
};

constexpr float kOpeningBandMm = 40.f;

std::shared_ptr<const Graph> buildGraph(const core::Mesh& mesh) {
    auto g = std::make_shared<Graph>();
    g->welded = mesh.weldedIds();
    const std::size_t n = mesh.positions.size();
    std::vector<std::vector<std::int32_t>> adj(n);
    for (const auto& t : mesh.triangles)
        for (int e = 0; e < 3; ++e) {
            const std::int32_t a = g->welded[t[e]], b = g->welded[t[(e + 1) % 3]];
            if (a == b) continue;
            adj[a].push_back(b);
            adj[b].push_back(a);
        }
    g->start.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
        auto& l = adj[i];
        std::sort(l.begin(), l.end());
        l.erase(std::unique(l.begin(), l.end()), l.end());
        g->start[i + 1] = g->start[i] + static_cast<std::int32_t>(l.size());
        if (g->welded[i] == static_cast<std::int32_t>(i))
            g->canonical.push_back(static_cast<std::int32_t>(i));
    }
    g->nbr.reserve(g->start[n]);
    for (const auto& l : adj) g->nbr.insert(g->nbr.end(), l.begin(), l.end());
    // Open boundary: welded edges with one triangle.
    std::map<std::pair<std::int32_t, std::int32_t>, int> edgeUse;
    for (const auto& t : mesh.triangles)
        for (int e = 0; e < 3; ++e) {
            std::int32_t a = g->welded[t[e]], b = g->welded[t[(e + 1) % 3]];
            if (a == b) continue;
            if (a > b) std::swap(a, b);
            ++edgeUse[{a, b}];
        }
    std::vector<Vec3> boundary;
    for (const auto& [e, k] : edgeUse)
        if (k == 1) {
            boundary.push_back(mesh.positions[e.first]);
            boundary.push_back(mesh.positions[e.second]);
        }
    std::vector<char> nearV(n, 0);
    for (std::size_t i = 0; i < n; ++i)
        for (const Vec3& b : boundary)
            if ((mesh.positions[i] - b).squaredNorm() < kOpeningBandMm * kOpeningBandMm) {
                nearV[i] = 1;
                break;
            }
    g->nearOpening.resize(mesh.triangles.size());
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const auto& t = mesh.triangles[f];
        g->nearOpening[f] = nearV[t[0]] || nearV[t[1]] || nearV[t[2]];
    }
    return g;
}

/// The graph of a template mesh, built once per template (topology does not change while
/// fitting). Keyed by the template mesh's address and sizes.
std::shared_ptr<const Graph> templateGraph(const core::Mesh& tmplMesh) {
    static std::mutex mu;
    static std::map<std::tuple<const void*, std::size_t, std::size_t>, std::shared_ptr<const Graph>>
        cache;
    const auto key = std::make_tuple(static_cast<const void*>(&tmplMesh), tmplMesh.positions.size(),
                                     tmplMesh.triangles.size());
    std::lock_guard<std::mutex> lock(mu);
    auto& slot = cache[key];
    if (!slot) slot = buildGraph(tmplMesh);
    return slot;
}

/// Area-weighted vertex normals, as core::Mesh::recomputeNormals but with the template's welded
/// ids (which the fit keeps: every step moves coincident vertices alike) instead of hashing the
/// positions again on every call.
void recomputeNormals(core::Mesh& mesh, const Graph& g) {
    std::vector<Vec3> accum(mesh.positions.size(), Vec3::Zero());
    for (const auto& t : mesh.triangles) {
        const Vec3& a = mesh.positions[t[0]];
        const Vec3 n = (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
        for (int k = 0; k < 3; ++k) accum[g.welded[t[k]]] += n;
    }
    mesh.normals.resize(mesh.positions.size());
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        const Vec3& n = accum[g.welded[i]];
        const float len = n.norm();
        mesh.normals[i] = len > 0 ? Vec3(n / len) : Vec3(0, 0, 1);
    }
}

// ---------- masks at reduced resolution ----------

/// A binary mask sampled every `ds` pixels of a full-resolution image: cell (i, j) stands for
/// the full-resolution pixel (ds·i + (ds−1)/2, ds·j + (ds−1)/2) (pixel-centre convention).
struct Mask {
    core::Image8 img;
    int ds = 1;
    bool inside(const Vector2d& fullPx) const {
        const double o = 0.5 * (ds - 1);
        const int x = static_cast<int>(std::lround((fullPx.x() - o) / ds)),
                  y = static_cast<int>(std::lround((fullPx.y() - o) / ds));
        if (x < 0 || y < 0 || x >= img.width || y >= img.height) return false;
        return img.at(x, y) > 127;
    }
};

/// The photo mask counted per cell of a 1/ds grid: how many of the ds × ds full-resolution
/// pixels of each cell are inside (ds ≤ 15). The IoU metric compares the mesh coverage sampled at
/// the cell centres with these counts, so only the mesh is sampled; sampling the photo mask too
/// (one pixel per cell, the first version, or a majority vote) biases the figure where the
/// outline runs along the grid — up to 0.003 against the full-resolution IoU at ds = 2.
struct CellCounts {
    core::Image8 count;  ///< inside pixels per cell
    core::Image8 area;   ///< pixels per cell (smaller in the last row and column)
    int ds = 1;
    bool empty() const { return count.empty(); }
};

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

/// Silhouette IoU at full resolution estimated from the mesh coverage at 1/ds (one sample per
/// cell, standing for the cell's pixels) and the photo's exact counts per cell.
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

/// Coverage of the mesh in `view` at 1/ds resolution: the union of the projected triangles that
/// face the camera (no depth test — a silhouette needs none). The template is a closed surface
/// but for the neck's cut, which no booth camera looks into, so the camera-facing triangles
/// cover exactly what all triangles cover (checked against the unculled union on seeds 1–10,
/// both views, orthographic and pinhole: identical masks) at half the cost. Much cheaper than
/// core::rasterizeView, which also resolves depth and barycentrics at full resolution.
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

/// Head-frame displacement (mm) of X that moves its projection by dpx pixels, parallel to the
/// image plane.
Vector3d imageToHead(const core::View& view, const Vector3d& X, const Vector2d& dpx) {
    double sx = view.scale, sy = view.scale;
    if (view.projection == core::Projection::Pinhole) {
        const double z = std::max(1e-6, view.depth(X));
        sx = view.fx / z;
        sy = view.fy / z;
    }
    return view.R.transpose() * Vector3d(dpx.x() / sx, dpx.y() / sy, 0);
}

// ---------- step a: global scale (seed 2 eqs. 1–2) ----------

std::optional<Vector2d> walkToEdge(const core::Image8& mask, Vector2d p, const Vector2d& dir,
                                   double maxT) {
    std::optional<Vector2d> last;
    for (double t = 0; t < maxT; t += 0.5) {
        const Vector2d q = p + t * dir;
        const int x = static_cast<int>(std::lround(q.x())),
                  y = static_cast<int>(std::lround(q.y()));
        if (x < 0 || y < 0 || x >= mask.width || y >= mask.height) break;
        if (mask.at(x, y) > 127) last = q;
    }
    return last;
}

struct HeadSizes {
    double width = 0, height = 0, depth = 0;  // mm
};

void applyGlobalShift(core::Mesh& mesh, const std::vector<Target>& targets);

void applyGlobal(core::Mesh& mesh, const model::HeadTemplate& tmpl, const Observations& obs,
                 const Registration& reg, const std::vector<Target>& targets,
                 const FitParams& params) {
    const auto& P = mesh.positions;
    auto V = [&](const std::string& n) { return pos(mesh, tmpl.landmarkVertex(n)); };
    // Template sizes, measured the way the photos are.
    Vector3d pupils = Vector3d::Zero();
    for (int i = 36; i <= 47; ++i) pupils += pos(mesh, tmpl.front[i].vertex) / 12.0;
    const Vector3d mouth =
        0.5 * (pos(mesh, tmpl.front[48].vertex) + pos(mesh, tmpl.front[54].vertex));
    const double eyeMouth = std::abs(pupils.y() - mouth.y());
    const double bandY = pupils.y() + 0.8 * eyeMouth;
    double minX = 1e9, maxX = -1e9;
    for (const auto& p : P)
        if (std::abs(p.y() - bandY) < 2.0) {
            minX = std::min<double>(minX, p.x());
            maxX = std::max<double>(maxX, p.x());
        }
    HeadSizes tmplSize{maxX - minX, V("vertex").y() - V("menton").y(),
                       V("pronasale").z() - V("opisthocranion").z()};

    // Photo sizes.
    HeadSizes photo;
    const auto& f = obs.front;
    const Vector2d pupilsPx = 0.5 * (f[36] + f[39] + f[42] + f[45]) * 0.5;
    const Vector2d upPx = reg.front.R.block<2, 2>(0, 0) * Vector2d(0, 1);  // image dir of +Y
    const Vector2d rightPx = reg.front.R.block<2, 2>(0, 0) * Vector2d(1, 0);
    const double eyeMouthPx = (0.5 * (f[48] + f[54]) - pupilsPx).norm();
    const Vector2d band = pupilsPx + upPx * 0.8 * eyeMouthPx;
    auto l = walkToEdge(obs.frontMask, band, -rightPx, 4000);
    auto r = walkToEdge(obs.frontMask, band, rightPx, 4000);
    // px per mm at the head: the orthographic scale, or fx over the depth of the head-frame
    // origin (about the tragi, where the head is widest) for a pinhole view.
    const double frontPxPerMm = reg.front.projection == core::Projection::Pinhole
                                    ? reg.front.fx / reg.front.depth(Vector3d::Zero())
                                    : reg.front.scale;
    photo.width = (l && r) ? (*r - *l).norm() / frontPxPerMm : tmplSize.width;
    double hFront = 0;
    if (auto top = walkToEdge(obs.frontMask, pupilsPx, upPx, 4000))
        hFront = registration::frontPixelToXY(reg.front, *top, V("vertex").z()).y() -
                 registration::frontPixelToXY(reg.front, f[8], V("menton").z()).y();
    double hProfile = 0, depth = 0;
    if (obs.profile.count("vertex") && obs.profile.count("menton"))
        hProfile = registration::profilePixelToYZ(reg.profile, obs.profile.at("vertex")).x() -
                   registration::profilePixelToYZ(reg.profile, obs.profile.at("menton")).x();
    if (obs.profile.count("pronasale") && obs.profile.count("opisthocranion"))
        depth = registration::profilePixelToYZ(reg.profile, obs.profile.at("pronasale")).y() -
                registration::profilePixelToYZ(reg.profile, obs.profile.at("opisthocranion")).y();
    photo.height =
        hFront > 0 && hProfile > 0 ? 0.5 * (hFront + hProfile) : std::max(hFront, hProfile);
    photo.depth = depth > 0 ? depth : tmplSize.depth;
    if (photo.height <= 0) photo.height = tmplSize.height;

    const Vector3d s(photo.width / tmplSize.width, photo.height / tmplSize.height,
                     photo.depth / tmplSize.depth);
    const Vector3d scale = s.cwiseMax(params.globalScaleMin).cwiseMin(params.globalScaleMax);
    const core::Bounds3 b = core::bounds(mesh);
    const Vector3d c = b.centre().cast<double>();
    for (auto& p : mesh.positions) p = (c + scale.cwiseProduct(p.cast<double>() - c)).cast<float>();

    applyGlobalShift(mesh, targets);
}

/// Least-squares translation onto the targets (per constrained axis).
void applyGlobalShift(core::Mesh& mesh, const std::vector<Target>& targets) {
    Vector3d sum = Vector3d::Zero(), cnt = Vector3d::Zero();
    for (const Target& t : targets)
        for (int a = 0; a < 3; ++a)
            if (t.axes[a]) {
                sum[a] += t.position[a] - pos(mesh, t.vertex)[a];
                cnt[a] += 1;
            }
    Vector3d shift = Vector3d::Zero();
    for (int a = 0; a < 3; ++a)
        if (cnt[a] > 0) shift[a] = sum[a] / cnt[a];
    for (auto& p : mesh.positions) p += shift.cast<float>();
}

// ---------- step b: local feature transforms (seed 2 eq. 3) ----------

/// The vertices a feature's weights reach (weight > 0), listed once per weight vector:
/// most features cover a small part of the head, and visiting only these is what step b costs.
const std::vector<std::int32_t>& featureSupport(const std::string& feature,
                                                const std::vector<float>& w) {
    static std::mutex mu;
    static std::map<std::tuple<const void*, std::string, std::size_t, double>,
                    std::vector<std::int32_t>>
        cache;
    std::lock_guard<std::mutex> lock(mu);
    // Keyed by the weights' storage and a checksum of them, so another template at the same
    // address does not reuse a stale list.
    double sum = 0;
    for (float v : w) sum += v;
    auto& ids = cache[{static_cast<const void*>(w.data()), feature, w.size(), sum}];
    if (ids.empty())
        for (std::size_t i = 0; i < w.size(); ++i)
            if (w[i] > 0) ids.push_back(static_cast<std::int32_t>(i));
    return ids;
}

void applyLocal(core::Mesh& mesh, const model::HeadTemplate& tmpl,
                const std::vector<Target>& targets, const FitParams& params) {
    std::map<std::string, const Target*> byName;
    for (const Target& t : targets) byName[t.name] = &t;
    for (const model::Feature& feat : tmpl.features) {
        if (feat.parent.empty()) continue;  // the root is the global step
        const std::vector<float>* w = tmpl.weights(feat.name);
        if (!w) continue;
        std::vector<const Target*> ts;
        for (const std::string& n : feat.landmarks)
            if (auto it = byName.find(n); it != byName.end()) ts.push_back(it->second);
        if (ts.empty()) continue;
        Vector3d centre = Vector3d::Zero();
        for (const Target* t : ts) centre += pos(mesh, t->vertex);
        centre /= static_cast<double>(ts.size());
        const Eigen::Matrix3d A = feat.axes.cast<double>();  // columns: local axes in head frame
        Vector3d scale = Vector3d::Ones(), shift = Vector3d::Zero();
        for (int a = 0; a < 3; ++a) {
            // Axis a of the local frame; use head-frame axis constraints when the local axis is
            // aligned with one (seed 2: local frames share the global rotation).
            int headAxis = 0;
            A.col(a).cwiseAbs().maxCoeff(&headAxis);
            std::vector<std::pair<double, double>> vals;  // (current, target) along the axis
            for (const Target* t : ts)
                if (t->axes[headAxis])
                    vals.push_back({A.col(a).dot(pos(mesh, t->vertex) - centre),
                                    A.col(a).dot(t->position - centre)});
            if (vals.empty()) continue;
            double mc = 0, mt = 0;
            for (auto [c, t] : vals) {
                mc += c;
                mt += t;
            }
            mc /= vals.size();
            mt /= vals.size();
            double vc = 0, ct = 0;
            for (auto [c, t] : vals) {
                vc += (c - mc) * (c - mc);
                ct += (c - mc) * (t - mt);
            }
            double sa = 1.0;
            if (vals.size() >= 2 && vc / vals.size() > 4.0 * 4.0)  // spread > 4 mm
                sa = std::clamp(ct / vc, params.featureScaleMin, params.featureScaleMax);
            scale[a] = sa;
            shift[a] = mt - sa * mc;  // local coordinate c ↦ sa·c + shift
        }
        for (std::int32_t i : featureSupport(feat.name, *w)) {
            const float p = (*w)[i];
            const Vector3d v = mesh.positions[i].cast<double>();
            const Vector3d local = A.transpose() * (v - centre);
            const Vector3d moved = centre + A * (scale.cwiseProduct(local) + shift);
            mesh.positions[i] = ((1.0 - p) * v + p * moved).cast<float>();  // eq. (3)
        }
    }
}

// ---------- step c: multi-stage RBF (seed 1 §2.2) ----------

/// Control points (current positions, head frame mm), their displacements onto the targets and
/// which axes they constrain. Targets on coincident vertices (within 0.5 mm) merge into one
/// control point so the system stays regular; each axis takes the weighted mean (Target::weight)
/// of only the targets that constrain it (the subnasale's depth from the profile must not be
/// halved by a front landmark on the next vertex that says nothing about depth).
struct Controls {
    std::vector<Vector3d> P, D;
    std::vector<Eigen::Vector3i> constrained;  ///< 1 where some target constrains the axis
    int size() const { return static_cast<int>(P.size()); }
};

Controls controlPoints(const core::Mesh& mesh, const std::vector<Target>& targets) {
    Controls c;
    std::vector<Vector3d> sum, wsum;
    for (const Target& t : targets) {
        const Vector3d p = pos(mesh, t.vertex);
        std::size_t k = 0;
        while (k < c.P.size() && (c.P[k] - p).norm() >= 0.5) ++k;
        if (k == c.P.size()) {
            c.P.push_back(p);
            sum.push_back(Vector3d::Zero());
            wsum.push_back(Vector3d::Zero());
        }
        for (int a = 0; a < 3; ++a)
            if (t.axes[a]) {
                const double w = t.weight[a] > 0 ? t.weight[a] : 1.0;
                sum[k][a] += w * (t.position[a] - p[a]);
                wsum[k][a] += w;
            }
    }
    c.D.assign(c.P.size(), Vector3d::Zero());
    c.constrained.assign(c.P.size(), Eigen::Vector3i::Zero());
    for (std::size_t k = 0; k < c.P.size(); ++k)
        for (int a = 0; a < 3; ++a)
            if (wsum[k][a] > 0) {
                c.D[k][a] = sum[k][a] / wsum[k][a];
                c.constrained[k][a] = 1;
            }
    return c;
}

/// The control points that take part in axis `a`'s interpolation: those that constrain it, or
/// all of them (the unconstrained ones with displacement 0) when `freeAxes` is off.
std::vector<int> axisControls(const Controls& c, int a, bool freeAxes) {
    std::vector<int> idx;
    for (int k = 0; k < c.size(); ++k)
        if (!freeAxes || c.constrained[k][a]) idx.push_back(k);
    return idx;
}

/// One RBF stage of seed 1 §2.2, head frame (mm): per axis a, d_a(v) = Σ_k w_ak |v − P_k| +
/// affine part, interpolating the displacements of the control points that constrain axis a.
/// A coordinate the selected points do not spread along (< 5 mm: all the depth controls lie on
/// the mid-sagittal plane X = 0) is left out of that axis's affine part, which keeps the
/// system regular and the field symmetric in it.
///
/// With `FitParams::freeAxes` (default) an axis a control point does not constrain is
/// interpolated like any other vertex: the front landmarks carry no depth, so the nostril points
/// 31–35 move forward with the profile's subnasale instead of holding their depth 2–3 mm away
/// from it (the fold at the nose base that kept the subnasale off its target on 4 seeds).
Result<void> applyRbfStage(core::Mesh& mesh, const std::vector<Target>& targets,
                           const FitParams& params) {
    const Controls c = controlPoints(mesh, targets);
    const int m = c.size();
    if (m < 4) return {};
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(m, 3);  // kernel weights, column per axis
    Eigen::Matrix<double, 4, 3> A = Eigen::Matrix<double, 4, 3>::Zero();  // rows: 1, x, y, z
    for (int a = 0; a < 3; ++a) {
        const std::vector<int> idx = axisControls(c, a, params.freeAxes);
        const int n = static_cast<int>(idx.size());
        if (n == 0) continue;
        std::vector<int> cols = {0};
        for (int b = 0; b < 3; ++b) {
            double lo = 1e300, hi = -1e300;
            for (int k : idx) {
                lo = std::min(lo, c.P[k][b]);
                hi = std::max(hi, c.P[k][b]);
            }
            if (hi - lo >= 5.0) cols.push_back(b + 1);
        }
        const int q = static_cast<int>(cols.size());
        Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n + q, n + q);
        Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + q);
        for (int i = 0; i < n; ++i) {
            const Vector3d& Pi = c.P[idx[i]];
            for (int j = 0; j < n; ++j) L(i, j) = (Pi - c.P[idx[j]]).norm();  // φ(r) = r
            L(i, i) += params.rbfRegularisation;
            for (int j = 0; j < q; ++j) {
                const double basis = cols[j] == 0 ? 1.0 : Pi[cols[j] - 1];
                L(i, n + j) = basis;
                L(n + j, i) = basis;
            }
            rhs[i] = c.D[idx[i]][a];
        }
        Eigen::FullPivLU<Eigen::MatrixXd> lu(L);
        if (lu.rank() < n + q)
            return makeError(Errc::DegenerateFit,
                             std::string("RBF: the feature points constraining ") + "xyz"[a] +
                                 " are coincident or collinear (rank " + std::to_string(lu.rank()) +
                                 " of " + std::to_string(n + q) + ")");
        const Eigen::VectorXd w = lu.solve(rhs);
        if (!w.allFinite())
            return makeError(Errc::DegenerateFit,
                             "RBF: the interpolation system has no finite solution");
        for (int i = 0; i < n; ++i) W(idx[i], a) = w[i];
        for (int j = 0; j < q; ++j) A(cols[j], a) = w[n + j];
    }
    parallelFor(static_cast<int>(mesh.positions.size()), params.threads, [&](int i) {
        const Vector3d v = mesh.positions[i].cast<double>();
        Vector3d d = A.row(0).transpose() + A.bottomRows<3>().transpose() * v;
        for (int k = 0; k < m; ++k) d += W.row(k).transpose() * (v - c.P[k]).norm();
        mesh.positions[i] = (v + d).cast<float>();
    });
    return {};
}

/// Local re-pin: displacements onto the targets interpolated with the compactly supported
/// Wendland C2 kernel φ(r) = (1 − r/R)⁴(4r/R + 1) (positive definite in 3-D, Wendland 1995), no
/// affine part, so vertices farther than R (mm, head frame) from every feature point keep their
/// position. Coincident control points are merged, and axes chosen, as in applyRbfStage.
void applyLocalRepin(core::Mesh& mesh, const std::vector<Target>& targets,
                     const FitParams& params) {
    const double R = params.repinRadiusMm;
    const Controls c = controlPoints(mesh, targets);
    const int m = c.size();
    if (m == 0) return;
    auto phi = [R](double r) {
        if (r >= R) return 0.0;
        const double q = 1.0 - r / R;
        return q * q * q * q * (4.0 * r / R + 1.0);
    };
    Eigen::MatrixXd K(m, m);
    for (int i = 0; i < m; ++i)
        for (int j = 0; j < m; ++j) K(i, j) = phi((c.P[i] - c.P[j]).norm());
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(m, 3);
    for (int a = 0; a < 3; ++a) {
        const std::vector<int> idx = axisControls(c, a, params.freeAxes);
        const int n = static_cast<int>(idx.size());
        if (n == 0) continue;
        Eigen::MatrixXd L(n, n);
        Eigen::VectorXd rhs(n);
        for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) L(i, j) = K(idx[i], idx[j]);
            rhs[i] = c.D[idx[i]][a];
        }
        const Eigen::VectorXd w = L.ldlt().solve(rhs);
        if (!w.allFinite()) continue;
        for (int i = 0; i < n; ++i) W(idx[i], a) = w[i];
    }
    parallelFor(static_cast<int>(mesh.positions.size()), params.threads, [&](int i) {
        const Vector3d v = mesh.positions[i].cast<double>();
        Vector3d d = Vector3d::Zero();
        for (int k = 0; k < m; ++k) {
            const double w = phi((v - c.P[k]).norm());
            if (w > 0) d += w * W.row(k).transpose();
        }
        mesh.positions[i] = (v + d).cast<float>();
    });
}

Result<void> applyRbf(core::Mesh& mesh, const std::vector<Target>& targets,
                      const FitParams& params) {
    // Stage 1: a sparse, roughly regular frame of the head; stage 2: every feature point.
    static const std::vector<std::string> sparse = {"vertex",      "menton",       "opisthocranion",
                                                    "tragus_left", "tragus_right", "36",
                                                    "45",          "48",           "54",
                                                    "30",          "27",           "8"};
    std::vector<Target> first;
    for (const Target& t : targets)
        if (std::find(sparse.begin(), sparse.end(), t.name) != sparse.end()) first.push_back(t);
    if (auto r = applyRbfStage(mesh, first, params); !r) return r;
    return applyRbfStage(mesh, targets, params);
}

// ---------- step d: contour adjustment (seed 1 §2.2) ----------

/// Image-plane displacements (head frame, mm) of rim vertices onto the photo silhouette.
/// `meshMask` is the mesh's own coverage (reduced resolution); the photo outline is searched at
/// full resolution along the rim's 2-D normal.
void rimDisplacements(const core::Mesh& mesh, const core::View& view, const core::Image8& photoMask,
                      const Mask& meshMask, const FitParams& params, float minY,
                      std::map<std::int32_t, Vector3d>& out) {
    if (photoMask.empty()) return;
    const Mask photo{photoMask, 1};
    const double ds = meshMask.ds;
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        const Vector3d p = mesh.positions[i].cast<double>();
        if (p.y() < minY) continue;
        const Vector3d n = mesh.normals[i].cast<double>();
        if (std::abs(n.dot(view.directionToCamera(p))) > 0.2) continue;
        const Vector2d px = view.project(p);
        // On the rendered outline: inside the mesh mask, with outside pixels close by.
        Vector2d n2 = (view.R * n).head<2>();
        if (n2.norm() < 1e-6) continue;
        n2.normalize();
        if (!meshMask.inside(px - std::max(1.0, ds) * n2) ||
            meshMask.inside(px + std::max(2.5, 1.5 * ds) * n2))
            continue;
        // Search the photo outline along the rim normal.
        double found = std::numeric_limits<double>::quiet_NaN();
        if (photo.inside(px)) {
            for (double t = 0; t <= params.maxContourStepPx; t += 0.5)
                if (!photo.inside(px + (t + 0.5) * n2)) {
                    found = t;
                    break;
                }
        } else {
            for (double t = 0; t <= params.maxContourStepPx; t += 0.5)
                if (photo.inside(px - (t + 0.5) * n2)) {
                    found = -t;
                    break;
                }
        }
        if (std::isnan(found)) continue;
        const Vector3d d = imageToHead(view, p, found * n2);
        auto [it, fresh] = out.try_emplace(static_cast<std::int32_t>(i), d);
        if (!fresh) it->second = 0.5 * (it->second + d);
    }
}

void jawDisplacements(const core::Mesh& mesh, const model::HeadTemplate& tmpl,
                      const Observations& obs, const core::View& front, const FitParams& params,
                      std::map<std::int32_t, Vector3d>& out) {
    const model::Contour* jaw = tmpl.contour("jaw");
    if (!jaw || jaw->vertices.empty()) return;
    for (int j = 0; j <= 16; ++j) {
        double best = 1e300;
        std::int32_t bestV = -1;
        Vector2d bestPx;
        for (std::int32_t v : jaw->vertices) {
            const Vector2d px = front.project(pos(mesh, v));
            const double d = (px - obs.front[j]).squaredNorm();
            if (d < best) {
                best = d;
                bestV = v;
                bestPx = px;
            }
        }
        if (bestV < 0 || std::sqrt(best) > params.maxContourStepPx) continue;
        out[bestV] = imageToHead(front, pos(mesh, bestV), obs.front[j] - bestPx);
    }
}

/// Seed 1 §2.2: every vertex within the falloff radius (shortest path along edges, multi-source
/// Dijkstra bounded by the radius) takes the displacement of its nearest contour point, faded
/// with distance; a few Gauss-Seidel rounds of inverse-edge-length weighted averaging then blend
/// the displacements of neighbouring contour points (normalised inverse-distance weighting).
void propagate(core::Mesh& mesh, const Graph& g, const std::map<std::int32_t, Vector3d>& sources,
               const FitParams& params) {
    const std::size_t n = mesh.positions.size();
    // Edge lengths of the current mesh, once (CSR order of g.nbr): the search and all relaxation
    // rounds use them, the mesh does not move until the end.
    std::vector<float> len(g.nbr.size());
    for (std::int32_t u : g.canonical)
        for (std::int32_t k = g.start[u]; k < g.start[u + 1]; ++k)
            len[k] = (mesh.positions[g.nbr[k]] - mesh.positions[u]).norm();
    std::vector<float> dist(n, std::numeric_limits<float>::infinity());
    std::vector<std::int32_t> label(n, -1);
    std::vector<Vec3> srcDisp(n, Vec3::Zero());
    // Multi-source shortest paths bounded by R: a bucket queue (Dial) of width kBucketMm with
    // label correction — a vertex whose distance drops after it was expanded is queued again and
    // expanded again, so the distances are exact, as with a binary heap, at O(1) per push.
    constexpr float kBucketMm = 0.25f;
    const float R = static_cast<float>(params.contourFalloffMm);
    const int nb = static_cast<int>(R / kBucketMm) + 2;
    std::vector<std::vector<std::int32_t>> buckets(nb);
    auto bucketOf = [&](float d) { return std::min(nb - 1, static_cast<int>(d / kBucketMm)); };
    std::vector<std::int32_t> reached;
    reached.reserve(n);
    for (const auto& [v, d] : sources) {
        const std::int32_t c = g.welded[v];
        srcDisp[c] = d.cast<float>();
        if (dist[c] != 0) reached.push_back(c);
        dist[c] = 0;
        label[c] = c;
        buckets[0].push_back(c);
    }
    for (int b = 0; b < nb; ++b) {
        auto& bucket = buckets[b];
        for (std::size_t j = 0; j < bucket.size(); ++j) {  // the bucket may grow while expanded
            const std::int32_t u = bucket[j];
            const float d = dist[u];
            if (bucketOf(d) != b) continue;  // stale: u was queued again with a shorter path
            for (std::int32_t k = g.start[u]; k < g.start[u + 1]; ++k) {
                const std::int32_t w = g.nbr[k];
                const float nd = d + len[k];
                if (nd < dist[w] && nd <= R) {
                    if (label[w] < 0) reached.push_back(w);
                    dist[w] = nd;
                    label[w] = label[u];
                    buckets[bucketOf(nd)].push_back(w);
                }
            }
        }
        std::vector<std::int32_t>().swap(bucket);
    }
    std::vector<Vec3> disp(n, Vec3::Zero());
    std::vector<std::int32_t> freeVerts;
    freeVerts.reserve(reached.size());
    for (std::int32_t i : reached) {
        const float f = std::max(0.f, 1.f - dist[i] / R);
        disp[i] = (f * f) * srcDisp[label[i]];
        if (dist[i] > 0) freeVerts.push_back(i);
    }
    // Gauss-Seidel rounds, in place: d_i = Σ_j w_ij d_j / Σ_j w_ij, w_ij = 1 / |edge| (≥ 0.1 mm),
    // the contour vertices (distance 0) held; the normalised weights are computed once. A round
    // smooths about four times as much as a round of the lazy Jacobi iteration used before
    // (next_i = ½ d_i + ½ Σ_j w_ij d_j / Σ_j w_ij; no self term: ×2, in place: ×2) at the same
    // cost: 12 Gauss-Seidel rounds act about like 50 Jacobi rounds, which lifted the eval suite's
    // texture PSNR (docs/performance.md, session 7) but cost ~50 ms more than 12.
    std::vector<float> wt(g.nbr.size(), 0.f);
    for (std::int32_t i : freeVerts) {
        float wsum = 0;
        for (std::int32_t k = g.start[i]; k < g.start[i + 1]; ++k) {
            wt[k] = 1.f / std::max(0.1f, len[k]);
            wsum += wt[k];
        }
        for (std::int32_t k = g.start[i]; k < g.start[i + 1]; ++k) wt[k] /= wsum;
    }
    for (int it = 0; it < params.contourRelaxIterations; ++it)
        for (std::int32_t i : freeVerts) {
            if (g.start[i + 1] == g.start[i]) continue;
            Vec3 sum = Vec3::Zero();
            for (std::int32_t k = g.start[i]; k < g.start[i + 1]; ++k)
                sum += wt[k] * disp[g.nbr[k]];
            disp[i] = sum;
        }
    for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t c = g.welded[i];
        if (label[c] >= 0) mesh.positions[i] += disp[c];
    }
}

/// `first`: the coverage of `mesh` in the front and profile view at maskDownscale, when the
/// caller has it already (the metrics of the step before).
void applyContours(core::Mesh& mesh, const model::HeadTemplate& tmpl, const Observations& obs,
                   const Registration& reg, const FitParams& params, const Graph& graph,
                   const std::array<Mask, 2>* first) {
    float minY = 1e9f;
    for (const auto& p : mesh.positions) minY = std::min(minY, p.y());
    for (int it = 0; it < params.contourIterations; ++it) {
        recomputeNormals(mesh, graph);
        std::map<std::int32_t, Vector3d> front, profile;
        bothViews(
            params.threads,
            [&] {
                rimDisplacements(mesh, reg.front, obs.frontMask,
                                 it == 0 && first
                                     ? (*first)[0]
                                     : coverage(mesh, reg.front, params.maskDownscale, graph),
                                 params, minY + 20.f, front);
                jawDisplacements(mesh, tmpl, obs, reg.front, params, front);
            },
            [&] {
                rimDisplacements(mesh, reg.profile, obs.profileMask,
                                 it == 0 && first
                                     ? (*first)[1]
                                     : coverage(mesh, reg.profile, params.maskDownscale, graph),
                                 params, minY + 20.f, profile);
            });
        std::map<std::int32_t, Vector3d> all = front;
        for (const auto& [v, d] : profile) {
            auto [itr, fresh] = all.try_emplace(v, d);
            if (!fresh)
                itr->second = Vector3d(itr->second.x(), 0.5 * (itr->second.y() + d.y()), d.z());
        }
        if (all.empty()) return;
        propagate(mesh, graph, all, params);
    }
}

/// Pulls the vertices of triangles that turned over back towards their position before the
/// step (halving the move each round) until no triangle is flipped relative to the template.
/// With `pinned` (feature-point vertices the step put on their targets): first let the folded
/// *other* vertices follow them (Laplacian smoothing of the folded, unpinned vertices), so a
/// feature point pulled a few mm out of the template's surface — the subnasale onto the
/// detected columella–lip junction — takes its neighbours along instead of being pulled back.
void unflip(core::Mesh& mesh, const std::vector<Vec3>& before, const core::Mesh& reference,
            const Graph& g, const std::vector<char>* pinned = nullptr) {
    const auto& welded = g.welded;
    auto findBad = [&](std::vector<char>& bad) {
        bad.assign(mesh.positions.size(), 0);
        bool any = false;
        for (const auto& t : mesh.triangles) {
            const Vec3 n = (mesh.positions[t[1]] - mesh.positions[t[0]])
                               .cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
            const Vec3 r = (reference.positions[t[1]] - reference.positions[t[0]])
                               .cross(reference.positions[t[2]] - reference.positions[t[0]]);
            if (n.dot(r) <= 0) {
                for (int k = 0; k < 3; ++k) bad[welded[t[k]]] = 1;
                any = true;
            }
        }
        return any;
    };
    std::vector<char> bad;
    if (pinned)
        for (int round = 0; round < 30; ++round) {
            if (!findBad(bad)) return;
            std::vector<Vec3> next = mesh.positions;
            bool moved = false;
            for (std::int32_t c : g.canonical) {
                if (!bad[c] || (*pinned)[c] || g.start[c + 1] == g.start[c]) continue;
                Vec3 m = Vec3::Zero();
                for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k)
                    m += mesh.positions[g.nbr[k]];
                next[c] = m / static_cast<float>(g.start[c + 1] - g.start[c]);
                moved = true;
            }
            if (!moved) break;
            for (std::size_t i = 0; i < mesh.positions.size(); ++i)
                mesh.positions[i] = next[welded[i]];
        }
    for (int round = 0; round < 8; ++round) {
        if (!findBad(bad)) return;
        for (std::size_t i = 0; i < mesh.positions.size(); ++i)
            if (bad[welded[i]]) mesh.positions[i] = 0.5f * (mesh.positions[i] + before[i]);
    }
    // Folds that were already there before the step: Laplacian smoothing of the folded
    // vertices (each onto the mean of its edge neighbours) until the fold opens.
    for (int round = 0; round < 20; ++round) {
        if (!findBad(bad)) return;
        std::vector<Vec3> next = mesh.positions;
        for (std::int32_t c : g.canonical) {
            if (!bad[c] || g.start[c + 1] == g.start[c]) continue;
            Vec3 m = Vec3::Zero();
            for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k)
                m += mesh.positions[g.nbr[k]];
            next[c] = m / static_cast<float>(g.start[c + 1] - g.start[c]);
        }
        for (std::size_t i = 0; i < mesh.positions.size(); ++i) mesh.positions[i] = next[welded[i]];
    }
}

/// Canonical vertices of the targets (welded ids), 1 = pinned.
std::vector<char> pinnedVertices(const std::vector<Target>& targets, const Graph& g) {
    std::vector<char> p(g.welded.size(), 0);
    for (const Target& t : targets) p[g.welded[t.vertex]] = 1;
    return p;
}

/// Projected fitted landmarks and their observations in each view (the points landmarkRms uses).
void landmarkPairs(const core::Mesh& mesh, const model::HeadTemplate& tmpl, const Registration& reg,
                   const Observations& obs, std::vector<Vector2d>& frontFrom,
                   std::vector<Vector2d>& frontTo, std::vector<Vector2d>& profileFrom,
                   std::vector<Vector2d>& profileTo) {
    for (int i = 17; i < 68; ++i) {
        const std::int32_t v = tmpl.front[i].vertex;
        if (v < 0) continue;
        frontFrom.push_back(reg.front.project(pos(mesh, v)));
        frontTo.push_back(obs.front[i]);
    }
    for (const auto& [name, px] : obs.profile) {
        const std::int32_t v = tmpl.landmarkVertex(name);
        if (v < 0) continue;
        profileFrom.push_back(reg.profile.project(pos(mesh, v)));
        profileTo.push_back(px);
    }
}

double rmsThrough(const registration::CorrectionWarp& w, const std::vector<Vector2d>& from,
                  const std::vector<Vector2d>& to) {
    double s = 0;
    for (std::size_t i = 0; i < from.size(); ++i) s += (w.apply(from[i]) - to[i]).squaredNorm();
    return from.empty() ? 0.0 : std::sqrt(s / from.size());
}

/// Seed 1 §2.1: each view keeps its own correction of what the one 3-D head cannot reconcile
/// (mid-line heights the two photos disagree on, detector noise).
void fitWarps(FitResult& r, const model::HeadTemplate& tmpl, const Observations& obs,
              const FitParams& params) {
    std::vector<Vector2d> ff, ft, pf, pt;
    landmarkPairs(r.mesh, tmpl, r.views, obs, ff, ft, pf, pt);
    if (params.correctionWarp) {
        r.views.frontWarp = registration::fitCorrectionWarp(
            ff, ft, params.warpRadiusMm * pxPerMm(r.views.front), params.warpSmoothing);
        r.views.profileWarp = registration::fitCorrectionWarp(
            pf, pt, params.warpRadiusMm * pxPerMm(r.views.profile), params.warpSmoothing);
    }
    r.frontWarpedRmsPx = rmsThrough(r.views.frontWarp, ff, ft);
    r.profileWarpedRmsPx = rmsThrough(r.views.profileWarp, pf, pt);
}

}  // namespace

// ---------- metrics ----------

std::pair<double, double> landmarkRms(const core::Mesh& mesh, const model::HeadTemplate& tmpl,
                                      const Registration& views, const Observations& obs) {
    double sf = 0;
    int nf = 0;
    for (int i = 17; i < 68; ++i) {
        const std::int32_t v = tmpl.front[i].vertex;
        if (v < 0) continue;
        sf += (views.front.project(pos(mesh, v)) - obs.front[i]).squaredNorm();
        ++nf;
    }
    double sp = 0;
    int np = 0;
    for (const auto& [name, px] : obs.profile) {
        const std::int32_t v = tmpl.landmarkVertex(name);
        if (v < 0) continue;
        sp += (views.profile.project(pos(mesh, v)) - px).squaredNorm();
        ++np;
    }
    return {nf ? std::sqrt(sf / nf) : 0.0, np ? std::sqrt(sp / np) : 0.0};
}

double silhouetteIoU(const core::Mesh& mesh, const core::View& view, const core::Image8& mask) {
    if (mask.empty()) return 0;
    const core::Image8 m = core::silhouette(core::rasterizeView(mesh, view));
    std::size_t inter = 0, uni = 0;
    for (int y = 0; y < std::min(m.height, mask.height); ++y)
        for (int x = 0; x < std::min(m.width, mask.width); ++x) {
            const bool a = m.at(x, y) > 127, b = mask.at(x, y) > 127;
            inter += a && b;
            uni += a || b;
        }
    return uni ? static_cast<double>(inter) / uni : 0.0;
}

int flippedTriangles(const core::Mesh& mesh, const core::Mesh& reference) {
    int flipped = 0;
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const auto& t = mesh.triangles[f];
        auto normal = [&](const core::Mesh& m) {
            return (m.positions[t[1]] - m.positions[t[0]])
                .cross(m.positions[t[2]] - m.positions[t[0]]);
        };
        if (normal(mesh).dot(normal(reference)) <= 0) ++flipped;
    }
    return flipped;
}

nlohmann::json toJson(const StepMetrics& m) {
    return {{"step", m.step},
            {"landmark_rms_px", {{"front", m.frontRmsPx}, {"profile", m.profileRmsPx}}},
            {"silhouette_iou", {{"front", m.frontIoU}, {"profile", m.profileIoU}}},
            {"flipped_triangles", m.flippedTriangles},
            {"ms", m.ms}};
}

Result<FitResult> fitHead(const Observations& obs, const model::HeadTemplate& tmpl,
                          const FitParams& params,
                          const registration::RegistrationParams& regParams) {
    auto reg = registration::registerViews(obs, tmpl, regParams);
    if (!reg) return reg.error();
    FitResult result;
    result.views = *reg;
    result.mesh = tmpl.mesh;
    std::vector<Target> targets = buildTargets(obs, tmpl, *reg, result.mesh, params);
    // Pinhole targets depend on the landmark depths: rebuild them from the current mesh after
    // each step (orthographic targets do not change).
    const bool pinhole = reg->front.projection == core::Projection::Pinhole ||
                         reg->profile.projection == core::Projection::Pinhole;
    auto retarget = [&] {
        if (pinhole) targets = buildTargets(obs, tmpl, *reg, result.mesh, params);
    };

    const CellCounts frontPhoto = cellCounts(obs.frontMask, params.metricsDownscale);
    const CellCounts profilePhoto = cellCounts(obs.profileMask, params.metricsDownscale);
    // The coverage the last measure rasterised (front, profile): the contour step's first round
    // starts from the same mesh and takes it when the grids agree.
    std::array<Mask, 2> lastCoverage;
    // The final figure (the one report.json gives and FitFailed tests) is taken at full
    // resolution: on seed 7 with the detector's template offsets the half-resolution estimate
    // was 0.0032 below the full-resolution IoU (0.9942 vs 0.9974), beyond the 0.002 the
    // per-step figures are held to.
    auto measure = [&](StepMetrics& m, bool exact) {
        std::tie(m.frontRmsPx, m.profileRmsPx) = landmarkRms(result.mesh, tmpl, *reg, obs);
        const Graph& g = *templateGraph(tmpl.mesh);
        const int ds = exact ? 1 : params.metricsDownscale;
        // The photo's cell counts at full resolution, when the per-step ones are coarser.
        CellCounts frontExact, profileExact;
        if (ds != params.metricsDownscale) {
            frontExact = cellCounts(obs.frontMask, 1);
            profileExact = cellCounts(obs.profileMask, 1);
        }
        const CellCounts& fp = ds == params.metricsDownscale ? frontPhoto : frontExact;
        const CellCounts& pp = ds == params.metricsDownscale ? profilePhoto : profileExact;
        bothViews(
            params.threads,
            [&] {
                lastCoverage[0] = coverage(result.mesh, reg->front, ds, g);
                m.frontIoU = fp.empty() ? 0.0 : iou(lastCoverage[0], fp);
            },
            [&] {
                lastCoverage[1] = coverage(result.mesh, reg->profile, ds, g);
                m.profileIoU = pp.empty() ? 0.0 : iou(lastCoverage[1], pp);
            });
        m.flippedTriangles = flippedTriangles(result.mesh, tmpl.mesh);
        m.measured = true;
    };
    auto record = [&](const std::string& step, Clock::time_point t0) {
        StepMetrics m;
        m.step = step;
        m.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        if (params.metrics) measure(m, false);
        result.steps.push_back(m);
    };
    record("template", Clock::now());
    if (params.globalScale) {
        const auto t0 = Clock::now();
        applyGlobal(result.mesh, tmpl, obs, *reg, targets, params);
        retarget();
        if (pinhole) applyGlobalShift(result.mesh, targets);
        record("global", t0);
    }
    if (params.localFeatures) {
        const auto t0 = Clock::now();
        const std::vector<Vec3> before = result.mesh.positions;
        applyLocal(result.mesh, tmpl, targets, params);
        unflip(result.mesh, before, tmpl.mesh, *templateGraph(tmpl.mesh));
        retarget();
        record("local", t0);
    }
    if (params.rbf) {
        const auto t0 = Clock::now();
        const std::vector<Vec3> before = result.mesh.positions;
        if (auto r = applyRbf(result.mesh, targets, params); !r) return r.error();
        // Exact interpolation of noisy, closely spaced detections can fold the surface between
        // them: let the neighbours follow, else pull folded triangles back towards the pre-RBF
        // shape.
        const std::shared_ptr<const Graph> graph = templateGraph(tmpl.mesh);
        const std::vector<char> pins = pinnedVertices(targets, *graph);
        unflip(result.mesh, before, tmpl.mesh, *graph, params.unflipFollow ? &pins : nullptr);
        retarget();
        record("rbf", t0);
    }
    if (params.contours) {
        const auto t0 = Clock::now();
        const std::shared_ptr<const Graph> graph = templateGraph(tmpl.mesh);
        const std::vector<Vec3> before = result.mesh.positions;
        const bool reuse = params.metrics && params.metricsDownscale == params.maskDownscale;
        applyContours(result.mesh, tmpl, obs, *reg, params, *graph,
                      reuse ? &lastCoverage : nullptr);
        // Contour moves must not drag the feature points: re-pin them with one RBF pass.
        if (params.rbf && params.contourRepin) {
            std::vector<Target> pins;
            for (const Target& t : targets)
                if (std::find(params.repinExclude.begin(), params.repinExclude.end(), t.name) ==
                    params.repinExclude.end())
                    pins.push_back(t);
            if (params.repinRadiusMm > 0)
                applyLocalRepin(result.mesh, pins, params);
            else
                applyRbfStage(result.mesh, pins, params);
        }
        const std::vector<char> pins = pinnedVertices(targets, *graph);
        unflip(result.mesh, before, tmpl.mesh, *graph,
               params.unflipFollow && params.contourRepin ? &pins : nullptr);
        record("contour", t0);
    }
    recomputeNormals(result.mesh, *templateGraph(tmpl.mesh));
    measure(result.steps.back(), true);
    fitWarps(result, tmpl, obs, params);
    const StepMetrics& last = result.steps.back();
    auto fmt = [](double v) { return std::to_string(std::lround(v * 100) / 100.0).substr(0, 5); };
    if (last.frontIoU < params.minIoU || last.profileIoU < params.minIoU)
        return makeError(
            Errc::FitFailed,
            "the fitted head does not match the photographs (silhouette overlap front " +
                fmt(last.frontIoU) + ", profile " + fmt(last.profileIoU) + ", need " +
                fmt(params.minIoU) + ")");
    if (last.frontRmsPx > params.maxLandmarkRmsPx || last.profileRmsPx > params.maxLandmarkRmsPx)
        return makeError(Errc::FitFailed,
                         "the fitted head misses the facial landmarks (RMS front " +
                             fmt(last.frontRmsPx) + " px, profile " + fmt(last.profileRmsPx) +
                             " px)");
    return result;
}

}  // namespace headbooth::pipeline::fit

namespace headbooth::pipeline::fit {

FitParams paramsFromConfig(const config::PipelineFitConfig& c) {
    FitParams p;
    p.globalScale = c.globalScale;
    p.localFeatures = c.localTransforms;
    p.rbf = c.rbf;
    p.contours = c.contour;
    p.globalScaleMin = c.minScale;
    p.globalScaleMax = c.maxScale;
    return p;
}

}  // namespace headbooth::pipeline::fit
