// `headbooth fit`: detection + registration + template fit on a front/profile pair. Writes
// fitted.glb (untextured), fit.json (views, metrics per step) and overlay PNGs of the fitted mesh's
// silhouette outline (green) with the detected landmarks (red) and the fitted landmark vertices
// (blue) on each photo. The [pipeline] section of the configuration applies as in `process`:
// the detector and its model files, the stored background plates, the profile side, the fit
// steps and scale bounds, the rig file and the template.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "command.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/detect/background_plate.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/from_detection.h"
#include "headbooth/pipeline/register/rig.h"

namespace headbooth::cli {
namespace {

namespace fs = std::filesystem;
using namespace headbooth::pipeline;

struct FitArgs {
    std::string front, profile, side, out, rig;  ///< side, rig: empty → the configuration's
};

void dot(core::Image8& img, const Eigen::Vector2d& p, int r, std::uint8_t cr, std::uint8_t cg,
         std::uint8_t cb) {
    const int x0 = static_cast<int>(std::lround(p.x())), y0 = static_cast<int>(std::lround(p.y()));
    for (int y = y0 - r; y <= y0 + r; ++y)
        for (int x = x0 - r; x <= x0 + r; ++x)
            if (x >= 0 && y >= 0 && x < img.width && y < img.height &&
                (x - x0) * (x - x0) + (y - y0) * (y - y0) <= r * r) {
                img.at(x, y, 0) = cr;
                img.at(x, y, 1) = cg;
                img.at(x, y, 2) = cb;
            }
}

core::Image8 overlay(const core::Image8& photo, const core::Mesh& mesh, const core::View& view,
                     const std::vector<Eigen::Vector2d>& detected,
                     const std::vector<Eigen::Vector3d>& fitted) {
    core::Image8 img = photo;
    const core::Image8 sil = core::silhouette(core::rasterizeView(mesh, view));
    for (int y = 1; y + 1 < sil.height && y + 1 < img.height; ++y)
        for (int x = 1; x + 1 < sil.width && x + 1 < img.width; ++x) {
            const bool in = sil.at(x, y) > 127;
            if (in && (sil.at(x - 1, y) <= 127 || sil.at(x + 1, y) <= 127 ||
                       sil.at(x, y - 1) <= 127 || sil.at(x, y + 1) <= 127))
                dot(img, Eigen::Vector2d(x, y), 1, 0, 255, 0);
        }
    for (const auto& p : detected) dot(img, p, 4, 255, 0, 0);
    for (const auto& X : fitted) dot(img, view.project(X), 2, 0, 80, 255);
    return img;
}

int runFit(const FitArgs& a, const std::string& configPath) {
    config::Loaded loaded;
    try {
        loaded = config::load(configPath);
    } catch (const config::ConfigError& e) {
        std::cerr << "headbooth fit: BadConfig: " << e.what() << "\n";
        return kExitUsage;
    }
    const config::PipelineConfig& pc = loaded.config.pipeline;
    // The rig and the template before any photo is read: a set-up that cannot work fails first.
    // --rig wins; else the configured rig file when pipeline.fit.use_rig and the file exists.
    registration::RegistrationParams rp;
    std::string rigPath = a.rig;
    if (!a.rig.empty()) {
        auto rig = registration::loadRig(a.rig);
        if (!rig) {
            std::cerr << "headbooth fit: --rig: " << rig.error().code << ": " << rig.error().message
                      << "\n";
            return kExitUsage;
        }
        rp.rig = *rig;
    } else {
        auto rig = registration::rigFromConfig(pc.fit);
        if (!rig) {
            std::cerr << "headbooth fit: pipeline.fit.rig_file: " << rig.error().code << ": "
                      << rig.error().message << "\n";
            return kExitFailed;  // as `process` fails with it
        }
        rp.rig = *rig;
        if (rp.rig) rigPath = pc.fit.rigFile;
    }
    auto selected = model::selectTemplate(pc.templatePath);
    if (!selected) {
        std::cerr << "headbooth fit: " << selected.error().code << ": " << selected.error().message
                  << "\n";
        return kExitFailed;  // as `process` fails with it (model_load)
    }
    const model::HeadTemplate& tmpl = **selected;
    auto front = core::readImage(a.front, false, pc.maxInputPixels);
    if (!front) {
        std::cerr << "headbooth fit: --front " << a.front << ": " << front.error().message << "\n";
        return kExitUsage;
    }
    auto profile = core::readImage(a.profile, false, pc.maxInputPixels);
    if (!profile) {
        std::cerr << "headbooth fit: --profile " << a.profile << ": " << profile.error().message
                  << "\n";
        return kExitUsage;
    }
    detect::DetectParams dp = detect::paramsFromConfig(pc);
    if (!a.side.empty()) dp.profileSide = *detect::profileSideFromString(a.side);  // CLI-checked
    detect::DetectInput in;
    in.front = &*front;
    in.profile = &*profile;
    // The background plates `headbooth calibrate background` stored, as `process` uses them: one
    // that cannot be used is a warning, and the silhouette comes from GrabCut without it.
    core::Image8 plates[2];
    const core::Image8* photos[2] = {&*front, &*profile};
    const core::Image8** slots[2] = {&in.frontPlate, &in.profilePlate};
    const char* cameras[2] = {"front", "profile"};
    for (int i = 0; i < 2; ++i) {
        auto plate = detect::loadPlateFor(pc.detect.backgroundDir, cameras[i], *photos[i]);
        if (!plate) {
            std::cerr << "warning: " << plate.error().code << ": " << plate.error().message << "\n";
        } else if (*plate) {
            plates[i] = std::move(**plate);
            *slots[i] = &plates[i];
        }
    }
    auto det = detect::detect(in, dp);
    if (!det) {
        std::cerr << "headbooth fit: " << det.error().code << ": " << det.error().message << "\n";
        return kExitFailed;
    }
    auto obs = registration::observationsFrom(*det);
    if (!obs) {
        std::cerr << "headbooth fit: " << obs.error().code << ": " << obs.error().message << "\n";
        return kExitFailed;
    }
    auto r = fit::fitHead(*obs, tmpl, fit::paramsFromConfig(pc.fit), rp);
    if (!r) {
        std::cerr << "headbooth fit: " << r.error().code << ": " << r.error().message << "\n";
        return kExitFailed;
    }
    std::error_code ec;
    fs::create_directories(a.out, ec);
    const fs::path out(a.out);
    if (auto w = exporter::writeGlb((out / "fitted.glb").string(), r->mesh); !w) {
        std::cerr << "headbooth fit: " << (out / "fitted.glb").string() << ": " << w.error().message
                  << "\n";
        return kExitFailed;
    }
    nlohmann::json j;
    j["format"] = "headbooth-fit/1";
    j["views"] = {{"front", core::toJson(r->views.front)},
                  {"profile", core::toJson(r->views.profile)}};
    j["registration"] = {
        {"model", rp.rig ? "pinhole (calibrated rig " + rigPath + ")" : std::string("orthographic")},
        {"residual_rms_mm", r->views.residualRmsMm},
        {"front_roll_deg", r->views.frontRollDeg},
        {"profile_roll_deg", r->views.profileRollDeg}};
    // Per-view 2-D correction warps (Lempitsky et al. §2.1): their size and what they absorb.
    auto warpJson = [](const registration::CorrectionWarp& w, double rms) {
        return nlohmann::json{{"centres", w.size()},
                              {"radius_px", w.radiusPx},
                              {"max_offset_px", w.maxOffsetPx()},
                              {"landmark_rms_px", rms}};
    };
    j["correction_warp"] = {{"front", warpJson(r->views.frontWarp, r->frontWarpedRmsPx)},
                            {"profile", warpJson(r->views.profileWarp, r->profileWarpedRmsPx)}};
    for (const auto& s : r->steps) j["steps"].push_back(fit::toJson(s));
    std::ofstream(out / "fit.json") << j.dump(2) << "\n";

    std::vector<Eigen::Vector2d> fDet, pDet;
    std::vector<Eigen::Vector3d> fFit, pFit;
    for (int i = 0; i < 68; ++i) {
        fDet.push_back(obs->front[i]);
        if (tmpl.front[i].vertex >= 0)
            fFit.push_back(r->mesh.positions[tmpl.front[i].vertex].cast<double>());
    }
    for (const auto& [name, px] : obs->profile) {
        pDet.push_back(px);
        if (auto v = tmpl.landmarkVertex(name); v >= 0)
            pFit.push_back(r->mesh.positions[v].cast<double>());
    }
    for (auto [name, img] :
         {std::pair{"overlay_front.png", overlay(*front, r->mesh, r->views.front, fDet, fFit)},
          std::pair{"overlay_profile.png",
                    overlay(*profile, r->mesh, r->views.profile, pDet, pFit)}})
        if (auto w = core::writeImage((out / name).string(), img); !w) {
            std::cerr << "headbooth fit: " << w.error().message << "\n";
            return kExitFailed;
        }
    const auto& f = r->final();
    std::cout << "fit: RMS " << f.frontRmsPx << " / " << f.profileRmsPx << " px, IoU " << f.frontIoU
              << " / " << f.profileIoU << ", flipped " << f.flippedTriangles << " -> "
              << out.string() << "\n";
    return kExitOk;
}

const RegisterCommand reg("fit", order::kFit, [](CLI::App& app, Context& ctx) {
    auto args = std::make_shared<FitArgs>();
    auto* cmd = app.add_subcommand(
        "fit", "Detect landmarks and fit the template to a front + profile photo pair");
    cmd->add_option("--front", args->front, "Front photograph (PNG/JPEG)")->required();
    cmd->add_option("--profile", args->profile, "Profile photograph (PNG/JPEG)")->required();
    cmd->add_option("--profile-side", args->side,
                    "Side the profile camera sees (default pipeline.profile_side)")
        ->check(CLI::IsMember({"left", "right"}));
    cmd->add_option("--out", args->out, "Output directory (created if missing)")->required();
    cmd->add_option("--rig", args->rig,
                    "Calibrated rig file (`headbooth calibrate rig`): register with its pinhole "
                    "cameras instead of the orthographic model (default: pipeline.fit.rig_file "
                    "when pipeline.fit.use_rig and the file exists)");
    cmd->callback([args, &ctx] { ctx.exitCode = runFit(*args, ctx.configPath); });
});

}  // namespace
}  // namespace headbooth::cli
