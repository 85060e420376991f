// `headbooth eval`: scores a processed result against a synthetic fixture's ground truth
// (landmark error, silhouette IoU, surface distance, texture PSNR/SSIM), or generates N
// fixtures, processes them and prints a table (docs/report.md "Evaluation").
#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <unordered_map>

#include <unistd.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "command.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/pipeline.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"

namespace headbooth::cli {
namespace {

namespace fs = std::filesystem;
namespace core = pipeline::core;
using json = nlohmann::json;

Result<json> readJsonFile(const fs::path& p) {
    std::ifstream f(p);
    if (!f) return makeError(Errc::NotFound, p.string() + ": cannot open");
    try {
        return json::parse(f);
    } catch (const std::exception& e) {
        return makeError(Errc::BadInput, p.string() + ": not valid JSON (" + e.what() + ")");
    }
}

Eigen::Vector2d pt(const json& j) {
    return {j[0].get<double>(), j[1].get<double>()};
}

double rms(const std::vector<double>& sq) {
    if (sq.empty()) return std::nan("");
    double s = 0;
    for (double v : sq) s += v;
    return std::sqrt(s / double(sq.size()));
}

/// Nearest-vertex distances from every point of `a` to the vertex set `b` (uniform grid).
std::vector<double> nearestDistances(const std::vector<Eigen::Vector3d>& a,
                                     const std::vector<core::Vec3f>& b, double cell = 4.0) {
    auto key = [cell](const Eigen::Vector3d& p) {
        return std::array<long, 3>{long(std::floor(p.x() / cell)), long(std::floor(p.y() / cell)),
                                   long(std::floor(p.z() / cell))};
    };
    auto hash = [](const std::array<long, 3>& k) {
        return std::size_t(k[0] * 73856093L ^ k[1] * 19349663L ^ k[2] * 83492791L);
    };
    std::unordered_map<std::size_t, std::vector<int>> grid;
    for (int i = 0; i < int(b.size()); ++i) grid[hash(key(b[i].cast<double>()))].push_back(i);
    std::vector<double> d(a.size(), std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < a.size(); ++i) {
        const auto k = key(a[i]);
        for (int r = 1; r <= 8 && !std::isfinite(d[i]); r *= 2)
            for (long dx = -r; dx <= r; ++dx)
                for (long dy = -r; dy <= r; ++dy)
                    for (long dz = -r; dz <= r; ++dz) {
                        auto it = grid.find(hash({k[0] + dx, k[1] + dy, k[2] + dz}));
                        if (it == grid.end()) continue;
                        for (int j : it->second)
                            d[i] = std::min(d[i], (b[j].cast<double>() - a[i]).norm());
                    }
    }
    return d;
}

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, std::size_t(p * double(v.size() - 1) + 0.5))];
}

json num(double v) {
    return std::isfinite(v) ? json(v) : json(nullptr);
}

