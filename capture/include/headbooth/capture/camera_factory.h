#pragma once
// Cameras picked by name from configuration: "v4l2", "libcamera", "fixture".

#include <memory>
#include <string>

#include "headbooth/capture/camera.h"
#include "headbooth/capture/fixture_camera.h"
#include "headbooth/capture/flash_timeline.h"
#include "headbooth/capture/libcamera_camera.h"
#include "headbooth/capture/v4l2_camera.h"

namespace headbooth::capture {

struct CameraOptions {
    std::string role;              ///< "front", "profile" or "profile_alt"
    std::string backend = "v4l2";  ///< "v4l2", "libcamera" or "fixture"
    V4l2Options v4l2;
    LibcameraOptions libcamera;
    FixtureOptions fixture;
    Controls controls;  ///< applied once the camera is built (manual exposure, gain, WB)
};

/// Builds (does not open) the camera. `timeline` is where flash pulses are recorded; the fixture
/// backend needs it to show its flash frame when the (sim) flash fires.
/// Errors: InvalidArgument (unknown backend), Unsupported (libcamera not built in).
Result<std::unique_ptr<Camera>> makeCamera(const CameraOptions& options,
                                           std::shared_ptr<FlashTimeline> timeline = nullptr);

}  // namespace headbooth::capture
