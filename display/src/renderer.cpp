#include "headbooth/display/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <EGL/egl.h>
#include <GLES3/gl3.h>

#include "gl_util.h"
#include "shaders.h"
#include "text.h"

namespace headbooth::display {

using pipeline::core::HeadModel;
using pipeline::core::Image8;
using pipeline::core::Mesh;
using pipeline::core::View;
using namespace detail;

const char* toString(Shading s) {
    switch (s) {
        case Shading::Unlit:
            return "unlit";
        case Shading::Phong:
            return "phong";
        case Shading::Normalmap:
            return "normalmap";
        case Shading::Tsd:
            return "tsd";
    }
    return "?";
}

Result<Shading> parseShading(std::string_view name) {
    for (Shading s : {Shading::Unlit, Shading::Phong, Shading::Normalmap, Shading::Tsd})
        if (name == toString(s)) return s;
    return makeError(Errc::BadOption, "unknown shading '" + std::string(name) +
                                          "' (expected unlit, phong, normalmap or tsd)");
}

const char* toString(Antialias a) {
    switch (a) {
        case Antialias::Auto:
            return "auto";
        case Antialias::Msaa:
            return "msaa";
        case Antialias::Fxaa:
            return "fxaa";
        case Antialias::Off:
            return "off";
    }
    return "?";
}

Result<Antialias> parseAntialias(std::string_view name) {
    for (Antialias a : {Antialias::Auto, Antialias::Msaa, Antialias::Fxaa, Antialias::Off})
        if (name == toString(a)) return a;
    return makeError(Errc::BadOption, "unknown anti-aliasing '" + std::string(name) +
                                          "' (expected auto, msaa, fxaa or off)");
}

bool isSoftwareRenderer(std::string_view r) {
    for (std::string_view name : {"llvmpipe", "softpipe", "SwiftShader", "swrast",
                                  "Software Rasterizer", "Microsoft Basic Render"})
        if (r.find(name) != std::string_view::npos) return true;
    return false;
}

Antialias resolveAntialias(Antialias requested, std::string_view glRenderer, int msaaSamples,
                           int maxSamples) {
    const bool msaaPossible = msaaSamples >= 2 && maxSamples >= 2;
    switch (requested) {
        case Antialias::Auto:
            return !isSoftwareRenderer(glRenderer) && msaaPossible ? Antialias::Msaa
                                                                   : Antialias::Fxaa;
        case Antialias::Msaa:
            return msaaPossible ? Antialias::Msaa : Antialias::Fxaa;
        case Antialias::Fxaa:
        case Antialias::Off:
            return requested;
    }
    return Antialias::Off;
}

const char* toString(ScreenKind k) {
    switch (k) {
        case ScreenKind::Idle:
            return "idle";
        case ScreenKind::Countdown:
            return "countdown";
        case ScreenKind::Capturing:
            return "capturing";
        case ScreenKind::Processing:
            return "processing";
        case ScreenKind::Result:
            return "result";
        case ScreenKind::Error:
            return "error";
    }
    return "?";
}

namespace {

constexpr double kPi = 3.14159265358979323846;
/// tsd irradiance is stored × 0.5 in its RGBA8 targets (the three lights and ambient sum to
/// < 2), the blurred result as sqrt(0.5 E), which keeps shadows precise should it be RGBA8 too.
constexpr float kIrradianceScale = 0.5f;

/// Tangent-space normal map from the albedo, seed 2 §3.3: grey (0..255) as height, x and y
/// differences with the next texel scaled by 0.01, normal = normalize(-dh/du, -dh/dv, 1),
/// stored as RGB = n * 0.5 + 0.5. Rows go down in the image, so +v is the previous row.
Image8 normalMapFromAlbedo(const Image8& albedo) {
    const int w = albedo.width, h = albedo.height;
    std::vector<float> grey(static_cast<std::size_t>(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const auto* p = &albedo.at(x, y);
            grey[std::size_t(y) * w + x] =
                albedo.channels >= 3 ? 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2] : p[0];
        }
    Image8 out(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float c = grey[std::size_t(y) * w + x];
            const float du = (grey[std::size_t(y) * w + std::min(x + 1, w - 1)] - c) * 0.01f;
            const float dv = (grey[std::size_t(std::max(y - 1, 0)) * w + x] - c) * 0.01f;
            Eigen::Vector3f n(-du, -dv, 1.0f);
            n.normalize();
            for (int k = 0; k < 3; ++k)
                out.at(x, y, k) =
                    static_cast<std::uint8_t>(std::lround((n[k] * 0.5f + 0.5f) * 255));
        }
    return out;
}

struct GpuMesh {
    GlVertexArray vao;
    GlBuffer vbo, ibo;
    GLsizei indexCount = 0;
};

/// Interleaved position, normal, uv, tangent (xyz + handedness); tangents from the UV layout
/// (dP/du accumulated per vertex, Gram–Schmidt against the normal).
Result<GpuMesh> uploadMesh(const Mesh& input, const std::string& what) {
    if (auto r = input.validate(); !r)
        return makeError(Errc::BadModel, what + ": " + r.error().message);
    if (input.uvs.size() != input.vertexCount())
        return makeError(Errc::BadModel,
                         what + " has no UVs (the renderer needs a texture layout)");
    Mesh mesh = input;
    if (mesh.normals.size() != mesh.vertexCount()) mesh.recomputeNormals();
    const std::size_t n = mesh.vertexCount();
    std::vector<Eigen::Vector3f> tan(n, Eigen::Vector3f::Zero()), bit(n, Eigen::Vector3f::Zero());
    for (const auto& t : mesh.triangles) {
        const Eigen::Vector3f e1 = mesh.positions[t[1]] - mesh.positions[t[0]];
        const Eigen::Vector3f e2 = mesh.positions[t[2]] - mesh.positions[t[0]];
        const Eigen::Vector2f d1 = mesh.uvs[t[1]] - mesh.uvs[t[0]];
        const Eigen::Vector2f d2 = mesh.uvs[t[2]] - mesh.uvs[t[0]];
        const float det = d1.x() * d2.y() - d2.x() * d1.y();
        if (std::abs(det) < 1e-12f) continue;
        const Eigen::Vector3f dPdu = (e1 * d2.y() - e2 * d1.y()) / det;
        const Eigen::Vector3f dPdv = (e2 * d1.x() - e1 * d2.x()) / det;
        for (int k = 0; k < 3; ++k) {
            tan[t[k]] += dPdu;
            bit[t[k]] += dPdv;
        }
    }
    std::vector<float> v;
    v.reserve(n * 12);
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3f& nn = mesh.normals[i];
        Eigen::Vector3f t = tan[i] - nn * nn.dot(tan[i]);
        if (t.squaredNorm() < 1e-20f) t = nn.unitOrthogonal();
        t.normalize();
        const float w = nn.cross(t).dot(bit[i]) < 0 ? -1.0f : 1.0f;
        const float a[12] = {mesh.positions[i].x(),
                             mesh.positions[i].y(),
                             mesh.positions[i].z(),
                             nn.x(),
                             nn.y(),
                             nn.z(),
                             mesh.uvs[i].x(),
                             mesh.uvs[i].y(),
                             t.x(),
                             t.y(),
                             t.z(),
                             w};
        v.insert(v.end(), a, a + 12);
    }
    std::vector<std::uint32_t> idx;
    idx.reserve(mesh.triangleCount() * 3);
    for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) idx.push_back(static_cast<std::uint32_t>(t[k]));
    GpuMesh g;
    g.vao = genVertexArray();
    g.vbo = genBuffer();
    g.ibo = genBuffer();
    glBindVertexArray(g.vao.get());
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo.get());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo.get());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(idx.size() * 4), idx.data(), GL_STATIC_DRAW);
    const GLsizei stride = 12 * sizeof(float);
    const int sizes[4] = {3, 3, 2, 4}, offsets[4] = {0, 3, 6, 8};
    for (GLuint a = 0; a < 4; ++a) {
        glEnableVertexAttribArray(a);
        glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, stride,
                              reinterpret_cast<const void*>(std::uintptr_t(offsets[a] * 4)));
    }
    glBindVertexArray(0);
    g.indexCount = GLsizei(idx.size());
    return g;
}

