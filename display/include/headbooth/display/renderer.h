#pragma once
// OpenGL ES 3.0 head renderer (docs/architecture.md §7, Kán §3.4): the turntable head with four
// shading modes, and the booth screens drawn with the same GL context.
//
// Frames: the head is seen through a pinhole core::View (OpenCV camera frame: x right, y down,
// z forward; head frame of docs/architecture.md §3), so a rendered frame and a CPU rasterisation
// (core/rasterizer.h) of headView() agree pixel for pixel. Lighting is computed in that camera
// frame: the lights stand still around the camera while the head turns.
// UVs: headbooth's convention (mesh.h, v up, image row 0 = v 1). Images are uploaded with their
// rows flipped so GL's t equals v, and the UV-space targets of `tsd` share that layout.
//
// Shading:
//   unlit     albedo only
//   phong     Phong model (ambient + diffuse + specular, key/fill/rim lights) with mesh normals
//   normalmap Phong with the tangent-space normal map (HeadModel::normalMap; when empty, derived
//             from the albedo as in Kán §3.3: grey as height, x/y differences × 0.01)
//   tsd       texture-space diffusion (Kán §3.4, GPU Gems 3 ch. 14): diffuse irradiance is
//             rendered into a UV-space target, blurred by separable Gaussians whose widths (mm on
//             the skin) differ per colour channel — red widest — blended per channel with the
//             sharp irradiance (TsdOptions::scatter), then multiplied by the albedo; specular is
//             added unblurred. The irradiance comes from a per-model UV-space atlas of head-frame
//             normals turned by the head rotation, so no triangles are drawn per atlas update.
//
// Threading: create and use on the thread whose EGL context is current (the surface's).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "headbooth/display/screens.h"
#include "headbooth/pipeline/core/head_model.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/result.h"

