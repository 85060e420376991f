#pragma once
// Internal: RAII owners for EGL objects and GL ES 3.0 context creation shared by the surfaces.

#include <string>
#include <utility>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include "headbooth/result.h"

namespace headbooth::display::detail {

std::string eglErrorString(EGLint error);
/// "what failed: EGL_BAD_xxx" for the current eglGetError().
Error eglFailure(const std::string& what);

/// Shares an initialised EGLDisplay: reference-counted per process, the last owner calls
/// eglTerminate.
class EglDisplay {
  public:
    EglDisplay() = default;
    explicit EglDisplay(EGLDisplay d);
    ~EglDisplay() { reset(); }
    EglDisplay(EglDisplay&& o) noexcept : display_(std::exchange(o.display_, EGL_NO_DISPLAY)) {}
    EglDisplay& operator=(EglDisplay&& o) noexcept {
        if (this != &o) {
            reset();
            display_ = std::exchange(o.display_, EGL_NO_DISPLAY);
        }
        return *this;
    }
    EGLDisplay get() const { return display_; }
    void reset();

  private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
};

/// Owns an EGLContext of a display (unbinds it if current, then destroys it).
class EglContext {
  public:
    EglContext() = default;
    EglContext(EGLDisplay d, EGLContext c) : display_(d), context_(c) {}
    ~EglContext() { reset(); }
    EglContext(EglContext&& o) noexcept
        : display_(o.display_), context_(std::exchange(o.context_, EGL_NO_CONTEXT)) {}
    EglContext& operator=(EglContext&& o) noexcept {
        if (this != &o) {
            reset();
            display_ = o.display_;
            context_ = std::exchange(o.context_, EGL_NO_CONTEXT);
        }
        return *this;
    }
    EGLContext get() const { return context_; }
    void reset();

  private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
};

/// Owns an EGLSurface (window or pbuffer).
class EglSurface {
  public:
    EglSurface() = default;
    EglSurface(EGLDisplay d, EGLSurface s) : display_(d), surface_(s) {}
    ~EglSurface() { reset(); }
    EglSurface(EglSurface&& o) noexcept
        : display_(o.display_), surface_(std::exchange(o.surface_, EGL_NO_SURFACE)) {}
    EglSurface& operator=(EglSurface&& o) noexcept {
        if (this != &o) {
            reset();
            display_ = o.display_;
            surface_ = std::exchange(o.surface_, EGL_NO_SURFACE);
        }
        return *this;
    }
    EGLSurface get() const { return surface_; }
    void reset();

  private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLSurface surface_ = EGL_NO_SURFACE;
};

/// eglGetPlatformDisplayEXT(platform, native) + eglInitialize + bind the GL ES API.
Result<EglDisplay> openPlatformDisplay(EGLenum platform, void* nativeDisplay, const char* what);

/// An OpenGL ES 3.0 context for `config` (EGL_NO_CONFIG_KHR allowed for surfaceless use).
Result<EglContext> createGles3Context(EGLDisplay display, EGLConfig config);

bool hasExtension(const char* extensionList, const char* name);

}  // namespace headbooth::display::detail
