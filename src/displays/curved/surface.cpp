#include "displays/curved/surface.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace compdisp::curved {

namespace {
constexpr double kPi = std::numbers::pi;
double theta_of(double u) { return 2 * kPi * (u - 0.5); }
double u_of(double theta) { return theta / (2 * kPi) + 0.5; }
double deg(double d) { return d * kPi / 180; }
void sort_hits(std::vector<SurfaceHit>& hits) {
    std::sort(hits.begin(), hits.end(), [](const SurfaceHit& a, const SurfaceHit& b) { return a.t < b.t; });
}
}  // namespace

std::string surface_name(SurfaceKind k) {
    switch (k) {
        case SurfaceKind::sphere: return "sphere";
        case SurfaceKind::cylinder: return "cylinder";
        case SurfaceKind::torus: return "torus_patch";
    }
    return "?";
}
std::string mapping_name(MappingKind k) {
    switch (k) {
        case MappingKind::equirectangular: return "equirectangular";
        case MappingKind::cylindrical: return "cylindrical";
        case MappingKind::fisheye: return "fisheye";
    }
    return "?";
}

std::optional<SurfaceHit> ParametricSurface::first_hit(const Vec3& o, const Vec3& d, bool extended, double t_min) const {
    auto hits = intersect_all(o, d, extended, t_min);
    if (hits.empty()) return std::nullopt;
    return hits.front();
}

// ---- sphere ----

SphereSurface::SphereSurface(const Vec3& c, double radius, double lat_min_deg, double lat_max_deg)
    : radius_(radius), lat_min_(deg(lat_min_deg)), lat_max_(deg(lat_max_deg)) {
    center_ = c;
    CD_ASSERT(radius > 0 && lat_min_ < lat_max_, "degenerate sphere");
}

Vec3 SphereSurface::point(const Vec2& uv) const { return center_ + radius_ * normal(uv); }
Vec3 SphereSurface::normal(const Vec2& uv) const {
    const double th = theta_of(uv.x()), ph = kPi * (uv.y() - 0.5);
    return {std::cos(ph) * std::sin(th), std::sin(ph), std::cos(ph) * std::cos(th)};
}
Vec2 SphereSurface::params(const Vec3& p) const {
    const Vec3 q = (p - center_).normalized();
    return {u_of(std::atan2(q.x(), q.z())), std::asin(std::clamp(q.y(), -1.0, 1.0)) / kPi + 0.5};
}
std::vector<SurfaceHit> SphereSurface::intersect_all(const Vec3& o, const Vec3& d, bool extended, double t_min) const {
    // |o + t d - C|^2 = R^2: t = (-b -+ sqrt(b^2 - a c)) / a.
    const Vec3 oc = o - center_;
    const double a = d.squaredNorm(), b = d.dot(oc), c = oc.squaredNorm() - radius_ * radius_;
    const double disc = b * b - a * c;
    std::vector<SurfaceHit> hits;
    if (disc < 0 || a <= 0) return hits;
    const double sq = std::sqrt(disc);
    for (double t : {(-b - sq) / a, (-b + sq) / a}) {
        if (!(t > t_min)) continue;
        SurfaceHit h;
        h.t = t;
        h.point = o + t * d;
        h.normal = (h.point - center_) / radius_;
        h.uv = params(h.point);
        const double lat = kPi * (h.uv.y() - 0.5);
        if (!extended && (lat < lat_min_ - 1e-12 || lat > lat_max_ + 1e-12)) continue;
        hits.push_back(h);
    }
    return hits;
}
Vec2 SphereSurface::v_extent() const { return {lat_min_ / kPi + 0.5, lat_max_ / kPi + 0.5}; }
std::optional<double> SphereSurface::axial_fraction(double v) const {
    const double lo = std::sin(lat_min_), hi = std::sin(lat_max_);
    return (std::sin(kPi * (v - 0.5)) - lo) / (hi - lo);
}
std::optional<double> SphereSurface::v_of_axial_fraction(double a) const {
    const double lo = std::sin(lat_min_), hi = std::sin(lat_max_);
    const double s = lo + a * (hi - lo);
    if (s < -1 - 1e-12 || s > 1 + 1e-12) return std::nullopt;
    return std::asin(std::clamp(s, -1.0, 1.0)) / kPi + 0.5;
}
std::optional<double> SphereSurface::polar_angle(double v) const { return kPi * (1 - v); }
std::optional<double> SphereSurface::v_of_polar_angle(double alpha) const {
    if (alpha < 0 || alpha > kPi) return std::nullopt;
    return 1 - alpha / kPi;
}
std::vector<Vec3> SphereSurface::singular_points(MappingKind m) const {
    const Vec3 up(0, radius_, 0);
    if (m == MappingKind::fisheye) return {center_ - up};  // the antipode of the zenith
    return {center_ + up, center_ - up};
}
std::vector<MappingKind> SphereSurface::supported_mappings() const {
    return {MappingKind::equirectangular, MappingKind::cylindrical, MappingKind::fisheye};
}

// ---- cylinder ----

