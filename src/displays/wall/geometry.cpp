#include "displays/wall/geometry.h"

#include <algorithm>
#include <cmath>

namespace compdisp::wall {

using render::Vec2;
using render::Vec4;

namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 rotate_y(const Vec3& v, double a) {
    return {std::cos(a) * v.x() + std::sin(a) * v.z(), v.y(), -std::sin(a) * v.x() + std::cos(a) * v.z()};
}

Mat4 translation(const Vec3& t) {
    Mat4 m = Mat4::Identity();
    m.block<3, 1>(0, 3) = t;
    return m;
}

PathKey builtin_key(const std::string& name, int f, int frames, const Vec3& lo, const Vec3& hi) {
    const Vec3 c = 0.5 * (lo + hi);
    const double r = std::max(1e-6, 0.5 * (hi - lo).norm());
    // Above and in front of the scene, looking at its centre.
    const Vec3 p0 = c + Vec3(0, 0.35 * r, 1.1 * r);
    PathKey k;
    k.position = p0, k.target = c;
    if (name == "slow_pan" || name == "fast_pan") {
        // The view direction turns about the vertical: 0.25° or 4° per frame.
        const double step = (name == "slow_pan" ? 0.25 : 4.0) * kPi / 180;
        k.target = p0 + rotate_y(c - p0, step * (f - 0.5 * (frames - 1)));
    } else if (name == "zoom_out") {
        k.position = c + (p0 - c) * (0.5 * std::pow(1.25, f));
    } else if (name == "fly_through") {
        const double s = frames > 1 ? double(f) / (frames - 1) : 0.0;
        // Low over the scene along −z, ending with half of it still ahead.
        k.position = Vec3(c.x(), lo.y() + 0.1 * (hi.y() - lo.y()) + 0.02 * r, c.z() + r * (0.6 - 0.8 * s));
        k.target = k.position + Vec3(0, -0.02 * r, -r);
    }
    return k;
}

PathKey interpolate(const std::vector<PathKey>& keys, double t) {
    if (t <= keys.front().t) return keys.front();
    if (t >= keys.back().t) return keys.back();
    std::size_t i = 1;
    while (keys[i].t < t) ++i;
    const PathKey &a = keys[i - 1], &b = keys[i];
    const double s = (t - a.t) / (b.t - a.t);
    PathKey k;
    k.t = t;
    k.position = (1 - s) * a.position + s * b.position;
    k.target = (1 - s) * a.target + s * b.target;
    return k;
}

}  // namespace

std::vector<FrameView> camera_frames(const WallJob& job, const Vec3& lo, const Vec3& hi) {
    std::vector<FrameView> frames;
    for (int f = 0; f < job.path.frames; ++f) {
        const double t = f / job.path.fps;
        const PathKey k = job.path.keys.empty() ? builtin_key(job.path.builtin, f, job.path.frames, lo, hi)
                                                : interpolate(job.path.keys, t);
        Vec3 up(0, 1, 0);
        if (std::abs((k.target - k.position).normalized().dot(up)) > 0.999) up = Vec3(0, 0, -1);
        // The camera sits at the viewer's eye: camera space shifted by the eye is wall space.
        frames.push_back({f, t, translation(job.eye) * render::look_at(k.position, k.target, up)});
    }
    return frames;
}

Mat4 tile_view_projection(const Screen& content, const Vec3& eye, double near_z, double far_z, const Mat4& world_to_wall) {
    return render::off_axis_projection(content, eye, near_z, far_z).view_projection() * world_to_wall;
}