/// Mean millimetres per UV unit along u and along v (UV-area weighted |dP/du|, |dP/dv|), used
/// to turn the tsd blur widths from mm on the skin into UV offsets (a global stretch factor in
/// the spirit of GPU Gems 3 ch. 14's stretch map).
Eigen::Vector2f mmPerUv(const Mesh& mesh) {
    double su = 0, sv = 0, wsum = 0;
    for (const auto& t : mesh.triangles) {
        const Eigen::Vector3f e1 = mesh.positions[t[1]] - mesh.positions[t[0]];
        const Eigen::Vector3f e2 = mesh.positions[t[2]] - mesh.positions[t[0]];
        const Eigen::Vector2f d1 = mesh.uvs[t[1]] - mesh.uvs[t[0]];
        const Eigen::Vector2f d2 = mesh.uvs[t[2]] - mesh.uvs[t[0]];
        const float det = d1.x() * d2.y() - d2.x() * d1.y();
        if (std::abs(det) < 1e-12f) continue;
        const double area = std::abs(det) * 0.5;
        su += area * ((e1 * d2.y() - e2 * d1.y()) / det).norm();
        sv += area * ((e2 * d1.x() - e1 * d2.x()) / det).norm();
        wsum += area;
    }
    if (wsum <= 0) return {1, 1};
    return {float(su / wsum), float(sv / wsum)};
}

struct Uniforms {
    GLint model = -1, proj = -1, albedo = -1, normalMap = -1, irradiance = -1, irrScale = -1;
    GLint scatter = -1;
    GLint lightDir = -1, lightColor = -1, ambient = -1, specular = -1;
};

struct Program {
    GlProgram program;
    Uniforms u;
};

Result<Program> meshProgram(const std::string& name, const std::string& defines) {
    const std::string vs = std::string(shaders::kVersion) + defines + shaders::kMeshVs;
    const std::string fs = std::string(shaders::kVersion) + defines + shaders::kMeshFsHead +
                           shaders::kLighting + shaders::kNormal + shaders::kMeshFsMain;
    auto p = buildProgram(name, vs.c_str(), fs.c_str());
    if (!p) return p.error();
    Program out;
    out.program = std::move(*p);
    const GLuint id = out.program.get();
    auto& u = out.u;
    u.model = glGetUniformLocation(id, "uModel");
    u.proj = glGetUniformLocation(id, "uProj");
    u.albedo = glGetUniformLocation(id, "uAlbedo");
    u.normalMap = glGetUniformLocation(id, "uNormalMap");
    u.irradiance = glGetUniformLocation(id, "uIrradiance");
    u.irrScale = glGetUniformLocation(id, "uIrradianceScale");
    u.scatter = glGetUniformLocation(id, "uScatter");
    u.lightDir = glGetUniformLocation(id, "uLightDir");
    u.lightColor = glGetUniformLocation(id, "uLightColor");
    u.ambient = glGetUniformLocation(id, "uAmbient");
    u.specular = glGetUniformLocation(id, "uSpecular");
    return out;
}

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

}  // namespace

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
    double radiusXZ = 0;  ///< max horizontal distance from the turntable axis, mm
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

