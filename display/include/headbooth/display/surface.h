#pragma once
// Display surfaces: where the renderer's frames go. One interface, implementations chosen by name
// (docs/architecture.md §7, §13 "one interface per hardware seam"):
//   "headless" — EGL on Mesa's surfaceless platform (pbuffer fallback), an offscreen framebuffer
//                object; frames are read back to images (tests, previews, contact sheets).
//   "kms"      — DRM/KMS + GBM: the booth screen, page flip on vsync, previous CRTC restored on
//                exit (only when built with HEADBOOTH_WITH_KMS).
//
// Threading: a surface creates an OpenGL ES 3.0 context and makes it current on the thread that
// called createSurface(); use the surface and every GL object only on that thread (the display
// thread owns it, display_thread.h).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/result.h"

namespace headbooth::display {

struct SurfaceOptions {
    /// headless: framebuffer size in pixels. kms: ignored (the mode decides).
    int width = 1280;
    int height = 720;
    /// kms: DRM device node, e.g. "/dev/dri/card0"; empty: the first /dev/dri/card* that has a
    /// connected connector.
    std::string drmDevice;
    /// kms: connector name as the kernel spells it ("HDMI-A-1", "DSI-1"); empty: first connected.
    std::string connector;
    /// kms: "WIDTHxHEIGHT" or "WIDTHxHEIGHT@HZ"; empty: the connector's preferred mode.
    std::string mode;
};

class Surface {
  public:
    virtual ~Surface() = default;
    Surface(const Surface&) = delete;
    Surface& operator=(const Surface&) = delete;

    virtual const char* name() const = 0;
    virtual int width() const = 0;
    virtual int height() const = 0;
    /// GL framebuffer object the final frame is drawn into (0 = the window-system framebuffer).
    virtual std::uint32_t framebuffer() const = 0;
    /// Shows the frame drawn into framebuffer(). kms: swaps, schedules a page flip and waits for
    /// the flip event (vsync, with a timeout); headless: waits for the GPU to finish.
    virtual Result<void> present() = 0;
    /// True when present() paces frames to the display refresh.
    virtual bool vsync() const = 0;
    /// Reads framebuffer() back as RGB, row 0 at the top (call before present()).
    Result<pipeline::core::Image8> readFrame() const;
    /// GL_RENDERER string of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    std::string glRenderer() const;

  protected:
    Surface() = default;
};

/// Names createSurface() accepts in this build ("headless", and "kms" when built with KMS).
std::vector<std::string> surfaceNames();

/// Creates the named surface with its GL ES 3.0 context current on the calling thread.
/// Errors: "UnknownSurface", "EglError", and for kms "NoDevice", "NoDisplay" (no connected
/// connector), "NoMode", "DrmError", "NotBuilt" (built without HEADBOOTH_WITH_KMS).
Result<std::unique_ptr<Surface>> createSurface(const std::string& name,
                                               const SurfaceOptions& options);

}  // namespace headbooth::display
