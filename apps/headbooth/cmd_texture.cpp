// `headbooth texture`: run the texture stage on a fixture's ground-truth geometry
// (docs/texture.md).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/export/atomic_file.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/texture/texture.h"

namespace headbooth::cli {
namespace {

namespace fs = std::filesystem;
namespace tex = headbooth::pipeline::texture;
using headbooth::pipeline::core::Image8;
using nlohmann::json;

struct TextureArgs {
    std::string fixture;
    std::string out;
    std::string methods = "compensate";
    int size = 0;  ///< 0: from the config ([pipeline.texture] size, default 2048)
    std::string configPath;
    bool noLighting = false;
    bool noDebug = false;
};

json metricsJson(const tex::TextureResult& r) {
    const auto& m = r.metrics;
    json j = {{"seam_step_255", m.seam.step255},       {"seam_pairs", m.seam.pairs},
              {"detail_retention", m.detailRetention}, {"covered_texels", m.coveredTexels},
              {"blank_texels", m.blankTexels},         {"blank_fraction", m.blankFraction},
              {"blank_beyond_frame_fraction", m.blankBeyondFrameFraction}};
    if (m.groundTruth) {
        j["psnr_db"] = m.groundTruth->psnr;
        j["ssim"] = m.groundTruth->ssim;
        j["gt_gain"] = m.groundTruth->gain;
        j["gt_texels"] = m.groundTruth->texels;
    }
    return j;
}

json timingsJson(const tex::TextureTimings& t) {
    return {{"surface", t.surface}, {"mapping", t.mapping}, {"lighting", t.lighting},
            {"lines", t.lines},     {"merge", t.merge},     {"compensation", t.compensation},
            {"blank", t.blank},     {"normal", t.normal},   {"stage_total", t.total},
            {"stage_cpu", t.cpu},   {"metrics", t.metrics}};
}

int fail(const std::string& what, int code = kExitUsage) {
    std::cerr << "headbooth texture: " << what << "\n";
    return code;
}

int runTexture(const TextureArgs& a) {
    // Methods: comma-separated list or "all"; the first one is written as texture.png.
    std::vector<tex::TextureMethod> methods;
    {
        std::string list =
            a.methods == "all" ? "compensate,multiband,poisson,none,seed2,weighted" : a.methods;
        std::stringstream ss(list);
        std::string item;
        while (std::getline(ss, item, ',')) {
            auto m = tex::textureMethodFromString(item);
            if (!m) return fail("--method: " + m.error().message);
            methods.push_back(*m);
        }
        if (methods.empty()) return fail("--method: no method given");
    }
    tex::TextureParams params;
    if (!a.configPath.empty()) {
        try {
            params = tex::paramsFromConfig(config::load(a.configPath).config.pipeline.texture);
        } catch (const std::exception& e) {
            return fail(std::string("config: ") + e.what());
        }
    }
    if (a.size != 0) tex::setAtlasSize(params, a.size);
    if (params.width < 64 || params.width > 8192) return fail("--size must be 64..8192 texels");
    if (a.noLighting) params.lighting.enabled = false;
    const fs::path dir(a.fixture);
    std::ifstream in(dir / "fixture.json");
    if (!in) return fail("cannot read " + (dir / "fixture.json").string());
    json fx;
    try {
        fx = json::parse(in);
    } catch (const std::exception& e) {
        return fail((dir / "fixture.json").string() + ": " + e.what());
    }
    if (fx.value("format", "") != "headbooth-fixture/1")
        return fail((dir / "fixture.json").string() + ": format is not headbooth-fixture/1");

    auto loadView = [&](const std::string& name) -> Result<pipeline::core::View> {
        if (!fx.contains("views") || !fx["views"].contains(name))
            return makeError(Errc::BadFixture, "fixture.json has no view '" + name + "'");
        return pipeline::core::viewFromJson(fx["views"][name]);
    };
    auto loadImage = [&](const std::string& key) -> Result<Image8> {
        if (!fx["images"].contains(key))
            return makeError(Errc::BadFixture, "fixture.json has no image '" + key + "'");
        return pipeline::core::readImage((dir / fx["images"][key].get<std::string>()).string());
    };
    auto front = loadView("front");
    auto profile = loadView("profile");
    if (!front) return fail(front.error().message);
    if (!profile) return fail(profile.error().message);
    auto frontImage = loadImage("front"), profileImage = loadImage("profile");
    if (!frontImage) return fail(frontImage.error().message);
    if (!profileImage) return fail(profileImage.error().message);
    std::optional<Image8> frontAmbient, profileAmbient, altImage, altAmbient;
    if (fx["images"].contains("front_ambient") && fx["images"].contains("profile_ambient")) {
        auto fa = loadImage("front_ambient"), pa = loadImage("profile_ambient");
        if (!fa) return fail(fa.error().message);
        if (!pa) return fail(pa.error().message);
        frontAmbient = std::move(*fa);
        profileAmbient = std::move(*pa);
    }
    const std::string meshPath = (dir / fx["ground_truth"].value("mesh", "gt/mesh.glb")).string();
    pipeline::exporter::GlbReadOptions ro;
    ro.decodeTextures = false;
    auto head = pipeline::exporter::readGlb(meshPath, ro);
    if (!head) return fail(meshPath + ": " + head.error().message);

    tex::TextureInput input;
    input.mesh = &head->mesh;
    input.front = {*front, &*frontImage, frontAmbient ? &*frontAmbient : nullptr};
    input.profiles.push_back(
        {*profile, &*profileImage, profileAmbient ? &*profileAmbient : nullptr});
    std::optional<pipeline::core::View> alt;
    if (fx["images"].contains("profile_alt") && fx["views"].contains("profile_alt")) {
        auto v = loadView("profile_alt");
        auto im = loadImage("profile_alt");
        if (!v) return fail(v.error().message);
        if (!im) return fail(im.error().message);
        alt = *v;
        altImage = std::move(*im);
        // The second profile has no ambient frame of its own in the fixture; lighting then uses
        // the overlap estimate for all views.
        input.front.ambient = nullptr;
        input.profiles[0].ambient = nullptr;
        input.profiles.push_back({*alt, &*altImage, nullptr});
    }
    if (fx.contains("landmarks") && fx["landmarks"].contains("front") &&
        fx["landmarks"]["front"].size() == 68) {
        const auto& lm = fx["landmarks"]["front"];
        input.frontEyeCorners = std::array<Eigen::Vector2d, 2>{
            Eigen::Vector2d(lm[36][0].get<double>(), lm[36][1].get<double>()),
            Eigen::Vector2d(lm[45][0].get<double>(), lm[45][1].get<double>())};
    }
    std::optional<Image8> truth;
    if (fx.contains("ground_truth") && fx["ground_truth"].contains("texture")) {
        auto t = pipeline::core::readImage(
            (dir / fx["ground_truth"]["texture"].get<std::string>()).string());
        if (!t) return fail(t.error().message);
        truth = std::move(*t);
    }

    auto prepared = tex::prepareTexture(input, params);
    if (!prepared) return fail(prepared.error().message, kExitFailed);

    std::error_code ec;
    fs::create_directories(a.out, ec);
    if (ec) return fail("cannot create " + a.out + ": " + ec.message(), kExitFailed);
    const fs::path out(a.out);
    auto write = [&](const std::string& name, const Image8& im) {
        auto r = pipeline::core::writeImage((out / name).string(), im);
        if (!r) std::cerr << "headbooth texture: " << r.error().message << "\n";
        return r.ok();
    };
    bool ok = true;
    json report = {{"format", "headbooth-texture/1"},
                   {"fixture", a.fixture},
                   {"size", params.width},
                   {"methods", json::array()}};
    const auto& pr = *prepared;
    report["lighting"] = {
        {"applied", pr.lighting.applied},          {"from_ambient", pr.lighting.fromAmbient},
        {"id_ia_front", pr.lighting.ratioFront},   {"id_ia_profile", pr.lighting.ratioProfile},
        {"profile_gain", pr.lighting.profileGain}, {"scale", pr.lighting.scale},
        {"samples", pr.lighting.samples}};
    report["merging_lines"] = {{"stripes",
                                {{pr.lines.stripes[0].sl, pr.lines.stripes[0].sr},
                                 {pr.lines.stripes[1].sl, pr.lines.stripes[1].sr}}},
                               {"penalty", {pr.lines.leftPenalty, pr.lines.rightPenalty}}};
    report["lod"] = {{"regions", pr.merge.lodRegions}, {"texels", pr.merge.lodTexels}};
    if (pr.seed2Joints) report["seed2_joints"] = {(*pr.seed2Joints)[0], (*pr.seed2Joints)[1]};

    std::printf("%-11s %9s %9s %8s %7s %7s %9s %9s\n", "method", "seam/255", "detail", "blank",
                "PSNR", "SSIM", "wall ms", "cpu ms");
    for (std::size_t k = 0; k < methods.size(); ++k) {
        auto r = tex::finishTexture(pr, methods[k], params, truth ? &*truth : nullptr);
        if (!r) {
            std::cerr << "headbooth texture: " << tex::toString(methods[k]) << ": "
                      << r.error().message << "\n";
            ok = false;
            continue;
        }
        const std::string name = tex::toString(methods[k]);
        if (k == 0) {
            ok &= write("texture.png", r->texture);
            ok &= write("normal.png", r->normalMap);
            report["primary"] = name;
        } else {
            ok &= write("texture_" + name + ".png", r->texture);
        }
        const auto& m = r->metrics;
        std::printf("%-11s %9.2f %9.3f %8.4f %7.2f %7.3f %9.1f %9.1f\n", name.c_str(),
                    m.seam.step255, m.detailRetention, m.blankFraction,
                    m.groundTruth ? m.groundTruth->psnr : 0.0,
                    m.groundTruth ? m.groundTruth->ssim : 0.0, r->timings.total, r->timings.cpu);
        report["methods"].push_back(
            {{"method", name},
             {"metrics", metricsJson(*r)},
             {"timings_ms", timingsJson(r->timings)},
             {"compensation",
              {{"regions", r->compensation.regions},
               {"boundary_texels", r->compensation.boundaryTexels},
               {"mean_abs_boundary_diff_255", 255.0 * r->compensation.meanAbsBoundaryDiff}}}});
    }
    if (!a.noDebug) {
        fs::create_directories(out / "debug", ec);
        for (const auto& [name, im] : tex::preparedDebugImages(pr).images)
            ok &= write("debug/" + name + ".png", im);
    }
    auto w = pipeline::exporter::writeFileAtomically((out / "texture.json").string(),
                                                     report.dump(2) + "\n");
    if (!w) return fail(w.error().message, kExitFailed);
    return ok ? kExitOk : kExitFailed;
}

const RegisterCommand reg("texture", order::kTexture, [](CLI::App& parent, Context& ctx) {
    auto args = std::make_shared<TextureArgs>();
    CLI::App* cmd = parent.add_subcommand("texture",
                                          "Build the head texture (Lempitsky et al. §3) from a "
                                          "fixture's photographs on its ground-truth mesh");
    cmd->add_option("--fixture", args->fixture, "Fixture directory (headbooth fixtures synth)")
        ->required();
    cmd->add_option("--out", args->out, "Output directory")->required();
    cmd->add_option("--method", args->methods,
                    "compensate|multiband|poisson|none|seed2|weighted, a comma-separated list "
                    "(the first is texture.png, the others texture_<method>.png), or all")
        ->capture_default_str();
    cmd->add_option("--size", args->size,
                    "Atlas size in texels (square; default: [pipeline.texture] size = 2048)");
    cmd->add_flag("--no-lighting", args->noLighting,
                  "Skip the lighting correction (Lempitsky et al. §3.5)");
    cmd->add_flag("--no-debug", args->noDebug, "Do not write debug/ images");
    cmd->callback([args, &ctx] {
        args->configPath = ctx.configPath;
        ctx.exitCode = runTexture(*args);
    });
});

}  // namespace
}  // namespace headbooth::cli
