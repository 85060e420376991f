#pragma once
// A synthetic ground-truth person: the generic head template deformed through its hierarchical
// feature tree (Kán §3.3, eq. (3)) by seeded random but plausible amounts, plus the colours
// and hair layout the texture painter uses. Everything is drawn from synth::Rng, so a seed always
// gives the same person.
//
// Frame: the head frame of docs/architecture.md §3 (right-handed, mm, +Y up, +Z out of the face, +X
// towards the subject's left).

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "headbooth/pipeline/core/mesh.h"

namespace headbooth::pipeline::synth {

/// What the generator needs from a head template, independent of how the template module stores
/// it (synth/template_source.h builds one from the built-in model::HeadTemplate).
struct TemplateFeature {
    std::string name;
    std::string parent;          ///< empty for the root
    std::vector<float> weights;  ///< per vertex, in [0, 1]
    Eigen::Vector3f origin{0, 0, 0};
    Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();  ///< columns: local x, y, z (head frame)
};

struct TemplateSource {
    core::Mesh mesh;  ///< neutral template, UVs per docs/architecture.md §3
    /// Vertex index of each dlib/iBUG-68 point; -1 for the jaw line 0–16 when it is a contour.
    std::array<std::int32_t, 68> front{};
    /// Jaw contour: vertex indices ordered from the subject's right (front image left) via the
    /// chin to the subject's left.
    std::vector<std::int32_t> jawContour;
    /// Named profile points (vertex, glabella, ..., tragus_left, tragus_right) → vertex index.
    std::map<std::string, std::int32_t> named;
    /// Features, parents before children.
    std::vector<TemplateFeature> features;

    const TemplateFeature* feature(const std::string& name) const;
    Eigen::Vector3f namedPoint(const std::string& name) const;
};

/// One feature's local transform: scale about the feature origin in its local frame, then a
/// translation in the local frame (mm). Applied as Kán eq. (3): v ← lerp(v, T(v), weight).
struct FeatureDeform {
    std::string feature;
    Eigen::Vector3f scale{1, 1, 1};
    Eigen::Vector3f translate{0, 0, 0};
};

/// Linear albedo colours in [0, 1] (pixel value = 255 · albedo · light).
using Rgb = Eigen::Vector3f;

struct Appearance {
    Rgb skin{0.8f, 0.6f, 0.5f};
    Rgb lips{0.7f, 0.4f, 0.4f};
    Rgb hair{0.15f, 0.1f, 0.07f};
    Rgb brows{0.12f, 0.08f, 0.06f};
    Rgb iris{0.3f, 0.2f, 0.1f};
    float foreheadMm = 62;       ///< hairline height above the brow line at the face centre
    float napeMm = 40;           ///< hair ends this far below the tragus at the back
    float sideburnMm = 10;       ///< sideburn lower end above (+) / below (−) the tragus
    float browThicknessMm = 8;   ///< at the inner end
    float blotchiness = 0.05f;   ///< amplitude of low-frequency skin variation
    float poreContrast = 0.05f;  ///< amplitude of the fine (texel-scale) detail
    float cheekFlush = 0.05f;
    float freckles = 0.0f;  ///< density of freckles (0 = none)
};

struct Person {
    std::uint64_t seed = 0;
    std::vector<FeatureDeform> deforms;  ///< in feature-tree order
    Appearance look;
};

/// Draws a person for `seed`. Feature names not present in the template are skipped at
/// deformation time, so the person stays valid for a user-supplied template.
Person samplePerson(std::uint64_t seed);

/// The template mesh deformed into the person (positions changed, normals recomputed; UVs,
/// triangles and attributes unchanged).
core::Mesh deformTemplate(const TemplateSource& source, const Person& person);

}  // namespace headbooth::pipeline::synth
