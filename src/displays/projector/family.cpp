#include "displays/projector/family.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "core/quantize.h"
#include "core/test_patterns.h"
#include "framework/registry.h"
#include "perception/metrics.h"
#include "perception/pu21.h"

namespace compdisp::projector {

namespace fs = std::filesystem;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Image to_rgb3(const Image& img) {
    if (img.channels() == 3) return img;
    Image out(img.width(), img.height(), 3);
    for (std::size_t q = 0; q < out.pixel_count(); ++q)
        for (int c = 0; c < 3; ++c)
            out.data()[3 * q + std::size_t(c)] = img.data()[q * std::size_t(img.channels()) + std::size_t(std::min(c, img.channels() - 1))];
    return out;
}

Image luminance_of(const Image& rgb) { return luminance(rgb, Primaries::rec709); }

// Every pixel multiplied by a 1-channel map.
Image scaled(const Image& rgb, const Image& map) {
    Image out = rgb;
    for (std::size_t q = 0; q < out.pixel_count(); ++q)
        for (int c = 0; c < 3; ++c) out.data()[3 * q + std::size_t(c)] *= map.data()[q];
    return out;
}

// Structured light for every projector; a projector the camera cannot decode is bad input.
void calibrate_all(const Family::Params& p, Family::Signals& s, std::uint64_t& counter) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < p.setup.projectors.size(); ++i) {
        ProjectorCalibration c = calibrate_projector(p.setup, i, p.calibration, counter);
        if (c.to_canvas.isZero())
            throw_user_error(p.source, fmt::format("/projectors/{}", i),
                             "a projector whose frame the camera sees (on the part of the canvas in its view)",
                             fmt::format("{} decoded camera pixels", c.decoded_pixels),
                             "structured light found too few correspondences");
        s.captures += c.captures;
        s.estimated.push_back(c.to_canvas);
        s.channel_estimated.push_back({c.to_canvas, c.to_canvas, c.to_canvas});
        s.calibration.push_back(std::move(c));
    }
    s.calibration_ms = ms_since(t0);
}

// Colour convergence (Farouk ch. 8): structured light in each colour channel
// alone measures where that channel lands; each channel of the content is
// then pre-warped by its own homography, which inverts its offset.
void generate_convergence(const Family::Content& content, const Family::Params& p, Family::Signals& s,
                          std::uint64_t& counter) {
    for (std::size_t i = 0; i < p.setup.projectors.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            const ProjectorCalibration k = calibrate_projector(p.setup, i, p.calibration, counter, c);
            if (k.to_canvas.isZero())
                throw_user_error(p.source, fmt::format("/projectors/{}", i),
                                 "a projector whose every colour channel the camera decodes",
                                 fmt::format("{} decoded camera pixels in channel {}", k.decoded_pixels, c),
                                 "structured light found too few correspondences");
            s.channel_estimated[i][std::size_t(c)] = k.to_canvas;
            s.captures += k.captures;
        }
    Image codes = content.image;
    for (float& v : codes.values()) v = linear_to_srgb(v);
    s.drives = warp_channels_to_projectors(p.setup, s.channel_estimated, codes);
    s.flat = warp_channels_to_projectors(p.setup, s.channel_estimated,
                                         Image(p.setup.screen.width, p.setup.screen.height, 3, 1.0f));
}

void generate_blending(const Family::Content& content, const Family::Params& p, Family::Signals& s,
                       std::uint64_t& counter) {
    const Setup& setup = p.setup;
    const Measurement m = measure(setup, s.estimated, p.blending.measure_blur, p.blending.repeats, counter);
    s.captures += m.captures;
    s.gamma = m.gamma;
    s.alpha = p.blending.feather ? feather_weights(setup, s.estimated) : full_weights(setup, s.estimated);
    s.attenuation = p.blending.uniformity ? attenuation_map(m, s.alpha, p.blending.smoothness)
                                          : Image(setup.screen.width, setup.screen.height, 1, 1.0f);
    // Projector i emits α_i·A·c of its light: Σ_i α_i W_i A c = L_d c.
    std::vector<Image> content_f, flat_f;
    for (const Image& a : s.alpha) {
        const Image weight = scaled(to_rgb3(a), s.attenuation);
        content_f.push_back(Image(weight));
        for (std::size_t v = 0; v < weight.value_count(); ++v) content_f.back().data()[v] *= content.image.data()[v];
        flat_f.push_back(weight);
    }
    std::vector<Image> in_projectors = fractions_in_projectors(setup, s.estimated, content_f);
    if (p.method == Method::defocus) {
        // The blended light of each projector, pre-filtered against its PSF.
        for (std::size_t i = 0; i < in_projectors.size(); ++i) {
            const double sigma = p.defocus.psf_sigma >= 0 ? p.defocus.psf_sigma : setup.projectors[i].defocus_sigma;
            DefocusResult r = precompensate_defocus(in_projectors[i], sigma, p.defocus);
            s.defocus_iterations.push_back(r.iterations);
            s.defocus_residual_db.push_back(r.residual_psnr_db);
            in_projectors[i] = std::move(r.fractions);
        }
    }
    s.drives = encode_drives(setup, in_projectors, s.gamma);
    s.flat = drives_from_fractions(setup, s.estimated, flat_f, s.gamma);
}

