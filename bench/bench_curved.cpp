// Base-texture generation for a curved display at the same output resolution,
// in the same run: the source's method (CPU per-vertex pre-pass + GL
// tessellation shaders, until glFinish; and with the read-back into an Image)
// against per-texel ray casting (double-precision BVH, all cores).
// Spherical display (r = 0.2 m) seen from outside with the built-in 'depths'
// scene inside it (about 5k triangles) and a 100k-triangle scene; base textures
// 512x256, 1024x512, 2048x1024; thresholds 0.5, 1, 4 px.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <map>
#include <memory>

#include "core/config.h"
#include "displays/curved/family.h"
#include "displays/curved/generate.h"
#include "render/context.h"
#include "render/raycaster.h"

using namespace compdisp;
using namespace compdisp::curved;
using namespace compdisp::render;

namespace {

GlContext& context() {
    static std::unique_ptr<GlContext> ctx = create_headless_context();
    ctx->make_current();
    return *ctx;
}

const Vec3 kEye(0.1, 0.15, 0.7);

const CurvedDisplay& display_for(int width) {
    static std::map<int, CurvedDisplay> cache;
    auto it = cache.find(width);
    if (it == cache.end()) {
        const Config cfg = Config::parse(fmt::format(R"({{"type": "curved", "surface": {{"shape": "sphere", "radius": 0.2}},
            "texture": {{"width": {}, "height": {}}}, "viewer": {{"eye": [0.1, 0.15, 0.7]}}}})", width, width / 2), "bench");
        it = cache.emplace(width, parse_display(cfg.root())).first;
    }
    return it->second;
}

struct SceneData {
    Scene scene;
    WorldScene world;
};
const SceneData& scene_for(std::size_t triangles) {
    static std::map<std::size_t, std::unique_ptr<SceneData>> cache;
    auto& slot = cache[triangles];
    if (!slot) {
        slot = std::make_unique<SceneData>();
        slot->scene = triangles == 0 ? default_scene(display_for(512)) : triangle_count_scene(triangles, 0.1);
        slot->world = flatten(slot->scene);
        slot->world.textures = &slot->scene.textures;
    }
    return *slot;
}

// args: texture width, threshold x 10, triangles (0: the depths scene), read back (0/1),
// GL level cap (0: the display's max_level; lower caps move the splitting to the CPU pre-pass)
void Tessellation(benchmark::State& state) {
    const CurvedDisplay& d = display_for(int(state.range(0)));
    const double threshold = double(state.range(1)) / 10;
    const SceneData& s = scene_for(std::size_t(state.range(2)));
    GlContext& gl = context();
    TessellationGenerator gen(gl, s.world, d);
    Image out;
    const bool read = state.range(3) != 0;
    TessellationGenerator::Stats st;
    const int max_level = state.range(4) > 0 ? int(state.range(4)) : d.max_level;
    gen.render(kEye, threshold, max_level, read ? &out : nullptr);  // warm up (shader variants, buffers)
    double prepass = 0, gpu = 0, upload = 0, submit = 0, finish = 0, readback = 0;
    for (auto _ : state) {
        st = gen.render(kEye, threshold, max_level, read ? &out : nullptr);
        prepass += st.prepass_ms;
        gpu += st.gpu_ms;
        upload += st.upload_ms;
        submit += st.submit_ms;
        finish += st.finish_ms;
        readback += st.readback_ms;
    }
    const double n = double(state.iterations());
    state.counters["prepass_ms"] = prepass / n;
    state.counters["gpu_ms"] = gpu / n;
    state.counters["upload_ms"] = upload / n;
    state.counters["submit_ms"] = submit / n;
    state.counters["finish_ms"] = finish / n;
    state.counters["readback_ms"] = readback / n;
    state.counters["patches"] = double(st.patches);
    state.counters["triangles_out"] = double(st.primitives_generated);
    state.counters["triangles_in"] = double(s.world.triangle_count());
}

void RayCast(benchmark::State& state) {
    const CurvedDisplay& d = display_for(int(state.range(0)));
    const SceneData& s = scene_for(std::size_t(state.range(1)));
    const RayCaster rc(s.world);
    for (auto _ : state) benchmark::DoNotOptimize(ray_cast_base_texture(rc, d, kEye));
    state.counters["triangles_in"] = double(s.world.triangle_count());
}

}  // namespace

BENCHMARK(Tessellation)
    ->ArgNames({"width", "thr_x10", "tris", "read", "level"})
    ->Args({512, 10, 0, 1, 0})->Args({1024, 10, 0, 0, 0})->Args({1024, 10, 0, 1, 0})->Args({2048, 10, 0, 1, 0})
    ->Args({1024, 5, 0, 1, 0})->Args({1024, 40, 0, 1, 0})->Args({1024, 10, 100000, 1, 0})
    ->Args({512, 10, 0, 1, 1})->Args({512, 10, 0, 1, 2})->Args({512, 10, 0, 1, 4})
    ->Args({1024, 10, 0, 1, 1})->Args({1024, 10, 0, 1, 4})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.5);
BENCHMARK(RayCast)
    ->ArgNames({"width", "tris"})
    ->Args({512, 0})->Args({1024, 0})->Args({2048, 0})->Args({1024, 100000})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

BENCHMARK_MAIN();
