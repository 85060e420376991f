#pragma once
// [cameras.front], [cameras.profile], [cameras.profile_alt]: one CameraConfig per camera role.
// Keys and defaults: docs/config.md (generated from config/src/cameras.cpp).

#include <optional>
#include <string>
#include <utility>

#include "headbooth/config/enum_names.h"
#include "headbooth/config/units.h"

namespace headbooth::config {

enum class CameraBackend { V4l2, Libcamera, Fixture, None };
inline constexpr EnumTable<CameraBackend, 4> kCameraBackends{
    {{CameraBackend::V4l2, "v4l2"},
     {CameraBackend::Libcamera, "libcamera"},
     {CameraBackend::Fixture, "fixture"},
     {CameraBackend::None, "none"}}};
constexpr std::string_view toString(CameraBackend v) {
    return nameOf(kCameraBackends, v);
}

enum class PixelFormat { Mjpeg, Yuyv };
inline constexpr EnumTable<PixelFormat, 2> kPixelFormats{
    {{PixelFormat::Mjpeg, "mjpeg"}, {PixelFormat::Yuyv, "yuyv"}}};
constexpr std::string_view toString(PixelFormat v) {
    return nameOf(kPixelFormats, v);
}

/// [cameras.<role>.controls]: sensor controls; nullopt means the camera's automatic mode.
/// The capture rig locks whatever automatic mode settled on before it fires the flash.
struct CameraControls {
    std::optional<Duration> exposure;  ///< manual exposure time, or auto
    std::optional<double> gain;        ///< analogue gain (1.0 = none), or auto
    std::optional<int> whiteBalance;   ///< colour temperature in kelvin, or auto
};

/// [cameras.<role>.fixture]: the `fixture` backend replays DIR/sequence/<role>/
/// (docs/architecture.md §12.2); the fault-injection counters make it misbehave on purpose (0 =
/// never).
struct CameraFixture {
    std::string directory;    ///< fixture directory written by `headbooth fixtures synth`
    int stallAfter = 0;       ///< stop delivering frames after this many (grab times out)
    int disconnectAfter = 0;  ///< report the device as gone (ENODEV) after this many frames
    int corruptEvery = 0;     ///< deliver every N-th frame with corrupt data
};

struct CameraConfig {
    CameraBackend backend = CameraBackend::V4l2;
    std::string device;  ///< /dev/videoN, a /dev/v4l/by-id/ name, or a libcamera camera id
    int width = 1600;
    int height = 1200;
    PixelFormat pixelFormat = PixelFormat::Mjpeg;
    int fps = 30;
    int buffers = 4;
    Duration grabTimeout = std::chrono::seconds(2);
    CameraControls controls;
    CameraFixture fixture;
};

/// [cameras]: the front camera, the profile camera and an optional second profile camera
/// (absent unless its backend is set to something other than "none").
struct CamerasConfig {
    CameraConfig front = withDevice("/dev/video0");
    CameraConfig profile = withDevice("/dev/video2");
    CameraConfig profileAlt = disabled();

  private:
    static CameraConfig withDevice(std::string device) {
        CameraConfig c;
        c.device = std::move(device);
        return c;
    }
    static CameraConfig disabled() {
        CameraConfig c;
        c.backend = CameraBackend::None;
        return c;
    }
};

}  // namespace headbooth::config