void generate_compensation(const Family::Content& content, const Family::Params& p, Family::Signals& s,
                           std::uint64_t& counter) {
    const Setup& setup = p.setup;
    const Measurement m = measure(setup, s.estimated, p.compensation.measure_blur, p.compensation.repeats, counter);
    s.captures += m.captures;
    s.gamma = m.gamma;
    s.alpha = feather_weights(setup, s.estimated);
    const Compensation c = compensate(content.image, m, s.alpha, p.compensation);
    s.adaptation = c.adaptation;
    s.drives = drives_from_fractions(setup, s.estimated, c.fractions, s.gamma);
    const Image white(setup.screen.width, setup.screen.height, 3, 1.0f);
    s.flat = drives_from_fractions(setup, s.estimated, compensate(white, m, s.alpha, p.compensation, &s.adaptation).fractions,
                                   s.gamma);
}

// A calibration from an MPCDI file, played back as a media server does: the
// content (linear) warped into each projector, times its blend map, encoded
// with the gamma embedded in that map.
void generate_playback(const Family::Content& content, const Family::Params& p, Family::Signals& s) {
    const Setup& setup = p.setup;
    const ImportedCalibration& c = *p.imported;
    const std::size_t n = setup.projectors.size();
    const Image white(setup.screen.width, setup.screen.height, 3, 1.0f);
    std::vector<Image> in_content = fractions_in_projectors(setup, s.estimated, std::vector<Image>(n, content.image));
    std::vector<Image> in_white = fractions_in_projectors(setup, s.estimated, std::vector<Image>(n, white));
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t v = 0; v < in_content[i].value_count(); ++v) {
            in_content[i].data()[v] *= c.alpha[i].data()[v];
            in_white[i].data()[v] *= c.alpha[i].data()[v];
        }
    s.drives = encode_drives(setup, in_content, c.gamma);
    s.flat = encode_drives(setup, in_white, c.gamma);
    s.projector_alpha = c.alpha;
    s.alpha_gamma = c.gamma;
}

// What MPCDI carries of a structured-light calibration: the blend weights
// (α_i · A for blending, 1 over the frame for calibration) in projector pixels,
// and the gamma to embed (measured; 2.2 where nothing was measured).
void export_blend_maps(const Family::Params& p, Family::Signals& s) {
    const Setup& setup = p.setup;
    std::vector<Image> weights;
    if (p.method == Method::blending) {
        for (const Image& a : s.alpha) weights.push_back(s.attenuation.empty() ? to_rgb3(a) : scaled(to_rgb3(a), s.attenuation));
        s.alpha_gamma = s.gamma;
    } else {
        for (const Image& a : full_weights(setup, s.estimated)) weights.push_back(to_rgb3(a));
        s.alpha_gamma.assign(setup.projectors.size(), 2.2);
    }
    s.projector_alpha = fractions_in_projectors(setup, s.estimated, weights);
}

}  // namespace

Family::Params Family::parse(const ConfigNode& root) { return parse_job(root); }
std::string Family::label(const Params& p) { return method_name(p.method); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "projector";
        i.summary = "computational projectors on a simulated projector-camera system: structured-light calibration, "
                    "multi-projector blending, radiometric compensation";
        i.input = "an image (PNG, EXR, ...) of the canvas size (or --fit); default: the built-in scene";
        i.display = "projector setup (JSON, \"type\": \"projector\"); default: the built-in two-projector wall";
        i.default_display = wall_description(0.5);
        i.methods = {{"calibration", "Gray-code structured light: each projector's homography onto the canvas; the "
                                     "content warped, no photometric correction"},
                     {"blending", "calibration + feathered blend weights α_i = d_i / Σ d_j and a Majumder & Stevens "
                                  "luminance attenuation map (default)"},
                     {"compensation", "calibration + radiometric compensation p = clamp(V⁻¹(c − e)) of the surface's "
                                      "reflectance and the ambient, with a clipping-aware global adaptation"},
                     {"convergence", "calibration per colour channel (Gray codes in R, G, B alone) and each channel "
                                     "pre-warped by its own homography: misconverged channels realigned"},
                     {"defocus", "blending, then each drive pre-filtered against the projector's Gaussian defocus "
                                 "PSF: min ‖G x − b‖² with 0 ≤ x ≤ 1 by projected gradient (solvers module)"}};
        return i;
    }();
    return info;
}

