#include "headbooth/pipeline/synth/template_source.h"

#include "headbooth/pipeline/model/head_template.h"

namespace headbooth::pipeline::synth {

Result<TemplateSource> builtinTemplateSource() {
    const model::HeadTemplate& t = model::builtinTemplate();
    TemplateSource s;
    s.mesh = t.mesh;
    if (s.mesh.uvs.size() != s.mesh.vertexCount())
        return makeError(Errc::BadTemplate, "built-in template: the mesh has no UV per vertex");
    if (s.mesh.normals.size() != s.mesh.vertexCount()) s.mesh.recomputeNormals();
    const auto n = static_cast<std::int32_t>(s.mesh.vertexCount());
    for (int i = 0; i < model::kFrontLandmarkCount; ++i) {
        const std::int32_t v = t.front[static_cast<std::size_t>(i)].vertex;
        if (v < 0 || v >= n)
            return makeError(Errc::MissingLandmark, "built-in template: front landmark " +
                                                        std::to_string(i) + " has no vertex");
        // Jaw points are the template's front-outline vertices; they move with the mesh, which
        // keeps them on the person's outline as long as the deformation is smooth.
        s.front[static_cast<std::size_t>(i)] = v;
    }
    if (const model::Contour* jaw = t.contour("jaw")) s.jawContour = jaw->vertices;
    for (const auto& [name, v] : t.profile) {
        if (v < 0 || v >= n)
            return makeError(Errc::MissingLandmark,
                             "built-in template: profile landmark '" + name + "' has no vertex");
        s.named[name] = v;
    }
    for (const char* need : {"vertex", "menton", "pronasale", "opisthocranion"})
        if (!s.named.count(need))
            return makeError(
                Errc::MissingLandmark,
                std::string("built-in template: profile landmark '") + need + "' is missing");
    for (const model::Feature& f : t.features) {
        const std::vector<float>* w = t.weights(f.name);
        if (w == nullptr || w->size() != s.mesh.vertexCount())
            return makeError(Errc::BadFeature, "built-in template: feature '" + f.name +
                                                   "' has no per-vertex weights");
        TemplateFeature tf;
        tf.name = f.name;
        tf.parent = f.parent;
        tf.weights = *w;
        tf.origin = f.centre;
        tf.axes = f.axes;
        s.features.push_back(std::move(tf));
    }
    return s;
}

}  // namespace headbooth::pipeline::synth
