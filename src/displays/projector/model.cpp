#include "displays/projector/model.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Dense>

#include "core/error.h"
#include "core/parallel.h"
#include "perception/filter.h"

namespace compdisp::projector {

std::array<Point2, 4> frame_corners(int width, int height) {
    return {Point2{0, 0}, Point2{double(width), 0}, Point2{double(width), double(height)}, Point2{0, double(height)}};
}

namespace {

// Twice the signed area of the triangle abc: ~0 when the three are collinear.
double cross(Point2 a, Point2 b, Point2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

bool has_collinear_triple(const std::array<Point2, 4>& p) {
    double scale = 0;
    for (const auto& q : p) scale = std::max({scale, std::abs(q.x), std::abs(q.y)});
    const double eps = 1e-9 * std::max(scale * scale, 1.0);
    for (int skip = 0; skip < 4; ++skip) {
        Point2 t[3];
        for (int i = 0, k = 0; i < 4; ++i)
            if (i != skip) t[k++] = p[i];
        if (std::abs(cross(t[0], t[1], t[2])) <= eps) return true;
    }
    return false;
}

}  // namespace

Mat3 homography_from_corners(const std::array<Point2, 4>& from, const std::array<Point2, 4>& to) {
    if (has_collinear_triple(from) || has_collinear_triple(to)) return Mat3::Zero();
    // Eight equations in the eight unknowns of H with h33 = 1 (exact for four points).
    Eigen::Matrix<double, 8, 8> a;
    Eigen::Matrix<double, 8, 1> b;
    for (int i = 0; i < 4; ++i) {
        const double x = from[i].x, y = from[i].y, u = to[i].x, v = to[i].y;
        a.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y;
        a.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
        b(2 * i) = u;
        b(2 * i + 1) = v;
    }
    const Eigen::Matrix<double, 8, 1> h = a.fullPivLu().solve(b);
    Mat3 m;
    m << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
    return m;
}

float sample_bilinear(const Image& img, double x, double y, int c, float outside) {
    const int w = img.width(), h = img.height();
    if (!(x >= 0 && y >= 0 && x <= w && y <= h)) return outside;
    // Pixel centres at +0.5; within half a pixel of the frame the edge value holds.
    const double fx = std::clamp(x - 0.5, 0.0, double(w - 1)), fy = std::clamp(y - 0.5, 0.0, double(h - 1));
    const int x0 = std::min(int(fx), w - 1), y0 = std::min(int(fy), h - 1);
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    const float ax = float(fx - x0), ay = float(fy - y0);
    const float top = img.at(x0, y0, c) * (1 - ax) + img.at(x1, y0, c) * ax;
    const float bottom = img.at(x0, y1, c) * (1 - ax) + img.at(x1, y1, c) * ax;
    return top * (1 - ay) + bottom * ay;
}

Image emitted_light(const ProjectorSpec& p, const Image& drive) {
    CD_ASSERT(drive.width() == p.width && drive.height() == p.height && drive.channels() == 3);
    Image out(p.width, p.height, 3);
    const float black = float(p.black_level);
    const Eigen::Matrix3f m = p.primaries.cast<float>();
    parallel_for(0, p.height, [&](std::int64_t y) {
        for (int x = 0; x < p.width; ++x) {
            const float* d = drive.pixel(x, int(y));
            Eigen::Vector3f lin;
            for (int c = 0; c < 3; ++c) lin[c] = std::pow(std::clamp(d[c], 0.0f, 1.0f), float(p.gamma));
            const Eigen::Vector3f light = m * lin;
            float* o = out.pixel(x, int(y));
            for (int c = 0; c < 3; ++c) o[c] = black + (1 - black) * light[c];
        }
    });
    if (p.defocus_sigma <= 0) return out;
    const int radius = std::max(1, int(std::ceil(3 * p.defocus_sigma)));
    const std::vector<float> k = gaussian_kernel(p.defocus_sigma, radius);
    return convolve_separable(out, k, k);
}

double relative_brightness(const ProjectorSpec& p, Point2 u) {
    if (!(u.x >= 0 && u.y >= 0 && u.x <= p.width && u.y <= p.height)) return 0;
    // Irradiance falls with the area a projector pixel covers: for a homography
    // the Jacobian's determinant is det(H) / w³, w the homogeneous coordinate.
    const Mat3& h = p.to_canvas;
    const double cx = 0.5 * p.width, cy = 0.5 * p.height;
    const double w = h(2, 0) * u.x + h(2, 1) * u.y + h(2, 2);
    const double wc = h(2, 0) * cx + h(2, 1) * cy + h(2, 2);
    const double area = std::pow(std::abs(w / wc), 3.0);
    const double r2 = ((u.x - cx) * (u.x - cx) + (u.y - cy) * (u.y - cy)) / (cx * cx + cy * cy);
    return area * std::max(0.0, 1.0 - p.vignetting * r2);
}

Image screen_radiance(const Setup& s, const std::vector<Image>& drives) {
    CD_ASSERT(drives.size() == s.projectors.size());
    std::vector<Image> light;
    std::vector<Mat3> to_projector;
    for (std::size_t i = 0; i < drives.size(); ++i) {
        light.push_back(emitted_light(s.projectors[i], drives[i]));
        to_projector.push_back(s.projectors[i].to_canvas.inverse());
    }
    const ScreenSpec& sc = s.screen;
    Image out(sc.width, sc.height, 3);
    out.set_nits_per_unit(1.0f);
    parallel_for(0, sc.height, [&](std::int64_t y) {
        for (int x = 0; x < sc.width; ++x) {
            double sum[3] = {sc.ambient_nits[0], sc.ambient_nits[1], sc.ambient_nits[2]};
            for (std::size_t i = 0; i < light.size(); ++i) {
                const ProjectorSpec& p = s.projectors[i];
                const Point2 u = apply(to_projector[i], x + 0.5, double(y) + 0.5);
                const double gain = p.peak_nits * relative_brightness(p, u);
                if (gain <= 0) continue;
                // Channel c's image is displaced by its misregistration offset.
                for (int c = 0; c < 3; ++c)
                    sum[c] += gain * sample_bilinear(light[i], u.x - p.channel_offset[c].x,
                                                     u.y - p.channel_offset[c].y, c, 0.0f);
            }
            float* o = out.pixel(x, int(y));
            for (int c = 0; c < 3; ++c) o[c] = float(sum[c] * (sc.reflectance ? sc.reflectance->at(x, int(y), c) : 1.0f));
        }
    });
    return out;
}

namespace {

// A standard normal value that depends only on (seed, capture, pixel value
// index): splitmix64 of the three, then Box-Muller.
double hashed_normal(std::uint64_t seed, std::uint64_t capture, std::uint64_t index) {
    auto mix = [](std::uint64_t z) {
        z += 0x9e3779b97f4a7c15ull;
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    };
    const std::uint64_t a = mix(seed ^ mix(capture ^ mix(index)));
    const std::uint64_t b = mix(a);
    const double u1 = (double(a >> 11) + 1.0) * 0x1.0p-53, u2 = double(b >> 11) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace

Image capture(const CameraSpec& c, const Image& radiance, std::uint64_t capture_index) {
    CD_ASSERT(c.white_nits > 0, "camera white not resolved");
    Image out(c.width, c.height, 3);
    const Mat3 to_canvas = c.from_canvas.inverse();
    const int n = std::max(1, c.supersample);
    const double levels = double((1 << c.bits) - 1);
    parallel_for(0, c.height, [&](std::int64_t y) {
        for (int x = 0; x < c.width; ++x) {
            double sum[3] = {0, 0, 0};
            // Box filter over the pixel: n x n samples at sub-pixel centres.
            for (int sy = 0; sy < n; ++sy)
                for (int sx = 0; sx < n; ++sx) {
                    const Point2 q = apply(to_canvas, x + (sx + 0.5) / n, double(y) + (sy + 0.5) / n);
                    for (int ch = 0; ch < 3; ++ch) sum[ch] += sample_bilinear(radiance, q.x, q.y, ch, 0.0f);
                }
            float* o = out.pixel(x, int(y));
            for (int ch = 0; ch < 3; ++ch) {
                const double lin = std::max(0.0, sum[ch] / (n * n) / c.white_nits);
                const std::uint64_t index = (std::uint64_t(y) * c.width + x) * 3 + ch;
                double v = std::pow(lin, 1.0 / c.gamma) + c.noise * hashed_normal(c.seed, capture_index, index);
                v = std::round(std::clamp(v, 0.0, 1.0) * levels) / levels;
                o[ch] = float(v);
            }
        }
    });
    return out;
}

Image capture_projector(const Setup& s, std::size_t index, const Image& drive, std::uint64_t& counter) {
    std::vector<Image> drives;
    for (std::size_t i = 0; i < s.projectors.size(); ++i)
        drives.push_back(i == index ? drive : Image(s.projectors[i].width, s.projectors[i].height, 3, 0.0f));
    return capture(s.camera, screen_radiance(s, drives), counter++);
}

Image camera_to_radiance(const CameraSpec& c, const Image& codes) {
    Image out(codes.width(), codes.height(), codes.channels());
    out.set_nits_per_unit(1.0f);
    for (std::size_t i = 0; i < codes.value_count(); ++i)
        out.data()[i] = float(c.white_nits * std::pow(double(std::max(codes.data()[i], 0.0f)), c.gamma));
    return out;
}

Image camera_to_canvas(const CameraSpec& c, const Image& cam, int cw, int ch, Image* coverage) {
    Image out(cw, ch, cam.channels());
    out.set_nits_per_unit(cam.nits_per_unit());
    if (coverage) *coverage = Image(cw, ch, 1);
    parallel_for(0, ch, [&](std::int64_t y) {
        for (int x = 0; x < cw; ++x) {
            const Point2 q = apply(c.from_canvas, x + 0.5, double(y) + 0.5);
            const bool inside = q.x >= 0 && q.y >= 0 && q.x <= c.width && q.y <= c.height;
            if (coverage) coverage->at(x, int(y), 0) = inside ? 1.0f : 0.0f;
            for (int k = 0; k < cam.channels(); ++k) out.at(x, int(y), k) = sample_bilinear(cam, q.x, q.y, k, 0.0f);
        }
    });
    return out;
}

Image footprint(const Mat3& to_canvas, int pw, int ph, int cw, int ch) {
    Image out(cw, ch, 1);
    const Mat3 inv = to_canvas.inverse();
    parallel_for(0, ch, [&](std::int64_t y) {
        for (int x = 0; x < cw; ++x) {
            const Point2 u = apply(inv, x + 0.5, double(y) + 0.5);
            out.at(x, int(y), 0) = u.x >= 0 && u.y >= 0 && u.x <= pw && u.y <= ph ? 1.0f : 0.0f;
        }
    });
    return out;
}

double auto_camera_white(const Setup& s) {
    std::vector<Image> white;
    for (const auto& p : s.projectors) white.emplace_back(p.width, p.height, 3, 1.0f);
    const Image r = screen_radiance(s, white);
    float peak = 0;
    for (float v : r.values()) peak = std::max(peak, v);
    return 1.2 * std::max(double(peak), 1e-3);
}

}  // namespace compdisp::projector
