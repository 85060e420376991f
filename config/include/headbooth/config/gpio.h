#pragma once
// [gpio]: the capture button, the flash trigger and the status LED (libgpiod or simulated).

#include <optional>
#include <string>

#include "headbooth/config/enum_names.h"
#include "headbooth/config/units.h"

namespace headbooth::config {

enum class GpioBackend { Libgpiod, Sim, None };
inline constexpr EnumTable<GpioBackend, 3> kGpioBackends{
    {{GpioBackend::Libgpiod, "libgpiod"}, {GpioBackend::Sim, "sim"}, {GpioBackend::None, "none"}}};
constexpr std::string_view toString(GpioBackend v) {
    return nameOf(kGpioBackends, v);
}

enum class GpioBias { AsIs, Disabled, PullUp, PullDown };
inline constexpr EnumTable<GpioBias, 4> kGpioBiases{{{GpioBias::AsIs, "as-is"},
                                                     {GpioBias::Disabled, "disabled"},
                                                     {GpioBias::PullUp, "pull-up"},
                                                     {GpioBias::PullDown, "pull-down"}}};
constexpr std::string_view toString(GpioBias v) {
    return nameOf(kGpioBiases, v);
}

/// A GPIO line on the chip, by offset (`17`) or by line name (`"GPIO17"`).
struct GpioLineRef {
    std::optional<unsigned> offset;  ///< set when given as a number
    std::string name;                ///< set when given as a string
    friend bool operator==(const GpioLineRef&, const GpioLineRef&) = default;
};

struct GpioButtonConfig {
    GpioLineRef line{17, {}};
    bool activeLow = true;  ///< pressed pulls the line to ground
    GpioBias bias = GpioBias::PullUp;
    Duration debounce = std::chrono::milliseconds(30);
    Duration longPress = std::chrono::seconds(3);
};

struct GpioFlashConfig {
    GpioLineRef line{27, {}};
    bool activeLow = false;
};

struct GpioLedConfig {
    std::optional<GpioLineRef> line = GpioLineRef{22, {}};  ///< nullopt: no LED
    bool activeLow = false;
};

struct GpioConfig {
    GpioBackend backend = GpioBackend::Libgpiod;
    std::string chip = "gpiochip0";  ///< chip name, label or /dev/gpiochipN path
    GpioButtonConfig button;
    GpioFlashConfig flash;
    GpioLedConfig led;
};

}  // namespace headbooth::config
