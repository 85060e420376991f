// Export stage benchmark: a ~32k-triangle template head with a 2048² base colour atlas and a 2048²
// normal map. Target: ≤ 150 ms median for the .glb export.
//
// The atlases are noisy like a real skin texture (a smooth synthetic gradient compresses far
// better than a photo and would flatter the encoder timings).
//
//   build/bin/bench_export --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "headbooth/pipeline/export/export.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/model/head_template.h"

using namespace headbooth::pipeline;
using namespace headbooth::pipeline::exporter;

namespace {

core::Image8 skinLikeAtlas(int size, bool normalMap) {
    core::Image8 img(size, size, 3);
    std::mt19937 rng(7);
    std::normal_distribution<float> noise(0.0f, normalMap ? 6.0f : 9.0f);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const float pores = 10.0f * std::sin(x * 0.37f) * std::sin(y * 0.41f);
            const float base[3] = {normalMap ? 128.0f : 190.0f, normalMap ? 128.0f : 140.0f,
                                   normalMap ? 240.0f : 120.0f};
            for (int c = 0; c < 3; ++c) {
                const float v = base[c] + (c < 2 || !normalMap ? pores : 0) + noise(rng) +
                                (normalMap ? 0.0f : 25.0f * std::sin(y * 0.003f + c));
                img.at(x, y, c) = static_cast<std::uint8_t>(std::clamp(v, 0.0f, 255.0f));
            }
        }
    return img;
}

const core::HeadModel& head32k() {
    static const core::HeadModel head = [] {
        model::TemplateParams params;
        params.columns = 160;  // 160 × ~100 rings ≈ 32k triangles (Kán's model: 32,672)
        params.rows = 100;
        params.neckRows = 10;
        core::HeadModel h;
        h.name = "bench";
        h.mesh = model::generateTemplate(params).mesh;
        h.mesh.vertexAttributes.clear();
        h.texture = skinLikeAtlas(2048, false);
        h.normalMap = skinLikeAtlas(2048, true);
        return h;
    }();
    return head;
}

void reportCounters(benchmark::State& state, std::size_t bytes) {
    state.counters["triangles"] = static_cast<double>(head32k().mesh.triangleCount());
    state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

// .glb in memory with the default encoders: base colour JPEG q90 4:2:0 and normal map JPEG q95
// 4:4:4 (libjpeg-turbo), on two threads (range 0 = 1) or one.
void BM_EncodeGlb(benchmark::State& state) {
    GlbOptions opt;
    opt.parallelEncode = state.range(0) != 0;
    std::size_t size = 0;
    for (auto _ : state) {
        auto r = encodeGlb(head32k(), opt);
        if (!r) state.SkipWithError(r.error().message.c_str());
        size = r ? r->size() : 0;
        benchmark::DoNotOptimize(size);
    }
    reportCounters(state, size);
}
BENCHMARK(BM_EncodeGlb)
    ->ArgName("parallel")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

// Variants: base colour JPEG quality (range 0), normal map as PNG at zlib level (range 1; -1 =
// JPEG q95 4:4:4).
void BM_EncodeGlbVariant(benchmark::State& state) {
    GlbOptions opt;
    opt.baseColor.jpegQuality = static_cast<int>(state.range(0));
    if (state.range(1) >= 0)
        opt.normalMap = {TextureFormat::Png, 90, static_cast<int>(state.range(1))};
    std::size_t size = 0;
    for (auto _ : state) {
        auto r = encodeGlb(head32k(), opt);
        size = r ? r->size() : 0;
        benchmark::DoNotOptimize(size);
    }
    reportCounters(state, size);
}
BENCHMARK(BM_EncodeGlbVariant)
    ->ArgNames({"jpeg_q", "normal_png_level"})
    ->Args({95, -1})
    ->Args({80, -1})
    ->Args({90, 1})
    ->Args({90, 6})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

// Mesh only (no textures): what tinygltf serialisation costs.
void BM_EncodeGlbMeshOnly(benchmark::State& state) {
    core::HeadModel bare;
    bare.mesh = head32k().mesh;
    for (auto _ : state) {
        auto r = encodeGlb(bare);
        benchmark::DoNotOptimize(r);
    }
}
BENCHMARK(BM_EncodeGlbMeshOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

// Full exportHead to disk (atomic temp + fsync + rename) for the formats in range(0):
// 0 = glb only, 1 = glb + dae + obj.
void BM_ExportToDisk(benchmark::State& state) {
    const auto dir = std::filesystem::temp_directory_path() / "headbooth_bench_export";
    std::filesystem::create_directories(dir);
    ExportOptions opt;
    if (state.range(0) == 0) opt.formats = {Format::Glb};
    for (auto _ : state) {
        auto r = exportHead(head32k(), dir.string(), opt);
        if (!r) state.SkipWithError(r.error().message.c_str());
    }
    std::filesystem::remove_all(dir);
    reportCounters(state, 0);
}
BENCHMARK(BM_ExportToDisk)
    ->ArgName("all_formats")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

// Collada / OBJ text encoding through Assimp (no textures, no disk).
void BM_EncodeInterchange(benchmark::State& state) {
    const Format f = state.range(0) == 0 ? Format::Dae : Format::Obj;
    for (auto _ : state) {
        auto r = encodeInterchange(head32k(), f, "head", "texture.jpg", {}, ExportOptions{});
        benchmark::DoNotOptimize(r);
    }
}
BENCHMARK(BM_EncodeInterchange)
    ->ArgName("obj")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
