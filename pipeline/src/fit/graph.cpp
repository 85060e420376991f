// Fit stage: the template's edge graph (topology, open boundary) and normals through it.
#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>
#include <utility>
#include <vector>

#include "fit_internal.h"

namespace headbooth::pipeline::fit::detail {

namespace {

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

}  // namespace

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

}  // namespace headbooth::pipeline::fit::detail