Frustum tile_frustum(const Screen& content, const Vec3& eye, double near_z, double far_z, const Mat4& world_to_wall) {
    const Mat4 m = tile_view_projection(content, eye, near_z, far_z, world_to_wall);
    Frustum f;
    // Gribb & Hartmann: the clip-space half-spaces −w ≤ x, y, z ≤ w as world planes.
    const Vec4 r0 = m.row(0).transpose(), r1 = m.row(1).transpose(), r2 = m.row(2).transpose(), r3 = m.row(3).transpose();
    const Vec4 p[6] = {r3 + r0, r3 - r0, r3 + r1, r3 - r1, r3 + r2, r3 - r2};
    for (int i = 0; i < 6; ++i) {
        const double len = p[i].head<3>().norm();
        f.planes[std::size_t(i)] = {p[i].head<3>() / len, p[i].w() / len};
    }
    // Corners from the wall-space geometry (exact, no inverse of a projection).
    const Mat4 wall_to_world = world_to_wall.inverse();
    auto world = [&](const Vec3& w) { return Vec3((wall_to_world * w.homogeneous()).hnormalized()); };
    const double d = content.eye_distance(eye);
    const Vec3 quad[4] = {content.pa, content.pb, content.pc, content.corner_upper_right()};
    for (int i = 0; i < 4; ++i) {
        f.corners[std::size_t(i)] = world(eye + (quad[i] - eye) * (near_z / d));
        f.corners[std::size_t(i + 4)] = world(eye + (quad[i] - eye) * (far_z / d));
    }
    f.eye = world(eye);
    return f;
}

Vec2 canvas_position(const Screen& canvas, const Vec3& eye, const Vec3& wall_point, double pitch) {
    const Vec3 n = canvas.normal();
    const Vec3 dir = wall_point - eye;
    const double t = n.dot(canvas.pc - eye) / n.dot(dir);
    const Vec3 p = eye + t * dir - canvas.pc;
    return {p.dot(canvas.right()) / pitch, -p.dot(canvas.up()) / pitch};
}

Canvas wall_canvas(const WallJob& job) {
    const Vec3& e = job.eye;
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const Tile& t : job.tiles)
        for (const Vec3& q : {t.screen.pa, t.screen.pb, t.screen.pc, t.screen.corner_upper_right()}) {
            const Vec3 p = e + (q - e) * (e.z() / (e.z() - q.z()));  // onto z = 0 from the eye
            x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
        }
    Canvas c;
    const Tile& first = job.tiles.front();
    c.pitch = first.screen.width() / first.width;
    c.width = std::max(1, int(std::lround((x1 - x0) / c.pitch)));
    c.height = std::max(1, int(std::lround((y1 - y0) / c.pitch)));
    // Anchored at the upper-left corner, so a grid's pixels fall on the canvas's.
    c.screen.pc = Vec3(x0, y1, 0);
    c.screen.pa = Vec3(x0, y1 - c.height * c.pitch, 0);
    c.screen.pb = Vec3(x0 + c.width * c.pitch, y1 - c.height * c.pitch, 0);
    return c;
}

double max_seam_discontinuity_px(const WallJob& job) {
    const Canvas canvas = wall_canvas(job);
    const Bezel& b = job.grid.bezel;
    const double gap = 1.001 * std::max(b.left + b.right, b.top + b.bottom) + 1e-9;
    auto displacement = [&](const Tile& t, double u, double v) {
        return Vec2(canvas_position(canvas.screen, job.eye, t.content.point_at(u, v), canvas.pitch) -
                    canvas_position(canvas.screen, job.eye, t.screen.point_at(u, v), canvas.pitch));
    };
    double worst = 0;
    constexpr int kSamples = 16;
    for (const Tile& a : job.tiles)
        for (int e = 0; e < 4; ++e)
            for (int s = 0; s <= kSamples; ++s) {
                const double w = double(s) / kSamples;
                const double u = e == 0 ? 0.0 : e == 1 ? 1.0 : w, v = e == 2 ? 0.0 : e == 3 ? 1.0 : w;
                const Vec3 x = a.screen.point_at(u, v);
                const Vec2 da = displacement(a, u, v);
                for (const Tile& o : job.tiles) {
                    if (&o == &a) continue;
                    // The nearest point of the other tile's area (its plane, clamped to the rectangle).
                    const Vec3 q = x - o.screen.pc;
                    const double ou = std::clamp(q.dot(o.screen.right()) / o.screen.width(), 0.0, 1.0);
                    const double ov = std::clamp(-q.dot(o.screen.up()) / o.screen.height(), 0.0, 1.0);
                    if ((o.screen.point_at(ou, ov) - x).norm() > gap) continue;
                    worst = std::max(worst, (da - displacement(o, ou, ov)).norm());
                }
            }
    return worst;
}

}  // namespace compdisp::wall
