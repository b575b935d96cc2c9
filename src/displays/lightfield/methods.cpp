#include "displays/lightfield/methods.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "core/color.h"
#include "core/error.h"
#include "core/parallel.h"
#include "solvers/loops.h"
#include "displays/lightfield/operators.h"
#include "solvers/ntf.h"
#include "solvers/projected_gradient.h"
#include "solvers/sart.h"

namespace compdisp::lightfield {

namespace {
constexpr double kHalfPi = std::numbers::pi / 2.0;

double mse_to_psnr(double mse) { return mse > 0 ? -10.0 * std::log10(mse) : 200.0; }

// Linear-light PSNR of the display's rays against scale·target, for a layer
// stack read through `map` (exp for log transmittance, sin² for angles).
double mapped_psnr(const RayGeometry& g, std::span<const float> x, std::span<const float> target, float scale,
                   bool sin2) {
    const int W = g.width(), H = g.height(), K = g.layer_count();
    const std::int64_t total = std::int64_t(g.view_count()) * H;
    std::vector<double> err(std::size_t(total), 0.0);
    solvers::for_rows(total, std::int64_t(W) * K, 16, [&](std::int64_t b, std::int64_t e) {
        std::vector<float> row(static_cast<std::size_t>(W));
        for (std::int64_t r = b; r < e; ++r) {
            const int v = int(r / H), j = int(r % H);
            const Rect& rc = g.valid(v);
            if (j < rc.y || j >= rc.y + rc.height) continue;
            std::fill(row.begin(), row.end(), 0.0f);
            for (int k = 0; k < K; ++k)
                sample_row_add(row.data(), rc.x, rc.x + rc.width, j,
                               {x.data() + std::size_t(k) * g.plane_size(), W, 0, {0, 0, W, H}}, g.shift(v, k));
            const float* t = target.data() + std::size_t(r) * W;
            double s = 0;
            for (int i = rc.x; i < rc.x + rc.width; ++i) {
                const float l = sin2 ? std::sin(row[i]) * std::sin(row[i]) : std::exp(row[i]);
                const double d = double(scale) * t[i] - l;
                s += d * d;
            }
            err[std::size_t(r)] = s;
        }
    });
    double s = 0;
    for (double v : err) s += v;
    return solvers::residual_psnr(s, double(g.valid_rays()), 1.0);
}

}  // namespace

int layer_width(const LightFieldDisplay& d, int width) { return width + 2 * d.pad_px; }
int layer_height(const LightFieldDisplay& d, int height) { return height + 2 * d.pad_px; }

RayGeometry make_geometry(const LightFieldDisplay& d, int width, int height, int rows, int cols) {
    return RayGeometry(layer_width(d, width), layer_height(d, height), d.pitch_mm,
                       RayGeometry::grid_views(rows, cols, d.fov_x_deg, d.fov_y_deg), d.depths_mm, d.pad_px);
}

std::vector<float> channel_planes(const LightField& lf, int c, int pad) {
    const int W = lf.width(), H = lf.height(), PW = W + 2 * pad, PH = H + 2 * pad;
    const std::size_t plane = std::size_t(PW) * PH;
    std::vector<float> out(plane * lf.view_count(), 0.0f);
    const int C = lf.channels();
    const int cc = std::min(c, C - 1);
    parallel_for(0, lf.view_count(), [&](std::int64_t v) {
        const Image& img = lf.views()[std::size_t(v)];
        const bool srgb = img.encoding() == Encoding::srgb;
        const float* src = img.data();
        for (int j = 0; j < H; ++j) {
            float* dst = out.data() + std::size_t(v) * plane + std::size_t(j + pad) * PW + pad;
            const float* row = src + std::size_t(j) * W * C;
            for (int i = 0; i < W; ++i) {
                const float x = row[std::size_t(i) * C + cc];
                dst[i] = std::clamp(srgb ? srgb_to_linear(x) : x, 0.0f, 1.0f);
            }
        }
    });
    return out;
}

struct SolveWorkspace::State {
    const RayGeometry* geometry = nullptr;
    std::unique_ptr<LayerStackOperator> op;
    std::unique_ptr<solvers::Sart> sart;
    std::vector<float> b;
};
SolveWorkspace::SolveWorkspace() : state(std::make_unique<State>()) {}
SolveWorkspace::~SolveWorkspace() = default;

ChannelResult solve_channel(const LightFieldDisplay& d, const RayGeometry& g, std::span<const float> target,
                            const ProgressCallback& progress, const std::string& stage, SolveWorkspace* workspace) {
    SolveWorkspace local;
    SolveWorkspace::State& ws = workspace ? *workspace->state : *local.state;
    if (ws.geometry != &g) {
        ws.geometry = &g;
        ws.op = std::make_unique<LayerStackOperator>(g);
        ws.sart.reset();
    }
    ChannelResult res;
    const std::size_t plane = g.plane_size();
    const int K = g.layer_count();
    const float beta = float(d.solver.brightness);
    solvers::SolveSettings settings;
    settings.max_iterations = d.solver.iterations;
    settings.tolerance_db = d.solver.tolerance_db;
    settings.progress = progress;
    settings.stage = stage;
    if (d.method == Method::layered3d || d.method == Method::polarization) {
        const bool polar = d.method == Method::polarization;
        const LayerStackOperator& op = *ws.op;
        // Layered 3D: log L = P log t with log t in [log t_min, 0]; the darkest
        // reachable value is t_min^K. Polarization: θ̄ = asin(√L), θ in [0, π/2].
        const float floor_log = float(K * std::log(d.solver.min_transmittance));
        std::vector<float>& b = ws.b;
        b.resize(target.size());
        solvers::for_chunks(0, std::int64_t(b.size()), 1 << 16, [&](std::int64_t s, std::int64_t e) {
            for (std::int64_t i = s; i < e; ++i) {
                const float l = std::clamp(beta * target[i], 0.0f, 1.0f);
                b[i] = polar ? std::asin(std::sqrt(l)) : std::max(floor_log, std::log(std::max(l, 1e-30f)));
            }
        });
        const float lo = polar ? 0.0f : float(std::log(d.solver.min_transmittance));
        const float hi = polar ? float(kHalfPi) : 0.0f;
        std::vector<float> x(op.cols(), polar ? float(kHalfPi) / float(2 * K) : 0.0f);
        if (d.solver.track_psnr)
            settings.error_metric = [&](std::span<const float> xs) { return mapped_psnr(g, xs, target, beta, polar); };
        settings.error_peak = polar ? kHalfPi : -floor_log;
        if (d.solver.name == "projected_gradient") {
            solvers::ProjectedGradient pg(op);
            pg.set_bounds(lo, hi);
            pg.set_weights(valid_ray_weights(g));
            pg.set_settings(settings);
            pg.solve(b, x);
            res.psnr = pg.error(), res.iterations = pg.iterations(), res.status = pg.status();
        } else {
            if (!ws.sart) ws.sart = std::make_unique<solvers::Sart>(op);
            solvers::Sart& sart = *ws.sart;
            sart.set_bounds(lo, hi);
            sart.set_settings(settings);
            sart.solve(b, x);
            res.psnr = sart.error(), res.iterations = sart.iterations(), res.status = sart.status();
        }
        res.layers.resize(std::size_t(K));
        for (int k = 0; k < K; ++k) {
            auto& layer = res.layers[std::size_t(k)];
            layer.assign(x.begin() + std::ptrdiff_t(k * plane), x.begin() + std::ptrdiff_t((k + 1) * plane));
            for (auto& v : layer) v = polar ? std::clamp(v / float(kHalfPi), 0.0f, 1.0f) : std::exp(v);
        }
        return res;
    }
    CD_ASSERT(d.method == Method::hr3d || d.method == Method::tensor, "solve_channel: {} has no solver",
              method_name(d.method));
    if (d.directional_backlight) {
        const BacklightGeometry bg(g, backlight_layout(d, g.width(), g.height()));
        const BacklitFactorModel model(bg, d.frames, target);
        solvers::MultiplicativeNtf ntf(model);
        ntf.set_bounds(0.0f, 1.0f);
        ntf.set_brightness(beta);
        ntf.set_settings(settings);
        // The layers start where the uniform mode starts (the same seeded
        // values) and the backlight fully on, i.e. at the uniform display:
        // the backlight's updates then only move away from it where that helps.
        const LayerFactorModel uniform(g, d.frames, target);
        const solvers::Factors layers = solvers::MultiplicativeNtf::random_start(uniform, d.solver.seed, 0.25f, 1.0f);
        std::vector<std::size_t> sizes(std::size_t(K), plane);
        sizes.push_back(bg.size());
        solvers::Factors f(d.frames, K + 1, sizes, 1.0f);
        for (int m = 0; m < d.frames; ++m)
            for (int k = 0; k < K; ++k) f.at(m, k) = layers.at(m, k);
        ntf.solve(f);
        res.psnr = ntf.error(), res.iterations = ntf.iterations(), res.status = ntf.status();
        for (int m = 0; m < d.frames; ++m) {
            for (int k = 0; k < K; ++k) res.layers.push_back(std::move(f.at(m, k)));
            res.backlight.push_back(std::move(f.at(m, K)));
        }
        return res;
    }
    LayerFactorModel model(g, d.frames, target);
    solvers::MultiplicativeNtf ntf(model);
    ntf.set_bounds(0.0f, 1.0f);
    ntf.set_brightness(beta);
    ntf.set_settings(settings);
    solvers::Factors f = solvers::MultiplicativeNtf::random_start(model, d.solver.seed, 0.25f, 1.0f);
    ntf.solve(f);
    res.psnr = ntf.error(), res.iterations = ntf.iterations(), res.status = ntf.status();
    for (auto& v : f.data) res.layers.push_back(std::move(v));
    return res;
}

namespace {

// The target at display-plane pixel (x, y) (fractional) in direction index
// (fr, fc) of the view grid (fractional, clamped): bilinear in space and views.
float sample_target(const std::vector<float>& planes, int W, int H, int rows, int cols, double fr, double fc, double x,
                    double y) {
    fr = std::clamp(fr, 0.0, double(rows - 1));
    fc = std::clamp(fc, 0.0, double(cols - 1));
    x = std::clamp(x, 0.0, double(W - 1));
    y = std::clamp(y, 0.0, double(H - 1));
    const int r0 = int(fr), c0 = int(fc), x0 = int(x), y0 = int(y);
    const int r1 = std::min(r0 + 1, rows - 1), c1 = std::min(c0 + 1, cols - 1);
    const int x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
    const double wr = fr - r0, wc = fc - c0, wx = x - x0, wy = y - y0;
    auto at = [&](int r, int c) {
        const float* p = planes.data() + (std::size_t(r) * cols + c) * std::size_t(W) * H;
        const double top = p[std::size_t(y0) * W + x0] * (1 - wx) + p[std::size_t(y0) * W + x1] * wx;
        const double bot = p[std::size_t(y1) * W + x0] * (1 - wx) + p[std::size_t(y1) * W + x1] * wx;
        return top * (1 - wy) + bot * wy;
    };
    return float((at(r0, c0) * (1 - wc) + at(r0, c1) * wc) * (1 - wr) + (at(r1, c0) * (1 - wc) + at(r1, c1) * wc) * wr);
}

double view_index(double slope, int n, double fov_deg) {
    if (n <= 1) return 0.0;
    const double half = std::tan(fov_deg * 0.5 * std::numbers::pi / 180.0);
    return (slope + half) / (2.0 * half) * double(n - 1);
}

// Conventional parallax barrier: the front layer is a slit every N columns, the
// rear layer shows under each slit the N views its rays leave in.
void parallax_barrier(const LightFieldDisplay& d, const LightField& lf, Solution& s) {
    const int W = lf.width(), H = lf.height(), C = lf.channels(), N = d.barrier_views;
    const double zr = d.depths_mm.front(), zf = d.depths_mm.back(), gap = zf - zr;
    Image rear(W, H, C), front(W, H, C, 0.0f);
    for (int c = 0; c < C; ++c) {
        const auto planes = channel_planes(lf, c);
        parallel_for(0, H, [&](std::int64_t j) {
            for (int i = 0; i < W; ++i) {
                const int slit = (i / N) * N + N / 2;
                // The ray through rear pixel i and slit `slit` (pixel units along x).
                const double v = double(slit - i) * d.pitch_mm / gap;
                const double x = double(i) + (-zr) * v / d.pitch_mm;
                rear.at(i, int(j), c) = sample_target(planes, W, H, lf.rows(), lf.cols(), 0.5 * (lf.rows() - 1),
                                                      view_index(v, lf.cols(), d.fov_x_deg), x, double(j));
                front.at(i, int(j), c) = i % N == N / 2 ? 1.0f : 0.0f;
            }
        });
    }
    s.layers = 2;
    s.values = {rear, front};
    s.brightness = 1.0 / N;
}

// Integral imaging: a lens over every N x N panel pixels; the pixel under a lens
// at offset o shows the ray leaving the lens centre in the direction o maps to.
double lens_focal_px(const LightFieldDisplay& d, double fov_deg) {
    return 0.5 * d.barrier_views / std::tan(fov_deg * 0.5 * std::numbers::pi / 180.0);
}

void lenslet(const LightFieldDisplay& d, const LightField& lf, Solution& s) {
    const int W = lf.width(), H = lf.height(), C = lf.channels(), N = d.barrier_views;
    const double fx = lens_focal_px(d, d.fov_x_deg), fy = lens_focal_px(d, d.fov_y_deg);
    Image panel(W, H, C);
    for (int c = 0; c < C; ++c) {
        const auto planes = channel_planes(lf, c);
        parallel_for(0, H, [&](std::int64_t j) {
            for (int i = 0; i < W; ++i) {
                const int lx = i / N, ly = int(j) / N;
                const double cx = lx * N + 0.5 * N - 0.5, cy = ly * N + 0.5 * N - 0.5;
                // Pixel offset o from the lens centre is seen in direction -o / f.
                const double vx = -(i - cx) / fx, vy = -(double(j) - cy) / fy;
                panel.at(i, int(j), c) =
                    sample_target(planes, W, H, lf.rows(), lf.cols(), view_index(vy, lf.rows(), d.fov_y_deg),
                                  view_index(vx, lf.cols(), d.fov_x_deg), cx, cy);
            }
        });
    }
    s.layers = 1;
    s.values = {panel};
}

}  // namespace

BacklightLayout backlight_layout(const LightFieldDisplay& d, int width, int height) {
    return make_backlight_layout(d.backlight_angular, width, height, d.backlight_depth_mm(), d.fov_x_deg, d.fov_y_deg);
}

void quantize_solution(const LightFieldDisplay& d, Solution& s) {
    s.codes.clear();
    s.quantized.clear();
    s.backlight_codes.clear();
    s.backlight_quantized.clear();
    const double inv_gamma = 1.0 / d.layer_gamma;
    // The backlight is driven like a layer panel: same bit depth and response.
    for (const Image& v : s.backlight) {
        Image drive(v.width(), v.height(), v.channels());
        for (std::size_t i = 0; i < v.value_count(); ++i)
            drive.data()[i] = float(std::pow(std::clamp(double(v.data()[i]), 0.0, 1.0), inv_gamma));
        CodeImage codes = quantize(drive, d.layer_bits);
        Image shown = dequantize(codes);
        for (auto& x : shown.values()) x = float(std::pow(double(x), d.layer_gamma));
        s.backlight_codes.push_back(std::move(codes));
        s.backlight_quantized.push_back(std::move(shown));
    }
    // Element-wise, so in parallel (serially this was ~10 % of a 15-iteration
    // Layered 3D solve on 7x7 views of 512x384).
    for (const Image& v : s.values) {
        Image drive(v.width(), v.height(), v.channels());
        const float* src = v.data();
        float* dst = drive.data();
        solvers::for_chunks(0, std::int64_t(v.value_count()), 1 << 15, [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) dst[i] = float(std::pow(std::clamp(double(src[i]), 0.0, 1.0), inv_gamma));
        });
        CodeImage codes = quantize(drive, d.layer_bits);
        Image shown = dequantize(codes);
        float* sh = shown.data();
        solvers::for_chunks(0, std::int64_t(shown.value_count()), 1 << 15, [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) sh[i] = float(std::pow(double(sh[i]), d.layer_gamma));
        });
        s.codes.push_back(std::move(codes));
        s.quantized.push_back(std::move(shown));
    }
}