void Family::set_method(Params& p, const std::string& method) {
    const Method m = method_from_name(method, "", "-m/--method");
    if (m != p.method) {
        // A method's own parameters reset to their defaults.
        p.blending = BlendParams{};
        p.compensation = CompensationParams{};
        p.defocus = DefocusParams{};
    }
    p.method = m;
}

std::vector<Family::Params> Family::comparison(const Params& p) {
    std::vector<Params> set;
    for (const auto& name : method_names()) {
        Params v = p;
        set_method(v, name);
        if (v.method == p.method) v = p;
        set.push_back(std::move(v));
    }
    return set;
}

void Family::validate(const Params& p) {
    CD_ASSERT(!p.setup.projectors.empty());
    CD_ASSERT(p.setup.camera.white_nits > 0);
}

Family::Content Family::load(const ContentRequest& request, const Params& p) {
    const int w = p.setup.screen.width, h = p.setup.screen.height;
    if (!request.path) return {smooth_scene_image(w, h), "built-in scene (procedural)"};
    ReadOptions read;
    read.encoding = request.options.encoding;
    Image img = to_linear(read_image(*request.path, nullptr, read));
    img = fit_image(img, w, h, request.options.fit, request.path->string(), "the canvas (/screen/width x /screen/height)");
    Content c{to_rgb3(img), request.path->filename().string()};
    for (float& v : c.image.values()) v = std::clamp(v, 0.0f, 1.0f);
    c.image.set_nits_per_unit(std::nullopt);
    return c;
}

Family::Signals Family::generate(const Content& content, const Params& p) {
    CD_ASSERT(content.image.width() == p.setup.screen.width && content.image.height() == p.setup.screen.height);
    Signals s;
    s.method = p.method;
    std::uint64_t counter = 0;
    if (p.imported) {
        s.imported = p.imported->source;
        s.estimated = p.imported->to_canvas;
        for (const Mat3& h : s.estimated) s.channel_estimated.push_back({h, h, h});
        if (p.method == Method::calibration || p.method == Method::blending) {
            const auto t0 = std::chrono::steady_clock::now();
            generate_playback(content, p, s);
            s.photometric_ms = ms_since(t0);
            return s;
        }
    } else {
        calibrate_all(p, s, counter);
    }
    const auto t0 = std::chrono::steady_clock::now();
    switch (p.method) {
        case Method::calibration: {
            // The content's own code values, warped: what a projector shows without photometric correction.
            Image codes = content.image;
            for (float& v : codes.values()) v = linear_to_srgb(v);
            s.drives = warp_to_projectors(p.setup, s.estimated, codes);
            s.flat = warp_to_projectors(p.setup, s.estimated,
                                        Image(p.setup.screen.width, p.setup.screen.height, 3, 1.0f));
            break;
        }
        case Method::blending:
        case Method::defocus: generate_blending(content, p, s, counter); break;
        case Method::compensation: generate_compensation(content, p, s, counter); break;
        case Method::convergence: generate_convergence(content, p, s, counter); break;
    }
    if (p.method == Method::calibration || p.method == Method::blending) export_blend_maps(p, s);
    s.photometric_ms = ms_since(t0);
    return s;
}

Family::Perceived Family::simulate(const Signals& s, const Params& p) {
    Perceived q;
    q.viewer = screen_radiance(p.setup, s.drives);
    q.flat_viewer = screen_radiance(p.setup, s.flat);
    // A capture number far above the calibration's: its own noise.
    q.camera = capture(p.setup.camera, q.viewer, std::uint64_t(1) << 40);
    q.estimated = s.estimated;
    q.channel_estimated = s.channel_estimated;
    q.method = s.method;
    return q;
}

