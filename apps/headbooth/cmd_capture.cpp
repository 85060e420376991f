// `headbooth capture --out DIR`: one flash-synchronised rig capture, written as a session-style
// directory (front.png, profile.png, *_ambient.png, capture.json). For setting a booth up.
#include <filesystem>
#include <iostream>
#include <optional>

#include "command.h"
#include "headbooth/capture/camera_factory.h"
#include "headbooth/capture/from_config.h"
#include "headbooth/capture/rig.h"

namespace headbooth::cli {
namespace {

namespace cap = headbooth::capture;

/// Options left unset come from the configuration's [rig] and [gpio] (--config).
struct CaptureArgs {
    std::string out;
    std::string fixture;
    std::vector<std::string> cameras;  // ROLE=BACKEND:DEVICE
    int width = 1600, height = 1200;
    std::string format = "auto";
    std::string gpio;  // empty: sim with fixture cameras only, else gpio.backend
    std::optional<std::string> flashLine;
    bool flashActiveLow = false;
    std::optional<int> flashWidthMs, settleMs, timeoutMs;
    std::optional<double> minJump, brightnessJump;
};

cap::LineSpec parseLine(const std::string& s, bool activeLow) {
    cap::LineSpec l;
    l.activeLow = activeLow;
    const auto colon = s.rfind(':');
    const std::string chip = colon == std::string::npos ? "" : s.substr(0, colon);
    const std::string rest = colon == std::string::npos ? s : s.substr(colon + 1);
    const bool numeric = !rest.empty() && rest.find_first_not_of("0123456789") == std::string::npos;
    l.chip = chip;
    if (numeric) {
        l.offset = std::stoi(rest);
        if (chip.empty()) l.chip = "gpiochip0";
    } else {
        l.name = rest;
    }
    return l;
}

int finish(const CaptureArgs& a, cap::CaptureRig& rig);

/// The configured rig (rig.settle_time, capture_timeout, retries, retry_delay, brightness_jump,
/// the grab timeout), with what the command line sets instead.
cap::RigOptions rigOptions(const CaptureArgs& a, const headbooth::config::Config& c) {
    cap::RigOptions ro = cap::rigOptionsFromConfig(c);
    if (a.settleMs) ro.settle = std::chrono::milliseconds(*a.settleMs);
    if (a.timeoutMs) ro.captureTimeout = std::chrono::milliseconds(*a.timeoutMs);
    if (a.minJump) ro.minBrightnessJump = *a.minJump;
    if (a.brightnessJump) ro.minRelativeJump = *a.brightnessJump;
    return ro;
}

/// No camera options given: the cameras, GPIO and rig of the configuration (--config), with
/// the command line's rig settings applied.
int runFromConfig(const CaptureArgs& a, headbooth::config::Config config) {
    if (a.flashWidthMs) config.rig.flashPulse = std::chrono::milliseconds(*a.flashWidthMs);
    auto setup = cap::buildCapture(config, rigOptions(a, config));
    if (!setup) {
        std::cerr << "headbooth capture: " << setup.error().code << ": " << setup.error().message
                  << "\n";
        return kExitFailed;
    }
    return finish(a, *setup->rig);
}

int runCapture(const CaptureArgs& a, const std::string& configPath) {
    headbooth::config::Config config;
    try {
        config = headbooth::config::load(configPath).config;
    } catch (const headbooth::config::ConfigError& e) {
        std::cerr << "headbooth capture: " << e.what() << "\n";
        return kExitUsage;
    }
    std::vector<cap::CameraOptions> opts;
    auto addFixture = [&](const std::string& role, const std::string& dir) {
        cap::CameraOptions o;
        o.role = role;
        o.backend = "fixture";
        o.fixture.path = dir;
        opts.push_back(o);
    };
    if (!a.fixture.empty()) {
        namespace fs = std::filesystem;
        for (const char* role : {"front", "profile", "profile_alt"}) {
            const fs::path dir = fs::path(a.fixture) / "sequence" / role;
            if (fs::exists(dir)) addFixture(role, dir.string());
        }
        if (opts.empty()) {
            std::cerr
                << "headbooth capture: " << a.fixture
                << " has no sequence/<camera>/ directories (see docs/architecture.md §12.2)\n";
            return kExitUsage;
        }
    }
    for (const std::string& spec : a.cameras) {
        const auto eq = spec.find('='), colon = spec.find(':', eq == std::string::npos ? 0 : eq);
        if (eq == std::string::npos || colon == std::string::npos) {
            std::cerr << "headbooth capture: --camera '" << spec
                      << "' must be ROLE=BACKEND:DEVICE, e.g. front=v4l2:/dev/video0\n";
            return kExitUsage;
        }
        cap::CameraOptions o;
        o.role = spec.substr(0, eq);
        o.backend = spec.substr(eq + 1, colon - eq - 1);
        const std::string dev = spec.substr(colon + 1);
        o.v4l2.device = dev;
        o.v4l2.width = o.libcamera.width = a.width;
        o.v4l2.height = o.libcamera.height = a.height;
        o.v4l2.format = a.format;
        o.libcamera.camera = dev;
        o.fixture.path = dev;
        std::erase_if(opts, [&](const cap::CameraOptions& x) { return x.role == o.role; });
        opts.push_back(o);
    }
    if (opts.empty()) return runFromConfig(a, config);
    const bool allFixture = std::all_of(opts.begin(), opts.end(), [](const cap::CameraOptions& o) {
        return o.backend == "fixture";
    });
    auto timeline = std::make_shared<cap::FlashTimeline>();
    // The configured flash line and pulse (gpio.flash, rig.flash_pulse); no button or LED.
    cap::GpioOptions g = cap::gpioOptionsFromConfig(config.gpio, config.rig);
    g.button.reset();
    g.led.reset();
    if (!a.gpio.empty())
        g.backend = a.gpio;
    else if (allFixture)
        g.backend = "sim";
    if (a.flashLine) g.flash = parseLine(*a.flashLine, a.flashActiveLow);
    if (a.flashActiveLow && g.flash) g.flash->activeLow = true;
    if (a.flashWidthMs) g.flashWidth = std::chrono::milliseconds(*a.flashWidthMs);
    auto gpio = cap::openGpio(g, timeline);
    if (!gpio) {
        std::cerr << "headbooth capture: flash: " << gpio.error().code << ": "
                  << gpio.error().message << "\n";
        return kExitFailed;
    }
    std::vector<cap::RigCamera> cams;
    for (const auto& o : opts) {
        auto c = cap::makeCamera(o, timeline);
        if (!c) {
            std::cerr << "headbooth capture: " << c.error().message << "\n";
            return kExitUsage;
        }
        cams.push_back({o.role, std::move(*c)});
    }
    const cap::RigOptions ro = rigOptions(a, config);
    auto rig = cap::CaptureRig::create(std::move(cams), std::move(gpio->flash), ro);
    if (!rig) {
        std::cerr << "headbooth capture: " << rig.error().message << "\n";
        return kExitUsage;
    }
    return finish(a, **rig);
}

int finish(const CaptureArgs& a, cap::CaptureRig& rig) {
    const cap::RigOptions& o = rig.options();
    std::printf("rig: settle %lld ms, flash pulse %.1f ms, jump >= %.1f and >= %.0f %%, %d "
                "retr%s, capture timeout %lld ms\n",
                static_cast<long long>(o.settle.count()), rig.flash().width().count() / 1000.0,
                o.minBrightnessJump, 100 * o.minRelativeJump, o.retries,
                o.retries == 1 ? "y" : "ies", static_cast<long long>(o.captureTimeout.count()));
    std::fflush(stdout);
    auto pair = rig.capture();
    if (!pair) {
        std::cerr << "headbooth capture: " << pair.error().code << ": " << pair.error().message
                  << "\n";
        return kExitFailed;
    }
    if (auto w = cap::writeCapture(a.out, *pair); !w) {
        std::cerr << "headbooth capture: " << w.error().message << "\n";
        return kExitFailed;
    }
    for (const cap::CapturedView* v : {&pair->front, &pair->profile}) {
        std::printf("%-8s %s %s, brightness jump %.1f\n", v->meta.role.c_str(),
                    v->meta.backend.c_str(), v->meta.device.c_str(), v->meta.brightnessJump);
    }
    if (pair->profileAlt)
        std::printf("%-8s %s %s, brightness jump %.1f\n", "profile_alt",
                    pair->profileAlt->meta.backend.c_str(), pair->profileAlt->meta.device.c_str(),
                    pair->profileAlt->meta.brightnessJump);
    std::cout << "wrote " << a.out << "/capture.json (" << pair->attempts << " flash attempt"
              << (pair->attempts > 1 ? "s" : "") << ")\n";
    return kExitOk;
}

const RegisterCommand kCapture("capture", order::kCapture, [](CLI::App& app, Context& ctx) {
    static CaptureArgs a;
    auto* cmd =
        app.add_subcommand("capture", "One flash-synchronised capture with the rig cameras");
    cmd->add_option("--out", a.out,
                    "Output directory (front.png, profile.png, *_ambient.png, capture.json)")
        ->required();
    cmd->add_option("--fixture", a.fixture,
                    "Fixture directory: replay DIR/sequence/{front,profile,profile_alt} "
                    "(without --fixture/--camera: the cameras, GPIO and rig of --config)");
    cmd->add_option("--camera", a.cameras,
                    "ROLE=BACKEND:DEVICE, e.g. front=v4l2:/dev/video0, profile=libcamera:0, "
                    "profile=fixture:DIR (repeatable; overrides --fixture per role)");
    cmd->add_option("--width", a.width, "Capture width")->capture_default_str();
    cmd->add_option("--height", a.height, "Capture height")->capture_default_str();
    cmd->add_option("--format", a.format, "V4L2 format: auto, mjpeg, yuyv")->capture_default_str();
    cmd->add_option("--gpio", a.gpio,
                    "GPIO backend: libgpiod or sim (default: sim for fixture cameras)");
    cmd->add_option("--flash-line", a.flashLine,
                    "Flash line: CHIP:OFFSET, CHIP:NAME or NAME (default: gpio.chip + "
                    "gpio.flash.line)");
    cmd->add_flag("--flash-active-low", a.flashActiveLow, "Flash trigger is active-low");
    cmd->add_option("--flash-width", a.flashWidthMs,
                    "Flash pulse width, ms (default: rig.flash_pulse)");
    cmd->add_option("--settle", a.settleMs,
                    "Auto exposure settle time before locking, ms (default: rig.settle_time)");
    cmd->add_option("--timeout", a.timeoutMs, "Capture timeout, ms (default: rig.capture_timeout)");
    cmd->add_option("--min-jump", a.minJump,
                    "Minimum absolute flash brightness jump over ambient, 0..255 (default: 2)");
    cmd->add_option("--brightness-jump", a.brightnessJump,
                    "Minimum relative flash brightness jump, 0.2 = +20 % (default: "
                    "rig.brightness_jump)");
    cmd->callback([&ctx] { ctx.exitCode = runCapture(a, ctx.configPath); });
});

}  // namespace
}  // namespace headbooth::cli
