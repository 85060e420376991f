// Template validation and the template.json annotation format (docs/template.md).
#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/model/head_template.h"

namespace headbooth::pipeline::model {

namespace {

std::string vtx(std::int32_t v) {
    return "vertex " + std::to_string(v);
}

Result<void> checkManifold(const core::Mesh& mesh) {
    // After welding seam duplicates, every directed edge may occur once (consistent winding)
    // and every undirected edge at most twice.
    const std::vector<std::int32_t> w = mesh.weldedIds();
    std::unordered_map<std::uint64_t, std::int32_t> directed;
    directed.reserve(mesh.triangles.size() * 3);
    auto key = [](std::int32_t a, std::int32_t b) {
        return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
    };
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const core::Triangle& t = mesh.triangles[f];
        const std::int32_t a = w[t[0]], b = w[t[1]], c = w[t[2]];
        if (a == b || b == c || a == c)
            return makeError(Errc::NonManifold,
                             "triangle " + std::to_string(f) +
                                 " collapses: two of its corners are at the same position");
        const std::int32_t e[3][2] = {{a, b}, {b, c}, {c, a}};
        for (const auto& ed : e) {
            auto [it, inserted] = directed.try_emplace(key(ed[0], ed[1]), std::int32_t(f));
            if (!inserted)
                return makeError(
                    Errc::NonManifold,
                    "edge " + vtx(ed[0]) + " - " + vtx(ed[1]) + " is used by triangles " +
                        std::to_string(it->second) + " and " + std::to_string(f) +
                        " in the same direction (more than two triangles on an edge, or "
                        "inconsistent winding)");
        }
    }
    return {};
}

}  // namespace

Result<void> validateTemplate(const HeadTemplate& t, int uvCheckSize) {
    const core::Mesh& m = t.mesh;
    if (auto r = m.validate(); !r) return r;
    if (auto r = checkManifold(m); !r) return r;
    if (m.uvs.empty()) return makeError(Errc::NoUvs, "the template mesh has no UV coordinates");
    for (std::size_t i = 0; i < m.uvs.size(); ++i) {
        const auto& uv = m.uvs[i];
        if (uv.x() < 0 || uv.x() > 1 || uv.y() < 0 || uv.y() > 1)
            return makeError(Errc::UvOutOfRange, vtx(std::int32_t(i)) + " has UV (" +
                                                     std::to_string(uv.x()) + ", " +
                                                     std::to_string(uv.y()) + ") outside [0, 1]");
    }
    {
        const core::UvBuffer uv = core::rasterizeUv(m, uvCheckSize, uvCheckSize);
        if (uv.overlaps > 0) {
            return makeError(
                Errc::OverlappingUvs,
                std::to_string(uv.overlaps) + " texels of a " + std::to_string(uvCheckSize) +
                    "² atlas are covered by more than one triangle (the UV layout must be "
                    "biunique)");
        }
    }
    const auto inRange = [&](std::int32_t v) { return v >= 0 && std::size_t(v) < m.vertexCount(); };
    for (int i = 0; i < kFrontLandmarkCount; ++i)
        if (!inRange(t.front[i].vertex))
            return makeError(Errc::MissingLandmark, "front landmark " + std::to_string(i) + " (" +
                                                        frontLandmarkMeaning(i) + ") is missing");
    for (const std::string& name : profileLandmarkNames()) {
        const std::int32_t v = t.landmarkVertex(name);
        if (!inRange(v))
            return makeError(Errc::MissingLandmark, "profile landmark '" + name + "' is missing");
    }
    for (const Contour& c : t.contours) {
        if (c.name.empty() || c.vertices.empty())
            return makeError(Errc::BadContour,
                             "contour '" + c.name + "' has no name or no vertices");
        for (std::int32_t v : c.vertices)
            if (!inRange(v))
                return makeError(Errc::BadContour, "contour '" + c.name + "' refers to " + vtx(v) +
                                                       " of " + std::to_string(m.vertexCount()));
    }
    if (t.features.empty() || t.features.front().name != "head" ||
        !t.features.front().parent.empty())
        return makeError(Errc::BadFeature,
                         "the feature tree must start with the root feature 'head'");
    for (std::size_t i = 0; i < t.features.size(); ++i) {
        const Feature& f = t.features[i];
        if (i > 0) {
            bool parentBefore = false;
            for (std::size_t k = 0; k < i; ++k) parentBefore |= t.features[k].name == f.parent;
            if (!parentBefore)
                return makeError(Errc::BadFeature, "feature '" + f.name + "' has parent '" +
                                                       f.parent +
                                                       "', which is not listed before it");
        }
        if (!f.centre.allFinite() || !f.axes.allFinite() || !f.extent.allFinite())
            return makeError(Errc::BadFeature, "feature '" + f.name + "' has a NaN in its frame");
        const std::vector<float>* w = t.weights(f.name);
        if (!w)
            return makeError(Errc::BadWeights,
                             "feature '" + f.name + "' has no per-vertex weights");
        for (std::size_t v = 0; v < w->size(); ++v)
            if (!((*w)[v] >= 0.0f && (*w)[v] <= 1.0f))
                return makeError(Errc::BadWeights,
                                 "feature '" + f.name + "': " + vtx(std::int32_t(v)) +
                                     " has weight " + std::to_string((*w)[v]) + " outside [0, 1]");
        for (const std::string& l : f.landmarks)
            if (!inRange(t.landmarkVertex(l)))
                return makeError(Errc::BadFeature,
                                 "feature '" + f.name + "' names unknown landmark '" + l + "'");
    }
    return {};
}