/// Scores `result` (a `headbooth process` output directory) against the fixture `fx`.
Result<json> evaluate(const fs::path& fx, const fs::path& result) {
    auto fj = readJsonFile(fx / "fixture.json");
    if (!fj) return fj.error();
    auto rep = readJsonFile(result / "report.json");
    if (!rep) return rep.error();
    if (!(*rep)["error"].is_null())
        return makeError(Errc::Failed, (result / "report.json").string() + ": the run failed: " +
                                           (*rep)["error"]["message"].get<std::string>());
    auto head = pipeline::exporter::readGlb((result / "head.glb").string(),
                                            {1000.0, false, 64LL * 1024 * 1024});
    if (!head) return head.error();
    const core::Mesh& mesh = head->mesh;
    auto gtFront = core::viewFromJson((*fj)["views"]["front"]);
    auto gtProfile = core::viewFromJson((*fj)["views"]["profile"]);
    auto front = core::viewFromJson((*rep)["views"]["front"]["camera"]);
    auto profile = core::viewFromJson((*rep)["views"]["profile"]["camera"]);
    if (!gtFront || !gtProfile || !front || !profile)
        return makeError(Errc::BadInput, "fixture or report views unreadable");
    const auto& tmpl = pipeline::model::builtinTemplate();
    if (mesh.vertexCount() != tmpl.mesh.vertexCount())
        return makeError(Errc::BadInput, "head.glb has " + std::to_string(mesh.vertexCount()) +
                                             " vertices, the built-in template " +
                                             std::to_string(tmpl.mesh.vertexCount()) +
                                             ": eval needs the built-in template");
    const json& gl = (*fj)["landmarks"];
    json out;

    // Landmarks, two different questions. `landmark_rms_px` is the pipeline's own reprojection
    // RMS: the fitted model's landmarks against the points the detector found, as the report states
    // it. `landmark_error_px` / `detection_error_px` compare the model's and the detector's points
    // with the ground truth (inner points 17–67; the jaw line is a contour, not fixed vertices):
    // they include the detector's own error (up to 2 % of the face height, ≈ 10 px at 1600×1200).
    std::vector<double> modelF, detF, modelP, detP;
    const json& dl = (*rep)["detection"]["front"]["landmarks"];
    for (int i = 17; i < 68; ++i) {
        const Eigen::Vector2d g = pt(gl["front"][i]);
        if (tmpl.front[i].vertex >= 0)
            modelF.push_back(
                (front->project(mesh.positions[tmpl.front[i].vertex].cast<double>()) - g)
                    .squaredNorm());
        if (!dl[i].is_null()) detF.push_back((pt(dl[i]) - g).squaredNorm());
    }
    const json& dp = (*rep)["detection"]["profile"]["landmarks"];
    for (const auto& [name, v] : tmpl.profile) {
        if (!gl["profile"].contains(name)) continue;
        const Eigen::Vector2d g = pt(gl["profile"][name]);
        modelP.push_back((profile->project(mesh.positions[v].cast<double>()) - g).squaredNorm());
        if (dp.contains(name)) detP.push_back((pt(dp[name]) - g).squaredNorm());
    }
    const json& fitRms = (*rep)["metrics"]["landmark_rms_px"];
    out["landmark_rms_px"] = {{"front", fitRms.value("front", json(nullptr))},
                              {"profile", fitRms.value("profile", json(nullptr))}};
    out["landmark_error_px"] = {{"front", num(rms(modelF))}, {"profile", num(rms(modelP))}};
    out["detection_error_px"] = {{"front", num(rms(detF))}, {"profile", num(rms(detP))}};

    // Silhouettes: the fitted mesh rendered in the result's views against the true masks.
    auto maskF = core::readImage((fx / "gt/silhouette_front.png").string(), true);
    auto maskP = core::readImage((fx / "gt/silhouette_profile.png").string(), true);
    if (!maskF || !maskP)
        return makeError(Errc::NotFound, "fixture ground-truth silhouettes missing");
    out["silhouette_iou"] = {{"front", pipeline::fit::silhouetteIoU(mesh, *front, *maskF)},
                             {"profile", pipeline::fit::silhouetteIoU(mesh, *profile, *maskP)}};

    // Surface distance: each fitted vertex is carried into the ground-truth head frame through
    // the photographs (its front and profile pixels, least squares under the true cameras, all
    // orthographic: the 2×4 affine rows of P), then compared with the true mesh's vertices.
    if (gtFront->projection == core::Projection::Orthographic &&
        front->projection == core::Projection::Orthographic) {
        auto gtMesh = pipeline::exporter::readGlb((fx / "gt/mesh.glb").string(),
                                                  {1000.0, false, 64LL * 1024 * 1024});
        if (!gtMesh) return gtMesh.error();
        Eigen::Matrix<double, 4, 3> A;
        Eigen::Vector4d c;
        const auto Pf = gtFront->projectionMatrix(), Pp = gtProfile->projectionMatrix();
        A << Pf.block<2, 3>(0, 0), Pp.block<2, 3>(0, 0);
        c << Pf.block<2, 1>(0, 3), Pp.block<2, 1>(0, 3);
        const Eigen::Matrix<double, 3, 4> pinv = (A.transpose() * A).inverse() * A.transpose();
        std::vector<Eigen::Vector3d> mapped;
        mapped.reserve(mesh.vertexCount());
        for (const auto& v : mesh.positions) {
            Eigen::Vector4d b;
            b << front->project(v.cast<double>()), profile->project(v.cast<double>());
            mapped.push_back(pinv * (b - c));
        }
        std::vector<Eigen::Vector3d> gtPts;
        for (const auto& v : gtMesh->mesh.positions) gtPts.push_back(v.cast<double>());
        std::vector<core::Vec3f> mappedF;
        for (const auto& m : mapped) mappedF.push_back(m.cast<float>());
        const auto d1 = nearestDistances(mapped, gtMesh->mesh.positions);
        const auto d2 = nearestDistances(gtPts, mappedF);
        std::vector<double> all = d1;
        all.insert(all.end(), d2.begin(), d2.end());
        double mean = 0;
        for (double v : all) mean += std::isfinite(v) ? v : 0;
        out["surface_distance_mm"] = {{"mean", mean / double(all.size())},
                                      {"p95", percentile(all, 0.95)},
                                      {"kind", "symmetric nearest-vertex"}};
    } else {
        out["surface_distance_mm"] = nullptr;  // needs orthographic cameras (see docs)
    }
    const json& m = (*rep)["metrics"];
    out["texture_psnr_db"] = m.contains("texture_psnr_db") ? m["texture_psnr_db"] : json(nullptr);
    out["texture_ssim"] = m.contains("texture_ssim") ? m["texture_ssim"] : json(nullptr);
    out["seam_step"] = m.value("seam_step", json(nullptr));
    out["timings_ms"] = (*rep)["timings_ms"];
    return out;
}

