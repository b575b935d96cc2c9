#include "displays/projector/photometric.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "core/error.h"
#include "core/parallel.h"
#include "perception/filter.h"

namespace compdisp::projector {

namespace {

constexpr double kLuma[3] = {0.2126, 0.7152, 0.0722};

double luma(const float* rgb) { return kLuma[0] * rgb[0] + kLuma[1] * rgb[1] + kLuma[2] * rgb[2]; }

// The mean of `repeats` captures of projector `index` showing `drive`, as
// radiance on the canvas.
Image measured(const Setup& s, std::size_t index, const Image& drive, int repeats, std::uint64_t& counter) {
    Image sum;
    for (int r = 0; r < repeats; ++r) {
        const Image cam = camera_to_radiance(s.camera, capture_projector(s, index, drive, counter));
        Image c = camera_to_canvas(s.camera, cam, s.screen.width, s.screen.height);
        if (sum.empty()) {
            sum = std::move(c);
        } else {
            for (std::size_t i = 0; i < sum.value_count(); ++i) sum.data()[i] += c.data()[i];
        }
    }
    for (float& v : sum.values()) v /= float(repeats);
    return sum;
}

// Gaussian blur of `img` within `mask` (normalised by the blurred mask), so
// that light from outside a footprint does not bleed in; 0 outside.
Image masked_blur(const Image& img, const Image& mask, double sigma) {
    if (sigma <= 0) {
        Image out = img;
        for (std::size_t i = 0; i < out.pixel_count(); ++i)
            for (int c = 0; c < out.channels(); ++c) out.data()[i * out.channels() + c] *= mask.data()[i];
        return out;
    }
    const int radius = std::max(1, int(std::ceil(3 * sigma)));
    const std::vector<float> k = gaussian_kernel(sigma, radius);
    Image weighted = img;
    for (std::size_t i = 0; i < weighted.pixel_count(); ++i)
        for (int c = 0; c < weighted.channels(); ++c) weighted.data()[i * weighted.channels() + c] *= mask.data()[i];
    const Image num = convolve_separable(weighted, k, k), den = convolve_separable(mask, k, k);
    Image out(img.width(), img.height(), img.channels());
    for (std::size_t i = 0; i < out.pixel_count(); ++i)
        for (int c = 0; c < out.channels(); ++c)
            out.data()[i * out.channels() + c] =
                mask.data()[i] > 0 && den.data()[i] > 1e-6f ? num.data()[i * out.channels() + c] / den.data()[i] : 0.0f;
    return out;
}

// 1 where every pixel within `r` (Chebyshev) is inside `mask` and the image.
Image erode(const Image& mask, int r) {
    const int w = mask.width(), h = mask.height();
    Image out(w, h, 1);
    parallel_for(0, h, [&](std::int64_t yy) {
        const int y = int(yy);
        for (int x = 0; x < w; ++x) {
            bool all = x >= r && y >= r && x + r < w && y + r < h;
            for (int dy = -r; all && dy <= r; ++dy)
                for (int dx = -r; all && dx <= r; ++dx) all = mask.at(x + dx, y + dy, 0) > 0;
            out.at(x, y, 0) = all ? 1.0f : 0.0f;
        }
    });
    return out;
}

// Extends the values of `img` where `valid` into the rest of `region`, ring
// by ring (each new pixel the mean of its valid 8-neighbours): the camera's
// view of a frame or canvas edge is blurred, so the band next to it is
// measured from the interior instead.
void fill_from(Image& img, const Image& valid, const Image& region, int rings = 16) {
    const int w = img.width(), h = img.height(), ch = img.channels();
    Image known = valid;
    for (int ring = 0; ring < rings; ++ring) {
        Image next = known;
        bool grew = false;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                if (known.at(x, y, 0) > 0 || !(region.at(x, y, 0) > 0)) continue;
                double sum[4] = {0, 0, 0, 0};
                int n = 0;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const int nx = x + dx, ny = y + dy;
                        if (nx < 0 || ny < 0 || nx >= w || ny >= h || !(known.at(nx, ny, 0) > 0)) continue;
                        for (int c = 0; c < ch; ++c) sum[c] += img.at(nx, ny, c);
                        ++n;
                    }
                if (!n) continue;
                for (int c = 0; c < ch; ++c) img.at(x, y, c) = float(sum[c] / n);
                next.at(x, y, 0) = 1.0f;
                grew = true;
            }
        known = std::move(next);
        if (!grew) break;
    }
}