Result<void> Renderer::Impl::init() {
    const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    glRenderer = r ? r : "";
    const char* ext = reinterpret_cast<const char*>(glGetString(GL_EXTENSIONS));
    const std::string exts = ext ? ext : "";
    floatTargets = exts.find("GL_EXT_color_buffer_float") != std::string::npos ||
                   exts.find("GL_EXT_color_buffer_half_float") != std::string::npos;
    GLint maxSamples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
    aa = resolveAntialias(options.antialias, glRenderer, options.msaaSamples, int(maxSamples));
    samples = aa == Antialias::Msaa ? std::min(options.msaaSamples, int(maxSamples)) : 0;

    struct Variant {
        Program* out;
        const char* name;
        const char* defines;
    };
    const Variant variants[] = {
        {&unlit, "unlit", "#define UNLIT\n"},
        {&phong, "phong", ""},
        {&normalmap, "normalmap", "#define NORMAL_MAP\n"},
        {&tsdNormals, "tsd-normals",
         floatTargets ? "#define UV_SPACE\n#define NORMAL_ATLAS\n#define NORMAL_MAP\n"
                      : "#define UV_SPACE\n#define NORMAL_ATLAS\n#define NORMAL_MAP\n"
                        "#define PACKED\n"},
        {&tsdComposite, "tsd-composite", "#define TSD_COMPOSITE\n#define NORMAL_MAP\n"},
    };
    for (const auto& v : variants) {
        auto p = meshProgram(v.name, v.defines);
        if (!p) return p.error();
        *v.out = std::move(*p);
    }
    const std::string fsVs = std::string(shaders::kVersion) + shaders::kFullscreenVs;
    const std::string taps =
        "#define TAPS " + std::to_string(std::clamp(options.tsd.taps, 1, 16)) + "\n";
    const std::string irrFs = std::string(shaders::kVersion) +
                              (floatTargets ? "" : "#define PACKED\n") + shaders::kLighting +
                              shaders::kIrradianceFs;
    auto pi = buildProgram("tsd-irradiance", fsVs.c_str(), irrFs.c_str());
    if (!pi) return pi.error();
    tsdIrradiance.program = std::move(*pi);
    {
        const GLuint id = tsdIrradiance.program.get();
        auto& u = tsdIrradiance.u;
        u.model = glGetUniformLocation(id, "uRotation");
        u.normalMap = glGetUniformLocation(id, "uNormals");
        u.irrScale = glGetUniformLocation(id, "uIrradianceScale");
        u.lightDir = glGetUniformLocation(id, "uLightDir");
        u.lightColor = glGetUniformLocation(id, "uLightColor");
        u.ambient = glGetUniformLocation(id, "uAmbient");
    }
    const struct {
        BlurProgram* out;
        const char* name;
        const char* defines;
    } blurs[] = {{&blur, "tsd-blur", ""},
                 {&blurAlpha, "tsd-blur-coverage", "#define FROM_ALPHA\n"},
                 {&blurDivide, "tsd-blur-divide", "#define BLUR_DIVIDE\n"}};
    for (const auto& b : blurs) {
        const std::string fs = std::string(shaders::kVersion) + taps + b.defines + shaders::kBlurFs;
        auto p = buildProgram(b.name, fsVs.c_str(), fs.c_str());
        if (!p) return p.error();
        b.out->program = std::move(*p);
        const GLuint id = b.out->program.get();
        b.out->step = glGetUniformLocation(id, "uStep");
        b.out->weights = glGetUniformLocation(id, "uWeights");
        b.out->src = glGetUniformLocation(id, "uSrc");
        b.out->den = glGetUniformLocation(id, "uDen");
    }
    const std::string sv = std::string(shaders::kVersion) + shaders::kSpriteVs;
    const std::string sf = std::string(shaders::kVersion) + shaders::kSpriteFs;
    auto ps = buildProgram("sprite", sv.c_str(), sf.c_str());
    if (!ps) return ps.error();
    sprite = std::move(*ps);
    const std::string fxFs = std::string(shaders::kVersion) + shaders::kFxaaFs;
    auto pf = buildProgram("fxaa", fsVs.c_str(), fxFs.c_str());
    if (!pf) return pf.error();
    fxaa = std::move(*pf);
    fxaaFrame = glGetUniformLocation(fxaa.get(), "uFrame");
    fxaaTexel = glGetUniformLocation(fxaa.get(), "uTexel");
    spriteViewport = glGetUniformLocation(sprite.get(), "uViewport");
    spriteColor = glGetUniformLocation(sprite.get(), "uColor");
    spriteMode = glGetUniformLocation(sprite.get(), "uMode");

    emptyVao = genVertexArray();
    spriteVao = genVertexArray();
    spriteVbo = genBuffer();
    glBindVertexArray(spriteVao.get());
    glBindBuffer(GL_ARRAY_BUFFER, spriteVbo.get());
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 16, nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 16, reinterpret_cast<const void*>(8));
    glBindVertexArray(0);

    Image8 w1(1, 1, 3, 230);
    white = uploadImage(w1, false);
    Image8 n1(1, 1, 3, 128);
    n1.at(0, 0, 2) = 255;
    flatNormal = uploadImage(n1, false);

    auto f = Font::load(options.fontPath.empty() ? HEADBOOTH_FONT : options.fontPath);
    if (!f) return f.error();
    font = std::move(*f);
    auto fb = Font::load(options.boldFontPath.empty() ? HEADBOOTH_FONT_BOLD : options.boldFontPath);
    if (!fb) return fb.error();
    bold = std::move(*fb);
    if (auto e = glErrors(); !e.empty()) return makeError(Errc::GlError, "renderer set-up: " + e);
    return {};
}

void Renderer::Impl::setLights(const Uniforms& u) const {
    // Camera frame (x right, y down, z forward): key light upper left in front of the face, a
    // weaker fill from the right, a cool rim light from behind above.
    Eigen::Vector3f dirs[3] = {Eigen::Vector3f(-0.55f, -0.55f, -0.63f),
                               Eigen::Vector3f(0.75f, -0.1f, -0.65f),
                               Eigen::Vector3f(0.2f, -0.7f, 0.7f)};
    const float colours[9] = {0.95f, 0.92f, 0.88f, 0.32f, 0.34f, 0.38f, 0.25f, 0.27f, 0.32f};
    float d[9];
    for (int i = 0; i < 3; ++i) {
        dirs[i].normalize();
        for (int k = 0; k < 3; ++k) d[i * 3 + k] = dirs[i][k];
    }
    glUniform3fv(u.lightDir, 3, d);
    glUniform3fv(u.lightColor, 3, colours);
    glUniform3f(u.ambient, 0.10f, 0.10f, 0.11f);
    glUniform1f(u.specular, 0.12f);
}

void Renderer::Impl::ensureFrameTarget(int w, int h) {
    if (msFbo && msWidth == w && msHeight == h) return;
    msFbo = genFramebuffer();
    msColour = genRenderbuffer();
    msDepth = genRenderbuffer();
    glBindRenderbuffer(GL_RENDERBUFFER, msColour.get());
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, msDepth.get());
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, msFbo.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                              msColour.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msDepth.get());
    msWidth = w;
    msHeight = h;
}

Result<void> Renderer::Impl::ensureFxaaTarget(int w, int h) {
    if (aaFbo && aaWidth == w && aaHeight == h) return {};
    aaFbo = genFramebuffer();
    aaColour = genTexture();
    aaDepth = genRenderbuffer();
    glBindTexture(GL_TEXTURE_2D, aaColour.get());
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glBindRenderbuffer(GL_RENDERBUFFER, aaDepth.get());
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, aaFbo.get());
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, aaColour.get(), 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, aaDepth.get());
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        aaFbo.reset();
        return makeError(Errc::GlError, "FXAA frame target " + std::to_string(w) + "x" +
                                            std::to_string(h) + " incomplete");
    }
    aaWidth = w;
    aaHeight = h;
    return {};
}

