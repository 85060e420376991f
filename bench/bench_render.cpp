// Rasterising the built-in template (docs/architecture.md §11): front and profile views at
// 1600×1200, orthographic and pinhole, plus the 2048² UV rasterisation that texture inverse mapping
// uses and the Lambert shading pass used by previews.
#include <benchmark/benchmark.h>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/shading.h"
#include "headbooth/pipeline/model/head_template.h"

namespace core = headbooth::pipeline::core;
namespace model = headbooth::pipeline::model;

namespace {

core::View boothView(bool profile, bool pinhole) {
    const Eigen::Matrix3d R = profile ? core::View::profileRotation(core::ProfileSide::Left)
                                      : core::View::frontRotation();
    const Eigen::Vector3d lookAt(0, -35, 0);
    // The head (≈ 300 mm with neck) fills most of the 1200 px height.
    if (pinhole)
        return core::View::pinhole(profile ? "profile" : "front", 1600, 1200, R, 3400.0, lookAt,
                                   1000.0);
    return core::View::orthographic(profile ? "profile" : "front", 1600, 1200, R, 3.4, lookAt, 800,
                                    600);
}

void renderFrontAndProfile(benchmark::State& state) {
    const core::Mesh& mesh = model::builtinTemplate().mesh;
    const bool pinhole = state.range(0) != 0;
    const core::View front = boothView(false, pinhole), profile = boothView(true, pinhole);
    core::RasterOptions opt;
    opt.threads = int(state.range(1));
    for (auto _ : state) {
        auto a = core::rasterizeView(mesh, front, opt);
        auto b = core::rasterizeView(mesh, profile, opt);
        benchmark::DoNotOptimize(a.triangle.data());
        benchmark::DoNotOptimize(b.triangle.data());
    }
    state.counters["triangles"] = double(mesh.triangleCount());
    state.SetLabel(pinhole ? "pinhole" : "orthographic");
}
BENCHMARK(renderFrontAndProfile)
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->ArgNames({"pinhole", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void rasterizeUv2048(benchmark::State& state) {
    const core::Mesh& mesh = model::builtinTemplate().mesh;
    core::RasterOptions opt;
    opt.threads = int(state.range(0));
    for (auto _ : state) {
        auto uv = core::rasterizeUv(mesh, 2048, 2048, opt);
        benchmark::DoNotOptimize(uv.triangle.data());
    }
}
BENCHMARK(rasterizeUv2048)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void shadeFront(benchmark::State& state) {
    const core::Mesh& mesh = model::builtinTemplate().mesh;
    const core::View front = boothView(false, false);
    const auto buf = core::rasterizeView(mesh, front);
    for (auto _ : state) {
        auto img = core::shadeLambert(mesh, front, buf);
        benchmark::DoNotOptimize(img.data.data());
    }
}
BENCHMARK(shadeFront)->Unit(benchmark::kMillisecond)->UseRealTime();

void generateTemplate(benchmark::State& state) {
    for (auto _ : state) {
        auto t = model::generateTemplate();
        benchmark::DoNotOptimize(t.mesh.positions.data());
    }
}
BENCHMARK(generateTemplate)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
