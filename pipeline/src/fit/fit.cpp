#include "headbooth/pipeline/fit/fit.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "fit_internal.h"

namespace headbooth::pipeline::fit {

using namespace detail;
using Clock = std::chrono::steady_clock;

// ---------- driver ----------

Result<FitResult> fitHead(const Observations& obs, const model::HeadTemplate& tmpl,
                          const FitParams& params,
                          const registration::RegistrationParams& regParams) {
    auto reg = registration::registerViews(obs, tmpl, regParams);
    if (!reg) return reg.error();
    reg->frontHeightOnly = frontHeightOnly(*reg, tmpl, params);
    FitResult result;
    result.views = *reg;
    result.mesh = tmpl.mesh;
    std::vector<Target> targets = buildTargets(obs, tmpl, *reg, result.mesh, params);
    // Pinhole targets depend on the landmark depths: rebuild them from the current mesh after
    // each step (orthographic targets do not change).
    const bool pinhole = reg->front.projection == core::Projection::Pinhole ||
                         reg->profile.projection == core::Projection::Pinhole;
    auto retarget = [&] {
        if (pinhole) targets = buildTargets(obs, tmpl, *reg, result.mesh, params);
    };

    const CellCounts frontPhoto = cellCounts(obs.frontMask, params.metricsDownscale);
    const CellCounts profilePhoto = cellCounts(obs.profileMask, params.metricsDownscale);
    // The coverage the last measure rasterised (front, profile): the contour step's first round
    // starts from the same mesh and takes it when the grids agree.
    std::array<Mask, 2> lastCoverage;
    // The final figure (the one report.json gives and FitFailed tests) is taken at full
    // resolution: on seed 7 the half-resolution estimate
    // is 0.0032 below the full-resolution IoU (0.9942 vs 0.9974), beyond the 0.002 the
    // per-step figures are held to.
    auto measure = [&](StepMetrics& m, bool exact) {
        std::tie(m.frontRmsPx, m.profileRmsPx) = landmarkRms(result.mesh, tmpl, *reg, obs);
        const Graph& g = *templateGraph(tmpl.mesh);
        const int ds = exact ? 1 : params.metricsDownscale;
        // The photo's cell counts at full resolution, when the per-step ones are coarser.
        CellCounts frontExact, profileExact;
        if (ds != params.metricsDownscale) {
            frontExact = cellCounts(obs.frontMask, 1);
            profileExact = cellCounts(obs.profileMask, 1);
        }
        const CellCounts& fp = ds == params.metricsDownscale ? frontPhoto : frontExact;
        const CellCounts& pp = ds == params.metricsDownscale ? profilePhoto : profileExact;
        bothViews(
            params.threads,
            [&] {
                lastCoverage[0] = coverage(result.mesh, reg->front, ds, g);
                m.frontIoU = fp.empty() ? 0.0 : iou(lastCoverage[0], fp);
            },
            [&] {
                lastCoverage[1] = coverage(result.mesh, reg->profile, ds, g);
                m.profileIoU = pp.empty() ? 0.0 : iou(lastCoverage[1], pp);
            });
        m.flippedTriangles = flippedTriangles(result.mesh, tmpl.mesh);
        m.measured = true;
    };
    auto record = [&](const std::string& step, Clock::time_point t0) {
        StepMetrics m;
        m.step = step;
        m.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        if (params.metrics) measure(m, false);
        result.steps.push_back(m);
    };
    record("template", Clock::now());
    if (params.globalScale) {
        const auto t0 = Clock::now();
        applyGlobal(result.mesh, tmpl, obs, *reg, targets, params);
        retarget();
        if (pinhole) applyGlobalShift(result.mesh, targets);
        record("global", t0);
    }
    if (params.localFeatures) {
        const auto t0 = Clock::now();
        const std::vector<Vec3> before = result.mesh.positions;
        applyLocal(result.mesh, tmpl, targets, params);
        unflip(result.mesh, before, tmpl.mesh, *templateGraph(tmpl.mesh));
        retarget();
        record("local", t0);
    }
    if (params.rbf) {
        const auto t0 = Clock::now();
        const std::vector<Vec3> before = result.mesh.positions;
        if (auto r = applyRbf(result.mesh, targets, params); !r) return r.error();
        // Exact interpolation of noisy, closely spaced detections can fold the surface between
        // them: let the neighbours follow, else pull folded triangles back towards the pre-RBF
        // shape.
        const std::shared_ptr<const Graph> graph = templateGraph(tmpl.mesh);
        const std::vector<char> pins = pinnedVertices(targets, *graph);
        unflip(result.mesh, before, tmpl.mesh, *graph, params.unflipFollow ? &pins : nullptr);
        retarget();
        record("rbf", t0);
    }
    if (params.contours) {
        const auto t0 = Clock::now();
        const std::shared_ptr<const Graph> graph = templateGraph(tmpl.mesh);
        const std::vector<Vec3> before = result.mesh.positions;
        const bool reuse = params.metrics && params.metricsDownscale == params.maskDownscale;
        applyContours(result.mesh, tmpl, obs, *reg, params, *graph,
                      reuse ? &lastCoverage : nullptr);
        // Contour moves must not drag the feature points: re-pin them with one RBF pass.
        if (params.rbf && params.contourRepin) {
            std::vector<Target> pins;
            for (const Target& t : targets)
                if (std::find(params.repinExclude.begin(), params.repinExclude.end(), t.name) ==
                    params.repinExclude.end())
                    pins.push_back(t);
            if (params.repinRadiusMm > 0)
                applyLocalRepin(result.mesh, pins, params);
            else
                applyRbfStage(result.mesh, pins, params);
        }
        const std::vector<char> pins = pinnedVertices(targets, *graph);
        unflip(result.mesh, before, tmpl.mesh, *graph,
               params.unflipFollow && params.contourRepin ? &pins : nullptr);
        record("contour", t0);
    }
    recomputeNormals(result.mesh, *templateGraph(tmpl.mesh));
    measure(result.steps.back(), true);
    {
        StepMetrics& m = result.steps.back();
        const std::int32_t menton = tmpl.landmarkVertex("menton");
        const Vector3d chin = menton >= 0 ? pos(result.mesh, menton) : Vector3d::Zero();
        // The profile is compared down to a quarter of the head's height below the chin, as the
        // reference masks of the real development set are (tests/data/realpairs/README.md):
        // a profile whose points were found on the forehead puts the fitted chin at the nose,
        // and the face below it, uncovered, must count.
        double top = chin.y();
        for (const auto& p : result.mesh.positions) top = std::max(top, double(p.y()));
        const Vector3d profileLine = chin - 0.25 * (top - chin.y()) * Vector3d::UnitY();
        const Vector3d eyes = 0.5 * (pos(result.mesh, tmpl.front[36].vertex) +
                                     pos(result.mesh, tmpl.front[45].vertex));
        bothViews(
            params.threads,
            [&] {
                std::array<Vector2d, 17> jaw;
                std::copy_n(obs.front.begin(), 17, jaw.begin());
                const FrontOverlap o =
                    frontOverlap(lastCoverage[0], obs.frontMask, reg->front, chin, eyes, jaw);
                m.frontHeadIoU = o.headIoU;
                m.frontUpperIoU = o.upperIoU;
                m.frontLowerInside = o.lowerInside;
                m.frontFaceCovered = o.faceCovered;
            },
            [&] {
                m.profileHeadIoU =
                    headIoU(lastCoverage[1], obs.profileMask, reg->profile, profileLine);
            });
    }
    fitWarps(result, tmpl, obs, params);
    const StepMetrics& last = result.steps.back();
    // Three decimals: a figure just under the bound must not read as the bound itself.
    auto fmt = [](double v) {
        char text[32];
        std::snprintf(text, sizeof text, "%.3f", v);
        return std::string(text);
    };
    if (last.frontUpperIoU < params.minFrontUpperIoU)
        return makeError(Errc::FitFailed,
                         "the fitted head does not match the front photograph (silhouette "
                         "overlap above the eyes " +
                             fmt(last.frontUpperIoU) + ", need " + fmt(params.minFrontUpperIoU) +
                             ")");
    if (last.frontLowerInside < params.minFrontLowerInside)
        return makeError(Errc::FitFailed,
                         "the fitted head reaches outside the front photograph's head outline "
                         "between the eyes and the chin (" +
                             fmt(last.frontLowerInside) + " of it inside, need " +
                             fmt(params.minFrontLowerInside) + ")");
    if (last.frontFaceCovered < params.minFrontFaceCovered)
        return makeError(Errc::FitFailed,
                         "the fitted head leaves part of the face uncovered in the front "
                         "photograph (" +
                             fmt(last.frontFaceCovered) +
                             " of the face inside the jaw line "
                             "between the eyes and the chin covered, need " +
                             fmt(params.minFrontFaceCovered) + ")");
    if (last.profileHeadIoU < params.minIoU)
        return makeError(Errc::FitFailed,
                         "the fitted head does not match the profile photograph (silhouette "
                         "overlap of the head and the top of the neck " +
                             fmt(last.profileHeadIoU) + ", need " + fmt(params.minIoU) + ")");
    // The un-flip pass after each step leaves no fold unless the template had one; should one
    // remain, the head is not shown as a success.
    if (last.flippedTriangles > 0)
        return makeError(Errc::FitFailed, "the fitted head folds over itself (" +
                                              std::to_string(last.flippedTriangles) +
                                              " triangles turned over)");
    if (last.frontRmsPx > params.maxLandmarkRmsPx || last.profileRmsPx > params.maxLandmarkRmsPx)
        return makeError(Errc::FitFailed,
                         "the fitted head misses the facial landmarks (RMS front " +
                             fmt(last.frontRmsPx) + " px, profile " + fmt(last.profileRmsPx) +
                             " px)");
    return result;
}

}  // namespace headbooth::pipeline::fit

namespace headbooth::pipeline::fit {

FitParams paramsFromConfig(const config::PipelineFitConfig& c) {
    FitParams p;
    p.globalScale = c.globalScale;
    p.localFeatures = c.localTransforms;
    p.rbf = c.rbf;
    p.contours = c.contour;
    p.globalScaleMin = c.minScale;
    p.globalScaleMax = c.maxScale;
    return p;
}

}  // namespace headbooth::pipeline::fit
