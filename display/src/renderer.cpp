#include "headbooth/display/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <EGL/egl.h>
#include <GLES3/gl3.h>

#include "headbooth/pipeline/core/normal_map.h"
#include "renderer_impl.h"
#include "shaders.h"

namespace headbooth::display {

namespace {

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

}  // namespace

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
    // A model without a normal map gets one from its albedo, at the texture stage's default
    // strength scaled with the edge as the stage scales it (texture::setAtlasSize).
    const float fallbackScale = pipeline::core::kNormalMapHeightScale *
                                static_cast<float>(model.texture.width) /
                                pipeline::core::kNormalMapReferenceEdge;
    m.normalMap = uploadImage(
        model.normalMap.empty() ? pipeline::core::normalMapFromAlbedo(model.texture, fallbackScale)
                                : model.normalMap,
        true);
    m.bounds = pipeline::core::bounds(model.mesh);
    m.outline = model.mesh.positions;
    for (const auto& e : model.eyes)
        m.outline.insert(m.outline.end(), e.positions.begin(), e.positions.end());
    std::vector<const Mesh*> parts{&model.mesh};
    for (const auto& e : model.eyes) parts.push_back(&e);
    m.envelope = turningEnvelope(parts, m.bounds.centre());
    m.framing = Framing();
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