double median(std::vector<double> v) {
    v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }),
            v.end());
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double get(const json& j, const char* a, const char* b = nullptr) {
    const json* x = &j;
    if (!x->contains(a)) return std::nan("");
    x = &(*x)[a];
    if (b) {
        if (!x->is_object() || !x->contains(b)) return std::nan("");
        x = &(*x)[b];
    }
    return x->is_number() ? x->get<double>() : std::nan("");
}

struct EvalArgs {
    std::string fixture, result, size = "1600x1200", keep;
    int suite = 0;
    std::uint64_t firstSeed = 1;
    bool reuse = false;
};

int runSuite(const EvalArgs& a, const Context& ctx) {
    const auto size = parseAxB(a.size);
    if (!size) {
        std::cerr << "headbooth eval: --size '" << a.size << "' is not WIDTHxHEIGHT\n";
        return kExitUsage;
    }
    const int w = size->first, h = size->second;
    config::Loaded loaded;
    try {
        loaded = config::load(ctx.configPath);
    } catch (const config::ConfigError& e) {
        std::cerr << "headbooth eval: " << e.what() << "\n";
        return kExitUsage;
    }
    auto pipe = pipeline::Pipeline::create(loaded.config.pipeline);
    if (!pipe) {
        std::cerr << "headbooth eval: " << pipe.error().message << "\n";
        return kExitFailed;
    }
    auto source = pipeline::synth::builtinTemplateSource();
    if (!source) {
        std::cerr << "headbooth eval: " << source.error().message << "\n";
        return kExitFailed;
    }
    // Without --keep the fixtures and results live in a scratch directory: a scored seed's are
    // removed at once (a fixture is ~50 MB), a failed seed's stay for inspection, and the
    // directory goes on every return or exception unless a seed failed.
    const bool keep = !a.keep.empty();
    fs::path root;
    if (keep) {
        root = a.keep;
        fs::create_directories(root);
    } else {
        // A fresh directory of its own (a kept one from an earlier run is never reused).
        std::string pattern = (fs::temp_directory_path() / "headbooth-eval-XXXXXX").string();
        if (!::mkdtemp(pattern.data())) {
            std::cerr << "headbooth eval: cannot create a scratch directory in "
                      << fs::temp_directory_path().string() << ": " << std::strerror(errno)
                      << "\n";
            return kExitFailed;
        }
        root = pattern;
    }
    struct Scratch {
        fs::path dir;
        ~Scratch() {
            std::error_code ec;
            if (!dir.empty()) fs::remove_all(dir, ec);
        }
    } scratch{keep ? fs::path() : root};
    std::cout
        << "seed  ok  lmk_f  lmk_p  gt_f   gt_p   iou_f   iou_p   surf_mm  psnr_dB  ssim   ms\n";
    std::vector<double> lf, lp, gf, gp, iof, iop, surf, psnr, ssim, ms;
    int failures = 0;
    json rows = json::array();
    for (int i = 0; i < a.suite; ++i) {
        const std::uint64_t seed = a.firstSeed + std::uint64_t(i);
        const fs::path fx = root / ("fixture-" + std::to_string(seed));
        const fs::path res = root / ("result-" + std::to_string(seed));
        // --reuse-fixtures: a fixture an earlier --keep run wrote for this seed and size is used
        // as it is (generating one is most of a run's time).
        bool reuse = false;
        if (a.reuse) {
            auto fj = readJsonFile(fx / "fixture.json");
            reuse = fj && fj->value("seed", std::uint64_t(0)) == seed &&
                    fj->value("width", 0) == w && fj->value("height", 0) == h;
        }
        if (!reuse) fs::remove_all(fx);
        fs::remove_all(res);
        fs::create_directories(res);
        pipeline::synth::FixtureOptions fo;
        fo.seed = seed;
        fo.width = w;
        fo.height = h;
        std::string synthError;
        if (!reuse)
            if (auto written = pipeline::synth::writeFixture(*source, fo, fx.string()); !written)
                synthError = written.error().message;
        json row = {{"seed", seed}};
        std::string why;
        if (synthError.empty()) {
            auto gt = core::readImage((fx / "gt/texture.png").string());
            pipeline::PipelineInputs in;
            in.front = (fx / "front.png").string();
            in.profile = (fx / "profile.png").string();
            in.frontAmbient = (fx / "front_ambient.png").string();
            in.profileAmbient = (fx / "profile_ambient.png").string();
            pipeline::RunOptions opt;
            opt.formats = std::vector<config::ExportFormat>{config::ExportFormat::Glb};
            if (gt) opt.groundTruthTexture = &*gt;
            auto out = (*pipe)->run(in, opt, res.string());
            (void)pipeline::writeReport(res.string(), out.report);
            if (out.ok) {
                auto e = evaluate(fx, res);
                if (e)
                    row["eval"] = *e;
                else
                    why = e.error().message;
            } else {
                why = errcName(out.error->code) + ": " + out.error->message;
            }
        } else {
            why = "synth: " + synthError;
        }
        const bool ok = why.empty();
        if (!keep && ok) {
            std::error_code ec;
            fs::remove_all(fx, ec);
            fs::remove_all(res, ec);
        }
        row["ok"] = ok;
        if (!ok) {
            row["error"] = why;
            ++failures;
            scratch.dir.clear();  // keep the failed seed's fixture and result
            std::cout << std::setw(4) << seed << "  no   " << why << "\n";
            rows.push_back(row);
            continue;
        }
        const json& e = row["eval"];
        lf.push_back(get(e, "landmark_rms_px", "front"));
        lp.push_back(get(e, "landmark_rms_px", "profile"));
        gf.push_back(get(e, "landmark_error_px", "front"));
        gp.push_back(get(e, "landmark_error_px", "profile"));
        iof.push_back(get(e, "silhouette_iou", "front"));
        iop.push_back(get(e, "silhouette_iou", "profile"));
        surf.push_back(get(e, "surface_distance_mm", "mean"));
        psnr.push_back(get(e, "texture_psnr_db"));
        ssim.push_back(get(e, "texture_ssim"));
        ms.push_back(get(e, "timings_ms", "total"));
        std::cout << std::fixed << std::setw(4) << seed << "  yes " << std::setprecision(2)
                  << std::setw(6) << lf.back() << " " << std::setw(6) << lp.back() << " "
                  << std::setw(6) << gf.back() << " " << std::setw(6) << gp.back() << " "
                  << std::setprecision(4) << std::setw(7) << iof.back() << " " << std::setw(7)
                  << iop.back() << " " << std::setprecision(2) << std::setw(8) << surf.back() << " "
                  << std::setw(8) << psnr.back() << " " << std::setprecision(3) << std::setw(6)
                  << ssim.back() << " " << std::setprecision(0) << std::setw(5) << ms.back()
                  << "\n";
        rows.push_back(row);
    }
    std::cout << std::fixed << "median    " << std::setprecision(2) << std::setw(6) << median(lf)
              << " " << std::setw(6) << median(lp) << " " << std::setw(6) << median(gf) << " "
              << std::setw(6) << median(gp) << " " << std::setprecision(4) << std::setw(7)
              << median(iof) << " " << std::setw(7) << median(iop) << " " << std::setprecision(2)
              << std::setw(8) << median(surf) << " " << std::setw(8) << median(psnr) << " "
              << std::setprecision(3) << std::setw(6) << median(ssim) << " " << std::setprecision(0)
              << std::setw(5) << median(ms) << "\n";
    std::cout << (a.suite - failures) << "/" << a.suite << " runs succeeded";
    if (keep)
        std::cout << "; fixtures, results and suite.json in " << root.string();
    else if (failures)
        std::cout << "; the failed seeds' fixtures and results are in " << root.string();
    std::cout << "\n";
    if (keep) {
        json summary = {
            {"runs", rows},
            {"median",
             {{"landmark_rms_px", {{"front", num(median(lf))}, {"profile", num(median(lp))}}},
              {"landmark_error_px", {{"front", num(median(gf))}, {"profile", num(median(gp))}}},
              {"silhouette_iou", {{"front", num(median(iof))}, {"profile", num(median(iop))}}},
              {"surface_distance_mm", num(median(surf))},
              {"texture_psnr_db", num(median(psnr))},
              {"texture_ssim", num(median(ssim))},
              {"total_ms", num(median(ms))}}}};
        std::ofstream(root / "suite.json") << summary.dump(2) << "\n";
    }
    return failures ? kExitFailed : kExitOk;
}