Image true_coverage(const Setup& s) {
    Image cov(s.screen.width, s.screen.height, 1);
    for (const auto& pr : s.projectors) {
        const Image f = footprint(pr.to_canvas, pr.width, pr.height, s.screen.width, s.screen.height);
        for (std::size_t q = 0; q < cov.pixel_count(); ++q) cov.data()[q] += f.data()[q];
    }
    return cov;
}

double adapted_psnr(const Image& viewer, const Image& content, const Image& mask, Image* fitted) {
    // Least squares a·v + b ≈ c over the masked values (all channels).
    double sv = 0, sc = 0, svv = 0, svc = 0, n = 0;
    const int ch = viewer.channels();
    for (std::size_t q = 0; q < viewer.pixel_count(); ++q) {
        if (!(mask.data()[q] > 0)) continue;
        for (int c = 0; c < ch; ++c) {
            const double v = viewer.data()[q * ch + c], t = content.data()[q * ch + c];
            sv += v, sc += t, svv += v * v, svc += v * t, n += 1;
        }
    }
    if (n == 0) return 0;
    const double det = n * svv - sv * sv;
    const double a = det > 0 ? (n * svc - sv * sc) / det : 0, b = (sc - a * sv) / n;
    double se = 0;
    if (fitted) *fitted = content;
    for (std::size_t q = 0; q < viewer.pixel_count(); ++q) {
        if (!(mask.data()[q] > 0)) continue;
        for (int c = 0; c < ch; ++c) {
            const double f = a * viewer.data()[q * ch + c] + b;
            se += (f - content.data()[q * ch + c]) * (f - content.data()[q * ch + c]);
            if (fitted) fitted->data()[q * ch + c] = float(f);
        }
    }
    return se > 0 ? std::min(100.0, 10 * std::log10(n / se)) : 100.0;
}

SeamMeasure seam_pu21(const Image& radiance, const Image& coverage, int radius) {
    const int w = radiance.width(), h = radiance.height();
    const Image pu = pu21_encode(luminance_of(radiance));
    // Integral images of PU21 and counts over the overlap (≥ 2), the single
    // cover (1) and the unlit canvas (0).
    const std::size_t W = std::size_t(w) + 1;
    std::vector<double> so(W * (h + 1)), no(W * (h + 1)), ss(W * (h + 1)), ns(W * (h + 1)), nz(W * (h + 1));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float c = coverage.at(x, y, 0);
            const double v = pu.at(x, y, 0);
            const std::size_t i = (y + 1) * W + x + 1, up = y * W + x + 1, left = (y + 1) * W + x, diag = y * W + x;
            so[i] = so[up] + so[left] - so[diag] + (c >= 2 ? v : 0);
            no[i] = no[up] + no[left] - no[diag] + (c >= 2 ? 1 : 0);
            ss[i] = ss[up] + ss[left] - ss[diag] + (c == 1 ? v : 0);
            ns[i] = ns[up] + ns[left] - ns[diag] + (c == 1 ? 1 : 0);
            nz[i] = nz[up] + nz[left] - nz[diag] + (c < 1 ? 1 : 0);
        }
    auto box = [&](const std::vector<double>& t, int x0, int y0, int x1, int y1) {
        return t[std::size_t(y1) * W + x1] - t[std::size_t(y0) * W + x1] - t[std::size_t(y1) * W + x0] + t[std::size_t(y0) * W + x0];
    };
    SeamMeasure m;
    double sum = 0;
    const double min_count = 0.25 * (2 * radius + 1) * (2 * radius + 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (coverage.at(x, y, 0) < 2) continue;
            // An edge pixel of the overlap: a 4-neighbour is singly covered.
            bool edge = false;
            for (const auto& [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
                const int nx = x + dx, ny = y + dy;
                edge = edge || (nx >= 0 && ny >= 0 && nx < w && ny < h && coverage.at(nx, ny, 0) == 1);
            }
            if (!edge) continue;
            // Only seams between projectors: a window at the canvas border or
            // touching unlit canvas is at the edge of the whole image instead.
            const int x0 = x - radius, y0 = y - radius, x1 = x + radius + 1, y1 = y + radius + 1;
            if (x0 < 0 || y0 < 0 || x1 > w || y1 > h || box(nz, x0, y0, x1, y1) > 0) continue;
            const double co = box(no, x0, y0, x1, y1), cs = box(ns, x0, y0, x1, y1);
            if (co < min_count || cs < min_count) continue;
            const double d = std::abs(box(so, x0, y0, x1, y1) / co - box(ss, x0, y0, x1, y1) / cs);
            if (d > m.max_pu21) m.max_pu21 = d, m.max_x = x, m.max_y = y;
            sum += d;
            ++m.edge_pixels;
        }
    m.mean_pu21 = m.edge_pixels ? sum / double(m.edge_pixels) : 0;
    return m;
}

