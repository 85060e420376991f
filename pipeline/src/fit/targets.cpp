// Fit stage: the 3-D targets of the template vertices from the two views.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "fit_internal.h"

namespace headbooth::pipeline::fit::detail {

namespace {

const std::map<std::string, int>& profileToFront() {
    static const std::map<std::string, int> m = {
        {"nasion", 27},  {"pronasale", 30},        {"subnasale", 33}, {"labrale_superius", 51},
        {"stomion", 62}, {"labrale_inferius", 57}, {"menton", 8},
    };
    return m;
}

/// The front inner landmark (17–67) on the same template vertex as profile point `name` (one 3-D
/// point seen by both views, whose height both give), or -1.
int mergedFrontIndex(const std::string& name, const model::HeadTemplate& tmpl) {
    const auto it = profileToFront().find(name);
    if (it == profileToFront().end() || it->second < 17) return -1;
    const std::int32_t v = tmpl.front[it->second].vertex;
    return v >= 0 && v == tmpl.landmarkVertex(name) ? it->second : -1;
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

}  // namespace

bool isProfileFitTarget(const std::string& name) {
    return name != "tragus_left" && name != "tragus_right";
}

std::map<std::string, double> frontHeightOnly(const Registration& reg,
                                              const model::HeadTemplate& tmpl,
                                              const FitParams& params) {
    std::map<std::string, double> out;
    for (const auto& [name, heights] : reg.midlineY) {
        if (mergedFrontIndex(name, tmpl) < 0) continue;
        const double d = heights.first - heights.second;
        if (std::abs(d) > params.maxHeightDisagreementMm) out[name] = d;
    }
    return out;
}

std::vector<Target> buildTargets(const Observations& obs, const model::HeadTemplate& tmpl,
                                 const Registration& reg, const core::Mesh& mesh,
                                 const FitParams& params) {
    std::map<int, std::string> frontToProfile;
    for (const auto& [name, px] : obs.profile)
        if (const int i = mergedFrontIndex(name, tmpl); i >= 0) frontToProfile[i] = name;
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
        if (auto it = frontToProfile.find(i); it != frontToProfile.end()) {
            // The same vertex is seen by both views: one 3-D point, y from both.
            const Vector2d yz =
                registration::profilePixelToYZ(reg.profile, obs.profile.at(it->second));
            if (reg.front.projection == core::Projection::Pinhole)
                t.position.y() = registration::frontPixelToXY(reg.front, obs.front[i], yz.y()).y();
            // A height the views disagree on beyond the bound comes from the front alone.
            const double wpy = reg.frontHeightOnly.count(it->second) ? 0.0 : wp;
            t.position.y() = (wf * t.position.y() + wpy * yz.x()) / (wf + wpy);
            t.position.z() = yz.y();
            t.position.x() = 0;  // mid-line
            t.axes.z() = 1;
            t.weight = Vector3d(wf, wf + wpy, wp);
        }
        out.push_back(t);
    }
    for (const auto& [name, px] : obs.profile) {
        if (!isProfileFitTarget(name)) continue;
        const std::int32_t v = tmpl.landmarkVertex(name);
        if (v < 0 || mergedFrontIndex(name, tmpl) >= 0) continue;  // merged: the front's above
        // Every profile target is a mid-line point (X = 0).
        Target t;
        t.name = name;
        t.vertex = v;
        const Vector2d yz = registration::profilePixelToYZ(reg.profile, px);
        t.position = Vector3d(0, yz.x(), yz.y());
        t.axes = Eigen::Vector3i(1, 1, 1);
        t.weight = Vector3d(wp, wp, wp);
        out.push_back(t);
    }
    if (params.midlineOrder) orderMidline(out, tmpl.mesh);
    return out;
}

}  // namespace headbooth::pipeline::fit::detail