CylinderSurface::CylinderSurface(const Vec3& c, double radius, double height, bool caps)
    : radius_(radius), height_(height), caps_(caps) {
    center_ = c;
    CD_ASSERT(radius > 0 && height > 0, "degenerate cylinder");
}

Vec3 CylinderSurface::point(const Vec2& uv) const {
    const double th = theta_of(uv.x());
    const double len = uv.y() * profile_length(), half = height_ / 2;
    double rho = radius_, y = 0;
    if (!caps_) y = -half + len;
    else if (len < radius_) rho = len, y = -half;
    else if (len <= radius_ + height_) y = -half + (len - radius_);
    else rho = profile_length() - len, y = half;
    return center_ + Vec3(rho * std::sin(th), y, rho * std::cos(th));
}
Vec3 CylinderSurface::normal(const Vec2& uv) const {
    const double len = uv.y() * profile_length();
    if (caps_ && len < radius_) return {0, -1, 0};
    if (caps_ && len > radius_ + height_) return {0, 1, 0};
    const double th = theta_of(uv.x());
    return {std::sin(th), 0, std::cos(th)};
}
Vec2 CylinderSurface::params(const Vec3& p) const {
    const Vec3 q = p - center_;
    const double rho = std::hypot(q.x(), q.z()), half = height_ / 2;
    const double u = u_of(std::atan2(q.x(), q.z()));
    // Without caps the height is not clamped: a point of the infinite wall beyond
    // the rim maps outside [0, 1] (off the base texture), as the projection needs.
    double len = caps_ ? radius_ + std::clamp(q.y(), -half, half) + half : q.y() + half;
    if (caps_) {
        const double d_wall = std::abs(rho - radius_), d_bottom = std::abs(q.y() + half), d_top = std::abs(q.y() - half);
        if (d_bottom < d_wall && d_bottom <= d_top) len = std::min(rho, radius_);
        else if (d_top < d_wall) len = profile_length() - std::min(rho, radius_);
    }
    return {u, len / profile_length()};
}
std::vector<SurfaceHit> CylinderSurface::intersect_all(const Vec3& o, const Vec3& d, bool extended, double t_min) const {
    const Vec3 oc = o - center_;
    const double half = height_ / 2;
    std::vector<SurfaceHit> hits;
    // Wall: (ox + t dx)^2 + (oz + t dz)^2 = R^2.
    const double a = d.x() * d.x() + d.z() * d.z(), b = oc.x() * d.x() + oc.z() * d.z(),
                 c = oc.x() * oc.x() + oc.z() * oc.z() - radius_ * radius_;
    const double disc = b * b - a * c;
    if (a > 0 && disc >= 0) {
        const double sq = std::sqrt(disc);
        for (double t : {(-b - sq) / a, (-b + sq) / a}) {
            if (!(t > t_min)) continue;
            const Vec3 q = oc + t * d;
            if (!(extended && !caps_) && std::abs(q.y()) > half + 1e-12) continue;
            SurfaceHit h;
            h.t = t;
            h.point = center_ + q;
            h.uv = params(h.point);
            h.normal = Vec3(q.x(), 0, q.z()) / radius_;
            hits.push_back(h);
        }
    }
    if (caps_ && d.y() != 0)
        for (double y : {-half, half}) {
            const double t = (y - oc.y()) / d.y();
            if (!(t > t_min)) continue;
            const Vec3 q = oc + t * d;
            if (std::hypot(q.x(), q.z()) > radius_) continue;
            SurfaceHit h;
            h.t = t;
            h.point = center_ + q;
            h.uv = params(h.point);
            h.normal = Vec3(0, y > 0 ? 1 : -1, 0);
            hits.push_back(h);
        }
    sort_hits(hits);
    return hits;
}
double CylinderSurface::side(const Vec3& p) const {
    const Vec3 q = p - center_;
    const double dr = std::hypot(q.x(), q.z()) - radius_, dy = std::abs(q.y()) - height_ / 2;
    if (dr < 0 && dy < 0) return std::max(dr, dy);
    return std::hypot(std::max(dr, 0.0), std::max(dy, 0.0));
}
std::vector<Vec3> CylinderSurface::singular_points(MappingKind) const {
    if (!caps_) return {};
    return {center_ + Vec3(0, height_ / 2, 0), center_ - Vec3(0, height_ / 2, 0)};
}

// ---- torus patch ----

TorusPatchSurface::TorusPatchSurface(const Vec3& c, double ring, double tube, double psi_min_deg, double psi_max_deg)
    : ring_(ring), tube_(tube), psi_min_(deg(psi_min_deg)), psi_max_(deg(psi_max_deg)) {
    center_ = c;
    CD_ASSERT(tube > 0 && ring > tube && psi_min_ < psi_max_, "degenerate torus patch");
}