Image product(const Image& a, const Image& b) {
    Image out = a;
    for (std::size_t k = 0; k < out.value_count(); ++k) out.data()[k] *= b.data()[k];
    return out;
}

Image minus(const Image& a, const Image& b) {
    Image out = a;
    for (std::size_t i = 0; i < out.value_count(); ++i) out.data()[i] -= b.data()[i];
    return out;
}

// γ from the ratios r(g) = Y(g) / Y(1) of grey levels g: least squares of
// log r = γ log g through the origin.
double fit_gamma(const std::vector<double>& levels, const std::vector<double>& ratios) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < levels.size(); ++i) {
        if (!(ratios[i] > 0)) continue;
        num += std::log(ratios[i]) * std::log(levels[i]);
        den += std::log(levels[i]) * std::log(levels[i]);
    }
    return den > 0 && num > 0 ? num / den : 2.2;
}

}  // namespace

Measurement measure(const Setup& s, const std::vector<Mat3>& to_canvas, double blur_sigma, int repeats,
                    std::uint64_t& counter) {
    Measurement m;
    const int cw = s.screen.width, ch = s.screen.height;
    // The camera's view of the canvas: a canvas pixel it cannot see is never measured.
    camera_to_canvas(s.camera, Image(s.camera.width, s.camera.height, 1, 1.0f), cw, ch, &m.seen);
    const ProjectorSpec& p0 = s.projectors[0];
    // Measured values count only 2 pixels away from the canvas border and a
    // frame's edge (the camera blurs both); the band is filled from inside.
    const int margin = 2;
    const Image seen_core = erode(m.seen, margin);
    m.ambient = measured(s, 0, Image(p0.width, p0.height, 3, 0.0f), repeats, counter);
    fill_from(m.ambient, seen_core, m.seen);
    m.captures = repeats;
    for (std::size_t i = 0; i < s.projectors.size(); ++i) {
        const ProjectorSpec& p = s.projectors[i];
        const Image frame = footprint(to_canvas[i], p.width, p.height, cw, ch);
        const Image mask = product(frame, m.seen), core = product(erode(frame, margin), seen_core);
        std::array<Image, 3> v;
        for (int k = 0; k < 3; ++k) {
            Image drive(p.width, p.height, 3, 0.0f);
            for (std::size_t q = 0; q < drive.pixel_count(); ++q) drive.data()[3 * q + std::size_t(k)] = 1.0f;
            v[std::size_t(k)] = masked_blur(minus(measured(s, i, drive, repeats, counter), m.ambient), core, blur_sigma);
            fill_from(v[std::size_t(k)], core, mask);
        }
        // The response from grey levels against white, over the footprint.
        const std::vector<double> levels = {0.25, 0.5, 0.75};
        const Image white = minus(measured(s, i, Image(p.width, p.height, 3, 1.0f), repeats, counter), m.ambient);
        std::vector<double> ratios;
        for (double g : levels) {
            const Image grey = minus(measured(s, i, Image(p.width, p.height, 3, float(g)), repeats, counter), m.ambient);
            double num = 0, den = 0;
            for (std::size_t q = 0; q < grey.pixel_count(); ++q)
                if (core.data()[q] > 0) num += luma(grey.pixel(0, 0) + 3 * q), den += luma(white.pixel(0, 0) + 3 * q);
            ratios.push_back(den > 0 ? num / den : 0);
        }
        m.gamma.push_back(fit_gamma(levels, ratios));
        m.captures += 7 * repeats;
        m.channel.push_back(std::move(v));
        m.footprint.push_back(std::move(mask));
    }
    return m;
}

