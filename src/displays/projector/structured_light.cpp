#include "displays/projector/structured_light.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "core/error.h"
#include "core/parallel.h"

namespace compdisp::projector {

std::string to_string(HomographyFit f) {
    switch (f) {
        case HomographyFit::dlt: return "dlt";
        case HomographyFit::irls: return "irls";
        case HomographyFit::ransac: return "ransac";
    }
    return "?";
}

int gray_bits(int n) {
    int b = 1;
    while ((1 << b) < n) ++b;
    return b;
}

unsigned gray_to_binary(unsigned g) {
    for (unsigned shift = g >> 1; shift; shift >>= 1) g ^= shift;
    return g;
}

Image gray_code_pattern(int width, int height, int bit, bool columns, bool inverse, int channel) {
    const int bits = gray_bits(columns ? width : height);
    Image out(width, height, 3);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const unsigned index = unsigned(columns ? x : y);
            const unsigned gray = index ^ (index >> 1);
            const bool on = ((gray >> (bits - 1 - bit)) & 1u) != inverse;
            for (int c = 0; c < 3; ++c) out.at(x, y, c) = on && (channel < 0 || channel == c) ? 1.0f : 0.0f;
        }
    return out;
}

namespace {

// Camera luminance proxy: the mean of the three code values, or one channel.
float mean_code(const Image& img, std::size_t pixel, int channel = -1) {
    const float* p = img.data() + 3 * pixel;
    return channel >= 0 ? p[channel] : (p[0] + p[1] + p[2]) / 3.0f;
}

}  // namespace

std::vector<int> decode_gray(const std::vector<Image>& patterns, const std::vector<Image>& inverses,
                             const std::vector<std::uint8_t>& mask, int count, double min_contrast, int channel) {
    CD_ASSERT(patterns.size() == inverses.size() && !patterns.empty());
    const std::size_t n = patterns[0].pixel_count();
    std::vector<int> index(n, -1);
    parallel_for(0, std::int64_t(n), [&](std::int64_t i) {
        if (!mask[std::size_t(i)]) return;
        unsigned gray = 0;
        for (std::size_t b = 0; b < patterns.size(); ++b) {
            // Thresholding against the inverse pattern: robust to ambient light,
            // reflectance and the projector's falloff.
            const float d = mean_code(patterns[b], std::size_t(i), channel) - mean_code(inverses[b], std::size_t(i), channel);
            if (std::abs(d) < min_contrast) return;
            gray = (gray << 1) | (d > 0 ? 1u : 0u);
        }
        const unsigned v = gray_to_binary(gray);
        if (v < unsigned(count)) index[std::size_t(i)] = int(v);
    });
    return index;
}

namespace {

// Hartley's normalisation: centroid to the origin, mean distance √2.
Mat3 normalising_transform(const std::vector<Correspondence>& pts, bool camera_side) {
    double mx = 0, my = 0;
    for (const auto& c : pts) {
        const Point2& p = camera_side ? c.camera : c.projector;
        mx += p.x, my += p.y;
    }
    mx /= double(pts.size()), my /= double(pts.size());
    double dist = 0;
    for (const auto& c : pts) {
        const Point2& p = camera_side ? c.camera : c.projector;
        dist += std::hypot(p.x - mx, p.y - my);
    }
    dist /= double(pts.size());
    const double s = dist > 0 ? std::sqrt(2.0) / dist : 1.0;
    Mat3 t;
    t << s, 0, -s * mx, 0, s, -s * my, 0, 0, 1;
    return t;
}

}  // namespace

