// `headbooth process`: a front + profile pair (or a session / fixture directory) in, a textured
// head out — exports, texture.png, normal.png, report.json and optionally a turntable contact
// sheet (docs/report.md, docs/cli.md).
//
// Outputs go to a hidden staging directory inside --out and are renamed into place only once
// all of them are complete, report.json last; a failed run leaves only report.json (with
// "error") in --out and, once detection ran, the two overlays that show why; never a partial
// model file.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.h"
#include "headbooth/config/config.h"
#include "headbooth/display/contact_sheet.h"
#include "headbooth/display/renderer.h"
#include "headbooth/display/surface.h"
#include "headbooth/pipeline/pipeline.h"
#include "pair_inputs.h"

namespace headbooth::cli {
namespace {

namespace fs = std::filesystem;
namespace core = pipeline::core;
using json = nlohmann::json;

struct ProcessArgs {
    std::string front, profile, profileAlt, side, out = "headbooth-out", formats;
    std::string session, fixture;
    bool preview = false;
};

/// Turntable contact sheet (8 views, 4 columns, 320×240 tiles) rendered headless with tsd.
Result<void> writeContactSheet(const core::HeadModel& model, const std::string& path) {
    auto sheet = display::renderContactSheet(model, 640, 480);
    if (!sheet) return sheet.error();
    return core::writeImage(path, *sheet);
}

/// overlay_front.png and overlay_profile.png of a run into `dir`, listed in the report's
/// "outputs" (nothing when the run stopped before detection).
Result<void> writeOverlays(pipeline::RunOutput& result, const fs::path& dir) {
    if (result.overlayFront.empty()) return {};
    for (const auto& [key, image] : {std::pair{"overlay_front", &result.overlayFront},
                                     std::pair{"overlay_profile", &result.overlayProfile}}) {
        const std::string name = std::string(key) + ".png";
        if (auto w = core::writeImage((dir / name).string(), *image); !w) return w;
        result.report["outputs"][key] = name;
    }
    return {};
}

std::string uniqueSuffix() {
    std::random_device rd;
    std::ostringstream s;
    s << std::hex << rd() << rd();
    return s.str();
}

/// Moves every file of `staging` into `out` (report.json last) and removes `staging`.
Result<std::vector<std::string>> commit(const fs::path& staging, const fs::path& out) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(staging))
        if (e.path().filename() != "report.json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    files.push_back(staging / "report.json");
    std::vector<std::string> names;
    for (const auto& f : files) {
        std::error_code ec;
        fs::rename(f, out / f.filename(), ec);
        if (ec)
            return makeError(Errc::WriteFailed, (out / f.filename()).string() + ": " + ec.message());
        names.push_back(f.filename().string());
    }
    std::error_code ec;
    fs::remove_all(staging, ec);
    return names;
}

int run(const ProcessArgs& a, const Context& ctx) {
    const fs::path out = a.out;
    pipeline::PipelineInputs in;
    pipeline::RunOptions opt;
    std::string hash;
    core::Image8 gtTexture;

    // A failure report goes straight to --out (nothing else is written there).
    auto failEarly = [&](const Error& e, const std::string& stage, int code) {
        std::cerr << "headbooth process: " << e.code << ": " << e.message << "\n";
        std::error_code ec;
        fs::create_directories(out, ec);
        if (!ec) {
            if (auto w = pipeline::writeReport(out.string(),
                                               pipeline::failureReport(e, stage, hash, in));
                !w)
                std::cerr << "headbooth process: " << w.error().message << "\n";
        }
        return code;
    };

    const int forms = int(!a.front.empty() || !a.profile.empty()) + int(!a.session.empty()) +
                      int(!a.fixture.empty());
    if (forms != 1)
        return failEarly(makeError(Errc::BadInput,
                                   "give either --front and --profile, or --session "
                                   "DIR, or --fixture DIR"),
                         "input", kExitUsage);
    if (!a.session.empty()) {
        if (auto e = inputsFromDirectory(a.session, "capture.json", in))
            return failEarly(*e, "input", kExitUsage);
        opt.sessionId = fs::path(a.session).filename().string();
    } else if (!a.fixture.empty()) {
        if (auto e = inputsFromDirectory(a.fixture, "fixture.json", in))
            return failEarly(*e, "input", kExitUsage);
        // The fixture's ground truth lets the run score its texture (PSNR/SSIM in the report).
        auto gt = core::readImage((fs::path(a.fixture) / "gt/texture.png").string());
        if (gt) gtTexture = std::move(*gt);
    } else {
        if (a.front.empty() || a.profile.empty())
            return failEarly(makeError(Errc::BadInput, "--front and --profile are both required"),
                             "input", kExitUsage);
        in.front = a.front;
        in.profile = a.profile;
        in.profileAlt = a.profileAlt;
    }
    if (!a.side.empty())
        in.profileSide = a.side == "right" ? core::ProfileSide::Right : core::ProfileSide::Left;
    if (!gtTexture.data.empty()) opt.groundTruthTexture = &gtTexture;

    config::Loaded loaded;
    try {
        loaded = config::load(ctx.configPath);
    } catch (const config::ConfigError& e) {
        return failEarly(makeError(Errc::BadConfig, e.what()), "config", kExitUsage);
    }
    hash = pipeline::configHash(loaded.config.pipeline);
    if (!a.formats.empty()) {
        std::vector<config::ExportFormat> fmts;
        std::stringstream ss(a.formats);
        for (std::string f; std::getline(ss, f, ',');) {
            if (f == "glb")
                fmts.push_back(config::ExportFormat::Glb);
            else if (f == "dae")
                fmts.push_back(config::ExportFormat::Dae);
            else if (f == "obj")
                fmts.push_back(config::ExportFormat::Obj);
            else
                return failEarly(
                    makeError(Errc::BadInput, "--formats: '" + f + "' is not one of glb, dae, obj"),
                    "input", kExitUsage);
        }
        opt.formats = fmts;
    }

    // The photographs' headers are checked before the models load (seconds), so a typo in a
    // path or a broken file is refused at once; the pipeline still decodes and checks them.
    const struct {
        const char* role;
        const std::string& path;
    } photos[] = {{"front", in.front},
                  {"profile", in.profile},
                  {"second profile", in.profileAlt},
                  {"front ambient", in.frontAmbient},
                  {"profile ambient", in.profileAmbient}};
    for (const auto& p : photos) {
        if (p.path.empty()) continue;
        if (auto h = core::probeImage(p.path, loaded.config.pipeline.maxInputPixels); !h) {
            std::string msg = h.error().message;
            if (msg.find(p.path) == std::string::npos) msg = p.path + ": " + msg;
            return failEarly(makeError(h.error().code, std::string(p.role) + " photograph " + msg),
                             "decode", kExitUsage);
        }
    }

    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) {
        std::cerr << "headbooth process: cannot create --out " << out << ": " << ec.message()
                  << "\n";
        return kExitUsage;
    }
    const fs::path staging = out / (".staging-" + uniqueSuffix());
    fs::create_directory(staging, ec);
    if (ec) {
        std::cerr << "headbooth process: cannot write in --out " << out << ": " << ec.message()
                  << "\n";
        return kExitUsage;
    }
    struct Cleanup {
        fs::path dir;
        ~Cleanup() {
            std::error_code e;
            fs::remove_all(dir, e);
        }
    } cleanup{staging};

