// The filmic stack's motion-blur stage (McGuire et al. 2012) at 1920x1080:
// the layered test scene with every pixel moving (a disc at 20 px per frame
// over a background at 5 px per frame), so no tile takes the no-motion early
// out. Run: build/bench/bench_filmic --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include "displays/filmic/motion_blur.h"
#include "displays/filmic/motion_reference.h"

using namespace compdisp;
using namespace compdisp::filmic;

namespace {

const LayeredFrame& frame_1080p() {
    static const LayeredFrame f = [] {
        LayeredScene s;
        s.width = 1920, s.height = 1080;
        s.disc_centre = {960.0, 540.0};
        s.disc_radius_px = 300.0;
        s.fg_velocity = {20.0, 5.0};
        s.bg_velocity = {-5.0, 0.0};
        s.supersample = 1;
        return render_layers(s, 0.0);
    }();
    return f;
}

// Arguments: samples S, shutter angle (degrees) at 24 fps.
void BM_MotionBlur1080p(benchmark::State& state) {
    const LayeredFrame& f = frame_1080p();
    MotionParams m;
    m.samples = int(state.range(0));
    m.shutter_angle_deg = double(state.range(1));
    for (auto _ : state) benchmark::DoNotOptimize(motion_blur(f.color, f.depth, f.motion, 24.0, m));
    state.SetItemsProcessed(state.iterations() * 1920 * 1080);
}
BENCHMARK(BM_MotionBlur1080p)->Args({15, 180})->Args({9, 90})->Args({31, 360})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
