// `headbooth render`: headless turntable of a head model (.glb) — PNG frames, an optional
// contact sheet for the batch gallery, and render.json with the measured frame rate.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.h"
#include "headbooth/display/contact_sheet.h"
#include "headbooth/display/renderer.h"
#include "headbooth/display/surface.h"
#include "headbooth/pipeline/export/gltf.h"

namespace headbooth::cli {
namespace {

namespace fs = std::filesystem;
using pipeline::core::Image8;

struct RenderArgs {
    std::string model;
    std::string out;
    int frames = 36;
    std::string size = "1280x720";
    std::string shading = "tsd";
    bool contactSheet = false;
    int sheetViews = 8;
    int sheetColumns = 4;
    double tilt = 8.0;
    int msaa = 4;
    std::string antialias = "auto";
};

int runRender(const RenderArgs& a) {
    const auto size = parseAxB(a.size);
    if (!size || size->first < 16 || size->second < 16 || size->first > 8192 ||
        size->second > 8192) {
        std::cerr << "headbooth render: --size '" << a.size << "' is not WIDTHxHEIGHT (16..8192)\n";
        return kExitUsage;
    }
    const int w = size->first, h = size->second;
    auto shading = display::parseShading(a.shading);
    if (!shading) {
        std::cerr << "headbooth render: --shading: " << shading.error().message << "\n";
        return kExitUsage;
    }
    auto antialias = display::parseAntialias(a.antialias);
    if (!antialias) {
        std::cerr << "headbooth render: --antialias: " << antialias.error().message << "\n";
        return kExitUsage;
    }
    auto model = pipeline::exporter::readGlb(a.model);
    if (!model) {
        std::cerr << "headbooth render: --model " << a.model << ": " << model.error().code << ": "
                  << model.error().message << "\n";
        return kExitUsage;
    }
    std::error_code ec;
    fs::create_directories(a.out, ec);
    if (ec) {
        std::cerr << "headbooth render: cannot create --out " << a.out << ": " << ec.message()
                  << "\n";
        return kExitUsage;
    }

    display::SurfaceOptions so;
    so.width = w;
    so.height = h;
    auto surface = display::createSurface("headless", so);
    if (!surface) {
        std::cerr << "headbooth render: " << surface.error().code << ": " << surface.error().message
                  << "\n";
        return kExitFailed;
    }
    display::RendererOptions ro;
    ro.shading = *shading;
    ro.turntable.tiltDegrees = a.tilt;
    ro.msaaSamples = a.msaa;
    ro.antialias = *antialias;
    auto renderer = display::Renderer::create(ro);
    if (!renderer) {
        std::cerr << "headbooth render: " << renderer.error().code << ": "
                  << renderer.error().message << "\n";
        return kExitFailed;
    }
    display::Surface& s = **surface;
    display::Renderer& r = **renderer;
    if (auto res = r.setModel(*model); !res) {
        std::cerr << "headbooth render: --model " << a.model << ": " << res.error().message << "\n";
        return kExitUsage;
    }
    const display::RenderTarget target{s.framebuffer(), w, h};

    // Warm-up frame: llvmpipe compiles shader variants on first use; not part of the fps.
    if (auto res = r.renderHead(target, 0); !res || !s.present()) {
        std::cerr << "headbooth render: first frame failed: "
                  << (res ? std::string("present") : res.error().message) << "\n";
        return kExitFailed;
    }

    using Clock = std::chrono::steady_clock;
    double renderSeconds = 0;
    nlohmann::json files = nlohmann::json::array();
    const auto start = Clock::now();
    for (int i = 0; i < a.frames; ++i) {
        const double angle = 360.0 * i / a.frames;
        const auto t0 = Clock::now();
        auto res = r.renderHead(target, angle);
        auto shown = res ? s.present() : Result<void>(res.error());
        renderSeconds += std::chrono::duration<double>(Clock::now() - t0).count();
        if (!shown) {
            std::cerr << "headbooth render: frame " << i << ": " << shown.error().message << "\n";
            return kExitFailed;
        }
        auto frame = s.readFrame();
        if (!frame) {
            std::cerr << "headbooth render: frame " << i << ": " << frame.error().message << "\n";
            return kExitFailed;
        }
        char name[32];
        std::snprintf(name, sizeof name, "frame_%03d.png", i);
        if (auto wr = pipeline::core::writeImage((fs::path(a.out) / name).string(), *frame); !wr) {
            std::cerr << "headbooth render: " << wr.error().message << "\n";
            return kExitFailed;
        }
        files.push_back(name);
    }
    const double totalSeconds = std::chrono::duration<double>(Clock::now() - start).count();

    nlohmann::json sheet = nullptr;
    if (a.contactSheet) {
        const int views = std::max(1, a.sheetViews), cols = std::clamp(a.sheetColumns, 1, views);
        const int tw = w / 2, th = h / 2;
        auto grid = display::renderContactSheet(r, s, {views, cols, 2});
        if (!grid) {
            std::cerr << "headbooth render: contact sheet: " << grid.error().message << "\n";
            return kExitFailed;
        }
        if (auto wr =
                pipeline::core::writeImage((fs::path(a.out) / "contact_sheet.png").string(), *grid);
            !wr) {
            std::cerr << "headbooth render: " << wr.error().message << "\n";
            return kExitFailed;
        }
        sheet = {
            {"file", "contact_sheet.png"}, {"views", views}, {"columns", cols}, {"tile", {tw, th}}};
    }

    const double fps = a.frames > 0 && renderSeconds > 0 ? a.frames / renderSeconds : 0.0;
    nlohmann::json report = {
        {"format", "headbooth-render/1"},
        {"model", a.model},
        {"triangles", model->mesh.triangleCount()},
        {"width", w},
        {"height", h},
        {"shading", config::toString(*shading)},
        {"tilt_degrees", a.tilt},
        {"renderer", r.describe()},
        {"antialias", config::toString(r.antialias())},
        {"frames", files},
        {"fps", fps},
        {"render_ms_per_frame", a.frames ? 1000.0 * renderSeconds / a.frames : 0.0},
        {"total_seconds", totalSeconds},
        {"contact_sheet", sheet},
    };
    const fs::path json = fs::path(a.out) / "render.json";
    const fs::path tmp = fs::path(a.out) / ".render.json.tmp";
    {
        std::ofstream f(tmp);
        f << report.dump(2) << "\n";
        if (!f) {
            std::cerr << "headbooth render: cannot write " << tmp << "\n";
            return kExitFailed;
        }
    }
    fs::rename(tmp, json, ec);
    if (ec) {
        std::cerr << "headbooth render: cannot write " << json << ": " << ec.message() << "\n";
        return kExitFailed;
    }
    std::cout << "rendered " << a.frames << " frames " << w << "x" << h << " "
              << config::toString(*shading) << " at " << fps << " fps (" << r.describe() << ") to "
              << a.out << "\n";
    return kExitOk;
}

const RegisterCommand kRender("render", order::kRender, [](CLI::App& parent, Context& ctx) {
    auto args = std::make_shared<RenderArgs>();
    CLI::App* cmd = parent.add_subcommand(
        "render",
        "Render a head model as a headless turntable: PNG frames, render.json (fps), "
        "optional contact sheet");
    cmd->add_option("--model", args->model, "Head model (.glb)")->required();
    cmd->add_option("--out", args->out, "Output directory")->required();
    cmd->add_option("--frames", args->frames, "Frames over one full turn")
        ->capture_default_str()
        ->check(CLI::Range(1, 3600));
    cmd->add_option("--size", args->size, "Frame size WIDTHxHEIGHT")->capture_default_str();
    cmd->add_option("--shading", args->shading, "unlit | phong | normalmap | tsd")
        ->capture_default_str();
    cmd->add_flag("--contact-sheet", args->contactSheet,
                  "Also write contact_sheet.png (views in a grid, tiles at half size)");
    cmd->add_option("--sheet-views", args->sheetViews, "Views on the contact sheet")
        ->capture_default_str()
        ->check(CLI::Range(1, 64));
    cmd->add_option("--tilt", args->tilt, "Camera elevation above the head centre, degrees")
        ->capture_default_str();
    cmd->add_option("--antialias", args->antialias,
                    "auto | msaa | fxaa | off (auto: FXAA on a software rasteriser, else MSAA)")
        ->capture_default_str();
    cmd->add_option("--msaa", args->msaa,
                    "Multisample count when MSAA is used (clamped to the GPU's maximum)")
        ->capture_default_str();
    cmd->callback([args, &ctx] { ctx.exitCode = runRender(*args); });
});

}  // namespace
}  // namespace headbooth::cli
