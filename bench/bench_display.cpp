// Frames per second of the turntable at 1280×720 per shading mode, headless on whatever EGL
// driver is present (Mesa llvmpipe on the CI machine; DESIGN.md §11 target: tsd ≥ 30 fps on
// 2 cores). The model is the synthetic fixture head (built-in template deformed into person 1,
// 1024² painted albedo, normal map derived from it). A frame is timed to glFinish (present).
#include <map>
#include <memory>

#include <benchmark/benchmark.h>

#include "headbooth/display/renderer.h"
#include "headbooth/display/surface.h"
#include "headbooth/pipeline/synth/painter.h"
#include "headbooth/pipeline/synth/person.h"
#include "headbooth/pipeline/synth/template_source.h"

namespace {

using namespace headbooth;
using namespace headbooth::display;

struct Scene {
    std::unique_ptr<Surface> surface;
    std::unique_ptr<Renderer> renderer;
    std::string error;
    std::size_t triangles = 0;
};

Scene& scene(int msaa) {
    static std::map<int, Scene> scenes;
    auto it = scenes.find(msaa);
    if (it != scenes.end()) return it->second;
    scenes.clear();  // one surface at a time
    Scene& s = scenes[msaa];
    SurfaceOptions so;
    so.width = 1280;
    so.height = 720;
    auto surface = createSurface("headless", so);
    if (!surface) {
        s.error = surface.error().message;
        return s;
    }
    RendererOptions ro;
    ro.msaaSamples = msaa;
    auto renderer = Renderer::create(ro);
    if (!renderer) {
        s.error = renderer.error().message;
        return s;
    }
    auto source = pipeline::synth::builtinTemplateSource();
    if (!source) {
        s.error = source.error().message;
        return s;
    }
    const auto person = pipeline::synth::samplePerson(1);
    pipeline::core::HeadModel model;
    model.mesh = pipeline::synth::deformTemplate(*source, person);
    pipeline::synth::PainterOptions po;
    po.size = 1024;
    model.texture = pipeline::synth::paintTexture(*source, person, po);
    if (auto r = (*renderer)->setModel(model); !r) {
        s.error = r.error().message;
        return s;
    }
    s.triangles = model.mesh.triangleCount();
    s.surface = std::move(*surface);
    s.renderer = std::move(*renderer);
    return s;
}

void BM_Turntable(benchmark::State& state) {
    const auto shading = static_cast<Shading>(state.range(0));
    const int msaa = int(state.range(1));
    Scene& s = scene(msaa);
    if (!s.renderer) {
        state.SkipWithError(s.error.c_str());
        return;
    }
    s.renderer->setShading(shading);
    const RenderTarget target{s.surface->framebuffer(), 1280, 720};
    double angle = 0;
    (void)s.renderer->renderHead(target, angle);  // warm-up: shader variants compile lazily
    (void)s.surface->present();
    for (auto _ : state) {
        angle += 1.0;
        if (auto r = s.renderer->renderHead(target, angle); !r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        (void)s.surface->present();
    }
    state.counters["fps"] = benchmark::Counter(double(state.iterations()),
                                               benchmark::Counter::kIsRate);
    state.counters["triangles"] = double(s.triangles);
    state.SetLabel(std::string(toString(shading)) + ", " + s.renderer->describe());
}

}  // namespace

BENCHMARK(BM_Turntable)
    ->ArgsProduct({{int(Shading::Unlit), int(Shading::Phong), int(Shading::Normalmap),
                    int(Shading::Tsd)},
                   {4, 0}})
    ->ArgNames({"shading", "msaa"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

BENCHMARK_MAIN();
