#pragma once
// The generic head template (docs/architecture.md §4; Lempitsky et al. §2.2, Kán §3 "parameterized
// model"): the mesh every capture deforms, with the annotations that travel with it.
//
// Frame (docs/architecture.md §3, core/mesh.h): millimetres, +Y up, +Z out of the face, +X towards
// the subject's left. The built-in template puts the origin on the Y axis of the UV cylinder: y = 0
// at the pupils, z = 0 roughly at the tragi, x = 0 the mid-sagittal plane.
//
// Annotations:
//  - `front`: the 68 iBUG/dlib landmark meanings, each bound to a vertex. Indices 0–16 (jaw line)
//    are flagged `contour`: dlib places them on the visible face outline, which moves over the
//    surface with pose, so their vertex is only the outline point of the template seen from the
//    front; fitters should slide them along the `jaw` contour.
//  - `profile`: named points (docs/architecture.md §12.4): vertex, glabella, nasion, pronasale,
//    subnasale, labrale_superius, stomion, labrale_inferius, pogonion, menton, opisthocranion,
//    tragus_left, tragus_right.
//  - `contours`: ordered vertex loops/polylines (front silhouette, profile silhouette,
//    mid-sagittal profile line, jaw, eye and lip outlines).
//  - `features`: Kán's hierarchical feature tree (head → eyes, brows, nose, mouth, chin, jaw,
//    ears, forehead, cheeks → parts). Each feature has a local frame (origin at the feature
//    centre, axes of the head frame as in Kán §3.3) and per-vertex weights in [0, 1] stored in
//    mesh.vertexAttributes["weight.<name>"].

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::model {

inline constexpr int kFrontLandmarkCount = 68;

/// The profile / named landmark names, in the order of docs/architecture.md §12.4.
const std::vector<std::string>& profileLandmarkNames();
/// Short meaning of iBUG-68 landmark `index` (e.g. "right eye, outer corner"); sides are the
/// subject's.
std::string frontLandmarkMeaning(int index);

struct FrontLandmark {
    std::int32_t vertex = -1;
    bool contour = false;  ///< jaw line 0–16: an outline point, not a fixed vertex
};

struct Contour {
    std::string name;
    std::vector<std::int32_t> vertices;  ///< ordered
    bool closed = false;                 ///< loop (last connects to first) or open polyline
};

struct Feature {
    std::string name;                                    ///< e.g. "nose", "nose.tip", "left_eye"
    std::string parent;                                  ///< empty for the root "head"
    Eigen::Vector3f centre{0, 0, 0};                     ///< local frame origin, head frame mm
    Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();  ///< columns: local x, y, z
    Eigen::Vector3f extent{0, 0, 0};     ///< half-size of the region at full weight, along axes, mm
    std::vector<std::string> landmarks;  ///< names ("36", "pronasale") belonging to the feature
    std::string weightAttribute() const { return "weight." + name; }
};

struct HeadTemplate {
    core::Mesh mesh;  ///< with normals, UVs and one "weight.<feature>" attribute per feature
    std::array<FrontLandmark, kFrontLandmarkCount> front{};
    std::vector<std::pair<std::string, std::int32_t>> profile;  ///< name → vertex
    std::vector<Contour> contours;
    std::vector<Feature> features;  ///< parents before children; features[0] is "head"

    /// Vertex of a landmark by name: "0".."67" or a profile name; -1 when absent.
    std::int32_t landmarkVertex(std::string_view name) const;
    const Contour* contour(std::string_view name) const;
    const Feature* feature(std::string_view name) const;
    /// Per-vertex weights of a feature (empty span-like vector pointer when unknown).
    const std::vector<float>* weights(std::string_view feature) const;
};

/// Shape parameters of the generated head. Defaults are adult mean proportions.
struct TemplateParams {
    int columns = 200;         ///< vertices around (u), even
    int rows = 136;            ///< rings from neck cut to the ring below the crown pole
    int neckRows = 14;         ///< of `rows`, the rings spent on the submental region and neck
    float neckCutY = -185.0f;  ///< y of the flat neck cut, mm
    int threads = 0;           ///< 0: hardware concurrency
};

/// Generates the template (about 0.5 s on one core). Prefer builtinTemplate().
HeadTemplate generateTemplate(const TemplateParams& params = {});

/// The built-in template, generated once per process (thread-safe).
const HeadTemplate& builtinTemplate();

/// Checks a template: mesh structure and finite values (core::Mesh::validate), UVs present,
/// inside [0, 1] and non-overlapping (rasterised at `uvCheckSize`²), edge-manifold with
/// consistent winding after welding seam duplicates, all 68 front and all profile landmarks
/// present and in range, contour and feature vertex indices in range, feature weights in
/// [0, 1]. The error code is one of NoUvs, UvOutOfRange, OverlappingUvs, NonManifold,
/// MissingLandmark, BadContour, BadFeature, BadWeights (or Mesh::validate's codes), and the
/// message names the offending element.
Result<void> validateTemplate(const HeadTemplate& tmpl, int uvCheckSize = 1024);

/// template.json: {"format": "headbooth-template/1", "units": "mm", "vertex_count": N,
/// "landmarks": {"front": [...68], "profile": {...}}, "contours": [...], "features": [...]} —
/// docs/template.md gives the full form. Weights are stored sparsely per feature.
nlohmann::json annotationsToJson(const HeadTemplate& tmpl);
/// Binds annotations to a mesh (which must already carry UVs). Validates the result.
Result<HeadTemplate> templateFromJson(core::Mesh mesh, const nlohmann::json& annotations);

/// Loads a user-supplied template: the mesh (with UVs) from a glTF binary read by
/// pipeline/export's readGlb, the annotations from a template.json. Errors: readGlb's codes
/// (NotFound, CorruptGlb, ...), "NotFound"/"BadAnnotations" for the JSON file, then
/// templateFromJson's and validateTemplate's codes.
Result<HeadTemplate> loadTemplate(const std::string& glbPath, const std::string& jsonPath);

/// The template named by the config key `pipeline.template` (config::PipelineConfig::
/// templatePath): empty → builtinTemplate(); a directory → DIR/template.glb + DIR/template.json;
/// a .glb/.gltf file → that file + the .json of the same stem. The error (loadTemplate's, or
/// "Unsupported" for other mesh formats) is prefixed with "pipeline.template".
Result<std::shared_ptr<const HeadTemplate>> selectTemplate(const std::string& configuredPath);

/// Writes `dir`/template.glb (mesh + UVs, via pipeline/export's writeGlb) and `dir`/template.json
/// (annotationsToJson). Creates `dir` if needed.
Result<void> exportTemplate(const HeadTemplate& tmpl, const std::string& dir);

}  // namespace headbooth::pipeline::model
