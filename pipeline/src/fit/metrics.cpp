// Fit stage: the metrics of each step (landmark RMS, silhouette IoU, folds) and the per-view
// correction warps with their residuals.
#include <cmath>
#include <string>
#include <vector>

#include "headbooth/pipeline/core/rasterizer.h"

#include "fit_internal.h"

namespace headbooth::pipeline::fit::detail {

namespace {

/// The profile points the landmark RMS and the correction warp measure: the fit's profile
/// targets, less those whose height the fit took from the front alone.
bool measuredProfilePoint(const std::string& name, const Registration& reg) {
    return isProfileFitTarget(name) && !reg.frontHeightOnly.count(name);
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
        if (!measuredProfilePoint(name, reg)) continue;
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

}  // namespace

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

namespace {

// A head-frame plane Y = point.y seen edge-on in `view`, along the image-plane direction e ⟂ Y;
// above() is the side of point + Y.
struct LevelLine {
    Vector2d a, dir;
    double upSide = 0;
    bool valid = false;
    LevelLine(const core::View& view, const Vector3d& point) {
        Vector3d e = Vector3d::UnitY().cross(view.directionToCamera(point));
        if (e.norm() < 1e-9) return;
        e.normalize();
        a = view.project(point - 100 * e);
        dir = view.project(point + 100 * e) - a;
        const Vector2d up = view.project(point + 50 * Vector3d::UnitY());
        upSide = side(up.x(), up.y());
        valid = true;
    }
    double side(double x, double y) const { return dir.x() * (y - a.y()) - dir.y() * (x - a.x()); }
    bool above(double x, double y) const { return side(x, y) * upSide > 0; }
};

// Calls f(x, y, mesh, photo) for every photo pixel the mesh mask spans that lies above `line`,
// mesh: the mesh covers it, photo: the photo mask does. A row meets the half-plane in a run that
// holds one of the row's ends (its boundary crosses the row once at most): rows whose ends are
// both below are skipped, rows whose ends are both above are not tested per pixel.
template <typename F>
void forEachPixelAbove(const Mask& meshMask, const core::Image8& photoMask, const LevelLine& line,
                       F&& f) {
    const int w = std::min(photoMask.width, meshMask.img.width * meshMask.ds),
              h = std::min(photoMask.height, meshMask.img.height * meshMask.ds);
    // Mask::inside's cell of each full-resolution column and row (-1 outside the mask), looked up
    // once instead of rounded per pixel.
    const double o = 0.5 * (meshMask.ds - 1);
    auto cells = [&](int n, int cellCount) {
        std::vector<int> c(n);
        for (int i = 0; i < n; ++i) {
            const int k = static_cast<int>(std::lround((i - o) / meshMask.ds));
            c[i] = k >= 0 && k < cellCount ? k : -1;
        }
        return c;
    };
    const std::vector<int> cellX = cells(w, meshMask.img.width),
                           cellY = cells(h, meshMask.img.height);
    for (int y = 0; y < h; ++y) {
        const bool first = line.above(0, y), last = line.above(w - 1, y);
        if (!first && !last) continue;
        const bool whole = first && last;
        const std::uint8_t* meshRow = cellY[y] >= 0 ? meshMask.img.row(cellY[y]) : nullptr;
        const std::uint8_t* photoRow = photoMask.row(y);
        for (int x = 0; x < w; ++x) {
            if (!whole && !line.above(x, y)) continue;
            const bool m = meshRow && cellX[x] >= 0 &&
                           meshRow[static_cast<std::size_t>(cellX[x]) * meshMask.img.channels] >
                               127,
                       p = photoRow[x * photoMask.channels] > 127;
            f(x, y, m, p);
        }
    }
}

}  // namespace

double headIoU(const Mask& meshMask, const core::Image8& photoMask, const core::View& view,
               const Vector3d& chin) {
    if (photoMask.empty() || meshMask.img.empty()) return 0;
    const LevelLine line(view, chin);
    if (!line.valid) return 0;
    std::size_t inter = 0, uni = 0;
    forEachPixelAbove(meshMask, photoMask, line, [&](int, int, bool m, bool p) {
        inter += m && p;
        uni += m || p;
    });
    return uni ? static_cast<double>(inter) / uni : 0.0;
}

FrontOverlap frontOverlap(const Mask& meshMask, const core::Image8& photoMask,
                          const core::View& view, const Vector3d& chin, const Vector3d& eyes,
                          const std::array<Vector2d, 17>& jaw) {
    FrontOverlap r;
    if (photoMask.empty() || meshMask.img.empty()) return r;
    const LevelLine chinLine(view, chin), eyeLine(view, eyes);
    if (!chinLine.valid || !eyeLine.valid) return r;
    // The jaw outline (landmarks 0–16, closed by the chord 16 → 0) per photo row: the column
    // ranges inside it (even-odd rule at the pixel centre).
    std::vector<std::vector<double>> crossings(photoMask.height);
    for (int i = 0; i < 17; ++i) {
        const Vector2d& p = jaw[i];
        const Vector2d& q = jaw[(i + 1) % 17];
        if (p.y() == q.y()) continue;
        const int y0 = std::max(0, static_cast<int>(std::ceil(std::min(p.y(), q.y()) - 0.5)));
        const int y1 = std::min(photoMask.height - 1,
                                static_cast<int>(std::ceil(std::max(p.y(), q.y()) - 0.5)) - 1);
        for (int y = y0; y <= y1; ++y) {
            const double t = (y + 0.5 - p.y()) / (q.y() - p.y());
            crossings[y].push_back(p.x() + t * (q.x() - p.x()));
        }
    }
    for (auto& c : crossings) std::sort(c.begin(), c.end());
    auto insideJaw = [&](int x, int y) {
        const std::vector<double>& c = crossings[y];
        bool in = false;
        for (double cx : c) {
            if (cx > x + 0.5) break;
            in = !in;
        }
        return in;
    };
    std::size_t interHead = 0, uniHead = 0, interUp = 0, uniUp = 0, interLow = 0, meshLow = 0,
                face = 0, faceCovered = 0;
    forEachPixelAbove(meshMask, photoMask, chinLine, [&](int x, int y, bool m, bool p) {
        interHead += m && p;
        uniHead += m || p;
        if (eyeLine.above(x, y)) {
            interUp += m && p;
            uniUp += m || p;
            return;
        }
        interLow += m && p;
        meshLow += m;
        if (p && insideJaw(x, y)) {
            ++face;
            faceCovered += m;
        }
    });
    auto ratio = [](std::size_t a, std::size_t b) { return b ? static_cast<double>(a) / b : 0.0; };
    r.headIoU = ratio(interHead, uniHead);
    r.upperIoU = ratio(interUp, uniUp);
    r.lowerInside = ratio(interLow, meshLow);
    r.faceCovered = ratio(faceCovered, face);
    return r;
}

}  // namespace headbooth::pipeline::fit::detail

namespace headbooth::pipeline::fit {

using detail::pos;
using registration::Observations;
using registration::Registration;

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
        if (!detail::measuredProfilePoint(name, views)) continue;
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
    nlohmann::json j = {{"step", m.step},
                        {"landmark_rms_px", {{"front", m.frontRmsPx}, {"profile", m.profileRmsPx}}},
                        {"silhouette_iou", {{"front", m.frontIoU}, {"profile", m.profileIoU}}},
                        {"flipped_triangles", m.flippedTriangles},
                        {"ms", m.ms}};
    if (m.frontHeadIoU > 0 || m.profileHeadIoU > 0) {  // the last step only
        j["head_iou"] = {{"front", m.frontHeadIoU}, {"profile", m.profileHeadIoU}};
        j["front_overlap"] = {{"above_eyes_iou", m.frontUpperIoU},
                              {"below_eyes_inside", m.frontLowerInside},
                              {"face_covered", m.frontFaceCovered}};
    }
    return j;
}

}  // namespace headbooth::pipeline::fit
