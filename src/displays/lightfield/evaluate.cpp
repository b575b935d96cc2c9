#include "displays/lightfield/evaluate.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "perception/flip.h"
#include "perception/metrics.h"
#include "solvers/solver.h"

namespace compdisp::lightfield {

namespace {

struct ViewError {
    double sum_squares = 0, count = 0, recon_sum = 0, target_sum = 0;
};

ViewError view_error(const Image& target_linear, const Image& recon, const Rect& r, double scale) {
    ViewError e;
    const int C = recon.channels();
    for (int j = r.y; j < r.y + r.height; ++j)
        for (int i = r.x; i < r.x + r.width; ++i)
            for (int c = 0; c < C; ++c) {
                const double t = scale * target_linear.at(i, j, c), l = recon.at(i, j, c);
                e.sum_squares += (t - l) * (t - l);
                e.recon_sum += l;
                e.target_sum += t;
                e.count += 1;
            }
    return e;
}

double psnr_of(const ViewError& e) { return solvers::residual_psnr(e.sum_squares, e.count, 1.0); }

}  // namespace

Image to_srgb(const Image& linear) {
    Image out(linear.width(), linear.height(), linear.channels(), 0.0f, Encoding::srgb);
    for (std::size_t i = 0; i < linear.value_count(); ++i)
        out.data()[i] = linear_to_srgb(std::clamp(linear.data()[i], 0.0f, 1.0f));
    return out;
}

Image linear_view(const Image& v) {
    Image out(v.width(), v.height(), v.channels());
    const bool srgb = v.encoding() == Encoding::srgb;
    for (std::size_t i = 0; i < v.value_count(); ++i)
        out.data()[i] = std::clamp(srgb ? srgb_to_linear(v.data()[i]) : v.data()[i], 0.0f, 1.0f);
    return out;
}

std::vector<UntrainedView> untrained_views(const LightFieldDisplay& d, int rows, int cols) {
    const double tx = std::tan(d.fov_x_deg * 0.5 * std::numbers::pi / 180.0);
    const double ty = std::tan(d.fov_y_deg * 0.5 * std::numbers::pi / 180.0);
    const double step_x = cols > 1 ? 2 * tx / (cols - 1) : 0.0;
    const double step_y = rows > 1 ? 2 * ty / (rows - 1) : 0.0;
    return {{"between", {0.5 * step_x, 0.5 * step_y}}, {"beyond_right", {1.25 * tx, 0.0}},
            {"beyond_corner", {1.25 * tx, 1.25 * ty}}};
}

std::string view_metric(int row, int col) { return fmt::format("psnr_view_{:02}_{:02}", row, col); }
std::string novel_metric(const std::string& name) { return "psnr_novel_" + name; }

bool exact_reference(const LightField& lf, const std::optional<Scene>& scene) {
    return scene && scene->width == lf.width() && scene->height == lf.height();
}

Metrics evaluate(const LightFieldDisplay& d, const LightField& lf, const std::optional<Scene>& scene,
                 const Rendered& trained, const Rendered& untrained, double brightness, EvalMode mode) {
    CD_ASSERT(trained.views.size() == std::size_t(lf.view_count()) && trained.valid.size() == trained.views.size(),
              "lightfield evaluate: {} rendered views for {}", trained.views.size(), lf.view_count());
    Metrics m = Json::object();
    ViewError all;
    double worst = 0;
    const int centre = (lf.rows() / 2) * lf.cols() + lf.cols() / 2;
    for (int v = 0; v < lf.view_count(); ++v) {
        const Image target = linear_view(lf.views()[std::size_t(v)]);
        const Image& recon = trained.views[std::size_t(v)];
        const ViewError e = view_error(target, recon, trained.valid[std::size_t(v)], brightness);
        all.sum_squares += e.sum_squares, all.count += e.count, all.recon_sum += e.recon_sum, all.target_sum += e.target_sum;
        const double psnr = psnr_of(e);
        m[view_metric(v / lf.cols(), v % lf.cols())] = psnr;
        worst = v == 0 ? psnr : std::min(worst, psnr);
        if (v != centre) continue;
        m["psnr_central"] = psnr;
        Image scaled = target;
        for (auto& x : scaled.values()) x = float(x * brightness);
        if (mode == EvalMode::full) m["flip_central"] = flip(to_srgb(scaled), to_srgb(recon)).mean;
        if (d.peak_nits) {
            Image a = scaled, b = recon;
            for (auto& x : a.values()) x = float(x * *d.peak_nits);
            for (auto& x : b.values()) x = float(x * *d.peak_nits);
            m["pu21_psnr_central"] = pu21_psnr(a, b);
        }
    }
    m["psnr"] = psnr_of(all);
    m["psnr_min_view"] = worst;
    m["mean_transmittance"] = all.count > 0 ? all.recon_sum / all.count : 0.0;
    m["relative_brightness"] = all.target_sum > 0 ? all.recon_sum / (all.target_sum / brightness) : 0.0;
    m["brightness_beta"] = brightness;

    const std::vector<UntrainedView> novel = untrained_views(d, lf.rows(), lf.cols());
    CD_ASSERT(untrained.views.size() == novel.size(), "lightfield evaluate: {} untrained views rendered, {} expected",
              untrained.views.size(), novel.size());
    const bool exact = exact_reference(lf, scene);
    for (std::size_t i = 0; i < novel.size(); ++i) {
        const Image target =
            exact ? linear_view(render_scene_view(*scene, novel[i].dir)) : interpolate_view(lf, d, novel[i].dir);
        m[novel_metric(novel[i].name)] = psnr_of(view_error(target, untrained.views[i], untrained.valid[i], brightness));
    }
    return m;
}

}  // namespace compdisp::lightfield