Solution generate(const LightFieldDisplay& d, const LightField& lf, const ProgressCallback& progress) {
    Solution s;
    const auto t0 = std::chrono::steady_clock::now();
    s.frames = d.frames;
    s.layers = d.layer_count();
    if (d.method == Method::parallax_barrier) {
        parallax_barrier(d, lf, s);
    } else if (d.method == Method::lenslet) {
        lenslet(d, lf, s);
    } else {
        s.brightness = d.solver.brightness;
        s.history_linear = d.solver.track_psnr || d.method == Method::hr3d || d.method == Method::tensor;
        const RayGeometry g = make_geometry(d, lf.width(), lf.height(), lf.rows(), lf.cols());
        const int C = lf.channels(), W = g.width(), H = g.height();
        const int planes_per_channel = d.frames * d.layer_count();
        s.values.assign(std::size_t(planes_per_channel), Image(W, H, C));
        if (d.directional_backlight) {
            const BacklightLayout bl = backlight_layout(d, W, H);
            s.backlight.assign(std::size_t(d.frames), Image(bl.image_width(), bl.image_height(), C));
            s.backlight_tiles = bl.n, s.backlight_cells_x = bl.cells_x, s.backlight_cells_y = bl.cells_y;
        }
        std::vector<std::vector<double>> histories;
        std::vector<std::string> statuses;
        SolveWorkspace workspace;
        for (int c = 0; c < C; ++c) {
            const auto target = channel_planes(lf, c, d.pad_px);
            const std::string stage = fmt::format("{} channel {}/{}", method_name(d.method), c + 1, C);
            ChannelResult r = solve_channel(d, g, target, progress, stage, &workspace);
            for (int p = 0; p < planes_per_channel; ++p) {
                Image& img = s.values[std::size_t(p)];
                const auto& src = r.layers[std::size_t(p)];
                for (std::size_t i = 0; i < src.size(); ++i) img.data()[i * C + c] = src[i];
            }
            for (std::size_t m = 0; m < s.backlight.size(); ++m) {
                Image& img = s.backlight[m];
                const auto& src = r.backlight[m];
                for (std::size_t i = 0; i < src.size(); ++i) img.data()[i * C + c] = src[i];
            }
            histories.push_back(r.psnr);
            s.iterations = std::max(s.iterations, r.iterations);
            statuses.push_back(solvers::to_string(r.status));
        }
        // Overall PSNR per iteration: the mean of the channels' MSE.
        std::size_t n = 0;
        for (const auto& h : histories) n = std::max(n, h.size());
        for (std::size_t i = 0; i < n; ++i) {
            double mse = 0;
            for (const auto& h : histories) mse += std::pow(10.0, -(h.empty() ? 0.0 : h[std::min(i, h.size() - 1)]) / 10.0);
            s.psnr_history.push_back(mse_to_psnr(mse / double(histories.size())));
        }
        s.status = statuses.front();
        for (const auto& st : statuses)
            if (st != s.status) s.status = "mixed";
    }
    if (s.status.empty()) s.status = "direct (no solver)";
    s.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    quantize_solution(d, s);
    return s;
}