void Renderer::Impl::fxaaResolve(const RenderTarget& t, const Eigen::Vector4i& rect) {
    glBindFramebuffer(GL_FRAMEBUFFER, t.framebuffer);
    glViewport(0, 0, t.width, t.height);
    const Eigen::Vector3f& b = options.background;
    glClearColor(b.x(), b.y(), b.z(), 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);  // colour only: nothing drawn later tests depth
    if (rect[2] > rect[0] && rect[3] > rect[1]) {
        glEnable(GL_SCISSOR_TEST);
        glScissor(rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1]);
        glUseProgram(fxaa.get());
        glUniform1i(fxaaFrame, 0);
        glUniform2f(fxaaTexel, 1.0f / float(aaWidth), 1.0f / float(aaHeight));
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, aaColour.get());
        glBindVertexArray(emptyVao.get());
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glBindVertexArray(0);
        glDisable(GL_SCISSOR_TEST);
    }
    frameFbo = t.framebuffer;  // overlays (text) go straight into the target, unfiltered
}

Result<void> Renderer::Impl::ensureTsdTargets() {
    const int s = std::clamp(options.tsd.atlasSize, 64, 4096);
    if (tsdSize == s) return {};
    tsdValid = false;
    tsdModelValid = false;
    auto make = [&](Target& t, bool fp16) -> Result<void> {
        t.fbo = genFramebuffer();
        glBindFramebuffer(GL_FRAMEBUFFER, t.fbo.get());
        t.tex = genTexture();
        glBindTexture(GL_TEXTURE_2D, t.tex.get());
        if (fp16)
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA16F, s, s, 0, GL_RGBA, GL_HALF_FLOAT, nullptr);
        else
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, s, s, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.tex.get(), 0);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            return makeError(Errc::GlError,
                             "tsd render target " + std::to_string(s) + "² incomplete");
        return {};
    };
    // RGBA8 for the intermediate targets: llvmpipe filters RGBA8 on its fast 8-bit path, far
    // cheaper than fp16 (measured: the UV passes cost ≈ 10 ms of CPU less per atlas); their
    // 8-bit steps are averaged away by the blur that follows. The normals (fetched once per
    // texel) and the blurred result (magnified on screen, where 8-bit steps showed as
    // contours) keep fp16 when the driver renders to it.
    if (auto r = make(normals, floatTargets); !r) return r;
    for (Target* t : {&den, &irr, &blurA})
        if (auto r = make(*t, false); !r) return r;
    if (auto r = make(blurred, floatTargets); !r) return r;
    tsdSize = s;
    return {};
}

void Renderer::Impl::drawModel(const Program& p, const Eigen::Matrix4f& model,
                               const Eigen::Matrix4f& proj, bool eyesToo) {
    glUseProgram(p.program.get());
    glUniformMatrix4fv(p.u.model, 1, GL_FALSE, model.data());
    glUniformMatrix4fv(p.u.proj, 1, GL_FALSE, proj.data());
    setLights(p.u);
    glUniform1f(p.u.irrScale, kIrradianceScale);
    const Eigen::Vector3f scatter = options.tsd.scatter.cwiseMax(0.0f).cwiseMin(1.0f);
    glUniform3f(p.u.scatter, scatter.x(), scatter.y(), scatter.z());
    glUniform1i(p.u.albedo, 0);
    glUniform1i(p.u.normalMap, 1);
    glUniform1i(p.u.irradiance, 2);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, albedo.get());
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, normalMap.get());
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, blurred.tex.get());
    glBindVertexArray(head.vao.get());
    glDrawElements(GL_TRIANGLES, head.indexCount, GL_UNSIGNED_INT, nullptr);
    if (eyesToo && !eyes.empty()) {
        // Eyes are not skin: plain Phong with their own texture and a flat normal.
        const Program& e = p.program.get() == unlit.program.get() ? unlit : phong;
        glUseProgram(e.program.get());
        glUniformMatrix4fv(e.u.model, 1, GL_FALSE, model.data());
        glUniformMatrix4fv(e.u.proj, 1, GL_FALSE, proj.data());
        setLights(e.u);
        glUniform1i(e.u.albedo, 0);
        for (std::size_t i = 0; i < eyes.size(); ++i) {
            glActiveTexture(GL_TEXTURE0);
            glBindTexture(GL_TEXTURE_2D, i < eyeTextures.size() && eyeTextures[i]
                                             ? eyeTextures[i].get()
                                             : white.get());
            glBindVertexArray(eyes[i].vao.get());
            glDrawElements(GL_TRIANGLES, eyes[i].indexCount, GL_UNSIGNED_INT, nullptr);
        }
    }
    glBindVertexArray(0);
}

float Renderer::Impl::blurWeights(float* weights) const {
    // Separable Gaussian, widths per channel in mm on the skin, tap spacing set by the widest
    // (red) channel so that ±taps spans 2.5 σ_red.
    const int taps = std::clamp(options.tsd.taps, 1, 16);
    const Eigen::Vector3f sigma = options.tsd.sigmaMm.cwiseMax(1e-3f);
    const float stepMm = 2.5f * sigma.maxCoeff() / float(taps);
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int i = 0; i <= taps; ++i)
        for (int c = 0; c < 3; ++c) {
            const float d = i * stepMm;
            weights[i * 3 + c] = std::exp(-d * d / (2 * sigma[c] * sigma[c]));
            sum[c] += weights[i * 3 + c] * (i == 0 ? 1 : 2);
        }
    for (int i = 0; i <= taps; ++i)
        for (int c = 0; c < 3; ++c) weights[i * 3 + c] /= sum[c];
    return stepMm;
}

void Renderer::Impl::blurAxis(const BlurProgram& p, const Target& dst, GLuint src, bool alongU,
                              const float* weights, float stepMm) const {
    const int taps = std::clamp(options.tsd.taps, 1, 16);
    glBindFramebuffer(GL_FRAMEBUFFER, dst.fbo.get());
    glUseProgram(p.program.get());
    if (alongU)
        glUniform2f(p.step, stepMm / mmPerUnit.x(), 0.0f);
    else
        glUniform2f(p.step, 0.0f, stepMm / mmPerUnit.y());
    glUniform3fv(p.weights, taps + 1, weights);
    glUniform1i(p.src, 0);
    glUniform1i(p.den, 1);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, den.tex.get());
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, src);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

