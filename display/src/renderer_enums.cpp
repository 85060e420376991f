#include <string>

#include "headbooth/display/renderer.h"

namespace headbooth::display {

Result<Shading> parseShading(std::string_view name) {
    if (auto s = config::valueOf(config::kShadings, name)) return *s;
    return makeError(Errc::BadOption, "unknown shading '" + std::string(name) + "' (expected " +
                                          config::nameList(config::kShadings) + ")");
}

Result<Antialias> parseAntialias(std::string_view name) {
    if (auto a = config::valueOf(config::kAntialiases, name)) return *a;
    return makeError(Errc::BadOption, "unknown anti-aliasing '" + std::string(name) +
                                          "' (expected " + config::nameList(config::kAntialiases) +
                                          ")");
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

}  // namespace headbooth::display
