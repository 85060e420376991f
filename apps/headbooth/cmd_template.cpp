// `headbooth template preview --out DIR`: Lambert renders of the template.
#include <filesystem>
#include <iostream>

#include "command.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/model/template_preview.h"

namespace headbooth::cli {
namespace {

namespace model = headbooth::pipeline::model;

struct PreviewArgs {
    std::string out;
    int width = 800, height = 1000;
    bool landmarks = false;
};

int runPreview(const PreviewArgs& a) {
    std::error_code ec;
    std::filesystem::create_directories(a.out, ec);
    if (ec) {
        std::cerr << "headbooth template preview: cannot create " << a.out << ": " << ec.message()
                  << "\n";
        return kExitUsage;
    }
    const model::HeadTemplate& t = model::builtinTemplate();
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
    auto args = std::make_shared<PreviewArgs>();
    auto* prev = group->add_subcommand("preview",
                                       "Render the template front, profile, 3/4 and back to PNGs");
    prev->add_option("--out", args->out, "Output directory")->required();
    prev->add_option("--width", args->width, "Image width (px)")->check(CLI::Range(64, 8192));
    prev->add_option("--height", args->height, "Image height (px)")->check(CLI::Range(64, 8192));
    prev->add_flag("--landmarks", args->landmarks, "Mark the landmark vertices in red");
    prev->callback([args, &ctx] { ctx.exitCode = runPreview(*args); });
});

}  // namespace
}  // namespace headbooth::cli