void Renderer::Impl::tsdModelPasses() {
    const int s = tsdSize;
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glViewport(0, 0, s, s);
    // Normal atlas: the mesh drawn in UV space in the head frame (identity model matrix), the
    // normal map applied; alpha 1 where a triangle covers the texel centre.
    glBindFramebuffer(GL_FRAMEBUFFER, normals.fbo.get());
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(tsdNormals.program.get());
    const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
    glUniformMatrix4fv(tsdNormals.u.model, 1, GL_FALSE, identity.data());
    glUniform1i(tsdNormals.u.normalMap, 1);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, normalMap.get());
    glBindVertexArray(head.vao.get());
    glDrawElements(GL_TRIANGLES, head.indexCount, GL_UNSIGNED_INT, nullptr);
    // Denominator of the normalised convolution: the coverage blurred like the irradiance.
    float weights[17 * 3] = {};
    const float stepMm = blurWeights(weights);
    glBindVertexArray(emptyVao.get());
    blurAxis(blurAlpha, blurA, normals.tex.get(), true, weights, stepMm);
    blurAxis(blur, den, blurA.tex.get(), false, weights, stepMm);
    glBindVertexArray(0);
    tsdModelValid = true;
}

void Renderer::Impl::tsdPasses(const Eigen::Matrix4f& model) {
    const Eigen::Matrix3f R = model.topLeftCorner<3, 3>();
    if (tsdValid && options.tsd.reuseDegrees > 0) {
        // Angle of the relative rotation: cos θ = (trace(Rᵀ R') − 1) / 2.
        const float c =
            std::clamp(0.5f * ((tsdRotation.transpose() * R).trace() - 1.0f), -1.0f, 1.0f);
        if (std::acos(c) * 180.0f / float(kPi) < options.tsd.reuseDegrees) return;
    }
    if (!tsdModelValid) tsdModelPasses();
    tsdRotation = R;
    tsdValid = true;
    const int s = tsdSize;
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glViewport(0, 0, s, s);
    glBindVertexArray(emptyVao.get());
    // 1. Irradiance in UV space from the normal atlas (premultiplied by coverage).
    glBindFramebuffer(GL_FRAMEBUFFER, irr.fbo.get());
    glUseProgram(tsdIrradiance.program.get());
    glUniformMatrix3fv(tsdIrradiance.u.model, 1, GL_FALSE, R.data());
    setLights(tsdIrradiance.u);
    glUniform1f(tsdIrradiance.u.irrScale, kIrradianceScale);
    glUniform1i(tsdIrradiance.u.normalMap, 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, normals.tex.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    // 2. Separable Gaussian along u, then along v divided by the blurred coverage.
    float weights[17 * 3] = {};
    const float stepMm = blurWeights(weights);
    blurAxis(blur, blurA, irr.tex.get(), true, weights, stepMm);
    blurAxis(blurDivide, blurred, blurA.tex.get(), false, weights, stepMm);
    glBindVertexArray(0);
}

Result<void> Renderer::Impl::beginFrame(const RenderTarget& t, bool head) {
    const int w = t.width, h = t.height;
    if (aa == Antialias::Fxaa) {
        if (head) {
            if (auto r = ensureFxaaTarget(w, h); !r) return r;
            frameFbo = aaFbo.get();
        } else {
            frameFbo = t.framebuffer;  // 2D only: glyphs are anti-aliased by their coverage
        }
    } else {
        bool direct = false;
        if (samples == 0) {
            glBindFramebuffer(GL_FRAMEBUFFER, t.framebuffer);
            GLint type = GL_NONE;
            glGetFramebufferAttachmentParameteriv(GL_FRAMEBUFFER,
                                                  t.framebuffer ? GL_DEPTH_ATTACHMENT : GL_DEPTH,
                                                  GL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE, &type);
            direct = type != GL_NONE;
        }
        if (direct) {
            frameFbo = t.framebuffer;
        } else {
            ensureFrameTarget(w, h);
            frameFbo = msFbo.get();
        }
    }
    glBindFramebuffer(GL_FRAMEBUFFER, frameFbo);
    glViewport(0, 0, w, h);
    const Eigen::Vector3f& b = options.background;
    glClearColor(b.x(), b.y(), b.z(), 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    return {};
}

Result<void> Renderer::Impl::endFrame(const RenderTarget& t) {
    if (frameFbo != t.framebuffer) {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, frameFbo);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t.framebuffer);
        glBlitFramebuffer(0, 0, msWidth, msHeight, 0, 0, t.width, t.height, GL_COLOR_BUFFER_BIT,
                          GL_NEAREST);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, t.framebuffer);
    if (auto e = glErrors(); !e.empty()) return makeError(Errc::GlError, "drawing a frame: " + e);
    return {};
}

