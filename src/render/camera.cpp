#include "render/camera.h"

#include <cmath>

namespace compdisp::render {

Screen Screen::from_center(const Vec3& center, const Vec3& right, const Vec3& up, double width, double height) {
    const Vec3 r = right.normalized() * (width / 2), u = up.normalized() * (height / 2);
    return {center - r - u, center + r - u, center - r + u};
}

Mat4 frustum(double l, double r, double b, double t, double n, double f) {
    Mat4 m = Mat4::Zero();
    m(0, 0) = 2 * n / (r - l);
    m(0, 2) = (r + l) / (r - l);
    m(1, 1) = 2 * n / (t - b);
    m(1, 2) = (t + b) / (t - b);
    m(2, 2) = -(f + n) / (f - n);
    m(2, 3) = -2 * f * n / (f - n);
    m(3, 2) = -1;
    return m;
}

Mat4 perspective(double fovy, double aspect, double n, double f) {
    const double t = n * std::tan(fovy / 2), r = t * aspect;
    return frustum(-r, r, -t, t, n, f);
}

Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
    const Vec3 back = (eye - target).normalized();  // camera +z
    const Vec3 right = up.cross(back).normalized();
    const Vec3 true_up = back.cross(right);
    Mat4 m = Mat4::Identity();
    m.block<1, 3>(0, 0) = right.transpose();
    m.block<1, 3>(1, 0) = true_up.transpose();
    m.block<1, 3>(2, 0) = back.transpose();
    m(0, 3) = -right.dot(eye);
    m(1, 3) = -true_up.dot(eye);
    m(2, 3) = -back.dot(eye);
    return m;
}

OffAxis off_axis_projection(const Screen& s, const Vec3& eye, double n, double f) {
    const Vec3 vr = s.right(), vu = s.up(), vn = s.normal();
    const Vec3 va = s.pa - eye, vb = s.pb - eye, vc = s.pc - eye;
    const double d = -vn.dot(va);
    OffAxis o;
    o.left = vr.dot(va) * n / d;
    o.right = vr.dot(vb) * n / d;
    o.bottom = vu.dot(va) * n / d;
    o.top = vu.dot(vc) * n / d;
    o.near_z = n;
    o.far_z = f;
    o.projection = frustum(o.left, o.right, o.bottom, o.top, n, f);
    Mat4 rot = Mat4::Identity();
    rot.block<1, 3>(0, 0) = vr.transpose();
    rot.block<1, 3>(1, 0) = vu.transpose();
    rot.block<1, 3>(2, 0) = vn.transpose();
    Mat4 translate = Mat4::Identity();
    translate.block<3, 1>(0, 3) = -eye;
    o.view = rot * translate;
    return o;
}

Vec3 PinholeCamera::pixel_direction(double px, double py) const {
    const double t = std::tan(fovy_radians / 2), aspect = double(width) / height;
    const double x_ndc = 2 * px / width - 1, y_ndc = 1 - 2 * py / height;
    const Mat4 v = view();
    const Vec3 right = v.block<1, 3>(0, 0).transpose(), up_axis = v.block<1, 3>(1, 0).transpose(),
               back = v.block<1, 3>(2, 0).transpose();
    return (x_ndc * t * aspect * right + y_ndc * t * up_axis - back).normalized();
}

}  // namespace compdisp::render
