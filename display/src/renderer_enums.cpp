#include <string>

#include "headbooth/display/renderer.h"

namespace headbooth::display {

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
    return makeError("BadShading", "unknown shading '" + std::string(name) +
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
    return makeError("BadAntialias", "unknown anti-aliasing '" + std::string(name) +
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

}  // namespace headbooth::display
