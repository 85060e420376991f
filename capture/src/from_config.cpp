#include "headbooth/capture/from_config.h"

#include <chrono>

namespace headbooth::capture {

namespace {
std::chrono::milliseconds toMs(config::Duration d) {
    return std::chrono::duration_cast<std::chrono::milliseconds>(d);
}

LineSpec lineSpec(const std::string& chip, const config::GpioLineRef& ref, bool activeLow) {
    LineSpec l;
    l.chip = chip;
    l.activeLow = activeLow;
    if (ref.offset) l.offset = static_cast<int>(*ref.offset);
    l.name = ref.name;
    return l;
}
}  // namespace

CameraOptions cameraOptionsFromConfig(const config::CameraConfig& c, const std::string& role) {
    CameraOptions o;
    o.role = role;
    o.backend = std::string(config::toString(c.backend));
    const std::string format = c.pixelFormat == config::PixelFormat::Yuyv ? "yuyv" : "mjpeg";
    o.v4l2.device = c.device;
    o.v4l2.width = c.width;
    o.v4l2.height = c.height;
    o.v4l2.format = format;
    o.v4l2.fps = c.fps;
    o.v4l2.buffers = c.buffers;
    o.libcamera.camera = c.device.empty() ? "0" : c.device;
    o.libcamera.width = c.width;
    o.libcamera.height = c.height;
    o.libcamera.format = c.pixelFormat == config::PixelFormat::Yuyv ? "yuyv" : "bgr";
    o.libcamera.buffers = c.buffers;
    o.libcamera.requestTimeout = toMs(c.grabTimeout);
    o.fixture.path = c.fixture.directory;
    o.fixture.camera = role;
    o.fixture.fps = c.fps;
    // Config writes 0 for "never"; the fixture options use -1.
    o.fixture.stallAfterFrames = c.fixture.stallAfter > 0 ? c.fixture.stallAfter : -1;
    o.fixture.disconnectAfterFrames =
        c.fixture.disconnectAfter > 0 ? c.fixture.disconnectAfter : -1;
    o.fixture.corruptEvery = c.fixture.corruptEvery;
    if (c.controls.exposure) {
        o.controls.autoExposure = false;
        o.controls.exposureUs = c.controls.exposure->count();
    }
    if (c.controls.gain) o.controls.analogueGain = *c.controls.gain;
    if (c.controls.whiteBalance) {
        o.controls.autoWhiteBalance = false;
        o.controls.colourTemperatureK = *c.controls.whiteBalance;
    }
    return o;
}

GpioOptions gpioOptionsFromConfig(const config::GpioConfig& g, const config::RigConfig& rig) {
    GpioOptions o;
    o.backend = std::string(config::toString(g.backend));
    o.button = lineSpec(g.chip, g.button.line, g.button.activeLow);
    switch (g.button.bias) {
        case config::GpioBias::AsIs:
            o.buttonBias = LineBias::AsIs;
            break;
        case config::GpioBias::Disabled:
            o.buttonBias = LineBias::Disabled;
            break;
        case config::GpioBias::PullUp:
            o.buttonBias = LineBias::PullUp;
            break;
        case config::GpioBias::PullDown:
            o.buttonBias = LineBias::PullDown;
            break;
    }
    o.debounce.debounce = g.button.debounce;
    o.debounce.longPress = g.button.longPress;
    o.flash = lineSpec(g.chip, g.flash.line, g.flash.activeLow);
    o.flashWidth = rig.flashPulse;
    if (g.led.line) o.led = lineSpec(g.chip, *g.led.line, g.led.activeLow);
    return o;
}

RigOptions rigOptionsFromConfig(const config::Config& c) {
    RigOptions o;
    o.settle = toMs(c.rig.settleTime);
    o.captureTimeout = toMs(c.rig.captureTimeout);
    o.retries = c.rig.retries;
    o.retryDelay = toMs(c.rig.retryDelay);
    // rig.brightness_jump is relative (0.2 = +20 % mean brightness); the absolute floor stays
    // at a couple of grey levels so a black frame over a black ambient never passes.
    o.minRelativeJump = c.rig.brightnessJump;
    o.minBrightnessJump = 2.0;
    auto grab = std::max(c.cameras.front.grabTimeout, c.cameras.profile.grabTimeout);
    o.frameTimeout = toMs(grab);
    return o;
}

Result<CaptureSetup> buildCapture(const config::Config& c, std::optional<RigOptions> rigOptions) {
    CaptureSetup s;
    s.timeline = std::make_shared<FlashTimeline>();
    if (c.gpio.backend == config::GpioBackend::None)
        return makeError(Errc::BadInput,
                         "gpio.backend = \"none\" leaves the rig without a flash; use "
                         "\"libgpiod\" or \"sim\"");
    auto gpio = openGpio(gpioOptionsFromConfig(c.gpio, c.rig), s.timeline);
    if (!gpio) return gpio.error();
    std::vector<RigCamera> cams;
    const std::pair<const char*, const config::CameraConfig*> roles[] = {
        {"front", &c.cameras.front},
        {"profile", &c.cameras.profile},
        {"profile_alt", &c.cameras.profileAlt}};
    for (const auto& [role, cfg] : roles) {
        if (cfg->backend == config::CameraBackend::None) continue;
        auto cam = makeCamera(cameraOptionsFromConfig(*cfg, role), s.timeline);
        if (!cam)
            return Error{cam.error().code,
                         std::string("cameras.") + role + ": " + cam.error().message};
        cams.push_back({role, std::move(*cam)});
    }
    auto rig = CaptureRig::create(std::move(cams), std::move(gpio->flash),
                                  rigOptions ? *rigOptions : rigOptionsFromConfig(c));
    if (!rig) return rig.error();
    s.rig = std::move(*rig);
    s.button = std::move(gpio->button);
    s.led = std::move(gpio->led);
    s.sim = gpio->sim;
    return s;
}

}  // namespace headbooth::capture
