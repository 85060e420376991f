#pragma once
// The renderer's implementation, shared by its parts (internal header). Renderer::Impl holds the
// GL state; its parts are:
//   renderer.cpp          set-up (programs, fonts) and the public Renderer API
//   renderer_enums.cpp    the shading and anti-aliasing names, resolveAntialias
//   renderer_mesh.cpp     mesh upload, the normal map from the albedo, mm per UV unit
//   renderer_frame.cpp    frame targets (MSAA, direct) and FXAA
//   renderer_tsd.cpp      the texture-space diffusion passes
//   renderer_head.cpp     lights, projection, the turntable view and drawing the head
//   framing.cpp           where the turntable camera stands (no GL; framing.h)
//   renderer_2d.cpp       2D quads, images and text
//   renderer_screens.cpp  the booth screens
// Its sources use the names below unqualified, as this header does.

#include <memory>
#include <string>
#include <vector>

#include <GLES3/gl3.h>
#include <Eigen/Core>

#include "framing.h"
#include "gl_util.h"
#include "headbooth/display/renderer.h"
#include "text.h"

namespace headbooth::display {

using pipeline::core::HeadModel;
using pipeline::core::Image8;
using pipeline::core::Mesh;
using pipeline::core::View;
using namespace detail;

namespace detail {

constexpr double kPi = 3.14159265358979323846;
/// tsd irradiance is stored × 0.5 in its RGBA8 targets (the three lights and ambient sum to
/// < 2), the blurred result as sqrt(0.5 E), which keeps shadows precise should it be RGBA8 too.
constexpr float kIrradianceScale = 0.5f;

struct GpuMesh {
    GlVertexArray vao;
    GlBuffer vbo, ibo;
    GLsizei indexCount = 0;
};

/// The mesh in GL buffers with tangents (renderer_mesh.cpp).
Result<GpuMesh> uploadMesh(const Mesh& input, const std::string& what);

/// Tangent-space normal map from the albedo (renderer_mesh.cpp).
Image8 normalMapFromAlbedo(const Image8& albedo);

/// Mean millimetres per UV unit along u and along v (renderer_mesh.cpp).
Eigen::Vector2f mmPerUv(const Mesh& mesh);

struct Uniforms {
    GLint model = -1, proj = -1, albedo = -1, normalMap = -1, irradiance = -1, irrScale = -1;
    GLint scatter = -1;
    GLint lightDir = -1, lightColor = -1, ambient = -1, specular = -1;
};

struct Program {
    GlProgram program;
    Uniforms u;
};

/// A texture and the framebuffer that draws into it.
struct Target {
    GlFramebuffer fbo;
    GlTexture tex;
};

/// A UV-space blur program: one axis of the separable Gaussian.
struct BlurProgram {
    GlProgram program;
    GLint step = -1, weights = -1, src = -1, den = -1;
};

/// A horizontal band of the frame, in GL window rows (origin at the bottom).
struct Band {
    int y = 0;
    int height = 0;  ///< 0: the whole frame
};

}  // namespace detail

struct Renderer::Impl {
    RendererOptions options;
    Antialias aa = Antialias::Off;  ///< resolved: Msaa, Fxaa or Off
    int samples = 0;                ///< MSAA samples, 0 unless aa == Msaa
    bool floatTargets = false;
    std::string glRenderer;

    Program unlit, phong, normalmap, tsdNormals, tsdComposite;
    Program tsdIrradiance;  ///< full-screen; `u.model` is the uRotation mat3
    BlurProgram blur, blurAlpha, blurDivide;
    GlProgram sprite, fxaa;
    GLint fxaaFrame = -1, fxaaTexel = -1;
    GLint spriteViewport = -1, spriteColor = -1, spriteMode = -1;
    GlVertexArray emptyVao, spriteVao;
    GlBuffer spriteVbo;

    std::unique_ptr<Font> font, bold;

    // Model.
    bool hasModel = false;
    GpuMesh head;
    std::vector<GpuMesh> eyes;
    std::vector<GlTexture> eyeTextures;
    GlTexture albedo, normalMap, white, flatNormal;
    pipeline::core::Bounds3 bounds;
    /// Head and eye vertices (head frame, mm): projected per FXAA frame for the filter's
    /// screen rectangle (≈ 0.2 ms for 30 k vertices; the box's projection is ≈ 1.5× larger).
    std::vector<Eigen::Vector3f> outline;
    /// What the model sweeps over a whole turn (framing.h), and the framing last computed from
    /// it (per viewport size; reset by setModel).
    TurningEnvelope envelope;
    mutable Framing framing;
    Eigen::Vector2f mmPerUnit{1, 1};

