// Fit stage: the fold repair after steps b, c and d. A step may turn triangles over (exact
// interpolation of noisy detections, contour pulls that disagree between neighbouring rim
// vertices, a perspective photo registered with an orthographic model); the repair keeps the
// surface a valid head by deforming less where it folds, never by leaving the fold.
#include <algorithm>
#include <vector>

#include "fit_internal.h"

namespace headbooth::pipeline::fit::detail {

namespace {

/// Marks (canonical ids) the vertices of the triangles whose orientation is not the reference's
/// (the metric of flippedTriangles: normals more than 90° apart, or a degenerate triangle).
bool findFolded(const core::Mesh& mesh, const core::Mesh& reference, const Graph& g,
                std::vector<char>& bad) {
    bad.assign(mesh.positions.size(), 0);
    bool any = false;
    for (const auto& t : mesh.triangles) {
        const Vec3 n = (mesh.positions[t[1]] - mesh.positions[t[0]])
                           .cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
        const Vec3 r = (reference.positions[t[1]] - reference.positions[t[0]])
                           .cross(reference.positions[t[2]] - reference.positions[t[0]]);
        if (n.dot(r) <= 0) {
            for (int k = 0; k < 3; ++k) bad[g.welded[t[k]]] = 1;
            any = true;
        }
    }
    return any;
}

/// One Jacobi round moving each marked vertex (not held) onto the mean of its edge neighbours.
/// False when no vertex could move.
bool smoothMarked(core::Mesh& mesh, const Graph& g, const std::vector<char>& marked,
                  const std::vector<char>* held) {
    std::vector<Vec3> next = mesh.positions;
    bool moved = false;
    for (std::int32_t c : g.canonical) {
        if (!marked[c] || (held && (*held)[c]) || g.start[c + 1] == g.start[c]) continue;
        Vec3 m = Vec3::Zero();
        for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) m += mesh.positions[g.nbr[k]];
        next[c] = m / static_cast<float>(g.start[c + 1] - g.start[c]);
        moved = true;
    }
    for (std::size_t i = 0; i < mesh.positions.size(); ++i)
        mesh.positions[i] = next[g.welded[i]];
    return moved;
}

constexpr int kSmoothRounds = 30;
constexpr int kHalvings = 12;
constexpr int kTaperRings = 30;

/// Grows a set of canonical vertices by `rings` edge rings.
void dilate(std::vector<char>& set, const Graph& g, int rings) {
    std::vector<char> grown;
    for (int ring = 0; ring < rings; ++ring) {
        grown = set;
        for (std::int32_t c : g.canonical)
            if (set[c])
                for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) grown[g.nbr[k]] = 1;
        set.swap(grown);
    }
}

}  // namespace

