// Field table of [cameras.*] (headbooth/config/cameras.h).
#include "schema.h"

namespace headbooth::config::detail {
using namespace std::chrono_literals;

void describe(Schema<CamerasConfig>& s) {
    s.section("front", &CamerasConfig::front, "The front camera (looks along -Z at the face).");
    s.section("profile", &CamerasConfig::profile,
              "The profile camera (sees the side given by pipeline.profile_side).");
    s.section("profile_alt", &CamerasConfig::profileAlt,
              "Optional second profile camera on the other side; off while backend = \"none\".");
}

void describe(Schema<CameraConfig>& s) {
    s.field("backend", &CameraConfig::backend, "Camera driver; \"none\" disables the camera.")
        .names(kCameraBackends);
    s.field("device", &CameraConfig::device,
            "/dev/videoN, a name in /dev/v4l/by-id/ (v4l2) or a camera id (libcamera).");
    s.field("width", &CameraConfig::width, "Frame width.").range(16, 16384).unit("px");
    s.field("height", &CameraConfig::height, "Frame height.").range(16, 16384).unit("px");
    s.field("pixel_format", &CameraConfig::pixelFormat, "Pixel format requested from the camera.")
        .names(kPixelFormats);
    s.field("fps", &CameraConfig::fps, "Frame rate.").range(1, 240).unit("frames/s");
    s.field("buffers", &CameraConfig::buffers, "Driver buffers in the streaming queue.")
        .range(2, 32);
    s.field("grab_timeout", &CameraConfig::grabTimeout,
            "Longest wait for one frame before the camera is reopened.")
        .range(10ms, 60s);
    s.section("controls", &CameraConfig::controls, "Sensor controls (\"auto\" or a fixed value).");
    s.section("fixture", &CameraConfig::fixture,
              "The fixture backend: replay of a recorded sequence, with fault injection.");
    s.validate([](const CameraConfig& c, Checker& check) {
        if ((c.backend == CameraBackend::V4l2 || c.backend == CameraBackend::Libcamera) &&
            c.device.empty())
            check.fail("device",
                       "must be set when backend = \"" + std::string(toString(c.backend)) + "\"");
        if (c.backend == CameraBackend::Fixture && c.fixture.directory.empty())
            check.fail("fixture.directory", "must be set when backend = \"fixture\"");
    });
}

void describe(Schema<CameraControls>& s) {
    s.field("exposure", &CameraControls::exposure, "Exposure time.").range(10us, 1s);
    s.field("gain", &CameraControls::gain, "Analogue gain (1.0 = no gain).").range(1.0, 64.0);
    s.field("white_balance", &CameraControls::whiteBalance, "White balance colour temperature.")
        .range(1500, 15000)
        .unit("K");
}

void describe(Schema<CameraFixture>& s) {
    s.field("directory", &CameraFixture::directory,
            "Fixture directory (`headbooth fixtures synth`); frames from sequence/<camera>/.");
    s.field("stall_after", &CameraFixture::stallAfter,
            "Stop delivering frames after this many (0 = never).")
        .min(0);
    s.field("disconnect_after", &CameraFixture::disconnectAfter,
            "Report the device as gone after this many frames (0 = never).")
        .min(0);
    s.field("corrupt_every", &CameraFixture::corruptEvery,
            "Deliver every N-th frame corrupted (0 = never).")
        .min(0);
}

}  // namespace headbooth::config::detail
