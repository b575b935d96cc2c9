// The wall's speed and traffic targets (docs/performance.md, "Tiled wall"):
//   cull of 100 k objects against a 4x5 frustum hierarchy (target ≤ 5 ms and
//   ≥ 10x the brute force), bytes per frame on the slow pan with the LRU cache
//   against Garuda without cache and the primitive stream (100 k objects,
//   2x2), the swap skew of 2x2 in-process ranks (no rendering: the protocol
//   alone), and frame time against tile count at a fixed wall resolution.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "core/config.h"
#include "displays/common/view_signals.h"
#include "displays/wall/city.h"
#include "displays/wall/cull.h"
#include "displays/wall/family.h"
#include "displays/wall/renderer.h"
#include "displays/wall/session.h"

using namespace compdisp;
using namespace compdisp::wall;

namespace {

WallJob job_of(const std::string& text) { return parse_job(Config::parse(text, "bench").root()); }

struct CullSetup {
    WallJob job = job_of(garuda_description());
    render::Scene city = city_scene(100000, 12, 3, 0.0);
    ObjectBvh bvh = build_bvh(object_boxes(city, 0));
    FrustumTree tree;
    CullSetup() {
        Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
        for (const Obb& b : bvh.boxes)
            for (const Vec3& q : b.corners()) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
        job.path.builtin = "static";
        job.path.frames = 1;
        tree = build_frustum_tree(job, camera_frames(job, lo, hi)[0].world_to_wall);
    }
};
CullSetup& cull_setup() {
    static CullSetup s;
    return s;
}

void BM_CullHierarchical_100k_4x5(benchmark::State& state) {
    auto& s = cull_setup();
    std::size_t visible = 0;
    CullStats stats;
    for (auto _ : state) {
        const VisibleSets v = cull_hierarchical(s.bvh, s.tree, &stats);
        visible = 0;
        for (const auto& t : v) visible += t.size();
        benchmark::DoNotOptimize(visible);
    }
    state.counters["visible_pairs"] = double(visible);
    state.counters["pair_tests"] = double(stats.pair_tests);
    state.counters["exact_tests"] = double(stats.exact_tests);
}
BENCHMARK(BM_CullHierarchical_100k_4x5)->Unit(benchmark::kMillisecond);

void BM_CullBruteForce_100k_4x5(benchmark::State& state) {
    auto& s = cull_setup();
    std::size_t visible = 0;
    for (auto _ : state) {
        const VisibleSets v = cull_brute_force(s.bvh.boxes, s.tree.frusta);
        visible = 0;
        for (const auto& t : v) visible += t.size();
        benchmark::DoNotOptimize(visible);
    }
    state.counters["visible_pairs"] = double(visible);
}
BENCHMARK(BM_CullBruteForce_100k_4x5)->Unit(benchmark::kMillisecond);

// One slow-pan session of 4 frames on 2x2 tiles over the 100 k city (protocol only, no rendering).
void BM_BytesPerFrame_SlowPan_100k_2x2(benchmark::State& state) {
    const Method method = Method(state.range(0));
    static const render::Scene city = city_scene(100000, 100, 3, 0.0);
    WallJob job = job_of(monitors_description());
    job.method = method;
    job.path.builtin = "slow_pan";
    job.path.frames = 4;
    job.network.timeout_s = 600;
    job.network.cache_bytes = std::size_t(2) << 30;
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (const Obb& b : object_boxes(city, 0))
        for (const Vec3& q : b.corners()) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    const auto frames = camera_frames(job, lo, hi);
    SessionResult r;
    for (auto _ : state) r = run_in_process(job, city, frames, TileRenderFn{});
    double after = 0, skew = 0;
    std::vector<double> skews;
    for (const auto& f : r.frames) {
        if (f.index > 0) after += double(f.server.bytes) / double(r.frames.size() - 1);
        skews.push_back(f.swap_skew_ms);
    }
    state.SetLabel(method_name(method));
    state.counters["bytes_frame0"] = double(r.frames.front().server.bytes);
    state.counters["bytes_per_frame_after_first"] = after;
    state.counters["visible_pairs_per_frame"] = double(r.visible_pairs) / double(r.frames.size());
    state.counters["swap_skew_p50_ms"] = percentile(skews, 0.5);
    state.counters["swap_skew_p99_ms"] = percentile(skews, 0.99);
    (void)skew;
}
BENCHMARK(BM_BytesPerFrame_SlowPan_100k_2x2)
    ->Arg(int(Method::garuda))
    ->Arg(int(Method::garuda_no_cache))
    ->Arg(int(Method::primitive_stream))
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Swap skew of the barrier: 2x2 in-process ranks, 200 frames of the static path, no rendering.
void BM_SwapSkew_2x2_InProcess(benchmark::State& state) {
    const render::Scene city = city_scene(1000, 12, 3, 0.0);
    WallJob job = job_of(monitors_description());
    job.path.builtin = "static";
    job.path.frames = 200;
    const auto frames = camera_frames(job, Vec3(-70, 0, -70), Vec3(70, 14, 70));
    SessionResult r;
    for (auto _ : state) r = run_in_process(job, city, frames, TileRenderFn{});
    std::vector<double> skews;
    for (const auto& f : r.frames) skews.push_back(f.swap_skew_ms);
    state.counters["swap_skew_p50_ms"] = percentile(skews, 0.5);
    state.counters["swap_skew_p99_ms"] = percentile(skews, 0.99);
}
BENCHMARK(BM_SwapSkew_2x2_InProcess)->Iterations(1)->Unit(benchmark::kMillisecond);

// Frame time against tile count at a fixed total of 640 x 480 px (1x1, 2x2, 3x3, 5x4), rendered (llvmpipe).
// In one process every tile renders on the one GL context in turn, so a client's render time includes
// its wait for the others' draws; under mpirun each rank has its own.
// The whole in-process session (GL tile renderers) once per benchmark
// iteration; the last session's result, and the mean wall time per frame in
// the "frame_ms" counter.
SessionResult timed_sessions(benchmark::State& state, const WallJob& job, const render::Scene& city,
                             const std::vector<FrameView>& frames) {
    static auto gl = view::new_gl_context();
    GlTileRenderer renderer(*gl);
    const TileRenderFn render = [&](const render::Scene& s, const Mat4& vp, int w, int h) { return renderer.render(s, vp, w, h); };
    SessionResult r;
    double wall_ms = 0;
    for (auto _ : state) {
        const auto t0 = std::chrono::steady_clock::now();
        r = run_in_process(job, city, frames, render);
        wall_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    }
    state.counters["frame_ms"] = wall_ms / (double(r.frames.size()) * double(state.iterations()));
    return r;
}

void BM_FrameTime_Tiles(benchmark::State& state) {
    const int cols = int(state.range(0)), rows = int(state.range(1));
    static const render::Scene city = city_scene(5000, 48, 3, 0.0);
    WallJob job = job_of(monitors_description());
    job.grid.columns = cols, job.grid.rows = rows;
    job.grid.tile_width = 640 / cols, job.grid.tile_height = 480 / rows;
    job.grid.width_m = 0.64 / cols, job.grid.height_m = 0.48 / rows;
    job.grid.bezel = {0, 0, 0, 0};
    job.viewer.eye = Vec3(0, 0, 0.6);
    job.eye = *job.viewer.eye;
    job.path.builtin = "slow_pan";
    job.path.frames = 4;
    job.tiles = layout_tiles(job);
    const auto frames = camera_frames(job, Vec3(-140, 0, -140), Vec3(140, 14, 140));
    const SessionResult r = timed_sessions(state, job, city, frames);
    double cull = 0, render_ms = 0, wait = 0;
    for (const auto& f : r.frames) {
        cull += f.server.cull_ms / double(r.frames.size());
        wait += f.server.wait_ready_ms / double(r.frames.size());
        double slowest = 0;
        for (const auto& c : f.clients) slowest = std::max(slowest, c.render_ms);
        render_ms += slowest / double(r.frames.size());
    }
    state.counters["cull_ms"] = cull;
    state.counters["slowest_render_ms"] = render_ms;
    state.counters["server_wait_ready_ms"] = wait;
    state.counters["tiles"] = double(cols * rows);
}
BENCHMARK(BM_FrameTime_Tiles)->Args({1, 1})->Args({2, 2})->Args({3, 3})->Args({5, 4})->Iterations(2)->Unit(benchmark::kMillisecond);

// Frame time against scene size: 2x2 tiles of 320 x 200, the slow pan, 1 k / 10 k / 100 k buildings of 12 triangles.
void BM_FrameTime_Objects(benchmark::State& state) {
    const render::Scene city = city_scene(int(state.range(0)), 12, 3, 0.0);
    WallJob job = job_of(monitors_description());
    job.path.frames = 3;
    job.network.timeout_s = 600;
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (const Obb& b : object_boxes(city, 0))
        for (const Vec3& q : b.corners()) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    const auto frames = camera_frames(job, lo, hi);
    const SessionResult r = timed_sessions(state, job, city, frames);
    double cull = 0, serialize = 0, send = 0;
    for (const auto& f : r.frames) {
        cull += f.server.cull_ms / double(r.frames.size());
        serialize += f.server.serialize_ms / double(r.frames.size());
        send += f.server.send_ms / double(r.frames.size());
    }
    state.counters["cull_ms"] = cull;
    state.counters["serialize_ms"] = serialize;
    state.counters["send_ms"] = send;
    state.counters["visible_pairs_per_frame"] = double(r.visible_pairs) / double(r.frames.size());
}
BENCHMARK(BM_FrameTime_Objects)->Arg(1000)->Arg(10000)->Arg(100000)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
