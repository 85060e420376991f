#include "headbooth/pipeline/synth/person.h"

#include <algorithm>
#include <cmath>

#include "headbooth/pipeline/synth/random.h"

namespace headbooth::pipeline::synth {

const TemplateFeature* TemplateSource::feature(const std::string& name) const {
    for (const auto& f : features)
        if (f.name == name) return &f;
    return nullptr;
}

Eigen::Vector3f TemplateSource::namedPoint(const std::string& name) const {
    const auto it = named.find(name);
    return it == named.end() ? Eigen::Vector3f::Zero() : mesh.positions[it->second];
}

namespace {

Rgb lerp(const Rgb& a, const Rgb& b, float t) {
    return a + (b - a) * t;
}

// Piecewise-linear pick along a palette, t in [0, 1].
Rgb palette(const std::vector<Rgb>& colours, double t) {
    const double x = std::clamp(t, 0.0, 1.0) * static_cast<double>(colours.size() - 1);
    const auto i = std::min<std::size_t>(static_cast<std::size_t>(x), colours.size() - 2);
    return lerp(colours[i], colours[i + 1], static_cast<float>(x - static_cast<double>(i)));
}

Eigen::Vector3f v3(double x, double y, double z) {
    return {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)};
}

}  // namespace

Person samplePerson(std::uint64_t seed) {
    Person p;
    p.seed = seed;
    // Separate streams for shape and look, so adding a look parameter never changes the shapes.
    Rng shape(hash64(seed, 0x5EA9E));
    Rng look(hash64(seed, 0x100C));

    // Shape: relative scales with ~3–12 % spread (adult anthropometric variation, clamped to 2σ),
    // translations in mm in the head frame.
    auto s = [&](double sigma) { return shape.clampedNormal(1.0, sigma); };
    auto t = [&](double sigma) { return shape.clampedNormal(0.0, sigma); };
    p.deforms.push_back({"head", v3(s(0.045), s(0.04), s(0.04)), v3(0, 0, 0)});
    p.deforms.push_back({"forehead", v3(s(0.03), s(0.05), s(0.04)), v3(0, 0, 0)});
    const Eigen::Vector3f cheeks = v3(s(0.06), s(0.03), s(0.05));
    p.deforms.push_back({"left_cheek", cheeks, v3(0, 0, 0)});
    p.deforms.push_back({"right_cheek", cheeks, v3(0, 0, 0)});
    p.deforms.push_back({"jaw", v3(s(0.07), s(0.04), s(0.04)), v3(0, 0, 0)});
    p.deforms.push_back({"chin", v3(s(0.08), s(0.08), s(0.08)), v3(0, t(1.5), t(2.0))});
    p.deforms.push_back({"nose", v3(s(0.09), s(0.07), s(0.12)), v3(0, t(1.2), 0)});
    // Eye spacing: both eyes move apart or together by the same amount (mirror symmetric).
    const double eyeShift = t(1.1);
    const Eigen::Vector3f eyeScale = v3(s(0.04), s(0.05), 1.0);
    const double eyeLift = t(1.0);
    p.deforms.push_back({"left_eye", eyeScale, v3(eyeShift, eyeLift, 0)});
    p.deforms.push_back({"right_eye", eyeScale, v3(-eyeShift, eyeLift, 0)});
    const double browLift = t(1.5);
    const Eigen::Vector3f browScale = v3(s(0.04), 1.0, 1.0);
    p.deforms.push_back({"left_brow", browScale, v3(0, browLift, 0)});
    p.deforms.push_back({"right_brow", browScale, v3(0, browLift, 0)});
    p.deforms.push_back({"mouth", v3(s(0.07), s(0.08), s(0.05)), v3(0, t(1.5), 0)});
    const Eigen::Vector3f earScale = v3(s(0.05), s(0.09), s(0.06));
    p.deforms.push_back({"left_ear", earScale, v3(0, 0, 0)});
    p.deforms.push_back({"right_ear", earScale, v3(0, 0, 0)});

    Appearance& a = p.look;
    // Skin: a continuous range from light to dark, then a small per-channel jitter.
    const std::vector<Rgb> skins = {{0.90f, 0.74f, 0.64f},
                                    {0.84f, 0.64f, 0.52f},
                                    {0.76f, 0.58f, 0.44f},
                                    {0.66f, 0.48f, 0.35f},
                                    {0.54f, 0.37f, 0.27f}};
    a.skin = palette(skins, look.uniform());
    a.skin = a.skin.cwiseProduct(
        v3(look.uniform(0.97, 1.03), look.uniform(0.97, 1.03), look.uniform(0.96, 1.04)));
    a.lips = a.skin.cwiseProduct(
        v3(look.uniform(0.78, 0.9), look.uniform(0.52, 0.62), look.uniform(0.56, 0.66)));
    const std::vector<Rgb> hairs = {{0.05f, 0.045f, 0.04f}, {0.12f, 0.08f, 0.055f},
                                    {0.22f, 0.14f, 0.08f},  {0.36f, 0.2f, 0.1f},
                                    {0.55f, 0.42f, 0.26f},  {0.5f, 0.49f, 0.48f}};
    const int hairIndex = look.uniformInt(0, static_cast<int>(hairs.size()) - 1);
    a.hair =
        hairs[static_cast<std::size_t>(hairIndex)] * static_cast<float>(look.uniform(0.85, 1.1));
    // Brows are darker than light hair: HOG needs them, and so do real faces.
    a.brows = a.hair.cwiseMin(v3(0.2, 0.14, 0.1)) * static_cast<float>(look.uniform(0.7, 1.0));
    const std::vector<Rgb> irises = {{0.22f, 0.13f, 0.07f},
                                     {0.32f, 0.22f, 0.1f},
                                     {0.3f, 0.4f, 0.52f},
                                     {0.3f, 0.4f, 0.28f},
                                     {0.4f, 0.42f, 0.44f}};
    a.iris = irises[static_cast<std::size_t>(look.uniformInt(0, 4))];
    a.foreheadMm = static_cast<float>(look.clampedNormal(60, 6));
    a.napeMm = static_cast<float>(look.clampedNormal(38, 8));
    a.sideburnMm = static_cast<float>(look.clampedNormal(8, 6));
    a.browThicknessMm = static_cast<float>(look.clampedNormal(8.5, 1.2));
    a.blotchiness = static_cast<float>(look.uniform(0.03, 0.07));
    a.poreContrast = static_cast<float>(look.uniform(0.04, 0.07));
    a.cheekFlush = static_cast<float>(look.uniform(0.02, 0.08));
    a.freckles = look.uniform() < 0.25 ? static_cast<float>(look.uniform(0.2, 1.0)) : 0.0f;
    return p;
}

