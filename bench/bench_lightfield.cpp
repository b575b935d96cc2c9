// The Layered 3D reference problem of issue 5 (7x7 views of 384x512 RGB, 5
// layers over 16.7 mm, 10° field of view, 15 SART iterations) and a tensor
// display (3 layers x 3 frames, 50 NTF iterations) on the same light field, plus
// the operator passes alone for the bandwidth comparison. Counters: seconds per
// iteration, the bytes an iteration must move (analytic, see
// docs/performance.md), and the process's peak RSS.
#include <sys/resource.h>

#include <algorithm>
#include <cmath>

#include <benchmark/benchmark.h>

#include "displays/lightfield/methods.h"
#include "displays/lightfield/operators.h"
#include "displays/lightfield/synth.h"
#include "solvers/ntf.h"
#include "solvers/sart.h"

using namespace compdisp;
using namespace compdisp::lightfield;

namespace {

constexpr int kW = 512, kH = 384, kN = 7;
constexpr double kPitch = 0.25;  // a 128 x 96 mm display

const LightField& reference_lf() {
    static const LightField lf = [] {
        Scene s = demo_scene(kW, kH, kN, kN);
        s.pitch_mm = kPitch;
        s.supersample = 1;
        return render_scene(s);
    }();
    return lf;
}

const std::vector<std::vector<float>>& reference_targets() {
    static const std::vector<std::vector<float>> t = [] {
        std::vector<std::vector<float>> v;
        for (int c = 0; c < 3; ++c) v.push_back(channel_planes(reference_lf(), c));
        return v;
    }();
    return t;
}

double peak_rss_mib() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;
}

LightFieldDisplay display(Method m, int layers, int frames, int iterations) {
    LightFieldDisplay d = default_display(m, layers, frames);
    d.pitch_mm = kPitch;
    d.solver.iterations = iterations;
    d.solver.track_psnr = false;
    return d;
}