namespace {

// Distance from x to the boundary of the convex quadrilateral q, 0 outside.
double inside_distance(const std::array<Point2, 4>& q, Point2 x) {
    double orient = 0;
    for (int i = 0; i < 4; ++i) {
        const Point2 a = q[std::size_t(i)], b = q[std::size_t((i + 1) % 4)];
        orient += (b.x - a.x) * (b.y + a.y);
    }
    double d = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 4; ++i) {
        const Point2 a = q[std::size_t(i)], b = q[std::size_t((i + 1) % 4)];
        const double len = std::hypot(b.x - a.x, b.y - a.y);
        // Signed distance to the edge's line, positive inside for either winding.
        double side = ((b.x - a.x) * (x.y - a.y) - (b.y - a.y) * (x.x - a.x)) / len;
        if (orient > 0) side = -side;
        if (side <= 0) return 0;
        d = std::min(d, side);
    }
    return d;
}

std::array<Point2, 4> canvas_quad(const Mat3& h, int w, int hh) {
    std::array<Point2, 4> q = frame_corners(w, hh);
    for (auto& p : q) p = apply(h, p.x, p.y);
    return q;
}

}  // namespace

std::vector<Image> feather_weights(const Setup& s, const std::vector<Mat3>& to_canvas) {
    const int cw = s.screen.width, ch = s.screen.height;
    std::vector<Image> alpha;
    std::vector<std::array<Point2, 4>> quads;
    for (std::size_t i = 0; i < s.projectors.size(); ++i) {
        alpha.emplace_back(cw, ch, 1);
        quads.push_back(canvas_quad(to_canvas[i], s.projectors[i].width, s.projectors[i].height));
    }
    parallel_for(0, ch, [&](std::int64_t y) {
        std::vector<double> d(quads.size());
        for (int x = 0; x < cw; ++x) {
            double sum = 0;
            for (std::size_t i = 0; i < quads.size(); ++i) sum += d[i] = inside_distance(quads[i], {x + 0.5, double(y) + 0.5});
            for (std::size_t i = 0; i < quads.size(); ++i) alpha[i].at(x, int(y), 0) = sum > 0 ? float(d[i] / sum) : 0.0f;
        }
    });
    return alpha;
}

std::vector<Image> full_weights(const Setup& s, const std::vector<Mat3>& to_canvas) {
    std::vector<Image> alpha;
    for (std::size_t i = 0; i < s.projectors.size(); ++i)
        alpha.push_back(footprint(to_canvas[i], s.projectors[i].width, s.projectors[i].height, s.screen.width,
                                  s.screen.height));
    return alpha;
}

Image smooth_envelope(const Image& lum, const Image& mask, double lambda) {
    const int w = lum.width(), h = lum.height();
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> l(std::size_t(w) * std::size_t(h));
    for (std::size_t i = 0; i < l.size(); ++i)
        l[i] = mask.data()[i] > 0 && lum.data()[i] > 0 ? std::log(double(lum.data()[i])) : inf;
    // L_d(x) = min_y L(y)(1+λ)^d(x,y): a chamfer distance transform in log L.
    const double k = std::log1p(lambda), kd = k * std::sqrt(2.0);
    auto relax = [&](int x, int y, int dx, int dy, double cost) {
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= w || ny >= h) return;
        double& v = l[std::size_t(y) * w + x];
        v = std::min(v, l[std::size_t(ny) * w + nx] + cost);
    };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) relax(x, y, -1, 0, k), relax(x, y, 0, -1, k), relax(x, y, -1, -1, kd), relax(x, y, 1, -1, kd);
    for (int y = h - 1; y >= 0; --y)
        for (int x = w - 1; x >= 0; --x) relax(x, y, 1, 0, k), relax(x, y, 0, 1, k), relax(x, y, 1, 1, kd), relax(x, y, -1, 1, kd);
    Image out(w, h, 1);
    for (std::size_t i = 0; i < l.size(); ++i) out.data()[i] = mask.data()[i] > 0 && std::isfinite(l[i]) ? float(std::exp(l[i])) : 0.0f;
    return out;
}

