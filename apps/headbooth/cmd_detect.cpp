// `headbooth detect`: run the detect stage on a photo pair and write detect.json plus one
// overlay PNG per view (docs/detection.md), also when detection fails.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "command.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/detect/background_plate.h"
#include "headbooth/pipeline/detect/detect.h"

namespace headbooth::cli {

namespace {

namespace detect = headbooth::pipeline::detect;
namespace core = headbooth::pipeline::core;

struct DetectOptions {
    std::string front, profile, frontPlate, profilePlate, out;
    std::string side;      // empty: pipeline.profile_side
    std::string detector;  // empty: pipeline.detect.detector
    bool noPlates = false;
};

// Input files and bad photos are the operator's to fix (exit 2); anything else failed (1).
int exitFor(const Error& e) {
    static constexpr Errc inputCodes[] = {
        Errc::NotFound, Errc::CorruptImage,  Errc::TooLarge,      Errc::Unreadable,
        Errc::NoFace,   Errc::AmbiguousFace, Errc::FaceCut,       Errc::WrongProfileSide,
        Errc::NoHead,   Errc::UniformImage,  Errc::ImageTooSmall, Errc::PlateMismatch};
    for (Errc c : inputCodes)
        if (e.code == c) return kExitUsage;
    return kExitFailed;
}

int run(const DetectOptions& o, const std::string& configPath) {
    auto fail = [](const Error& e) {
        std::cerr << "headbooth detect: " << e.code << ": " << e.message << "\n";
        return exitFor(e);
    };
    // [pipeline] of the config: detector, model files, profile side, stored background plates.
    config::Loaded loaded;
    try {
        loaded = config::load(configPath);
    } catch (const config::ConfigError& e) {
        std::cerr << "headbooth detect: BadConfig: " << e.what() << "\n";
        return kExitUsage;
    }
    const config::PipelineConfig& pc = loaded.config.pipeline;
    detect::DetectParams params = detect::paramsFromConfig(pc);
    // The options are checked against these names by the command line parser.
    if (!o.side.empty()) params.profileSide = *detect::profileSideFromString(o.side);
    if (!o.detector.empty()) params.detector = *detect::frontDetectorFromString(o.detector);

    auto front = core::readImage(o.front);
    if (!front) return fail(front.error());
    auto profile = core::readImage(o.profile);
    if (!profile) return fail(profile.error());
    // A plate given on the command line wins; else the stored one (calibrate background).
    core::Image8 plates[2];
    const core::Image8* use[2] = {nullptr, nullptr};
    const std::string* given[2] = {&o.frontPlate, &o.profilePlate};
    const char* cams[2] = {"front", "profile"};
    for (int i = 0; i < 2; ++i) {
        if (!given[i]->empty()) {
            auto p = core::readImage(*given[i]);
            if (!p) return fail(p.error());
            plates[i] = std::move(*p);
            use[i] = &plates[i];
        } else if (!o.noPlates) {
            auto p = detect::loadPlate(pc.detect.backgroundDir, cams[i]);
            if (!p) return fail(p.error());
            if (*p) {
                plates[i] = std::move(**p);
                use[i] = &plates[i];
                std::cerr << "note: " << cams[i] << " camera: using the stored background plate "
                          << detect::platePath(pc.detect.backgroundDir, cams[i]) << "\n";
            }
        }
    }

    detect::DetectInput in;
    in.front = &*front;
    in.profile = &*profile;
    in.frontPlate = use[0];
    in.profilePlate = use[1];
    // The overlays and detect.json are written also when detection fails: what was found
    // before the failure, with the reason in words, shows the operator why.
    detect::DetectionResult partial;
    auto r = detect::detect(in, params, &partial);
    const detect::DetectionResult& shown = r ? *r : partial;

    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec) return fail(makeError(Errc::NotWritable, o.out + ": " + ec.message()));
    nlohmann::json j =
        r ? detect::toJson(*r) : nlohmann::json{{"format", "headbooth-detect/1"}};
    if (!r) {
        j["error"] = {{"code", r.error().code}, {"message", r.error().message}};
        j["warnings"] = nlohmann::json::array();
        for (const auto& w : partial.warnings) j["warnings"].push_back(detect::toJson(w));
    }
    j["inputs"] = {{"front", o.front}, {"profile", o.profile}};
    for (int i = 0; i < 2; ++i)
        if (use[i])
            j["inputs"][std::string(cams[i]) + "_plate"] =
                given[i]->empty() ? detect::platePath(pc.detect.backgroundDir, cams[i]) : *given[i];
    {
        const std::string path = o.out + "/detect.json";
        std::ofstream f(path + ".tmp");
        f << j.dump(2) << "\n";
        f.close();
        if (!f) return fail(makeError(Errc::NotWritable, path + ": cannot write"));
        std::filesystem::rename(path + ".tmp", path, ec);
        if (ec) return fail(makeError(Errc::NotWritable, path + ": " + ec.message()));
    }
    const auto overlays =
        detect::drawOverlays(*front, *profile, shown, r ? nullptr : &r.error(), shown.warnings);
    for (const auto& [name, image] : {std::pair{"/overlay_front.png", &overlays.front},
                                      std::pair{"/overlay_profile.png", &overlays.profile}})
        if (auto w = core::writeImage(o.out + name, *image); !w) return fail(w.error());
    if (!r) {
        std::cerr << "wrote " << o.out << "/detect.json and the overlays (why: " << o.out
                  << "/overlay_*.png)\n";
        return fail(r.error());
    }
    for (const auto& w : r->warnings)
        std::cerr << "warning: " << w.code << ": " << w.message << "\n";
    std::cout << "front: " << r->front.detector << ", "
              << detect::toString(r->frontSilhouette.method)
              << " silhouette; profile: " << core::toString(r->profile.side) << ", "
              << r->profile.landmarks.size() << " landmarks; wrote " << o.out << "/detect.json\n";
    return kExitOk;
}

const RegisterCommand reg("detect", order::kDetect, [](CLI::App& parent, Context& ctx) {
    auto opts = std::make_shared<DetectOptions>();
    CLI::App* cmd = parent.add_subcommand(
        "detect", "Find the face, landmarks and head outline in a front + profile photo pair");
    cmd->add_option("--front", opts->front, "Front photograph (PNG or JPEG)")->required();
    cmd->add_option("--profile", opts->profile, "Profile photograph (PNG or JPEG)")->required();
    cmd->add_option("--profile-side", opts->side,
                    "Side of the subject the profile camera sees (nose towards image-left for "
                    "left; default pipeline.profile_side)")
        ->check(CLI::IsMember({"left", "right"}));
    cmd->add_option("--detector", opts->detector,
                    "Front landmark detector (default pipeline.detect.detector)")
        ->check(CLI::IsMember({"dlib", "classic", "auto"}));
    cmd->add_option("--front-plate", opts->frontPlate,
                    "Photo of the empty booth from the front camera (background plate; default: "
                    "the stored plate in pipeline.detect.background_dir, if any)");
    cmd->add_option("--profile-plate", opts->profilePlate,
                    "Photo of the empty booth from the profile camera (background plate)");
    cmd->add_flag("--no-plates", opts->noPlates,
                  "Ignore the plates stored by `headbooth calibrate background`");
    cmd->add_option("--out", opts->out, "Output directory (detect.json, overlay_*.png)")
        ->required();
    cmd->callback([opts, &ctx] { ctx.exitCode = run(*opts, ctx.configPath); });
});

}  // namespace

}  // namespace headbooth::cli