namespace {

// The 1st to 99th percentile range of PU21 over the covered canvas.
double pu21_range(const Image& radiance, const Image& mask) {
    const Image pu = pu21_encode(luminance_of(radiance));
    std::vector<float> v;
    for (std::size_t q = 0; q < pu.pixel_count(); ++q)
        if (mask.data()[q] > 0) v.push_back(pu.data()[q]);
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return double(v[std::size_t(0.99 * double(v.size() - 1))] - v[std::size_t(0.01 * double(v.size() - 1))]);
}

}  // namespace

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& p, EvalMode mode) {
    const Setup& s = p.setup;
    Metrics m = Json::object();
    double worst = 0, mean = 0;
    for (std::size_t i = 0; i < s.projectors.size(); ++i) {
        const double e = homography_error_px(q.estimated[i], s.projectors[i], s.screen.width, s.screen.height);
        worst = std::max(worst, e);
        mean += e / double(s.projectors.size());
    }
    m["calibration_rms_px"] = worst;
    m["calibration_rms_px_mean"] = mean;
    // Where each channel of a drive pixel lands against where the method put it.
    double misregistration = 0;
    for (std::size_t i = 0; i < s.projectors.size(); ++i)
        for (int c = 0; c < 3; ++c)
            misregistration = std::max(misregistration,
                                       homography_error_px(q.channel_estimated[i][std::size_t(c)], s.projectors[i],
                                                           s.screen.width, s.screen.height, 2,
                                                           s.projectors[i].channel_offset[std::size_t(c)]));
    m["misregistration_px"] = misregistration;
    const Image cov = true_coverage(s);
    Image mask(cov.width(), cov.height(), 1);
    for (std::size_t k = 0; k < cov.pixel_count(); ++k) mask.data()[k] = cov.data()[k] >= 1 ? 1.0f : 0.0f;
    Image fitted;
    m["viewer_psnr_db"] = adapted_psnr(q.viewer, content.image, mask, &fitted);
    const SeamMeasure seam = seam_pu21(q.flat_viewer, cov);
    if (seam.edge_pixels > 0) {
        m["seam_pu21_max"] = seam.max_pu21;
        m["seam_pu21_mean"] = seam.mean_pu21;
        m["seam_max_x"] = seam.max_x;
        m["seam_max_y"] = seam.max_y;
    }
    m["flat_pu21_range"] = pu21_range(q.flat_viewer, mask);
    // The price of uniformity: how bright the flat white field still is.
    const Image lum = luminance_of(q.flat_viewer);
    double sum = 0, n = 0;
    for (std::size_t k = 0; k < lum.pixel_count(); ++k)
        if (mask.data()[k] > 0) sum += lum.data()[k], n += 1;
    m["flat_mean_nits"] = n > 0 ? sum / n : 0.0;
    if (mode == EvalMode::full) m["viewer_ssim"] = ssim(luminance_of(content.image), luminance_of(fitted)).mean;
    return m;
}