Image attenuation_map(const Measurement& m, const std::vector<Image>& alpha, double lambda, Image* target) {
    const int w = m.ambient.width(), h = m.ambient.height();
    Image total(w, h, 1), mask(w, h, 1);
    for (std::size_t q = 0; q < total.pixel_count(); ++q) {
        double sum = 0;
        for (std::size_t i = 0; i < alpha.size(); ++i) {
            double white = 0;
            for (int k = 0; k < 3; ++k) white += luma(m.channel[i][std::size_t(k)].data() + 3 * q);
            sum += alpha[i].data()[q] * white;
        }
        total.data()[q] = float(sum);
        mask.data()[q] = sum > 0 && m.seen.data()[q] > 0 ? 1.0f : 0.0f;
    }
    const Image env = smooth_envelope(total, mask, lambda);
    Image a(w, h, 1);
    for (std::size_t q = 0; q < a.pixel_count(); ++q)
        a.data()[q] = mask.data()[q] > 0 ? std::min(1.0f, env.data()[q] / total.data()[q]) : 0.0f;
    if (target) *target = env;
    return a;
}

namespace {

// Projector i's image of a canvas image through its estimated homography
// (one per colour channel), each value through `encode`, quantized to the
// projector's bits.
template <class Encode>
Image warp_one(const ProjectorSpec& p, const std::array<Mat3, 3>& to_canvas, const Image& canvas, Encode encode,
               bool quantized = true) {
    Image out(p.width, p.height, 3);
    const float levels = float((1 << p.bits) - 1);
    parallel_for(0, p.height, [&](std::int64_t y) {
        for (int x = 0; x < p.width; ++x)
            for (int k = 0; k < 3; ++k) {
                const Point2 c = apply(to_canvas[std::size_t(k)], x + 0.5, double(y) + 0.5);
                const float v = std::clamp(encode(sample_bilinear(canvas, c.x, c.y, k, 0.0f)), 0.0f, 1.0f);
                out.at(x, int(y), k) = quantized ? std::round(v * levels) / levels : v;
            }
    });
    return out;
}

std::array<Mat3, 3> same_for_all(const Mat3& h) { return {h, h, h}; }

}  // namespace

std::vector<Image> fractions_in_projectors(const Setup& s, const std::vector<Mat3>& to_canvas,
                                           const std::vector<Image>& fractions) {
    std::vector<Image> out;
    const Image everywhere(s.screen.width, s.screen.height, 1, 1.0f);
    for (std::size_t i = 0; i < s.projectors.size(); ++i) {
        // A projector's edge pixels sample the canvas up to half a pixel
        // beyond its frame, where the fraction is 0: extend it by two pixels
        // first, so that bilinear sampling does not darken the edge.
        const ProjectorSpec& p = s.projectors[i];
        Image f = fractions[i];
        fill_from(f, footprint(to_canvas[i], p.width, p.height, s.screen.width, s.screen.height), everywhere, 2);
        out.push_back(warp_one(p, same_for_all(to_canvas[i]), f, [](float v) { return v; }, false));
    }
    return out;
}

std::vector<Image> encode_drives(const Setup& s, const std::vector<Image>& fractions, const std::vector<double>& gamma) {
    std::vector<Image> out;
    for (std::size_t i = 0; i < fractions.size(); ++i) {
        Image d = fractions[i];
        const float inv = float(1.0 / gamma[i]), levels = float((1 << s.projectors[i].bits) - 1);
        for (float& v : d.values()) v = std::round(std::pow(std::clamp(v, 0.0f, 1.0f), inv) * levels) / levels;
        out.push_back(std::move(d));
    }
    return out;
}

