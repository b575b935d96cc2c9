// The hdr family's hot path: generate (LED solve + LCD compensation) and
// simulate one 3840x2160 frame on a SIM2-like 2202-LED display. Target: at
// least 30 frames per second on 2 cores (docs/performance.md).
#include <benchmark/benchmark.h>

#include "core/hdr_scenes.h"
#include "core/parallel.h"
#include "displays/hdr/dual_modulation.h"
#include "displays/hdr/params.h"

using namespace compdisp;
using namespace compdisp::hdr;

namespace {

HdrDisplay sim2_4k() {
    const Config c = Config::parse(R"({"type": "hdr",
        "lcd": {"width": 3840, "height": 2160, "bits": 10, "leakage": 0.005},
        "backlight": {"peak_nits": 4250, "bits": 8,
                      "layout": {"grid": "hex", "columns": 60, "rows": 37, "short_odd_rows": true, "count": 2202},
                      "psf": {"type": "gaussian", "sigma_px": 52}}})",
                                   "bench display");
    return parse_display(c.root());
}

const DualModulation& model() {
    static const DualModulation dm(sim2_4k());
    return dm;
}

const Image& frame(int channels) {
    static const Image rgb = hdr_sunlit_scene(3840, 2160);
    static const Image grey = [] {
        Image g(3840, 2160, 1);
        g.set_nits_per_unit(1.0f);
        for (std::size_t i = 0; i < g.pixel_count(); ++i)
            g.data()[i] = 0.2126f * rgb.data()[3 * i] + 0.7152f * rgb.data()[3 * i + 1] + 0.0722f * rgb.data()[3 * i + 2];
        return g;
    }();
    return channels == 1 ? grey : rgb;
}

// Generate + simulate: solve the LEDs, quantize, backlight, LCD compensation and the forward model (one fused pass).
void BM_GenerateSimulate(benchmark::State& state) {
    const DualModulation& dm = model();
    const Image& target = frame(int(state.range(1)));
    MethodParams m;
    m.method = Method(state.range(0));
    FrameResult r;  // reused from frame to frame, as a video pipeline does
    {
        // One untimed frame allocates the buffers (first-touch page faults are not per-frame work).
        LedFrame leds = dm.solve(target, m);
        dm.finalize(leds);
        dm.compensate_into(target, leds, r);
    }
    for (auto _ : state) {
        LedFrame leds = dm.solve(target, m);
        dm.finalize(leds);
        dm.compensate_into(target, leds, r);
        benchmark::DoNotOptimize(r.perceived.data());
    }
    state.SetLabel(method_name(m.method) + (state.range(1) == 1 ? " grey" : " rgb"));
    state.counters["fps"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GenerateSimulate)
    ->ArgsProduct({{int(Method::seetzen2004), int(Method::zerman2016), int(Method::global_dimming), int(Method::full_backlight)}, {1, 3}})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()->UseRealTime();

// The phases on their own: the LED solve (its one pass over the frame plus the
// solver's work on the 120x68 solver grid), the backlight splat on the 480x270
// simulation grid, and the fused per-pixel pass (which includes that splat).
void BM_Solve(benchmark::State& state) {
    const DualModulation& dm = model();
    const Image& target = frame(int(state.range(1)));
    MethodParams m;
    m.method = Method(state.range(0));
    int iterations = 0;
    for (auto _ : state) {
        LedFrame leds = dm.solve(target, m);
        iterations = leds.iterations;
        benchmark::DoNotOptimize(leds.drive.data());
    }
    state.SetLabel(method_name(m.method) + (state.range(1) == 1 ? " grey" : " rgb"));
    state.counters["solver_iterations"] = iterations;
}
BENCHMARK(BM_Solve)
    ->ArgsProduct({{int(Method::seetzen2004), int(Method::zerman2016), int(Method::global_dimming)}, {1, 3}})
    ->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_BacklightGrid(benchmark::State& state) {
    const DualModulation& dm = model();
    MethodParams m;
    LedFrame leds = dm.solve(frame(1), m);
    dm.finalize(leds);
    for (auto _ : state) {
        std::vector<float> grid = dm.backlight_grid(leds);
        benchmark::DoNotOptimize(grid.data());
    }
}
BENCHMARK(BM_BacklightGrid)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_Compensate(benchmark::State& state) {
    const DualModulation& dm = model();
    const Image& target = frame(int(state.range(0)));
    MethodParams m;
    LedFrame leds = dm.solve(target, m);
    dm.finalize(leds);
    FrameResult r;
    dm.compensate_into(target, leds, r);  // untimed: allocates the buffers
    for (auto _ : state) {
        dm.compensate_into(target, leds, r);
        benchmark::DoNotOptimize(r.perceived.data());
    }
    state.SetLabel(state.range(0) == 1 ? "grey" : "rgb");
    // Streamed per frame: the target read, the perceived image and the LCD codes written.
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(target.pixel_count()) * target.channels() * (4 + 4 + 2));
}
BENCHMARK(BM_Compensate)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// The forward model alone from the LED and LCD codes (DualModulation::simulate):
// what a generate/simulate split of the fused pass would add per frame (the
// hdr family's generate keeps the fused pass; docs/hdr.md).
void BM_SimulateFromCodes(benchmark::State& state) {
    const DualModulation& dm = model();
    const Image& target = frame(int(state.range(0)));
    MethodParams m;
    LedFrame leds = dm.solve(target, m);
    dm.finalize(leds);
    const FrameResult r = dm.compensate(target, leds);
    for (auto _ : state) {
        Image shown = dm.simulate(leds, r.lcd);
        benchmark::DoNotOptimize(shown.data());
    }
    state.SetLabel(state.range(0) == 1 ? "grey" : "rgb");
}
BENCHMARK(BM_SimulateFromCodes)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