Vec3 TorusPatchSurface::point(const Vec2& uv) const {
    const double th = theta_of(uv.x()), psi = psi_min_ + uv.y() * (psi_max_ - psi_min_);
    const double rho = ring_ + tube_ * std::cos(psi);
    return center_ + Vec3(rho * std::sin(th), tube_ * std::sin(psi), rho * std::cos(th));
}
Vec3 TorusPatchSurface::normal(const Vec2& uv) const {
    const double th = theta_of(uv.x()), psi = psi_min_ + uv.y() * (psi_max_ - psi_min_);
    return {std::cos(psi) * std::sin(th), std::sin(psi), std::cos(psi) * std::cos(th)};
}
Vec2 TorusPatchSurface::params(const Vec3& p) const {
    const Vec3 q = p - center_;
    const double psi = std::atan2(q.y(), std::hypot(q.x(), q.z()) - ring_);
    return {u_of(std::atan2(q.x(), q.z())), (psi - psi_min_) / (psi_max_ - psi_min_)};
}
double TorusPatchSurface::implicit(const Vec3& p) const {
    const Vec3 q = p - center_;
    const double k = q.squaredNorm() + ring_ * ring_ - tube_ * tube_;
    return k * k - 4 * ring_ * ring_ * (q.x() * q.x() + q.z() * q.z());
}
std::vector<SurfaceHit> TorusPatchSurface::intersect_all(const Vec3& o, const Vec3& d, bool extended, double t_min) const {
    std::vector<SurfaceHit> hits;
    // The ray's span inside the bounding sphere, then march on the implicit
    // quartic in steps of a 24th of the tube radius and bisect each sign change.
    const Vec3 oc = o - center_;
    const double rb = ring_ + tube_ * 1.0001;
    const double a = d.squaredNorm(), b = d.dot(oc), c = oc.squaredNorm() - rb * rb, disc = b * b - a * c;
    if (disc < 0 || a <= 0) return hits;
    const double sq = std::sqrt(disc);
    double t0 = std::max(t_min, (-b - sq) / a);
    const double t1 = (-b + sq) / a;
    if (t1 <= t0) return hits;
    const double step = tube_ / 24 / std::sqrt(a);
    double f0 = implicit(o + t0 * d);
    for (double ta = t0; ta < t1;) {
        const double tb = std::min(t1, ta + step);
        const double fb = implicit(o + tb * d);
        if ((f0 < 0) != (fb < 0)) {
            double lo = ta, hi = tb, flo = f0;
            for (int i = 0; i < 60; ++i) {
                const double mid = 0.5 * (lo + hi), fm = implicit(o + mid * d);
                if ((fm < 0) == (flo < 0)) lo = mid, flo = fm;
                else hi = mid;
            }
            SurfaceHit h;
            h.t = 0.5 * (lo + hi);
            h.point = o + h.t * d;
            h.uv = params(h.point);
            h.normal = normal(h.uv);
            if (extended || (h.uv.y() >= -1e-9 && h.uv.y() <= 1 + 1e-9)) hits.push_back(h);
        }
        ta = tb;
        f0 = fb;
    }
    return hits;
}
double TorusPatchSurface::side(const Vec3& p) const {
    const Vec3 q = p - center_;
    return std::hypot(std::hypot(q.x(), q.z()) - ring_, q.y()) - tube_;
}

// ---- mappings ----

TextureMapping::TextureMapping(MappingKind kind, const ParametricSurface& surface, double fov_deg)
    : kind_(kind), surface_(surface), fov_(deg(fov_deg)) {
    const auto ok = surface.supported_mappings();
    CD_ASSERT(std::find(ok.begin(), ok.end(), kind) != ok.end(), "mapping {} on a {}", mapping_name(kind),
              surface_name(surface.kind()));
}

Vec2 TextureMapping::to_texture(const Vec2& uv) const {
    switch (kind_) {
        case MappingKind::equirectangular: {
            const Vec2 e = surface_.v_extent();
            return {uv.x(), (uv.y() - e.x()) / (e.y() - e.x())};
        }
        case MappingKind::cylindrical: return {uv.x(), *surface_.axial_fraction(uv.y())};
        case MappingKind::fisheye: {
            const double r = *surface_.polar_angle(uv.y()) / fov_, th = theta_of(uv.x());
            return {0.5 + r * std::sin(th), 0.5 - r * std::cos(th)};
        }
    }
    return {0, 0};
}

std::optional<Vec2> TextureMapping::to_params(const Vec2& st) const {
    const Vec2 e = surface_.v_extent();
    auto inside = [&](double v) { return v >= e.x() - 1e-12 && v <= e.y() + 1e-12; };
    switch (kind_) {
        case MappingKind::equirectangular: {
            if (st.y() < 0 || st.y() > 1) return std::nullopt;
            return Vec2(st.x(), e.x() + st.y() * (e.y() - e.x()));
        }
        case MappingKind::cylindrical: {
            if (st.y() < 0 || st.y() > 1) return std::nullopt;
            const auto v = surface_.v_of_axial_fraction(st.y());
            if (!v || !inside(*v)) return std::nullopt;
            return Vec2(st.x(), *v);
        }
        case MappingKind::fisheye: {
            const double dx = st.x() - 0.5, dy = st.y() - 0.5;
            const auto v = surface_.v_of_polar_angle(std::hypot(dx, dy) * fov_);
            if (!v || !inside(*v)) return std::nullopt;
            return Vec2(u_of(std::atan2(dx, -dy)), *v);
        }
    }
    return std::nullopt;
}

}  // namespace compdisp::curved
