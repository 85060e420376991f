// Frames per second of the turntable at 1280×720 per shading mode, headless on whatever EGL
// driver is present (Mesa llvmpipe on the CI machine; docs/architecture.md §11 target: tsd ≥ 30 fps
// on 2 cores). The model is the built-in template head (pipeline/model) with a 1024² procedurally
// painted albedo and the normal map derived from it. A frame is timed to glFinish (present).
// Argument `aa`: 0 none, 1 FXAA (the default on llvmpipe), 4 4× MSAA (the default on a GPU).
#include <sys/resource.h>

#include <GLES3/gl3.h>

#include <map>
#include <memory>

#include <benchmark/benchmark.h>

#include "../tests/display/test_scene.h"  // template head + procedural albedo, shared with tests
#include "headbooth/display/renderer.h"
#include "headbooth/display/surface.h"

namespace {

using namespace headbooth;
using namespace headbooth::display;

struct Scene {
    std::unique_ptr<Surface> surface;
    std::unique_ptr<Renderer> renderer;
    std::string error;
    std::size_t triangles = 0;
};

/// Benchmark argument `aa`: 0 no anti-aliasing, 1 FXAA, N >= 2 N× MSAA.
Scene& scene(int aa, int atlas) {
    static std::map<int, Scene> scenes;
    const int key = aa * 100000 + atlas;
    auto it = scenes.find(key);
    if (it != scenes.end()) return it->second;
    scenes.clear();  // one surface at a time
    Scene& s = scenes[key];
    SurfaceOptions so;
    so.width = 1280;
    so.height = 720;
    auto surface = createSurface("headless", so);
    if (!surface) {
        s.error = surface.error().message;
        return s;
    }
    RendererOptions ro;
    ro.antialias = aa == 0 ? Antialias::Off : aa == 1 ? Antialias::Fxaa : Antialias::Msaa;
    ro.msaaSamples = aa >= 2 ? aa : 4;
    ro.tsd.atlasSize = atlas;
    auto renderer = Renderer::create(ro);
    if (!renderer) {
        s.error = renderer.error().message;
        return s;
    }
    const pipeline::core::HeadModel model = test::templateHead(1024);
    if (auto r = (*renderer)->setModel(model); !r) {
        s.error = r.error().message;
        return s;
    }
    s.triangles = model.mesh.triangleCount();
    s.surface = std::move(*surface);
    s.renderer = std::move(*renderer);
    return s;
}

double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void BM_Turntable(benchmark::State& state) {
    const auto shading = static_cast<Shading>(state.range(0));
    Scene& s = scene(int(state.range(1)), int(state.range(2)));
    if (!s.renderer) {
        state.SkipWithError(s.error.c_str());
        return;
    }
    s.renderer->setShading(shading);
    const RenderTarget target{s.surface->framebuffer(), 1280, 720};
    double angle = 0;
    (void)s.renderer->renderHead(target, angle);  // warm-up: shader variants compile lazily
    (void)s.surface->present();
    // Process CPU time (llvmpipe's worker threads included), so the figure means something on a
    // shared machine: fps on N idle cores ≈ N / cpu seconds per frame when llvmpipe scales.
    const double cpu0 = cpuSeconds();
    for (auto _ : state) {
        angle += 1.0;
        if (auto r = s.renderer->renderHead(target, angle); !r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        (void)s.surface->present();
    }
    state.counters["fps"] =
        benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["triangles"] = double(s.triangles);
    state.counters["cpu_ms_per_frame"] =
        1000.0 * (cpuSeconds() - cpu0) /
        double(std::max<benchmark::IterationCount>(1, state.iterations()));
    state.SetLabel(std::string(toString(shading)) + ", " + s.renderer->describe());
}

/// As a double-buffered display runs: frame N is submitted (glFlush) and the loop waits only
/// for frame N − 1 to be finished (a fence), so llvmpipe's vertex and binning work for the next
/// frame on the application thread overlaps the rasteriser threads finishing the last one.
void BM_TurntablePipelined(benchmark::State& state) {
    const auto shading = static_cast<Shading>(state.range(0));
    Scene& s = scene(int(state.range(1)), int(state.range(2)));
    if (!s.renderer) {
        state.SkipWithError(s.error.c_str());
        return;
    }
    s.renderer->setShading(shading);
    const RenderTarget target{s.surface->framebuffer(), 1280, 720};
    double angle = 0;
    (void)s.renderer->renderHead(target, angle);
    (void)s.surface->present();
    GLsync previous = nullptr;
    const double cpu0 = cpuSeconds();
    for (auto _ : state) {
        angle += 1.0;
        if (auto r = s.renderer->renderHead(target, angle); !r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        GLsync fence = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
        glFlush();
        if (previous) {
            glClientWaitSync(previous, 0, GLuint64(10'000'000'000));
            glDeleteSync(previous);
        }
        previous = fence;
    }
    if (previous) {
        glClientWaitSync(previous, 0, GLuint64(10'000'000'000));
        glDeleteSync(previous);
    }
    state.counters["fps"] =
        benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["cpu_ms_per_frame"] =
        1000.0 * (cpuSeconds() - cpu0) /
        double(std::max<benchmark::IterationCount>(1, state.iterations()));
    state.SetLabel(std::string(toString(shading)) + ", one frame in flight, " +
                   s.renderer->describe());
}

}  // namespace

BENCHMARK(BM_TurntablePipelined)
    ->Args({int(Shading::Phong), 1, 256})
    ->Args({int(Shading::Tsd), 1, 256})
    ->ArgNames({"shading", "aa", "tsd_atlas"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

BENCHMARK(BM_Turntable)
    ->ArgsProduct({{int(Shading::Unlit), int(Shading::Phong), int(Shading::Normalmap),
                    int(Shading::Tsd)},
                   {0, 1, 4},
                   {256}})
    ->Args({int(Shading::Tsd), 1, 128})
    ->Args({int(Shading::Tsd), 1, 512})
    ->ArgNames({"shading", "aa", "tsd_atlas"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

BENCHMARK_MAIN();
