// Texture stage benchmarks: the fast compensation against the naive O(N·K) formula on a 2048²
// atlas, and the whole stage at 2048² on the rendered test scene.
#include <benchmark/benchmark.h>

#include <random>

#include <sys/resource.h>

#include "../tests/texture/texture_scene.h"
#include "headbooth/pipeline/texture/compensation.h"
#include "headbooth/pipeline/texture/texture.h"

using namespace headbooth::pipeline;
using namespace headbooth::pipeline::texture;

namespace {

// A 2048² atlas split like the real merge: profile regions left of a wiggly line at u ≈ 0.39
// and right of its mirror, plus two nose-side LOD regions; returns the left region's problem.
struct Problem {
    std::vector<TexelPoint> targets;
    std::vector<BoundarySample> sources;
};

Problem leftRegion(int size) {
    Problem p;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> d(-0.1f, 0.1f);
    int edge = size * 39 / 100;
    for (int y = 0; y < size; ++y) {
        edge = std::clamp(edge + static_cast<int>(rng() % 3) - 1, size * 30 / 100, size * 45 / 100);
        for (int x = 0; x <= edge; ++x) {
            if (x == edge)
                p.sources.push_back({x, y, {d(rng), d(rng), d(rng)}});
            else
                p.targets.push_back({x, y});
        }
    }
    return p;
}

const Problem& problem() {
    static const Problem p = leftRegion(2048);
    return p;
}

void BM_CompensationFast2048(benchmark::State& state) {
    const Problem& p = problem();
    const int threads = static_cast<int>(state.range(0));
    for (auto _ : state) {
        auto r = inverseSquareFast(p.targets, p.sources, {16, threads});
        benchmark::DoNotOptimize(r.data());
    }
    state.counters["targets"] = double(p.targets.size());
    state.counters["boundary"] = double(p.sources.size());
}
// Arg = threads. With 1 thread the CPU column is the whole cost, comparable with the brute force
// (also single-threaded) even on a loaded machine.
BENCHMARK(BM_CompensationFast2048)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The field on 2×2 cells, interpolated (CompensationPass::coarse = 2, the stage's default for
// the profile regions). Args = threads, cell size.
void BM_CompensationCoarse2048(benchmark::State& state) {
    const Problem& p = problem();
    const int threads = static_cast<int>(state.range(0));
    for (auto _ : state) {
        auto r =
            coarseInverseSquare(p.targets, p.sources, static_cast<int>(state.range(1)), threads);
        benchmark::DoNotOptimize(r.data());
    }
}
BENCHMARK(BM_CompensationCoarse2048)
    ->Args({1, 2})
    ->Args({1, 4})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The naive formula (single thread) on every 64th target row of the same region: 1/64 of the
// work; multiply its time by 1/fraction for the full region.
void BM_CompensationBruteForce2048(benchmark::State& state) {
    const Problem& p = problem();
    std::vector<TexelPoint> sub;
    for (const auto& t : p.targets)
        if (t.y % 64 == 0) sub.push_back(t);
    for (auto _ : state) {
        auto r = inverseSquareBruteForce(sub, p.sources);
        benchmark::DoNotOptimize(r.data());
    }
    state.counters["fraction"] = double(sub.size()) / p.targets.size();
}
BENCHMARK(BM_CompensationBruteForce2048)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

// The stage's inputs, and one untimed warm-up run of the stage: the appliance rasterises its
// template's UV layout once and then textures one capture after another in a warm heap, so the
// repetitions measure that steady state; the warm-up run's own time (UV rasterisation, first
// page faults) is reported as `cold_stage_ms`.
TextureInput stageInput(const headbooth::texture_test::Scene& s) {
    TextureInput in;
    in.mesh = &s.mesh;
    in.front = {s.front, &s.frontImage, &s.frontAmbient};
    in.profiles = {{s.profile, &s.profileImage, &s.profileAmbient}};
    in.frontEyeCorners = s.eyeCorners;
    return in;
}
struct StageData {
    headbooth::texture_test::Scene scene = headbooth::texture_test::makeScene(2048, 1, 4.0);
    double coldStageMs = 0;
    StageData() {
        TextureParams p;
        p.debugImages = false;
        if (auto r = generateTexture(stageInput(scene), p)) coldStageMs = r->timings.total;
    }
};
const StageData& stageData() {
    static const StageData d;
    return d;
}

void BM_TextureStage2048(benchmark::State& state) {
    const auto& s = stageData().scene;
    TextureParams p;
    p.debugImages = false;
    p.method = static_cast<TextureMethod>(state.range(0));
    const TextureInput in = stageInput(s);
    TextureTimings t;
    std::uint32_t hash = 2166136261u;
    long faults = 0;
    for (auto _ : state) {
        rusage ru0{}, ru1{};
        getrusage(RUSAGE_SELF, &ru0);
        auto r = generateTexture(in, p);
        getrusage(RUSAGE_SELF, &ru1);
        faults = ru1.ru_minflt - ru0.ru_minflt;
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        t = r->timings;
        benchmark::DoNotOptimize(r->texture.data.data());
        // FNV-1a of the 8-bit texture: speed changes that keep the outputs byte-identical
        // show the same value.
        hash = 2166136261u;
        for (std::uint8_t b : r->texture.data) hash = (hash ^ b) * 16777619u;
    }
    state.counters["texture_fnv"] = double(hash);
    state.counters["surface_ms"] = t.surface;
    state.counters["mapping_ms"] = t.mapping;
    state.counters["lighting_ms"] = t.lighting;
    state.counters["lines_ms"] = t.lines;
    state.counters["merge_ms"] = t.merge;
    state.counters["comp_ms"] = t.compensation;
    state.counters["blank_ms"] = t.blank;
    state.counters["normal_ms"] = t.normal;
    state.counters["stage_ms"] = t.total;
    state.counters["stage_cpu_ms"] = t.cpu;
    state.counters["cold_stage_ms"] = stageData().coldStageMs;
    // Texture metrics (seam step, detail retention): after the stage, in the pipeline's stage.
    state.counters["metrics_ms"] = t.metrics;
    // Minor page faults of the run (fresh pages touched: heap growth, per-thread arenas).
    state.counters["faults"] = double(faults);
    // Process CPU per step (all threads): comparable on the loaded, shared machine.
    state.counters["c_map"] = t.cpuSteps.mapping;
    state.counters["c_light"] = t.cpuSteps.lighting;
    state.counters["c_lines"] = t.cpuSteps.lines;
    state.counters["c_merge"] = t.cpuSteps.merge;
    state.counters["c_comp"] = t.cpuSteps.compensation;
    state.counters["c_blank"] = t.cpuSteps.blank;
    state.counters["c_normal"] = t.cpuSteps.normal;
    state.SetLabel(toString(p.method));
}
// One run per repetition, 7 repetitions after the warm-up run of stageData(): the aggregates
// give the median wall time and the spread, which is large on a shared machine.
BENCHMARK(BM_TextureStage2048)
    ->Arg(static_cast<int>(TextureMethod::Compensate))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(7);

}  // namespace

BENCHMARK_MAIN();