namespace {

// An sRGB preview of a radiance image, relative to `white` cd/m².
Image preview(const Image& radiance, double white) {
    Image p(radiance.width(), radiance.height(), 3);
    for (std::size_t i = 0; i < p.value_count(); ++i) p.data()[i] = std::clamp(float(radiance.data()[i] / white), 0.0f, 1.0f);
    return from_linear(p, Encoding::srgb);
}

double max_value(const Image& img) {
    float m = 1e-6f;
    for (float v : img.values()) m = std::max(m, v);
    return m;
}

Json matrix_json(const Mat3& m) {
    Json a = Json::array();
    for (int r = 0; r < 3; ++r) a.push_back({m(r, 0), m(r, 1), m(r, 2)});
    return a;
}

}  // namespace

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    std::vector<Figure> figs;
    std::vector<Figure> drives;
    for (std::size_t i = 0; i < s.drives.size(); ++i) {
        const fs::path f = files.signal(fmt::format("projector_{}.png", i));
        write_png(f, quantize(s.drives[i], p.setup.projectors[i].bits));
        drives.push_back({files.relative(f), fmt::format("signals: drive image of {}", p.setup.projectors[i].name)});
        if (!s.alpha.empty()) write_png(files.signal(fmt::format("blend_{}.png", i)), s.alpha[i], 16);
    }
    if (!s.attenuation.empty()) write_png(files.signal("attenuation.png"), s.attenuation, 16);
    if (!s.projector_alpha.empty()) {
        // VESA MPCDI, 2D-media profile: a folder, and the same files as a .mpcdi archive.
        const MpcdiFiles mpcdi = encode_mpcdi(mpcdi_from_calibration(p.setup, s.estimated, s.projector_alpha, s.alpha_gamma));
        for (const auto& [name, bytes] : mpcdi) write_text_file(files.signal("mpcdi/" + name), bytes);
        write_text_file(files.signal("calibration.mpcdi"), zip_archive(mpcdi));
    }
    write_text_file(files.signal("calibration.json"), details(s, p).dump(2) + "\n");
    if (q) {
        const double white = max_value(q->flat_viewer);
        const fs::path cam = files.perceived("camera.png");
        write_png(cam, q->camera, 8);
        figs.push_back({files.relative(cam), "the camera's view of the content (" + method_name(s.method) + ")"});
        write_exr(files.perceived("viewer.exr"), q->viewer);
        const fs::path viewer = files.perceived("viewer.png");
        write_png(viewer, preview(q->viewer, white), 8);
        figs.push_back({files.relative(viewer), "what the viewer sees (screen radiance, relative to the flat field's peak)"});
        const fs::path flat = files.perceived("flat_field.png");
        write_png(flat, preview(q->flat_viewer, white), 8);
        figs.push_back({files.relative(flat), "a flat white field through the method (seams, falloff, texture)"});
        if (!s.calibration.empty() && !s.calibration[0].pattern_capture.empty()) {
            const fs::path pat = files.perceived("gray_code_capture.png");
            write_png(pat, s.calibration[0].pattern_capture, 8);
            figs.push_back({files.relative(pat), "camera capture of Gray-code column bit 1 (projector 0)"});
        }
    }
    figs.insert(figs.end(), drives.begin(), drives.end());
    return figs;
}

Json Family::details(const Signals& s, const Params& p) {
    Json d = Json::object();
    d["method"] = method_name(s.method);
    Json pr = Json::array();
    for (std::size_t i = 0; i < s.calibration.size(); ++i) {
        const ProjectorCalibration& c = s.calibration[i];
        Json e = {{"name", p.setup.projectors[i].name}, {"estimated_homography", matrix_json(c.to_canvas)},
                  {"decoded_camera_pixels", c.decoded_pixels}, {"points", c.fit.points}, {"inliers", c.fit.inliers},
                  {"fit_rms_px", c.fit.rms_px}, {"captures", c.captures}};
        if (i < s.gamma.size()) e["measured_gamma"] = s.gamma[i];
        pr.push_back(e);
    }
    if (!s.imported.empty()) {
        // No structured light: the geometry came from an MPCDI file.
        for (std::size_t i = 0; i < s.estimated.size(); ++i)
            pr.push_back({{"name", p.setup.projectors[i].name}, {"estimated_homography", matrix_json(s.estimated[i])},
                          {"mpcdi_fit_rms_px", p.imported->fit_rms_px[i]}, {"alpha_gamma", p.imported->gamma[i]}});
        d["imported_mpcdi"] = s.imported;
    }
    d["projectors"] = pr;
    if (!s.projector_alpha.empty()) d["mpcdi_written"] = true;
    d["captures"] = s.captures;
    if (s.method == Method::defocus)
        d["defocus"] = {{"iterations", s.defocus_iterations}, {"residual_psnr_db", s.defocus_residual_db}};
    if (s.method == Method::compensation)
        d["adaptation"] = {{"scale_nits", s.adaptation.scale}, {"offset_nits", s.adaptation.offset},
                           {"clipped_fraction", s.adaptation.clipped}};
    d["timing_ms"] = {{"calibration", s.calibration_ms}, {"photometric", s.photometric_ms},
                      {"total", s.calibration_ms + s.photometric_ms}};
    return d;
}