    // Frame targets: multisampled colour + depth, resized on demand.
    GlFramebuffer msFbo;
    GlRenderbuffer msColour, msDepth;
    int msWidth = 0, msHeight = 0;
    /// Framebuffer the current frame is drawn into: msFbo, or the target itself when there is
    /// no multisampling and the target has a depth buffer (saves the full-frame copy, ≈ 2 ms of
    /// CPU per 1280×720 frame on llvmpipe).
    GLuint frameFbo = 0;
    // FXAA: the head is drawn into this single-sampled RGBA8 texture (+ depth), then filtered
    // into the target over the head's screen rectangle.
    GlFramebuffer aaFbo;
    GlTexture aaColour;
    GlRenderbuffer aaDepth;
    int aaWidth = 0, aaHeight = 0;
    // tsd targets, all tsdSize²: per model the head-frame normals (alpha = coverage) and the
    // blurred coverage (the normalised convolution's denominator); per rotation the irradiance,
    // the first blur axis and the blurred irradiance.
    Target normals, den, irr, blurA, blurred;
    int tsdSize = 0;
    bool tsdModelValid = false;   ///< `normals` and `den` belong to the current model
    bool tsdValid = false;        ///< `blurred` holds the atlas for `tsdRotation`
    Eigen::Matrix3f tsdRotation;  ///< head-to-camera rotation the atlas was lit with

    GlTexture preview;
    int previewW = 0, previewH = 0;

    Result<void> init();
    void setLights(const Uniforms& u) const;
    void ensureFrameTarget(int w, int h);
    Result<void> ensureFxaaTarget(int w, int h);
    /// FXAA from aaColour into the target: the target cleared to the background, the filter run
    /// inside `rect` (GL window coordinates x0, y0, x1, y1) only, where the head is.
    void fxaaResolve(const RenderTarget& t, const Eigen::Vector4i& rect);
    Result<void> ensureTsdTargets();
    void drawModel(const Program& p, const Eigen::Matrix4f& model, const Eigen::Matrix4f& proj,
                   bool eyesToo);
    /// The turntable camera for a w×h viewport: the framing of the whole turning model
    /// (framing.h), cached per viewport size, with the head turned by `angle` degrees.
    View headView(int w, int h, double angle) const;
    /// tsd passes (if needed), then binds + clears the w×h frame target and draws the head into
    /// `band` (GL viewport, origin bottom left; the whole frame when empty).
    Result<void> drawHead(const RenderTarget& t, double angle, const Band& band = {});
    /// UV-space irradiance + blur, skipped while the cached atlas is close enough (reuseDegrees).
    void tsdPasses(const Eigen::Matrix4f& model);
    /// Once per model and atlas size: the normal atlas and the blurred coverage.
    void tsdModelPasses();
    /// Per channel Gaussian weights for |i| = 0..taps and the tap spacing in mm (tsdPasses).
    float blurWeights(float* weights) const;
    void blurAxis(const BlurProgram& p, const Target& dst, GLuint src, bool alongU,
                  const float* weights, float stepMm) const;
    /// Binds + clears the frame target. `head`: a head will be drawn (FXAA draws it offscreen;
    /// 2D-only screens go straight into the target).
    Result<void> beginFrame(const RenderTarget& t, bool head);
    Result<void> endFrame(const RenderTarget& t);

    // 2D
    void quad(float x0, float y0, float x1, float y1, float u0 = 0, float v0 = 0, float u1 = 1,
              float v1 = 1);
    void rect(int w, int h, float x0, float y0, float x1, float y1, const Eigen::Vector4f& c);
    void image(int w, int h, GLuint tex, float x0, float y0, float x1, float y1, bool mirror,
               float dim);
    void text(int w, int h, Font& f, const std::string& s, int px, float cx, float baseline,
              const Eigen::Vector4f& c);
    float textBlock(int w, int h, Font& f, const std::string& s, int px, float top, float maxW,
                    const Eigen::Vector4f& c);
};

}  // namespace headbooth::display
