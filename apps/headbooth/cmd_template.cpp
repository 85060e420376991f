// `headbooth template export --out DIR`: template.glb + template.json of the built-in head
// (or of --from-glb/--from-json after validation); `headbooth template preview --out DIR`:
// Lambert renders of a template.
#include <filesystem>
#include <iostream>
#include <memory>

#include "command.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/model/template_preview.h"

namespace headbooth::cli {
namespace {

namespace model = headbooth::pipeline::model;

struct ExportArgs {
    std::string out;
};

int runExport(const ExportArgs& a) {
    const model::HeadTemplate& t = model::builtinTemplate();
    if (auto r = model::exportTemplate(t, a.out); !r) {
        std::cerr << "headbooth template export: " << r.error().message << "\n";
        return r.error().code == Errc::NotWritable ? kExitUsage : kExitFailed;
    }
    std::cout << (std::filesystem::path(a.out) / "template.glb").string() << "\n"
              << (std::filesystem::path(a.out) / "template.json").string() << "\n"
              << t.mesh.vertexCount() << " vertices, " << t.mesh.triangleCount() << " triangles\n";
    return kExitOk;
}

struct PreviewArgs {
    std::string out;
    std::string glb, json;
    int width = 800, height = 1000;
    bool landmarks = false;
    bool configured = false;
};

int runPreview(const PreviewArgs& a, const Context& ctx) {
    std::error_code ec;
    std::filesystem::create_directories(a.out, ec);
    if (ec) {
        std::cerr << "headbooth template preview: cannot create " << a.out << ": " << ec.message()
                  << "\n";
        return kExitUsage;
    }
    if (a.glb.empty() != a.json.empty()) {
        std::cerr << "headbooth template preview: --glb and --json go together\n";
        return kExitUsage;
    }
    model::HeadTemplate user;
    std::shared_ptr<const model::HeadTemplate> configured;
    if (a.configured) {
        if (!a.glb.empty()) {
            std::cerr << "headbooth template preview: --configured and --glb exclude each other\n";
            return kExitUsage;
        }
        std::string path;
        try {
            path = headbooth::config::load(ctx.configPath).config.pipeline.templatePath;
        } catch (const headbooth::config::ConfigError& e) {
            std::cerr << e.what() << "\n";
            return kExitUsage;
        }
        auto r = model::selectTemplate(path);
        if (!r) {
            std::cerr << "headbooth template preview: " << r.error().code << ": "
                      << r.error().message << "\n";
            return kExitUsage;
        }
        configured = *r;
    }
    if (!a.glb.empty()) {
        auto r = model::loadTemplate(a.glb, a.json);
        if (!r) {
            std::cerr << "headbooth template preview: " << r.error().code << ": "
                      << r.error().message << "\n";
            return kExitUsage;
        }
        user = std::move(*r);
    }
    const model::HeadTemplate& t =
        configured ? *configured : (a.glb.empty() ? model::builtinTemplate() : user);
    model::PreviewOptions opt;
    opt.width = a.width;
    opt.height = a.height;
    opt.markLandmarks = a.landmarks;
    for (const auto& l : t.front) opt.landmarks.push_back(l.vertex);
    for (const auto& [name, v] : t.profile) opt.landmarks.push_back(v);
    for (const auto& [name, img] : model::renderPreviews(t.mesh, opt)) {
        const std::string path = (std::filesystem::path(a.out) / (name + ".png")).string();
        auto r = pipeline::core::writeImage(path, img);
        if (!r) {
            std::cerr << "headbooth template preview: " << r.error().message << "\n";
            return kExitFailed;
        }
        std::cout << path << "\n";
    }
    return kExitOk;
}

const RegisterCommand reg("template", order::kTemplate, [](CLI::App& app, Context& ctx) {
    auto* group = app.add_subcommand("template", "The generic head template");
    group->require_subcommand(1);
    auto ex = std::make_shared<ExportArgs>();
    auto* exp = group->add_subcommand(
        "export", "Write the built-in template as template.glb + template.json");
    exp->add_option("--out", ex->out, "Output directory (created if missing)")->required();
    exp->callback([ex, &ctx] { ctx.exitCode = runExport(*ex); });

    auto args = std::make_shared<PreviewArgs>();
    auto* prev = group->add_subcommand("preview",
                                       "Render the template front, profile, 3/4 and back to PNGs");
    prev->add_option("--out", args->out, "Output directory")->required();
    prev->add_option("--width", args->width, "Image width (px)")->check(CLI::Range(64, 8192));
    prev->add_option("--height", args->height, "Image height (px)")->check(CLI::Range(64, 8192));
    prev->add_flag("--landmarks", args->landmarks, "Mark the landmark vertices in red");
    prev->add_option("--glb", args->glb, "Preview (and validate) a user template: its .glb");
    prev->add_option("--json", args->json, "... and its template.json");
    prev->add_flag("--configured", args->configured,
                   "Preview the template the config selects (pipeline.template; see --config)");
    prev->callback([args, &ctx] { ctx.exitCode = runPreview(*args, ctx); });
});

}  // namespace
}  // namespace headbooth::cli
