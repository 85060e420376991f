#pragma once
// `headbooth fixtures synth`: writes a synthetic ground-truth fixture directory in the format of
// docs/fixtures.md (the shared fixture contract): front/profile photographs with flash + ambient
// light, ambient-only frames, a recorded capture sequence per camera, the ground-truth mesh,
// texture, silhouettes, landmarks and cameras in fixture.json.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/synth/person.h"
#include "headbooth/pipeline/synth/render.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::synth {

struct FixtureOptions {
    std::uint64_t seed = 1;
    int width = 1600;  ///< both at least kMinImageSize
    int height = 1200;
    core::Projection camera = core::Projection::Orthographic;
    core::ProfileSide profileSide = core::ProfileSide::Left;
    bool bothProfiles = false;  ///< also render the other side (profile_alt)
    int jpegQuality = 0;        ///< 0: PNG images; 1..100: JPEG at that quality
    /// Profile views: a brighter, bluish panel hangs behind the back of the head, its edge
    /// over the back third of the head (a booth's side wall; real profile photos have one).
    bool profilePanel = false;
    /// Profile views: a saturated garment (hood, collar, shirt) under the head, joined to the
    /// neck and rising behind it (backdrop_collar.cpp).
    bool collar = false;
    /// Every camera pitched by this angle (degrees, −30..30): + = cameras above eye level
    /// looking down (a visitor shorter than the rig is set for), − = below looking up.
    double cameraPitchDeg = 0.0;
    bool force = false;  ///< allow a non-empty output directory (files are overwritten)
    /// Looks of real booth photographs that the plain fixture lacks (docs/fixtures.md):
    bool darkHair = false;      ///< near-black hair (albedo about 0.035)
    bool darkBackdrop = false;  ///< a dark navy curtain instead of the grey wall
    bool curtainFolds = false;  ///< vertical folds in the backdrop
    bool flashFalloff = false;  ///< the flash on the backdrop peaks off-centre and falls off fast
    double yawDeg = 0.0;        ///< head turned (+ = towards the subject's left), every camera
    int textureSize = 2048;
    int supersample = 2;
    int threads = 0;
};

inline constexpr int kMinImageSize = 256;

/// Checks sizes, quality and pitch; errors "BadSize", "BadQuality", "BadPitch".
Result<void> validate(const FixtureOptions& options);

/// The cameras of a fixture for a person mesh: front, profile and (with bothProfiles)
/// profile_alt. Orthographic: px/mm so that vertex–menton fills ~62 % of the image height;
/// pinhole: 1 m from the head with the focal length giving the same scale at the head centre.
/// Each camera gets a small seeded roll, offset and scale change, as a real rig would.
std::vector<core::View> fixtureViews(const TemplateSource& source, const core::Mesh& person,
                                     const FixtureOptions& options);

/// Ground-truth 2D landmarks of the 68 front points in `view` (the jaw line 0–16 resampled
/// along the projected jaw contour), pixel coordinates.
std::vector<Eigen::Vector2d> frontLandmarks(const TemplateSource& source, const core::Mesh& person,
                                            const core::View& view);

/// Recorded sequence per camera: frames 0..kFlashFrame−1 ambient, kFlashFrame with the flash,
/// then ambient again, every kFrameIntervalUs; exposures of kExposureUs.
inline constexpr int kFramesPerCamera = 5;
inline constexpr int kFlashFrame = 3;
inline constexpr int kFrameIntervalUs = 33333;  // 30 fps
inline constexpr int kExposureUs = 8000;

/// Everything a fixture is made of, before rendering: the person, its mesh and texture, the
/// cameras and the light of each exposure.
struct SceneView {
    core::View view;
    LightSetup flash;       ///< flash + ambient (the flash frame and still)
    LightSetup ambient;     ///< ambient only
    int clockOffsetUs = 0;  ///< start of this camera's frame 0 on the shared clock
};
struct Scene {
    FixtureOptions options;
    Person person;
    core::Mesh mesh;               ///< the person, head frame mm, with normals
    core::Image8 texture;          ///< albedo atlas
    std::vector<SceneView> views;  ///< front, profile[, profile_alt]
    Backdrop backdrop;
    SensorNoise noise;
    int flashTimeUs = 0;  ///< flash instant on the shared clock
};
Scene makeScene(const TemplateSource& source, const FixtureOptions& options);

/// The shading layers of one view plus the backdrop albedo, from which its frames are exposed.
struct RenderedView {
    RenderLayers layers;
    core::ImageF wall;
};
RenderedView renderView(const Scene& scene, std::size_t viewIndex);
/// FixtureOptions::profilePanel: brightens `wall` (a profile view's backdrop albedo) behind the
/// head, from the back third of the projected head to the image border (backdrop_panel.cpp).
void hangProfilePanel(core::ImageF& wall, const core::Mesh& mesh, const core::View& view,
                      core::ProfileSide side);
/// FixtureOptions::collar: paints a red garment into `wall` (a profile view's backdrop
/// albedo) from just under the chin down, behind the neck and past the throat
/// (backdrop_collar.cpp).
void dressCollar(core::ImageF& wall, const core::Mesh& mesh, const core::View& view,
                 core::ProfileSide side);
/// Frame `frame` of the view's recorded sequence (the flash frame is also the still
/// `<view>.png`; frame kFlashFrame − 1 is `<view>_ambient.png`).
core::Image8 exposeFrame(const Scene& scene, std::size_t viewIndex, const RenderedView& rendered,
                         int frame);

/// What writeFixture produced (also written to fixture.json).
struct FixtureSummary {
    std::string dir;
    std::vector<std::string> files;  ///< relative paths, in writing order
    nlohmann::json fixture;          ///< the content of fixture.json
};

/// Generates and writes the fixture into `dir` (created if missing). Errors: "BadSize",
/// "BadQuality", "OutputNotEmpty" (unless options.force), "WriteFailed", or an export error.
Result<FixtureSummary> writeFixture(const TemplateSource& source, const FixtureOptions& options,
                                    const std::string& dir);

}  // namespace headbooth::pipeline::synth