Rendered simulate(const LightFieldDisplay& d, const Solution& s, int width, int height,
                  const std::vector<ViewDirection>& directions) {
    Rendered out;
    const int C = s.quantized.front().channels();
    if (d.method == Method::lenslet) {
        const int N = d.barrier_views;
        const double fx = lens_focal_px(d, d.fov_x_deg), fy = lens_focal_px(d, d.fov_y_deg);
        const Image& panel = s.quantized.front();
        for (const auto& dir : directions) {
            Image img(width, height, C);
            // Direction v sees, under every lens, the pixel at offset -f·v from its centre.
            const int ox = int(std::clamp(std::floor(0.5 * N - fx * dir.vx), 0.0, double(N - 1)));
            const int oy = int(std::clamp(std::floor(0.5 * N - fy * dir.vy), 0.0, double(N - 1)));
            for (int j = 0; j < height; ++j)
                for (int i = 0; i < width; ++i) {
                    const int px = std::min(width - 1, (i / N) * N + ox), py = std::min(height - 1, (j / N) * N + oy);
                    for (int c = 0; c < C; ++c) img.at(i, j, c) = panel.at(px, py, c);
                }
            out.views.push_back(std::move(img));
            out.valid.push_back({0, 0, width, height});
        }
        return out;
    }
    // Padded layers: render on the layers' grid, rays in the views' window, then crop.
    const int pad = (s.quantized.front().width() - width) / 2;
    CD_ASSERT(pad >= 0 && s.quantized.front().width() == width + 2 * pad &&
                  s.quantized.front().height() == height + 2 * pad,
              "simulate: layers {}x{} for views {}x{}", s.quantized.front().width(), s.quantized.front().height(), width,
              height);
    const RayGeometry g(width + 2 * pad, height + 2 * pad, d.pitch_mm, directions, d.depths_mm, pad);
    std::unique_ptr<BacklightGeometry> bg;
    if (!s.backlight_quantized.empty())
        bg = std::make_unique<BacklightGeometry>(g, backlight_layout(d, g.width(), g.height()));
    const int K = s.layers, M = int(s.quantized.size()) / K;
    const bool polar = d.method == Method::polarization;
    for (std::size_t v = 0; v < directions.size(); ++v) out.views.emplace_back(width, height, C);
    for (int c = 0; c < C; ++c) {
        std::vector<std::vector<float>> planes(s.quantized.size(), std::vector<float>(g.plane_size()));
        for (std::size_t p = 0; p < planes.size(); ++p) {
            const Image& q = s.quantized[p];
            for (std::size_t i = 0; i < g.plane_size(); ++i)
                planes[p][i] = polar ? float(kHalfPi) * q.data()[i * C + c] : q.data()[i * C + c];
        }
        std::vector<std::vector<const float*>> frames(static_cast<std::size_t>(M));
        for (int m = 0; m < M; ++m)
            for (int k = 0; k < K; ++k) frames[std::size_t(m)].push_back(planes[std::size_t(m) * K + k].data());
        // The directional backlight of each frame, sampled along these directions.
        std::vector<std::vector<float>> bl_planes;
        for (const Image& q : s.backlight_quantized) {
            bl_planes.emplace_back(std::size_t(q.width()) * q.height());
            for (std::size_t i = 0; i < bl_planes.back().size(); ++i) bl_planes.back()[i] = q.data()[i * C + c];
        }
        std::vector<const float*> bl_frames;
        for (const auto& p : bl_planes) bl_frames.push_back(p.data());
        const auto views = render_views(g, frames, polar ? Combine::sin2_of_sum : Combine::product,
                                        bl_frames.empty() ? nullptr : bg.get(), bl_frames);
        const int GW = g.width();
        for (std::size_t v = 0; v < directions.size(); ++v)
            for (int j = 0; j < height; ++j) {
                const float* src = views.data() + v * g.plane_size() + std::size_t(j + pad) * GW + pad;
                float* dst = out.views[v].data() + std::size_t(j) * width * C + c;
                for (int i = 0; i < width; ++i) dst[std::size_t(i) * C] = src[i];
            }
    }
    for (int v = 0; v < g.view_count(); ++v) {
        Rect r = g.valid(v);
        if (r.width > 0 && r.height > 0) r.x -= pad, r.y -= pad;
        out.valid.push_back(r);
    }
    return out;
}

Image interpolate_view(const LightField& lf, const LightFieldDisplay& d, ViewDirection dir) {
    const int W = lf.width(), H = lf.height(), C = lf.channels();
    Image out(W, H, C);
    const double fr = view_index(dir.vy, lf.rows(), d.fov_y_deg), fc = view_index(dir.vx, lf.cols(), d.fov_x_deg);
    for (int c = 0; c < C; ++c) {
        const auto planes = channel_planes(lf, c);
        for (int j = 0; j < H; ++j)
            for (int i = 0; i < W; ++i)
                out.at(i, j, c) = sample_target(planes, W, H, lf.rows(), lf.cols(), fr, fc, i, j);
    }
    return out;
}

}  // namespace compdisp::lightfield