namespace {
/// OpenGL clip matrix for a pinhole View (OpenCV pixel convention, integer coordinates at pixel
/// centres): x_ndc = 2 (u + 0.5) / W − 1, y_ndc = 1 − 2 (v + 0.5) / H, depth in [near, far].
Eigen::Matrix4f projection(const View& v, float nearMm, float farMm) {
    Eigen::Matrix4f P = Eigen::Matrix4f::Zero();
    const float W = float(v.width), H = float(v.height);
    P(0, 0) = float(2 * v.fx / W);
    P(0, 2) = float(2 * (v.cx + 0.5) / W - 1);
    P(1, 1) = float(-2 * v.fy / H);
    P(1, 2) = float(1 - 2 * (v.cy + 0.5) / H);
    P(2, 2) = (farMm + nearMm) / (farMm - nearMm);
    P(2, 3) = -2 * farMm * nearMm / (farMm - nearMm);
    P(3, 2) = 1;
    return P;
}

/// GL window rectangle (x0, y0, x1, y1; origin bottom left) that holds every pixel of the
/// triangles over `points` (head frame, mm) seen through `v` and drawn into `band`, plus a
/// margin of 3 pixels for FXAA's blend across the silhouette. The projection of a triangle lies
/// within its projected corners' box when they are in front of the camera; otherwise the band.
Eigen::Vector4i screenRect(const View& v, const std::vector<Eigen::Vector3f>& points,
                           const Band& band, int width) {
    const Eigen::Vector4i whole(0, band.y, width, band.y + band.height);
    const Eigen::Matrix3f R = v.R.cast<float>();
    const Eigen::Vector3f t = v.t.cast<float>();
    float u0 = 1e30f, u1 = -1e30f, v0 = 1e30f, v1 = -1e30f;
    for (const Eigen::Vector3f& X : points) {
        const Eigen::Vector3f c = R * X + t;  // camera frame
        if (c.z() <= 1e-3f) return whole;
        const float iz = 1.0f / c.z(), px = c.x() * iz, py = c.y() * iz;
        u0 = std::min(u0, px);
        u1 = std::max(u1, px);
        v0 = std::min(v0, py);
        v1 = std::max(v1, py);
    }
    if (points.empty()) return whole;
    // Pixel coordinates: integers at pixel centres, row 0 at the top (pinhole View).
    const float pu0 = float(v.fx) * u0 + float(v.cx), pu1 = float(v.fx) * u1 + float(v.cx);
    const float pv0 = float(v.fy) * v0 + float(v.cy), pv1 = float(v.fy) * v1 + float(v.cy);
    u0 = std::min(pu0, pu1);
    u1 = std::max(pu0, pu1);
    v0 = std::min(pv0, pv1);
    v1 = std::max(pv0, pv1);
    constexpr int kMargin = 3;
    const int x0 = std::max(0, int(std::floor(u0)) - kMargin);
    const int x1 = std::min(width, int(std::ceil(u1)) + 1 + kMargin);
    // Image row r covers GL rows band.y + band.height - 1 - r.
    const int top = band.y + band.height;
    const int y0 = std::max(band.y, top - 1 - int(std::ceil(v1)) - kMargin);
    const int y1 = std::min(top, top - int(std::floor(v0)) + kMargin);
    return {x0, y0, x1, y1};
}

Eigen::Matrix4f rigid(const View& v) {
    Eigen::Matrix4f M = Eigen::Matrix4f::Identity();
    M.topLeftCorner<3, 3>() = v.R.cast<float>();
    M.topRightCorner<3, 1>() = v.t.cast<float>();
    return M;
}
}  // namespace

View Renderer::Impl::headView(int w, int h, double angleDeg) const {
    const TurntableOptions& o = options.turntable;
    const double fov = std::clamp(o.fovYDegrees, 1.0, 120.0) * kPi / 180.0;
    const double focal = 0.5 * h / std::tan(0.5 * fov);
    const double fill = std::clamp(o.fill, 0.05, 1.0);
    const Eigen::Vector3d centre = bounds.centre().cast<double>();
    double dist = o.distanceMm;
    if (dist <= 0) {
        const double byHeight = focal * double(bounds.size().y()) / (fill * h);
        const double byWidth = focal * 2.0 * radiusXZ / (fill * w);
        dist = std::max(byHeight, byWidth) + radiusXZ;  // the near side is radiusXZ closer
    }
    const double tilt = o.tiltDegrees * kPi / 180.0, a = angleDeg * kPi / 180.0;
    // Tilt: camera raised by `tilt` above the centre, looking down (rotation about head +X).
    // Turntable: rotation about the head's +Y through the centre; positive turns +Z towards +X.
    const Eigen::Matrix3d rx = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d ry = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
    return View::pinhole("turntable", w, h, View::frontRotation() * rx * ry, focal, centre, dist);
}

Result<void> Renderer::Impl::drawHead(const RenderTarget& t, double angle, const Band& band) {
    const int w = t.width, h = t.height;
    const Band b = band.height > 0 ? band : Band{0, h};
    const View v = headView(w, b.height, angle);
    const Eigen::Matrix4f model = rigid(v);
    const double dist = (v.t + v.R * bounds.centre().cast<double>()).z();
    const double r = 0.5 * bounds.size().norm();
    const Eigen::Matrix4f proj =
        projection(v, float(std::max(1.0, dist - 1.5 * r)), float(dist + 1.5 * r));
    const Shading s = options.shading;
    if (s == Shading::Tsd) {
        if (auto res = ensureTsdTargets(); !res) return res;
        tsdPasses(model);
    }
    if (auto r = beginFrame(t, true); !r) return r;
    glViewport(0, b.y, w, b.height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
    const Program& p = s == Shading::Unlit       ? unlit
                       : s == Shading::Phong     ? phong
                       : s == Shading::Normalmap ? normalmap
                                                 : tsdComposite;
    drawModel(p, model, proj, true);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glViewport(0, 0, w, h);
    if (aa == Antialias::Fxaa) fxaaResolve(t, screenRect(v, outline, b, w));
    return {};
}

// ---------------------------------------------------------------------------------------- 2D

void Renderer::Impl::quad(float x0, float y0, float x1, float y1, float u0, float v0, float u1,
                          float v1) {
    const float d[24] = {x0, y0, u0, v0, x1, y0, u1, v0, x1, y1, u1, v1,
                         x0, y0, u0, v0, x1, y1, u1, v1, x0, y1, u0, v1};
    glBindVertexArray(spriteVao.get());
    glBindBuffer(GL_ARRAY_BUFFER, spriteVbo.get());
    glBufferData(GL_ARRAY_BUFFER, sizeof d, d, GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, 6);
}

void Renderer::Impl::rect(int w, int h, float x0, float y0, float x1, float y1,
                          const Eigen::Vector4f& c) {
    glUseProgram(sprite.get());
    glUniform2f(spriteViewport, float(w), float(h));
    glUniform4f(spriteColor, c[0], c[1], c[2], c[3]);
    glUniform1i(spriteMode, 0);
    quad(x0, y0, x1, y1);
}

void Renderer::Impl::image(int w, int h, GLuint tex, float x0, float y0, float x1, float y1,
                           bool mirror, float dim) {
    glUseProgram(sprite.get());
    glUniform2f(spriteViewport, float(w), float(h));
    glUniform4f(spriteColor, dim, dim, dim, 1.0f);
    glUniform1i(spriteMode, 1);
    glUniform1i(glGetUniformLocation(sprite.get(), "uTex"), 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, tex);
    if (mirror)
        quad(x0, y0, x1, y1, 1, 0, 0, 1);
    else
        quad(x0, y0, x1, y1, 0, 0, 1, 1);
}

void Renderer::Impl::text(int w, int h, Font& f, const std::string& s, int px, float cx,
                          float baseline, const Eigen::Vector4f& c) {
    std::vector<GlyphQuad> quads;
    const float x = cx - 0.5f * f.measure(s, px);
    const GLuint atlas = f.layout(s, px, x, baseline, quads);
    if (quads.empty()) return;
    std::vector<float> d;
    d.reserve(quads.size() * 24);
    for (const auto& q : quads) {
        const float a[24] = {q.x0, q.y0, q.u0, q.v0, q.x1, q.y0, q.u1, q.v0,
                             q.x1, q.y1, q.u1, q.v1, q.x0, q.y0, q.u0, q.v0,
                             q.x1, q.y1, q.u1, q.v1, q.x0, q.y1, q.u0, q.v1};
        d.insert(d.end(), a, a + 24);
    }
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glUseProgram(sprite.get());
    glUniform2f(spriteViewport, float(w), float(h));
    glUniform4f(spriteColor, c[0], c[1], c[2], c[3]);
    glUniform1i(spriteMode, 2);
    glUniform1i(glGetUniformLocation(sprite.get(), "uTex"), 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, atlas);
    glBindVertexArray(spriteVao.get());
    glBindBuffer(GL_ARRAY_BUFFER, spriteVbo.get());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(d.size() * sizeof(float)), d.data(), GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(quads.size() * 6));
    glDisable(GL_BLEND);
}

