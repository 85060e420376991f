#include "headbooth/display/surface.h"

#include <GLES3/gl3.h>

#include "gl_util.h"
#include "surface_impl.h"

namespace headbooth::display {

std::vector<std::string> surfaceNames() {
#ifdef HEADBOOTH_WITH_KMS
    return {"headless", "kms"};
#else
    return {"headless"};
#endif
}

Result<pipeline::core::Image8> Surface::readFrame() const {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer());
    auto img = detail::readPixelsRgb(width(), height());
    if (auto e = detail::glErrors(); !e.empty())
        return makeError(Errc::GlError, std::string("reading back the ") + name() + " frame: " + e);
    return img;
}

std::string Surface::glRenderer() const {
    const auto* s = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    return s ? s : "";
}

Result<std::unique_ptr<Surface>> createSurface(const std::string& name,
                                               const SurfaceOptions& options) {
    if (name == "headless") return detail::createHeadlessSurface(options);
    if (name == "kms") {
#ifdef HEADBOOTH_WITH_KMS
        return detail::createKmsSurface(options);
#else
        return makeError(Errc::NotBuilt,
                         "display surface 'kms' is not built in (configure with "
                         "-DHEADBOOTH_WITH_KMS=ON and libdrm-dev, libgbm-dev installed)");
#endif
    }
    std::string known;
    for (const auto& n : surfaceNames()) known += (known.empty() ? "" : ", ") + n;
    return makeError(Errc::UnknownSurface,
                     "unknown display surface '" + name + "' (available: " + known + ")");
}

}  // namespace headbooth::display