std::vector<Image> drives_from_fractions(const Setup& s, const std::vector<Mat3>& to_canvas,
                                         const std::vector<Image>& fractions, const std::vector<double>& gamma) {
    return encode_drives(s, fractions_in_projectors(s, to_canvas, fractions), gamma);
}

std::vector<Image> warp_to_projectors(const Setup& s, const std::vector<Mat3>& to_canvas, const Image& canvas) {
    std::vector<Image> out;
    for (std::size_t i = 0; i < s.projectors.size(); ++i)
        out.push_back(warp_one(s.projectors[i], same_for_all(to_canvas[i]), canvas, [](float v) { return v; }));
    return out;
}

std::vector<Image> warp_channels_to_projectors(const Setup& s, const std::vector<std::array<Mat3, 3>>& to_canvas,
                                               const Image& canvas) {
    std::vector<Image> out;
    for (std::size_t i = 0; i < s.projectors.size(); ++i)
        out.push_back(warp_one(s.projectors[i], to_canvas[i], canvas, [](float v) { return v; }));
    return out;
}

namespace {

// Mean over samples of w·clip² for T = s·c + o against [lower, upper].
struct Samples {
    std::vector<float> c, lo, hi;
};

double clip_cost(const Samples& sm, double s, double o, double weight) {
    double sum = 0;
    for (std::size_t i = 0; i < sm.c.size(); ++i) {
        const double t = s * sm.c[i] + o;
        const double e = t > sm.hi[i] ? t - sm.hi[i] : t < sm.lo[i] ? sm.lo[i] - t : 0.0;
        sum += e * e;
    }
    return weight * sum / double(std::max<std::size_t>(sm.c.size(), 1));
}

// Golden-section minimum of a unimodal f on [a, b].
template <class F>
double golden_min(F f, double a, double b, int iterations) {
    const double r = 0.5 * (std::sqrt(5.0) - 1);
    double x1 = b - r * (b - a), x2 = a + r * (b - a), f1 = f(x1), f2 = f(x2);
    for (int i = 0; i < iterations; ++i) {
        if (f1 < f2) b = x2, x2 = x1, f2 = f1, x1 = b - r * (b - a), f1 = f(x1);
        else a = x1, x1 = x2, f1 = f2, x2 = a + r * (b - a), f2 = f(x2);
    }
    return 0.5 * (a + b);
}

}  // namespace

Adaptation adapt_content(const Image& content, const Image& lower, const Image& upper, const Image& mask,
                         const CompensationParams& p) {
    // Up to 16384 strided pixels (all channels) stand for the image.
    Samples sm;
    std::size_t covered = 0;
    for (std::size_t q = 0; q < mask.pixel_count(); ++q) covered += mask.data()[q] > 0;
    const std::size_t stride = std::max<std::size_t>(1, covered / 16384);
    double white = 0, lo_min = 1e300, hi_max = 0;
    for (std::size_t q = 0, seen = 0; q < mask.pixel_count(); ++q) {
        if (!(mask.data()[q] > 0) || seen++ % stride) continue;
        for (int k = 0; k < 3; ++k) {
            const std::size_t v = 3 * q + std::size_t(k);
            sm.c.push_back(content.data()[v]);
            sm.lo.push_back(lower.data()[v]);
            sm.hi.push_back(upper.data()[v]);
            white += upper.data()[v] - lower.data()[v];
            lo_min = std::min(lo_min, double(lower.data()[v]));
            hi_max = std::max(hi_max, double(upper.data()[v]));
        }
    }
    Adaptation a;
    if (sm.c.empty()) return a;
    white /= double(sm.c.size());
    auto best_offset = [&](double s) {
        return golden_min([&](double o) { return clip_cost(sm, s, o, p.clip_weight); }, lo_min - s, hi_max, 60);
    };
    auto objective = [&](double s) {
        const double floor = p.floor * white;
        return (clip_cost(sm, s, best_offset(s), p.clip_weight) + floor * floor) / (s * s);
    };
    if (!p.global_adaptation) {
        a.scale = white, a.offset = 0;
    } else {
        // A log grid over the scale, then golden section around the best point.
        double best_s = white, best_j = 1e300;
        for (int i = 0; i <= 48; ++i) {
            const double s = white * std::pow(10.0, -1.7 + 1.9 * i / 48.0);
            const double j = objective(s);
            if (j < best_j) best_j = j, best_s = s;
        }
        a.scale = golden_min(objective, best_s / 1.1, best_s * 1.1, 30);
        a.offset = best_offset(a.scale);
    }
    std::size_t clipped = 0;
    for (std::size_t i = 0; i < sm.c.size(); ++i) {
        const double t = a.scale * sm.c[i] + a.offset;
        clipped += t > sm.hi[i] * 1.0001 || t < sm.lo[i] * 0.9999;
    }
    a.clipped = double(clipped) / double(sm.c.size());
    return a;
}