float Renderer::Impl::textBlock(int w, int h, Font& f, const std::string& s, int px, float top,
                                float maxW, const Eigen::Vector4f& c) {
    float y = top + f.ascender(px);
    for (const auto& line : f.wrap(s, px, maxW)) {
        text(w, h, f, line, px, 0.5f * w, y, c);
        y += f.lineHeight(px);
    }
    return y - f.ascender(px);  // top of the next line
}

// ----------------------------------------------------------------------------------- public

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;

Result<std::unique_ptr<Renderer>> Renderer::create(const RendererOptions& options) {
    if (eglGetCurrentContext() == EGL_NO_CONTEXT)
        return makeError(Errc::NoContext,
                         "Renderer::create needs a current EGL context (create a "
                         "display surface first)");
    auto impl = std::make_unique<Impl>();
    impl->options = options;
    if (auto r = impl->init(); !r) return r.error();
    return std::unique_ptr<Renderer>(new Renderer(std::move(impl)));
}

Result<void> Renderer::setModel(const HeadModel& model) {
    Impl& m = *impl_;
    if (model.texture.empty() || model.texture.channels < 3)
        return makeError(Errc::BadModel, "model '" + model.name + "' has no RGB texture");
    auto head = uploadMesh(model.mesh, "model '" + model.name + "' mesh");
    if (!head) return head.error();
    std::vector<GpuMesh> eyes;
    std::vector<GlTexture> eyeTex;
    for (std::size_t i = 0; i < model.eyes.size(); ++i) {
        auto e = uploadMesh(model.eyes[i], "model '" + model.name + "' eye " + std::to_string(i));
        if (!e) return e.error();
        eyes.push_back(std::move(*e));
        eyeTex.push_back(i < model.eyeTextures.size() && !model.eyeTextures[i].empty()
                             ? uploadImage(model.eyeTextures[i], true)
                             : GlTexture());
    }
    if (!model.normalMap.empty() &&
        (model.normalMap.width != model.texture.width ||
         model.normalMap.height != model.texture.height || model.normalMap.channels < 3))
        return makeError(Errc::BadModel, "model '" + model.name +
                                             "' normal map must be RGB and the texture's size");
    m.head = std::move(*head);
    m.eyes = std::move(eyes);
    m.eyeTextures = std::move(eyeTex);
    m.albedo = uploadImage(model.texture, true);
    m.normalMap = uploadImage(
        model.normalMap.empty() ? normalMapFromAlbedo(model.texture) : model.normalMap, true);
    m.bounds = pipeline::core::bounds(model.mesh);
    m.outline = model.mesh.positions;
    for (const auto& e : model.eyes)
        m.outline.insert(m.outline.end(), e.positions.begin(), e.positions.end());
    const Eigen::Vector3f c = m.bounds.centre();
    m.radiusXZ = 0;
    for (const auto& p : model.mesh.positions)
        m.radiusXZ = std::max(m.radiusXZ, double(std::hypot(p.x() - c.x(), p.z() - c.z())));
    m.mmPerUnit = mmPerUv(model.mesh);
    m.hasModel = true;
    m.tsdValid = false;
    m.tsdModelValid = false;
    if (auto e = glErrors(); !e.empty())
        return makeError(Errc::GlError, "uploading the model: " + e);
    return {};
}

void Renderer::clearModel() {
    impl_->hasModel = false;
    impl_->tsdValid = false;
    impl_->tsdModelValid = false;
    impl_->head = GpuMesh();
    impl_->eyes.clear();
    impl_->eyeTextures.clear();
}

bool Renderer::hasModel() const {
    return impl_->hasModel;
}
void Renderer::setShading(Shading s) {
    impl_->options.shading = s;
}
Shading Renderer::shading() const {
    return impl_->options.shading;
}
void Renderer::setTexts(const ScreenTexts& t) {
    impl_->options.texts = t;
}
Antialias Renderer::antialias() const {
    return impl_->aa;
}
int Renderer::msaaSamples() const {
    return impl_->samples;
}

void Renderer::setPreview(const Image8& frame) {
    Impl& m = *impl_;
    if (frame.empty()) {
        m.preview.reset();
        return;
    }
    if (m.preview && m.previewW == frame.width && m.previewH == frame.height &&
        frame.channels == 3) {
        std::vector<std::uint8_t> rgba(std::size_t(frame.width) * frame.height * 4, 255);
        for (std::size_t i = 0, n = std::size_t(frame.width) * frame.height; i < n; ++i)
            std::memcpy(&rgba[i * 4], &frame.data[i * 3], 3);
        glBindTexture(GL_TEXTURE_2D, m.preview.get());
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, frame.width, frame.height, GL_RGBA,
                        GL_UNSIGNED_BYTE, rgba.data());
        return;
    }
    // Rows not flipped: t = 0 is the image's top row, matching the top-left 2D quads.
    m.preview = uploadImage(frame, false, false);
    m.previewW = frame.width;
    m.previewH = frame.height;
}