void unflip(core::Mesh& mesh, const std::vector<Vec3>& before, const core::Mesh& reference,
            const Graph& g, const std::vector<char>* pinned) {
    std::vector<char> bad;
    if (!findFolded(mesh, reference, g, bad)) return;
    // Let the neighbours of a feature point follow it out of the template's surface.
    if (pinned)
        for (int round = 0; round < 30; ++round) {
            if (!findFolded(mesh, reference, g, bad)) return;
            if (!smoothMarked(mesh, g, bad, pinned)) break;
        }
    // Smooth the step's displacement over the folds and two rings around them (Jacobi rounds
    // of d_i <- mean of the neighbours' d, feature points held; the region grows with the folds): a fold is where the
    // displacement changes faster than the surface is wide, and averaging it lowers that rate
    // while the region keeps its overall move.
    const std::size_t n = mesh.positions.size();
    std::vector<Vec3> disp(n);
    for (std::size_t i = 0; i < n; ++i) disp[i] = mesh.positions[i] - before[i];
    {
        std::vector<char> region(n, 0);
        std::vector<Vec3> nextDisp;
        for (int round = 0; round < kSmoothRounds; ++round) {
            if (!findFolded(mesh, reference, g, bad)) return;
            for (std::int32_t c : g.canonical) region[c] |= bad[c];
            dilate(region, g, 2);
            nextDisp = disp;
            for (std::int32_t c : g.canonical) {
                const std::int32_t deg = g.start[c + 1] - g.start[c];
                if (!region[c] || deg == 0 || (pinned && (*pinned)[c])) continue;
                Vec3 m = Vec3::Zero();
                for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) m += disp[g.nbr[k]];
                nextDisp[c] = m / static_cast<float>(deg);
            }
            for (std::size_t i = 0; i < n; ++i) {
                disp[i] = nextDisp[g.welded[i]];
                mesh.positions[i] = before[i] + disp[i];
            }
        }
    }
    // Back-off: each vertex keeps a share s ∈ [0, 1] of the step's displacement. Every round
    // halves the share of the vertices of folded triangles (after kHalvings rounds sets it to 0)
    // and lets the reduced shares spread over the folds' neighbourhood (r edge rings around
    // every vertex that was ever folded, r passes of s ← min(s, mean of the neighbours' s)), so
    // the step tapers off around the fold instead of creasing at its edge, and stays whole
    // elsewhere. r starts at 3 and widens by 2 each round up to kTaperRings: a contour pull of
    // 20 mm between 2 mm edges folds again at the edge of a narrow damped patch (with 3 rings
    // throughout the fold moved outwards round after round on real photographs), while a wide
    // taper from the start undoes more of a small fold's neighbourhood than it needs. A triangle whose three vertices have
    // s = 0 is the triangle before the step; so while the mesh before the step had no fold,
    // every round with a fold left sets some positive share to 0 and the loop ends fold-free
    // (at worst the whole step undone).
    std::vector<float> share(n, 1.f);
    std::vector<int> ring(n);
    std::vector<char> ever(n, 0);
    std::vector<std::int32_t> nearList, queue;
    const int maxRounds = kHalvings + static_cast<int>(g.canonical.size());
    for (int round = 0; round < maxRounds; ++round) {
        if (!findFolded(mesh, reference, g, bad)) return;
        bool any = false;
        for (std::int32_t c : g.canonical)
            if (bad[c]) {
                ever[c] = 1;
                if (share[c] > 0) {
                    share[c] = round < kHalvings ? 0.5f * share[c] : 0.f;
                    any = true;
                }
            }
        if (!any) break;  // the folds were there before the step
        // The taper widens while the fold persists: 3 rings at first, kTaperRings at most.
        const int rings = std::min(kTaperRings, 3 + 2 * round);
        std::fill(ring.begin(), ring.end(), rings + 1);
        queue.clear();
        nearList.clear();
        for (std::int32_t c : g.canonical)
            if (ever[c]) {
                ring[c] = 0;
                queue.push_back(c);
            }
        for (std::size_t q = 0; q < queue.size(); ++q) {  // breadth-first, bounded
            const std::int32_t u = queue[q];
            nearList.push_back(u);
            if (ring[u] >= rings) continue;
            for (std::int32_t k = g.start[u]; k < g.start[u + 1]; ++k) {
                const std::int32_t w = g.nbr[k];
                if (ring[w] <= ring[u] + 1) continue;
                ring[w] = ring[u] + 1;
                queue.push_back(w);
            }
        }
        for (int pass = 0; pass < rings; ++pass)
            for (std::int32_t c : nearList) {  // in place (Gauss-Seidel): spreads faster
                const std::int32_t deg = g.start[c + 1] - g.start[c];
                if (deg == 0) continue;
                float m = 0;
                for (std::int32_t k = g.start[c]; k < g.start[c + 1]; ++k) m += share[g.nbr[k]];
                share[c] = std::min(share[c], m / static_cast<float>(deg));
            }
        for (std::size_t i = 0; i < n; ++i)
            mesh.positions[i] = before[i] + share[g.welded[i]] * disp[i];
    }
    // Folds that were already there before the step: Laplacian smoothing of the folded
    // vertices (each onto the mean of its edge neighbours) until the fold opens.
    for (int round = 0; round < 20; ++round) {
        if (!findFolded(mesh, reference, g, bad)) return;
        smoothMarked(mesh, g, bad, nullptr);
    }
}

std::vector<char> pinnedVertices(const std::vector<Target>& targets, const Graph& g) {
    std::vector<char> p(g.welded.size(), 0);
    for (const Target& t : targets) p[g.welded[t.vertex]] = 1;
    return p;
}

}  // namespace headbooth::pipeline::fit::detail
