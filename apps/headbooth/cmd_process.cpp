// `headbooth process`: a front + profile pair (or a session / fixture directory) in, a textured
// head out — exports, texture.png, normal.png, report.json and optionally a turntable contact
// sheet (docs/report.md, docs/cli.md).
//
// --out is replaced as a whole: the complete output set (or, for a failed run, only its
// report.json with "error" and, once detection ran, the two overlays that show why) is written to a
// hidden sibling directory and swapped with --out in one renameat2(RENAME_EXCHANGE), so --out never
// mixes files of two runs. An existing --out must be empty or a previous output set (it holds
// report.json); anything else is refused untouched.
#include <fcntl.h>
#include <stdio.h>  // renameat2, RENAME_EXCHANGE

#include <cerrno>
#include <chrono>
#include <cstring>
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
    bool textureDebug = false;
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

/// The next content of --out, built in a hidden sibling directory and swapped in by publish().
/// Dropped (with everything in it) unless published.
class OutputSet {
  public:
    /// Errors ("BadOutput", exit 2): --out is not a directory, or holds files but no report.json
    /// (so it is not a previous output set), or its parent cannot be written.
    static Result<std::unique_ptr<OutputSet>> begin(const fs::path& requested) {
        fs::path out = fs::absolute(requested).lexically_normal();
        if (!out.has_filename()) out = out.parent_path();  // "DIR/"
        std::error_code ec;
        const fs::file_status st = fs::symlink_status(out, ec);
        if (fs::exists(st)) {
            if (!fs::is_directory(st))
                return makeError(Errc::BadOutput, "--out " + out.string() + " is not a directory");
            const bool empty = fs::is_empty(out, ec);
            if (!empty && !fs::exists(fs::symlink_status(out / "report.json", ec)))
                return makeError(Errc::BadOutput,
                                 "--out " + out.string() +
                                     " holds files but is not a previous output (no "
                                     "report.json); it would be replaced as a whole, so give an "
                                     "empty or new directory");
        }
        fs::create_directories(out.parent_path(), ec);
        const fs::path staging =
            out.parent_path() / ("." + out.filename().string() + ".staging-" + uniqueSuffix());
        if (!fs::create_directory(staging, ec) || ec)
            return makeError(Errc::BadOutput, "cannot write next to --out " + out.string() + ": " +
                                                  (ec ? ec.message() : "exists"));
        return std::unique_ptr<OutputSet>(new OutputSet(out, staging));
    }
    ~OutputSet() {
        std::error_code ec;
        if (!published_) fs::remove_all(staging_, ec);
    }
    const fs::path& staging() const { return staging_; }
    const fs::path& out() const { return out_; }
    /// Drops what the staging directory holds (a failed run publishes its report alone).
    void clear() {
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(staging_, ec)) fs::remove_all(e.path(), ec);
    }
    /// Makes the staging directory --out in one step; the previous --out is removed afterwards.
    /// Returns the names published.
    Result<std::vector<std::string>> publish() {
        std::vector<std::string> names;
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(staging_, ec))
            names.push_back(e.path().filename().string());
        std::sort(names.begin(), names.end());
        if (::rename(staging_.c_str(), out_.c_str()) != 0) {
            // --out exists (rename over a non-empty directory fails): exchange the two.
            if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, out_.c_str(), RENAME_EXCHANGE) !=
                0)
                return makeError(Errc::WriteFailed,
                                 out_.string() + ": cannot replace: " + std::strerror(errno));
            fs::remove_all(staging_, ec);  // now the previous output set
        }
        published_ = true;
        return names;
    }

  private:
    OutputSet(fs::path out, fs::path staging)
        : out_(std::move(out)), staging_(std::move(staging)) {}
    fs::path out_, staging_;
    bool published_ = false;
};

int run(const ProcessArgs& a, const Context& ctx) {
    pipeline::PipelineInputs in;
    pipeline::RunOptions opt;
    std::string hash;
    core::Image8 gtTexture;

    auto set = OutputSet::begin(a.out);
    if (!set) {
        std::cerr << "headbooth process: " << set.error().code << ": " << set.error().message
                  << "\n";
        return kExitUsage;
    }
    OutputSet& output = **set;
    const fs::path& out = output.out();
    // A failed run's --out holds its report.json (with the error) and, once detection ran, the
    // two overlays that show why; nothing else.
    auto publishFailure = [&](nlohmann::json report, pipeline::RunOutput* run = nullptr) {
        output.clear();
        if (run) {
            run->report = std::move(report);
            if (auto w = writeOverlays(*run, output.staging()); !w)
                std::cerr << "headbooth process: " << w.error().message << "\n";
            else if (!run->overlayFront.empty())
                std::cerr << "headbooth process: why: " << (out / "overlay_front.png").string()
                          << ", " << (out / "overlay_profile.png").string() << "\n";
            report = run->report;
        }
        if (auto w = pipeline::writeReport(output.staging().string(), report); !w)
            std::cerr << "headbooth process: " << w.error().message << "\n";
        else if (auto p = output.publish(); !p)
            std::cerr << "headbooth process: " << p.error().message << "\n";
    };
    auto failEarly = [&](const Error& e, const std::string& stage, int code) {
        std::cerr << "headbooth process: " << e.code << ": " << e.message << "\n";
        publishFailure(pipeline::failureReport(e, stage, hash, in));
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
    hash = pipeline::pipelineConfigHash(loaded.config.pipeline);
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

    const fs::path& staging = output.staging();
    auto pipe = pipeline::Pipeline::create(loaded.config.pipeline);
    if (!pipe) return failEarly(pipe.error(), "model_load", kExitFailed);
    opt.progress = [](std::string_view stage, double fraction) {
        if (fraction == 0.0) std::cerr << "  " << stage << "...\n";
    };
    opt.overlays = true;
    opt.textureDebug = a.textureDebug;
    auto result = (*pipe)->run(in, opt, staging.string());
    for (const auto& w : result.report["warnings"])
        std::cerr << "warning: " << w["code"].get<std::string>() << ": "
                  << w["message"].get<std::string>() << "\n";
    if (!result.ok) {
        std::cerr << "headbooth process: " << result.error->code << ": " << result.error->message
                  << "\n";
        publishFailure(result.report, &result);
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
                 {"message",
                  "no contact sheet: " + errcName(p.error().code) + ": " + p.error().message},
                 {"stage", "preview"}});
            std::cerr << "warning: PreviewFailed: " << p.error().message << "\n";
        }
    }
    if (auto w = pipeline::writeReport(staging.string(), result.report); !w) {
        std::cerr << "headbooth process: " << w.error().message << "\n";
        return kExitFailed;
    }
    auto names = output.publish();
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
    cmd->add_flag("--texture-debug", a->textureDebug,
                  "Also write the texture stage's debug images (weight maps, merging lines, "
                  "regions) into OUT/debug/");
    cmd->callback([a, &ctx] { ctx.exitCode = run(*a, ctx); });
});

}  // namespace
}  // namespace headbooth::cli