double Renderer::angleAt(double seconds) const {
    const auto& o = impl_->options.turntable;
    return std::fmod(o.startDegrees + o.degreesPerSecond * seconds, 360.0);
}

View Renderer::headView(int width, int height, double angleDegrees) const {
    return impl_->headView(width, height, angleDegrees);
}

Result<void> Renderer::renderHead(const RenderTarget& target, double angleDegrees) {
    if (!impl_->hasModel)
        return makeError(Errc::ModelMissing, "no head model to render (setModel first)");
    if (auto r = impl_->drawHead(target, angleDegrees); !r) return r;
    return impl_->endFrame(target);
}

Result<void> Renderer::renderScreen(const RenderTarget& target, const Screen& screen,
                                    double seconds) {
    Impl& m = *impl_;
    const int w = target.width, h = target.height;
    const float s = float(h) / 720.0f;  // layouts are designed for 1280×720 and scale with height
    const ScreenTexts& t = m.options.texts;
    const Eigen::Vector4f white(1, 1, 1, 1), soft(0.78f, 0.8f, 0.84f, 1),
        accent(1.0f, 0.72f, 0.3f, 1);
    const float maxW = 0.86f * w;
    auto px = [&](float size) { return std::max(8, int(std::lround(size * s))); };

    if (screen.kind == ScreenKind::Result && m.hasModel) {
        // The head turns in the band between the title and the session id (GL rows from the
        // bottom), so neither text ever sits on the face.
        const int top = int(105 * s), bottom = int(130 * s);
        if (auto r = m.drawHead(target, angleAt(seconds), {bottom, std::max(1, h - top - bottom)});
            !r)
            return r;
    } else if (auto r = m.beginFrame(target, false); !r) {
        return r;
    }

    auto previewBox = [&](float top, float bottom, float dim) -> bool {
        if (!m.preview) return false;
        const float boxH = bottom - top, aspect = float(m.previewW) / float(m.previewH);
        float ph = boxH, pw = ph * aspect;
        if (pw > maxW) {
            pw = maxW;
            ph = pw / aspect;
        }
        const float x0 = 0.5f * (w - pw), y0 = top + 0.5f * (boxH - ph);
        m.image(w, h, m.preview.get(), x0, y0, x0 + pw, y0 + ph, m.options.mirrorPreview, dim);
        return true;
    };

    switch (screen.kind) {
        case ScreenKind::Idle: {
            m.textBlock(w, h, *m.bold, t.idleTitle, px(54), 30 * s, maxW, white);
            if (!previewBox(110 * s, h - 120 * s, 1.0f))
                m.textBlock(w, h, *m.font, t.noPreview, px(32), 0.45f * h, maxW, soft);
            m.textBlock(w, h, *m.font, t.idleInstructions, px(36), h - 95 * s, maxW, white);
            break;
        }
        case ScreenKind::Countdown: {
            previewBox(0, float(h), 0.45f);
            const std::string n = std::to_string(std::max(0, screen.countdown));
            m.text(w, h, *m.bold, n, px(320), 0.5f * w, 0.5f * h + 115 * s, white);
            m.textBlock(w, h, *m.font, t.countdownHint, px(36), h - 95 * s, maxW, white);
            break;
        }
        case ScreenKind::Capturing: {
            glClearColor(1, 1, 1, 1);
            glClear(GL_COLOR_BUFFER_BIT);
            break;
        }
        case ScreenKind::Processing: {
            m.textBlock(w, h, *m.bold, t.processingTitle, px(50), 0.3f * h, maxW, white);
            auto it = t.stages.find(screen.stage);
            const std::string label = it != t.stages.end() ? it->second : screen.stage;
            m.textBlock(w, h, *m.font, label, px(34), 0.45f * h, maxW, soft);
            const float bw = 0.6f * w, bh = 26 * s, x0 = 0.5f * (w - bw), y0 = 0.6f * h;
            const float f = float(std::clamp(screen.progress, 0.0, 1.0));
            m.rect(w, h, x0 - 3 * s, y0 - 3 * s, x0 + bw + 3 * s, y0 + bh + 3 * s,
                   Eigen::Vector4f(0.3f, 0.32f, 0.36f, 1));
            m.rect(w, h, x0, y0, x0 + bw, y0 + bh, Eigen::Vector4f(0.12f, 0.13f, 0.15f, 1));
            if (f > 0) m.rect(w, h, x0, y0, x0 + f * bw, y0 + bh, accent);
            break;
        }
        case ScreenKind::Result: {
            m.textBlock(w, h, *m.bold, t.resultTitle, px(50), 24 * s, maxW, white);
            if (!screen.sessionId.empty())
                m.textBlock(w, h, *m.bold, t.resultIdLabel + " " + screen.sessionId, px(40),
                            h - 120 * s, maxW, accent);
            m.textBlock(w, h, *m.font, t.resultFooter, px(28), h - 60 * s, maxW, soft);
            break;
        }
        case ScreenKind::Error: {
            const ErrorText e = errorTextFor(t, screen.errorCode);
            float y = m.textBlock(w, h, *m.bold, e.what, px(52), 0.28f * h, maxW, accent);
            m.textBlock(w, h, *m.font, e.todo, px(38), y + 30 * s, maxW, white);
            std::string d = errcName(screen.errorCode);
            if (!screen.errorDetail.empty()) d += ": " + screen.errorDetail;
            m.textBlock(w, h, *m.font, d, px(18), h - 50 * s, maxW,
                        Eigen::Vector4f(0.5f, 0.52f, 0.56f, 1));
            break;
        }
    }
    return m.endFrame(target);
}

std::string Renderer::describe() const {
    const Impl& m = *impl_;
    const std::string aa = m.aa == Antialias::Msaa   ? "MSAA " + std::to_string(m.samples) + "x"
                           : m.aa == Antialias::Fxaa ? std::string("FXAA")
                                                     : std::string("no anti-aliasing");
    return m.glRenderer + ", " + aa + (m.options.antialias == Antialias::Auto ? " (auto)" : "") +
           ", tsd " + std::to_string(m.options.tsd.atlasSize) + "² " +
           (m.floatTargets ? "rgba8 + fp16" : "rgba8");
}

}  // namespace headbooth::display
