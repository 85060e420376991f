// Fit stage, step d: contour adjustment (Lempitsky et al. §2.2). The fold repair after each step
// is in untangle.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include "fit_internal.h"

namespace headbooth::pipeline::fit::detail {

namespace {

/// Image-plane displacements (head frame, mm) of rim vertices onto the photo silhouette.
/// `meshMask` is the mesh's own coverage (reduced resolution); the photo outline is searched at
/// full resolution along the rim's 2-D normal. Rim vertices lower than `minY` are left alone (the
/// neck's cut); below `inwardOnlyY` a rim vertex only moves inwards; below `boundedY` (with a
/// `bound`) it moves outwards no farther than `bound` allows.
template <typename Bound>
void rimDisplacements(const core::Mesh& mesh, const core::View& view, const core::Image8& photoMask,
                      const Mask& meshMask, const FitParams& params, float minY, float inwardOnlyY,
                      float boundedY, const Bound& bound, std::map<std::int32_t, Vector3d>& out) {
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
        // There the photo silhouette is the neck plus whatever hangs beside it or covers it
        // (long hair, a collar, the shoulders of a shirt): an upper bound of the head's outline,
        // not the outline.
        if (found > 0 && p.y() < inwardOnlyY) continue;
        if (found > 0 && p.y() < boundedY) found = std::min(found, bound(px, n2, found));
        const Vector3d d = imageToHead(view, p, found * n2);
        auto [it, fresh] = out.try_emplace(static_cast<std::int32_t>(i), d);
        if (!fresh) it->second = 0.5 * (it->second + d);
    }
}

/// Signed distance (px) of q outside the polyline of front landmarks 0–16 closed by 16 → 0
/// (negative inside).
double outsideJaw(const Observations& obs, const Vector2d& q) {
    double best = 1e300;
    bool inside = false;
    for (int j = 0; j <= 16; ++j) {
        const Vector2d& a = obs.front[j];
        const Vector2d& b = obs.front[j == 16 ? 0 : j + 1];
        const Vector2d ab = b - a;
        const double t = std::clamp((q - a).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
        best = std::min(best, (q - a - t * ab).norm());
        if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < a.x() + (q.y() - a.y()) * ab.x() / ab.y())
            inside = !inside;
    }
    return inside ? -best : best;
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

/// Lempitsky et al. §2.2: every vertex within the falloff radius (shortest path along edges,
/// multi-source Dijkstra bounded by the radius) takes the displacement of its nearest contour
/// point, faded with distance; a few Gauss-Seidel rounds of inverse-edge-length weighted averaging
/// then blend the displacements of neighbouring contour points (normalised inverse-distance
/// weighting).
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
    // smooths about four times as much as a round of a lazy Jacobi iteration (next_i = ½ d_i + ½
    // Σ_j w_ij d_j / Σ_j w_ij; no self term: ×2, in place: ×2) at the same cost: 12 Gauss-Seidel
    // rounds act about like 50 Jacobi rounds, which lift the eval suite's texture PSNR
    // (docs/performance.md) but cost ~50 ms more than 12.
    std::vector<float> wt(g.nbr.size(), 0.f);
    for (std::int32_t i : reached) {
        float wsum = 0;
        for (std::int32_t k = g.start[i]; k < g.start[i + 1]; ++k) {
            wt[k] = 1.f / std::max(0.1f, len[k]);
            wsum += wt[k];
        }
        for (std::int32_t k = g.start[i]; k < g.start[i + 1]; ++k) wt[k] /= wsum;
    }
    auto relax = [&](const std::vector<std::int32_t>& verts, int rounds) {
        for (int it = 0; it < rounds; ++it)
            for (std::int32_t i : verts) {
                if (g.start[i + 1] == g.start[i]) continue;
                Vec3 sum = Vec3::Zero();
                for (std::int32_t k = g.start[i]; k < g.start[i + 1]; ++k)
                    sum += wt[k] * disp[g.nbr[k]];
                disp[i] = sum;
            }
    };
    relax(freeVerts, params.contourRelaxIterations);
    // Then the contour vertices' own pulls are blended with their neighbours' too (rounds over
    // every reached vertex): neighbouring rim vertices that disagree — a strand of hair outside
    // the outline, the outline of a perspective photo against an orthographic model, the jaw
    // points against the rim — would otherwise fold the surface between them.
    relax(reached, params.contourSourceRelaxIterations);
    for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t c = g.welded[i];
        if (label[c] >= 0) mesh.positions[i] += disp[c];
    }
}

}  // namespace

void applyContours(core::Mesh& mesh, const model::HeadTemplate& tmpl, const Observations& obs,
                   const Registration& reg, const FitParams& params, const Graph& graph,
                   const std::array<Mask, 2>* first) {
    float minY = 1e9f;
    for (const auto& p : mesh.positions) minY = std::min(minY, p.y());
    const std::int32_t menton = tmpl.landmarkVertex("menton");
    // In the front view, below the upper part of the detected jaw line (landmarks 2 and 14,
    // about the nose's base) the face's outline is the jaw line itself: a rim vertex there
    // moves outwards at most to kJawMargin face widths outside the polygon of landmarks
    // 0–16 (the chords run inside the curved outline, and on a perspective photo the
    // detector's jaw points lie inside it: 0.03 cost pinhole seed 1 0.007 of front IoU, 0.1
    // nothing), and below the chin only inwards. What the silhouette adds beyond is hair,
    // the neck, a collar or the shoulders: on real pair 036 front+right the shirt's
    // shoulders beside the chin pulled the jaw's sides out into wings. The profile keeps
    // both directions: its neck outline is the head's (detection takes collars and hoods
    // out, docs/detection.md), and the fit needs it (a camera above eye level).
    const float jawY =
        static_cast<float>(0.5 * (registration::frontPixelToXY(reg.front, obs.front[2], 0).y() +
                                  registration::frontPixelToXY(reg.front, obs.front[14], 0).y()));
    constexpr double kJawMargin = 0.1;
    const double margin = kJawMargin * (obs.front[16] - obs.front[0]).norm();
    auto jawBound = [&](const Vector2d& px, const Vector2d& n2, double found) {
        double t = found;
        while (t > 0 && outsideJaw(obs, px + t * n2) > margin) t -= 0.5;
        return std::max(0.0, t);
    };
    auto noBound = [](const Vector2d&, const Vector2d&, double found) { return found; };
    constexpr float kBothWays = -1e9f;
    for (int it = 0; it < params.contourIterations; ++it) {
        recomputeNormals(mesh, graph);
        const float chinY = menton >= 0 ? mesh.positions[menton].y() : minY;
        std::map<std::int32_t, Vector3d> front, profile;
        bothViews(
            params.threads,
            [&] {
                rimDisplacements(mesh, reg.front, obs.frontMask,
                                 it == 0 && first
                                     ? (*first)[0]
                                     : coverage(mesh, reg.front, params.maskDownscale, graph),
                                 params, minY + 20.f, chinY, jawY, jawBound, front);
                jawDisplacements(mesh, tmpl, obs, reg.front, params, front);
            },
            [&] {
                rimDisplacements(mesh, reg.profile, obs.profileMask,
                                 it == 0 && first
                                     ? (*first)[1]
                                     : coverage(mesh, reg.profile, params.maskDownscale, graph),
                                 params, minY + 20.f, kBothWays, kBothWays, noBound, profile);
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

}  // namespace headbooth::pipeline::fit::detail
