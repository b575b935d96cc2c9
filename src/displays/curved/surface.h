// Curved display surfaces through one parametric interface, and the texture
// mappings between a surface's parameters and its base-texture pixels
// (Harish & Narayanan, "View Dependent Parametric Displays", JVRC 2011).
//
// Every surface here is a surface of revolution about the local +y axis through
// `center` (the display's frame is world-aligned): u in [0, 1] is the azimuth
// fraction, theta = 2 pi (u - 1/2), theta = 0 facing +z; v in [0, 1] runs along
// the profile (latitude for the sphere, profile arc length for the cylinder, the
// tube angle for the torus patch). The interface itself is general: a surface
// gives the map (u, v) -> point and normal, the inverse map, and ray
// intersection returning (u, v) + point + normal; the torus patch intersects
// numerically through its implicit equation, which any surface can do.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/camera.h"

namespace compdisp::curved {

using render::Vec2;
using render::Vec3;

enum class SurfaceKind { sphere, cylinder, torus };
enum class MappingKind { equirectangular, cylindrical, fisheye };
std::string surface_name(SurfaceKind k);
std::string mapping_name(MappingKind k);

struct SurfaceHit {
    double t = 0;              // along the ray (in units of |dir|)
    Vec2 uv{0, 0};             // surface parameters
    Vec3 point{0, 0, 0};
    Vec3 normal{0, 0, 0};      // outward, unit
};

class ParametricSurface {
public:
    virtual ~ParametricSurface() = default;
    virtual SurfaceKind kind() const = 0;
    const Vec3& center() const { return center_; }

    // (u, v) -> world point and outward unit normal.
    virtual Vec3 point(const Vec2& uv) const = 0;
    virtual Vec3 normal(const Vec2& uv) const = 0;
    // A world point on the surface -> (u, v).
    virtual Vec2 params(const Vec3& p) const = 0;
    // Every crossing with t > t_min, nearest first. `extended`: the surface
    // without its boundary (full sphere, infinite open cylinder), which a viewer
    // inside projects onto so that every ray lands somewhere.
    virtual std::vector<SurfaceHit> intersect_all(const Vec3& origin, const Vec3& dir, bool extended,
                                                  double t_min = 1e-9) const = 0;
    std::optional<SurfaceHit> first_hit(const Vec3& origin, const Vec3& dir, bool extended, double t_min = 1e-9) const;
    // Negative inside the enclosed volume, positive outside, ~0 on the surface (world units, approximately the distance).
    virtual double side(const Vec3& p) const = 0;
    virtual double bounding_radius() const = 0;
    // The v range the display actually covers (its extent), within [0, 1].
    virtual Vec2 v_extent() const { return {0, 1}; }

