// `headbooth detect`: run the detect stage on a photo pair and write detect.json plus one
// overlay PNG per view (docs/detection.md).
#include <filesystem>
#include <fstream>
#include <iostream>

#include "command.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/detect/detect.h"

namespace headbooth::cli {

namespace {

namespace detect = headbooth::pipeline::detect;
namespace core = headbooth::pipeline::core;

struct DetectOptions {
    std::string front, profile, frontPlate, profilePlate, out;
    std::string side = "left";
    std::string detector = "auto";
};

// Input files and bad photos are the operator's to fix (exit 2); anything else failed (1).
int exitFor(const Error& e) {
    static const char* inputCodes[] = {"NotFound",     "CorruptImage",     "TooLarge",
                                       "Unreadable",   "NoFace",           "AmbiguousFace",
                                       "FaceCut",      "WrongProfileSide", "NoHead",
                                       "UniformImage", "ImageTooSmall",    "PlateMismatch"};
    for (const char* c : inputCodes)
        if (e.code == c) return kExitUsage;
    return kExitFailed;
}

int run(const DetectOptions& o) {
    auto fail = [](const Error& e) {
        std::cerr << "headbooth detect: " << e.code << ": " << e.message << "\n";
        return exitFor(e);
    };
    detect::DetectParams params;
    params.profileSide = *detect::profileSideFromString(o.side);
    params.detector = *detect::frontDetectorFromString(o.detector);

    auto front = core::readImage(o.front);
    if (!front) return fail(front.error());
    auto profile = core::readImage(o.profile);
    if (!profile) return fail(profile.error());
    Result<core::Image8> frontPlate = core::Image8{}, profilePlate = core::Image8{};
    if (!o.frontPlate.empty() && !(frontPlate = core::readImage(o.frontPlate)))
        return fail(frontPlate.error());
    if (!o.profilePlate.empty() && !(profilePlate = core::readImage(o.profilePlate)))
        return fail(profilePlate.error());

    detect::DetectInput in;
    in.front = &*front;
    in.profile = &*profile;
    in.frontPlate = o.frontPlate.empty() ? nullptr : &*frontPlate;
    in.profilePlate = o.profilePlate.empty() ? nullptr : &*profilePlate;
    auto r = detect::detect(in, params);
    if (!r) return fail(r.error());

    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec) return fail(makeError("Unwritable", o.out + ": " + ec.message()));
    nlohmann::json j = detect::toJson(*r);
    j["inputs"] = {{"front", o.front}, {"profile", o.profile}};
    {
        const std::string path = o.out + "/detect.json";
        std::ofstream f(path + ".tmp");
        f << j.dump(2) << "\n";
        f.close();
        if (!f) return fail(makeError("Unwritable", path + ": cannot write"));
        std::filesystem::rename(path + ".tmp", path, ec);
        if (ec) return fail(makeError("Unwritable", path + ": " + ec.message()));
    }
    if (auto w = core::writeImage(o.out + "/overlay_front.png",
                                  detect::drawFrontOverlay(*front, r->front, r->frontSilhouette));
        !w)
        return fail(w.error());
    if (auto w = core::writeImage(
            o.out + "/overlay_profile.png",
            detect::drawProfileOverlay(*profile, r->profile, r->profileSilhouette));
        !w)
        return fail(w.error());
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
                    "left)")
        ->check(CLI::IsMember({"left", "right"}));
    cmd->add_option("--detector", opts->detector, "Front landmark detector")
        ->check(CLI::IsMember({"dlib", "classic", "auto"}));
    cmd->add_option("--front-plate", opts->frontPlate,
                    "Photo of the empty booth from the front camera (background plate)");
    cmd->add_option("--profile-plate", opts->profilePlate,
                    "Photo of the empty booth from the profile camera (background plate)");
    cmd->add_option("--out", opts->out, "Output directory (detect.json, overlay_*.png)")
        ->required();
    cmd->callback([opts, &ctx] { ctx.exitCode = run(*opts); });
});

}  // namespace

}  // namespace headbooth::cli
