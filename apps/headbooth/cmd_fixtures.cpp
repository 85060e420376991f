// `headbooth fixtures synth`: synthetic ground-truth fixtures (docs/fixtures.md).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <tuple>
#include <utility>

#include "command.h"
#include "headbooth/pipeline/synth/calibration_target.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"

namespace headbooth::cli {
namespace {

struct SynthArgs {
    std::uint64_t seed = 1;
    std::string out;
    std::string size = "1600x1200";
    std::string camera = "ortho";
    std::string profileSide = "left";
    bool bothProfiles = false;
    int jpegQuality = 0;
    bool profilePanel = false;
    bool collar = false;
    double cameraPitchDeg = 0.0;
    bool force = false;
    bool darkHair = false, darkBackdrop = false, curtainFolds = false, flashFalloff = false;
    double yawDeg = 0.0;
};

int runSynth(const SynthArgs& a) {
    namespace synth = headbooth::pipeline::synth;
    synth::FixtureOptions o;
    o.seed = a.seed;
    const auto size = parseAxB(a.size);
    if (!size) {
        std::cerr << "headbooth fixtures synth: --size '" << a.size
                  << "' is not WIDTHxHEIGHT (for example 1600x1200)\n";
        return kExitUsage;
    }
    std::tie(o.width, o.height) = *size;
    o.camera = a.camera == "pinhole" ? pipeline::core::Projection::Pinhole
                                     : pipeline::core::Projection::Orthographic;
    o.profileSide = a.profileSide == "right" ? pipeline::core::ProfileSide::Right
                                             : pipeline::core::ProfileSide::Left;
    o.bothProfiles = a.bothProfiles;
    o.jpegQuality = a.jpegQuality;
    o.profilePanel = a.profilePanel;
    o.collar = a.collar;
    o.cameraPitchDeg = a.cameraPitchDeg;
    o.force = a.force;
    o.darkHair = a.darkHair;
    o.darkBackdrop = a.darkBackdrop;
    o.curtainFolds = a.curtainFolds;
    o.flashFalloff = a.flashFalloff;
    o.yawDeg = a.yawDeg;
    if (auto v = synth::validate(o); !v) {
        std::cerr << "headbooth fixtures synth: " << v.error().message << "\n";
        return kExitUsage;
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto tpl = synth::builtinTemplateSource();
    if (!tpl) {
        std::cerr << "headbooth fixtures synth: template: " << tpl.error().message << "\n";
        return kExitFailed;
    }
    auto r = synth::writeFixture(*tpl, o, a.out);
    if (!r) {
        std::cerr << "headbooth fixtures synth: " << r.error().message << "\n";
        const auto& c = r.error().code;
        return (c == Errc::OutputNotEmpty || c == Errc::OutputNotDirectory || c == Errc::BadSize ||
                c == Errc::BadQuality)
                   ? kExitUsage
                   : kExitFailed;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("wrote %zu files to %s (seed %llu, %dx%d, %s) in %.1f s\n", r->files.size(),
                a.out.c_str(), static_cast<unsigned long long>(a.seed), o.width, o.height,
                a.camera.c_str(), s);
    return kExitOk;
}

struct TargetArgs {
    std::uint64_t seed = 1;
    std::string out;
    std::string size = "1600x1200";
    std::string profileSide = "left";
    int poses = 10;
    std::string board = "9x6";
    double squareMm = 30;
    bool force = false;
};

int runTarget(const TargetArgs& a) {
    namespace synth = headbooth::pipeline::synth;
    synth::CalibrationTargetOptions o;
    o.seed = a.seed;
    const auto size = parseAxB(a.size);
    if (!size) {
        std::cerr << "headbooth fixtures calibration-target: --size '" << a.size
                  << "' is not WIDTHxHEIGHT (for example 1600x1200)\n";
        return kExitUsage;
    }
    std::tie(o.width, o.height) = *size;
    const auto board = parseAxB(a.board);
    if (!board) {
        std::cerr << "headbooth fixtures calibration-target: --board '" << a.board
                  << "' is not COLSxROWS of inner corners (for example 9x6)\n";
        return kExitUsage;
    }
    std::tie(o.board.cornersX, o.board.cornersY) = *board;
    o.board.squareMm = a.squareMm;
    o.poses = a.poses;
    o.profileSide = a.profileSide == "right" ? pipeline::core::ProfileSide::Right
                                             : pipeline::core::ProfileSide::Left;
    const auto t0 = std::chrono::steady_clock::now();
    auto tpl = synth::builtinTemplateSource();
    if (!tpl) {
        std::cerr << "headbooth fixtures calibration-target: template: " << tpl.error().message
                  << "\n";
        return kExitFailed;
    }
    auto r = synth::writeCalibrationTarget(*tpl, o, a.out, a.force);
    if (!r) {
        std::cerr << "headbooth fixtures calibration-target: " << r.error().message << "\n";
        const auto& c = r.error().code;
        return (c == Errc::OutputNotEmpty || c == Errc::OutputNotDirectory || c == Errc::BadSize ||
                c == Errc::BadInput)
                   ? kExitUsage
                   : kExitFailed;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("wrote %d image pairs + target.json to %s (seed %llu, %dx%d, %s board) in %.1f s\n",
                o.poses, a.out.c_str(), static_cast<unsigned long long>(a.seed), o.width, o.height,
                a.board.c_str(), s);
    return kExitOk;
}

const RegisterCommand reg("fixtures", order::kFixtures, [](CLI::App& parent, Context& ctx) {
    CLI::App* group = parent.add_subcommand("fixtures", "Synthetic test data with ground truth");
    group->require_subcommand(1);
    auto args = std::make_shared<SynthArgs>();
    CLI::App* synth = group->add_subcommand(
        "synth",
        "Render a synthetic person (front + profile photographs, ambient frames, capture "
        "sequences) with ground-truth mesh, texture, landmarks, silhouettes and cameras");
    synth->add_option("--seed", args->seed, "Person and camera seed (same seed: identical files)")
        ->capture_default_str();
    synth->add_option("--out", args->out, "Output directory (created; must be empty)")->required();
    synth->add_option("--size", args->size, "Image size WIDTHxHEIGHT, each at least 256")
        ->capture_default_str();
    synth->add_option("--camera", args->camera, "Camera model")
        ->check(CLI::IsMember({"ortho", "pinhole"}))
        ->capture_default_str();
    synth
        ->add_option("--profile-side", args->profileSide,
                     "Side of the subject the profile camera sees")
        ->check(CLI::IsMember({"left", "right"}))
        ->capture_default_str();
    synth->add_flag("--both-profiles", args->bothProfiles,
                    "Also render the other side (profile_alt)");
    synth
        ->add_option("--jpeg-quality", args->jpegQuality,
                     "Write the photographs as JPEG at this quality (1..100) instead of PNG")
        ->check(CLI::Range(1, 100));
    synth->add_flag("--profile-panel", args->profilePanel,
                    "Hang a brighter, bluish panel behind the back of the head in the profile "
                    "views (as in real booths)");
    synth->add_flag("--collar", args->collar,
                    "Dress the profile views in a red garment joined to the neck "
                    "(hood, collar, shirt; as in real photographs)");
    synth
        ->add_option("--camera-pitch", args->cameraPitchDeg,
                     "Cameras above (+, looking down) or below (-, looking up) eye level, degrees")
        ->check(CLI::Range(-30.0, 30.0))
        ->capture_default_str();
    synth->add_flag("--force", args->force, "Write into a non-empty output directory");
    // Looks of real booth photographs (docs/fixtures.md "real looks").
    synth->add_flag("--dark-hair", args->darkHair, "Near-black hair");
    synth->add_flag("--dark-backdrop", args->darkBackdrop,
                    "A dark navy curtain behind the person instead of the grey wall");
    synth->add_flag("--curtain-folds", args->curtainFolds, "Vertical folds in the backdrop");
    synth->add_flag("--flash-falloff", args->flashFalloff,
                    "The flash on the backdrop peaks off-centre and falls off steeply");
    synth
        ->add_option("--yaw", args->yawDeg,
                     "Head turned by this many degrees (+ = towards the subject's left)")
        ->check(CLI::Range(-45.0, 45.0))
        ->capture_default_str();
    synth->callback([args, &ctx] { ctx.exitCode = runSynth(*args); });

    auto targs = std::make_shared<TargetArgs>();
    CLI::App* target = group->add_subcommand(
        "calibration-target",
        "Render a chessboard at several poses through the pinhole cameras of `fixtures synth "
        "--camera pinhole --seed S` (image pairs for `headbooth calibrate rig`, ground-truth "
        "cameras and board poses in target.json)");
    target->add_option("--seed", targs->seed, "Fixture seed whose cameras to use")
        ->capture_default_str();
    target->add_option("--out", targs->out, "Output directory (created; must be empty)")
        ->required();
    target->add_option("--size", targs->size, "Image size WIDTHxHEIGHT")->capture_default_str();
    target
        ->add_option("--profile-side", targs->profileSide,
                     "Side of the subject the profile camera sees")
        ->check(CLI::IsMember({"left", "right"}))
        ->capture_default_str();
    target->add_option("--poses", targs->poses, "Board poses (image pairs), 1..50")
        ->check(CLI::Range(1, 50))
        ->capture_default_str();
    target->add_option("--board", targs->board, "Inner corners COLSxROWS")->capture_default_str();
    target->add_option("--square-mm", targs->squareMm, "Side of a board square (mm)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    target->add_flag("--force", targs->force, "Write into a non-empty output directory");
    target->callback([targs, &ctx] { ctx.exitCode = runTarget(*targs); });
});

}  // namespace
}  // namespace headbooth::cli
