#include "displays/curved/glsl.h"

#include "render/gl.h"

namespace compdisp::curved {

const std::string& surface_glsl() {
    static const std::string s = R"(
uniform vec3 u_center;        // the surface's centre (world)
uniform vec3 u_eye;           // world
uniform int u_surface;        // 0 sphere, 1 cylinder, 2 torus patch
uniform float u_radius, u_height, u_lat_min, u_lat_max, u_ring, u_tube, u_psi_min, u_psi_max;
uniform bool u_caps, u_inside;
uniform int u_mapping;        // 0 equirectangular, 1 cylindrical, 2 fisheye
uniform float u_fov;
uniform vec2 u_v_extent;
const float PI = 3.14159265358979;

float profile_length() { return u_caps ? 2.0 * u_radius + u_height : u_height; }
float u_of(float th) { return th / (2.0 * PI) + 0.5; }

vec2 params_of(vec3 q) {
    float u = u_of(atan(q.x, q.z));
    if (u_surface == 0) return vec2(u, asin(clamp(q.y / length(q), -1.0, 1.0)) / PI + 0.5);
    if (u_surface == 1) {
        float rho = length(q.xz), hh = 0.5 * u_height;
        if (!u_caps) return vec2(u, (q.y + hh) / u_height);
        float len = u_radius + clamp(q.y, -hh, hh) + hh;
        float dw = abs(rho - u_radius), db = abs(q.y + hh), dt = abs(q.y - hh);
        if (db < dw && db <= dt) len = min(rho, u_radius);
        else if (dt < dw) len = profile_length() - min(rho, u_radius);
        return vec2(u, len / profile_length());
    }
    float psi = atan(q.y, length(q.xz) - u_ring);
    return vec2(u, (psi - u_psi_min) / (u_psi_max - u_psi_min));
}

vec3 local_point(vec2 uv) {
    float th = 2.0 * PI * (uv.x - 0.5);
    if (u_surface == 0) {
        float ph = PI * (uv.y - 0.5);
        return u_radius * vec3(cos(ph) * sin(th), sin(ph), cos(ph) * cos(th));
    }
    if (u_surface == 1) {
        float len = uv.y * profile_length(), hh = 0.5 * u_height, rho = u_radius, y;
        if (!u_caps) y = -hh + len;
        else if (len < u_radius) { rho = len; y = -hh; }
        else if (len <= u_radius + u_height) y = -hh + (len - u_radius);
        else { rho = profile_length() - len; y = hh; }
        return vec3(rho * sin(th), y, rho * cos(th));
    }
    float psi = u_psi_min + uv.y * (u_psi_max - u_psi_min), rho = u_ring + u_tube * cos(psi);
    return vec3(rho * sin(th), u_tube * sin(psi), rho * cos(th));
}

vec3 local_normal(vec2 uv) {
    float th = 2.0 * PI * (uv.x - 0.5);
    if (u_surface == 0) return local_point(uv) / u_radius;
    if (u_surface == 1) {
        float len = uv.y * profile_length();
        if (u_caps && len < u_radius) return vec3(0, -1, 0);
        if (u_caps && len > u_radius + u_height) return vec3(0, 1, 0);
        return vec3(sin(th), 0, cos(th));
    }
    float psi = u_psi_min + uv.y * (u_psi_max - u_psi_min);
    return vec3(cos(psi) * sin(th), sin(psi), cos(psi) * cos(th));
}

float torus_f(vec3 q) {
    float k = dot(q, q) + u_ring * u_ring - u_tube * u_tube;
    return k * k - 4.0 * u_ring * u_ring * dot(q.xz, q.xz);
}

// The first crossing (t > 0) of o + t d with the surface (o relative to the
// centre); inside viewers use the extended surface. q: the local point.
bool surface_hit(vec3 o, vec3 d, out vec3 q) {
    q = vec3(0);
    if (u_surface == 0) {
        float a = dot(d, d), b = dot(d, o), c = dot(o, o) - u_radius * u_radius, disc = b * b - a * c;
        if (disc < 0.0) return false;
        float sq = sqrt(disc);
        for (int k = 0; k < 2; ++k) {
            float t = (-b + (k == 0 ? -sq : sq)) / a;
            if (t <= 0.0) continue;
            vec3 p = o + t * d;
            float lat = asin(clamp(p.y / u_radius, -1.0, 1.0));
            if (u_inside || (lat >= u_lat_min - 1e-6 && lat <= u_lat_max + 1e-6)) { q = p; return true; }
        }
        return false;
    }
    if (u_surface == 1) {
        float best = 1e30, hh = 0.5 * u_height;
        float a = dot(d.xz, d.xz), b = dot(o.xz, d.xz), c = dot(o.xz, o.xz) - u_radius * u_radius, disc = b * b - a * c;
        if (a > 0.0 && disc >= 0.0) {
            float sq = sqrt(disc);
            for (int k = 0; k < 2; ++k) {
                float t = (-b + (k == 0 ? -sq : sq)) / a;
                vec3 p = o + t * d;
                if (t > 0.0 && t < best && ((u_inside && !u_caps) || abs(p.y) <= hh * (1.0 + 1e-6))) { best = t; q = p; }
            }
        }
        if (u_caps && d.y != 0.0)
            for (int k = 0; k < 2; ++k) {
                float y = k == 0 ? -hh : hh, t = (y - o.y) / d.y;
                vec3 p = o + t * d;
                if (t > 0.0 && t < best && length(p.xz) <= u_radius) { best = t; q = vec3(p.x, y, p.z); }
            }
        return best < 1e30;
    }
    // Torus patch: march the implicit quartic inside the bounding sphere, bisect sign changes.
    float rb = (u_ring + u_tube) * 1.0001;
    float a = dot(d, d), b = dot(d, o), c = dot(o, o) - rb * rb, disc = b * b - a * c;
    if (disc < 0.0) return false;
    float sq = sqrt(disc), t0 = max(0.0, (-b - sq) / a), t1 = (-b + sq) / a;
    float step = u_tube / 24.0 / sqrt(a);
    float f0 = torus_f(o + t0 * d);
    for (int i = 0; i < 4096 && t0 < t1; ++i) {
        float tb = min(t1, t0 + step), fb = torus_f(o + tb * d);
        if ((f0 < 0.0) != (fb < 0.0)) {
            float lo = t0, hi = tb, flo = f0;
            for (int j = 0; j < 40; ++j) {
                float mid = 0.5 * (lo + hi), fm = torus_f(o + mid * d);
                if ((fm < 0.0) == (flo < 0.0)) { lo = mid; flo = fm; } else hi = mid;
            }
            vec3 p = o + 0.5 * (lo + hi) * d;
            float v = params_of(p).y;
            if (v >= -1e-5 && v <= 1.0 + 1e-5) { q = p; return true; }
        }
        t0 = tb;
        f0 = fb;
    }
    return false;
}

vec2 to_texture(vec2 uv) {
    if (u_mapping == 0) return vec2(uv.x, (uv.y - u_v_extent.x) / (u_v_extent.y - u_v_extent.x));
    if (u_mapping == 1) {
        if (u_surface != 0) return uv;
        float lo = sin(u_lat_min), hi = sin(u_lat_max);
        return vec2(uv.x, (sin(PI * (uv.y - 0.5)) - lo) / (hi - lo));
    }
    float r = PI * (1.0 - uv.y) / u_fov, th = 2.0 * PI * (uv.x - 0.5);
    return vec2(0.5 + r * sin(th), 0.5 - r * cos(th));
}

bool to_params(vec2 st, out vec2 uv) {
    uv = vec2(0);
    float v;
    if (u_mapping == 0) {
        if (st.y < 0.0 || st.y > 1.0) return false;
        uv = vec2(st.x, u_v_extent.x + st.y * (u_v_extent.y - u_v_extent.x));
        return true;
    }
    if (u_mapping == 1) {
        if (st.y < 0.0 || st.y > 1.0) return false;
        if (u_surface != 0) { uv = st; return true; }
        float lo = sin(u_lat_min), hi = sin(u_lat_max);
        v = asin(clamp(lo + st.y * (hi - lo), -1.0, 1.0)) / PI + 0.5;
        uv = vec2(st.x, v);
        return true;
    }
    vec2 c = st - vec2(0.5);
    float alpha = length(c) * u_fov;
    if (alpha > PI) return false;
    v = 1.0 - alpha / PI;
    if (v < u_v_extent.x - 1e-6 || v > u_v_extent.y + 1e-6) return false;
    uv = vec2(u_of(atan(c.x, -c.y)), v);
    return true;
}

// Base-texture coordinates of what the eye sees in the direction of a world point.
bool world_st(vec3 w, out vec2 st) {
    vec3 q, o = u_eye - u_center, d = w - u_eye;
    st = vec2(0);
    if (!surface_hit(o, d, q)) {
        // A sphere seen from outside: a miss lands on the silhouette (Projector::st).
        if (u_surface != 0 || u_inside) return false;
        vec3 closest = o + max(0.0, dot(-o, d) / dot(d, d)) * d;
        if (dot(closest, closest) <= 0.0) return false;
        q = u_radius * normalize(closest);
    }
    st = to_texture(params_of(q));
    return true;
}

// Whether the eye sees the surface point of a texel (its first crossing is that
// point). The torus patch uses the front-facing test (no per-texel marching).
bool texel_visible(vec2 uv) {
    vec3 p = local_point(uv), o = u_eye - u_center;
    if (u_surface == 2) return dot(local_normal(uv), o - p) > 0.0;
    vec3 q;
    // The displayed surface itself, not the extension.
    if (!surface_hit(o, p - o, q)) return false;
    return length(q - p) <= 1e-4 * (u_radius + u_height + u_ring);
}
)";
    return s;
}