Mat3 fit_homography_dlt(const std::vector<Correspondence>& points, const std::vector<double>* weights) {
    if (points.size() < 4) return Mat3::Zero();
    const Mat3 ta = normalising_transform(points, true), tb = normalising_transform(points, false);
    // Accumulate AᵀWA (9x9) over the two DLT rows of every point; the solution
    // is its eigenvector of the smallest eigenvalue.
    Eigen::Matrix<double, 9, 9> ata = Eigen::Matrix<double, 9, 9>::Zero();
    for (std::size_t i = 0; i < points.size(); ++i) {
        const Point2 a = apply(ta, points[i].camera.x, points[i].camera.y);
        const Point2 b = apply(tb, points[i].projector.x, points[i].projector.y);
        const double w = weights ? (*weights)[i] : 1.0;
        if (w <= 0) continue;
        Eigen::Matrix<double, 9, 1> r1, r2;
        r1 << -a.x, -a.y, -1, 0, 0, 0, b.x * a.x, b.x * a.y, b.x;
        r2 << 0, 0, 0, -a.x, -a.y, -1, b.y * a.x, b.y * a.y, b.y;
        ata.noalias() += w * (r1 * r1.transpose() + r2 * r2.transpose());
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(ata);
    const Eigen::Matrix<double, 9, 1> h = eig.eigenvectors().col(0);
    Mat3 hn;
    hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
    Mat3 out = tb.inverse() * hn * ta;
    return std::abs(out(2, 2)) > 1e-300 ? Mat3(out / out(2, 2)) : out;
}

double transfer_error(const Mat3& h, const Correspondence& c) {
    const Point2 p = apply(h, c.camera.x, c.camera.y);
    const double d = std::hypot(p.x - c.projector.x, p.y - c.projector.y);
    return std::isfinite(d) ? d : 1e300;
}

namespace {

// RANSAC over minimal four-point samples, scored on a strided subset: the
// homography with the most inliers within `inlier_px`.
Mat3 ransac(const std::vector<Correspondence>& pts, const CalibrationParams& p) {
    std::mt19937 rng(p.seed);
    std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
    const std::size_t stride = std::max<std::size_t>(1, pts.size() / 2000);
    std::size_t best_count = 0;
    Mat3 best = fit_homography_dlt(pts);
    for (int it = 0; it < p.ransac_iterations; ++it) {
        std::array<Point2, 4> a, b;
        for (int k = 0; k < 4; ++k) {
            const Correspondence& c = pts[pick(rng)];
            a[std::size_t(k)] = c.camera, b[std::size_t(k)] = c.projector;
        }
        const Mat3 h = homography_from_corners(a, b);
        if (h.isZero()) continue;  // a degenerate (collinear) sample
        std::size_t count = 0;
        for (std::size_t i = 0; i < pts.size(); i += stride) count += transfer_error(h, pts[i]) <= p.inlier_px;
        if (count > best_count) best_count = count, best = h;
    }
    return best;
}

// Iteratively reweighted DLT with Huber weights on the transfer error: points
// beyond `scale` pixels count as scale / error, gross outliers (> 10 scale) not at all.
Mat3 irls(const std::vector<Correspondence>& pts, Mat3 h, const CalibrationParams& p) {
    std::vector<double> w(pts.size());
    for (int it = 0; it < p.irls_iterations; ++it) {
        for (std::size_t i = 0; i < pts.size(); ++i) {
            const double e = transfer_error(h, pts[i]);
            w[i] = e <= p.inlier_px ? 1.0 : e > 10 * p.inlier_px ? 0.0 : p.inlier_px / e;
        }
        const Mat3 next = fit_homography_dlt(pts, &w);
        if (next.isZero()) break;
        h = next;
    }
    return h;
}

}  // namespace

Mat3 fit_homography(const std::vector<Correspondence>& pts, const CalibrationParams& p, FitReport* report) {
    Mat3 h = Mat3::Zero();
    if (pts.size() >= 4) {
        switch (p.fit) {
            case HomographyFit::dlt: h = fit_homography_dlt(pts); break;
            case HomographyFit::irls: h = irls(pts, fit_homography_dlt(pts), p); break;
            case HomographyFit::ransac: {
                // Refit on RANSAC's inliers, then reweight.
                const Mat3 seed = ransac(pts, p);
                std::vector<double> w(pts.size());
                for (std::size_t i = 0; i < pts.size(); ++i) w[i] = transfer_error(seed, pts[i]) <= p.inlier_px;
                const Mat3 refit = fit_homography_dlt(pts, &w);
                h = irls(pts, refit.isZero() ? seed : refit, p);
                break;
            }
        }
    }
    if (report) {
        report->points = pts.size();
        report->inliers = 0;
        double sum = 0;
        for (const auto& c : pts) {
            const double e = transfer_error(h, c);
            if (e <= p.inlier_px) ++report->inliers, sum += e * e;
        }
        report->rms_px = report->inliers ? std::sqrt(sum / double(report->inliers)) : 0;
    }
    return h;
}

namespace {

// Captures the patterns of one axis and decodes them.
std::vector<int> decode_axis(const Setup& s, std::size_t index, bool columns, const std::vector<std::uint8_t>& mask,
                             const CalibrationParams& p, std::uint64_t& counter, int& captures, Image* keep, int channel) {
    const ProjectorSpec& pr = s.projectors[index];
    const int bits = gray_bits(columns ? pr.width : pr.height);
    std::vector<Image> on, off;
    for (int b = 0; b < bits; ++b) {
        on.push_back(capture_projector(s, index, gray_code_pattern(pr.width, pr.height, b, columns, false, channel), counter));
        off.push_back(capture_projector(s, index, gray_code_pattern(pr.width, pr.height, b, columns, true, channel), counter));
        captures += 2;
        if (keep && b == 1) *keep = on.back();
    }
    return decode_gray(on, off, mask, columns ? pr.width : pr.height, p.min_contrast, channel);
}

}  // namespace

ProjectorCalibration calibrate_projector(const Setup& s, std::size_t index, const CalibrationParams& p,
                                         std::uint64_t& counter, int channel) {
    const ProjectorSpec& pr = s.projectors[index];
    ProjectorCalibration r;
    Image full(pr.width, pr.height, 3, 0.0f);
    for (std::size_t q = 0; q < full.value_count(); ++q) full.data()[q] = channel < 0 || int(q % 3) == channel ? 1.0f : 0.0f;
    const Image white = capture_projector(s, index, full, counter);
    const Image black = capture_projector(s, index, Image(pr.width, pr.height, 3, 0.0f), counter);
    r.captures = 2;
    std::vector<std::uint8_t> mask(white.pixel_count());
    for (std::size_t i = 0; i < mask.size(); ++i)
        mask[i] = mean_code(white, i, channel) - mean_code(black, i, channel) >= p.mask_contrast;
    const std::vector<int> col = decode_axis(s, index, true, mask, p, counter, r.captures, &r.pattern_capture, channel);
    const std::vector<int> row = decode_axis(s, index, false, mask, p, counter, r.captures, nullptr, channel);

    // A decoded index k means the projector coordinate lies in [k, k+1): its centre.
    std::vector<Correspondence> pts;
    const int cw = s.camera.width;
    for (std::size_t i = 0; i < col.size(); ++i)
        if (col[i] >= 0 && row[i] >= 0)
            pts.push_back({{double(i % std::size_t(cw)) + 0.5, double(i / std::size_t(cw)) + 0.5},
                           {col[i] + 0.5, row[i] + 0.5}});
    r.decoded_pixels = pts.size();
    if (int(pts.size()) > p.max_points) {
        std::vector<Correspondence> kept;
        const double stride = double(pts.size()) / p.max_points;
        for (int k = 0; k < p.max_points; ++k) kept.push_back(pts[std::size_t(k * stride)]);
        pts.swap(kept);
    }
    const Mat3 cam_to_proj = fit_homography(pts, p, &r.fit);
    if (pts.size() < 4 || cam_to_proj.isZero() || std::abs(cam_to_proj.determinant()) < 1e-300) return r;
    // projector -> camera -> canvas.
    const Mat3 h = s.camera.from_canvas.inverse() * cam_to_proj.inverse();
    r.to_canvas = h / h(2, 2);
    return r;
}

double homography_error_px(const Mat3& est, const ProjectorSpec& truth, int cw, int ch, int step, Point2 offset) {
    const Mat3 back = truth.to_canvas.inverse();
    double sum = 0;
    std::size_t n = 0;
    for (int y = 0; y < truth.height; y += step)
        for (int x = 0; x < truth.width; x += step) {
            const Point2 t = apply(truth.to_canvas, x + 0.5, y + 0.5);
            if (!(t.x >= 0 && t.y >= 0 && t.x <= cw && t.y <= ch)) continue;
            const Point2 e = apply(est, x + 0.5, y + 0.5);
            const Point2 u = apply(back, e.x, e.y);
            const double dx = u.x - x - 0.5 - offset.x, dy = u.y - y - 0.5 - offset.y;
            const double d2 = dx * dx + dy * dy;
            sum += std::isfinite(d2) ? d2 : 1e12;
            ++n;
        }
    return n ? std::sqrt(sum / double(n)) : 0.0;
}

}  // namespace compdisp::projector
