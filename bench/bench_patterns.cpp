// Threshold-pattern generation and error diffusion (src/displays/bitdepth/patterns.h).
// Error diffusion runs on 3840x2160 RGB: 10-bit content (linear light) to an
// 8-bit gamma-2.2 panel. Bytes per second count 4 bytes read (float target) and
// 2 bytes written (16-bit code) per value; frames per second are 1 / time.
// MemoryStream is the machine's reference: a streaming read + write over 1 GiB
// (1 GiB read and 1 GiB written per iteration, both counted).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/parallel.h"
#include "core/test_patterns.h"
#include "displays/bitdepth/error_diffusion.h"
#include "displays/bitdepth/patterns.h"

using namespace compdisp;
using namespace compdisp::bitdepth;

namespace {

const Image& uhd_10bit() {
    static const Image img = [] {
        Image im = smooth_scene_image(3840, 2160);
        for (float& v : im.values()) {  // 10-bit content: quantize in the gamma domain, back to linear
            const float g = std::round(std::pow(std::clamp(v, 0.0f, 1.0f), 1.0f / 2.2f) * 1023.0f) / 1023.0f;
            v = std::pow(g, 2.2f);
        }
        return im;
    }();
    return img;
}

const std::vector<float>& panel_levels_8bit() {
    static const std::vector<float> l = [] {
        std::vector<float> v(256);
        for (int i = 0; i < 256; ++i) v[static_cast<std::size_t>(i)] = std::pow(static_cast<float>(i) / 255.0f, 2.2f);
        return v;
    }();
    return l;
}

void error_diffusion(benchmark::State& state, DiffusionKernel kernel, bool serpentine) {
    const Image& img = uhd_10bit();
    CodeImage out(img.width(), img.height(), 3, 8);
    for (auto _ : state) {
        error_diffuse(img, panel_levels_8bit(), {kernel, serpentine}, out);
        benchmark::DoNotOptimize(out.data());
        benchmark::ClobberMemory();
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(img.value_count()) * 6);
    state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(img.pixel_count()));
    state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["threads"] = thread_count();
}

// A cache directory that cannot be created, so that every iteration generates.
const std::filesystem::path kNoCache = "/proc/compdisp-bench-no-cache";

}  // namespace

static void BM_ErrorDiffusion_3840x2160_RGB(benchmark::State& state) {
    error_diffusion(state, static_cast<DiffusionKernel>(state.range(0)), state.range(1) != 0);
}
BENCHMARK(BM_ErrorDiffusion_3840x2160_RGB)
    ->ArgNames({"kernel", "serpentine"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

static void BM_BlueNoiseGenerate(benchmark::State& state) {
    const int size = static_cast<int>(state.range(0));
    for (auto _ : state) {
        clear_pattern_memory_cache();
        benchmark::DoNotOptimize(blue_noise_map(size, 1, kNoCache).at16(0, 0, 0));
    }
}
BENCHMARK(BM_BlueNoiseGenerate)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond)->UseRealTime();

static void BM_SpatiotemporalBlueNoiseGenerate(benchmark::State& state) {
    const int size = static_cast<int>(state.range(0)), depth = static_cast<int>(state.range(1));
    for (auto _ : state) {
        clear_pattern_memory_cache();
        benchmark::DoNotOptimize(spatiotemporal_blue_noise_map(size, depth, 1, kNoCache).at16(0, 0, 0));
    }
}
BENCHMARK(BM_SpatiotemporalBlueNoiseGenerate)
    ->Args({64, 16})
    ->Args({128, 64})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

static void BM_BlueNoiseCached(benchmark::State& state) {
    blue_noise_map(64, 1, kNoCache);
    for (auto _ : state) benchmark::DoNotOptimize(blue_noise_map(64, 1, kNoCache).at16(0, 0, 0));
}
BENCHMARK(BM_BlueNoiseCached)->Unit(benchmark::kMicrosecond);

// Streaming read + write over 1 GiB: b = a * 1.0001 (1 GiB each).
static void BM_MemoryStream_1GiB(benchmark::State& state) {
    const std::size_t n = (std::size_t{1} << 30) / sizeof(float);
    std::vector<float> a(n), b(n);
    parallel_for_chunks(0, static_cast<std::int64_t>(n), 1 << 20, [&](std::int64_t lo, std::int64_t hi) {
        for (std::int64_t i = lo; i < hi; ++i) a[static_cast<std::size_t>(i)] = static_cast<float>(i & 1023);
    });
    for (auto _ : state) {
        parallel_for_chunks(0, static_cast<std::int64_t>(n), 1 << 20, [&](std::int64_t lo, std::int64_t hi) {
            for (std::int64_t i = lo; i < hi; ++i)
                b[static_cast<std::size_t>(i)] = a[static_cast<std::size_t>(i)] * 1.0001f;
        });
        benchmark::DoNotOptimize(b.data());
        benchmark::ClobberMemory();
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(n) * 8);
    state.counters["threads"] = thread_count();
}
BENCHMARK(BM_MemoryStream_1GiB)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