int runEval(const EvalArgs& a, const Context& ctx) {
    if (a.suite > 0) return runSuite(a, ctx);
    if (a.fixture.empty() || a.result.empty()) {
        std::cerr << "headbooth eval: give --fixture DIR --result DIR, or --suite N\n";
        return kExitUsage;
    }
    auto e = evaluate(a.fixture, a.result);
    if (!e) {
        std::cerr << "headbooth eval: " << e.error().code << ": " << e.error().message << "\n";
        return e.error().code == Errc::Failed ? kExitFailed : kExitUsage;
    }
    std::cout << e->dump(2) << "\n";
    return kExitOk;
}

const RegisterCommand reg("eval", order::kEval, [](CLI::App& parent, Context& ctx) {
    auto a = std::make_shared<EvalArgs>();
    CLI::App* cmd = parent.add_subcommand(
        "eval", "Score a result against a synthetic fixture's ground truth, or run a suite");
    cmd->add_option("--fixture", a->fixture, "Fixture directory (headbooth fixtures synth)");
    cmd->add_option("--result", a->result, "Output directory of headbooth process");
    cmd->add_option("--suite", a->suite,
                    "Generate N fixtures (seeds 1..N), process each, print a table")
        ->check(CLI::Range(1, 1000));
    cmd->add_option("--first-seed", a->firstSeed, "First seed of the suite (default 1)");
    cmd->add_option("--size", a->size, "Suite image size WIDTHxHEIGHT (default 1600x1200)");
    cmd->add_option("--keep", a->keep,
                    "Suite: write fixtures, results and suite.json here (default: only a failed "
                    "seed's fixture and result are kept, in a temp dir)");
    cmd->add_flag("--reuse-fixtures", a->reuse,
                  "Suite: use the fixtures already in --keep DIR (same seed and size) instead of "
                  "generating them again");
    cmd->callback([a, &ctx] { ctx.exitCode = runEval(*a, ctx); });
});

}  // namespace
}  // namespace headbooth::cli
