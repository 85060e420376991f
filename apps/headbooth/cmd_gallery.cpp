// `headbooth gallery`: run detection (or the whole pipeline) over a folder of photo pairs and
// write summary.json and one offline index.html with, per pair, the outcome, the reason, both
// overlays and the turntable (docs/cli.md "Gallery"). For operators checking a booth set-up.
#include <atomic>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <regex>
#include <thread>

#include "command.h"
#include "gallery.h"
#include "headbooth/config/config.h"
#include "headbooth/display/contact_sheet.h"
#include "headbooth/pipeline/pipeline.h"

namespace headbooth::cli {
namespace {

namespace fs = std::filesystem;
namespace core = pipeline::core;
using json = nlohmann::json;

struct GalleryArgs {
    std::string pairs, out, mode = "detect", match, side;
    int jobs = 0;
    bool wrongSide = false, noTurntable = false;
};

int usage(const std::string& message) {
    std::cerr << "headbooth gallery: " << message << "\n";
    return kExitUsage;
}

/// `out` is created, or a folder this command wrote before (its pairs/ is replaced).
std::optional<std::string> prepareOut(const fs::path& out) {
    std::error_code ec;
    if (fs::exists(out) && !fs::is_empty(out, ec) && !fs::exists(out / "summary.json"))
        return out.string() +
               " is not empty and holds no gallery (summary.json): give a new "
               "or empty folder";
    fs::remove_all(out / "pairs", ec);
    fs::create_directories(out / "pairs", ec);
    if (ec) return out.string() + ": " + ec.message();
    return std::nullopt;
}

class Runner {
  public:
    Runner(const GalleryArgs& a, const config::Config& cfg, const fs::path& out)
        : a_(a), cfg_(cfg), out_(out) {}

    /// One worker: its own Pipeline (a Pipeline runs one pair at a time), pairs taken in turn.
    /// Returns a model-load error, if any.
    std::optional<Error> work(const std::vector<gallery::Pair>& pairs,
                              std::vector<gallery::Outcome>& outcomes) {
        auto pipe = pipeline::Pipeline::create(cfg_.pipeline);
        if (!pipe) return pipe.error();
        for (std::size_t i; (i = next_++) < pairs.size();) {
            outcomes[i] = runPair(**pipe, pairs[i]);
            report(outcomes[i], pairs.size());
        }
        return std::nullopt;
    }

  private:
    gallery::Outcome runPair(const pipeline::Pipeline& pipe, const gallery::Pair& pair) {
        gallery::Outcome o;
        o.pair = &pair;
        if (!pair.problem.empty()) {
            o.errorCode = errcName(Errc::BadInput);
            o.errorMessage = pair.problem;
            return o;
        }
        pipeline::PipelineInputs in = pair.inputs;
        if (!in.profileSide && !a_.side.empty())
            in.profileSide =
                a_.side == "right" ? core::ProfileSide::Right : core::ProfileSide::Left;
        if (a_.wrongSide) {
            const bool right = in.profileSide
                                   ? *in.profileSide == core::ProfileSide::Right
                                   : cfg_.pipeline.profileSide == config::ProfileSide::Right;
            in.profileSide = right ? core::ProfileSide::Left : core::ProfileSide::Right;
        }
        pipeline::RunOptions opt;
        opt.overlays = true;
        opt.detectOnly = a_.mode == "detect";
        opt.sessionId = pair.id;
        pipeline::RunOutput r = pipe.run(in, opt);
        json& rep = r.report;
        const fs::path dir = out_ / "pairs" / pair.slug;
        const std::string rel = "pairs/" + pair.slug + "/";
        std::error_code ec;
        fs::create_directories(dir, ec);
        auto save = [&](const core::Image8& img, const char* name, std::string& field) {
            if (img.empty()) return;
            if (auto w = core::writeImage((dir / name).string(), img, 88); !w)
                rep["warnings"].push_back({{"code", Errc::WriteFailed},
                                           {"message", w.error().message},
                                           {"stage", "gallery"}});
            else
                field = rel + name;
        };
        save(r.overlayFront, "overlay_front.jpg", o.overlayFront);
        save(r.overlayProfile, "overlay_profile.jpg", o.overlayProfile);
        if (r.ok && !opt.detectOnly && !a_.noTurntable) {
            // One headless renderer at a time: the other worker keeps the cores busy meanwhile.
            std::lock_guard lock(renderMutex_);
            auto sheet = display::renderContactSheet(r.model, 640, 480);
            if (sheet)
                save(*sheet, "turntable.jpg", o.turntable);
            else
                rep["warnings"].push_back(
                    {{"code", Errc::PreviewFailed},
                     {"message", "no turntable: " + errcName(sheet.error().code) + ": " +
                                     sheet.error().message},
                     {"stage", "gallery"}});
        }
        if (pipeline::writeReport(dir.string(), rep)) o.report = rel + "report.json";
        o.ok = r.ok;
        if (!r.ok) {
            o.errorCode = errcName(r.error->code);
            o.errorMessage = r.error->message;
            o.errorStage = r.errorStage;
        }
        o.warnings = rep["warnings"];
        o.timings = rep["timings_ms"];
        if (rep["inputs"].contains("profile_side"))
            o.profileSide = rep["inputs"]["profile_side"].get<std::string>();
        return o;
    }

