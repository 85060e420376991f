// Field table of [display] (headbooth/config/display.h).
#include <cctype>

#include "schema.h"

namespace headbooth::config::detail {
using namespace std::chrono_literals;
namespace {

/// "auto", "WIDTHxHEIGHT" or "WIDTHxHEIGHT@HZ" with positive numbers.
std::string checkMode(const std::string& mode) {
    if (mode == "auto") return "";
    const char* p = mode.c_str();
    auto number = [&p] {
        const char* start = p;
        while (std::isdigit(static_cast<unsigned char>(*p)) != 0) ++p;
        return p != start && *start != '0' && p - start <= 5;
    };
    bool ok = number() && *p++ == 'x' && number();
    if (ok && *p == '@') {
        ++p;
        ok = number();
    }
    ok = ok && *p == '\0';
    return ok ? ""
              : quote(mode) + " is not a mode (use \"auto\", \"1920x1080\" or \"1920x1080@60\")";
}

}  // namespace

void describe(Schema<DisplayConfig>& s) {
    s.field("surface", &DisplayConfig::surface,
            "Where frames go: the booth screen (DRM/KMS), offscreen (headless), or nowhere.")
        .names(kSurfaces);
    s.field("connector", &DisplayConfig::connector,
            "DRM connector, e.g. \"HDMI-A-1\", or \"auto\".")
        .check([](const std::string& v) { return v.empty() ? "must not be empty" : ""; });
    s.field("mode", &DisplayConfig::mode,
            "Video mode: \"auto\", \"1920x1080\" or \"1920x1080@60\".")
        .check(checkMode);
    s.field("shading", &DisplayConfig::shading,
            "Turntable shading: unlit, Phong, normal mapping, texture-space diffusion.")
        .names(kShadings);
    s.field("result_time", &DisplayConfig::resultTime, "How long the result turntable is shown.")
        .range(1s, 600s);
    s.field("countdown", &DisplayConfig::countdown, "Countdown between button press and capture.")
        .range(0s, 30s);
    s.field("antialias", &DisplayConfig::antialias,
            "Edge anti-aliasing: auto = FXAA on a software rasteriser (llvmpipe), MSAA on a GPU; "
            "msaa; fxaa (one post-process pass); off.")
        .names(kAntialiases);
    s.field("msaa", &DisplayConfig::msaa,
            "Multisample anti-aliasing samples when MSAA is used: 2, 4 or 8 with antialias = "
            "\"msaa\"; 0 = none (auto then uses FXAA).")
        .oneOf({0, 2, 4, 8});
    s.field("font", &DisplayConfig::font, "TrueType font of the screen texts.");
    s.validate([](const DisplayConfig& c, Checker& check) {
        if (c.antialias == Antialias::Msaa && c.msaa < 2)
            check.fail("msaa", "must be 2, 4 or 8 when antialias = \"msaa\"");
    });
    s.section("turntable", &DisplayConfig::turntable, "The rotating head on the result screen.");
    s.section("texts", &DisplayConfig::texts, "Texts of the booth screens (UTF-8).");
}

void describe(Schema<TurntableConfig>& s) {
    s.field("speed", &TurntableConfig::speed, "Rotation speed.").range(0.0, 360.0).unit("°/s");
    s.field("tilt", &TurntableConfig::tilt, "Camera elevation above the head's equator.")
        .range(-45.0, 45.0)
        .unit("°");
    s.field("distance", &TurntableConfig::distance,
            "Closest camera distance from the head centre: the camera stands farther back "
            "whenever the whole turning head would not fit between the result screen's texts.")
        .range(100.0, 5000.0)
        .unit("mm");
}

void describe(Schema<ScreenTexts>& s) {
    s.field("idle", &ScreenTexts::idle, "Idle screen, over the live preview.");
    s.field("countdown", &ScreenTexts::countdown, "Countdown screen.");
    s.field("processing", &ScreenTexts::processing, "While the head is being built.");
    s.field("result", &ScreenTexts::result, "Over the result turntable.");
    s.field("error", &ScreenTexts::error, "Error screen.");
}

}  // namespace headbooth::config::detail
