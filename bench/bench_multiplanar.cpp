// Frame time of the two ways to generate facet images, on the same GL context
// and scene in the same run: one render pass per facet (Kooima projection per
// facet) vs the single pass (binning + homography pre-warp into quilts).
// Facet counts 1, 6, 12, 120, 1024 (a panel, a full cube, a dodecahedron, the
// two sphere approximations) and scenes of about 10k, 100k and 1M triangles.
// The total facet pixel count is held near 512 x 512 so that fill is comparable.
// Counters: wall ms per frame (until glFinish), CPU ms of all threads, binning /
// sort / upload ms, passes, triangles drawn (pairs for the single pass).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <string_view>

#include "displays/multiplanar/generate.h"
#include "render/context.h"
#include "render/gl.h"

using namespace compdisp;
using namespace compdisp::multiplanar;
using namespace compdisp::render;

namespace {

GlContext& context() {
    static std::unique_ptr<GlContext> ctx = create_headless_context();
    ctx->make_current();
    return *ctx;
}

std::vector<Facet> facets_for(int count) {
    const int pixels_total = 512 * 512;
    const int pixels = std::max(8, int(std::sqrt(double(pixels_total) / count)));
    switch (count) {
        case 1: return {make_rect_facet(Screen::from_center({0, 0, 0.2}, {1, 0, 0}, {0, 1, 0}, 0.4, 0.4), pixels, pixels, "", "")};
        case 6: {
            auto f = make_preset("cube", 0.4, Vec3::Zero(), pixels, "", "");
            const double h = 0.2;
            f.push_back(make_facet({{-h, -h, h}, {-h, -h, -h}, {h, -h, -h}, {h, -h, h}}, pixels, {0, 0, 1}, "", ""));
            return f;
        }
        case 12: return make_preset("dodecahedron", 0.25, Vec3::Zero(), pixels, "", "");
        case 120: return make_preset("sphere120", 0.25, Vec3::Zero(), pixels, "", "");
        default: return make_preset("sphere1024", 0.25, Vec3::Zero(), pixels, "", "");
    }
}

const WorldScene& scene_for(std::size_t triangles) {
    static std::map<std::size_t, std::pair<Scene, WorldScene>> cache;
    auto it = cache.find(triangles);
    if (it == cache.end()) {
        Scene s = triangle_count_scene(triangles, 0.18);
        WorldScene w = flatten(s);
        it = cache.emplace(triangles, std::make_pair(std::move(s), std::move(w))).first;
        it->second.second.textures = &it->second.first.textures;
    }
    return it->second.second;
}

enum class Mode { single_fragment_depth, single_vertex_depth, single_no_small_cull, single_no_draw, multi };

// GL pipeline statistics of one frame (ARB_pipeline_statistics_query, core
// in 4.6; llvmpipe has it): what the GL did, to compare the two methods'
// work item by item. Counted on the warm-up frame only (outside the timing).
struct PipelineStats {
    static constexpr GLenum kinds[4] = {GL_VERTEX_SHADER_INVOCATIONS, GL_PRIMITIVES_SUBMITTED,
                                        GL_CLIPPING_OUTPUT_PRIMITIVES, GL_FRAGMENT_SHADER_INVOCATIONS};
    GLuint queries[4] = {};
    void begin() {
        glGenQueries(4, queries);
        for (int i = 0; i < 4; ++i) glBeginQuery(kinds[i], queries[i]);
    }
    std::array<double, 4> end() {
        std::array<double, 4> v{};
        for (int i = 0; i < 4; ++i) glEndQuery(kinds[i]);
        for (int i = 0; i < 4; ++i) {
            GLuint64 n = 0;
            glGetQueryObjectui64v(queries[i], GL_QUERY_RESULT, &n);
            v[std::size_t(i)] = double(n);
        }
        glDeleteQueries(4, queries);
        return v;
    }
};

void generate(benchmark::State& state, Mode mode) {
    auto& gl = context();
    const int count = int(state.range(0));
    const auto triangles = std::size_t(state.range(1));
    const auto facets = facets_for(count);
    const WorldScene& world = scene_for(triangles);
    const Vec3 eye(0.3, 0.35, 0.9);  // sees three cube faces, about a third of a sphere's facets
    const auto lit = visible_facets(facets, eye, "", "eye");
    // The quilts' formats, for both methods (what a cheaper target buys):
    // COMPDISP_QUILT_COLOR = 32f (default) | 16f | 8, COMPDISP_QUILT_DEPTH = 32f (default) | 24 | 16.
    QuiltFormat format;
    if (const char* c = std::getenv("COMPDISP_QUILT_COLOR"))
        format.color = std::string_view(c) == "16f" ? ColorFormat::rgba16f
                       : std::string_view(c) == "8" ? ColorFormat::rgba8
                                                    : ColorFormat::rgba32f;
    if (const char* c = std::getenv("COMPDISP_QUILT_DEPTH"))
        format.depth = std::string_view(c) == "24" ? DepthFormat::unorm24
                       : std::string_view(c) == "16" ? DepthFormat::unorm16
                                                     : DepthFormat::float32;
    FacetRenderer renderer(gl, facets, world, 0.01, 100, format);
    renderer.set_cull_small_triangles(mode != Mode::single_no_small_cull);
    renderer.set_single_pass_draws(mode != Mode::single_no_draw);
    double binning = 0, sort = 0, upload = 0, wall = 0, gpu = 0;
    std::size_t passes = 0, drawn = 0;
    auto frame = [&] {
        return mode == Mode::multi ? renderer.render_multi_pass(eye, lit)
                                   : renderer.render_single_pass(eye, lit, mode != Mode::single_fragment_depth
                                                                               ? DepthCorrection::vertex
                                                                               : DepthCorrection::fragment);
    };
    // A warm-up frame: llvmpipe compiles each shader variant at its first draw
    // (hundreds of ms), and buffers reach their size; neither belongs in a frame time.
    PipelineStats stats;
    stats.begin();
    frame();
    const auto gl_counts = stats.end();
    // CPU time of every thread of the process (binning workers, llvmpipe's
    // rasterizer threads, the driver thread): the frame's total work, which the
    // load of a shared machine inflates less than its wall time.
    auto process_cpu_ms = [] {
        timespec ts{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
        return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
    };
    double cpu = 0;
    for (auto _ : state) {
        const double c0 = process_cpu_ms();
        const FrameTiming t = frame();
        cpu += process_cpu_ms() - c0;
        binning += t.binning_ms;
        sort += t.sort_ms;
        upload += t.upload_ms;
        wall += t.wall_ms;
        gpu += t.gpu_ms;
        passes = t.passes;
        drawn = t.triangles_drawn;
    }
    const double n = double(state.iterations());
    int lit_count = 0;
    for (bool b : lit) lit_count += b;
    state.counters["wall_ms"] = wall / n;
    state.counters["process_cpu_ms"] = cpu / n;
    state.counters["binning_ms"] = binning / n;
    state.counters["sort_ms"] = sort / n;
    state.counters["upload_ms"] = upload / n;
    state.counters["gpu_timestamp_ms"] = gpu / n;
    state.counters["passes"] = double(passes);
    state.counters["lit_facets"] = lit_count;
    state.counters["triangles"] = double(world.triangle_count());
    state.counters["triangles_drawn"] = double(drawn);
    state.counters["gl_vertex_invocations"] = gl_counts[0];
    state.counters["gl_primitives"] = gl_counts[1];
    state.counters["gl_clipped_primitives"] = gl_counts[2];
    state.counters["gl_fragment_invocations"] = gl_counts[3];
}

void BM_SinglePass(benchmark::State& state) { generate(state, Mode::single_fragment_depth); }
void BM_SinglePassVertexDepth(benchmark::State& state) { generate(state, Mode::single_vertex_depth); }
// Vertex depth without the small-primitive culling in the binning (what it saves).
void BM_SinglePassNoSmallCull(benchmark::State& state) { generate(state, Mode::single_no_small_cull); }
// The single pass without its draw calls: its CPU side (binning, sort, upload, clears).
void BM_SinglePassNoDraw(benchmark::State& state) { generate(state, Mode::single_no_draw); }

// The CPU binning alone (part of BM_SinglePass).
void BM_Binning(benchmark::State& state) {
    const auto facets = facets_for(int(state.range(0)));
    const WorldScene& world = scene_for(std::size_t(state.range(1)));
    const Vec3 eye(0.3, 0.35, 0.9);
    const auto lit = visible_facets(facets, eye, "", "eye");
    std::size_t pairs = 0;
    for (auto _ : state) pairs = bin_triangles(world, facets, lit, eye, 0.01).size();
    state.counters["pairs"] = double(pairs);
}
void BM_MultiPass(benchmark::State& state) { generate(state, Mode::multi); }

void facet_grid(benchmark::internal::Benchmark* b) {
    for (long tris : {10000L, 100000L, 1000000L})
        for (long facets : {1L, 6L, 12L, 120L, 1024L}) b->Args({facets, tris});
    b->Unit(benchmark::kMillisecond)->UseRealTime();
    // A fixed iteration count (for counting instructions per frame with `perf
    // stat` at two counts) instead of a minimum time.
    if (const char* n = std::getenv("COMPDISP_BENCH_ITERATIONS"))
        b->Iterations(std::max(1L, std::atol(n)));
    else
        b->MinTime(0.5);
}

}  // namespace

BENCHMARK(BM_Binning)->Apply(facet_grid);
BENCHMARK(BM_SinglePass)->Apply(facet_grid);
BENCHMARK(BM_SinglePassVertexDepth)->Apply(facet_grid);
BENCHMARK(BM_SinglePassNoSmallCull)->Apply(facet_grid);
BENCHMARK(BM_SinglePassNoDraw)->Apply(facet_grid);
BENCHMARK(BM_MultiPass)->Apply(facet_grid);
BENCHMARK_MAIN();