namespace {

std::string cell(const Metrics& m, const char* key, int digits) {
    return m.contains(key) ? format_number(m[key].get<double>(), digits) : "–";
}

std::string setup_text(const Family::Params& p) {
    const Setup& s = p.setup;
    std::string t = fmt::format("Screen: {}x{} canvas pixels, reflectance {}, ambient [{:.3g}, {:.3g}, {:.3g}] cd/m². ",
                                s.screen.width, s.screen.height, s.screen.reflectance_label, s.screen.ambient_nits[0],
                                s.screen.ambient_nits[1], s.screen.ambient_nits[2]);
    for (const auto& pr : s.projectors)
        t += fmt::format("{}: {}x{}, {:.4g} cd/m² peak, black {:.3g}, gamma {:.3g}, vignetting {:.2g}, defocus σ {:.2g} px. ",
                         pr.name, pr.width, pr.height, pr.peak_nits, pr.black_level, pr.gamma, pr.vignetting,
                         pr.defocus_sigma);
    t += fmt::format("Camera: {}x{}, gamma {:.3g}, white {:.4g} cd/m², noise σ {:.3g}, {} bits.", s.camera.width,
                     s.camera.height, s.camera.gamma, s.camera.white_nits, s.camera.noise, s.camera.bits);
    return t;
}

}  // namespace

void Family::report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section) {
    const MethodRun& own = run_of(summary, method_name(p.method));
    if (section.title() == "projector")
        section.set_title("Projectors: " + own.method + (p.name.empty() ? "" : " on " + p.name) + ", " + content.label);
    section.paragraph(setup_text(p));
    section.paragraph("Every method first calibrates each projector by Gray-code structured light through the "
                      "simulated camera; the errors are against the true homographies, in projector pixels. Viewer "
                      "PSNR: the screen radiance against the content after the best gain and offset (the viewer's "
                      "adaptation); seam: the PU21 step across each overlap edge on a flat white field (1 unit ≈ 1 JND).");
    Table table;
    table.header = {"method", "calibration RMS (px)", "misregistration (px)", "viewer PSNR (dB)", "seam max (PU21)",
                    "flat-field range (PU21)", "flat-field mean (cd/m²)", "captures", "time (ms)"};
    for (const auto& r : summary.runs)
        table.rows.push_back({r.method == method_name(p.method) && summary.comparison ? r.method + " (chosen)" : r.method,
                              cell(r.metrics, "calibration_rms_px", 3), cell(r.metrics, "misregistration_px", 3),
                              cell(r.metrics, "viewer_psnr_db", 4),
                              cell(r.metrics, "seam_pu21_max", 3), cell(r.metrics, "flat_pu21_range", 3),
                              cell(r.metrics, "flat_mean_nits", 4),
                              std::to_string(r.details["captures"].get<int>()),
                              format_number(r.details["timing_ms"]["total"].get<double>(), 4)});
    section.table(std::move(table));
    if (own.details.contains("adaptation")) {
        const Json& a = own.details["adaptation"];
        section.paragraph(fmt::format("Global adaptation: the content shown as {:.4g}·c + {:.4g} cd/m², {:.2f} % of its "
                                      "values outside the reachable range.",
                                      a["scale_nits"].get<double>(), a["offset_nits"].get<double>(),
                                      100 * a["clipped_fraction"].get<double>()));
    }
    if (!summary.comparison) {
        section.figures(own.figures);
    } else {
        // The camera's view and the flat field of each method, side by side.
        std::vector<Figure> cams, flats;
        for (const auto& r : summary.runs) {
            if (r.figures.size() > 2) {
                cams.push_back({r.figures[0].file, "camera: " + r.method});
                flats.push_back({r.figures[2].file, "flat field: " + r.method});
            }
        }
        if (!cams.empty()) section.figures(cams);
        if (!flats.empty()) section.figures(flats);
    }
    Json& data = section.data();
    data["content"] = {{"label", content.label}, {"width", content.image.width()}, {"height", content.image.height()}};
    data["setup"] = to_json(p);
    put_run_data(data, own, summary);
}

Image detail_image(const Image& scene) {
    // Stripes of 6 by 8 pixels over the scene, at a quarter of its level:
    // the detail a projector's defocus takes away first.
    Image out = scene;
    for (int y = 0; y < out.height(); ++y)
        for (int x = 0; x < out.width(); ++x) {
            const float g = float(0.75 + 0.25 * std::sin(6.2831853 * x / 6) * std::sin(6.2831853 * y / 8));
            for (int c = 0; c < 3; ++c) out.at(x, y, c) *= g;
        }
    return out;
}

namespace {

// A full-size description at `k` times its size: the canvas, every
// projector's and the camera's resolution and corners (the offsets and PSFs,
// in projector pixels, stay).
std::string scaled_description(const char* text, double k) {
    Json j = Json::parse(text);
    auto scale_frame = [k](Json& o) {
        for (const char* key : {"width", "height"})
            if (o.contains(key)) o[key] = int(o[key].get<int>() * k);
        if (o.contains("corners"))
            for (auto& c : o["corners"]) c = {c[0].get<double>() * k, c[1].get<double>() * k};
    };
    scale_frame(j["screen"]);
    for (auto& p : j["projectors"]) scale_frame(p);
    scale_frame(j["camera"]);
    return j.dump(2);
}

}  // namespace

