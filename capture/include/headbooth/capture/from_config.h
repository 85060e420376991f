#pragma once
// The capture layer built from the daemon's configuration (config/: cameras, gpio, rig). This is
// the one place that knows both the TOML structs and the capture option structs.

#include <memory>
#include <optional>
#include <string>

#include "headbooth/capture/camera_factory.h"
#include "headbooth/capture/gpio.h"
#include "headbooth/capture/rig.h"
#include "headbooth/config/config.h"

namespace headbooth::capture {

/// One [cameras.<role>] table as backend options. Fixture cameras read
/// `fixture.directory`/sequence/<role> (or the directory itself when it holds a manifest).
CameraOptions cameraOptionsFromConfig(const config::CameraConfig& camera, const std::string& role);
/// [gpio] as GPIO options (button, flash and LED lines on `chip`); the flash width is
/// rig.flash_pulse.
GpioOptions gpioOptionsFromConfig(const config::GpioConfig& gpio, const config::RigConfig& rig);
/// [rig] and the cameras' grab timeouts as rig options.
RigOptions rigOptionsFromConfig(const config::Config& config);

/// Everything the daemon needs from the capture layer, built from one config.
struct CaptureSetup {
    std::unique_ptr<CaptureRig> rig;  ///< owns the cameras and the flash
    std::unique_ptr<Button> button;   ///< null when [gpio] backend = "none"
    std::unique_ptr<StatusLed> led;   ///< null without an LED line
    std::shared_ptr<SimGpio> sim;     ///< set for the sim backend (tests press the button)
    std::shared_ptr<FlashTimeline> timeline;
};

/// Builds cameras by backend name (roles with backend "none" are left out), the GPIO lines and
/// the rig. Nothing is opened yet (rig->start() does). Errors: InvalidArgument (a role missing,
/// no flash because gpio is "none"), NoDevice/Busy (GPIO), Unsupported (libcamera not built).
/// `rig` replaces rigOptionsFromConfig(config) (the CLI's overrides).
Result<CaptureSetup> buildCapture(const config::Config& config,
                                  std::optional<RigOptions> rig = std::nullopt);

}  // namespace headbooth::capture