namespace headbooth::display {

enum class Shading { Unlit, Phong, Normalmap, Tsd };
const char* toString(Shading s);
/// "unlit" | "phong" | "normalmap" | "tsd"; error "BadOption" names the value.
Result<Shading> parseShading(std::string_view name);

/// Anti-aliasing of the head's edges.
///   msaa  multisampling (RendererOptions::msaaSamples, clamped to GL_MAX_SAMPLES)
///   fxaa  one post-process pass over the head's screen rectangle (FXAA, T. Lottes 2009/2011):
///         silhouette pixels are blended along the edge direction found from the luma
///         gradient; about a tenth of MSAA's cost on a software rasteriser
///   off   none
///   auto  fxaa when GL_RENDERER is a software rasteriser (llvmpipe, softpipe, SwiftShader),
///         where 4x MSAA roughly doubles every frame's fragment work; msaa on a GPU that has
///         it (msaaSamples >= 2 and GL_MAX_SAMPLES >= 2), otherwise fxaa
enum class Antialias { Auto, Msaa, Fxaa, Off };
const char* toString(Antialias a);
/// "auto" | "msaa" | "fxaa" | "off"; error "BadOption" names the value.
Result<Antialias> parseAntialias(std::string_view name);
/// True for renderer strings of CPU rasterisers ("llvmpipe (LLVM 15.0.6, 256 bits)", ...).
bool isSoftwareRenderer(std::string_view glRenderer);
/// What `requested` becomes on a driver: never Auto. Msaa needs msaaSamples >= 2 and
/// maxSamples >= 2; a request the driver cannot honour falls back to Fxaa.
Antialias resolveAntialias(Antialias requested, std::string_view glRenderer, int msaaSamples,
                           int maxSamples);

/// The turntable camera. It is framed once per viewport from what the model sweeps over a
/// whole turn (head, hair, neck and eyes; display/src/framing.h), not per angle: it stands
/// still while the head turns, and the whole model is inside the viewport at every angle. The
/// booth's result screen, `headbooth render` frames and contact sheets all use it.
struct TurntableOptions {
    double degreesPerSecond = 30.0;  ///< positive: the face turns towards the subject's left (+X)
    double startDegrees = 0.0;       ///< 0: facing the camera
    double tiltDegrees = 8.0;        ///< camera elevation above the head centre, looking down
    /// Closest camera distance from the head centre, mm: the camera stands at the distance at
    /// which the turning head spans `fill` of the viewport, or farther when this is larger
    /// (the head is then smaller). 0: always that distance.
    double distanceMm = 0.0;
    double fovYDegrees = 20.0;  ///< vertical field of view of the viewport
    /// Largest share of the viewport's height and of its width the turning head spans (the
    /// rest is an even margin on both sides); whichever of the two is tighter decides.
    double fill = 0.9;
};

struct TsdOptions {
    int atlasSize = 256;  ///< UV-space irradiance target, texels per side
    /// Gaussian standard deviation on the skin per channel (R, G, B), mm. Red scatters furthest
    /// (GPU Gems 3 ch. 14's skin profile: red ~ several mm, blue well under one).
    Eigen::Vector3f sigmaMm{4.0f, 2.0f, 1.2f};
    /// Per channel, the share of light that scatters (the Gaussian); the rest is the sharp,
    /// per-pixel irradiance. The diffusion profile is thus (1 − w)·δ + w·G(σ), a two-term
    /// version of GPU Gems 3's sum of Gaussians; red scatters most.
    Eigen::Vector3f scatter{0.85f, 0.55f, 0.4f};
    int taps = 6;  ///< taps each side of the centre per blur pass
    /// The blurred irradiance atlas is reused while the head has turned less than this since it
    /// was computed (0: recompute every frame). The lights are fixed to the camera, so the atlas
    /// only depends on the head's rotation; at the default turntable speed and 30 fps the head
    /// turns 1° per frame and the UV-space passes run every second frame, a lighting lag of 1°.
    float reuseDegrees = 1.5f;
};

struct RendererOptions {
    Shading shading = Shading::Tsd;
    Antialias antialias = Antialias::Auto;
    int msaaSamples = 4;  ///< when MSAA is used; clamped to GL_MAX_SAMPLES
    TurntableOptions turntable;
    TsdOptions tsd;
    Eigen::Vector3f background{0.08f, 0.09f, 0.11f};  ///< clear colour, sRGB 0..1
    std::string fontPath;                             ///< empty: DejaVuSans (fonts-dejavu-core)
    std::string boldFontPath;                         ///< empty: DejaVuSans-Bold
    bool mirrorPreview = true;  ///< idle/countdown preview shown like a mirror
    ScreenTexts texts;
};

/// Where a frame goes: a GL framebuffer (0 = window system) and its size.
struct RenderTarget {
    std::uint32_t framebuffer = 0;
    int width = 0;
    int height = 0;
};

class Renderer {
  public:
    /// Compiles every shader (the error carries the GL info log), loads the fonts.
    static Result<std::unique_ptr<Renderer>> create(const RendererOptions& options);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    /// Uploads a model (mesh with UVs, texture; normal map and eyes optional). Errors name the
    /// missing or malformed part ("BadModel").
    Result<void> setModel(const pipeline::core::HeadModel& model);
    void clearModel();
    bool hasModel() const;

    void setShading(Shading s);
    Shading shading() const;
    void setTexts(const ScreenTexts& texts);
    /// Latest front-camera frame for idle/countdown (RGB, row 0 top); empty clears it.
    void setPreview(const pipeline::core::Image8& frame);

    /// Turntable angle (degrees) at `seconds` after the model was shown.
    double angleAt(double seconds) const;
    /// The camera through which the head is drawn at `angleDegrees` in a width×height frame
    /// (renderHead's; the result screen's is that of the band between its texts). Requires a
    /// model.
    pipeline::core::View headView(int width, int height, double angleDegrees) const;

    /// Draws the head alone at the turntable angle. Error "ModelMissing" without one.
    Result<void> renderHead(const RenderTarget& target, double angleDegrees);
    /// Draws a booth screen; `seconds` drives animations (the result screen's turntable).
    Result<void> renderScreen(const RenderTarget& target, const Screen& screen, double seconds);

    /// Renderer description for logs and render.json
    /// ("llvmpipe ..., FXAA (auto), tsd 256² rgba8 + fp16").
    std::string describe() const;
    /// The anti-aliasing in use (Auto resolved) and its sample count (0 unless Msaa).
    Antialias antialias() const;
    int msaaSamples() const;

    struct Impl;

  private:
    explicit Renderer(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace headbooth::display
