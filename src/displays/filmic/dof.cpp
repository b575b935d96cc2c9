#include "displays/filmic/dof.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/parallel.h"
#include "displays/filmic/lens.h"
#include "displays/filmic/math.h"

namespace compdisp::filmic {

namespace {

constexpr int kTile = 16;

// Colour, signed CoC radius and depth of one pixel, packed so a sample is one fetch.
struct Texel {
    float r, g, b, coc, z;
};

std::vector<Texel> pack(const Image& rgb, const Image& coc, const Image& depth) {
    std::vector<Texel> t(rgb.pixel_count());
    parallel_for_chunks(0, std::int64_t(t.size()), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) {
            const float* c = rgb.data() + 3 * i;
            t[std::size_t(i)] = {c[0], c[1], c[2], coc.data()[i], depth.data()[i]};
        }
    });
    return t;
}

// The CoC capped at max_coc_px (keeps the sign: near / far).
Image capped_coc(const Image& depth, const CameraParams& cam, double max_coc_px) {
    Image coc = coc_map(depth, cam);
    const float cap = float(max_coc_px);
    for (float& v : coc.values()) v = std::clamp(v, -cap, cap);
    return coc;
}

// Sums of the near and far fields at one pixel.
struct Fields {
    float near[3] = {0, 0, 0}, far[3] = {0, 0, 0};
    float near_w = 0, far_w = 0;
};

void add(float* acc, float& acc_w, const Texel& t, float w) {
    acc[0] += w * t.r;
    acc[1] += w * t.g;
    acc[2] += w * t.b;
    acc_w += w;
}

}  // namespace

std::vector<float> dilated_tile_max(const Image& coc, int tile, float reach) {
    const int tw = (coc.width() + tile - 1) / tile, th = (coc.height() + tile - 1) / tile;
    std::vector<float> max(std::size_t(tw) * th, 0.0f), out(max.size(), 0.0f);
    for (int y = 0; y < coc.height(); ++y)
        for (int x = 0; x < coc.width(); ++x) {
            float& m = max[std::size_t(y / tile) * tw + std::size_t(x / tile)];
            m = std::max(m, std::fabs(coc.at(x, y, 0)));
        }
    // A CoC of radius r reaches r pixels: tiles within ceil(reach / tile) tiles can reach this one.
    const int k = int(std::ceil(reach / float(tile)));
    for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
            float m = 0;
            for (int y = std::max(0, ty - k); y <= std::min(th - 1, ty + k); ++y)
                for (int x = std::max(0, tx - k); x <= std::min(tw - 1, tx + k); ++x)
                    m = std::max(m, max[std::size_t(y) * tw + std::size_t(x)]);
            out[std::size_t(ty) * tw + std::size_t(tx)] = m;
        }
    return out;
}

Image dof_gather(const Image& rgb, const Image& depth, const CameraParams& cam, const DofParams& dof) {
    const int w = rgb.width(), h = rgb.height();
    const Image coc = capped_coc(depth, cam, dof.max_coc_px);
    const std::vector<Texel> tex = pack(rgb, coc, depth);
    const std::vector<float> tile_r = dilated_tile_max(coc, kTile, float(dof.max_coc_px));
    const int tw = (w + kTile - 1) / kTile;
    // A far point's bokeh is the aperture upright, a near point's the aperture turned by
    // 180° (its rays cross before the focal plane). For an odd blade count the two differ,
    // so the pattern then covers the circumscribed disk and each texel is tested against
    // the polygon of its own field.
    const int pattern_blades = dof.blades % 2 ? 0 : dof.blades;
    const auto samples = aperture_samples(dof.samples, pattern_blades, dof.blade_rotation_deg);
    const float pattern_area = float(aperture_area(pattern_blades)), poly = float(aperture_area(dof.blades));
    const float share = 1.0f / (1.0f - samples[0].area);  // the shares of the samples after the centre sum to 1
    // The polygon's radius in each sample's direction: for the near field (p − q = −o, turned
    // polygon: the direction of o) and for the far field (upright polygon: the direction of −o).
    const double rot = dof.blade_rotation_deg * std::numbers::pi / 180.0;
    std::vector<float> stretch_near(samples.size(), 1.0f), stretch_far(samples.size(), 1.0f);
    for (std::size_t k = 1; k < samples.size(); ++k) {
        const double phi = std::atan2(samples[k].y, samples[k].x);
        stretch_near[k] = float(aperture_boundary(phi, dof.blades, rot));
        stretch_far[k] = float(aperture_boundary(phi + std::numbers::pi, dof.blades, rot));
    }
    Image out(w, h, 3);
    parallel_for(0, h, [&](std::int64_t yy) {
        const int y = int(yy);
        for (int x = 0; x < w; ++x) {
            const Texel& centre = tex[std::size_t(y) * w + std::size_t(x)];
            const float rp = std::fabs(centre.coc);
            const float tile = tile_r[std::size_t(y / kTile) * tw + std::size_t(x / kTile)];
            if (tile < 0.5f) {  // nothing within reach blurs past its own pixel: the gather would return p
                float* o = out.pixel(x, y);
                o[0] = centre.r;
                o[1] = centre.g;
                o[2] = centre.b;
                continue;
            }
            // R: the largest blur that can reach this pixel; at least one pixel so the pattern has extent.
            // Half a pixel more: a bokeh of radius r covers the pixels whose centres are within r + ½.
            const float R = std::max(tile + 0.5f, 1.0f);
            // Each sample stands for an area of the pattern (pixels²): the centre for its own
            // pixel, the others for equal shares of the rest of the pattern of radius R.
            const float rest = std::max(pattern_area * R * R - 1.0f, 0.0f);
            Fields f;
            for (std::size_t k = 0; k < samples.size(); ++k) {
                const ApertureSample& s = samples[k];
                const float sx = s.x * R, sy = s.y * R;
                const float area = k == 0 ? 1.0f : s.area * share * rest;
                // Bilinear footprint: the four texels around the point, each tested and weighted on its own,
                // so the kernel is smooth for small CoCs yet a depth edge is never averaged across.
                const float fx = float(x) + sx, fy = float(y) + sy;
                const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
                const float tx = fx - float(x0), ty = fy - float(y0);
                for (int t = 0; t < 4; ++t) {
                    const int dx = t & 1, dy = t >> 1;
                    const float bw = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty);
                    if (bw <= 0) continue;
                    const int qx = x0 + dx, qy = y0 + dy;
                    const Texel& q = tex[std::size_t(std::clamp(qy, 0, h - 1)) * w + std::size_t(std::clamp(qx, 0, w - 1))];
                    const float rq = std::fabs(q.coc);
                    // Reach of q's bokeh towards p; behind p it is occluded beyond p's own blur.
                    const float reach = q.z > centre.z ? std::min(rq, rp) : rq;
                    const float ex = float(qx - x), ey = float(qy - y);
                    // The gauge of p in q's bokeh: distance over the polygon's radius in that direction.
                    const float stretch = q.coc < 0 ? stretch_near[k] : stretch_far[k];
                    if (std::sqrt(ex * ex + ey * ey) / stretch > reach + 0.5f) continue;  // rejected: q's blur misses p
                    // q's energy over its bokeh's area, r + ½ as accepted (at least one pixel: in focus, the pixel itself).
                    const float wgt = bw * area / std::max(poly * (rq + 0.5f) * (rq + 0.5f), 1.0f);
                    if (q.coc < 0) add(f.near, f.near_w, q, wgt);
                    else add(f.far, f.far_w, q, wgt);
                }
            }
            const float alpha = std::min(f.near_w, 1.0f);
            float* o = out.pixel(x, y);
            for (int c = 0; c < 3; ++c) {
                const float near = f.near_w > 0 ? f.near[c] / f.near_w : 0.0f;
                const float far = f.far_w > 0 ? f.far[c] / f.far_w : near;
                o[c] = alpha * near + (1 - alpha) * far;
            }
        }
    });
    return out;
}

