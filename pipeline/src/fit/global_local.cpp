// Fit stage, steps a (global scale, Kán eqs. 1–2) and b (local feature transforms, seed 2
// eq. 3).
#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "fit_internal.h"

namespace headbooth::pipeline::fit::detail {

namespace {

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

/// The largest share g ∈ [0, 1] of a feature's displacement (disp[k] for vertex support[k])
/// that turns no triangle over that was not turned over before (orientation against the
/// template, as flippedTriangles counts). Eq. (3) blends the feature's transform by its weight,
/// so the displacement changes fastest where the weight falls off: a feature moved far (an ear
/// shifted onto a tragus the template places 10 mm away, a perspective photograph registered
/// with an orthographic model) folds the surface at the rim of its support. The displacement
/// field's Jacobian is I + g·∇d, so the triangles' orientation changes monotonically enough in g
/// for a bisection (8 halvings, the largest fold-free share found) to find it.
float foldFreeGain(const core::Mesh& mesh, const core::Mesh& reference,
                   const std::vector<std::int32_t>& support, const std::vector<Vec3>& disp) {
    std::vector<std::int32_t> index(mesh.positions.size(), -1);
    for (std::size_t k = 0; k < support.size(); ++k) index[support[k]] = static_cast<int>(k);
    std::vector<std::size_t> tris;
    std::vector<char> wasFolded;
    auto orient = [&](const core::Triangle& t, float g) {
        auto at = [&](std::int32_t v) {
            return index[v] < 0 ? mesh.positions[v] : Vec3(mesh.positions[v] + g * disp[index[v]]);
        };
        const Vec3 a = at(t[0]);
        const Vec3 n = (at(t[1]) - a).cross(at(t[2]) - a);
        const Vec3 r = (reference.positions[t[1]] - reference.positions[t[0]])
                           .cross(reference.positions[t[2]] - reference.positions[t[0]]);
        return n.dot(r);
    };
    for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
        const auto& t = mesh.triangles[ti];
        if (index[t[0]] < 0 && index[t[1]] < 0 && index[t[2]] < 0) continue;
        tris.push_back(ti);
        wasFolded.push_back(orient(t, 0.f) <= 0);
    }
    auto foldFree = [&](float g) {
        for (std::size_t j = 0; j < tris.size(); ++j)
            if (!wasFolded[j] && orient(mesh.triangles[tris[j]], g) <= 0) return false;
        return true;
    };
    if (foldFree(1.f)) return 1.f;
    float lo = 0.f, hi = 1.f;
    for (int it = 0; it < 8; ++it) {
        const float mid = 0.5f * (lo + hi);
        (foldFree(mid) ? lo : hi) = mid;
    }
    return lo;
}

}  // namespace

// ---------- step a: global scale (Kán eqs. 1–2) ----------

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

// ---------- step b: local feature transforms (Kán eq. 3) ----------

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
            // aligned with one (Kán: local frames share the global rotation).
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
        const std::vector<std::int32_t>& support = featureSupport(feat.name, *w);
        std::vector<Vec3> disp(support.size());
        for (std::size_t k = 0; k < support.size(); ++k) {
            const std::int32_t i = support[k];
            const Vector3d v = mesh.positions[i].cast<double>();
            const Vector3d local = A.transpose() * (v - centre);
            const Vector3d moved = centre + A * (scale.cwiseProduct(local) + shift);
            disp[k] = ((*w)[i] * (moved - v)).cast<float>();  // eq. (3)
        }
        const float gain = foldFreeGain(mesh, tmpl.mesh, support, disp);
        for (std::size_t k = 0; k < support.size(); ++k) mesh.positions[support[k]] += gain * disp[k];
    }
}

}  // namespace headbooth::pipeline::fit::detail