    auto pipe = pipeline::Pipeline::create(loaded.config.pipeline);
    if (!pipe) return failEarly(pipe.error(), "model_load", kExitFailed);
    opt.progress = [](std::string_view stage, double fraction) {
        if (fraction == 0.0) std::cerr << "  " << stage << "...\n";
    };
    opt.overlays = true;
    auto result = (*pipe)->run(in, opt, staging.string());
    for (const auto& w : result.report["warnings"])
        std::cerr << "warning: " << w["code"].get<std::string>() << ": "
                  << w["message"].get<std::string>() << "\n";
    if (!result.ok) {
        // Drop everything staged; only the report (with the error) and the overlays that show
        // why reach --out.
        fs::remove_all(staging, ec);
        std::cerr << "headbooth process: " << result.error->code << ": " << result.error->message
                  << "\n";
        if (auto w = writeOverlays(result, out); !w)
            std::cerr << "headbooth process: " << w.error().message << "\n";
        else if (!result.overlayFront.empty())
            std::cerr << "headbooth process: why: " << (out / "overlay_front.png").string() << ", "
                      << (out / "overlay_profile.png").string() << "\n";
        if (auto w = pipeline::writeReport(out.string(), result.report); !w)
            std::cerr << "headbooth process: " << w.error().message << "\n";
        return result.inputError ? kExitUsage : kExitFailed;
    }
    if (auto w = writeOverlays(result, staging); !w) {
        std::cerr << "headbooth process: " << w.error().message << "\n";
        return kExitFailed;
    }
    if (a.preview) {
        const auto t0 = std::chrono::steady_clock::now();
        if (auto p = writeContactSheet(result.model, (staging / "preview.png").string()); p) {
            result.report["outputs"]["preview"] = "preview.png";
            result.report["timings_ms"]["preview"] =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                    .count();
        } else {
            std::error_code e2;
            fs::remove(staging / "preview.png", e2);
            result.report["warnings"].push_back(
                {{"code", Errc::PreviewFailed},
                 {"message", "no contact sheet: " + errcName(p.error().code) + ": " + p.error().message},
                 {"stage", "preview"}});
            std::cerr << "warning: PreviewFailed: " << p.error().message << "\n";
        }
    }
    if (auto w = pipeline::writeReport(staging.string(), result.report); !w) {
        std::cerr << "headbooth process: " << w.error().message << "\n";
        return kExitFailed;
    }
    auto names = commit(staging, out);
    if (!names) {
        std::cerr << "headbooth process: " << names.error().message << "\n";
        return kExitFailed;
    }
    const auto& t = result.report["timings_ms"];
    std::cout << "processed in " << static_cast<int>(t["total"].get<double>()) << " ms (models "
              << static_cast<int>((*pipe)->modelLoadMs()) << " ms); wrote to " << out.string()
              << ":\n";
    for (const auto& n : *names) std::cout << "  " << n << "\n";
    return kExitOk;
}