nlohmann::json annotationsToJson(const HeadTemplate& t) {
    using nlohmann::json;
    json front = json::array();
    for (int i = 0; i < kFrontLandmarkCount; ++i)
        front.push_back({{"index", i},
                         {"vertex", t.front[i].vertex},
                         {"contour", t.front[i].contour},
                         {"meaning", frontLandmarkMeaning(i)}});
    json profile = json::object();
    for (const auto& [name, v] : t.profile) profile[name] = v;
    json contours = json::array();
    for (const Contour& c : t.contours)
        contours.push_back({{"name", c.name}, {"closed", c.closed}, {"vertices", c.vertices}});
    json features = json::array();
    for (const Feature& f : t.features) {
        json axes = json::array();
        for (int r = 0; r < 3; ++r) axes.push_back({f.axes(r, 0), f.axes(r, 1), f.axes(r, 2)});
        json ids = json::array(), values = json::array();
        if (const std::vector<float>* w = t.weights(f.name))
            for (std::size_t v = 0; v < w->size(); ++v)
                if ((*w)[v] > 0) {
                    ids.push_back(v);
                    values.push_back(std::round((*w)[v] * 1e4f) / 1e4f);
                }
        features.push_back({{"name", f.name},
                            {"parent", f.parent.empty() ? json(nullptr) : json(f.parent)},
                            {"centre", {f.centre.x(), f.centre.y(), f.centre.z()}},
                            {"axes", axes},
                            {"extent", {f.extent.x(), f.extent.y(), f.extent.z()}},
                            {"landmarks", f.landmarks},
                            {"weights", {{"vertices", ids}, {"values", values}}}});
    }
    return {{"format", "headbooth-template/1"},
            {"units", "mm"},
            {"frame", "head frame: +Y up, +Z out of the face, +X towards the subject's left"},
            {"vertex_count", t.mesh.vertexCount()},
            {"triangle_count", t.mesh.triangleCount()},
            {"landmarks", {{"front", front}, {"profile", profile}}},
            {"contours", contours},
            {"features", features}};
}

