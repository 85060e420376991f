// Headless surface: EGL on Mesa's surfaceless platform (EGL_MESA_platform_surfaceless), which
// needs no window system and no DRM node, so it runs on llvmpipe in containers and CI. Falls back
// to a 1×1 pbuffer on the default display when the surfaceless platform is missing. The frame is
// an RGBA8 + depth framebuffer object that readFrame() reads back.

#include <GLES3/gl3.h>

#include "egl_util.h"
#include "gl_util.h"
#include "surface_impl.h"

namespace headbooth::display::detail {
namespace {

class HeadlessSurface final : public Surface {
  public:
    HeadlessSurface(EglDisplay display, EglSurface pbuffer, EglContext context, int w, int h)
        : display_(std::move(display)),
          pbuffer_(std::move(pbuffer)),
          context_(std::move(context)),
          width_(w),
          height_(h) {}
    ~HeadlessSurface() override {
        // GL names first (context still current), then context, surface, display.
        colour_.reset();
        depth_.reset();
        fbo_.reset();
    }

    Result<void> init() {
        fbo_ = genFramebuffer();
        colour_ = genRenderbuffer();
        glBindRenderbuffer(GL_RENDERBUFFER, colour_.get());
        glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width_, height_);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_.get());
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                  colour_.get());
        // Depth too, so that a renderer without multisampling draws straight into this frame.
        depth_ = genRenderbuffer();
        glBindRenderbuffer(GL_RENDERBUFFER, depth_.get());
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width_, height_);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                  depth_.get());
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            return makeError(Errc::GlError, "headless framebuffer " + std::to_string(width_) + "x" +
                                                std::to_string(height_) + " is incomplete");
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        return {};
    }

    const char* name() const override { return "headless"; }
    int width() const override { return width_; }
    int height() const override { return height_; }
    std::uint32_t framebuffer() const override { return fbo_.get(); }
    bool vsync() const override { return false; }
    Result<void> present() override {
        glFinish();
        if (auto e = glErrors(); !e.empty())
            return makeError(Errc::GlError, "headless frame: " + e);
        return {};
    }

  private:
    EglDisplay display_;
    EglSurface pbuffer_;
    EglContext context_;
    int width_, height_;
    GlFramebuffer fbo_;
    GlRenderbuffer colour_;
    GlRenderbuffer depth_;
};

}  // namespace

Result<std::unique_ptr<Surface>> createHeadlessSurface(const SurfaceOptions& options) {
    if (options.width <= 0 || options.height <= 0 || options.width > 16384 ||
        options.height > 16384)
        return makeError(Errc::BadSize, "headless surface size " + std::to_string(options.width) +
                                            "x" + std::to_string(options.height) +
                                            " is out of range (1..16384)");
    const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    EglDisplay display;
    EglSurface pbuffer;
    EGLConfig config = nullptr;
    const bool surfaceless = hasExtension(clientExt, "EGL_MESA_platform_surfaceless");
    if (surfaceless) {
        auto d =
            openPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, "surfaceless");
        if (!d) return d.error();
        display = std::move(*d);
        const EGLint attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, 0,
                                  EGL_NONE};
        EGLint n = 0;
        if (!eglChooseConfig(display.get(), attribs, &config, 1, &n) || n == 0)
            config = nullptr;  // EGL_KHR_no_config_context: a context without a config is fine
    } else {
        EGLDisplay d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
        EGLint major = 0, minor = 0;
        if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor))
            return eglFailure("no EGL surfaceless platform and eglInitialize(default display)");
        display = EglDisplay(d);
        if (!eglBindAPI(EGL_OPENGL_ES_API)) return eglFailure("eglBindAPI");
        const EGLint attribs[] = {EGL_RENDERABLE_TYPE,
                                  EGL_OPENGL_ES3_BIT,
                                  EGL_SURFACE_TYPE,
                                  EGL_PBUFFER_BIT,
                                  EGL_RED_SIZE,
                                  8,
                                  EGL_GREEN_SIZE,
                                  8,
                                  EGL_BLUE_SIZE,
                                  8,
                                  EGL_NONE};
        EGLint n = 0;
        if (!eglChooseConfig(display.get(), attribs, &config, 1, &n) || n == 0)
            return makeError(Errc::EglError, "no EGL config for an OpenGL ES 3 pbuffer");
        const EGLint pb[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
        EGLSurface s = eglCreatePbufferSurface(display.get(), config, pb);
        if (s == EGL_NO_SURFACE) return eglFailure("eglCreatePbufferSurface");
        pbuffer = EglSurface(display.get(), s);
    }
    auto context = createGles3Context(display.get(), config ? config : EGL_NO_CONFIG_KHR);
    if (!context) return context.error();
    if (!eglMakeCurrent(display.get(), pbuffer.get(), pbuffer.get(), context->get()))
        return eglFailure("eglMakeCurrent(headless)");
    auto surface = std::make_unique<HeadlessSurface>(
        std::move(display), std::move(pbuffer), std::move(*context), options.width, options.height);
    if (auto r = surface->init(); !r) return r.error();
    return std::unique_ptr<Surface>(std::move(surface));
}

}  // namespace headbooth::display::detail