namespace {

// One pass of the naive blur along x (dx = 1) or y: each destination pixel a
// Gaussian of its own σ = |CoC| / 2 over whole pixels, each pixel weighted by
// the Gaussian's integral over it (erf_as), normalised, clamped at the edges.
Image gaussian_pass(const Image& src, const Image& coc, bool along_x) {
    const int w = src.width(), h = src.height();
    Image out(w, h, 3);
    parallel_for(0, h, [&](std::int64_t yy) {
        const int y = int(yy);
        std::vector<float> wt;
        for (int x = 0; x < w; ++x) {
            const double sigma = 0.5 * std::fabs(coc.at(x, y, 0));
            float* o = out.pixel(x, y);
            if (sigma < 0.25) {  // narrower than a pixel: the pixel itself
                for (int c = 0; c < 3; ++c) o[c] = src.at(x, y, c);
                continue;
            }
            const int n = int(std::ceil(3.0 * sigma));
            wt.resize(std::size_t(2 * n + 1));
            double sum = 0;
            for (int i = -n; i <= n; ++i) sum += wt[std::size_t(i + n)] = float(gaussian_integral(i - 0.5, i + 0.5, sigma));
            float acc[3] = {0, 0, 0};
            for (int i = -n; i <= n; ++i) {
                const int qx = along_x ? std::clamp(x + i, 0, w - 1) : x, qy = along_x ? y : std::clamp(y + i, 0, h - 1);
                const float* q = src.pixel(qx, qy);
                const float wi = float(wt[std::size_t(i + n)] / sum);
                for (int c = 0; c < 3; ++c) acc[c] += wi * q[c];
            }
            for (int c = 0; c < 3; ++c) o[c] = acc[c];
        }
    });
    return out;
}

}  // namespace

Image dof_gaussian(const Image& rgb, const Image& depth, const CameraParams& cam, const DofParams& dof) {
    const Image coc = capped_coc(depth, cam, dof.max_coc_px);
    // Separable, every tap a whole pixel: the blur a naive engine pass does, without aliasing.
    return gaussian_pass(gaussian_pass(rgb, coc, true), coc, false);
}

Image depth_of_field(const Image& rgb, const Image& depth, const CameraParams& cam, const DofParams& dof,
                     DofStats* stats) {
    if (stats) {
        const Image coc = coc_map(depth, cam);
        double sum = 0, mx = 0;
        std::size_t capped = 0;
        for (float v : coc.values()) {
            const double a = std::fabs(v);
            sum += a;
            mx = std::max(mx, a);
            capped += a > dof.max_coc_px;
        }
        const double n = double(std::max<std::size_t>(coc.pixel_count(), 1));
        *stats = {mx, sum / n, double(capped) / n};
    }
    switch (dof.method) {
        case DofMethod::gather: return dof_gather(rgb, depth, cam, dof);
        case DofMethod::gaussian: return dof_gaussian(rgb, depth, cam, dof);
        case DofMethod::pinhole: break;
    }
    return rgb;
}

}  // namespace compdisp::filmic