void set_surface_uniforms(const render::ShaderProgram& p, const CurvedDisplay& d, const Vec3& eye) {
    const ParametricSurface& s = *d.surface;
    const Vec3 c = s.center();
    glUniform3f(p.uniform("u_center"), float(c.x()), float(c.y()), float(c.z()));
    glUniform3f(p.uniform("u_eye"), float(eye.x()), float(eye.y()), float(eye.z()));
    glUniform1i(p.uniform("u_surface"), int(s.kind()));
    float radius = 0, height = 0, lat_min = 0, lat_max = 0, ring = 0, tube = 0, psi_min = 0, psi_max = 0;
    bool caps = false;
    if (auto* sp = dynamic_cast<const SphereSurface*>(&s)) {
        radius = float(sp->radius());
        lat_min = float(sp->lat_min());
        lat_max = float(sp->lat_max());
    } else if (auto* cy = dynamic_cast<const CylinderSurface*>(&s)) {
        radius = float(cy->radius());
        height = float(cy->height());
        caps = cy->caps();
    } else if (auto* to = dynamic_cast<const TorusPatchSurface*>(&s)) {
        ring = float(to->ring_radius());
        tube = float(to->tube_radius());
        psi_min = float(to->psi_min());
        psi_max = float(to->psi_max());
    }
    glUniform1f(p.uniform("u_radius"), radius);
    glUniform1f(p.uniform("u_height"), height);
    glUniform1f(p.uniform("u_lat_min"), lat_min);
    glUniform1f(p.uniform("u_lat_max"), lat_max);
    glUniform1f(p.uniform("u_ring"), ring);
    glUniform1f(p.uniform("u_tube"), tube);
    glUniform1f(p.uniform("u_psi_min"), psi_min);
    glUniform1f(p.uniform("u_psi_max"), psi_max);
    glUniform1i(p.uniform("u_caps"), caps);
    glUniform1i(p.uniform("u_inside"), d.side == ViewSide::inside);
    glUniform1i(p.uniform("u_mapping"), int(d.mapping));
    glUniform1f(p.uniform("u_fov"), float(d.fisheye_fov_deg * 3.14159265358979 / 180));
    const Vec2 e = s.v_extent();
    glUniform2f(p.uniform("u_v_extent"), float(e.x()), float(e.y()));
}

}  // namespace compdisp::curved