    void report(const gallery::Outcome& o, std::size_t total) {
        std::lock_guard lock(printMutex_);
        std::cerr << "[" << ++done_ << "/" << total << "] " << o.pair->id << ": "
                  << (o.ok ? "ok" : o.errorCode + ": " + o.errorMessage) << "\n";
    }

    const GalleryArgs& a_;
    const config::Config& cfg_;
    const fs::path out_;
    std::atomic<std::size_t> next_{0};
    std::mutex renderMutex_, printMutex_;
    std::size_t done_ = 0;
};

int runGallery(const GalleryArgs& a, const Context& ctx) {
    if (!fs::is_directory(a.pairs)) return usage("--pairs " + a.pairs + ": not a directory");
    config::Loaded loaded;
    try {
        loaded = config::load(ctx.configPath);
    } catch (const config::ConfigError& e) {
        return usage(std::string("config: ") + e.what());
    }
    std::vector<gallery::Pair> pairs;
    {
        std::regex re;
        try {
            re = std::regex(a.match.empty() ? ".*" : a.match);
        } catch (const std::regex_error& e) {
            return usage("--match '" + a.match + "': " + e.what());
        }
        for (auto& p : gallery::findPairs(a.pairs))
            if (std::regex_search(p.id, re)) pairs.push_back(std::move(p));
    }
    if (pairs.empty())
        return usage("--pairs " + a.pairs + ": no pairs found" +
                     (a.match.empty() ? "" : " matching '" + a.match + "'") +
                     " (layout: docs/cli.md \"Gallery\")");
    const fs::path out = a.out;
    if (auto problem = prepareOut(out)) return usage("--out " + *problem);

    const auto t0 = std::chrono::steady_clock::now();
    const int cores = std::max(1u, std::thread::hardware_concurrency());
    const int jobs = std::min<int>(a.jobs > 0 ? a.jobs : cores, int(pairs.size()));
    std::vector<gallery::Outcome> outcomes(pairs.size());
    std::vector<std::optional<Error>> errors(jobs);
    Runner runner(a, loaded.config, out);
    std::vector<std::thread> workers;
    for (int w = 0; w < jobs; ++w)
        workers.emplace_back([&, w] { errors[w] = runner.work(pairs, outcomes); });
    for (auto& t : workers) t.join();
    for (const auto& e : errors)
        if (e) {
            std::cerr << "headbooth gallery: cannot load the pipeline: " << e->code << ": "
                      << e->message << "\n";
            return kExitFailed;
        }

    gallery::RunInfo info;
    info.mode = a.mode;
    info.pairsDir = a.pairs;
    info.wrongSide = a.wrongSide;
    info.jobs = jobs;
    info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const json summary = gallery::summaryJson(info, outcomes);
    for (auto w : {gallery::writeText(out / "summary.json", summary.dump(2) + "\n"),
                   gallery::writeHtml(out, info, outcomes)})
        if (!w) {
            std::cerr << "headbooth gallery: " << w.error().message << "\n";
            return kExitFailed;
        }
    const json& c = summary["counts"];
    std::cout << "headbooth gallery: " << c["ok"] << " of " << c["pairs"] << " pairs passed "
              << a.mode << " in " << std::fixed << std::setprecision(1) << info.seconds << " s";
    for (const auto& [code, n] : c["by_error"].items()) std::cout << "; " << code << " " << n;
    std::cout << "\nsummary: " << (out / "summary.json").string()
              << "\ngallery: " << (out / "index.html").string() << "\n";
    return c["failed"].get<int>() > 0 ? kExitFailed : kExitOk;
}

const RegisterCommand reg("gallery", order::kGallery, [](CLI::App& parent, Context& ctx) {
    auto a = std::make_shared<GalleryArgs>();
    CLI::App* cmd = parent.add_subcommand(
        "gallery",
        "Run detection (or the whole pipeline) over a folder of photo pairs; write summary.json "
        "and an offline index.html with each pair's outcome, reason and overlays. Exit 0 when "
        "every pair passed, 1 otherwise");
    cmd->add_option("--pairs", a->pairs, "Folder of pairs (layout: docs/cli.md \"Gallery\")")
        ->required();
    cmd->add_option("--out", a->out, "Gallery folder (created; a previous gallery is replaced)")
        ->required();
    cmd->add_option("--mode", a->mode,
                    "detect: decode and detect only (fast); process: the whole pipeline, with a "
                    "turntable per pair (no model files are written)")
        ->check(CLI::IsMember({"detect", "process"}))
        ->capture_default_str();
    cmd->add_option("--jobs", a->jobs, "Pairs run at once; 0 = one per core")
        ->check(CLI::Range(0, 64))
        ->capture_default_str();
    cmd->add_option("--match", a->match, "Only pairs whose id matches this regular expression");
    cmd->add_option("--profile-side", a->side,
                    "Profile side of pairs whose folder does not say (default: "
                    "pipeline.profile_side)")
        ->check(CLI::IsMember({"left", "right"}));
    cmd->add_flag("--wrong-side", a->wrongSide,
                  "Run every pair with the other profile side than it has (each should refuse "
                  "with WrongProfileSide)");
    cmd->add_flag("--no-turntable", a->noTurntable, "process mode: skip the turntable renders");
    cmd->callback([a, &ctx] { ctx.exitCode = runGallery(*a, ctx); });
});

}  // namespace
}  // namespace headbooth::cli
