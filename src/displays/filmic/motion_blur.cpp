#include "displays/filmic/motion_blur.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"
#include "displays/filmic/math.h"

namespace compdisp::filmic {

namespace {

float length(Velocity v) { return std::sqrt(v.x * v.x + v.y * v.y); }
float length2(Velocity v) { return v.x * v.x + v.y * v.y; }

// The paper's helpers. Distances and radii in pixels; a radius never below ½
// pixel (a still pixel covers itself), so the centre's weight 1/|V| stays finite.
float cone(float dist, float radius) { return std::clamp(1.0f - dist / radius, 0.0f, 1.0f); }
float smoothstep(float e0, float e1, float x) {
    const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}
float cylinder(float dist, float radius) { return 1.0f - smoothstep(0.95f * radius, 1.05f * radius, dist); }
// softDepthCompare(z_a, z_b) with distances (positive, larger = farther): 1
// when a is at least as near as b, fading to 0 as a falls behind b by `extent`.
// (The paper writes it for negative camera-space z; the sign flips with it.)
float soft_nearer(float za, float zb, float extent) { return std::clamp(1.0f - (za - zb) / extent, 0.0f, 1.0f); }

constexpr float kMinRadius = 0.5f;

}  // namespace

double exposure_seconds(const MotionParams& m) { return m.shutter_angle_deg / 360.0 / m.fps; }
double shutter_extent(const MotionParams& m, double content_fps) { return content_fps * exposure_seconds(m); }

std::vector<Velocity> half_velocities(const Image& motion, double extent, int max_blur_px) {
    std::vector<Velocity> v(motion.pixel_count());
    const float k = float(max_blur_px), s = float(0.5 * extent);
    const int c = motion.channels();
    for (std::size_t i = 0; i < v.size(); ++i) {
        Velocity q{s * motion.data()[i * c], s * motion.data()[i * c + 1]};
        const float len = length(q);
        if (len > k) q = {q.x * k / len, q.y * k / len};
        v[i] = q;
    }
    return v;
}

std::vector<Velocity> tile_max(const std::vector<Velocity>& v, int width, int height, int tile) {
    const int tx = (width + tile - 1) / tile, ty = (height + tile - 1) / tile;
    std::vector<Velocity> t(std::size_t(tx) * ty);
    parallel_for(0, ty, [&](std::int64_t j) {
        for (int i = 0; i < tx; ++i) {
            Velocity best;
            for (int y = int(j) * tile; y < std::min(height, int(j + 1) * tile); ++y)
                for (int x = i * tile; x < std::min(width, (i + 1) * tile); ++x) {
                    const Velocity& q = v[std::size_t(y) * width + x];
                    if (length2(q) > length2(best)) best = q;
                }
            t[std::size_t(j) * tx + i] = best;
        }
    });
    return t;
}

std::vector<Velocity> neighbor_max(const std::vector<Velocity>& tiles, int tiles_x, int tiles_y) {
    std::vector<Velocity> n(tiles.size());
    for (int j = 0; j < tiles_y; ++j)
        for (int i = 0; i < tiles_x; ++i) {
            Velocity best;
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    const int a = i + di, b = j + dj;
                    if (a < 0 || b < 0 || a >= tiles_x || b >= tiles_y) continue;
                    const Velocity& q = tiles[std::size_t(b) * tiles_x + a];
                    if (length2(q) > length2(best)) best = q;
                }
            n[std::size_t(j) * tiles_x + i] = best;
        }
    return n;
}

Image motion_blur(const Image& rgb, const Image& depth, const Image& motion, double content_fps, const MotionParams& m,
                  MotionBlurStats* stats) {
    const int w = rgb.width(), h = rgb.height(), K = m.max_blur_px, S = m.samples;
    CD_ASSERT(rgb.channels() == 3, "motion blur works on RGB");
    CD_ASSERT(depth.width() == w && depth.height() == h && depth.channels() == 1, "motion blur needs a depth per pixel");
    CD_ASSERT(motion.width() == w && motion.height() == h && motion.channels() >= 2, "motion blur needs motion vectors");
    const double extent = shutter_extent(m, content_fps);
    const std::vector<Velocity> V = half_velocities(motion, extent, K);
    const int tx = (w + K - 1) / K, ty = (h + K - 1) / K;
    const std::vector<Velocity> NM = neighbor_max(tile_max(V, w, h, K), tx, ty);
    if (stats) {
        double mx = 0, sum = 0;
        std::size_t clamped = 0;
        for (std::size_t i = 0; i < V.size(); ++i) {
            const double u = motion.data()[i * motion.channels()], v = motion.data()[i * motion.channels() + 1];
            const double len = extent * std::hypot(u, v);
            mx = std::max(mx, len);
            sum += len;
            clamped += 0.5 * len > K;
        }
        *stats = {mx, sum / double(V.size()), double(clamped) / double(V.size())};
    }
    const float extent_z = float(m.soft_z_m);
    Image out(w, h, 3);
    parallel_for(0, h, [&](std::int64_t yy) {
        const int y = int(yy);
        for (int x = 0; x < w; ++x) {
            const float* cx = rgb.data() + 3 * (std::size_t(y) * w + x);
            float* o = &out.at(x, y, 0);
            const Velocity vn = NM[std::size_t(y / K) * tx + x / K];
            if (length(vn) <= kMinRadius) {  // nothing nearby moves: the pixel as it is
                o[0] = cx[0], o[1] = cx[1], o[2] = cx[2];
                continue;
            }
            const std::size_t ix = std::size_t(y) * w + x;
            const float rx = std::max(length(V[ix]), kMinRadius);
            const float zx = depth.data()[ix];
            float weight = 1.0f / rx;
            float sum[3] = {cx[0] * weight, cx[1] * weight, cx[2] * weight};
            // The per-pixel jitter in [-½, ½]: a fixed hash of (seed, x, y), so the
            // result does not depend on the thread schedule.
            const float j = float(unit_from_hash(mix64((std::uint64_t(m.seed) << 42) ^ (std::uint64_t(y) << 21) ^
                                                       std::uint64_t(x))) -
                                  0.5);
            for (int i = 0; i < S; ++i) {
                if (i == (S - 1) / 2) continue;  // the centre is X itself
                const float t = -1.0f + 2.0f * (float(i) + j + 1.0f) / float(S + 1);
                const int sx = std::clamp(int(std::floor(float(x) + vn.x * t + 0.5f)), 0, w - 1);
                const int sy = std::clamp(int(std::floor(float(y) + vn.y * t + 0.5f)), 0, h - 1);
                const std::size_t iy = std::size_t(sy) * w + sx;
                const float dist = std::hypot(float(sx - x), float(sy - y));
                const float zy = depth.data()[iy];
                const float f = soft_nearer(zy, zx, extent_z);  // Y in front of X
                const float b = soft_nearer(zx, zy, extent_z);  // Y behind X
                const float ry = std::max(length(V[iy]), kMinRadius);
                // Case 1: a blurry Y in front reaches X by its own velocity. Case 2: X
                // blurs over a Y behind it by X's velocity. Case 3: both blurry, together.
                const float a = f * cone(dist, ry) + b * cone(dist, rx) + 2.0f * cylinder(dist, ry) * cylinder(dist, rx);
                const float* cy = rgb.data() + 3 * iy;
                weight += a;
                for (int c = 0; c < 3; ++c) sum[c] += a * cy[c];
            }
            for (int c = 0; c < 3; ++c) o[c] = sum[c] / weight;
        }
    });
    return out;
}

}  // namespace compdisp::filmic
