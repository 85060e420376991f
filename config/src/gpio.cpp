// Field table of [gpio] (headbooth/config/gpio.h).
#include "schema.h"

namespace headbooth::config::detail {
using namespace std::chrono_literals;

void describe(Schema<GpioConfig>& s) {
    s.field("backend", &GpioConfig::backend,
            "GPIO driver: libgpiod (real lines), sim (tests press the button), none.")
        .names(kGpioBackends);
    s.field("chip", &GpioConfig::chip, "GPIO chip: name, label or /dev/gpiochipN path.")
        .check([](const std::string& v) { return v.empty() ? "must not be empty" : ""; });
    s.section("button", &GpioConfig::button, "The capture button (input, edge events).");
    s.section("flash", &GpioConfig::flash, "The flash trigger (output, pulsed by the rig).");
    s.section("led", &GpioConfig::led, "The status LED (output).");
}

void describe(Schema<GpioButtonConfig>& s) {
    s.field("line", &GpioButtonConfig::line, "Line offset (17) or line name (\"GPIO17\").");
    s.field("active_low", &GpioButtonConfig::activeLow, "Pressed reads as low.");
    s.field("bias", &GpioButtonConfig::bias, "Pull resistor.").names(kGpioBiases);
    s.field("debounce", &GpioButtonConfig::debounce, "Ignore edges closer than this.")
        .range(0s, 1s);
    s.field("long_press", &GpioButtonConfig::longPress, "Hold time that counts as a long press.")
        .range(100ms, 60s);
}

void describe(Schema<GpioFlashConfig>& s) {
    s.field("line", &GpioFlashConfig::line, "Line offset or line name.");
    s.field("active_low", &GpioFlashConfig::activeLow, "The flash fires on a low level.");
}

void describe(Schema<GpioLedConfig>& s) {
    s.field("line", &GpioLedConfig::line, "Line offset or line name.").autoWord("none");
    s.field("active_low", &GpioLedConfig::activeLow, "The LED lights on a low level.");
}

}  // namespace headbooth::config::detail
