#include "daemon_impl.h"

#include <algorithm>
#include <cstdio>

namespace headbooth::booth::detail {

using namespace std::chrono_literals;

FlowSettings flowSettings(const config::Config& c) {
    FlowSettings s;
    s.countdownSeconds = static_cast<int>(
        std::chrono::duration_cast<std::chrono::seconds>(c.display.countdown).count());
    s.resultDuration =
        std::max(1s, std::chrono::duration_cast<std::chrono::seconds>(c.display.resultTime));
    s.pressDuringProcessing = c.booth.pressWhileProcessing == config::BusyPress::Queue
                                  ? PressPolicy::Queue
                                  : PressPolicy::Refuse;
    return s;
}

display::DisplayOptions displayOptions(const config::Config& c) {
    display::DisplayOptions o;
    o.surface = c.display.surface == config::Surface::Kms ? "kms" : "headless";
    const std::string& mode = c.display.mode;
    int w = 0, h = 0;
    if (mode != "auto" && std::sscanf(mode.c_str(), "%dx%d", &w, &h) == 2 && w > 0 && h > 0) {
        o.surfaceOptions.width = w;
        o.surfaceOptions.height = h;
        o.surfaceOptions.mode = mode;
    }
    if (c.display.connector != "auto") o.surfaceOptions.connector = c.display.connector;
    o.renderer.shading = c.display.shading;
    o.renderer.msaaSamples = c.display.msaa;
    o.renderer.antialias = c.display.antialias;
    o.renderer.fontPath = c.display.font;
    o.renderer.turntable.degreesPerSecond = c.display.turntable.speed;
    o.renderer.turntable.tiltDegrees = c.display.turntable.tilt;
    o.renderer.turntable.distanceMm = c.display.turntable.distance;
    auto& t = o.renderer.texts;
    t.idleInstructions = c.display.texts.idle;
    t.countdownHint = c.display.texts.countdown;
    t.processingTitle = c.display.texts.processing;
    t.resultTitle = c.display.texts.result;
    t.genericError.what = c.display.texts.error;
    // A headless surface is not a screen anyone watches: keep its CPU cost low.
    if (o.surface == "headless") o.maxFps = 10;
    return o;
}

}  // namespace headbooth::booth::detail