const RegisterCommand reg("process", order::kProcess, [](CLI::App& parent, Context& ctx) {
    auto a = std::make_shared<ProcessArgs>();
    CLI::App* cmd =
        parent.add_subcommand("process",
                              "Turn a front + profile photo pair into a textured 3D head (exports, "
                              "texture, report.json)");
    cmd->add_option("--front", a->front, "Front photograph (PNG or JPEG)");
    cmd->add_option("--profile", a->profile, "Profile photograph (PNG or JPEG)");
    cmd->add_option("--profile-alt", a->profileAlt,
                    "Second profile photograph, of the other side (optional)");
    cmd->add_option("--profile-side", a->side,
                    "Side of the subject the profile camera sees (default: pipeline.profile_side)")
        ->check(CLI::IsMember({"left", "right"}));
    cmd->add_option("--session", a->session,
                    "Session directory (capture.json naming the images, docs/report.md)");
    cmd->add_option("--fixture", a->fixture,
                    "Fixture directory of `headbooth fixtures synth` (scores the texture "
                    "against its ground truth)");
    cmd->add_option("--out", a->out, "Output directory (created; default headbooth-out)");
    cmd->add_option("--formats", a->formats,
                    "Comma-separated export formats: glb, dae, obj (default: "
                    "pipeline.export.formats)");
    cmd->add_flag("--preview", a->preview,
                  "Also render a turntable contact sheet (preview.png) headless");
    cmd->callback([a, &ctx] { ctx.exitCode = run(*a, ctx); });
});

}  // namespace
}  // namespace headbooth::cli
