// Tone mapping: every operator on the built-in HDR scene at 1920x1080 and
// 3840x2160 (the whole tonemap() call: analysis, mapping, inverse EOTF and
// quantization, appearance), the display-adaptive phases separately, and the
// helper modes bench/compare_pfstmo.sh uses to compare with pfstmo_mantiuk08
// on the same file and display:
//   bench_tonemap --write-content=scene.exr [--size=1920x1080]
//   bench_tonemap --time=scene.exr --preset=lcd [--repeat=5]       best time of tonemap(), ms
//   bench_tonemap --pfstmo-diff=pfstmo.exr --scene=scene.exr --preset=lcd
//        (pfstmo's output holds display pixel values; both results are turned
//         into displayed luminance by the same display model and compared in PU21)
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "core/error.h"
#include "core/image_io.h"
#include "perception/metrics.h"
#include "displays/tonemap/family.h"
#include "tonemap/tonemap.h"

using namespace compdisp;
using namespace compdisp::tonemap;

namespace {
const Image& scene(int w, int h) {
    static Image fhd, uhd;
    Image& s = w == 1920 ? fhd : uhd;
    if (s.empty()) s = demo_scene(w, h);
    return s;
}

OperatorParams named(const std::string& label) {
    for (const auto& p : comparison_set({}))
        if (p.label() == label) return p;
    throw std::runtime_error("no operator " + label);
}

void bench_operator(benchmark::State& state, const std::string& label) {
    const int w = int(state.range(0)), h = int(state.range(1));
    const Image& s = scene(w, h);
    const OperatorParams p = named(label);
    const TonemapDisplay d = preset_display("lcd");
    for (auto _ : state) {
        TonemapResult r = compdisp::tonemap::tonemap(s, p, d);
        benchmark::DoNotOptimize(r.codes.data());
    }
    state.counters["Mpixel_per_s"] =
        benchmark::Counter(double(state.iterations()) * w * h * 1e-6, benchmark::Counter::kIsRate);
}

void BM_DisplayAdaptive_Statistics(benchmark::State& state) {
    const Image& s = scene(1920, 1080);
    const Image y = luminance(s);
    for (auto _ : state) {
        ContrastStatistics st = contrast_statistics(y.data(), y.width(), y.height(), 30.0);
        benchmark::DoNotOptimize(st.total);
    }
}
BENCHMARK(BM_DisplayAdaptive_Statistics)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DisplayAdaptive_Curve(benchmark::State& state) {
    const Image& s = scene(1920, 1080);
    const Image y = luminance(s);
    const ContrastStatistics st = contrast_statistics(y.data(), y.width(), y.height(), 30.0);
    const TonemapDisplay d = preset_display(state.range(0) == 0 ? "lcd" : "lcd_office");
    for (auto _ : state) {
        ToneCurve c = optimize_tone_curve(st, d, {});
        benchmark::DoNotOptimize(c.y.data());
        state.counters["iterations"] = c.iterations;
        state.counters["variables"] = c.variables;
    }
}
BENCHMARK(BM_DisplayAdaptive_Curve)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DisplayAdaptive_Apply(benchmark::State& state) {
    const Image& s = scene(1920, 1080);
    const PreparedOperator op = prepare_operator(s, {}, preset_display("lcd"));
    Image rel(s.width(), s.height(), 3);
    for (auto _ : state) {
        map_to_relative(op, s, rel);
        benchmark::DoNotOptimize(rel.data());
    }
}
BENCHMARK(BM_DisplayAdaptive_Apply)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Encode(benchmark::State& state) {
    const Image& s = scene(1920, 1080);
    const PreparedOperator op = prepare_operator(s, {}, preset_display("lcd"));
    Image rel(s.width(), s.height(), 3), app;
    map_to_relative(op, s, rel);
    CodeImage codes;
    for (auto _ : state) {
        encode_for_display(rel, op.display, codes, app);
        benchmark::DoNotOptimize(codes.data());
    }
}
BENCHMARK(BM_Encode)->Unit(benchmark::kMillisecond)->UseRealTime();

// Countershading of a Reinhard mapping at 1080p (countershading.h): arg 0 the
// adaptive profiles (5 bands at 30 px/deg), arg 1 unsharp masking.
void BM_Countershading(benchmark::State& state) {
    const Image& s = scene(1920, 1080);
    OperatorParams reinhard;
    reinhard.op = Operator::reinhard;
    const PreparedOperator op = prepare_operator(s, reinhard, preset_display("lcd"));
    Image rel;
    map_to_relative(op, s, rel);
    CountershadingParams p;
    p.enabled = true;
    p.mode = state.range(0) == 0 ? CountershadingMode::adaptive : CountershadingMode::unsharp;
    for (auto _ : state) {
        Image work = rel;
        const CountershadingStats st = add_countershading(s, work, op.display, p);
        benchmark::DoNotOptimize(st.mean_abs_log10);
    }
}
BENCHMARK(BM_Countershading)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

bool flag(const char* arg, const char* name, std::string& value) {
    const std::size_t n = std::strlen(name);
    if (std::strncmp(arg, name, n) != 0 || arg[n] != '=') return false;
    value = arg + n + 1;
    return true;
}

double best_ms(const Image& s, const OperatorParams& p, const TonemapDisplay& d, int repeat) {
    double best = 1e30;
    for (int i = 0; i < repeat; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        TonemapResult r = compdisp::tonemap::tonemap(s, p, d);
        benchmark::DoNotOptimize(r.codes.data());
        best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
}

// pfstmo's pixel values V -> displayed luminance through the same display model.
Image pfstmo_appearance(const Image& v, const TonemapDisplay& d) {
    Image out(v.width(), v.height(), 3);
    const Image rgb = to_rgb(v);
    for (std::size_t i = 0; i < out.value_count(); ++i) out.data()[i] = float(d.model.luminance(double(rgb.data()[i])));
    return out;
}

int helper_main(int argc, char** argv, bool& handled) {
    std::string write, time_file, diff, scene_file, preset = "lcd", size = "1920x1080", repeat = "5";
    for (int i = 1; i < argc; ++i) {
        flag(argv[i], "--write-content", write) || flag(argv[i], "--time", time_file) ||
            flag(argv[i], "--pfstmo-diff", diff) || flag(argv[i], "--scene", scene_file) ||
            flag(argv[i], "--preset", preset) || flag(argv[i], "--size", size) || flag(argv[i], "--repeat", repeat);
    }
    handled = !write.empty() || !time_file.empty() || !diff.empty();
    if (!handled) return 0;
    const TonemapDisplay d = preset_display(preset);
    if (!write.empty()) {
        int w = 1920, h = 1080;
        std::sscanf(size.c_str(), "%dx%d", &w, &h);
        write_exr(write, demo_scene(w, h), ExrPixelType::float32);
        return 0;
    }
    if (!time_file.empty()) {
        const Image s = to_rgb(read_image(time_file));
        std::printf("%.3f\n", best_ms(s, {}, d, std::stoi(repeat)));
        return 0;
    }
    const Image s = to_rgb(read_image(scene_file));
    const TonemapResult ours = compdisp::tonemap::tonemap(s, {}, d);
    const Image theirs = pfstmo_appearance(read_image(diff), d);
    require_same_shape(ours.appearance, theirs, "compdisp", "pfstmo");
    std::printf("pu21_psnr_ours_vs_pfstmo %.3f\n", pu21_psnr(theirs, ours.appearance));
    std::printf("pu21_ssim_ours_vs_pfstmo %.5f\n", pu21_ssim(theirs, ours.appearance));
    std::printf("pu21_psnr_scene_vs_ours %.3f\n", pu21_psnr(s, ours.appearance));
    std::printf("pu21_psnr_scene_vs_pfstmo %.3f\n", pu21_psnr(s, theirs));
    std::printf("contrast_distortion_ours %.4f\n", contrast_distortion(s, ours.appearance, d));
    std::printf("contrast_distortion_pfstmo %.4f\n", contrast_distortion(s, theirs, d));
    return 0;
}
}  // namespace

#define TONEMAP_BENCH(name, label)                                                                             \
    static void BM_Tonemap_##name(benchmark::State& s) { bench_operator(s, label); }                         \
    BENCHMARK(BM_Tonemap_##name)->Args({1920, 1080})->Args({3840, 2160})->Unit(benchmark::kMillisecond)->UseRealTime();

TONEMAP_BENCH(DisplayAdaptive, "display_adaptive")
TONEMAP_BENCH(Bt2390, "bt2390")
TONEMAP_BENCH(ReinhardGlobal, "reinhard (global)")
TONEMAP_BENCH(ReinhardExtended, "reinhard (extended)")
TONEMAP_BENCH(AcesNarkowicz, "aces (narkowicz)")
TONEMAP_BENCH(AcesHill, "aces (hill)")
TONEMAP_BENCH(Hable, "hable")
TONEMAP_BENCH(Agx, "agx")
TONEMAP_BENCH(KhronosPbrNeutral, "khronos_pbr_neutral")

int main(int argc, char** argv) {
    try {
        bool handled = false;
        const int rc = helper_main(argc, argv, handled);
        if (handled) return rc;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_tonemap: %s\n", e.what());
        return 1;
    }
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