core::Mesh deformTemplate(const TemplateSource& source, const Person& person) {
    core::Mesh mesh = source.mesh;
    // Feature origins move with their ancestors' transforms (a nose origin follows the head
    // scale), so keep the current origin of every feature.
    std::map<std::string, Eigen::Vector3f> origin;
    for (const auto& f : source.features) origin[f.name] = f.origin;

    for (const FeatureDeform& d : person.deforms) {
        const TemplateFeature* f = source.feature(d.feature);
        if (f == nullptr || f->weights.size() != mesh.vertexCount()) continue;
        const Eigen::Vector3f o = origin[f->name];
        const Eigen::Matrix3f A = f->axes;
        const Eigen::Matrix3f M = A * d.scale.asDiagonal() * A.transpose();
        auto transform = [&](const Eigen::Vector3f& v) -> Eigen::Vector3f {
            return o + M * (v - o) + d.translate;
        };
        // Kán eq. (3): Vertex_i = oldVertex_i + p · (newVertex_i − oldVertex_i), p = weight.
        for (std::size_t i = 0; i < mesh.vertexCount(); ++i) {
            const float w = f->weights[i];
            if (w <= 0.0f) continue;
            const Eigen::Vector3f v = mesh.positions[i];
            mesh.positions[i] = v + w * (transform(v) - v);
        }
        // Descendants (features whose parent chain reaches this one) carry their origins along.
        for (const auto& g : source.features) {
            std::string up = g.parent;
            while (!up.empty() && up != f->name) {
                const TemplateFeature* pf = source.feature(up);
                up = pf ? pf->parent : std::string();
            }
            if (!up.empty()) origin[g.name] = transform(origin[g.name]);
        }
    }
    // Seam duplicates must stay welded: give every duplicate its canonical vertex's position.
    const auto welded = source.mesh.weldedIds();
    for (std::size_t i = 0; i < welded.size(); ++i)
        mesh.positions[i] = mesh.positions[static_cast<std::size_t>(welded[i])];
    mesh.recomputeNormals();
    return mesh;
}

}  // namespace headbooth::pipeline::synth
