// End-to-end pipeline benchmark (issue 11 point 6): a 1600×1200 synthetic pair (seed 2) →
// fitted mesh + 2048² texture + head.glb, through the Pipeline facade as `headbooth process`
// runs it. Model loading happens once, outside the timed loop, and is reported as a counter.
// Per-stage times come from the runs' own report.json timings (counters, ms per run).
// docs/performance.md records the figures.
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <filesystem>
#include <map>

#include "headbooth/config/config.h"
#include "headbooth/pipeline/pipeline.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"

namespace fs = std::filesystem;
using namespace headbooth;

namespace {

const fs::path& fixtureDir() {
    static const fs::path dir = [] {
        const fs::path d = fs::temp_directory_path() / "headbooth-bench-pipeline-1600x1200-s2";
        if (!fs::exists(d / "fixture.json")) {
            auto src = pipeline::synth::builtinTemplateSource();
            pipeline::synth::FixtureOptions o;
            o.seed = 2;
            o.force = true;
            auto r = pipeline::synth::writeFixture(src.value(), o, d.string());
            if (!r) throw std::runtime_error(r.error().message);
        }
        return d;
    }();
    return dir;
}

pipeline::Pipeline& thePipeline() {
    static std::unique_ptr<pipeline::Pipeline> p = [] {
        config::Config cfg;  // defaults: 2048² atlas, glb
        auto r = pipeline::Pipeline::create(cfg.pipeline);
        if (!r) throw std::runtime_error(r.error().message);
        return std::move(*r);
    }();
    return *p;
}

void runPipeline(benchmark::State& state, bool pngs) {
    const fs::path fx = fixtureDir();
    auto& p = thePipeline();
    pipeline::PipelineInputs in;
    in.front = (fx / "front.png").string();
    in.profile = (fx / "profile.png").string();
    in.frontAmbient = (fx / "front_ambient.png").string();
    in.profileAmbient = (fx / "profile_ambient.png").string();
    pipeline::RunOptions opt;
    opt.writeTexturePngs = pngs;
    std::map<std::string, double> stageMs;
    const fs::path out = fs::temp_directory_path() / "headbooth-bench-pipeline-out";
    int runs = 0;
    for (auto _ : state) {
        state.PauseTiming();
        fs::remove_all(out);
        fs::create_directories(out);
        state.ResumeTiming();
        auto r = p.run(in, opt, out.string());
        if (!r.ok) {
            state.SkipWithError(r.error->message.c_str());
            return;
        }
        for (const auto& [k, v] : r.report["timings_ms"].items()) stageMs[k] += v.get<double>();
        ++runs;
    }
    for (const auto& [k, v] : stageMs) state.counters[k + "_ms"] = v / runs;
    state.counters["model_load_ms"] = p.modelLoadMs();
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    state.counters["peak_rss_mb"] = double(ru.ru_maxrss) / 1024.0;
}

/// What `headbooth process` writes: head.glb plus texture.png and normal.png.
void BM_Pipeline_EndToEnd(benchmark::State& state) {
    runPipeline(state, true);
}
/// The acceptance figure: 1600×1200 pair → 2048² texture + glb (textures embedded only).
void BM_Pipeline_EndToEnd_GlbOnly(benchmark::State& state) {
    runPipeline(state, false);
}

}  // namespace

BENCHMARK(BM_Pipeline_EndToEnd_GlbOnly)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(7);
BENCHMARK(BM_Pipeline_EndToEnd)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(5);