void solve_all_channels(benchmark::State& state, const LightFieldDisplay& d, double bytes_per_iteration) {
    const RayGeometry g = make_geometry(d, kW, kH, kN, kN);
    const auto& targets = reference_targets();
    double psnr = 0;
    for (auto _ : state) {
        SolveWorkspace ws;
        for (int c = 0; c < 3; ++c) {
            const ChannelResult r = solve_channel(d, g, targets[std::size_t(c)], {}, "bench", &ws);
            psnr += r.psnr.back();
            benchmark::DoNotOptimize(r.layers.data());
        }
    }
    const double its = double(state.iterations()) * d.solver.iterations;
    state.counters["s_per_iteration"] = benchmark::Counter(its, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
    state.counters["bytes_per_iteration"] = bytes_per_iteration;
    state.counters["bytes_per_second"] = benchmark::Counter(bytes_per_iteration * its, benchmark::Counter::kIsRate);
    state.counters["final_psnr_solver_domain"] = psnr / (3.0 * double(state.iterations()));
    state.counters["peak_rss_MiB"] = peak_rss_mib();
}

// Per channel and SART iteration: the fused pass reads b once (W is implicit,
// the residual is never stored; layers and band buffers are cache-resident),
// plus the halo rows read twice (at most 6 per band of 48 rows).
void BM_Layered3D_Reference_Sart15(benchmark::State& state) {
    const LightFieldDisplay d = display(Method::layered3d, 5, 1, 15);
    const double rays = double(kN * kN) * kW * kH;
    solve_all_channels(state, d, 3 * 4.0 * rays * (54.0 / 48.0));
}
BENCHMARK(BM_Layered3D_Reference_Sart15)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

void BM_Layered3D_Reference_ProjectedGradient15(benchmark::State& state) {
    LightFieldDisplay d = display(Method::layered3d, 5, 1, 15);
    d.solver.name = "projected_gradient";
    const double rays = double(kN * kN) * kW * kH;
    solve_all_channels(state, d, 3 * 4.0 * rays * 5.0);
}
BENCHMARK(BM_Layered3D_Reference_ProjectedGradient15)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

// Per channel, layer pass and NTF iteration: the target is read once (plus a
// 2/32 halo); everything else is computed on the fly.
void BM_Tensor3x3_Reference_Ntf50(benchmark::State& state) {
    const LightFieldDisplay d = display(Method::tensor, 3, 3, 50);
    const double rays = double(kN * kN) * kW * kH;
    solve_all_channels(state, d, 3 * 3 * 4.0 * rays * (34.0 / 32.0));
}
BENCHMARK(BM_Tensor3x3_Reference_Ntf50)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

// The same tensor display over a directional backlight (4 x 4 directions per
// cell of 4 x 4 pixels), 10 NTF iterations: the backlit model's s_per_iteration
// against the uniform row above (it runs unfused passes; see docs/lightfield.md).
void BM_TensorDirectional3x3_Reference_Ntf10(benchmark::State& state) {
    LightFieldDisplay d = display(Method::tensor, 3, 3, 10);
    d.directional_backlight = true;
    d.backlight_angular = 4;
    // Per channel and each of the 4 factor passes: the target read, 2M ray
    // planes written, then read back by the factor's adjoint.
    const double rays = double(kN * kN) * kW * kH;
    solve_all_channels(state, d, 3 * 4 * (4.0 + 2 * 3 * 4.0 * 2) * rays);
}
BENCHMARK(BM_TensorDirectional3x3_Reference_Ntf10)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime()->MeasureProcessCPUTime();

void BM_LayerStack_Forward(benchmark::State& state) {
    const LightFieldDisplay d = display(Method::layered3d, 5, 1, 1);
    const RayGeometry g = make_geometry(d, kW, kH, kN, kN);
    LayerStackOperator op(g);
    std::vector<float> x(op.cols(), -0.1f), y(op.rows());
    for (auto _ : state) {
        op.apply(x, y);
        benchmark::DoNotOptimize(y.data());
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(op.rows() * 4));
}
BENCHMARK(BM_LayerStack_Forward)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LayerStack_Adjoint(benchmark::State& state) {
    const LightFieldDisplay d = display(Method::layered3d, 5, 1, 1);
    const RayGeometry g = make_geometry(d, kW, kH, kN, kN);
    LayerStackOperator op(g);
    std::vector<float> x(op.cols()), y(op.rows(), 0.5f);
    for (auto _ : state) {
        op.apply_adjoint(y, x);
        benchmark::DoNotOptimize(x.data());
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(op.rows() * 4));
}
BENCHMARK(BM_LayerStack_Adjoint)->Unit(benchmark::kMillisecond)->UseRealTime();

// One SART pass on one channel, the two ways: the residual stored as a ray
// vector and then backprojected (before), and the fused band pass (now).
struct SartPassFixture {
    LightFieldDisplay d = display(Method::layered3d, 5, 1, 1);
    RayGeometry g = make_geometry(d, kW, kH, kN, kN);
    LayerStackOperator op{g};
    std::vector<float> x, b, w, u;
    SartPassFixture() : x(op.cols(), -0.1f), b(op.rows()), w(op.rows()), u(op.cols()) {
        const auto& t = reference_targets()[0];
        for (std::size_t i = 0; i < b.size(); ++i) b[i] = std::log(std::max(t[i], 1e-3f));
        op.row_sums(w);
        for (auto& v : w) v = v != 0 ? 1 / v : 0;
    }
};

void BM_SartPass_ResidualThenAdjoint(benchmark::State& state) {
    SartPassFixture f;
    std::vector<float> r(f.op.rows());
    for (auto _ : state) {
        f.op.weighted_residual(f.x, f.b, f.w, r);
        f.op.apply_adjoint(r, f.u);
        benchmark::DoNotOptimize(f.u.data());
    }
    state.counters["peak_rss_MiB"] = peak_rss_mib();
}
BENCHMARK(BM_SartPass_ResidualThenAdjoint)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_SartPass_Fused(benchmark::State& state) {
    SartPassFixture f;
    for (auto _ : state) {
        f.op.residual_adjoint(f.x, f.b, f.w, f.u);
        benchmark::DoNotOptimize(f.u.data());
    }
    state.counters["peak_rss_MiB"] = peak_rss_mib();
}
BENCHMARK(BM_SartPass_Fused)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

// What Sart runs on the layer stack: the fused pass with the implicit weights
// (W = 1/K on valid rays, not read from memory).
void BM_SartPass_FusedImplicitW(benchmark::State& state) {
    SartPassFixture f;
    for (auto _ : state) {
        f.op.residual_adjoint(f.x, f.b, {}, f.u);
        benchmark::DoNotOptimize(f.u.data());
    }
    state.counters["peak_rss_MiB"] = peak_rss_mib();
}
BENCHMARK(BM_SartPass_FusedImplicitW)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

// One NTF layer pass of the tensor display (3 layers x 3 frames) on one
// channel: the update terms of one layer.
void BM_TensorPass_UpdateTerms(benchmark::State& state) {
    const LightFieldDisplay d = display(Method::tensor, 3, 3, 1);
    const RayGeometry g = make_geometry(d, kW, kH, kN, kN);
    const auto& t = reference_targets()[0];
    LayerFactorModel model(g, 3, t);
    const solvers::Factors f = solvers::MultiplicativeNtf::random_start(model, 1, 0.25f, 1.0f);
    std::vector<std::vector<float>> num(3, std::vector<float>(g.plane_size())), den = num;
    for (auto _ : state) {
        const auto r = model.update_terms(1, f, 1.0f, num, den);
        benchmark::DoNotOptimize(r);
    }
}
BENCHMARK(BM_TensorPass_UpdateTerms)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
