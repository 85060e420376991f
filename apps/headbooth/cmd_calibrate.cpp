// `headbooth calibrate background --camera front|profile|both`: photographs the empty booth with
// the configured cameras and flash (one rig capture, lit like the real photos) and stores the
// chosen camera's frame as its background plate in pipeline.detect.background_dir (default
// <storage.state_dir>/background). Every later capture of that camera gets the plate-difference
// silhouette (docs/detection.md).
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "command.h"
#include "headbooth/capture/from_config.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/detect/background_plate.h"

namespace headbooth::cli {
namespace {

namespace detect = headbooth::pipeline::detect;
namespace cap = headbooth::capture;

struct BackgroundArgs {
    std::string camera;
};

int fail(const std::string& code, const std::string& message, int exitCode) {
    std::cerr << "headbooth calibrate background: " << code << ": " << message << "\n";
    return exitCode;
}

int runBackground(const BackgroundArgs& a, const std::string& configPath) {
    config::Loaded loaded;
    try {
        loaded = config::load(configPath);
    } catch (const config::ConfigError& e) {
        return fail("BadConfig", e.what(), kExitUsage);
    }
    const config::Config& cfg = loaded.config;
    const std::vector<std::string> cameras = a.camera == "both"
                                                 ? std::vector<std::string>{"front", "profile"}
                                                 : std::vector<std::string>{a.camera};
    for (const std::string& c : cameras) {
        const config::CameraConfig& cc = c == "front" ? cfg.cameras.front : cfg.cameras.profile;
        if (cc.backend == config::CameraBackend::None)
            return fail("NoCamera",
                        "no " + c + " camera is configured (cameras." + c +
                            ".backend = \"none\"); set up the camera in the config first",
                        kExitUsage);
    }
    const std::string& dir = cfg.pipeline.detect.backgroundDir;
    // Refuse an unwritable plate directory before firing the flash: nothing to retake then.
    {
        std::error_code ec;
        std::filesystem::path probe = dir;
        while (!probe.empty() && !std::filesystem::exists(probe, ec)) probe = probe.parent_path();
        if (probe.empty()) probe = ".";
        const bool isDir = std::filesystem::is_directory(probe, ec);
        if (!isDir || ::access(probe.c_str(), W_OK) != 0)
            return fail("Unwritable",
                        "background plate directory " + dir + " cannot be created (" +
                            probe.string() +
                            (isDir ? " is not writable by this user" : " is not a directory") +
                            "); check storage.state_dir / pipeline.detect.background_dir and "
                            "their permissions",
                        kExitFailed);
    }

    auto setup = cap::buildCapture(cfg);
    if (!setup) return fail(setup.error().code, setup.error().message, kExitFailed);
    auto pair = setup->rig->capture();
    setup->rig->stop();
    if (!pair)
        return fail(pair.error().code,
                    "the capture failed, no plate stored: " + pair.error().message, kExitFailed);
    for (const std::string& c : cameras) {
        const cap::CapturedView& v = c == "front" ? pair->front : pair->profile;
        if (auto w = detect::storePlate(dir, c, v.image); !w)
            return fail(w.error().code, w.error().message, kExitFailed);
        std::cout << c << ": stored " << detect::platePath(dir, c) << " (" << v.image.width << "x"
                  << v.image.height << ", " << v.meta.backend << " " << v.meta.device
                  << ", brightness jump " << v.meta.brightnessJump << ")\n";
    }
    std::cout << "make sure nobody was in the picture; later captures of "
              << (cameras.size() > 1 ? "these cameras" : "this camera")
              << " are segmented against the plate\n";
    return kExitOk;
}

const RegisterCommand kCalibrate("calibrate", order::kCalibrate, [](CLI::App& app, Context& ctx) {
    auto* cal = app.add_subcommand("calibrate", "Calibrate the booth");
    cal->require_subcommand(1);
    auto args = std::make_shared<BackgroundArgs>();
    auto* bg = cal->add_subcommand(
        "background",
        "Photograph the empty booth (with the flash) and store it as the background plate of "
        "a camera, for the plate-difference head silhouette");
    bg->add_option("--camera", args->camera, "Camera whose plate to store")
        ->required()
        ->check(CLI::IsMember({"front", "profile", "both"}));
    bg->callback([args, &ctx] { ctx.exitCode = runBackground(*args, ctx.configPath); });
});

}  // namespace
}  // namespace headbooth::cli
