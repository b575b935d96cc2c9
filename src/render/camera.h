// Cameras in double precision: the OpenGL perspective and frustum matrices,
// look-at views, and Kooima's generalized perspective projection, which maps
// the world onto a physical screen rectangle as seen from an eye anywhere in
// front of it ("Generalized Perspective Projection", R. Kooima, 2008).
#pragma once

#include <Eigen/Dense>

namespace compdisp::render {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

// A physical screen rectangle by three corners: pa lower-left, pb lower-right,
// pc upper-left (the VR Juggler / QVR convention). Pixel (0, 0) of its image is
// the upper-left corner pc; rows go down towards pa.
struct Screen {
    Vec3 pa, pb, pc;

    // From origin (its centre) + right and up axes (need not be unit) + size in
    // world units (the Vrui / CalVR convention).
    static Screen from_center(const Vec3& center, const Vec3& right, const Vec3& up, double width, double height);

    Vec3 right() const { return (pb - pa).normalized(); }   // vr
    Vec3 up() const { return (pc - pa).normalized(); }      // vu
    Vec3 normal() const { return right().cross(up()).normalized(); }  // vn, towards the viewer
    double width() const { return (pb - pa).norm(); }
    double height() const { return (pc - pa).norm(); }
    Vec3 corner_upper_right() const { return pb + (pc - pa); }
    // Signed distance of `eye` in front of the screen plane (positive on the side of normal()).
    double eye_distance(const Vec3& eye) const { return normal().dot(eye - pa); }
    // The world point at fractional image coordinates (u right, v down; 0..1 over the rectangle).
    Vec3 point_at(double u, double v) const { return pc + u * (pb - pa) - v * (pc - pa); }
};

// glFrustum / glOrtho-style matrices (OpenGL clip space, z in [-w, w]).
Mat4 frustum(double left, double right, double bottom, double top, double near_z, double far_z);
Mat4 perspective(double fovy_radians, double aspect, double near_z, double far_z);
Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up);

// Kooima: P = frustum(l, r, b, t, n, f) · Mᵀ · T(−eye), with M = [vr vu vn].
// The eye must be in front of the screen (eye_distance > 0); callers check
// that and report it as bad input.
struct OffAxis {
    double left, right, bottom, top;  // frustum extents at the near plane
    double near_z, far_z;
    Mat4 projection;  // frustum(...)
    Mat4 view;        // Mᵀ · T(−eye)
    Mat4 view_projection() const { return projection * view; }
};
OffAxis off_axis_projection(const Screen& screen, const Vec3& eye, double near_z, double far_z);

// A pinhole viewer camera for simulation: centre, look-at target, vertical
// field of view, pixel size. pixel_ray gives the world ray through a pixel centre.
struct PinholeCamera {
    Vec3 eye{0, 0, 1}, target{0, 0, 0}, up{0, 1, 0};
    double fovy_radians = 0.8;
    int width = 256, height = 256;
    double near_z = 0.01, far_z = 100.0;

    Mat4 view() const { return look_at(eye, target, up); }
    Mat4 projection() const { return perspective(fovy_radians, double(width) / height, near_z, far_z); }
    // Direction (unit) through pixel (x, y) at fractional position (x + 0.5, y + 0.5), row 0 at the top.
    Vec3 pixel_direction(double px, double py) const;
};

}  // namespace compdisp::render
