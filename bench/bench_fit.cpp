// Fitting the built-in template to a synthetic fixture: steps a–d of fit::fitHead on seed 1 at
// 1600×1200 with ground-truth observations (orthographic). The fixture is generated once into
// $HEADBOOTH_BINARY_DIR/tests/fit or /tmp/headbooth-fit-cache (tests/fit/fixture_loader.h; ~5 s,
// outside the timing). "Fit/metrics:1" includes the per-step metrics (landmark RMS, IoU from the
// mesh coverage on a half-resolution grid against the photo mask's pixel counts, flipped
// triangles); "Fit/metrics:0" measures only after the last step (the FitFailed bounds need it).
// Both include registration and the correction warps. Compare
// CPU time when the machine is loaded: the two views run on two threads where they can.
#include <benchmark/benchmark.h>

#include "../tests/fit/fixture_loader.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"

namespace fit = headbooth::pipeline::fit;
namespace model = headbooth::pipeline::model;

namespace {

void Fit(benchmark::State& state) {
    static const auto fx = headbooth::testing::loadFixture(1);
    const auto& tmpl = model::builtinTemplate();
    fit::FitParams params;
    params.metrics = state.range(0) != 0;
    for (auto _ : state) {
        auto r = fit::fitHead(fx.obs, tmpl, params);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            break;
        }
        benchmark::DoNotOptimize(r->mesh.positions.data());
    }
    state.counters["vertices"] = double(tmpl.mesh.positions.size());
}
BENCHMARK(Fit)
    ->ArgName("metrics")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
