#include "egl_util.h"

#include <cstring>
#include <map>
#include <mutex>
#include <sstream>

namespace headbooth::display::detail {

std::string eglErrorString(EGLint error) {
    switch (error) {
        case EGL_SUCCESS:
            return "EGL_SUCCESS";
        case EGL_NOT_INITIALIZED:
            return "EGL_NOT_INITIALIZED";
        case EGL_BAD_ACCESS:
            return "EGL_BAD_ACCESS";
        case EGL_BAD_ALLOC:
            return "EGL_BAD_ALLOC";
        case EGL_BAD_ATTRIBUTE:
            return "EGL_BAD_ATTRIBUTE";
        case EGL_BAD_CONTEXT:
            return "EGL_BAD_CONTEXT";
        case EGL_BAD_CONFIG:
            return "EGL_BAD_CONFIG";
        case EGL_BAD_CURRENT_SURFACE:
            return "EGL_BAD_CURRENT_SURFACE";
        case EGL_BAD_DISPLAY:
            return "EGL_BAD_DISPLAY";
        case EGL_BAD_SURFACE:
            return "EGL_BAD_SURFACE";
        case EGL_BAD_MATCH:
            return "EGL_BAD_MATCH";
        case EGL_BAD_PARAMETER:
            return "EGL_BAD_PARAMETER";
        case EGL_BAD_NATIVE_PIXMAP:
            return "EGL_BAD_NATIVE_PIXMAP";
        case EGL_BAD_NATIVE_WINDOW:
            return "EGL_BAD_NATIVE_WINDOW";
        case EGL_CONTEXT_LOST:
            return "EGL_CONTEXT_LOST";
        default: {
            std::ostringstream s;
            s << "EGL error 0x" << std::hex << error;
            return s.str();
        }
    }
}

Error eglFailure(const std::string& what) {
    return makeError(Errc::EglError, what + ": " + eglErrorString(eglGetError()));
}

namespace {
// EGL hands out one EGLDisplay per platform + native display, and eglTerminate invalidates it
// for everyone. Two surfaces on the same display (two tests, a preview next to the booth screen)
// must not tear each other down, so owners count references and the last one terminates.
std::mutex gDisplayMutex;
std::map<EGLDisplay, int> gDisplayRefs;
}  // namespace

EglDisplay::EglDisplay(EGLDisplay d) : display_(d) {
    std::lock_guard lock(gDisplayMutex);
    ++gDisplayRefs[d];
}

void EglDisplay::reset() {
    if (display_ == EGL_NO_DISPLAY) return;
    bool last = false;
    {
        std::lock_guard lock(gDisplayMutex);
        last = --gDisplayRefs[display_] == 0;
        if (last) gDisplayRefs.erase(display_);
    }
    if (last) {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglTerminate(display_);
    }
    display_ = EGL_NO_DISPLAY;
}

void EglContext::reset() {
    if (context_ != EGL_NO_CONTEXT) {
        if (eglGetCurrentContext() == context_)
            eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(display_, context_);
        context_ = EGL_NO_CONTEXT;
    }
}

void EglSurface::reset() {
    if (surface_ != EGL_NO_SURFACE) {
        if (eglGetCurrentSurface(EGL_DRAW) == surface_)
            eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroySurface(display_, surface_);
        surface_ = EGL_NO_SURFACE;
    }
}

bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    const std::size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
        const bool startOk = p == list || p[-1] == ' ';
        const bool endOk = p[n] == ' ' || p[n] == '\0';
        if (startOk && endOk) return true;
    }
    return false;
}

Result<EglDisplay> openPlatformDisplay(EGLenum platform, void* nativeDisplay, const char* what) {
    const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!hasExtension(clientExt, "EGL_EXT_platform_base"))
        return makeError(
            Errc::EglError,
            std::string("EGL has no EGL_EXT_platform_base, cannot open ") + what + " display");
    auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!getPlatformDisplay) return makeError(Errc::EglError, "eglGetPlatformDisplayEXT not found");
    EGLDisplay d = getPlatformDisplay(platform, nativeDisplay, nullptr);
    if (d == EGL_NO_DISPLAY)
        return eglFailure(std::string("eglGetPlatformDisplayEXT(") + what + ")");
    EGLint major = 0, minor = 0;
    if (!eglInitialize(d, &major, &minor))
        return eglFailure(std::string("eglInitialize(") + what + ")");
    EglDisplay owned(d);
    if (!eglBindAPI(EGL_OPENGL_ES_API)) return eglFailure("eglBindAPI(EGL_OPENGL_ES_API)");
    return owned;
}

Result<EglContext> createGles3Context(EGLDisplay display, EGLConfig config) {
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
    EGLContext c = eglCreateContext(display, config, EGL_NO_CONTEXT, attribs);
    if (c == EGL_NO_CONTEXT) return eglFailure("eglCreateContext(OpenGL ES 3.0)");
    return EglContext(display, c);
}

}  // namespace headbooth::display::detail