Compensation compensate(const Image& content, const Measurement& m, const std::vector<Image>& alpha,
                        const CompensationParams& p, const Adaptation* fixed) {
    const int w = content.width(), h = content.height();
    const std::size_t n = content.pixel_count();
    // The reachable range per pixel and channel: E .. E + Σ α_i V_i·1.
    Image lower = m.ambient, upper = m.ambient, mask(w, h, 1);
    std::vector<Eigen::Matrix3f> mix(n, Eigen::Matrix3f::Zero());
    for (std::size_t q = 0; q < n; ++q) {
        for (std::size_t i = 0; i < alpha.size(); ++i) {
            const float a = alpha[i].data()[q];
            if (a <= 0) continue;
            for (int k = 0; k < 3; ++k)
                for (int c = 0; c < 3; ++c) mix[q](c, k) += a * m.channel[i][std::size_t(k)].data()[3 * q + std::size_t(c)];
        }
        const Eigen::Vector3f reach = mix[q] * Eigen::Vector3f::Ones();
        for (int c = 0; c < 3; ++c) upper.data()[3 * q + std::size_t(c)] += reach[c];
        mask.data()[q] = m.seen.data()[q] > 0 && reach.minCoeff() > 0 ? 1.0f : 0.0f;
    }
    Compensation out;
    out.adaptation = fixed ? *fixed : adapt_content(content, lower, upper, mask, p);
    Image g(w, h, 3);
    parallel_for(0, std::int64_t(n), [&](std::int64_t qi) {
        const std::size_t q = std::size_t(qi);
        if (!(mask.data()[q] > 0)) return;
        Eigen::Vector3f rhs;
        for (int c = 0; c < 3; ++c)
            rhs[c] = float(out.adaptation.scale * content.data()[3 * q + std::size_t(c)] + out.adaptation.offset) -
                     m.ambient.data()[3 * q + std::size_t(c)];
        // p = clamp(V⁻¹ (c - e)): Bimber's clamp((c - e) / F) with the colour mixing of Grossberg et al.
        const Eigen::Vector3f x = mix[q].partialPivLu().solve(rhs);
        for (int c = 0; c < 3; ++c) g.data()[3 * q + std::size_t(c)] = std::isfinite(x[c]) ? std::clamp(x[c], 0.0f, 1.0f) : 0.0f;
    });
    for (std::size_t i = 0; i < alpha.size(); ++i) {
        Image f(w, h, 3);
        for (std::size_t q = 0; q < n; ++q)
            for (int c = 0; c < 3; ++c) f.data()[3 * q + std::size_t(c)] = alpha[i].data()[q] * g.data()[3 * q + std::size_t(c)];
        out.fractions.push_back(std::move(f));
    }
    return out;
}

}  // namespace compdisp::projector