Result<HeadTemplate> templateFromJson(core::Mesh mesh, const nlohmann::json& j) {
    HeadTemplate t;
    const std::size_t nv = mesh.vertexCount();
    try {
        if (!j.is_object() || j.value("format", "") != "headbooth-template/1")
            return makeError(Errc::BadAnnotations,
                             "template.json: 'format' must be \"headbooth-template/1\"");
        if (j.contains("vertex_count") && j.at("vertex_count").get<std::size_t>() != nv)
            return makeError(Errc::BadAnnotations,
                             "template.json was written for " +
                                 std::to_string(j.at("vertex_count").get<std::size_t>()) +
                                 " vertices but the mesh has " + std::to_string(nv));
        const auto& lm = j.at("landmarks");
        std::vector<bool> seen(kFrontLandmarkCount, false);
        for (const auto& e : lm.at("front")) {
            const int i = e.at("index").get<int>();
            if (i < 0 || i >= kFrontLandmarkCount)
                return makeError(Errc::BadAnnotations, "template.json: front landmark index " +
                                                           std::to_string(i) + " is not in 0..67");
            t.front[i] = {e.at("vertex").get<std::int32_t>(), e.value("contour", i <= 16)};
            seen[i] = true;
        }
        for (int i = 0; i < kFrontLandmarkCount; ++i)
            if (!seen[i])
                return makeError(Errc::MissingLandmark,
                                 "template.json: front landmark " + std::to_string(i) + " (" +
                                     frontLandmarkMeaning(i) + ") is missing");
        // Known names in docs/architecture.md §12.4 order, then any extra named points.
        const auto& prof = lm.at("profile");
        for (const std::string& name : profileLandmarkNames())
            if (prof.contains(name))
                t.profile.emplace_back(name, prof.at(name).get<std::int32_t>());
        for (const auto& [name, v] : prof.items())
            if (std::find(profileLandmarkNames().begin(), profileLandmarkNames().end(), name) ==
                profileLandmarkNames().end())
                t.profile.emplace_back(name, v.get<std::int32_t>());
        for (const std::string& name : profileLandmarkNames())
            if (t.landmarkVertex(name) < 0 && !lm.at("profile").contains(name))
                return makeError(Errc::MissingLandmark,
                                 "template.json: profile landmark '" + name + "' is missing");
        if (j.contains("contours"))
            for (const auto& c : j.at("contours"))
                t.contours.push_back({c.at("name").get<std::string>(),
                                      c.at("vertices").get<std::vector<std::int32_t>>(),
                                      c.value("closed", false)});
        for (const auto& f : j.at("features")) {
            Feature feat;
            feat.name = f.at("name").get<std::string>();
            feat.parent = f.at("parent").is_null() ? "" : f.at("parent").get<std::string>();
            const auto c = f.at("centre").get<std::vector<float>>();
            const auto e = f.value("extent", std::vector<float>{0, 0, 0});
            if (c.size() != 3 || e.size() != 3)
                return makeError(Errc::BadAnnotations, "template.json: feature '" + feat.name +
                                                           "': centre and extent need 3 numbers");
            feat.centre = {c[0], c[1], c[2]};
            feat.extent = {e[0], e[1], e[2]};
            if (f.contains("axes")) {
                const auto a = f.at("axes").get<std::vector<std::vector<float>>>();
                if (a.size() != 3 || a[0].size() != 3 || a[1].size() != 3 || a[2].size() != 3)
                    return makeError(Errc::BadAnnotations, "template.json: feature '" + feat.name +
                                                               "': axes must be 3×3");
                for (int r = 0; r < 3; ++r)
                    for (int k = 0; k < 3; ++k) feat.axes(r, k) = a[r][k];
            }
            feat.landmarks = f.value("landmarks", std::vector<std::string>{});
            const auto& w = f.at("weights");
            const auto ids = w.at("vertices").get<std::vector<std::int64_t>>();
            const auto values = w.at("values").get<std::vector<float>>();
            if (ids.size() != values.size())
                return makeError(Errc::BadWeights, "feature '" + feat.name +
                                                       "': " + std::to_string(ids.size()) +
                                                       " weight vertices but " +
                                                       std::to_string(values.size()) + " values");
            std::vector<float> dense(nv, 0.0f);
            for (std::size_t k = 0; k < ids.size(); ++k) {
                if (ids[k] < 0 || std::size_t(ids[k]) >= nv)
                    return makeError(Errc::BadWeights,
                                     "feature '" + feat.name + "': weight for vertex " +
                                         std::to_string(ids[k]) + " of " + std::to_string(nv));
                dense[std::size_t(ids[k])] = values[k];
            }
            mesh.vertexAttributes[feat.weightAttribute()] = std::move(dense);
            t.features.push_back(std::move(feat));
        }
    } catch (const nlohmann::json::exception& e) {
        return makeError(Errc::BadAnnotations, std::string("template.json: ") + e.what());
    }
    if (mesh.normals.size() != mesh.positions.size()) mesh.recomputeNormals();
    t.mesh = std::move(mesh);
    if (auto r = validateTemplate(t); !r) return r.error();
    return t;
}

}  // namespace headbooth::pipeline::model
