// `headbooth calibrate rig`: both cameras' intrinsics and poses in one rig frame from a
// chessboard seen by both (image files, a directory of pairs, or captures of the configured
// cameras), stored at pipeline.fit.rig_file (default <storage.state_dir>/rig/rig.json); the
// pipeline then registers with these pinhole cameras (docs/fit.md).
// `headbooth calibrate background --camera front|profile|both`: photographs the empty booth with
// the configured cameras and flash (one rig capture, lit like the real photos) and stores the
// chosen camera's frame as its background plate in pipeline.detect.background_dir (default
// <storage.state_dir>/background). Every later capture of that camera gets the plate-difference
// silhouette (docs/detection.md).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <regex>
#include <thread>

#include "command.h"
#include "headbooth/capture/from_config.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/detect/background_plate.h"
#include "headbooth/pipeline/register/rig.h"

namespace headbooth::cli {
namespace {

namespace detect = headbooth::pipeline::detect;
namespace cap = headbooth::capture;

struct BackgroundArgs {
    std::string camera;
};

int fail(Errc code, const std::string& message, int exitCode) {
    std::cerr << "headbooth calibrate background: " << code << ": " << message << "\n";
    return exitCode;
}

int runBackground(const BackgroundArgs& a, const std::string& configPath) {
    config::Loaded loaded;
    try {
        loaded = config::load(configPath);
    } catch (const config::ConfigError& e) {
        return fail(Errc::BadConfig, e.what(), kExitUsage);
    }
    const config::Config& cfg = loaded.config;
    const std::vector<std::string> cameras = a.camera == "both"
                                                 ? std::vector<std::string>{"front", "profile"}
                                                 : std::vector<std::string>{a.camera};
    for (const std::string& c : cameras) {
        const config::CameraConfig& cc = c == "front" ? cfg.cameras.front : cfg.cameras.profile;
        if (cc.backend == config::CameraBackend::None)
            return fail(Errc::NoCamera,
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
            return fail(Errc::NotWritable,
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

namespace reg = headbooth::pipeline::registration;
namespace core = headbooth::pipeline::core;

struct RigArgs {
    std::vector<std::string> frontImages, profileImages;
    std::string pairsDir;
    int captures = 0;
    double intervalS = 3.0;
    std::string saveDir;
    std::string board = "9x6";
    double squareMm = 30.0;
    std::string profileSide;
    std::string out;
    int minPairs = 4;
};

int failRig(Errc code, const std::string& message, int exitCode) {
    std::cerr << "headbooth calibrate rig: " << code << ": " << message << "\n";
    return exitCode;
}

/// front_<key>.<ext> ↔ profile_<key>.<ext> in `dir`, sorted by key.
Result<std::vector<std::pair<std::string, std::string>>> pairsIn(const std::string& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return makeError(Errc::NotFound, "--pairs " + dir + " is not a directory");
    const std::regex re(R"(^(front|profile)_(.+)\.(png|jpg|jpeg|PNG|JPG|JPEG)$)");
    std::map<std::string, std::pair<std::string, std::string>> byKey;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        std::smatch m;
        if (!std::regex_match(name, m, re)) continue;
        auto& slot = byKey[m[2]];
        (m[1] == "front" ? slot.first : slot.second) = e.path().string();
    }
    std::vector<std::pair<std::string, std::string>> out;
    std::string unpaired;
    for (const auto& [key, p] : byKey) {
        if (p.first.empty() || p.second.empty()) {
            unpaired += (unpaired.empty() ? "" : ", ") + (p.first.empty() ? p.second : p.first);
            continue;
        }
        out.push_back(p);
    }
    if (!unpaired.empty())
        std::cerr << "headbooth calibrate rig: warning: no partner for " << unpaired << "\n";
    if (out.empty())
        return makeError(Errc::NotFound,
                         "--pairs " + dir + ": no front_<N>.png / profile_<N>.png pairs found");
    return out;
}

int runRig(const RigArgs& a, const std::string& configPath) {
    config::Loaded loaded;
    try {
        loaded = config::load(configPath);
    } catch (const config::ConfigError& e) {
        return failRig(Errc::BadConfig, e.what(), kExitUsage);
    }
    const config::Config& cfg = loaded.config;
    reg::CalibrateParams params;
    const std::regex boardRe(R"(^\s*(\d{1,3})\s*[xX]\s*(\d{1,3})\s*$)");
    std::smatch m;
    if (!std::regex_match(a.board, m, boardRe))
        return failRig(Errc::BadInput,
                       "--board '" + a.board + "' is not COLSxROWS of inner corners (e.g. 9x6)",
                       kExitUsage);
    params.board.cornersX = std::stoi(m[1]);
    params.board.cornersY = std::stoi(m[2]);
    params.board.squareMm = a.squareMm;
    params.minPairs = a.minPairs;
    const std::string side =
        a.profileSide.empty()
            ? (cfg.pipeline.profileSide == config::ProfileSide::Right ? "right" : "left")
            : a.profileSide;
    params.side = side == "right" ? core::ProfileSide::Right : core::ProfileSide::Left;
    const std::string out = a.out.empty() ? reg::rigFilePath(cfg) : a.out;
    if (out.empty())
        return failRig(Errc::NotWritable,
                       "no rig file path: pipeline.fit.rig_file and storage.state_dir are empty "
                       "(or give --out)",
                       kExitUsage);

    std::vector<reg::BoardPair> pairs;
    auto load = [](const std::string& path, core::Image8& img) -> Result<void> {
        auto r = core::readImage(path, true);
        if (!r) return r.error();  // the message names the file
        img = std::move(*r);
        return {};
    };
    std::vector<std::pair<std::string, std::string>> files;
    if (!a.pairsDir.empty() && (!a.frontImages.empty() || !a.profileImages.empty()))
        return failRig(Errc::BadInput,
                       "give either --pairs DIR or --front-images / --profile-images", kExitUsage);
    if (!a.pairsDir.empty()) {
        auto p = pairsIn(a.pairsDir);
        if (!p) return failRig(p.error().code, p.error().message, kExitUsage);
        files = *p;
    } else if (!a.frontImages.empty() || !a.profileImages.empty()) {
        if (a.frontImages.size() != a.profileImages.size())
            return failRig(Errc::BadInput,
                           std::to_string(a.frontImages.size()) + " front images but " +
                               std::to_string(a.profileImages.size()) +
                               " profile images; give them in pairs, in the same order",
                           kExitUsage);
        for (std::size_t i = 0; i < a.frontImages.size(); ++i)
            files.emplace_back(a.frontImages[i], a.profileImages[i]);
    }
    if (!files.empty()) {
        for (const auto& [f, p] : files) {
            reg::BoardPair bp;
            bp.frontName = f;
            bp.profileName = p;
            if (auto r = load(f, bp.front); !r)
                return failRig(r.error().code, r.error().message, kExitUsage);
            if (auto r = load(p, bp.profile); !r)
                return failRig(r.error().code, r.error().message, kExitUsage);
            pairs.push_back(std::move(bp));
        }
    } else {
        // From the configured cameras: `captures` flash captures, `interval` apart, while the
        // operator moves the board.
        const int n = a.captures > 0 ? a.captures : 10;
        for (const char* c : {"front", "profile"}) {
            const config::CameraConfig& cc =
                std::string(c) == "front" ? cfg.cameras.front : cfg.cameras.profile;
            if (cc.backend == config::CameraBackend::None)
                return failRig(Errc::NoCamera,
                               std::string("no ") + c + " camera is configured (cameras." + c +
                                   ".backend = \"none\"); give --pairs DIR or --front-images / "
                                   "--profile-images, or set up the camera",
                               kExitUsage);
        }
        auto setup = cap::buildCapture(cfg);
        if (!setup) return failRig(setup.error().code, setup.error().message, kExitFailed);
        for (int k = 0; k < n; ++k) {
            std::cout << "capture " << (k + 1) << " of " << n
                      << ": hold the board still where both cameras see it" << std::endl;
            auto pair = setup->rig->capture();
            if (!pair) {
                setup->rig->stop();
                return failRig(pair.error().code,
                               "capture " + std::to_string(k + 1) +
                                   " failed, no rig stored: " + pair.error().message,
                               kExitFailed);
            }
            reg::BoardPair bp;
            char num[16];
            std::snprintf(num, sizeof num, "%02d", k);
            bp.frontName = "capture " + std::to_string(k + 1) + " (front)";
            bp.profileName = "capture " + std::to_string(k + 1) + " (profile)";
            bp.front = pair->front.image;
            bp.profile = pair->profile.image;
            if (!a.saveDir.empty()) {
                std::filesystem::create_directories(a.saveDir);
                const std::string f = a.saveDir + "/front_" + num + ".png",
                                  p = a.saveDir + "/profile_" + num + ".png";
                if (auto w = core::writeImage(f, bp.front); !w)
                    return failRig(Errc::NotWritable, f + ": " + w.error().message, kExitFailed);
                if (auto w = core::writeImage(p, bp.profile); !w)
                    return failRig(Errc::NotWritable, p + ": " + w.error().message, kExitFailed);
                bp.frontName = f;
                bp.profileName = p;
            }
            pairs.push_back(std::move(bp));
            if (k + 1 < n)
                std::this_thread::sleep_for(std::chrono::milliseconds(
                    static_cast<long>(std::max(0.0, a.intervalS) * 1000)));
        }
        setup->rig->stop();
    }
    auto rig = reg::calibrateRig(pairs, params);
    if (!rig)
        return failRig(rig.error().code, rig.error().message,
                       rig.error().code == Errc::BadInput ? kExitUsage : kExitFailed);
    if (auto w = reg::storeRig(out, *rig); !w)
        return failRig(w.error().code, w.error().message, kExitFailed);
    const Eigen::Matrix3d Rrel = rig->profile.R;
    const double angle =
        std::acos(std::clamp(Rrel.col(2).dot(Eigen::Vector3d::UnitZ()), -1.0, 1.0)) * 180 /
        3.14159265358979323846;
    std::printf("board found in both images of %d of %zu pairs\n", rig->pairsUsed, pairs.size());
    for (const core::View* v : {&rig->front, &rig->profile})
        std::printf("%-7s fx %.1f fy %.1f cx %.1f cy %.1f px, reprojection RMS %.3f px\n",
                    v->name.c_str(), v->fx, v->fy, v->cx, v->cy,
                    v == &rig->front ? rig->frontRmsPx : rig->profileRmsPx);
    std::printf(
        "profile camera %.1f mm from the front camera, optical axes %.1f deg apart; "
        "stereo RMS %.3f px\n",
        rig->profile.centre().norm(), angle, rig->stereoRmsPx);
    std::printf("stored %s\n", out.c_str());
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

    auto ra = std::make_shared<RigArgs>();
    auto* rig = cal->add_subcommand(
        "rig",
        "Calibrate both cameras (intrinsics, poses in one rig frame) from a chessboard seen by "
        "both, and store the rig for pinhole registration");
    rig->add_option("--front-images", ra->frontImages, "Front camera images of the board");
    rig->add_option("--profile-images", ra->profileImages,
                    "Profile camera images, same order as --front-images");
    rig->add_option("--pairs", ra->pairsDir,
                    "Directory of front_<N>.png + profile_<N>.png pairs (e.g. `headbooth "
                    "fixtures calibration-target`)");
    rig->add_option("--captures", ra->captures,
                    "Without images: this many captures from the configured cameras (default 10)")
        ->check(CLI::Range(1, 100));
    rig->add_option("--interval", ra->intervalS, "Seconds between captures (move the board)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    rig->add_option("--save", ra->saveDir, "Also write the captured pairs into this directory");
    rig->add_option("--board", ra->board, "Chessboard inner corners COLSxROWS")
        ->capture_default_str();
    rig->add_option("--square-mm", ra->squareMm, "Side of one board square (mm)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    rig->add_option("--profile-side", ra->profileSide,
                    "Side the profile camera sees (default pipeline.profile_side)")
        ->check(CLI::IsMember({"left", "right"}));
    rig->add_option("--min-pairs", ra->minPairs, "Pairs with the board found in both images needed")
        ->check(CLI::Range(3, 100))
        ->capture_default_str();
    rig->add_option("--out", ra->out,
                    "Rig file to write (default pipeline.fit.rig_file, i.e. "
                    "<storage.state_dir>/rig/rig.json)");
    rig->callback([ra, &ctx] { ctx.exitCode = runRig(*ra, ctx.configPath); });
});

}  // namespace
}  // namespace headbooth::cli
