// End-to-end pipeline benchmark: a 1600×1200 synthetic pair (seed 1) → fitted mesh + 2048² texture
// + head.glb, through the Pipeline facade as `headbooth process` runs it; and a pair of the real
// development photographs' size and kind (972×544 JPEG, dark curtain, profile panel, no ambient
// frames). Model loading happens
// once, outside the timed loop, and is reported as a counter.
// Per-stage times come from the runs' own report.json timings (counters, ms per run); the
// `cpu_<stage>_ms` counters are the process CPU time (all threads) between the stage's progress
// callbacks, which moves much less than wall time on a loaded machine. Work that overlaps a
// later stage (the no-flash frames decode during detect and fit) counts in that stage's CPU.
// `tex_<step>_ms` are the texture stage's steps (the report's metrics.texture_steps_ms).
// Each benchmark starts with one untimed run (`cold_total_ms`); `faults` counts the minor page
// faults per timed run.
// docs/performance.md records the figures.
#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <time.h>

#include <filesystem>
#include <map>

#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/pipeline.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"

namespace fs = std::filesystem;
using namespace headbooth;

namespace {

double processCpuMs() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// A benchmark's synthetic pair, generated once into the temp directory.
struct BenchFixture {
    const char* name;
    int width, height;
    bool realLooks;  ///< 972×544 JPEG like the real development pairs: no ambient frames
};
constexpr BenchFixture kFixture1600{"1600x1200-s1", 1600, 1200, false};
constexpr BenchFixture kFixture972{"972x544-jpeg-s1", 972, 544, true};

fs::path fixtureDir(const BenchFixture& f) {
    const fs::path d =
        fs::temp_directory_path() / ("headbooth-bench-pipeline-" + std::string(f.name));
    if (!fs::exists(d / "fixture.json")) {
        auto src = pipeline::synth::builtinTemplateSource();
        pipeline::synth::FixtureOptions o;
        o.seed = 1;
        o.width = f.width;
        o.height = f.height;
        o.force = true;
        if (f.realLooks) {
            // The real pairs' looks (docs/fixtures.md): JPEG, dark folded curtain, a panel
            // behind the profile.
            o.jpegQuality = 90;
            o.darkBackdrop = true;
            o.curtainFolds = true;
            o.profilePanel = true;
        }
        auto r = pipeline::synth::writeFixture(src.value(), o, d.string());
        if (!r) throw std::runtime_error(r.error().message);
    }
    return d;
}

const fs::path& fixtureDir() {
    static const fs::path dir = fixtureDir(kFixture1600);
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

void runPipeline(benchmark::State& state, bool pngs, const BenchFixture& fixture = kFixture1600) {
    const fs::path fx = fixture.realLooks ? fixtureDir(fixture) : fixtureDir();
    auto& p = thePipeline();
    pipeline::PipelineInputs in;
    if (fixture.realLooks) {
        // As a real pair arrives: two JPEG photographs, no no-flash frames.
        in.front = (fx / "front.jpg").string();
        in.profile = (fx / "profile.jpg").string();
    } else {
        in.front = (fx / "front.png").string();
        in.profile = (fx / "profile.png").string();
        in.frontAmbient = (fx / "front_ambient.png").string();
        in.profileAmbient = (fx / "profile_ambient.png").string();
    }
    pipeline::RunOptions opt;
    opt.writeTexturePngs = pngs;
    std::map<std::string, double> stageMs, stageCpu;
    double cpuAtStart = 0;
    opt.progress = [&](std::string_view stage, double fraction) {
        const double now = processCpuMs();
        if (fraction == 0.0)
            cpuAtStart = now;
        else
            stageCpu[std::string(stage)] += now - cpuAtStart;
    };
    const fs::path out = fs::temp_directory_path() / "headbooth-bench-pipeline-out";
    // Once per benchmark, one untimed run before its first repetition, reported as
    // `cold_total_ms`: the process's first capture also pays for fresh heap pages (≈ 90 000
    // page faults against a few thousand later) while the allocator settles. The booth's daemon
    // keeps one Pipeline for every capture, so the timed runs are its steady state.
    static std::map<std::pair<bool, std::string>, double> coldMs;
    const std::pair<bool, std::string> key{pngs, fixture.name};
    if (!coldMs.count(key)) {
        fs::remove_all(out);
        fs::create_directories(out);
        pipeline::RunOptions warm;
        warm.writeTexturePngs = pngs;
        auto r = p.run(in, warm, out.string());
        if (!r.ok) {
            state.SkipWithError(r.error->message.c_str());
            return;
        }
        coldMs[key] = r.report["timings_ms"]["total"].get<double>();
    }
    int runs = 0;
    long faults = 0;
    for (auto _ : state) {
        state.PauseTiming();
        fs::remove_all(out);
        fs::create_directories(out);
        state.ResumeTiming();
        const double cpu0 = processCpuMs();
        rusage ru0{}, ru1{};
        getrusage(RUSAGE_SELF, &ru0);
        auto r = p.run(in, opt, out.string());
        getrusage(RUSAGE_SELF, &ru1);
        faults += ru1.ru_minflt - ru0.ru_minflt;
        stageCpu["total"] += processCpuMs() - cpu0;
        if (!r.ok) {
            state.SkipWithError(r.error->message.c_str());
            return;
        }
        for (const auto& [k, v] : r.report["timings_ms"].items()) stageMs[k] += v.get<double>();
        for (const auto& [k, v] : r.report["metrics"]["texture_steps_ms"].items())
            stageMs["tex_" + k] += v.get<double>();
        ++runs;
    }
    for (const auto& [k, v] : stageMs) state.counters[k + "_ms"] = v / runs;
    for (const auto& [k, v] : stageCpu) state.counters["cpu_" + k + "_ms"] = v / runs;
    state.counters["model_load_ms"] = p.modelLoadMs();
    // Minor page faults per run: fresh pages of the run's large buffers (each costs the kernel
    // a zeroed page).
    state.counters["faults"] = double(faults) / runs;
    state.counters["cold_total_ms"] = coldMs[key];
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

/// A real pair's size: a 972×544 JPEG pair (no ambient frames) → 2048² texture + glb.
void BM_Pipeline_EndToEnd972x544_GlbOnly(benchmark::State& state) {
    runPipeline(state, false, kFixture972);
}

/// The decode stage's unit of work: one 1600×1200 PNG photograph read into an RGB Image8.
void BM_DecodePng1600x1200(benchmark::State& state) {
    const std::string path = (fixtureDir() / "front.png").string();
    for (auto _ : state) {
        auto r = pipeline::core::readImage(path);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(r->data.data());
    }
}

}  // namespace

BENCHMARK(BM_DecodePng1600x1200)->Unit(benchmark::kMillisecond)->Repetitions(5);
// The target figure: 15 runs. The allocator takes the first three or four runs of a process to
// settle (thousands of page faults at ≈ 10 µs each on the VM), and a single slow run of the machine
// moves a 7-run median noticeably.
BENCHMARK(BM_Pipeline_EndToEnd_GlbOnly)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(15);
BENCHMARK(BM_Pipeline_EndToEnd972x544_GlbOnly)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(15);
BENCHMARK(BM_Pipeline_EndToEnd)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(5);
BENCHMARK_MAIN();