std::string wall_description(double k) {
    // Two keystoned projectors side by side with a 100-pixel overlap,
    // different brightness, gamma, colour and vignetting, seen obliquely.
    return scaled_description(R"({
  "type": "projector", "name": "two-projector blended wall", "method": "blending",
  "screen": {"width": 640, "height": 300, "ambient_nits": 1.0},
  "projectors": [
    {"name": "left", "width": 400, "height": 300, "corners": [[-6, -4], [372, 4], [366, 296], [-2, 306]],
     "peak_nits": 180, "gamma": 2.2, "vignetting": 0.25, "black_level": 0.002},
    {"name": "right", "width": 400, "height": 300, "corners": [[266, 2], [646, -6], [644, 304], [272, 298]],
     "peak_nits": 150, "gamma": 2.4, "vignetting": 0.3, "gain": [1.0, 0.95, 0.9], "black_level": 0.003}
  ],
  "camera": {"width": 640, "height": 400, "corners": [[20, 40], [620, 30], [630, 370], [10, 360]], "noise": 0.01}
})", k);
}

std::string poster_description(double k) {
    // One projector onto the built-in textured poster under 3 cd/m² of ambient light.
    return scaled_description(R"({
  "type": "projector", "name": "projection onto a textured poster", "method": "compensation",
  "screen": {"width": 480, "height": 320, "reflectance": "builtin:poster", "ambient_nits": 3.0},
  "projectors": [
    {"name": "projector", "width": 512, "height": 340, "corners": [[-12, -10], [492, -6], [488, 330], [-8, 326]],
     "peak_nits": 250, "gamma": 2.2, "vignetting": 0.2}
  ],
  "camera": {"width": 480, "height": 320, "corners": [[12, 10], [470, 6], [474, 312], [8, 316]], "noise": 0.01}
})", k);
}

std::string misconverged_description(double k) {
    // A three-LCD projector whose red and blue panels sit 2 px off green.
    return scaled_description(R"({
  "type": "projector", "name": "a misconverged three-LCD projector", "method": "convergence",
  "screen": {"width": 480, "height": 300, "ambient_nits": 1.0},
  "projectors": [
    {"name": "3LCD", "width": 480, "height": 300, "corners": [[4, 3], [474, -2], [478, 302], [2, 296]],
     "peak_nits": 200, "channel_offsets": [[2.0, 0.0], [0.0, 0.0], [-1.2, 1.6]]}
  ],
  "camera": {"width": 480, "height": 300, "noise": 0.01}
})", k);
}

std::string defocused_description(double k) {
    // A projector focused in front of the screen: a Gaussian PSF of 1.5 pixels.
    return scaled_description(R"({
  "type": "projector", "name": "a defocused projector", "method": "defocus",
  "screen": {"width": 480, "height": 300, "ambient_nits": 1.0},
  "projectors": [
    {"name": "defocused", "width": 480, "height": 300, "corners": [[-3, -2], [482, -3], [483, 302], [-2, 303]],
     "peak_nits": 200, "defocus_sigma": 1.5}
  ],
  "camera": {"width": 480, "height": 300, "noise": 0.01}
})", k);
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    const double k = quick ? 0.5 : 1.0;
    std::vector<DemoCase> cases;
    const std::pair<const char*, std::string> setups[] = {
        {"wall", wall_description(k)}, {"poster", poster_description(k)}, {"misconverged", misconverged_description(k)},
        {"defocused", defocused_description(k)}};
    for (const auto& [name, text] : setups) {
        const Config cfg = Config::parse(text, std::string("built-in ") + name);
        DemoCase c;
        c.params = parse_job(cfg.root());
        c.title = "Projectors: " + c.params.name + " (every method, the camera's view)";
        c.subdir = std::string("projector/") + name;
        c.content = {smooth_scene_image(c.params.setup.screen.width, c.params.setup.screen.height),
                     "built-in scene (procedural)"};
        if (std::string(name) == "defocused") c.content = {detail_image(c.content.image), "built-in scene with fine stripes"};
        cases.push_back(std::move(c));
    }
    return cases;
}

}  // namespace compdisp::projector