    // Profile functions behind the mappings (nullopt where a mapping does not apply to this surface).
    // Axial fraction in [0, 1] along the profile (cylindrical mapping) and its inverse.
    virtual std::optional<double> axial_fraction(double v) const = 0;
    virtual std::optional<double> v_of_axial_fraction(double a) const = 0;
    // Polar angle from the zenith (+y) seen from the centre (fisheye mapping) and its inverse.
    virtual std::optional<double> polar_angle(double v) const = 0;
    virtual std::optional<double> v_of_polar_angle(double alpha) const = 0;
    // Points where a mapping is singular (s undefined: the poles), which triangles must not straddle.
    virtual std::vector<Vec3> singular_points(MappingKind m) const = 0;
    virtual std::vector<MappingKind> supported_mappings() const = 0;

protected:
    Vec3 center_{0, 0, 0};
};

// A sphere, optionally cut to a latitude band (a dome is [0, 90] degrees).
class SphereSurface final : public ParametricSurface {
public:
    SphereSurface(const Vec3& center, double radius, double lat_min_deg = -90, double lat_max_deg = 90);
    SurfaceKind kind() const override { return SurfaceKind::sphere; }
    double radius() const { return radius_; }
    double lat_min() const { return lat_min_; }  // radians
    double lat_max() const { return lat_max_; }
    Vec3 point(const Vec2& uv) const override;
    Vec3 normal(const Vec2& uv) const override;
    Vec2 params(const Vec3& p) const override;
    std::vector<SurfaceHit> intersect_all(const Vec3& o, const Vec3& d, bool extended, double t_min = 1e-9) const override;
    double side(const Vec3& p) const override { return (p - center_).norm() - radius_; }
    double bounding_radius() const override { return radius_; }
    Vec2 v_extent() const override;
    std::optional<double> axial_fraction(double v) const override;
    std::optional<double> v_of_axial_fraction(double a) const override;
    std::optional<double> polar_angle(double v) const override;
    std::optional<double> v_of_polar_angle(double alpha) const override;
    std::vector<Vec3> singular_points(MappingKind m) const override;
    std::vector<MappingKind> supported_mappings() const override;

private:
    double radius_, lat_min_, lat_max_;
};

// A cylinder of `radius` and `height` centred on `center`, open or with both
// caps. v is the arc length along the profile: bottom cap centre -> rim ->
// wall -> rim -> top cap centre (without caps: the wall's height fraction).
class CylinderSurface final : public ParametricSurface {
public:
    CylinderSurface(const Vec3& center, double radius, double height, bool caps);
    SurfaceKind kind() const override { return SurfaceKind::cylinder; }
    double radius() const { return radius_; }
    double height() const { return height_; }
    bool caps() const { return caps_; }
    Vec3 point(const Vec2& uv) const override;
    Vec3 normal(const Vec2& uv) const override;
    Vec2 params(const Vec3& p) const override;
    std::vector<SurfaceHit> intersect_all(const Vec3& o, const Vec3& d, bool extended, double t_min = 1e-9) const override;
    double side(const Vec3& p) const override;
    double bounding_radius() const override { return std::hypot(radius_, height_ / 2); }
    std::optional<double> axial_fraction(double v) const override { return v; }
    std::optional<double> v_of_axial_fraction(double a) const override { return a; }
    std::optional<double> polar_angle(double) const override { return std::nullopt; }
    std::optional<double> v_of_polar_angle(double) const override { return std::nullopt; }
    std::vector<Vec3> singular_points(MappingKind m) const override;
    std::vector<MappingKind> supported_mappings() const override { return {MappingKind::cylindrical}; }
    // Profile length and the arc-length offsets where the wall starts and ends.
    double profile_length() const { return caps_ ? 2 * radius_ + height_ : height_; }

private:
    double radius_, height_;
    bool caps_;
};

// A band of a torus (ring radius R about the y axis, tube radius r), the tube
// angle psi in [psi_min, psi_max] (0 at the outer equator, positive up): a screen
// curved in both directions. Intersected numerically (marching on the implicit
// quartic, then bisection), the path a general surface would take.
class TorusPatchSurface final : public ParametricSurface {
public:
    TorusPatchSurface(const Vec3& center, double ring_radius, double tube_radius, double psi_min_deg, double psi_max_deg);
    SurfaceKind kind() const override { return SurfaceKind::torus; }
    double ring_radius() const { return ring_; }
    double tube_radius() const { return tube_; }
    double psi_min() const { return psi_min_; }
    double psi_max() const { return psi_max_; }
    Vec3 point(const Vec2& uv) const override;
    Vec3 normal(const Vec2& uv) const override;
    Vec2 params(const Vec3& p) const override;
    std::vector<SurfaceHit> intersect_all(const Vec3& o, const Vec3& d, bool extended, double t_min = 1e-9) const override;
    double side(const Vec3& p) const override;
    double bounding_radius() const override { return ring_ + tube_; }
    std::optional<double> axial_fraction(double) const override { return std::nullopt; }
    std::optional<double> v_of_axial_fraction(double) const override { return std::nullopt; }
    std::optional<double> polar_angle(double) const override { return std::nullopt; }
    std::optional<double> v_of_polar_angle(double) const override { return std::nullopt; }
    std::vector<Vec3> singular_points(MappingKind) const override { return {}; }
    std::vector<MappingKind> supported_mappings() const override { return {MappingKind::equirectangular}; }
    double implicit(const Vec3& p) const;  // < 0 inside the tube

private:
    double ring_, tube_, psi_min_, psi_max_;
};

// Surface parameters <-> base-texture coordinates (s, t) in [0, 1]^2; pixel
// x = s * width, row = (1 - t) * height (row 0 at the top).
//  - equirectangular: s = u, t linear in v over the surface's extent (latitude on a sphere);
//  - cylindrical: s = u, t = the axial fraction (sphere: (sin lat - sin lo)/(sin hi - sin lo),
//    Lambert's equal-area; cylinder: height along the unrolled profile);
//  - fisheye (angular, dome master): r = polar angle / fov, s = 1/2 + r sin(theta),
//    t = 1/2 - r cos(theta), so the zenith is the centre and the front (+z) at the bottom.
class TextureMapping {
public:
    TextureMapping(MappingKind kind, const ParametricSurface& surface, double fisheye_fov_deg = 180);
    MappingKind kind() const { return kind_; }
    bool periodic_s() const { return kind_ != MappingKind::fisheye; }
    double fov() const { return fov_; }  // radians (fisheye)
    Vec2 to_texture(const Vec2& uv) const;
    // nullopt where (s, t) shows no point of the surface (outside the fisheye circle or the extent).
    std::optional<Vec2> to_params(const Vec2& st) const;

private:
    MappingKind kind_;
    const ParametricSurface& surface_;
    double fov_;
};

}  // namespace compdisp::curved
