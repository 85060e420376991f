#pragma once
// [display]: the booth screen (docs/architecture.md §7).

#include <string>

#include "headbooth/config/enum_names.h"
#include "headbooth/config/units.h"

namespace headbooth::config {

enum class Surface { Kms, Headless, None };
inline constexpr EnumTable<Surface, 3> kSurfaces{
    {{Surface::Kms, "kms"}, {Surface::Headless, "headless"}, {Surface::None, "none"}}};
constexpr std::string_view toString(Surface v) {
    return nameOf(kSurfaces, v);
}

enum class Shading { Unlit, Phong, Normalmap, Tsd };
inline constexpr EnumTable<Shading, 4> kShadings{{{Shading::Unlit, "unlit"},
                                                  {Shading::Phong, "phong"},
                                                  {Shading::Normalmap, "normalmap"},
                                                  {Shading::Tsd, "tsd"}}};
constexpr std::string_view toString(Shading v) {
    return nameOf(kShadings, v);
}

/// Edge anti-aliasing of the head (display/renderer.h Antialias).
enum class Antialias { Auto, Msaa, Fxaa, Off };
inline constexpr EnumTable<Antialias, 4> kAntialiases{{{Antialias::Auto, "auto"},
                                                       {Antialias::Msaa, "msaa"},
                                                       {Antialias::Fxaa, "fxaa"},
                                                       {Antialias::Off, "off"}}};
constexpr std::string_view toString(Antialias v) {
    return nameOf(kAntialiases, v);
}

struct TurntableConfig {
    double speed = 30.0;      ///< degrees per second
    double tilt = 10.0;       ///< degrees, camera above the head's equator
    double distance = 600.0;  ///< closest mm from the head centre (farther if the head would not fit)
};

/// Texts shown on the booth screens (UTF-8).
struct ScreenTexts {
    std::string idle = "Press the button to start";
    std::string countdown = "Look into the front camera";
    std::string processing = "Building your head...";
    std::string result = "That's you!";
    std::string error = "Something went wrong. Please try again.";
};

struct DisplayConfig {
    Surface surface = Surface::Kms;
    std::string connector = "auto";  ///< DRM connector name, e.g. "HDMI-A-1"
    std::string mode = "auto";       ///< "auto", "WIDTHxHEIGHT" or "WIDTHxHEIGHT@HZ"
    Shading shading = Shading::Tsd;
    Duration resultTime = std::chrono::seconds(20);
    Duration countdown = std::chrono::seconds(3);
    Antialias antialias = Antialias::Auto;
    int msaa = 4;
    std::string font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
    TurntableConfig turntable;
    ScreenTexts texts;
};

}  // namespace headbooth::config
